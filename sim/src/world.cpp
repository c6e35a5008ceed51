// World: Bullet behind a pimpl. Every Bullet object is owned by a std::unique_ptr and removed
// from the dynamics world before it is deleted.
#include "siftservo/sim/world.hpp"

#include <BulletCollision/CollisionShapes/btShapeHull.h>
#include <LinearMath/btConvexHullComputer.h>
#include <btBulletDynamicsCommon.h>

#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "siftservo/sim/bullet_access.hpp"
#include "world_impl.hpp"

namespace siftservo::sim {

// Conversions and checks shared with libraries that add Bullet bodies (bullet_access.hpp).
btTransform to_bullet(const Eigen::Isometry3d& X) {
  const Eigen::Matrix3d& R = X.linear();
  btMatrix3x3 basis(static_cast<btScalar>(R(0, 0)), static_cast<btScalar>(R(0, 1)), static_cast<btScalar>(R(0, 2)),
                    static_cast<btScalar>(R(1, 0)), static_cast<btScalar>(R(1, 1)), static_cast<btScalar>(R(1, 2)),
                    static_cast<btScalar>(R(2, 0)), static_cast<btScalar>(R(2, 1)), static_cast<btScalar>(R(2, 2)));
  const Eigen::Vector3d& p = X.translation();
  return btTransform(
      basis, btVector3(static_cast<btScalar>(p.x()), static_cast<btScalar>(p.y()), static_cast<btScalar>(p.z())));
}

Eigen::Isometry3d from_bullet(const btTransform& T) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const btMatrix3x3& b = T.getBasis();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = b[r][c];
  // Re-orthonormalise the float rotation so that callers get a proper rotation matrix.
  X.linear() = Eigen::Quaterniond(X.linear()).normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(T.getOrigin().x(), T.getOrigin().y(), T.getOrigin().z());
  return X;
}

void check_pose(const Eigen::Isometry3d& X, const std::string& where) {
  const Eigen::Matrix3d R = X.linear();
  if (!X.matrix().allFinite()) throw SimError(where + ": pose is not finite");
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0.0)
    throw SimError(where + ": pose rotation is not a proper rotation matrix");
}

