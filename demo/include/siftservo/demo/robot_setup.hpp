// The arm of a scenario (episode.robot): where its base stands by default, how the palm sits on
// its flange, the start joints (given or by inverse kinematics), and whether every pose the
// episode will ask of it can be reached.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"
#include "siftservo/grasp/gripper.hpp"

namespace siftservo::demo {

/// Base pose X_WB of the scenario's arm: episode.robot.base, or the model's default place: on the
/// table beside the targets' centre toward the table's -x edge (arm6 0.45 m, katana5 0.2 m: the
/// KATANA reaches about a third of a metre), facing +x.
[[nodiscard]] Eigen::Isometry3d robot_base(const Scenario& scenario, const Eigen::Vector3d& targets_centre);

/// The gripper description with the palm's flange mount for the scenario's arm: the palm turned
/// by episode.robot.palm_yaw_deg about the flange axis (default: 180 deg on katana5, whose
/// flange x points back at the base when it looks down, so that its wrist roll stays near the
/// middle of its +-170 deg; 0 on arm6, whose wrist turns +-360 deg).
[[nodiscard]] grasp::GripperDescription gripper_for_robot(const Scenario& scenario);

/// The mount of the scenario's arm with the palm at X_WP (start joints from the scenario or
/// inverse kinematics seeded by the home configuration). Throws ScenarioError
/// "FILE:LINE: episode.robot: ..." when the palm pose cannot be reached.
[[nodiscard]] grasp::ArmMount arm_mount(const Scenario& scenario, const Eigen::Vector3d& targets_centre,
                                        const Eigen::Isometry3d& X_WP);

/// Every pose of the episode the arm must reach, with what is wrong with each ("target tea:
/// start out of reach by 84 mm"); empty for a floating palm or when all are reachable. Checked
/// with the taught geometry: each target's start, pre-grasp, grasp and lift poses and its drop
/// pose.
[[nodiscard]] std::vector<std::string> reach_problems(const Scenario& scenario);

/// What keeps an episode of the scenario from starting, checked before any work (the command
/// line's `run` and the Python Episode): a pose the arm cannot reach ("FILE:LINE: episode.robot:
/// arm6 cannot reach ..."), or a target out of view at the start for a law that cannot search
/// (`kind`; the staged controller searches). `error` is empty when it can start; `notes` says
/// what a run reports about the start views on the way (a target out of view that is searched
/// for or meant to be, one partly outside the image).
struct StartCheck {
  std::string error;
  std::vector<std::string> notes;
};
[[nodiscard]] StartCheck check_start(const Scenario& scenario, servo::ControllerKind kind);

/// Palm pose for a camera pose, X_WP = X_WC X_PC^-1.
[[nodiscard]] Eigen::Isometry3d palm_for_camera(const grasp::GripperDescription& d, const Eigen::Isometry3d& X_WC);

/// Drop-zone palm pose of target i: jaws down, at the drop position plus i spacings.
[[nodiscard]] Eigen::Isometry3d drop_pose(const Scenario& scenario, std::size_t i);

/// One line for the summary: the arm's model, joints, and for arms with fewer than six joints
/// the camera motion it cannot make at the first target's pre-grasp pose.
[[nodiscard]] std::string robot_description(const Scenario& scenario, const grasp::Gripper& gripper);

}  // namespace siftservo::demo
