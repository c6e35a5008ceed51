// A serial arm read from a URDF file: links with masses, inertias and primitive shapes, and the
// joints between them (revolute, continuous or fixed), ordered from the base to the flange.
//
// Frames (pinned by tests): link k's frame is the child frame of the joint that carries it; the
// joint rotates it about `axis` (in that frame) after the fixed `X_PJ` from the parent link
// frame, as URDF defines: X_parent_child(q) = X_PJ * Rot(axis, q). The last link is the flange
// (URDF `tool0` by convention): the gripper mounts on it with z pointing out of the flange.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "siftservo/sim/types.hpp"

namespace siftservo::robot {

/// A robot description that cannot be used; the message starts with the file.
class RobotError : public sim::SimError {
 public:
  using sim::SimError::SimError;
};

/// A primitive of a link's visual or collision geometry, in the link frame.
struct Shape {
  enum class Kind { kBox, kCylinder, kSphere };
  Kind kind = Kind::kBox;
  /// Box: full size x, y, z; cylinder: (radius, radius, length) along its z; sphere: radius in x.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  Eigen::Isometry3d X_LS = Eigen::Isometry3d::Identity();  ///< shape frame in the link frame
  Eigen::Vector3f colour{0.6F, 0.6F, 0.62F};               ///< RGB in [0, 1] (visuals)
};

struct Link {
  std::string name;
  double mass = 0.0;                                       ///< [kg]
  Eigen::Isometry3d X_LI = Eigen::Isometry3d::Identity();  ///< inertial frame (centre of mass)
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();       ///< [kg m^2] about the COM, inertial axes
  std::vector<Shape> visuals;
  std::vector<Shape> collisions;
};

struct Joint {
  std::string name;
  bool fixed = false;
  Eigen::Isometry3d X_PJ = Eigen::Isometry3d::Identity();  ///< joint frame in the parent link
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();         ///< unit, in the joint frame
  double lower = 0.0, upper = 0.0;                         ///< [rad]; continuous joints get +-2 pi... see load
  double max_velocity = 0.0;                               ///< [rad/s]
  double max_effort = 0.0;                                 ///< [N m]
};

/// links[0] is the base; joints[k] connects links[k] to links[k + 1].
struct RobotModel {
  std::string name;
  std::filesystem::path file;
  std::vector<Link> links;
  std::vector<Joint> joints;
  /// A ready configuration: the first seed of inverse kinematics, so that it picks the
  /// elbow-up, flange-down branch of the built-in arms (their own table; the middle of the
  /// ranges, within +-pi, for other files).
  Eigen::VectorXd home;

  /// How messages name the arm: "FILE (arm NAME)" for an arm read from a file, else its name.
  [[nodiscard]] std::string label() const;
  /// Number of moving joints.
  [[nodiscard]] int dofs() const;
  /// Indices into `joints` of the moving ones, in chain order.
  [[nodiscard]] std::vector<int> moving_joints() const;
  /// Names of the moving joints.
  [[nodiscard]] std::vector<std::string> joint_names() const;
  [[nodiscard]] Eigen::VectorXd lower_limits() const;
  [[nodiscard]] Eigen::VectorXd upper_limits() const;
  [[nodiscard]] Eigen::VectorXd velocity_limits() const;
  [[nodiscard]] Eigen::VectorXd effort_limits() const;
};

/// How an untrusted URDF text is read. The text's element nesting is scanned first (a deeper text
/// is refused before any parser sees it); then urdfdom parses it once in a guarded child process
/// (a crash, a hang or an exhausted memory budget there is an error naming the file, not the end
/// of this process), and only a text it parsed there is parsed here.
struct UrdfReadLimits {
  int max_depth = 64;                  ///< element nesting (a URDF is a few levels deep)
  double parse_timeout_s = 10.0;       ///< the guarded parse's wall clock
  std::size_t parse_memory_mib = 512;  ///< the memory the guarded parse may add
  bool guarded = true;                 ///< false: parse in this process only (trusted text)
};

/// Reads a URDF file with urdfdom. Accepted: one serial chain (every link has at most one child),
/// revolute, continuous (limited to +-2 pi) and fixed joints, box / cylinder / sphere geometry;
/// revolute joints need velocity and effort limits > 0 and lower < upper. Throws RobotError
/// "FILE: problem" (urdfdom's own parse messages included).
[[nodiscard]] RobotModel load_urdf(const std::filesystem::path& file, const UrdfReadLimits& limits = {});
/// The same from text; `file` names it in messages.
[[nodiscard]] RobotModel parse_urdf(const std::string& xml, const std::filesystem::path& file,
                                    const UrdfReadLimits& limits = {});

/// The arms committed under assets/robots: "katana5", "arm6".
[[nodiscard]] std::vector<std::string> builtin_robots();
/// The URDF file of a built-in arm: $SIFTSERVO_ROBOTS/NAME.urdf when that variable is set, else
/// the installed PREFIX/share/siftservo/robots when it exists, else the source tree's assets/robots. Throws RobotError
/// for an unknown name (listing the known).
[[nodiscard]] std::filesystem::path builtin_robot_file(const std::string& name);

}  // namespace siftservo::robot
