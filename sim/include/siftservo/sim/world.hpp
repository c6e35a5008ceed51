// The simulated world: Bullet rigid-body dynamics with a static table, dynamic objects,
// scripted occluders and an eye-in-hand camera mounted on a body.
//
// Deterministic: the same description and the same sequence of calls give the same poses bit for
// bit (single-threaded Bullet, fixed step, bodies added in description order).
// Bullet stays behind the pimpl; this header needs only Eigen.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "siftservo/sim/mesh.hpp"
#include "siftservo/sim/renderer.hpp"
#include "siftservo/sim/types.hpp"

class btDiscreteDynamicsWorld;  // bullet_access.hpp

namespace siftservo::sim {

/// Collision geometry of a body, in its model frame O (the mesh origin).
struct CollisionShape {
  enum class Kind {
    kConvexHull,  ///< simplified convex hull of the mesh vertices (default; at most 42 support points)
    kFineHull,    ///< the exact convex hull of the mesh vertices (every extreme vertex kept: wheels, feet)
    kBox,         ///< axis-aligned box: `size` if given, else the mesh bounding box (centred at O)
    kCylinder,    ///< axis along z: `size` (diameter x, -, height z), else from the bounding box
  };
  Kind kind = Kind::kConvexHull;
  std::optional<Eigen::Vector3d> size;  ///< [m]
};

/// A dynamic rigid object. The model frame is used as the body frame; put the model origin at
/// the centre of mass (the generated assets have it at their bounding-box centre).
struct ObjectDescription {
  std::string name;
  std::shared_ptr<const Model> model;  ///< drawn and, for ConvexHull, the collision source
  CollisionShape shape;
  double mass = 0.3;                                       ///< [kg], > 0
  double friction = 0.6;                                   ///< Coulomb coefficient, >= 0
  double restitution = 0.0;                                ///< [0, 1]
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();  ///< initial pose
};

/// A keyframe of a scripted occluder: at time t [s] the body is at X_WO.
struct Keyframe {
  double t = 0.0;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
};

/// A body moved by script: poses interpolated between keyframes (linear translation, slerp),
/// held at the first before its time and at the last after it.
struct OccluderDescription {
  std::string name;
  std::shared_ptr<const Model> model;
  CollisionShape shape{CollisionShape::Kind::kBox, std::nullopt};
  bool colliding = false;           ///< true: kinematic Bullet body that pushes objects; false: only drawn
  std::vector<Keyframe> keyframes;  ///< at least one, times strictly increasing
  /// Empty: keyframe times are simulated times. Otherwise the script waits at its first keyframe
  /// until World::fire(trigger) is first called, and its times count from that moment (an
  /// occluder that arrives when the gripper starts its approach, however long the servo took).
  std::string trigger;
};

/// The static table: a box whose top face is the plane z = top_height.
struct TableDescription {
  Eigen::Vector3d size{1.2, 0.8, 0.03};  ///< [m]
  double top_height = 0.75;              ///< [m], world z of the top face
  Eigen::Vector2d centre_xy{0.0, 0.0};   ///< [m]
  double friction = 0.7;
  std::shared_ptr<const Model> model;  ///< drawn centred on the table box; null: a plain box
};

/// The belt's surface velocity at time t [s]: interpolated linearly between keyframes, held
/// outside them.
struct BeltKeyframe {
  double t = 0.0;
  Eigen::Vector3d velocity_W = Eigen::Vector3d::Zero();  ///< [m/s], world frame, horizontal
};

/// A conveyor: a box standing on the table whose top surface moves, so that what stands on it is
/// carried by friction (Bullet: a kinematic body that stays in place but has the belt's velocity,
/// which the contact solver's friction acts on). Its end is open (objects fall off) or a stop (a
/// wall across the downstream end: objects stay there while the belt slides under them).
struct ConveyorDescription {
  std::string name = "conveyor";
  Eigen::Vector3d size{0.9, 0.2, 0.02};  ///< [m] length (along the belt's x), width, height above the table top
  Eigen::Vector2d centre_xy{0.0, 0.0};   ///< [m]
  double yaw = 0.0;                      ///< [rad] of the belt's x axis about world z
  std::vector<BeltKeyframe> velocity;    ///< at least one, times strictly increasing
  double friction = 0.9;
  bool stop = false;                   ///< a wall across the downstream end (the end the first motion runs to)
  std::shared_ptr<const Model> model;  ///< drawn centred on the belt box; null: a plain dark box
};

/// The belt's velocity at time t from its keyframes (exposed for tests).
[[nodiscard]] Eigen::Vector3d belt_velocity_at(const std::vector<BeltKeyframe>& keyframes, double t);

/// A tray: four static walls standing on the table around a rectangle, so that objects dropped
/// into it stay together (clutter), or a bin that cleared objects are placed in.
struct TrayDescription {
  std::string name = "tray";
  Eigen::Vector2d centre_xy{0.0, 0.0};
  Eigen::Vector2d inner_size{0.32, 0.24};  ///< [m] between the walls, along the tray's x and y
  double yaw = 0.0;                        ///< [rad] of the tray's x axis about world z
  double wall_height = 0.04;               ///< [m] above the table top
  double wall_thickness = 0.01;            ///< [m]
  double friction = 0.6;
  Eigen::Vector3f colour{0.55F, 0.45F, 0.33F};
};

struct WorldDescription {
  double time_step = 1.0 / 240.0;            ///< [s], fixed
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};  ///< [m/s^2]
  TableDescription table;
  std::vector<ObjectDescription> objects;
  std::vector<OccluderDescription> occluders;
  std::optional<ConveyorDescription> conveyor;  ///< none by default
  std::vector<TrayDescription> trays;           ///< none by default
};

