// The episode's state machine behind demo::Episode and run_episode (episode.hpp): episode.cpp
// holds the stepping (reset, the targets in turn, the servo step, the grasp), episode_step.cpp the
// public step interface and run_episode, episode_video.cpp the frame and video outputs,
// episode_motion.cpp a moving target, episode_pick.cpp the next target of `order: auto` and the
// transfer to a target's start, randomize.cpp the draw of `episode.randomize`.
#pragma once

#include <algorithm>
#include <chrono>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "siftservo/demo/episode.hpp"
#include "siftservo/grasp/gripper.hpp"
#include "siftservo/grasp/sequencer.hpp"
#include "siftservo/servo/visual_servo.hpp"

namespace siftservo::demo {

/// What `episode.randomize` drew for one reset (randomize.cpp): the scenario changed in place,
/// and the placements of the targets (world transforms of their objects, identity when not moved)
/// and the extra start displacements, X_S per target (start = X_WR * start * X_S).
struct RandomDraw {
  std::vector<std::pair<std::string, double>> values;
  std::vector<Eigen::Isometry3d> placements;
  std::vector<Eigen::Isometry3d> start_offsets;
  bool moved = false;  ///< some object was moved or some start changed
};

/// Applies `scenario.randomize` (when set) drawn from `seed` to the scenario (lights, ambient,
/// noise, object poses) and returns what it drew. Without a randomize section: nothing changes.
[[nodiscard]] RandomDraw apply_randomization(Scenario& scenario, const std::vector<TaughtTarget>& taught,
                                             std::uint64_t seed);

class Episode::Impl {
 public:
  Impl(Scenario scenario, std::vector<TaughtTarget> taught, sim::Renderer& renderer, EpisodeOptions options);

  /// A fresh world (the scene settled, the gripper at the first target's start), no frame yet.
  void start(std::optional<std::uint64_t> seed);
  /// Begins the next target that can servo (transfer, refusals and skipped targets logged on the
  /// way); false when none is left.
  bool next_target();
  /// One servo step of the current target with the pipeline's twist (`user` null) or the
  /// caller's velocity [m/s, rad/s]; false when its servo ended (converged, failed, step limit,
  /// fault) and there is no further step to take.
  bool servo_once(const servo::Vector6d* user);
  /// The grasp stage and the target's outcome (`force`: start the approach even where the
  /// sequencer did not decide convergence).
  void end_target(bool force);
  /// The observation now (the servo frame of this control period, rendered once).
  const Observation& observe();
  /// The pipeline's output for the current frame (once per frame).
  struct Perception;
  const Perception& perceive();
  EpisodeResult finish();

  [[nodiscard]] bool started() const { return world_ != nullptr; }
  [[nodiscard]] bool done() const { return started() && !run_.has_value() && next_ >= order_.size(); }
  [[nodiscard]] bool target_active() const { return run_.has_value(); }
  [[nodiscard]] bool waiting_for_grasp() const;
  [[nodiscard]] bool truncated() const { return truncated_; }
  [[nodiscard]] const std::string& fault() const { return arm_fault_; }
  [[nodiscard]] std::size_t current_index() const {
    return run_ ? run_->index : next_ < order_.size() ? order_[next_] : next_;
  }
  [[nodiscard]] int current_step() const { return run_ ? run_->step : 0; }
  [[nodiscard]] synth::TaskError task_error_now() const;
  [[nodiscard]] const std::string& target_name() const;
  [[nodiscard]] const std::vector<servo::Keypoint>& reference_features() const {
    const std::size_t i = std::min(current_index(), taught_.size() - 1);
    return taught_[i].model.features.keypoints;
  }
  [[nodiscard]] const EpisodeResult& result() const { return result_; }
  [[nodiscard]] const Scenario& scenario() const { return s_; }
  [[nodiscard]] const RandomDraw& draw() const { return draw_; }
  [[nodiscard]] std::uint64_t seed() const { return seed_; }
  [[nodiscard]] grasp::State state() const;
  cv::Mat render_observer(cv::Size size);
  /// The camera twist (camera frame) the arm makes with these joint velocities at its joints now.
  [[nodiscard]] servo::Vector6d camera_twist_for_joints(const Eigen::VectorXd& qdot) const;

  /// The current frame's perception (perceive()).
  struct Perception {
    servo::ServoOutput out;
    grasp::ServoResidual residual{std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN(),
                                  false, ""};
    bool ok = false;                                     ///< enough features (or searching) and a finite twist
    bool searching = false;                              ///< the staged controller's search
    servo::Vector6d estimate = servo::Vector6d::Zero();  ///< the residual's displacement estimate
  };

