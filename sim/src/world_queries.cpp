// World queries over Bullet's collision state: what rests on an object (the contact graph), the
// first body on a ray, and which bodies a box would overlap (a gripper's fingers before they
// move there).
#include <BulletCollision/CollisionDispatch/btCollisionWorld.h>

#include <algorithm>

#include "siftservo/sim/world.hpp"
#include "world_impl.hpp"

namespace siftservo::sim {

namespace {

btVector3 to_bt(const Eigen::Vector3d& v) {
  return {static_cast<btScalar>(v.x()), static_cast<btScalar>(v.y()), static_cast<btScalar>(v.z())};
}

}  // namespace

std::vector<std::string> World::resting_on(const std::string& name) const {
  Impl& w = *impl_;
  const Impl::Body* self = w.find(name);
  if (self == nullptr || !self->body || self->occluder != nullptr)
    throw SimError("world: no dynamic object named '" + name + "'");
  constexpr btScalar kUp = 0.3F;  // sin(17.5 deg): the normal's least upward part
  std::vector<std::string> out;
  btDispatcher& dispatcher = *w.world->getDispatcher();
  for (int i = 0; i < dispatcher.getNumManifolds(); ++i) {
    const btPersistentManifold& m = *dispatcher.getManifoldByIndexInternal(i);
    const bool first = m.getBody0() == self->body.get();
    if (!first && m.getBody1() != self->body.get()) continue;
    const btCollisionObject* other = first ? m.getBody1() : m.getBody0();
    const Impl::Body* o = nullptr;
    for (const Impl::Body& b : w.objects)
      if (b.body.get() == other) o = &b;
    if (o == nullptr) continue;  // the table, walls, occluders, the gripper
    for (int k = 0; k < m.getNumContacts(); ++k) {
      const btManifoldPoint& p = m.getContactPoint(k);
      if (p.getDistance() > 0.002F) continue;
      // m_normalWorldOnB points from body 1 to body 0: from `name` to the other when `name` is
      // body 1.
      const btScalar up = first ? -p.m_normalWorldOnB.z() : p.m_normalWorldOnB.z();
      if (up > kUp) {
        if (std::find(out.begin(), out.end(), o->name) == out.end()) out.push_back(o->name);
        break;
      }
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::optional<std::string> World::ray_hit(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const {
  if (!from.allFinite() || !to.allFinite()) throw SimError("World::ray_hit: the segment is not finite");
  Impl& w = *impl_;
  btCollisionWorld::ClosestRayResultCallback hit(to_bt(from), to_bt(to));
  w.world->rayTest(to_bt(from), to_bt(to), hit);
  if (!hit.hasHit()) return std::nullopt;
  return w.name_of(hit.m_collisionObject);
}

std::vector<std::string> World::ray_hits(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const {
  if (!from.allFinite() || !to.allFinite()) throw SimError("World::ray_hits: the segment is not finite");
  Impl& w = *impl_;
  btCollisionWorld::AllHitsRayResultCallback hits(to_bt(from), to_bt(to));
  w.world->rayTest(to_bt(from), to_bt(to), hits);
  std::vector<std::pair<btScalar, std::string>> found;
  for (int i = 0; i < hits.m_collisionObjects.size(); ++i) {
    std::string name = w.name_of(hits.m_collisionObjects[i]);
    if (!name.empty()) found.emplace_back(hits.m_hitFractions[i], std::move(name));
  }
  std::stable_sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::string> out;
  for (auto& [fraction, name] : found)
    if (std::find(out.begin(), out.end(), name) == out.end()) out.push_back(std::move(name));
  return out;
}

std::vector<std::string> World::box_overlaps(const Eigen::Isometry3d& X_WB, const Eigen::Vector3d& half_extents,
                                             const std::vector<std::string>& ignore) const {
  check_pose(X_WB, "World::box_overlaps");
  if (!half_extents.allFinite() || half_extents.minCoeff() <= 0.0)
    throw SimError("World::box_overlaps: half extents must be finite and > 0");
  Impl& w = *impl_;
  btBoxShape shape(to_bt(half_extents));
  shape.setMargin(0.0F);
  btCollisionObject probe;
  probe.setCollisionShape(&shape);
  probe.setWorldTransform(to_bullet(X_WB));
  struct Collect : btCollisionWorld::ContactResultCallback {
    std::vector<const btCollisionObject*> hits;
    btScalar addSingleResult(btManifoldPoint& p, const btCollisionObjectWrapper* a, int /*part0*/, int /*index0*/,
                             const btCollisionObjectWrapper* b, int /*part1*/, int /*index1*/) override {
      if (p.getDistance() < -0.0005F) hits.push_back(a->getCollisionObject()), hits.push_back(b->getCollisionObject());
      return 0.0F;
    }
  } collect;
  w.world->contactTest(&probe, collect);
  std::vector<std::string> out;
  for (const btCollisionObject* o : collect.hits) {
    if (o == &probe) continue;
    const std::string name = w.name_of(o);
    if (name.empty() || std::find(ignore.begin(), ignore.end(), name) != ignore.end()) continue;
    if (std::find(out.begin(), out.end(), name) == out.end()) out.push_back(name);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace siftservo::sim
