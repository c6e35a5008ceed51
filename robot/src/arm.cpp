// The arm as a Bullet btMultiBody in a multibody world of its own, stepped in lockstep with the
// sim::World: rigid-body contacts solved by btMultiBodyConstraintSolver are softer than in the
// plain world (the gripper's pads sink 2.5 mm into a held box and it slips out within a second,
// measured), so the objects and the gripper stay in the plain world. The arm world holds the
// table (the static bodies of the sim::World, sharing their shapes) for the arm's collisions;
// the links appear in the sim::World as kinematic bodies that push the objects.
//
// The arm as a Bullet btMultiBody. Link frames of Bullet sit at each link's centre of mass with
// the link frame's axes (inertias are taken diagonal in those axes), as Bullet's own URDF
// importer builds them: for a joint from parent P to child C with origin X_PJ,
//   rotParentToThis = R_PJ^-1, parentComToThisPivotOffset = p_PJ - c_P, thisPivotToThisCom = c_C.
#include "siftservo/robot/arm.hpp"

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <btBulletDynamicsCommon.h>

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "siftservo/sim/bullet_access.hpp"
#include "siftservo/sim/mesh.hpp"

namespace siftservo::robot {

using sim::from_bullet;
using sim::to_bullet;

namespace {

btVector3 bt(const Eigen::Vector3d& v) {
  return {static_cast<btScalar>(v.x()), static_cast<btScalar>(v.y()), static_cast<btScalar>(v.z())};
}

btQuaternion bt_quat(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return {static_cast<btScalar>(q.x()), static_cast<btScalar>(q.y()), static_cast<btScalar>(q.z()),
          static_cast<btScalar>(q.w())};
}

/// Inertia diagonal in the link axes (the inertial frame's rotation folded in).
Eigen::Vector3d inertia_diagonal(const Link& l) {
  const Eigen::Matrix3d R = l.X_LI.linear();
  return (R * l.inertia * R.transpose()).diagonal();
}

double deg(double rad) { return rad * 180.0 / std::numbers::pi; }

}  // namespace

void ArmOptions::validate() const {
  auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0) throw RobotError(std::string("arm options: ") + name + " must be > 0");
  };
  positive(motor_position_gain, "motor_position_gain");
  if (motor_position_gain > 1.0) throw RobotError("arm options: motor_position_gain must be <= 1");
  positive(singular_fault, "singular_fault");
  positive(fault_time, "fault_time");
  positive(tracking_fault, "tracking_fault");
  positive(resolve.singular_threshold, "singular_threshold");
  positive(resolve.max_damping, "max_damping");
  positive(resolve.limit_margin, "limit_margin");
  if (!std::isfinite(resolve.limit_gain) || resolve.limit_gain < 0.0)
    throw RobotError("arm options: limit_gain must be >= 0");
}

struct Arm::Impl {
  sim::World* world = nullptr;
  btDiscreteDynamicsWorld* main = nullptr;  // the sim::World's dynamics world (link proxies)
  // The arm's own multibody world; destroyed after everything in it is removed.
  std::unique_ptr<btDefaultCollisionConfiguration> configuration;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btBroadphaseInterface> broadphase;
  std::unique_ptr<btMultiBodyConstraintSolver> solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> bullet;
  std::vector<std::unique_ptr<btCollisionObject>> statics;  // copies of the table and other statics
  RobotModel model;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_FT = Eigen::Isometry3d::Identity();
  ArmOptions options;
  std::unique_ptr<btMultiBody> body;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;  // children and compounds
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::vector<int> collider_link;  // model link index of each collider
  std::vector<std::unique_ptr<btDefaultMotionState>> proxy_motion;
  std::vector<std::unique_ptr<btRigidBody>> proxies;  // kinematic link copies in the sim::World
  std::vector<std::unique_ptr<btMultiBodyJointMotor>> motors;
  std::vector<std::unique_ptr<btMultiBodyJointLimitConstraint>> limits;
  std::vector<int> moving;  // joint index (= multibody link index) of each moving joint
  Eigen::VectorXd q_des, qdot_cmd;
  Resolution last;
  bool commanded = false;  // a non-zero motion was asked for in this step
  double singular_time = 0.0, blocked_time = 0.0;
  double max_tracking = 0.0;
  std::string fault;
  struct Visual {
    int link = 0;
    std::shared_ptr<const sim::Model> model;
    Eigen::Isometry3d X_LS = Eigen::Isometry3d::Identity();
  };
  std::vector<Visual> visuals;

