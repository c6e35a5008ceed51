// Kinematics of a serial arm (double precision, no Bullet): forward kinematics, the geometric
// Jacobian of a tool frame, the twist-to-joint-velocity mapping (damped least squares with
// joint-limit avoidance in the null space, under joint velocity, acceleration and position
// limits) and inverse kinematics.
//
// Twists here are [v; omega] in the BASE frame, v the velocity of the tool frame's origin.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "siftservo/robot/model.hpp"

namespace siftservo::robot {

using Vector6d = Eigen::Matrix<double, 6, 1>;

/// Pose of every link frame in the base frame at joint positions q (one per moving joint):
/// links.size() poses, the base's is the identity. Throws RobotError for a q of the wrong size
/// or not finite.
[[nodiscard]] std::vector<Eigen::Isometry3d> link_poses(const RobotModel& model, const Eigen::VectorXd& q);
/// Tool frame in the base frame: the last link's pose times X_FT (tool in flange).
[[nodiscard]] Eigen::Isometry3d tool_pose(const RobotModel& model, const Eigen::VectorXd& q,
                                          const Eigen::Isometry3d& X_FT = Eigen::Isometry3d::Identity());
/// Geometric Jacobian of the tool frame, 6 x dofs, base frame: [v_tool; omega] = J qdot.
[[nodiscard]] Eigen::MatrixXd tool_jacobian(const RobotModel& model, const Eigen::VectorXd& q,
                                            const Eigen::Isometry3d& X_FT = Eigen::Isometry3d::Identity());
/// Yoshikawa's manipulability: sqrt(det(J J^T)) for 6 or more joints, sqrt(det(J^T J)) for fewer.
[[nodiscard]] double manipulability(const Eigen::MatrixXd& J);

struct ResolveOptions {
  /// Damping starts when the smallest singular value of J falls below this [m or rad per rad]
  /// and grows to max_damping at zero (Maciejewski and Klein's variable damping).
  double singular_threshold = 0.04;
  double max_damping = 0.04;
  /// Joint-limit avoidance: a null-space motion pushes joints inside this margin of a limit
  /// back toward the middle (gain in rad/s per unit of the normalised cost's gradient).
  double limit_margin = 0.17;  ///< [rad] (about 10 deg)
  double limit_gain = 0.5;
  /// [rad/s^2] per joint; empty: 4 rad/s^2 for every joint.
  Eigen::VectorXd max_acceleration;
};

/// One resolved step.
struct Resolution {
  Eigen::VectorXd qdot;    ///< [rad/s] to command
  double sigma_min = 0.0;  ///< smallest singular value of J
  double manipulability = 0.0;
  double scale = 1.0;        ///< share of the damped solution that the limits let through
  int blocking_joint = -1;   ///< the joint whose position limit scaled the motion down, -1: none
  double twist_error = 0.0;  ///< |J qdot - twist| (m/s and rad/s mixed: for diagnostics)
};

struct JointLimitResult {
  Eigen::VectorXd qdot;
  double scale = 1.0;       ///< common scale the velocity limits and braking distances allowed
  int blocking_joint = -1;  ///< the joint whose position limit set the scale, -1: none
};

/// Joint velocity limits on a desired qdot at q, one step of h after qdot_prev: one common
/// scale for the velocity limits and the braking distance to the position limits (keeping the
/// direction), then the acceleration limits (max_acceleration per joint [rad/s^2]; empty: 4),
/// then a hard stop at the position limits within the step.
[[nodiscard]] JointLimitResult limit_joint_velocity(const RobotModel& model, const Eigen::VectorXd& q,
                                                    const Eigen::VectorXd& qdot_des, const Eigen::VectorXd& qdot_prev,
                                                    double h, const Eigen::VectorXd& max_acceleration);

/// The joint velocity for a desired tool twist (base frame) at q, one physics step of h seconds
/// after qdot_prev: damped least squares, null-space joint-limit avoidance (it acts where the
/// arm has more joints than the twist constrains, or near a singularity), then one common
/// scale for the velocity limits and the braking distance to the position limits (keeping the
/// direction of the motion), the acceleration limits, and a hard stop at the position limits.
[[nodiscard]] Resolution resolve_twist(const RobotModel& model, const Eigen::VectorXd& q, const Eigen::MatrixXd& J,
                                       const Vector6d& twist, const Eigen::VectorXd& qdot_prev, double h,
                                       const ResolveOptions& options = {});

/// The 6-vector error [p_goal - p; rotation vector of R_goal R^T] of a pose to a goal (base).
[[nodiscard]] Vector6d pose_error(const Eigen::Isometry3d& X, const Eigen::Isometry3d& X_goal);

struct IkOptions {
  double position_tolerance = 1e-4;  ///< [m]
  double rotation_tolerance = 1e-3;  ///< [rad]
  bool position_only = false;        ///< ignore the orientation (reach checks)
  /// Weight of the orientation rows against the position rows [m per rad]; below 1 the solver
  /// gives the position priority (an arm with fewer than six joints reaching its nearest pose).
  double rotation_weight = 1.0;
  int max_iterations = 300;
  /// Start points tried in order, after the model's home and before a spread over the joint
  /// ranges; the solution closest to the first seed (or the home) among those that converge wins.
  std::vector<Eigen::VectorXd> seeds;
  /// A solution must keep every link frame after the first moving link, and the tool, at least
  /// this high in the base frame's z [m] (above the table the base stands on).
  double min_link_z = 0.02;
};

struct IkResult {
  Eigen::VectorXd q;
  double position_error = 0.0;  ///< [m] of the best solution found
  double rotation_error = 0.0;  ///< [rad]
  bool converged = false;
};

/// Inverse kinematics of the tool frame within the joint limits (Levenberg-Marquardt from each
/// seed). Deterministic.
[[nodiscard]] IkResult solve_ik(const RobotModel& model, const Eigen::Isometry3d& X_BT_goal,
                                const Eigen::Isometry3d& X_FT, const IkOptions& options = {});

/// Why a tool pose cannot be reached, or empty: "out of reach by 84 mm" (no joint
/// configuration brings the tool origin there), "out of reach in this orientation: 62 mm and
/// 0.5 deg off" (the position alone can be reached), or "orientation not reachable: 12.3 deg
/// off" (a 5-DOF arm). `seeds` as IkOptions::seeds; `q` receives the solution when reachable.
/// With max_rotation_off > 0 an arm may settle for the nearest orientation within that angle
/// [rad] at the exact position (a 5-DOF arm's start pose).
[[nodiscard]] std::string reach_problem(const RobotModel& model, const Eigen::Isometry3d& X_BT_goal,
                                        const Eigen::Isometry3d& X_FT, const std::vector<Eigen::VectorXd>& seeds,
                                        Eigen::VectorXd* q = nullptr, double max_rotation_off = 0.0);

/// The twist direction (unit 6-vector [v; omega] in J's frame) that an arm with fewer than 6
/// joints cannot produce: the left singular vector of J with no joint motion behind it; zero for
/// 6 or more joints.
[[nodiscard]] Vector6d uncontrollable_twist(const Eigen::MatrixXd& J);

}  // namespace siftservo::robot