  std::optional<TargetOutcome> last_failed_;  ///< a target that ended without a grasp in the last call

  /// Adds the wall-clock time of `body` to `into` (EpisodeResult::times).
  template <class F>
  static auto timed(double& into, F&& body) -> decltype(body()) {
    const auto start = std::chrono::steady_clock::now();
    struct Add {
      double& into;
      std::chrono::steady_clock::time_point start;
      ~Add() { into += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); }
    } add{into, start};
    return body();
  }

 private:
  /// The current target's servo and grasp state.
  struct TargetRun {
    std::size_t index = 0;
    TargetOutcome out;
    grasp::SequencerOptions so;
    std::optional<grasp::Sequencer> sequencer;
    std::optional<servo::VisualServo> pipeline;
    std::deque<servo::Vector6d> recent;  ///< the last residual estimates (control.residual_window)
    grasp::ServoResidual last_residual{std::numeric_limits<double>::quiet_NaN(),
                                       std::numeric_limits<double>::quiet_NaN(), false, ""};
    servo::Confidence last_confidence;
    std::optional<servo::Vector6d> last_estimate;     ///< with last_residual
    std::optional<servo::TargetMotionFilter> motion;  ///< feedforward: the target's motion
    std::vector<double> moving_mm, moving_deg;        ///< true errors at frames while the belt carried the target
    double unfollowable = 0.0;  ///< [m/s] a 5-DOF arm: the largest part of the motion it cannot make
    int step = 0;
    bool servo_over = false;  ///< the servo loop ended
    /// episode.order auto: the target's pre-grasp camera pose where the pick saw it, and why the
    /// last frame's matches were not of it (another object's: they put it elsewhere).
    std::optional<Eigen::Isometry3d> X_WR_prior;
    std::string elsewhere;
  };

  /// A queued camera command: from physics step `at` on, this velocity [m/s, rad/s].
  struct Command {
    long long at = 0;
    servo::Vector6d velocity = servo::Vector6d::Zero();
  };

  Eigen::Isometry3d start_camera_pose(std::size_t i) const;
  synth::TaskError task_error(std::size_t i) const;
  void advance(long long n, const std::string& target, grasp::Sequencer* sequencer, std::size_t target_index = 0);
  void step_once();
  void physics_step();
  void log_state(grasp::State state, std::size_t target_index);
  void push_with_frame(StepRecord& row);
  void push(const StepRecord& row);
  cv::Mat render(long long index);
  void transfer(std::size_t i);
  bool refused_at_teaching(std::size_t i, const TaughtTarget& taught, TargetOutcome& out);
  void finish_target(std::size_t i, const TaughtTarget& taught, const grasp::Sequencer& sequencer, TargetOutcome& out);
  void record_outcome(TargetOutcome outcome);
  void check_distractors(TargetOutcome& outcome);
  // --- the next target of `episode.order: auto` (episode_pick.cpp) ---
  struct PickCandidate {
    std::size_t index = 0;
    double visible_share = 0.0;
    double opening = 0.0;          ///< [m] the pre-shaped opening: the width across the jaws and a margin
    double approach_offset = 0.0;  ///< [m] the descent chosen (the taught one, or shallower where that touches)
    double shallower_mm = 0.0;
    std::vector<std::string> under, jaw_contacts;
    std::string problem;   ///< why it cannot be attempted at all (off the table, ...)
    bool refused = false;  ///< teaching refused its model (it goes last, reported then)
  };
  /// The object fell off the table (more than 2 cm below its top).
  [[nodiscard]] bool off_table(const std::string& name) const;
  [[nodiscard]] PickCandidate assess_pick(std::size_t i);
  /// Moves the target to attempt next to order_[next_] (listed: as it is) and records why;
  /// false when every target left is not reachable (their outcomes recorded).
  bool choose_next();
  /// After a pick: the physics runs on, the arm holding still, until the targets left are at
  /// rest (what the pick disturbed slides or topples first), at most kSettleTime.
  void settle_clutter();
  /// episode.order auto: tells the target's pipeline where its face will be in the next frame,
  /// from the kinematics and where the pick saw it (VisualServo::set_region_prior).
  void apply_region_prior(TargetRun& t, const Eigen::Isometry3d& X_WC);
  /// Why a frame's planar pose (the staged law's) is of another object than the one picked: it
  /// puts the target further from where the pick saw it than 4 cm and a quarter of the camera's
  /// distance from there (empty: it does not).
  [[nodiscard]] std::string elsewhere(const TargetRun& t, const servo::Diagnostics& d,
                                      const Eigen::Isometry3d& X_WC) const;
  void start_disturbance(std::size_t i);
  void end_disturbance(TargetOutcome& out);
  // --- a moving target (episode_motion.cpp) ---
  void track_target(const Perception& p, StepRecord& row);
  void release_carrier(grasp::State state);
  void note_tracking_error(const synth::TaskError& task);
  [[nodiscard]] Eigen::Isometry3d moved_start(std::size_t i) const;
  void record_motion(TargetOutcome& out) const;
  Eigen::Vector2d aggregate_axis() const;

