// An arm by a sim::World: a fixed-base Bullet btMultiBody (Featherstone) built from a
// RobotModel, with a velocity/position motor and a limit constraint per joint, link colliders
// that touch the table (neighbouring links do not collide with each other), and the
// twist-to-joint mapping of kinematics.hpp on its measured joint positions.
//
// The multibody lives in a dynamics world of its own (with copies of the sim::World's static
// bodies), stepped by step(): Bullet's multibody solver softens the rigid contacts of a world
// it shares (a held box slips out of the gripper), so the links appear in the sim::World as
// kinematic bodies that push the objects. Objects do not load the arm. Per physics step: command
// (command_tool_twist, command_joint_velocity or hold), step(h), then step the sim::World.
// Deterministic.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "siftservo/robot/kinematics.hpp"
#include "siftservo/robot/model.hpp"
#include "siftservo/sim/renderer.hpp"
#include "siftservo/sim/world.hpp"

class btCollisionObject;

namespace siftservo::robot {

struct ArmOptions {
  ResolveOptions resolve{};
  /// Share of the joint position error (to the integrated command) the motors remove per step.
  double motor_position_gain = 0.2;
  /// Singularity: the smallest singular value of the tool Jacobian below this while a motion is
  /// commanded, for fault_time seconds -> fault "singularity".
  double singular_fault = 0.004;
  /// A joint limit that holds the commanded motion below 5 % of itself for fault_time seconds
  /// -> fault "joint limit".
  double fault_time = 0.5;  ///< [s]
  /// The measured tool position this far from the commanded one -> fault "tracking" [m].
  double tracking_fault = 0.01;
  void validate() const;
};

class Arm {
 public:
  /// Builds the arm by `world` with its base at X_WB and the joints at q0 (within the limits).
  /// X_FT: the tool frame on the flange (the gripper's palm), the frame command_tool_twist and
  /// tool_pose speak of. Throws RobotError for a q0 of the wrong size, outside the limits or
  /// not finite, a bad pose or options. The world's static bodies must be in place (the table).
  Arm(sim::World& world, RobotModel model, const Eigen::Isometry3d& X_WB, const Eigen::VectorXd& q0,
      const Eigen::Isometry3d& X_FT, const ArmOptions& options = {});
  ~Arm();
  Arm(const Arm&) = delete;
  Arm& operator=(const Arm&) = delete;

  [[nodiscard]] const RobotModel& model() const;
  [[nodiscard]] Eigen::Isometry3d base_pose() const;
  [[nodiscard]] Eigen::Isometry3d tool_in_flange() const;
  /// Measured joint positions [rad] and velocities [rad/s] (from Bullet).
  [[nodiscard]] Eigen::VectorXd q() const;
  [[nodiscard]] Eigen::VectorXd qdot() const;
  /// The joint velocity last commanded.
  [[nodiscard]] Eigen::VectorXd commanded_qdot() const;
  /// Tool pose in the world from the measured joints.
  [[nodiscard]] Eigen::Isometry3d tool_pose() const;
  /// Tool pose after one more step of h seconds at the commanded joint velocity.
  [[nodiscard]] Eigen::Isometry3d predicted_tool_pose(double h) const;
  /// Tool pose at the joint motors' position targets (the commanded joints, integrated from the
  /// commanded velocities): smooth, where the measured pose carries the motors' small tracking
  /// ripple. The gripper's palm follows this one.
  [[nodiscard]] Eigen::Isometry3d commanded_tool_pose() const;
  /// Largest distance [m] between the measured and the commanded tool position so far.
  [[nodiscard]] double tracking_error() const;
  /// Tool Jacobian in the world frame at the measured joints ([v_tool; omega] = J qdot).
  [[nodiscard]] Eigen::MatrixXd jacobian_world() const;
  /// Link frames in the world as Bullet has them (the multibody's own forward kinematics).
  [[nodiscard]] std::vector<Eigen::Isometry3d> bullet_link_poses() const;

  /// Resolves a tool twist (world frame, [v of the tool origin; omega]) into joint velocities
  /// for the next step of h seconds and drives the motors. A non-finite twist throws.
  Resolution command_tool_twist(const Vector6d& twist_W, double h);
  /// Commands given joint velocities directly (continuous mode holds them between control
  /// steps); they are still limited (velocity, acceleration, position). Returns what is driven.
  Eigen::VectorXd command_joint_velocity(const Eigen::VectorXd& qdot, double h);
  /// Brakes to rest under the acceleration limits.
  void hold(double h);
  /// Advances the arm's own world by one step of h [s] (the sim::World's step), moves the link
  /// bodies in the sim::World and checks contacts and the fault timers.
  void step(double h);
  /// Why the arm cannot go on ("collision with the table: link3", "joint limit: elbow at
  /// 179.8 deg", "singularity: ..."), empty while none. Sticky.
  [[nodiscard]] const std::string& fault() const;
  /// The latest resolution (manipulability, limits).
  [[nodiscard]] const Resolution& last_resolution() const;

  /// Link shapes for the renderer.
  [[nodiscard]] std::vector<sim::DrawItem> draw_items() const;
  /// The links' kinematic bodies in the sim::World (for the gripper's ignore lists).
  [[nodiscard]] std::vector<btCollisionObject*> colliders() const;

 private:
  void after_step(double h);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace siftservo::robot
