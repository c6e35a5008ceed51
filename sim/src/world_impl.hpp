// World::Impl, the state behind sim::World, shared by world.cpp (construction, stepping) and
// world_queries.cpp (contacts, rays and overlap tests). Private to sim.
#pragma once

#include <btBulletDynamicsCommon.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "siftservo/sim/bullet_access.hpp"
#include "siftservo/sim/world.hpp"

namespace siftservo::sim {

struct World::Impl {
  struct Body {
    std::string name;
    std::shared_ptr<const Model> model;
    std::unique_ptr<btCollisionShape> shape;
    std::unique_ptr<btDefaultMotionState> motion;
    std::unique_ptr<btRigidBody> body;
    const OccluderDescription* occluder = nullptr;  // scripted bodies
    std::optional<double> started;                  // triggered scripts: when the trigger fired
  };

  WorldDescription description;
  // Order matters: the dynamics world is destroyed before its dispatcher, broadphase, solver.
  std::unique_ptr<btDefaultCollisionConfiguration> configuration;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btBroadphaseInterface> broadphase;
  std::unique_ptr<btSequentialImpulseConstraintSolver> solver;
  std::unique_ptr<btDiscreteDynamicsWorld> world;
  Body table;
  std::vector<Body> objects;
  std::vector<Body> occluders;   // all scripted ones; body null when visual-only
  std::vector<Body> tray_walls;  // WorldDescription::trays, four static walls each
  std::shared_ptr<const Model> table_model;
  // The conveyor (WorldDescription::conveyor): the belt, and the stop at its end.
  Body belt, belt_stop;
  Eigen::Isometry3d X_W_belt = Eigen::Isometry3d::Identity(), X_W_stop = Eigen::Isometry3d::Identity();
  std::shared_ptr<const Model> slat_model;  // drawn across the belt, moving with its surface
  double belt_travel = 0.0;                 // [m] the surface's travel along the belt's x
  long long steps = 0;
  std::string mount_body = "world";
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();

  ~Impl() {
    if (!world) return;
    for (Body* b : all_bodies())
      if (b->body) world->removeRigidBody(b->body.get());
  }

  std::vector<Body*> all_bodies() {
    std::vector<Body*> out{&table};
    for (Body& b : objects) out.push_back(&b);
    for (Body& b : occluders) out.push_back(&b);
    out.push_back(&belt);
    out.push_back(&belt_stop);
    for (Body& b : tray_walls) out.push_back(&b);
    return out;
  }

  /// The name of the body behind a collision object ("" for one the world does not own).
  std::string name_of(const btCollisionObject* o) {
    for (const Body* b : all_bodies())
      if (b->body && b->body.get() == o) return b->name;
    return "";
  }

  [[nodiscard]] double time() const { return static_cast<double>(steps) * description.time_step; }

  const Body* find(const std::string& name) const {
    for (const Body& b : objects)
      if (b.name == name) return &b;
    for (const Body& b : occluders)
      if (b.name == name) return &b;
    return nullptr;
  }

  // Pose of a scripted body's script at simulated time t (triggered scripts wait at their first
  // keyframe, then count from the trigger).
  static Eigen::Isometry3d script_pose(const Body& b, double t) {
    const std::vector<Keyframe>& k = b.occluder->keyframes;
    if (b.occluder->trigger.empty()) return occluder_pose_at(k, t);
    return b.started ? occluder_pose_at(k, t - *b.started) : k.front().X_WO;
  }

  Eigen::Isometry3d pose_of(const Body& b) const {
    if (b.occluder != nullptr && !b.body) return script_pose(b, time());
    btTransform T;
    b.motion->getWorldTransform(T);
    return from_bullet(T);
  }
};

}  // namespace siftservo::sim