/// Pose of an occluder at time t from its keyframes (exposed for tests and renderers).
[[nodiscard]] Eigen::Isometry3d occluder_pose_at(const std::vector<Keyframe>& keyframes, double t);

class World {
 public:
  /// Validates the description (throws SimError naming the object and the value) and builds it.
  explicit World(const WorldDescription& description);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// Advances by `duration` [s] in fixed steps (rounded to whole steps, at least one when > 0).
  void step(double duration);
  /// Advances by exactly n fixed steps.
  void step_n(int n);
  /// Simulated time [s].
  [[nodiscard]] double time() const;
  [[nodiscard]] double time_step() const;

  /// Names of the dynamic objects and occluders, in description order.
  [[nodiscard]] std::vector<std::string> object_names() const;
  [[nodiscard]] std::vector<std::string> occluder_names() const;
  /// Ground-truth pose of a dynamic object or occluder by name; throws SimError if unknown.
  [[nodiscard]] Eigen::Isometry3d pose(const std::string& name) const;
  /// Linear velocity [m/s] of a dynamic object (world frame).
  [[nodiscard]] Eigen::Vector3d linear_velocity(const std::string& name) const;
  /// Table top height [m].
  [[nodiscard]] double table_top_height() const;

  /// The scene has a conveyor (WorldDescription::conveyor).
  [[nodiscard]] bool has_conveyor() const;
  /// The belt's surface velocity now [m/s] (zero without a conveyor).
  [[nodiscard]] Eigen::Vector3d conveyor_velocity() const;
  /// The dynamic object touches the belt's top (Bullet's contact manifolds of the last step).
  [[nodiscard]] bool on_conveyor(const std::string& name) const;
  /// The height [m] of what the object stands on: the belt's top while on_conveyor, else the
  /// table's.
  [[nodiscard]] double support_height(const std::string& name) const;

  /// The dynamic objects whose weight rests on `name`: a contact of the last step between them
  /// whose normal points up from `name` (more than 17 deg above the horizontal), as for one
  /// lying on it or leaning on its edge. Objects that only touch it side by side are not listed.
  [[nodiscard]] std::vector<std::string> resting_on(const std::string& name) const;
  /// The first body on the segment from `from` to `to`: its name (an object, an occluder,
  /// "table", a tray's or the conveyor's name), "" for a body the world does not name (the
  /// gripper's, an arm's), nothing when the segment is free.
  [[nodiscard]] std::optional<std::string> ray_hit(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const;
  /// Every named body on the segment, nearest first, each once (unnamed ones left out).
  [[nodiscard]] std::vector<std::string> ray_hits(const Eigen::Vector3d& from, const Eigen::Vector3d& to) const;
  /// The named bodies a box at X_WB with these half extents [m] would overlap by more than
  /// 0.5 mm (Bullet's contact test), but those in `ignore`; unnamed bodies are left out.
  [[nodiscard]] std::vector<std::string> box_overlaps(const Eigen::Isometry3d& X_WB,
                                                      const Eigen::Vector3d& half_extents,
                                                      const std::vector<std::string>& ignore = {}) const;

  /// Starts the scripts of the occluders whose trigger is `event` and that have not started yet:
  /// their keyframe times count from now. Unknown events do nothing. Returns how many started.
  int fire(const std::string& event);

  /// Places a dynamic object (zero velocity) — e.g. to reset a scenario.
  void set_pose(const std::string& name, const Eigen::Isometry3d& X_WO);

  /// Mounts the camera on a body ("world" for a fixed camera): X_WC = X_WB * X_BC.
  void set_camera_mount(const std::string& body, const Eigen::Isometry3d& X_BC);
  /// Ground-truth camera pose.
  [[nodiscard]] Eigen::Isometry3d camera_pose() const;

  /// Draw items of the table, objects and occluders at the current poses.
  [[nodiscard]] std::vector<DrawItem> draw_items() const;

 private:
  friend btDiscreteDynamicsWorld& bullet_world(World& world);
  void build_conveyor();
  void build_trays();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace siftservo::sim
