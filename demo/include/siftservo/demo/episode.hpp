// The episode loop: for each target in order, servo from rendered frames (render -> SIFT -> match
// -> moments -> controller -> twist -> gripper -> physics), then approach, close, lift, verify
// and place through the grasp sequencer; the gripper then moves to the next target's start.
//
// The servo sees only rendered frames. Ground truth is read for the logs (task error of the
// camera to the taught reference pose, carried along with the object's current pose), for the
// start poses (taught pre-grasp poses and their displacements) and by the sequencer's success
// check.
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"
#include "siftservo/demo/video.hpp"
#include "siftservo/servo/visual_servo.hpp"
#include "siftservo/sim/renderer.hpp"
#include "siftservo/synth/synthetic_servo.hpp"

namespace siftservo::demo {

struct StepSample;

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
  /// SERVO rows with feedforward (a moving target): the target's estimated velocity [m/s] in the
  /// world fed forward this step; empty otherwise (and before the filter has two frames).
  std::optional<Eigen::Vector3d> target_velocity;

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
  /// A moving target (the scene has a conveyor, or feedforward is on): the estimated velocity
  /// [m/s, world] when the servo ended (empty: none estimated), the belt's then, the largest
  /// true error over the last settle_steps servo frames (the steady-state error) and the tracking
  /// error while the belt carried the target.
  struct Motion {
    bool feedforward = false;
    std::optional<Eigen::Vector3d> estimated_velocity;
    Eigen::Vector3d belt_velocity = Eigen::Vector3d::Zero();
    double steady_translation_mm = 0.0;
    double steady_rotation_deg = 0.0;
    /// The median true error over the servo frames from step 10 on with features in view at which
    /// the belt carried the target (moving at more than half the belt's speed): the tracking lag; NaN without such
    /// frames.
    double moving_translation_mm = std::numeric_limits<double>::quiet_NaN();
    double moving_rotation_deg = std::numeric_limits<double>::quiet_NaN();
    int moving_frames = 0;
    int filter_restarts = 0;
    /// A 5-DOF arm: the largest part [mm/s] of the estimated motion along the camera twist it
    /// cannot make (its Jacobian's missing direction); NaN on other robots.
    double unfollowable_mm_s = std::numeric_limits<double>::quiet_NaN();
  };
  std::optional<Motion> motion;
  /// episode.order auto: why the target was chosen when it was (episode_pick.cpp).
  struct Pick {
    int rank = 0;                           ///< its place in the attempts (1: the first)
    double visible_share = 1.0;             ///< of its top face from its pre-grasp pose (ray tests)
    double opening = 0.0;                   ///< [m] the fingers' pre-shaped opening for it
    double approach_offset = 0.0;           ///< [m] its descent (shallower than taught where that was blocked)
    std::vector<std::string> under;         ///< objects resting on it when it was chosen
    std::vector<std::string> jaw_contacts;  ///< what the fingers' and the palm's descent would touch
    std::string reason;                     ///< the choice in words, with the others' reasons
  };
  std::optional<Pick> pick;
  /// Clutter reports (episode.order auto): the other objects' largest displacement [mm] while
  /// this target was servoed, grasped and placed, which object, and how many moved over 10 mm.
  struct Disturbance {
    double max_mm = 0.0;
    std::string object;
    int over_10mm = 0;
  };
  std::optional<Disturbance> disturbance;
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
  /// What `episode.randomize` drew for this episode (key, value); empty without the section.
  std::vector<std::pair<std::string, double>> randomized;
  /// Where the episode's wall-clock time went [s] (varies from run to run: kept out of the
  /// summary and the log).
  struct Times {
    double servo_render = 0.0;  ///< rendering and reading back the servo's frames
    double perception = 0.0;    ///< the pipeline on them: SIFT, matching, the law
    double physics = 0.0;       ///< physics steps of the world, the gripper and the arm
    double video = 0.0;         ///< the demo video (its views, composing, encoding) and the frame outputs
    double total = 0.0;         ///< the whole episode (the rest: the sequencer, logs, set-up)
  } times;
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
  /// Receives every servo step (recording.hpp): its frame, camera pose, log row and pipeline output.
  std::function<void(const StepSample&)> step_sink;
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

/// Runs the episode on a fresh world of the scenario with the taught targets (same order): the
/// built-in loop over Episode (reset, servo_step until the target's servo ends, grasp).
[[nodiscard]] EpisodeResult run_episode(const Scenario& scenario, const std::vector<TaughtTarget>& taught,
                                        sim::Renderer& renderer, const EpisodeOptions& options);

/// What the episode shows a controller after a reset or a step.
struct Observation {
  cv::Mat image;  ///< the wrist camera's frame as the servo sees it (CV_8UC3 BGR, with the scenario's noise)
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();  ///< camera pose (ground truth)
  Eigen::VectorXd joints;                                  ///< [rad] the arm's joint positions (empty: no arm)
  double gripper_opening = 0.0;                            ///< [m] between the finger pads
  double time = 0.0;                                       ///< [s] simulated
};

/// What happened in a step, beside the observation.
struct StepInfo {
  std::string target;    ///< the current target (the one the step servoed)
  int target_index = 0;  ///< in the scenario's order
  int step = 0;          ///< servo steps of this target so far
  grasp::State state = grasp::State::kServo;
  synth::TaskError task;  ///< ground truth: camera to the target's (object-attached) reference pose
  /// The built-in pipeline's output for the frame the step was taken on (servo::VisualServo on
  /// it): its twist, matches, diagnostics (phase, confidence), the features.
  servo::ServoOutput pipeline;
  /// The convergence decision's residual for that frame (the per-axis median of the last
  /// control.residual_window estimates; NaN while searching), its confidence and doubt.
  grasp::ServoResidual residual;
  bool features_ok = false;  ///< enough features used for the law to move (or searching)
  StepRecord record;         ///< the log row the step wrote
  /// The sequencer's convergence decision (servo_step only): the residual stayed within tolerance
  /// with a confident estimate for the settle steps; grasp() would start from here.
  bool converged = false;
  /// The target's servo ended this step without convergence (step limit, lost features, low
  /// confidence): its outcome is in `outcome`, the episode moved on to the next target.
  std::optional<TargetOutcome> outcome;
  std::string fault;  ///< the arm's fault once it stopped (the episode then ends)
};

/// One step's result, in the shape of Gymnasium's step().
struct Transition {
  Observation observation;
  /// Minus the true task error's size: -(|dx, dy, dz| [mm] + |dalpha, dbeta, dgamma| [deg]).
  double reward = 0.0;
  bool terminated = false;  ///< every target finished (grasped or failed), or the arm stopped on a fault
  bool truncated = false;   ///< the episode ended at the last target's servo step limit
  StepInfo info;
};

/// Bad use of an Episode: a step after its end or after a fault, or before reset().
class EpisodeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The episode as a step interface (reset, step, servo_step, grasp), for controllers outside the
/// library and for run_episode. One control period per step: the frame is taken, the command
/// starts after the scenario's latency and lasts one period (look-then-move) or is held
/// (continuous), through the gripper's speed and acceleration limits and, on an arm, its joint
/// mapping and faults: the same path as the built-in loop.
///
/// The pipeline (servo::VisualServo) runs on every observed frame, whoever drives, so that
/// `info.pipeline` reports what the built-in law would do; servo_step() commands its twist and
/// feeds the sequencer's convergence decision, step() commands the caller's twist (and leaves the
/// sequencer alone). grasp() runs approach, close, lift, verify and place from the current pose
/// and moves on to the next target.
class Episode {
 public:
  /// The scenario is copied (reset's randomisation changes the copy); `taught` in the scenario's
  /// target order (teach_scenario).
  Episode(Scenario scenario, std::vector<TaughtTarget> taught, sim::Renderer& renderer, EpisodeOptions options = {});
  ~Episode();
  Episode(const Episode&) = delete;
  Episode& operator=(const Episode&) = delete;