namespace {

constexpr btScalar kCollisionMargin = 0.001F;  // [m]; Bullet's default 0.04 is larger than a can
constexpr int kMaxFineHullVertices = 4096;     // exact hulls beyond this are refused (use the simplified one)

/// Whether points span a volume (a tetrahedron of them at least 0.1 mm thick in every direction),
/// or with `volume` false a plane (a triangle of them 0.1 mm wide): a collinear mesh has no hull,
/// and Bullet would integrate a body without inertia.
bool spans(const std::vector<Eigen::Vector3d>& points, bool volume) {
  constexpr double kThin = 1e-4;  // [m]
  if (points.size() < (volume ? 4U : 3U)) return false;
  const Eigen::Vector3d p0 = points.front();
  auto farthest = [&](auto distance) {
    double best = -1.0;
    Eigen::Vector3d q = p0;
    for (const auto& p : points)
      if (const double d = distance(p); d > best) best = d, q = p;
    return std::make_pair(q, best);
  };
  const auto [p1, d1] = farthest([&](const Eigen::Vector3d& p) { return (p - p0).norm(); });
  if (d1 < kThin) return false;
  const Eigen::Vector3d u = (p1 - p0) / d1;
  const auto [p2, d2] = farthest([&](const Eigen::Vector3d& p) { return ((p - p0) - (p - p0).dot(u) * u).norm(); });
  if (d2 < kThin) return false;
  if (!volume) return true;
  const Eigen::Vector3d n = u.cross(p2 - p0).normalized();
  const auto [p3, d3] = farthest([&](const Eigen::Vector3d& p) { return std::abs((p - p0).dot(n)); });
  (void)p3;
  return d3 >= kThin;
}

/// Collision shape for a model and a request.
std::unique_ptr<btCollisionShape> make_shape(const CollisionShape& request, const Model* model,
                                             const std::string& where) {
  Eigen::Vector3d size;
  if (request.size) {
    size = *request.size;
    if (!size.allFinite() || size.minCoeff() <= 0.0) throw SimError(where + ": shape size must be finite and > 0");
  } else if (model != nullptr) {
    size = model->bounds.sizes();
  } else {
    throw SimError(where + ": needs a model or a shape size");
  }
  std::unique_ptr<btCollisionShape> shape;
  switch (request.kind) {
    case CollisionShape::Kind::kBox: {
      auto box = std::make_unique<btBoxShape>(btVector3(static_cast<btScalar>(size.x() / 2),
                                                        static_cast<btScalar>(size.y() / 2),
                                                        static_cast<btScalar>(size.z() / 2)));
      box->setMargin(kCollisionMargin);
      shape = std::move(box);
      break;
    }
    case CollisionShape::Kind::kCylinder: {
      auto cylinder = std::make_unique<btCylinderShapeZ>(btVector3(static_cast<btScalar>(size.x() / 2),
                                                                   static_cast<btScalar>(size.x() / 2),
                                                                   static_cast<btScalar>(size.z() / 2)));
      cylinder->setMargin(kCollisionMargin);
      shape = std::move(cylinder);
      break;
    }
    case CollisionShape::Kind::kFineHull: {
      if (model == nullptr) throw SimError(where + ": a convex hull shape needs a model");
      // The exact hull (Bullet's btConvexHullComputer): every extreme vertex is kept, so small
      // supports (a vehicle's wheels, a chair's feet) are not cut off as the 42-point hull may.
      std::vector<btScalar> coordinates;
      for (const Eigen::Vector3d& p : model->all_positions())
        for (int k = 0; k < 3; ++k) coordinates.push_back(static_cast<btScalar>(p(k)));
      btConvexHullComputer computer;
      computer.compute(coordinates.data(), 3 * static_cast<int>(sizeof(btScalar)),
                       static_cast<int>(coordinates.size() / 3), 0.0F, 0.0F);
      std::vector<Eigen::Vector3d> extreme;
      for (int i = 0; i < computer.vertices.size(); ++i)
        extreme.emplace_back(computer.vertices[i].x(), computer.vertices[i].y(), computer.vertices[i].z());
      if (computer.vertices.size() < 4 || !spans(extreme, true))
        throw SimError(where + " (" + model->source + "): convex hull is degenerate (flat or empty mesh)");
      if (computer.vertices.size() > kMaxFineHullVertices)
        throw SimError(where + ": the exact convex hull has " + std::to_string(computer.vertices.size()) +
                       " vertices (at most " + std::to_string(kMaxFineHullVertices) + "); use shape: hull");
      auto fine = std::make_unique<btConvexHullShape>();
      for (int i = 0; i < computer.vertices.size(); ++i) fine->addPoint(computer.vertices[i], false);
      fine->recalcLocalAabb();
      fine->setMargin(kCollisionMargin);
      shape = std::move(fine);
      break;
    }
    case CollisionShape::Kind::kConvexHull: {
      if (model == nullptr) throw SimError(where + ": a convex hull shape needs a model");
      btConvexHullShape full;
      for (const Eigen::Vector3d& p : model->all_positions())
        full.addPoint(
            btVector3(static_cast<btScalar>(p.x()), static_cast<btScalar>(p.y()), static_cast<btScalar>(p.z())), false);
      full.recalcLocalAabb();
      full.setMargin(0.0F);
      // Simplify: btShapeHull keeps at most 42 support points.
      btShapeHull hull(&full);
      hull.buildHull(0.0F);
      // Checked before the vertex pointer is touched: an empty hull has no vertex array.
      // On the mesh's own vertices: Bullet's hull library inflates flat input into a thin box
      // (a flat plate keeps that), and collinear input too (refused).
      if (hull.numVertices() < 4 || !spans(model->all_positions(), false))
        throw SimError(where + " (" + model->source + "): convex hull is degenerate (flat or empty mesh)");
      auto simplified = std::make_unique<btConvexHullShape>(reinterpret_cast<const btScalar*>(hull.getVertexPointer()),
                                                            hull.numVertices(), sizeof(btVector3));
      simplified->setMargin(kCollisionMargin);
      shape = std::move(simplified);
      break;
    }
  }
  return shape;
}

}  // namespace

