// The parallel-jaw gripper: a kinematic palm that follows a commanded camera twist (or a
// straight-line palm motion) under speed and acceleration limits, and two dynamic fingers on
// prismatic joints driven by force-limited motors, all as Bullet bodies in a sim::World.
//
// Frames (pinned by tests):
//  - Palm P: origin at the centre of the palm box; +z is the approach direction (the fingers
//    stick out of the palm face z = palm_size.z / 2 along +z); the jaws open and close along x
//    (finger "a" at +x, finger "b" at -x); y completes the right-handed frame.
//  - Camera C (OpenCV: X right, Y down, Z forward), mounted by X_PC. The default puts the optical
//    centre on the palm face, optical axis = palm +z, camera X = palm x, camera Y = palm y, so
//    that with the fingers open (pads 130 mm apart) they stay outside a 320x240 image with a
//    focal length of 300 px (half field of view 28 deg < 33 deg to the pads' inner edge).
//  - Flange F of an arm (robot::Arm's last link, z out of the flange): the palm is mounted at
//    X_FP (default: palm centre half a palm thickness out along the flange's z, axes aligned).
//
// Two ways to carry the palm: floating (a kinematic body integrated from the limited twist, the
// rig of the evaluation) or mounted on an arm (robot::Arm), whose joints realise the same
// limited twist through the arm's Jacobian each physics step; the palm then follows the
// flange, and the arm's faults (table collision, joint limit, singularity) are reported by
// fault().
//
// Deterministic: the same world, description and sequence of calls give the same poses bit for
// bit. Call Gripper::step instead of World::step while the gripper exists: it updates the
// kinematic palm and the finger motors before every fixed physics step.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "siftservo/robot/arm.hpp"
#include "siftservo/servo/types.hpp"
#include "siftservo/sim/renderer.hpp"
#include "siftservo/sim/world.hpp"

namespace siftservo::grasp {

/// Camera mount used by GripperDescription by default: camera on the palm face, looking along
/// the fingers (see the header notes). palm_thickness: palm_size.z [m].
[[nodiscard]] Eigen::Isometry3d default_camera_mount(double palm_thickness = 0.02);

/// Palm mount on an arm's flange used by GripperDescription by default: the palm's centre half a
/// palm thickness out along the flange's z, axes aligned.
[[nodiscard]] Eigen::Isometry3d default_palm_mount(double palm_thickness = 0.02);

/// Geometry, motor and limit settings of the gripper. validate() throws sim::SimError naming the
/// offending value; the Gripper constructor calls it.
struct GripperDescription {
  Eigen::Vector3d palm_size{0.09, 0.05, 0.02};  ///< palm box (x, y, z) [m]
  double finger_length = 0.10;                  ///< along palm z, from the palm face [m]
  double finger_thickness = 0.012;              ///< along palm x (the jaw direction) [m]
  double finger_width = 0.025;                  ///< along palm y [m]
  double max_opening = 0.13;                    ///< [m] between the finger pads, fully open
  double finger_force = 40.0;                   ///< [N] motor force limit per finger
  double finger_speed = 0.15;                   ///< [m/s] finger motor target speed (each finger)
  /// [kg] per finger, with its carriage. Not lighter than the objects: with 0.05 kg fingers the
  /// sequential-impulse solver lets a squeezed 0.4 kg can slide down the pads (measured, see
  /// docs/grasp.md).
  double finger_mass = 0.5;
  double finger_friction = 1.5;    ///< Coulomb coefficient of the finger pads
  double max_linear_speed = 0.15;  ///< [m/s] palm (camera) translation speed limit
  double max_angular_speed = 1.5;  ///< [rad/s] palm rotation speed limit
  double max_linear_accel = 1.0;   ///< [m/s^2]
  double max_angular_accel = 8.0;  ///< [rad/s^2]
  /// Camera mount in the palm frame (X_WC = X_WP * X_PC).
  Eigen::Isometry3d X_PC = default_camera_mount(0.02);
  /// Palm on an arm's flange (X_WP = X_WF * X_FP); unused by a floating palm.
  Eigen::Isometry3d X_FP = default_palm_mount(0.02);
  /// Solver iterations of the dynamics world (the gripper raises Bullet's default of 10).
  int solver_iterations = 50;