  /// A fresh world: the scene settled, the gripper at the first target's start. `seed`: the
  /// scene's noise seed and the draw of `episode.randomize` (the same seed gives the same world);
  /// empty: the scenario's own seed on the first reset, then a new seed drawn from the last.
  Observation reset(std::optional<std::uint64_t> seed = std::nullopt);
  /// One control period with the caller's camera twist (T [m/s], omega [rad/s], camera frame).
  /// Throws std::invalid_argument on a non-finite twist, EpisodeError after the episode's end.
  Transition step(const servo::Vector6d& camera_twist);
  /// The same with the arm's joint velocities [rad/s] (as many as its joints): the camera twist
  /// they make at the current joints (its Jacobian), which the arm resolves back into these
  /// joint velocities. Throws EpisodeError without an arm, std::invalid_argument on a wrong count
  /// or a non-finite entry.
  Transition step_joints(const Eigen::VectorXd& joint_velocities);
  /// One control period with the built-in pipeline's twist for the current frame.
  Transition servo_step();
  /// The grasp sequence from the current pose (approach, close, lift, verify, place), then the
  /// next target's start. Returns the target's outcome.
  TargetOutcome grasp();

  /// The observation now (renders the frame once per control period).
  const Observation& observe();
  /// The observer's view of the world now (the demo video's outside camera), at `size`.
  cv::Mat render_observer(cv::Size size = {kVideoPanelWidth, kVideoPanelHeight});

  [[nodiscard]] bool done() const;
  /// Ground truth now: the camera to the current target's reference pose (carried with the object).
  [[nodiscard]] synth::TaskError task_error() const;
  /// The current target's reference features (its model's; the pipeline's matches index them).
  [[nodiscard]] const std::vector<servo::Keypoint>& reference_features() const;
  /// The current target's index in the scenario's order (== targets.size() when done).
  [[nodiscard]] std::size_t target_index() const;
  /// What reset drew from `episode.randomize` ("light_rotation_deg 12.5", ...); empty without it.
  [[nodiscard]] const std::vector<std::pair<std::string, double>>& randomized() const;
  [[nodiscard]] std::uint64_t seed() const;
  /// The scenario as this reset made it (randomised).
  [[nodiscard]] const Scenario& scenario() const;
  /// The log, outcomes and robot so far (the episode's result when done).
  [[nodiscard]] const EpisodeResult& result() const;
  /// The episode's result, with the sim time, after the last target; the episode is then spent
  /// (its world released: a step throws until reset() starts a new one).
  EpisodeResult finish();

  class Impl;

 private:
  void require_started() const;
  Transition advance_step(const servo::Vector6d* user);
  std::unique_ptr<Impl> impl_;
};

}  // namespace siftservo::demo