Eigen::Vector3d belt_velocity_at(const std::vector<BeltKeyframe>& keyframes, double t) {
  if (keyframes.empty()) return Eigen::Vector3d::Zero();
  if (t <= keyframes.front().t) return keyframes.front().velocity_W;
  if (t >= keyframes.back().t) return keyframes.back().velocity_W;
  std::size_t k = 1;
  while (keyframes[k].t < t) ++k;
  const BeltKeyframe& a = keyframes[k - 1];
  const BeltKeyframe& b = keyframes[k];
  const double s = (t - a.t) / (b.t - a.t);
  return (1.0 - s) * a.velocity_W + s * b.velocity_W;
}

Eigen::Isometry3d occluder_pose_at(const std::vector<Keyframe>& keyframes, double t) {
  if (keyframes.empty()) return Eigen::Isometry3d::Identity();
  if (t <= keyframes.front().t) return keyframes.front().X_WO;
  if (t >= keyframes.back().t) return keyframes.back().X_WO;
  std::size_t k = 1;
  while (keyframes[k].t < t) ++k;
  const Keyframe& a = keyframes[k - 1];
  const Keyframe& b = keyframes[k];
  return interpolate_pose(a.X_WO, b.X_WO, (t - a.t) / (b.t - a.t));
}

namespace {

void validate(const WorldDescription& d) {
  if (!std::isfinite(d.time_step) || d.time_step <= 0.0 || d.time_step > 0.1)
    throw SimError("world: time_step must be in (0, 0.1] s (got " + std::to_string(d.time_step) + ")");
  if (!d.gravity.allFinite()) throw SimError("world: gravity is not finite");
  if (!d.table.size.allFinite() || d.table.size.minCoeff() <= 0.0) throw SimError("table: size must be finite and > 0");
  if (!std::isfinite(d.table.top_height) || !d.table.centre_xy.allFinite())
    throw SimError("table: top_height and centre must be finite");
  if (!std::isfinite(d.table.friction) || d.table.friction < 0.0) throw SimError("table: friction must be >= 0");
  std::set<std::string> names{"world", "table"};
  auto check_name = [&](const std::string& kind, std::size_t i, const std::string& name) {
    const std::string where = kind + "[" + std::to_string(i) + "]";
    if (name.empty()) throw SimError(where + ": name is empty");
    if (!names.insert(name).second) throw SimError(where + " '" + name + "': name is used twice (or reserved)");
    return where + " '" + name + "'";
  };
  for (std::size_t i = 0; i < d.objects.size(); ++i) {
    const ObjectDescription& o = d.objects[i];
    const std::string where = check_name("objects", i, o.name);
    if (!std::isfinite(o.mass) || o.mass <= 0.0)
      throw SimError(where + ": mass must be finite and > 0 (got " + std::to_string(o.mass) + ")");
    if (!std::isfinite(o.friction) || o.friction < 0.0)
      throw SimError(where + ": friction must be >= 0 (got " + std::to_string(o.friction) + ")");
    if (!std::isfinite(o.restitution) || o.restitution < 0.0 || o.restitution > 1.0)
      throw SimError(where + ": restitution must be in [0, 1] (got " + std::to_string(o.restitution) + ")");
    if (!o.model) throw SimError(where + ": no model");
    check_pose(o.X_WO, where);
  }
  for (std::size_t i = 0; i < d.occluders.size(); ++i) {
    const OccluderDescription& o = d.occluders[i];
    const std::string where = check_name("occluders", i, o.name);
    if (o.keyframes.empty()) throw SimError(where + ": needs at least one keyframe");
    for (std::size_t k = 0; k < o.keyframes.size(); ++k) {
      const std::string kw = where + " keyframe " + std::to_string(k);
      if (!std::isfinite(o.keyframes[k].t)) throw SimError(kw + ": time is not finite");
      if (k > 0 && !(o.keyframes[k].t > o.keyframes[k - 1].t)) throw SimError(kw + ": times must increase strictly");
      check_pose(o.keyframes[k].X_WO, kw);
    }
    if (o.colliding && !o.model && !o.shape.size) throw SimError(where + ": colliding needs a model or shape size");
  }
  for (std::size_t i = 0; i < d.trays.size(); ++i) {
    const TrayDescription& t = d.trays[i];
    const std::string where = check_name("trays", i, t.name);
    if (!t.centre_xy.allFinite() || !std::isfinite(t.yaw)) throw SimError(where + ": centre and yaw must be finite");
    if (!t.inner_size.allFinite() || t.inner_size.minCoeff() <= 0.0 || t.inner_size.maxCoeff() > 10.0)
      throw SimError(where + ": size must be in (0, 10] m");
    if (!(t.wall_height > 0.0 && t.wall_height <= 1.0) || !(t.wall_thickness > 0.0 && t.wall_thickness <= 0.2))
      throw SimError(where + ": walls must be (0, 1] m high and (0, 0.2] m thick");
    if (!std::isfinite(t.friction) || t.friction < 0.0) throw SimError(where + ": friction must be >= 0");
  }
  if (const auto& c = d.conveyor) {
    const std::string where = check_name("conveyor", 0, c->name);
    if (!c->size.allFinite() || c->size.minCoeff() <= 0.0) throw SimError(where + ": size must be finite and > 0");
    if (!c->centre_xy.allFinite() || !std::isfinite(c->yaw)) throw SimError(where + ": centre and yaw must be finite");
    if (!std::isfinite(c->friction) || c->friction < 0.0) throw SimError(where + ": friction must be >= 0");
    if (c->velocity.empty()) throw SimError(where + ": needs a velocity");
    for (std::size_t k = 0; k < c->velocity.size(); ++k) {
      const std::string kw = where + " velocity keyframe " + std::to_string(k);
      const BeltKeyframe& f = c->velocity[k];
      if (!std::isfinite(f.t) || !f.velocity_W.allFinite()) throw SimError(kw + ": not finite");
      if (f.velocity_W.z() != 0.0) throw SimError(kw + ": the belt moves horizontally (z must be 0)");
      if (f.velocity_W.norm() > 2.0) throw SimError(kw + ": faster than 2 m/s");
      if (k > 0 && !(f.t > c->velocity[k - 1].t)) throw SimError(kw + ": times must increase strictly");
    }
  }
}

}  // namespace

