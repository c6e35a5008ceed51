#include "siftservo/demo/robot_setup.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

#include "siftservo/demo/teach.hpp"
#include "siftservo/robot/kinematics.hpp"
#include "siftservo/servo/geometry.hpp"

namespace siftservo::demo {

namespace {

std::string where(const Scenario& s) {
  std::string out = s.file.string();
  if (s.robot.line > 0) out.append(":").append(std::to_string(s.robot.line));
  out.append(": episode.robot");
  return out;
}

/// An arm with fewer than six joints starts at the nearest orientation within 5 deg of the
/// scenario's start (its start displacement cannot be arbitrary); the log's task error says
/// where it really started.
double start_rotation_slack(const robot::RobotModel& m) { return m.dofs() < 6 ? 5.0 * std::numbers::pi / 180.0 : 0.0; }

std::vector<Eigen::VectorXd> seeds(const Scenario& s) {
  std::vector<Eigen::VectorXd> out;
  if (s.robot.home) out.push_back(*s.robot.home);
  return out;
}

}  // namespace

Eigen::Isometry3d palm_for_camera(const grasp::GripperDescription& d, const Eigen::Isometry3d& X_WC) {
  return X_WC * d.X_PC.inverse();
}

Eigen::Isometry3d drop_pose(const Scenario& s, std::size_t i) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = servo::rotation_x(std::numbers::pi);
  X.translation() = s.sequencer.drop_xyz + static_cast<double>(i) * s.sequencer.drop_spacing;
  return X;
}

Eigen::Isometry3d robot_base(const Scenario& s, const Eigen::Vector3d& targets_centre) {
  if (s.robot.base) return *s.robot.base;
  const sim::TableDescription& t = s.scene.world.table;
  const bool katana = s.robot.description && s.robot.description->name == "katana5";
  // Beside the targets toward the table's -x edge (on the table), facing +x.
  const double behind = katana ? 0.2 : 0.45;
  const double edge = t.centre_xy.x() - t.size.x() / 2 + 0.06;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(std::max(targets_centre.x() - behind, edge), targets_centre.y(), t.top_height);
  // katana5's ready configuration reaches along its base's +x, arm6's along -x.
  if (!katana) X.linear() = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return X;
}

grasp::GripperDescription gripper_for_robot(const Scenario& s) {
  grasp::GripperDescription d = s.gripper;
  if (!s.robot.is_arm()) return d;
  const bool katana = s.robot.description && s.robot.description->name == "katana5";
  const double yaw = s.robot.palm_yaw.value_or(katana ? std::numbers::pi : 0.0);
  d.X_FP = grasp::default_palm_mount(d.palm_size.z()) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
  return d;
}

grasp::ArmMount arm_mount(const Scenario& s, const Eigen::Vector3d& targets_centre, const Eigen::Isometry3d& X_WP) {
  grasp::ArmMount m;
  m.model = *s.robot.description;
  if (s.robot.home) m.model.home = *s.robot.home;
  m.X_WB = robot_base(s, targets_centre);
  const grasp::GripperDescription d = gripper_for_robot(s);
  if (s.robot.start_joints) {
    m.q0 = *s.robot.start_joints;
    return m;
  }
  Eigen::VectorXd q;
  const std::string why =
      robot::reach_problem(m.model, m.X_WB.inverse() * X_WP, d.X_FP, seeds(s), &q, start_rotation_slack(m.model));
  if (!why.empty()) throw ScenarioError(where(s) + ": the start pose is " + why + " for " + m.model.name);
  m.q0 = q;
  return m;
}