  ~Impl() {
    if (main != nullptr)
      for (auto& p : proxies) main->removeRigidBody(p.get());
    if (!bullet) return;
    for (auto& m : motors) bullet->removeMultiBodyConstraint(m.get());
    for (auto& l : limits) bullet->removeMultiBodyConstraint(l.get());
    for (auto& c : colliders) bullet->removeCollisionObject(c.get());
    for (auto& c : statics) bullet->removeCollisionObject(c.get());
    if (body) bullet->removeMultiBody(body.get());
  }

  /// Link proxies in the sim::World at the colliders' poses (Bullet derives their velocity).
  void place_proxies() {
    for (std::size_t i = 0; i < proxies.size(); ++i)
      proxy_motion[i]->setWorldTransform(colliders[i]->getWorldTransform());
  }

  [[nodiscard]] Eigen::VectorXd measured_q() const {
    Eigen::VectorXd q(static_cast<Eigen::Index>(moving.size()));
    for (std::size_t i = 0; i < moving.size(); ++i) q(static_cast<Eigen::Index>(i)) = body->getJointPos(moving[i]);
    return q;
  }

  [[nodiscard]] Eigen::VectorXd measured_qdot() const {
    Eigen::VectorXd v(static_cast<Eigen::Index>(moving.size()));
    for (std::size_t i = 0; i < moving.size(); ++i) v(static_cast<Eigen::Index>(i)) = body->getJointVel(moving[i]);
    return v;
  }

  [[nodiscard]] Eigen::VectorXd max_accel() const {
    const auto n = static_cast<Eigen::Index>(moving.size());
    return options.resolve.max_acceleration.size() == n ? options.resolve.max_acceleration
                                                        : Eigen::VectorXd::Constant(n, 4.0);
  }

  /// Drives the motors toward qdot for one step of h.
  void drive(const Eigen::VectorXd& qdot, double h) {
    qdot_cmd = qdot;
    const Eigen::VectorXd q = measured_q();
    q_des += qdot * h;
    // The integrated target never runs away from where the arm is (after a collision, a block).
    q_des = q_des.cwiseMax((q.array() - 0.05).matrix()).cwiseMin((q.array() + 0.05).matrix());
    q_des = q_des.cwiseMax(model.lower_limits()).cwiseMin(model.upper_limits());
    for (std::size_t i = 0; i < moving.size(); ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      motors[i]->setVelocityTarget(static_cast<btScalar>(qdot(k)), 1.0F);
      motors[i]->setPositionTarget(static_cast<btScalar>(q_des(k)), static_cast<btScalar>(options.motor_position_gain));
    }
  }
};