World::World(const WorldDescription& description) : impl_(std::make_unique<Impl>()) {
  validate(description);
  Impl& w = *impl_;
  w.description = description;
  w.configuration = std::make_unique<btDefaultCollisionConfiguration>();
  w.dispatcher = std::make_unique<btCollisionDispatcher>(w.configuration.get());
  w.broadphase = std::make_unique<btDbvtBroadphase>();
  w.solver = std::make_unique<btSequentialImpulseConstraintSolver>();
  w.world = std::make_unique<btDiscreteDynamicsWorld>(w.dispatcher.get(), w.broadphase.get(), w.solver.get(),
                                                      w.configuration.get());
  const Eigen::Vector3d& g = description.gravity;
  w.world->setGravity(
      btVector3(static_cast<btScalar>(g.x()), static_cast<btScalar>(g.y()), static_cast<btScalar>(g.z())));

  // Static table.
  {
    const TableDescription& t = description.table;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = Eigen::Vector3d(t.centre_xy.x(), t.centre_xy.y(), t.top_height - t.size.z() / 2);
    w.table.name = "table";
    w.table.shape = make_shape({CollisionShape::Kind::kBox, t.size}, nullptr, "table");
    w.table.motion = std::make_unique<btDefaultMotionState>(to_bullet(X));
    btRigidBody::btRigidBodyConstructionInfo info(0.0F, w.table.motion.get(), w.table.shape.get());
    info.m_friction = static_cast<btScalar>(t.friction);
    w.table.body = std::make_unique<btRigidBody>(info);
    w.world->addRigidBody(w.table.body.get());
    if (t.model) {
      w.table_model = t.model;
    } else {
      Material wood;
      wood.diffuse = Eigen::Vector3f(0.55F, 0.4F, 0.25F);
      w.table_model = make_box_model(t.size, wood);
    }
  }

  // Dynamic objects, in description order (the order is part of determinism).
  for (std::size_t i = 0; i < description.objects.size(); ++i) {
    const ObjectDescription& o = description.objects[i];
    Impl::Body b;
    b.name = o.name;
    b.model = o.model;
    b.shape = make_shape(o.shape, o.model.get(), "objects[" + std::to_string(i) + "] '" + o.name + "'");
    btVector3 inertia(0, 0, 0);
    b.shape->calculateLocalInertia(static_cast<btScalar>(o.mass), inertia);
    b.motion = std::make_unique<btDefaultMotionState>(to_bullet(o.X_WO));
    btRigidBody::btRigidBodyConstructionInfo info(static_cast<btScalar>(o.mass), b.motion.get(), b.shape.get(),
                                                  inertia);
    info.m_friction = static_cast<btScalar>(o.friction);
    info.m_restitution = static_cast<btScalar>(o.restitution);
    info.m_rollingFriction = 0.001F;
    info.m_spinningFriction = 0.001F;
    b.body = std::make_unique<btRigidBody>(info);
    w.world->addRigidBody(b.body.get());
    w.objects.push_back(std::move(b));
  }

  // Occluders: kinematic bodies when colliding, otherwise only drawn.
  for (std::size_t i = 0; i < description.occluders.size(); ++i) {
    const OccluderDescription& o = w.description.occluders[i];
    Impl::Body b;
    b.name = o.name;
    b.model = o.model;
    b.occluder = &o;
    if (o.colliding) {
      b.shape = make_shape(o.shape, o.model.get(), "occluders[" + std::to_string(i) + "] '" + o.name + "'");
      b.motion = std::make_unique<btDefaultMotionState>(to_bullet(Impl::script_pose(b, 0.0)));
      btRigidBody::btRigidBodyConstructionInfo info(0.0F, b.motion.get(), b.shape.get());
      b.body = std::make_unique<btRigidBody>(info);
      b.body->setCollisionFlags(b.body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
      b.body->setActivationState(DISABLE_DEACTIVATION);
      w.world->addRigidBody(b.body.get());
    }
    w.occluders.push_back(std::move(b));
  }

  if (w.description.conveyor) build_conveyor();
  build_trays();
}

void World::build_trays() {
  Impl& w = *impl_;
  const double top = w.description.table.top_height;
  for (const TrayDescription& t : w.description.trays) {
    Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
    X_WT.linear() = Eigen::AngleAxisd(t.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    X_WT.translation() = Eigen::Vector3d(t.centre_xy.x(), t.centre_xy.y(), top + t.wall_height / 2);
    const double a = t.inner_size.x(), b = t.inner_size.y(), h = t.wall_height, d = t.wall_thickness;
    // Two long walls along x (covering the corners) and two along y between them.
    const std::pair<Eigen::Vector3d, Eigen::Vector3d> walls[4] = {
        {{a + 2 * d, d, h}, {0.0, (b + d) / 2, 0.0}},
        {{a + 2 * d, d, h}, {0.0, -(b + d) / 2, 0.0}},
        {{d, b, h}, {(a + d) / 2, 0.0, 0.0}},
        {{d, b, h}, {-(a + d) / 2, 0.0, 0.0}},
    };
    Material m;
    m.diffuse = t.colour;
    for (const auto& [size, offset] : walls) {
      Impl::Body wall;
      wall.name = t.name;
      wall.shape = make_shape({CollisionShape::Kind::kBox, size}, nullptr, t.name);
      Eigen::Isometry3d X = X_WT;
      X.translation() += X_WT.linear() * offset;
      wall.motion = std::make_unique<btDefaultMotionState>(to_bullet(X));
      btRigidBody::btRigidBodyConstructionInfo info(0.0F, wall.motion.get(), wall.shape.get());
      info.m_friction = static_cast<btScalar>(t.friction);
      wall.body = std::make_unique<btRigidBody>(info);
      w.world->addRigidBody(wall.body.get());
      wall.model = make_box_model(size, m);
      w.tray_walls.push_back(std::move(wall));
    }
  }
}

void World::build_conveyor() {
  Impl& w = *impl_;
  const ConveyorDescription& c = *w.description.conveyor;
  const TableDescription& t = w.description.table;
  w.X_W_belt = Eigen::Isometry3d::Identity();
  w.X_W_belt.linear() = Eigen::AngleAxisd(c.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  w.X_W_belt.translation() = Eigen::Vector3d(c.centre_xy.x(), c.centre_xy.y(), t.top_height + c.size.z() / 2);
  auto add_static = [&](Impl::Body& b, const std::string& name, const Eigen::Vector3d& size, const Eigen::Isometry3d& X,
                        bool kinematic, const Eigen::Vector3f& colour) {
    b.name = name;
    b.shape = make_shape({CollisionShape::Kind::kBox, size}, nullptr, name);
    b.motion = std::make_unique<btDefaultMotionState>(to_bullet(X));
    btRigidBody::btRigidBodyConstructionInfo info(0.0F, b.motion.get(), b.shape.get());
    info.m_friction = static_cast<btScalar>(c.friction);
    b.body = std::make_unique<btRigidBody>(info);
    if (kinematic) {
      b.body->setCollisionFlags(b.body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
      b.body->setActivationState(DISABLE_DEACTIVATION);
    }
    w.world->addRigidBody(b.body.get());
    Material m;
    m.diffuse = colour;
    b.model = make_box_model(size, m);
  };
  add_static(w.belt, c.name, c.size, w.X_W_belt, true, Eigen::Vector3f(0.30F, 0.32F, 0.38F));
  if (c.model) w.belt.model = c.model;
  Material slat;
  slat.diffuse = Eigen::Vector3f(0.62F, 0.64F, 0.68F);
  w.slat_model = make_box_model(Eigen::Vector3d(0.012, c.size.y() * 0.96, 0.0008), slat);
  if (c.stop) {
    // Across the end the belt first runs to, 5 cm above the belt.
    double direction = 1.0;
    for (const BeltKeyframe& f : c.velocity)
      if (f.velocity_W.norm() > 0.0) {
        direction = (w.X_W_belt.linear().col(0).dot(f.velocity_W) < 0.0) ? -1.0 : 1.0;
        break;
      }
    const Eigen::Vector3d size(0.01, c.size.y(), c.size.z() + 0.05);
    w.X_W_stop = w.X_W_belt;
    w.X_W_stop.translation() += w.X_W_belt.linear() * Eigen::Vector3d(direction * (c.size.x() + size.x()) / 2, 0.0,
                                                                      (size.z() - c.size.z()) / 2);
    add_static(w.belt_stop, c.name + "_stop", size, w.X_W_stop, false, Eigen::Vector3f(0.5F, 0.5F, 0.52F));
  }
  // What stands on the belt never sleeps: a belt that starts later must still carry it.
  for (Impl::Body& b : w.objects) b.body->setActivationState(DISABLE_DEACTIVATION);
}

World::~World() = default;

void World::step_n(int n) {
  Impl& w = *impl_;
  const auto dt = static_cast<btScalar>(w.description.time_step);
  for (int i = 0; i < n; ++i) {
    // Kinematic occluders: pose at the end of this step (Bullet derives their velocity).
    const double t_next = static_cast<double>(w.steps + 1) * w.description.time_step;
    for (Impl::Body& b : w.occluders)
      if (b.body) b.motion->setWorldTransform(to_bullet(Impl::script_pose(b, t_next)));
    if (w.belt.body) {
      // The belt stays in place with the surface velocity of this step: Bullet derives a kinematic
      // body's velocity from the transform it had before the step, so that one is set a step
      // behind (the contact solver's friction then drives what stands on it to this velocity).
      const Eigen::Vector3d v = belt_velocity_at(w.description.conveyor->velocity, w.time());
      Eigen::Isometry3d before = w.X_W_belt;
      before.translation() -= v * w.description.time_step;
      w.belt.body->setInterpolationWorldTransform(to_bullet(before));
      w.belt_travel += w.X_W_belt.linear().col(0).dot(v) * w.description.time_step;
    }
    w.world->stepSimulation(dt, 0);
    ++w.steps;
  }
}

void World::step(double duration) {
  if (!std::isfinite(duration) || duration < 0.0)
    throw SimError("World::step: duration must be finite and >= 0 (got " + std::to_string(duration) + ")");
  if (duration == 0.0) return;
  const double steps = std::max(1.0, std::round(duration / impl_->description.time_step));
  // Beyond an int of steps the conversion would overflow (a duration of 1e12 s used to step 0 times).
  if (steps > static_cast<double>(std::numeric_limits<int>::max()))
    throw SimError("World::step: duration " + std::to_string(duration) + " s is too long (at most " +
                   std::to_string(static_cast<double>(std::numeric_limits<int>::max()) * impl_->description.time_step) +
                   " s at a time step of " + std::to_string(impl_->description.time_step) + " s)");
  const auto n = static_cast<int>(steps);
  step_n(n);
}

double World::time() const { return impl_->time(); }
double World::time_step() const { return impl_->description.time_step; }

std::vector<std::string> World::object_names() const {
  std::vector<std::string> out;
  for (const auto& b : impl_->objects) out.push_back(b.name);
  return out;
}

int World::fire(const std::string& event) {
  int started = 0;
  for (Impl::Body& b : impl_->occluders) {
    if (b.occluder->trigger.empty() || b.occluder->trigger != event || b.started) continue;
    b.started = impl_->time();
    ++started;
  }
  return started;
}

std::vector<std::string> World::occluder_names() const {
  std::vector<std::string> out;
  for (const auto& b : impl_->occluders) out.push_back(b.name);
  return out;
}

Eigen::Isometry3d World::pose(const std::string& name) const {
  const Impl::Body* b = impl_->find(name);
  if (b == nullptr) throw SimError("world: no body named '" + name + "'");
  return impl_->pose_of(*b);
}

Eigen::Vector3d World::linear_velocity(const std::string& name) const {
  const Impl::Body* b = impl_->find(name);
  if (b == nullptr || !b->body) throw SimError("world: no dynamic body named '" + name + "'");
  const btVector3& v = b->body->getLinearVelocity();
  return {v.x(), v.y(), v.z()};
}

double World::table_top_height() const { return impl_->description.table.top_height; }

bool World::has_conveyor() const { return impl_->belt.body != nullptr; }

Eigen::Vector3d World::conveyor_velocity() const {
  if (!impl_->description.conveyor) return Eigen::Vector3d::Zero();
  return belt_velocity_at(impl_->description.conveyor->velocity, impl_->time());
}

double World::support_height(const std::string& name) const {
  if (on_conveyor(name)) return impl_->description.table.top_height + impl_->description.conveyor->size.z();
  return impl_->description.table.top_height;
}

bool World::on_conveyor(const std::string& name) const {
  const Impl::Body* b = impl_->find(name);
  if (b == nullptr || !b->body) throw SimError("world: no dynamic body named '" + name + "'");
  if (!impl_->belt.body) return false;
  btDispatcher& dispatcher = *impl_->world->getDispatcher();
  for (int i = 0; i < dispatcher.getNumManifolds(); ++i) {
    const btPersistentManifold& m = *dispatcher.getManifoldByIndexInternal(i);
    const bool pair = (m.getBody0() == b->body.get() && m.getBody1() == impl_->belt.body.get()) ||
                      (m.getBody1() == b->body.get() && m.getBody0() == impl_->belt.body.get());
    if (!pair) continue;
    for (int k = 0; k < m.getNumContacts(); ++k)
      if (m.getContactPoint(k).getDistance() < 0.002F) return true;
  }
  return false;
}

void World::set_pose(const std::string& name, const Eigen::Isometry3d& X_WO) {
  check_pose(X_WO, "World::set_pose '" + name + "'");
  for (auto& b : impl_->objects) {
    if (b.name != name) continue;
    const btTransform T = to_bullet(X_WO);
    b.body->setWorldTransform(T);
    b.motion->setWorldTransform(T);
    b.body->setLinearVelocity(btVector3(0, 0, 0));
    b.body->setAngularVelocity(btVector3(0, 0, 0));
    b.body->activate(true);
    return;
  }
  throw SimError("World::set_pose: no dynamic object named '" + name + "'");
}

void World::set_camera_mount(const std::string& body, const Eigen::Isometry3d& X_BC) {
  check_pose(X_BC, "camera mount");
  if (body != "world" && impl_->find(body) == nullptr) throw SimError("camera mount: no body named '" + body + "'");
  impl_->mount_body = body;
  impl_->X_BC = X_BC;
}

Eigen::Isometry3d World::camera_pose() const {
  if (impl_->mount_body == "world") return impl_->X_BC;
  return pose(impl_->mount_body) * impl_->X_BC;
}

std::vector<DrawItem> World::draw_items() const {
  std::vector<DrawItem> items;
  const TableDescription& t = impl_->description.table;
  Eigen::Isometry3d X_table = Eigen::Isometry3d::Identity();
  X_table.translation() = Eigen::Vector3d(t.centre_xy.x(), t.centre_xy.y(), t.top_height - t.size.z() / 2);
  items.push_back({impl_->table_model, X_table});
  for (const auto& b : impl_->objects) items.push_back({b.model, impl_->pose_of(b)});
  for (const auto& b : impl_->occluders)
    if (b.model) items.push_back({b.model, impl_->pose_of(b)});
  if (impl_->belt.body) {
    items.push_back({impl_->belt.model, impl_->X_W_belt});
    // Slats across the belt every 10 cm, carried with its surface: the video shows it moving.
    constexpr double kSpacing = 0.1;
    const Eigen::Vector3d& size = impl_->description.conveyor->size;
    const double offset = std::fmod(impl_->belt_travel, kSpacing);
    for (double x = -size.x() / 2 + (offset < 0.0 ? offset + kSpacing : offset); x < size.x() / 2 - 0.006;
         x += kSpacing) {
      if (x < -size.x() / 2 + 0.006) continue;
      Eigen::Isometry3d X = impl_->X_W_belt;
      X.translation() += impl_->X_W_belt.linear() * Eigen::Vector3d(x, 0.0, size.z() / 2 + 0.0004);
      items.push_back({impl_->slat_model, X});
    }
  }
  if (impl_->belt_stop.body) items.push_back({impl_->belt_stop.model, impl_->X_W_stop});
  for (const auto& b : impl_->tray_walls) items.push_back({b.model, impl_->pose_of(b)});
  return items;
}

btDiscreteDynamicsWorld& bullet_world(World& world) { return *world.impl_->world; }

}  // namespace siftservo::sim