std::vector<std::string> reach_problems(const Scenario& s) {
  std::vector<std::string> out;
  if (!s.robot.is_arm()) return out;
  const auto world = make_teach_world(s);
  const grasp::GripperDescription d = gripper_for_robot(s);
  const robot::RobotModel& model = *s.robot.description;
  robot::RobotModel seeded = model;
  if (s.robot.home) seeded.home = *s.robot.home;
  std::vector<TargetGeometry> geometry;
  for (const TargetSpec& spec : s.targets) geometry.push_back(target_geometry(s, *world, spec));
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const TargetGeometry& g : geometry) centre += g.X_WO.translation() / static_cast<double>(geometry.size());
  const Eigen::Isometry3d X_WB = robot_base(s, centre);
  for (std::size_t i = 0; i < s.targets.size(); ++i) {
    const TargetSpec& spec = s.targets[i];
    const TargetGeometry& g = geometry[i];
    const Eigen::Isometry3d X_BW = X_WB.inverse();
    const Eigen::Isometry3d X_WC_start =
        i == 0 && s.start_camera_pose ? *s.start_camera_pose : g.X_WR * spec.start.pose(s.teach.z_ref);
    Eigen::Isometry3d X_WC_grasp = g.X_WR;
    X_WC_grasp.translation() += g.X_WR.linear().col(2) * g.approach_offset;
    Eigen::Isometry3d X_WP_lift = palm_for_camera(d, X_WC_grasp);
    X_WP_lift.translation().z() += s.sequencer.options.lift_height;
    const std::pair<const char*, Eigen::Isometry3d> poses[] = {
        {"start", palm_for_camera(d, X_WC_start)},
        {"pre-grasp pose", palm_for_camera(d, g.X_WR)},
        {"grasp pose", palm_for_camera(d, X_WC_grasp)},
        {"lift pose", X_WP_lift},
        {"drop pose", drop_pose(s, i)},
    };
    for (const auto& [what, X_WP] : poses) {
      // The first start is where given start joints put the palm: nothing to solve.
      if (s.robot.start_joints && i == 0 && std::string(what) == "start") continue;
      const bool start = std::string(what) == "start";
      const std::string why = robot::reach_problem(seeded, X_BW * X_WP, d.X_FP, seeds(s), nullptr,
                                                   start ? start_rotation_slack(model) : 0.0);
      if (!why.empty()) out.push_back("target " + spec.name + ": " + what + " " + why);
    }
  }
  return out;
}

std::string robot_description(const Scenario& s, const grasp::Gripper& gripper) {
  const robot::Arm* arm = gripper.arm();
  if (arm == nullptr) return "floating palm (no arm)";
  const robot::RobotModel& m = arm->model();
  std::string out = m.name + ", " + std::to_string(m.dofs()) + " joints";
  if (m.dofs() < 6) {
    // The camera twist it cannot make, in the camera frame at the current pose.
    const Eigen::MatrixXd J = arm->jacobian_world();
    const robot::Vector6d u_W = robot::uncontrollable_twist(J);
    const Eigen::Matrix3d R_CW = gripper.camera_pose().linear().transpose();
    const Eigen::Vector3d w = R_CW * u_W.tail<3>();
    const Eigen::Vector3d v = R_CW * u_W.head<3>();
    char buf[240];
    if (w.norm() > 1e-6) {
      const Eigen::Vector3d a = w.normalized();
      // The translation that goes with that rotation in the missing twist, per degree of it.
      std::snprintf(
          buf, sizeof buf,
          "; the motion it lacks turns the camera about its axis (%.2f, %.2f, %.2f) with a sideways shift, so "
          "alpha and beta are aggregated into the tilt it can make",
          a.x(), a.y(), a.z());
    } else {
      const Eigen::Vector3d a = v.normalized();
      std::snprintf(buf, sizeof buf, "; cannot move the camera along (%.2f, %.2f, %.2f)", a.x(), a.y(), a.z());
    }
    out += buf;
  }
  (void)s;
  return out;
}

StartCheck check_start(const Scenario& scenario, servo::ControllerKind kind) {
  StartCheck c;
  if (const auto problems = reach_problems(scenario); !problems.empty()) {
    c.error = scenario.file.string();
    if (scenario.robot.line > 0) c.error.append(":").append(std::to_string(scenario.robot.line));
    c.error.append(": episode.robot: ").append(scenario.robot.model).append(" cannot reach ");
    for (std::size_t k = 0; k < problems.size(); ++k) c.error += (k == 0 ? "" : "; ") + problems[k];
    return c;
  }
  // A law that searches (the staged controller) looks for a target out of view: a note.
  const bool searches = kind == servo::ControllerKind::kStaged;
  for (const StartView& v : start_views(scenario)) {
    if (!v.in_view && !scenario.blind_start && !searches) {
      c.error = scenario.file.string() + ": target " + v.target + " is outside the start view: " + v.where + " (the " +
                servo::controller_name(kind) +
                " controller cannot search for it: use the staged controller, or set 'episode.blind_start: true' if "
                "the start is meant to be blind)";
      return c;
    }
    char share[64];
    std::snprintf(share, sizeof share, "%.0f %%", 100.0 * v.visible_share);
    if (!v.in_view)
      c.notes.push_back("target " + v.target + " starts out of view (" + v.where + "; " +
                        (scenario.blind_start ? "blind_start" : "the staged controller searches for it") + ")");
    else if (v.visible_share < 1.0)
      c.notes.push_back("target " + v.target + " is partly outside the start view (" + share +
                        " of its vertices in the image)");
  }
  return c;
}

}  // namespace siftservo::demo