Arm::Arm(sim::World& world, RobotModel model, const Eigen::Isometry3d& X_WB, const Eigen::VectorXd& q0,
         const Eigen::Isometry3d& X_FT, const ArmOptions& options)
    : impl_(std::make_unique<Impl>()) {
  options.validate();
  sim::check_pose(X_WB, model.label() + ": base pose");
  sim::check_pose(X_FT, model.label() + ": tool frame");
  Impl& a = *impl_;
  a.world = &world;
  a.model = std::move(model);
  a.X_WB = X_WB;
  a.X_FT = X_FT;
  a.options = options;
  const RobotModel& m = a.model;
  if (q0.size() != m.dofs() || !q0.allFinite())
    throw RobotError(m.label() + ": start joint vector needs " + std::to_string(m.dofs()) + " finite entries");
  const Eigen::VectorXd lo = m.lower_limits(), hi = m.upper_limits();
  const auto names = m.joint_names();
  for (Eigen::Index i = 0; i < q0.size(); ++i)
    if (q0(i) < lo(i) - 1e-9 || q0(i) > hi(i) + 1e-9) {
      char buf[200];
      std::snprintf(buf, sizeof buf, " = %.1f deg is outside its limits [%.1f, %.1f] deg", deg(q0(i)), deg(lo(i)),
                    deg(hi(i)));
      throw RobotError(m.label() + ": start joint " + names[static_cast<std::size_t>(i)] + buf);
    }
  const double h = world.time_step();
  btDiscreteDynamicsWorld& main = sim::bullet_world(world);
  a.configuration = std::make_unique<btDefaultCollisionConfiguration>();
  a.dispatcher = std::make_unique<btCollisionDispatcher>(a.configuration.get());
  a.broadphase = std::make_unique<btDbvtBroadphase>();
  a.solver = std::make_unique<btMultiBodyConstraintSolver>();
  a.bullet = std::make_unique<btMultiBodyDynamicsWorld>(a.dispatcher.get(), a.broadphase.get(), a.solver.get(),
                                                        a.configuration.get());
  a.bullet->setGravity(main.getGravity());
  btMultiBodyDynamicsWorld* mbw = a.bullet.get();
  // The static bodies of the sim::World (the table), sharing their shapes.
  const btCollisionObjectArray& objects = main.getCollisionObjectArray();
  for (int i = 0; i < objects.size(); ++i) {
    const btCollisionObject* o = objects[i];
    if (!o->isStaticObject() || o->isKinematicObject()) continue;
    auto copy = std::make_unique<btCollisionObject>();
    copy->setCollisionShape(const_cast<btCollisionShape*>(o->getCollisionShape()));
    copy->setWorldTransform(o->getWorldTransform());
    copy->setFriction(o->getFriction());
    mbw->addCollisionObject(copy.get(), btBroadphaseProxy::StaticFilter,
                            btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
    a.statics.push_back(std::move(copy));
  }

  // The multibody: fixed base, one link per joint (fixed joints included, so the flange exists).
  const int n_links = static_cast<int>(m.joints.size());
  const Link& base = m.links[0];
  a.body = std::make_unique<btMultiBody>(n_links, static_cast<btScalar>(base.mass), bt(inertia_diagonal(base)),
                                         /*fixedBase=*/true, /*canSleep=*/false);
  Eigen::Isometry3d X_WBcom = X_WB;
  X_WBcom.translation() = X_WB * base.X_LI.translation();
  a.body->setBaseWorldTransform(to_bullet(X_WBcom));
  for (int k = 0; k < n_links; ++k) {
    const Joint& j = m.joints[static_cast<std::size_t>(k)];
    const Link& parent = m.links[static_cast<std::size_t>(k)];
    const Link& child = m.links[static_cast<std::size_t>(k + 1)];
    const btQuaternion rot_parent_to_this = bt_quat(j.X_PJ.linear().transpose());
    const btVector3 parent_com_to_pivot = bt(j.X_PJ.translation() - parent.X_LI.translation());
    const btVector3 pivot_to_com = bt(child.X_LI.translation());
    const btVector3 inertia = bt(inertia_diagonal(child));
    const auto mass = static_cast<btScalar>(child.mass);
    if (j.fixed) {
      a.body->setupFixed(k, mass, inertia, k - 1, rot_parent_to_this, parent_com_to_pivot, pivot_to_com, true);
    } else {
      a.body->setupRevolute(k, mass, inertia, k - 1, rot_parent_to_this, bt(j.axis), parent_com_to_pivot, pivot_to_com,
                            true);
      a.moving.push_back(k);
    }
  }
  a.body->finalizeMultiDof();
  a.body->setHasSelfCollision(true);
  a.body->setLinearDamping(0.0F);
  a.body->setAngularDamping(0.0F);
  a.body->setCanSleep(false);
  for (std::size_t i = 0; i < a.moving.size(); ++i)
    a.body->setJointPos(a.moving[i], static_cast<btScalar>(q0(static_cast<Eigen::Index>(i))));
  mbw->addMultiBody(a.body.get());

  // Colliders: one compound per link with collision shapes, in the link's COM frame.
  btAlignedObjectArray<btQuaternion> scratch_q;
  btAlignedObjectArray<btVector3> scratch_m;
  a.body->forwardKinematics(scratch_q, scratch_m);
  for (int k = 0; k < n_links; ++k) {
    const Link& link = m.links[static_cast<std::size_t>(k + 1)];
    if (link.collisions.empty()) continue;
    auto compound = std::make_unique<btCompoundShape>();
    Eigen::Isometry3d X_comL = Eigen::Isometry3d::Identity();
    X_comL.translation() = -link.X_LI.translation();
    for (const Shape& s : link.collisions) {
      std::unique_ptr<btCollisionShape> child;
      switch (s.kind) {
        case Shape::Kind::kBox:
          child = std::make_unique<btBoxShape>(bt(0.5 * s.size));
          break;
        case Shape::Kind::kCylinder:
          child = std::make_unique<btCylinderShapeZ>(bt(Eigen::Vector3d(s.size.x(), s.size.x(), s.size.z() / 2)));
          break;
        case Shape::Kind::kSphere:
          child = std::make_unique<btSphereShape>(static_cast<btScalar>(s.size.x()));
          break;
      }
      child->setMargin(0.001F);
      compound->addChildShape(to_bullet(X_comL * s.X_LS), child.get());
      a.shapes.push_back(std::move(child));
    }
    auto collider = std::make_unique<btMultiBodyLinkCollider>(a.body.get(), k);
    collider->setCollisionShape(compound.get());
    collider->setWorldTransform(a.body->getLink(k).m_cachedWorldTransform);
    collider->setFriction(0.6F);
    collider->setActivationState(DISABLE_DEACTIVATION);
    mbw->addCollisionObject(collider.get(), btBroadphaseProxy::DefaultFilter, btBroadphaseProxy::AllFilter);
    a.body->getLink(k).m_collider = collider.get();
    // Its kinematic copy in the sim::World.
    auto motion = std::make_unique<btDefaultMotionState>(collider->getWorldTransform());
    btRigidBody::btRigidBodyConstructionInfo info(0.0F, motion.get(), compound.get());
    info.m_friction = 0.6F;
    auto proxy = std::make_unique<btRigidBody>(info);
    proxy->setCollisionFlags(proxy->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
    proxy->setActivationState(DISABLE_DEACTIVATION);
    main.addRigidBody(proxy.get());
    a.main = &main;
    a.proxy_motion.push_back(std::move(motion));
    a.proxies.push_back(std::move(proxy));
    a.shapes.push_back(std::move(compound));
    a.collider_link.push_back(k + 1);
    a.colliders.push_back(std::move(collider));
  }

  // Motors (velocity and position targets, effort-limited) and joint limits.
  const Eigen::VectorXd effort = m.effort_limits();
  for (std::size_t i = 0; i < a.moving.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    auto motor =
        std::make_unique<btMultiBodyJointMotor>(a.body.get(), a.moving[i], 0.0F, static_cast<btScalar>(effort(k) * h));
    mbw->addMultiBodyConstraint(motor.get());
    a.motors.push_back(std::move(motor));
    auto limit = std::make_unique<btMultiBodyJointLimitConstraint>(
        a.body.get(), a.moving[i], static_cast<btScalar>(lo(k)), static_cast<btScalar>(hi(k)));
    mbw->addMultiBodyConstraint(limit.get());
    a.limits.push_back(std::move(limit));
  }
  a.q_des = q0;
  a.qdot_cmd = Eigen::VectorXd::Zero(q0.size());
  a.last.qdot = a.qdot_cmd;
  a.drive(a.qdot_cmd, h);

  // Visuals.
  for (std::size_t l = 0; l < m.links.size(); ++l)
    for (const Shape& s : m.links[l].visuals) {
      sim::Material mat;
      mat.name = m.links[l].name;
      mat.diffuse = s.colour;
      Impl::Visual v;
      v.link = static_cast<int>(l);
      v.X_LS = s.X_LS;
      switch (s.kind) {
        case Shape::Kind::kBox:
          v.model = sim::make_box_model(s.size, mat);
          break;
        case Shape::Kind::kCylinder:
          v.model = sim::make_cylinder_model(s.size.x(), s.size.z(), mat);
          break;
        case Shape::Kind::kSphere:
          v.model = sim::make_sphere_model(s.size.x(), mat);
          break;
      }
      a.visuals.push_back(std::move(v));
    }
}

Arm::~Arm() = default;

const RobotModel& Arm::model() const { return impl_->model; }
Eigen::Isometry3d Arm::base_pose() const { return impl_->X_WB; }
Eigen::Isometry3d Arm::tool_in_flange() const { return impl_->X_FT; }
Eigen::VectorXd Arm::q() const { return impl_->measured_q(); }
Eigen::VectorXd Arm::qdot() const { return impl_->measured_qdot(); }
Eigen::VectorXd Arm::commanded_qdot() const { return impl_->qdot_cmd; }

Eigen::Isometry3d Arm::tool_pose() const {
  return impl_->X_WB * robot::tool_pose(impl_->model, impl_->measured_q(), impl_->X_FT);
}

Eigen::Isometry3d Arm::predicted_tool_pose(double h) const {
  return impl_->X_WB * robot::tool_pose(impl_->model, impl_->measured_q() + impl_->qdot_cmd * h, impl_->X_FT);
}

Eigen::Isometry3d Arm::commanded_tool_pose() const {
  return impl_->X_WB * robot::tool_pose(impl_->model, impl_->q_des, impl_->X_FT);
}

double Arm::tracking_error() const { return impl_->max_tracking; }

Eigen::MatrixXd Arm::jacobian_world() const {
  Eigen::MatrixXd J = tool_jacobian(impl_->model, impl_->measured_q(), impl_->X_FT);
  const Eigen::Matrix3d R = impl_->X_WB.linear();
  J.topRows<3>() = R * J.topRows<3>();
  J.bottomRows<3>() = R * J.bottomRows<3>();
  return J;
}

std::vector<Eigen::Isometry3d> Arm::bullet_link_poses() const {
  const Impl& a = *impl_;
  btAlignedObjectArray<btQuaternion> scratch_q;
  btAlignedObjectArray<btVector3> scratch_m;
  a.body->forwardKinematics(scratch_q, scratch_m);
  std::vector<Eigen::Isometry3d> out;
  auto link_from_com = [](const btTransform& T, const Link& l) {
    Eigen::Isometry3d X = from_bullet(T);
    X.translation() -= X.linear() * l.X_LI.translation();
    return X;
  };
  out.push_back(link_from_com(a.body->getBaseWorldTransform(), a.model.links[0]));
  for (int k = 0; k < a.body->getNumLinks(); ++k)
    out.push_back(
        link_from_com(a.body->getLink(k).m_cachedWorldTransform, a.model.links[static_cast<std::size_t>(k + 1)]));
  return out;
}

Resolution Arm::command_tool_twist(const Vector6d& twist_W, double h) {
  Impl& a = *impl_;
  if (!twist_W.allFinite()) throw RobotError(a.model.label() + ": tool twist is not finite");
  const Eigen::VectorXd q = a.measured_q();
  const Eigen::Matrix3d R_BW = a.X_WB.linear().transpose();
  Vector6d twist_B;
  twist_B << R_BW * twist_W.head<3>(), R_BW * twist_W.tail<3>();
  const Eigen::MatrixXd J = tool_jacobian(a.model, q, a.X_FT);
  ResolveOptions ro = a.options.resolve;
  ro.max_acceleration = a.max_accel();
  a.last = resolve_twist(a.model, q, J, twist_B, a.qdot_cmd, h, ro);
  a.commanded = twist_W.norm() > 1e-4;
  a.drive(a.last.qdot, h);
  return a.last;
}

Eigen::VectorXd Arm::command_joint_velocity(const Eigen::VectorXd& qdot, double h) {
  Impl& a = *impl_;
  if (qdot.size() != a.model.dofs() || !qdot.allFinite())
    throw RobotError(a.model.label() + ": joint velocity needs " + std::to_string(a.model.dofs()) + " finite entries");
  const Eigen::VectorXd q = a.measured_q();
  const JointLimitResult r = limit_joint_velocity(a.model, q, qdot, a.qdot_cmd, h, a.max_accel());
  a.last.qdot = r.qdot;
  a.last.scale = r.scale;
  a.last.blocking_joint = r.blocking_joint;
  const Eigen::MatrixXd J = tool_jacobian(a.model, q, a.X_FT);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J);
  a.last.sigma_min = svd.singularValues()(svd.singularValues().size() - 1);
  a.last.manipulability = manipulability(J);
  a.commanded = qdot.norm() > 1e-4;
  a.drive(r.qdot, h);
  return r.qdot;
}

void Arm::hold(double h) {
  Impl& a = *impl_;
  const Eigen::VectorXd amax = a.max_accel();
  Eigen::VectorXd v = a.qdot_cmd;
  for (Eigen::Index j = 0; j < v.size(); ++j) {
    const double dv = std::min(std::abs(v(j)), amax(j) * h);
    v(j) -= std::copysign(dv, v(j));
  }
  a.commanded = false;
  a.last.blocking_joint = -1;
  a.last.scale = 1.0;
  a.drive(v, h);
}

void Arm::after_step(double h) {
  Impl& a = *impl_;
  if (!a.fault.empty()) return;
  // Collision of a link (not the one turning on the base) with the table or another static body.
  btDispatcher* dispatcher = a.bullet->getDispatcher();
  for (int i = 0; i < dispatcher->getNumManifolds() && a.fault.empty(); ++i) {
    const btPersistentManifold* manifold = dispatcher->getManifoldByIndexInternal(i);
    for (std::size_t c = 0; c < a.colliders.size(); ++c) {
      const btCollisionObject* ours = a.colliders[c].get();
      const btCollisionObject* other = nullptr;
      if (manifold->getBody0() == ours) other = manifold->getBody1();
      if (manifold->getBody1() == ours) other = manifold->getBody0();
      if (other == nullptr) continue;
      if (const auto* link = btMultiBodyLinkCollider::upcast(other); link != nullptr) {
        for (int p = 0; p < manifold->getNumContacts(); ++p)
          if (manifold->getContactPoint(p).getDistance() < 0.0005F) {
            a.fault = "self-collision: " + a.model.links[static_cast<std::size_t>(a.collider_link[c])].name + " and " +
                      a.model.links[static_cast<std::size_t>(link->m_link + 1)].name;
            break;
          }
        if (!a.fault.empty()) break;
        continue;
      }
      if (!other->isStaticObject() || other->isKinematicObject()) continue;
      if (a.collider_link[c] <= 1) continue;  // the first link turns on the base, at the table top
      for (int p = 0; p < manifold->getNumContacts(); ++p)
        if (manifold->getContactPoint(p).getDistance() < 0.0005F) {
          a.fault = "collision with the table: " + a.model.links[static_cast<std::size_t>(a.collider_link[c])].name;
          break;
        }
    }
  }
  if (!a.fault.empty()) return;
  const Eigen::Vector3d p_measured = (a.X_WB * robot::tool_pose(a.model, a.measured_q(), a.X_FT)).translation();
  const double tracking = (p_measured - (a.X_WB * robot::tool_pose(a.model, a.q_des, a.X_FT)).translation()).norm();
  a.max_tracking = std::max(a.max_tracking, tracking);
  char track[160];
  if (tracking > a.options.tracking_fault) {
    const Eigen::VectorXd lag = a.q_des - a.measured_q();
    Eigen::Index worst = 0;
    lag.cwiseAbs().maxCoeff(&worst);
    std::snprintf(track, sizeof track,
                  "tracking: the arm is %.1f mm from its commanded pose (%s lags %.2f deg: blocked or overloaded)",
                  1e3 * tracking, a.model.joint_names()[static_cast<std::size_t>(worst)].c_str(), deg(lag(worst)));
    a.fault = track;
    return;
  }
  const Resolution& r = a.last;
  if (a.commanded && r.sigma_min < a.options.singular_fault) {
    a.singular_time += h;
  } else {
    a.singular_time = 0.0;
  }
  if (a.commanded && r.blocking_joint >= 0 && r.scale < 0.05) {
    a.blocked_time += h;
  } else {
    a.blocked_time = 0.0;
  }
  char buf[240];
  if (a.singular_time >= a.options.fault_time) {
    std::snprintf(buf, sizeof buf,
                  "singularity: smallest singular value of the arm's Jacobian %.4f (manipulability %.2g) for %.1f s",
                  r.sigma_min, r.manipulability, a.singular_time);
    a.fault = buf;
  } else if (a.blocked_time >= a.options.fault_time) {
    const auto j = static_cast<std::size_t>(r.blocking_joint);
    const Eigen::VectorXd q = a.measured_q();
    const double lo = a.model.lower_limits()(r.blocking_joint), hi = a.model.upper_limits()(r.blocking_joint);
    const double qj = q(r.blocking_joint);
    std::snprintf(buf, sizeof buf, "joint limit: %s at %.1f deg (limit %.1f deg) blocks the motion",
                  a.model.joint_names()[j].c_str(), deg(qj), deg(std::abs(qj - lo) < std::abs(qj - hi) ? lo : hi));
    a.fault = buf;
  }
}

const std::string& Arm::fault() const { return impl_->fault; }
const Resolution& Arm::last_resolution() const { return impl_->last; }

std::vector<sim::DrawItem> Arm::draw_items() const {
  const Impl& a = *impl_;
  const auto X = link_poses(a.model, a.measured_q());
  std::vector<sim::DrawItem> out;
  out.reserve(a.visuals.size());
  for (const auto& v : a.visuals) out.push_back({v.model, a.X_WB * X[static_cast<std::size_t>(v.link)] * v.X_LS});
  return out;
}

std::vector<btCollisionObject*> Arm::colliders() const {
  std::vector<btCollisionObject*> out;
  for (const auto& p : impl_->proxies) out.push_back(p.get());
  return out;
}

void Arm::step(double h) {
  Impl& a = *impl_;
  if (!(h > 0.0) || !std::isfinite(h)) throw RobotError(a.model.label() + ": time step must be > 0");
  a.bullet->stepSimulation(static_cast<btScalar>(h), 0);
  a.place_proxies();
  after_step(h);
}

}  // namespace siftservo::robot