  // --- the demo video and the frame outputs (episode_video.cpp) ---
  struct AnchoredMark {
    Eigen::Vector3d p_O;    ///< on the object's top face, object frame
    cv::Point2d reference;  ///< in the reference image, servo image pixels
  };
  struct VideoState {
    std::size_t target = 0;
    grasp::State state = grasp::State::kSettle;
    VideoOverlay servo;  ///< the counts and residual of the last servo step
    bool counts = false;
    std::vector<AnchoredMark> marks;
    std::string failure;
    double object_z0 = 0.0;
    std::string pick;  ///< episode.order auto: why the target was chosen (on its label)
    int number = 0;    ///< its place in the attempts (auto order; 0: the listed index)
  };
  void start_video(const Eigen::Isometry3d& X_WC0);
  void set_video_state(grasp::State state);
  void anchor_video_marks(const StepRecord& row, const std::string& phase, const std::vector<servo::Match>& matches,
                          const servo::KeypointSet& current, const TaughtTarget& taught);
  void video_frame();
  void emit_frame(const cv::Mat& frame, const StepRecord& row, const std::vector<servo::Match>& matches,
                  const servo::KeypointSet& current, const TaughtTarget& taught);

  Scenario s_;
  Scenario original_;  ///< before randomisation
  std::vector<TaughtTarget> taught_;
  grasp::GripperDescription gripper_description_;
  std::string arm_fault_;  ///< the arm's fault once it stopped
  sim::Renderer& renderer_;
  EpisodeOptions options_;
  servo::Intrinsics intrinsics_;
  servo::ControllerOptions controller_options_;
  RandomDraw draw_;
  std::uint64_t seed_ = 0;
  std::optional<std::uint64_t> next_seed_;  ///< a seedless reset's seed (empty: the scenario's own)

  std::chrono::steady_clock::time_point started_at_;
  std::unique_ptr<sim::World> world_;
  std::unique_ptr<grasp::Gripper> gripper_;
  bool moving_scene_ = false;           ///< the world has a conveyor
  bool feedforward_ = false;            ///< the target's motion is estimated and fed forward
  std::optional<double> lift_start_z_;  ///< the palm's height when the carried lift began
  double dt_ = 1.0 / 240.0;
  long long period_steps_ = 1;
  long long latency_steps_ = 0;
  long long step_count_ = 0;
  long long frame_index_ = 0;   ///< every rendered frame: names and the log's `frame` column
  long long servo_frames_ = 0;  ///< servo frames: their noise seed (the same with or without other frames)
  static constexpr long long kStateFrameSeed = 500000000;
  std::deque<Command> pending_;
  long long active_until_ = -1;
  std::vector<double> distractor_z0_;
  EpisodeResult result_;
  std::size_t next_ = 0;  ///< the next target to begin (a position in order_)
  /// The targets' indices in the order they are begun: as listed, or chosen one at a time
  /// (episode.order auto) from the positions not begun yet.
  std::vector<std::size_t> order_;
  std::optional<TargetOutcome::Pick> pick_;  ///< the current target's choice (auto order)
  std::vector<std::pair<std::string, Eigen::Vector3d>> neighbours_at_start_;  ///< disturbance reference
  std::vector<std::string> cleared_;  ///< targets grasped (not counted as neighbours after)
  std::optional<TargetRun> run_;
  bool truncated_ = false;
  // The frame of this control period and what the pipeline made of it.
  std::optional<Observation> observation_;
  std::optional<Perception> perception_;
  // The demo video.
  std::optional<Observer> observer_;
  sim::PinholeCamera wrist_camera_;
  double wrist_scale_ = 1.0;
  double steps_per_video_frame_ = 16.0;
  long long video_frames_ = 0;
  VideoState video_;
};

}  // namespace siftservo::demo