  void validate() const;
};

/// An arm to carry the gripper: its description, base pose in the world and start joints.
struct ArmMount {
  robot::RobotModel model;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  Eigen::VectorXd q0;
  robot::ArmOptions options{};
};

/// The gripper in a world. Not copyable; removes its bodies and constraints from the world in
/// its destructor (the world must outlive it).
class Gripper {
 public:
  /// Adds the palm (kinematic) and the fingers (dynamic, fully open) to `world` with the palm at
  /// X_WP. Throws sim::SimError for a bad description or pose.
  Gripper(sim::World& world, const GripperDescription& description, const Eigen::Isometry3d& X_WP);
  /// The gripper on an arm built by `world` (robot::Arm) at mount.q0; the palm
  /// starts at the flange pose times X_FP. Throws sim::SimError (robot::RobotError) for a bad
  /// description, mount or start.
  Gripper(sim::World& world, const GripperDescription& description, const ArmMount& mount);
  ~Gripper();
  Gripper(const Gripper&) = delete;
  Gripper& operator=(const Gripper&) = delete;

  /// Commands a camera twist (T_x, T_y, T_z [m/s], omega_x, omega_y, omega_z [rad/s]) in the
  /// camera frame C; held until changed. The palm reaches it under the speed and acceleration
  /// limits (the linear and angular parts are each scaled down as a vector, keeping direction).
  /// A non-finite twist is rejected (sim::SimError). Cancels a palm motion.
  void command_camera_twist(const servo::Vector6d& twist_C);
  /// Continuous mode on an arm: the twist is resolved into joint velocities once, now, and those
  /// are held (under the joint limits) until the next command; a floating palm holds the twist.
  void command_camera_twist_held(const servo::Vector6d& twist_C);
  /// Moves the palm along a straight line (translation) and a slerp (rotation) to X_WP_goal,
  /// at most `speed` [m/s] (and the speed limits), with the acceleration limits, stopping at the
  /// goal. For approach, lift and place: the arm's own motion, not a teleport.
  void command_palm_motion(const Eigen::Isometry3d& X_WP_goal, double speed);
  /// Decelerates to zero twist under the acceleration limits.
  void stop();
  /// True when the palm is at the goal of the last command_palm_motion (and at rest), or at rest
  /// after stop(); false while a twist is commanded. At rest: relative to the carrier frame.
  [[nodiscard]] bool motion_done() const;

  /// Every command from now on is relative to a frame translating at v_W [m/s] (world): a
  /// camera twist, a stop and a palm motion's goal all move with it (a target on a conveyor:
  /// servo, hold still, approach and close on the move). Zero (the default) is a still frame;
  /// the change of velocity is under the acceleration limits. A non-finite v_W is rejected.
  void set_carrier_velocity(const Eigen::Vector3d& v_W);
  [[nodiscard]] Eigen::Vector3d carrier_velocity() const;

  /// Drives both fingers outwards to the open width (max_opening unless set_open_width chose less).
  void open();
  /// The width [m] open() drives the pads to: a pre-shape a little wider than the object, so that
  /// the fingers' descent into clutter does not sweep its neighbours. Clamped to
  /// [finger_thickness, max_opening]; takes effect at the next open(). Non-finite is rejected.
  void set_open_width(double width);
  [[nodiscard]] double open_width() const;
  /// Drives both fingers inwards until they meet or an object blocks them.
  void close();
  /// True when the finger motion has finished (at the joint limit) or is blocked by an object
  /// (fingers at rest for a few steps).
  [[nodiscard]] bool fingers_settled() const;
  /// Current distance between the finger pads [m].
  [[nodiscard]] double opening() const;

  /// Advances the world by `duration` [s] in whole fixed steps (at least one when > 0), updating
  /// the palm and the finger motors every step.
  void step(double duration);
  /// Advances by exactly n fixed steps.
  void step_n(int n);

  /// Palm pose X_WP.
  [[nodiscard]] Eigen::Isometry3d palm_pose() const;
  /// Camera pose X_WC = X_WP * X_PC.
  [[nodiscard]] Eigen::Isometry3d camera_pose() const;
  /// Current palm twist in the camera frame C (what the limits let through), as for
  /// command_camera_twist.
  [[nodiscard]] servo::Vector6d camera_twist() const;
  /// Poses of the two fingers (finger "a" at +x, "b" at -x), box centres in the world.
  [[nodiscard]] Eigen::Isometry3d finger_pose(int index) const;
  /// Palm and fingers as box meshes for the renderer.
  [[nodiscard]] std::vector<sim::DrawItem> draw_items() const;
  /// True when both fingers touch the named world object (Bullet contact points with a
  /// penetration below 2 mm); false for an unknown name.
  [[nodiscard]] bool in_contact_with(const std::string& object_name) const;

  [[nodiscard]] const GripperDescription& description() const;
  /// The arm carrying the palm, or nullptr for a floating palm.
  [[nodiscard]] const robot::Arm* arm() const;
  /// Why the arm cannot go on (robot::Arm::fault), empty while none or for a floating palm.
  [[nodiscard]] std::string fault() const;

 private:
  void build(sim::World& world, const GripperDescription& description, const Eigen::Isometry3d& X_WP);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace siftservo::grasp
