// The episode loop: for each target in order, servo from rendered frames (render -> SIFT -> match
// -> moments -> controller -> twist -> gripper -> physics), then approach, close, lift, verify
// and place through the grasp sequencer; the gripper then moves to the next target's start.
//
// The servo sees only rendered frames. Ground truth is read for the logs (task error of the
// camera to the taught reference pose, carried along with the object's current pose), for the
// start poses (taught pre-grasp poses and their displacements) and by the sequencer's success
// check.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"
#include "siftservo/demo/video.hpp"
#include "siftservo/sim/renderer.hpp"
#include "siftservo/synth/synthetic_servo.hpp"

namespace siftservo::demo {

/// One row of log.csv: one control step (servo steps, and one row per control period in the
/// other sequencer states).
struct StepRecord {
  double time = 0.0;  ///< [s] simulated
  std::string target;
  grasp::State state = grasp::State::kServo;  ///< the sequencer's, or the episode's (kTransfer between targets)
  int step = -1;                              ///< servo step of this target (-1 outside SERVO)
  long long frame = -1;                       ///< the frame rendered for this row (frames/frame_NNNNNN.png), -1: none
  int detected = 0;                           ///< SIFT keypoints in the frame
  int matched = 0;                            ///< matches to the reference model
  int used = 0;                               ///< features the controller used
  servo::Vector6d feature_error = servo::Vector6d::Zero();
  double residual_translation = 0.0;                ///< [m] the controller's estimate (Diagnostics::axis_error)
  double residual_rotation = 0.0;                   ///< [rad]
  servo::Vector6d twist = servo::Vector6d::Zero();  ///< commanded, per step (m and rad)
  synth::TaskError task;                            ///< ground truth, camera to the (object-attached) reference pose
  std::string status;                               ///< controller status or event, as text (the log's status column)
  /// SERVO rows: what the servo did this step (kHold also where the episode held on too few
  /// features); kOk on the other rows.
  servo::StepStatus servo_status = servo::StepStatus::kOk;
  /// SERVO rows where the staged controller moved: its phase, and the phase with the reference
  /// view and the perception frame as the status shows them ("coarse (reference view 2) [sift]").
  servo::Phase phase = servo::Phase::kNone;
  std::string phase_detail;

  [[nodiscard]] bool holding() const { return servo_status == servo::StepStatus::kHold; }
};

struct TargetOutcome {
  std::string name;
  bool converged = false;             ///< the servo ended in tolerance (approach started)
  int iterations = 0;                 ///< servo steps
  synth::TaskError final_task_error;  ///< ground truth when the approach started (or at the end)
  int min_features_used = 0;
  bool grasped = false;
  double lift_height_m = 0.0;
  std::string failure;  ///< empty on success
  int reference_features = 0;
};

struct EpisodeResult {
  bool success = false;  ///< every target grasped
  std::string controller;
  /// What carried the gripper ("arm6, 6 joints", "floating palm (no arm)"), with the axis a
  /// 5-DOF arm cannot control.
  std::string robot;
  std::vector<TargetOutcome> targets;
  std::vector<StepRecord> log;
  double sim_time = 0.0;  ///< [s]
};

/// A rendered frame and what the servo found in it, for the frame and video outputs.
struct FrameInfo {
  long long index = 0;  ///< global frame counter of the episode
  std::string target;
  grasp::State state = grasp::State::kServo;
  int step = -1;
  /// Matched features: current position and reference position, image pixels.
  std::vector<std::pair<cv::Point2d, cv::Point2d>> matches;
  std::string caption;
  /// Caption lines under the annotated frame (time, stage, residual, counts); `caption` is used
  /// when empty.
  std::vector<std::string> caption_lines;
};

struct EpisodeOptions {
  std::optional<servo::ControllerKind> controller;  ///< overrides the scenario's
  /// Receives every rendered frame (servo frames and, when render_all_states, one per control
  /// period in the other states).
  std::function<void(const cv::Mat&, const FrameInfo&)> frame_sink;
  bool render_all_states = false;
  /// Called after every log row.
  std::function<void(const StepRecord&)> progress;
  /// Receives the demo video's frames (video.hpp): the observer and the wrist view rendered every
  /// 1/video_fps simulated seconds, between control steps too, in every state. They are rendered
  /// apart from the servo's frames (without noise), so the servo sees the same images either way.
  std::function<void(const VideoFrame&)> video_sink;
  double video_fps = 15.0;
  cv::Size observer_size{kVideoPanelWidth, kVideoPanelHeight};  ///< rendered size of the observer view
  cv::Size wrist_size{kVideoPanelWidth, kVideoPanelHeight};     ///< the wrist view of the video
  bool observer_shadows = true;  ///< false: no shadows in the observer view whatever the scenario says
};

/// The world points the default observer view frames: every object's bounding box, the robot's
/// draw items (`robot_items`: the gripper and the arm at the start), the given camera poses (the
/// targets' start poses) and the drop zone of every target; the table is seen around them.
[[nodiscard]] std::vector<Eigen::Vector3d> observer_framed_points(const Scenario& scenario, const sim::World& world,
                                                                  const std::vector<sim::DrawItem>& robot_items,
                                                                  const std::vector<Eigen::Isometry3d>& cameras);

/// The scenario's observer for that world (observer.hpp), framing observer_framed_points.
[[nodiscard]] Observer make_observer(const Scenario& scenario, const sim::World& world,
                                     const std::vector<sim::DrawItem>& robot_items,
                                     const std::vector<Eigen::Isometry3d>& cameras, cv::Size size);

/// The observer's view of the world at its time, with `robot_items` drawn (no noise; the first
/// light casts shadows unless the observer says not, or `shadows` is false).
[[nodiscard]] sim::SceneView observer_view(const Scenario& scenario, const sim::World& world, const Observer& observer,
                                           const std::vector<sim::DrawItem>& robot_items, bool shadows = true);

/// Runs the episode on a fresh world of the scenario with the taught targets (same order).
[[nodiscard]] EpisodeResult run_episode(const Scenario& scenario, const std::vector<TaughtTarget>& taught,
                                        sim::Renderer& renderer, const EpisodeOptions& options);

}  // namespace siftservo::demo
