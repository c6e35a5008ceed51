// The episode loop, see episode.hpp.
#include "siftservo/demo/episode.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>

#include "siftservo/demo/robot_setup.hpp"
#include "siftservo/grasp/camera.hpp"
#include "siftservo/grasp/gripper.hpp"
#include "siftservo/grasp/sequencer.hpp"
#include "siftservo/robot/kinematics.hpp"
#include "siftservo/servo/controller.hpp"
#include "siftservo/servo/geometry.hpp"
#include "siftservo/servo/visual_servo.hpp"

namespace siftservo::demo {

namespace {

/// A queued camera command: from physics step `at` on, this velocity [m/s, rad/s].
struct Command {
  long long at = 0;
  servo::Vector6d velocity = servo::Vector6d::Zero();
};

class EpisodeRunner {
 public:
  EpisodeRunner(const Scenario& scenario, const std::vector<TaughtTarget>& taught, sim::Renderer& renderer,
                const EpisodeOptions& options)
      : s_(scenario),
        taught_(taught),
        renderer_(renderer),
        options_(options),
        intrinsics_(grasp::servo_intrinsics(scenario.scene.camera)) {
    controller_options_ = s_.controller;
    if (options_.controller) controller_options_.kind = *options_.controller;
    gripper_description_ = gripper_for_robot(s_);
  }

  EpisodeResult run() {
    result_.controller = servo::controller_name(controller_options_.kind);
    world_ = sim::make_world(s_.scene);
    dt_ = world_->time_step();
    period_steps_ = std::max(1LL, std::llround(s_.control.period / dt_));
    latency_steps_ = std::llround(s_.control.latency / dt_);

    // The gripper starts at the first target's start pose (or the scenario's camera pose).
    const Eigen::Isometry3d X_WC0 = s_.start_camera_pose.value_or(start_camera_pose(0));
    const Eigen::Isometry3d X_WP0 = palm_for_camera(gripper_description_, X_WC0);
    if (s_.robot.is_arm()) {
      // The arm stands in front of the targets; its joints start where the palm's start pose is.
      Eigen::Vector3d centre = Eigen::Vector3d::Zero();
      for (const TaughtTarget& t : taught_)
        centre += t.geometry.X_WO.translation() / static_cast<double>(taught_.size());
      gripper_ = std::make_unique<grasp::Gripper>(*world_, gripper_description_, arm_mount(s_, centre, X_WP0));
      // A 5-DOF arm: alpha and beta become one rotation about the axis the arm can turn (the
      // paper's KATANA), updated every step from its Jacobian.
      if (gripper_->arm()->model().dofs() < 6) controller_options_.aggregate_alpha_beta = true;
    } else {
      gripper_ = std::make_unique<grasp::Gripper>(*world_, gripper_description_, X_WP0);
    }
    result_.robot = robot_description(s_, *gripper_);
    if (options_.video_sink) start_video(X_WC0);
    if (s_.scene.settle_time > 0.0) advance(std::llround(s_.scene.settle_time / dt_), "", nullptr);
    for (const auto& name : s_.distractors) distractor_z0_.push_back(world_->pose(name).translation().z());

    result_.success = true;
    for (std::size_t i = 0; i < s_.targets.size(); ++i) {
      if (!arm_fault_.empty()) {
        // The arm stopped: the targets after it are not attempted.
        TargetOutcome skipped;
        skipped.name = s_.targets[i].name;
        skipped.final_task_error = task_error(i);
        skipped.failure = "not attempted: the arm stopped (" + arm_fault_ + ")";
        result_.success = false;
        result_.targets.push_back(std::move(skipped));
        continue;
      }
      if (i > 0) transfer(i);
      TargetOutcome outcome = run_target(i);
      check_distractors(outcome);
      if (!outcome.grasped || !outcome.failure.empty()) result_.success = false;
      result_.targets.push_back(std::move(outcome));
    }
    result_.sim_time = world_->time();
    gripper_.reset();
    return std::move(result_);
  }

 private:
  Eigen::Isometry3d start_camera_pose(std::size_t i) const {
    return taught_[i].geometry.X_WR * s_.targets[i].start.pose(s_.teach.z_ref);
  }

  /// Ground-truth task error of the camera to target i's reference pose, carried with the object.
  synth::TaskError task_error(std::size_t i) const {
    const Eigen::Isometry3d X_WR = world_->pose(taught_[i].name) * taught_[i].X_OR();
    return synth::task_error(X_WR.inverse() * gripper_->camera_pose());
  }

  /// Advances n physics steps; applies queued commands at their step and stops a command one
  /// period after it started. When `sequencer` is given it is updated before every step, and a
  /// log row (and a frame) is written every control period.
  void advance(long long n, const std::string& target, grasp::Sequencer* sequencer, std::size_t target_index = 0) {
    for (long long k = 0; k < n; ++k) {
      if (!arm_fault_.empty()) return;
      if (!pending_.empty() && pending_.front().at <= step_count_) {
        if (s_.control.mode == ControlMode::kContinuous) {
          // Held until the next command (on an arm: its joint velocities).
          gripper_->command_camera_twist_held(pending_.front().velocity);
          active_until_ = -1;
        } else {
          gripper_->command_camera_twist(pending_.front().velocity);
          active_until_ = pending_.front().at + period_steps_;
        }
        pending_.pop_front();
      } else if (active_until_ >= 0 && step_count_ >= active_until_) {
        gripper_->stop();
        active_until_ = -1;
      }
      if (sequencer) {
        sequencer->update(*gripper_, *world_, target, world_->time());
        if (sequencer->finished()) return;
        set_video_state(sequencer->state());
        if (step_count_ % period_steps_ == 0) log_state(sequencer->state(), target_index);
      }
      step_once();
    }
  }

  /// One physics step of the gripper (and arm); an arm fault stops the episode's motion.
  void step_once() {
    physics_step();
    if (arm_fault_.empty() && !gripper_->fault().empty()) {
      arm_fault_ = gripper_->fault();
      gripper_->stop();
    }
  }

  void log_state(grasp::State state, std::size_t target_index) {
    StepRecord row;
    row.time = world_->time();
    row.target = s_.targets[target_index].name;
    row.state = state;
    row.task = task_error(target_index);
    std::ostringstream os;
    os.setf(std::ios::fixed);
    os.precision(1);
    os << "opening " << 1e3 * gripper_->opening() << " mm"
       << (gripper_->in_contact_with(row.target) ? ", both fingers on the target" : "") << ", object z "
       << 1e3 * world_->pose(row.target).translation().z() << " mm";
    row.status = os.str();
    push_with_frame(row);
  }

  /// A row outside the servo; with render_all_states, its frame too.
  void push_with_frame(StepRecord& row) {
    const bool rendered = options_.frame_sink && options_.render_all_states;
    if (rendered) row.frame = frame_index_;
    push(row);
    if (rendered) {
      FrameInfo info;
      info.index = frame_index_;
      info.target = row.target;
      info.state = row.state;
      info.caption = row.target + " " + grasp::to_string(row.state);
      char line[160];
      std::snprintf(line, sizeof line, "%s  %s  t = %.2f s  frame %lld", row.target.c_str(),
                    grasp::to_string(row.state), row.time, frame_index_);
      info.caption_lines = {line, row.status};
      // Frames of the other states draw their noise apart from the servo's, so that rendering
      // them (for --video or --every) never changes what the servo sees.
      const cv::Mat frame = render(kStateFrameSeed + frame_index_++);
      options_.frame_sink(frame, info);
    }
  }

  void push(const StepRecord& row) {
    result_.log.push_back(row);
    if (options_.progress) options_.progress(row);
  }

  cv::Mat render(long long index) {
    return render_view(renderer_, s_, *world_, gripper_->camera_pose(), static_cast<std::uint64_t>(index),
                       gripper_->draw_items());
  }

  /// Moves the palm to target i's start pose (the arm's own motion, from the taught pose).
  void transfer(std::size_t i) {
    pending_.clear();
    active_until_ = -1;
    gripper_->open();
    gripper_->command_palm_motion(palm_for_camera(gripper_description_, start_camera_pose(i)),
                                  s_.sequencer.transfer_speed);
    const long long limit = std::llround(60.0 / dt_);
    video_.target = i;
    video_.object_z0 = world_->pose(s_.targets[i].name).translation().z();
    set_video_state(grasp::State::kTransfer);
    for (long long k = 0; k < limit && !(gripper_->motion_done() && gripper_->fingers_settled()) && arm_fault_.empty();
         ++k) {
      if (step_count_ % period_steps_ == 0) log_state(grasp::State::kTransfer, i);
      step_once();
    }
  }

  /// One target: refused when its model can never servo, else servo until the sequencer starts
  /// the approach, then approach, close, lift, verify and place.
  TargetOutcome run_target(std::size_t i) {
    const TaughtTarget& taught = taught_[i];
    TargetOutcome out;
    out.name = taught.name;
    out.reference_features = static_cast<int>(taught.model.features.size());
    out.min_features_used = std::numeric_limits<int>::max();
    if (refused_at_teaching(i, taught, out)) return out;
    video_.target = i;
    video_.object_z0 = world_->pose(taught.name).translation().z();
    set_video_state(grasp::State::kServo);
    grasp::SequencerOptions so = s_.sequencer.options;
    so.approach_offset = taught.geometry.approach_offset;
    so.X_W_drop = drop_pose(s_, i);
    grasp::Sequencer sequencer(so);
    sequencer.reset(world_->time());
    servo_target(i, taught, so, sequencer, out);
    grasp_target(i, taught, sequencer, out);
    finish_target(i, taught, sequencer, out);
    return out;
  }

  /// A model that can never servo: too few verified features for the law to move, or features
  /// that, all of them in view, could not support a confident residual. The target ends here
  /// with the reason (true) instead of holding until the lost-feature timeout.
  bool refused_at_teaching(std::size_t i, const TaughtTarget& taught, TargetOutcome& out) {
    // Fewer verified features than the law needs to move.
    const int needed = std::max(s_.control.min_features, controller_options_.kind == servo::ControllerKind::kStaged
                                                             ? controller_options_.staged.min_matches
                                                             : 0);
    if (out.reference_features < needed) {
      out.min_features_used = 0;
      out.final_task_error = task_error(i);
      const servo::IdentificationReport& report = taught.model.report;
      out.failure = "teaching " + taught.name + " failed: " + std::to_string(out.reference_features) +
                    " verified feature" + (out.reference_features == 1 ? "" : "s") + ", " + std::to_string(needed) +
                    " needed; ";
      // Most candidates rejected as ambiguous: the print repeats itself.
      if (report.candidates >= 20 && 2 * report.after_ambiguity < report.candidates)
        out.failure += "the texture repeats itself (" + std::to_string(report.candidates - report.after_ambiguity) +
                       " of " + std::to_string(report.candidates) + " candidates have a twin)";
      else
        out.failure += "the texture has too few stable features";
      return true;
    }
    // Nor can a model whose features, all of them in view, could not support a confident
    // residual: the convergence decision would never accept it. The check asks for a margin:
    // online a frame matches about half the model, which scales the uncertainty by sqrt(2).
    {
      servo::ConfidenceOptions margin = controller_options_.confidence;
      margin.pixel_sigma *= std::numbers::sqrt2;
      const auto& all = taught.model.features.keypoints;
      const servo::Confidence c = servo::assess_confidence(all, {}, taught.model.face_plane(), intrinsics_.lambda(),
                                                           servo::hull_area(all), margin);
      if (!c.high) {
        out.min_features_used = 0;
        out.final_task_error = task_error(i);
        std::string why = c.reason;
        if (const auto at = why.find("; "); at != std::string::npos) why = why.substr(at + 2, why.size() - at - 3);
        out.failure = "teaching " + taught.name + " failed: " + std::to_string(out.reference_features) +
                      " verified features cannot support a confident pose even all in view (" + why +
                      "); the texture has too few stable features spread over the face";
        return true;
      }
    }
    return false;
  }

  /// The servo stage: one frame per control period through the target's pipeline, the twist to
  /// the gripper after the latency, until the sequencer starts the approach (or the step limit,
  /// or an arm fault).
  void servo_target(std::size_t i, const TaughtTarget& taught, const grasp::SequencerOptions& so,
                    grasp::Sequencer& sequencer, TargetOutcome& out) {
    // The perception-to-twist pipeline for this target: the model's SIFT settings, its
    // geometric check, its views, the law with its face plane and depths; the fast pipeline when
    // the scenario asks (episode.tracking), a new one for each target.
    servo::VisualServoOptions vo;
    vo.sift = s_.sift;
    vo.matcher = s_.matcher;
    vo.controller = controller_options_;
    vo.tracking = s_.tracking;
    // The taught targets outlive the episode's loop: the pipeline refers to the model, no copy.
    servo::VisualServo pipeline(servo::borrowed(taught.model), vo);
    const servo::ControllerOptions& co = controller_options_;
    // Servo: one frame per control period until the sequencer starts the approach.
    std::deque<servo::Vector6d> recent;  // the last residual estimates (control.residual_window)
    grasp::ServoResidual last_residual{std::numeric_limits<double>::quiet_NaN(),
                                       std::numeric_limits<double>::quiet_NaN(), false, ""};
    servo::Confidence last_confidence;
    int step = 0;
    while (sequencer.state() == grasp::State::kServo) {
      if (step >= s_.control.max_steps) {
        // Why not: the last residual against the tolerance, and what the features could resolve.
        char text[320];
        std::snprintf(
            text, sizeof text,
            "servo did not converge within %d steps (residual %.2f mm / %.2f deg, tolerance %.2f mm / %.2f deg",
            s_.control.max_steps, 1e3 * last_residual.translation, last_residual.rotation * 180.0 / std::numbers::pi,
            1e3 * so.translation_tolerance, so.rotation_tolerance * 180.0 / std::numbers::pi);
        out.failure = text;
        if (std::isfinite(last_confidence.sigma_translation)) {
          std::snprintf(text, sizeof text, "; the features resolve %.2f mm / %.2f deg",
                        1e3 * last_confidence.sigma_translation,
                        last_confidence.sigma_rotation * 180.0 / std::numbers::pi);
          out.failure += text;
        }
        out.failure += ")";
        break;
      }
      const cv::Mat frame = render(servo_frames_++);
      if (co.aggregate_alpha_beta && gripper_->arm() != nullptr) pipeline.set_aggregate_axis(aggregate_axis());
      const servo::ServoOutput servo_out = pipeline.step(frame);
      const servo::KeypointSet& current = servo_out.current;
      const servo::MatchResult& matched = servo_out.matched;
      const bool described = servo_out.sift_frame;  // `current` carries descriptors (a SIFT frame)
      const servo::ControlOutput& control = servo_out.control;
      const servo::Diagnostics& d = control.diagnostics;
      // The staged controller's search turns the camera with nothing matched yet: a motion, but
      // no residual to converge on.
      const bool searching = d.phase == servo::Phase::kSearch;
      const bool ok = (d.used >= s_.control.min_features || searching) && std::isfinite(d.normalised_error) &&
                      control.twist.value.allFinite();

      StepRecord row;
      row.time = world_->time();
      row.target = taught.name;
      row.state = grasp::State::kServo;
      row.step = step;
      row.frame = frame_index_;
      row.detected = static_cast<int>(current.size());
      row.matched = static_cast<int>(matched.matches.size());
      row.used = d.used;
      row.feature_error = d.feature_error;
      // The convergence decision's residual: the per-axis median of the last few estimates
      // (the staged controller's own estimate is filtered already).
      servo::Vector6d estimate = d.axis_error;
      const int window = co.kind == servo::ControllerKind::kStaged ? 1 : s_.control.residual_window;
      if (ok && !searching && estimate.allFinite()) {
        recent.push_back(estimate);
        while (static_cast<int>(recent.size()) > window) recent.pop_front();
        estimate = servo::per_axis_median(recent);
      } else {
        recent.clear();
      }
      const grasp::ServoResidual residual =
          searching
              ? grasp::ServoResidual{1.0, std::numbers::pi, false, "searching"}  // far: never within tolerance
              : grasp::ServoResidual{estimate.head<3>().cwiseAbs().maxCoeff(), estimate.tail<3>().cwiseAbs().maxCoeff(),
                                     d.confidence.high, d.confidence.reason};
      // No residual exists while the staged controller searches: NaN in the log (not its sentinel).
      row.residual_translation = searching ? std::numeric_limits<double>::quiet_NaN() : residual.translation;
      row.residual_rotation = searching ? std::numeric_limits<double>::quiet_NaN() : residual.rotation;
      row.twist = ok ? control.twist.value : servo::Vector6d::Zero();
      row.task = task_error(i);
      const std::string view_note = d.view > 0 ? " (reference view " + std::to_string(d.view) + ")" : "";
      const std::string perception = s_.tracking ? (described ? " [sift]" : " [tracked]") : "";
      if (ok && d.status == servo::StepStatus::kOk && d.phase != servo::Phase::kNone) {
        row.phase = d.phase;
        row.phase_detail = servo::to_string(d.phase) + view_note + perception;
        row.status = "ok: " + row.phase_detail;
      } else {
        row.servo_status = ok || d.holds() ? d.status : servo::StepStatus::kHold;
        row.status = (ok || d.holds() ? d.status_text() : "hold: features lost (" + std::to_string(d.used) + " used)") +
                     perception;
      }
      push(row);
      if (options_.video_sink) anchor_video_marks(row, servo::to_string(d.phase), matched.matches, current, taught);
      out.min_features_used = std::min(out.min_features_used, d.used);
      if (options_.frame_sink) emit_frame(frame, row, matched.matches, current, taught);
      ++frame_index_;

      // Look-then-move: the command starts `latency` after the frame and lasts one period. Lost
      // features: drop what is queued and hold still.
      if (ok) {
        pending_.push_back({step_count_ + latency_steps_, control.twist.value / s_.control.period});
      } else {
        pending_.clear();
        active_until_ = -1;
        gripper_->stop();
      }
      if (ok && !searching) {
        last_residual = residual;
        last_confidence = d.confidence;
      }
      sequencer.on_servo_step(residual, ok, world_->time());
      ++step;
      out.iterations = step;
      if (sequencer.state() != grasp::State::kServo) break;
      advance(period_steps_, taught.name, nullptr);
      if (!arm_fault_.empty()) break;
    }
  }

  /// The grasp stage: from a converged servo, stop and measure, then approach, close, lift,
  /// verify and place through the sequencer.
  void grasp_target(std::size_t i, const TaughtTarget& taught, grasp::Sequencer& sequencer, TargetOutcome& out) {
    // The approach starts from where the servo converged: stop (no queued motion), measure.
    pending_.clear();
    active_until_ = -1;
    gripper_->stop();
    for (int k = 0; k < 200 && !gripper_->motion_done() && arm_fault_.empty(); ++k) step_once();
    out.final_task_error = task_error(i);
    out.converged = sequencer.state() == grasp::State::kApproach;
    if (out.min_features_used == std::numeric_limits<int>::max()) out.min_features_used = 0;

    if (out.converged) {
      // Scripted occluders triggered by the approach start now (scenes: `trigger: approach`).
      world_->fire("approach");
      advance(std::llround(120.0 / dt_), taught.name, &sequencer, i);
      if (!sequencer.finished() && arm_fault_.empty()) out.failure = "grasp sequence did not finish within 120 s";
    }
  }

  /// The target's outcome and its last log row.
  void finish_target(std::size_t i, const TaughtTarget& taught, const grasp::Sequencer& sequencer, TargetOutcome& out) {
    if (!arm_fault_.empty() && out.failure.empty()) out.failure = "arm: " + arm_fault_;
    if (sequencer.state() == grasp::State::kFailed && out.failure.empty()) out.failure = sequencer.failure();
    out.grasped = sequencer.grasped() && sequencer.state() == grasp::State::kDone;
    out.lift_height_m = sequencer.lift_height_m();
    if (!out.grasped && out.failure.empty()) out.failure = "not grasped";
    StepRecord row;
    row.time = world_->time();
    row.target = taught.name;
    row.state = out.grasped ? grasp::State::kDone : grasp::State::kFailed;
    row.task = task_error(i);
    row.status = out.grasped ? "grasped" : out.failure;
    push_with_frame(row);
    set_video_state(row.state);
    video_.failure = out.failure;
  }

  /// One physics step of the gripper and the world, and a video frame when one is due.
  void physics_step() {
    gripper_->step_n(1);
    ++step_count_;
    if (options_.video_sink && step_count_ >= std::llround(static_cast<double>(video_frames_) * steps_per_video_frame_))
      video_frame();
  }

  // --- the demo video (video.hpp): its own views, rendered at a fixed simulated frame period ---

  /// A matched feature of the last servo frame, carried with the object so that its mark stays on
  /// the feature while the camera moves between servo frames (display only).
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
  };

  void start_video(const Eigen::Isometry3d& X_WC0) {
    std::vector<Eigen::Isometry3d> cameras{X_WC0};
    for (std::size_t i = 0; i < s_.targets.size(); ++i) cameras.push_back(start_camera_pose(i));
    observer_.emplace(make_observer(s_, *world_, gripper_->draw_items(), cameras, options_.observer_size));
    steps_per_video_frame_ = 1.0 / (options_.video_fps * dt_);
    // The wrist camera of the video: the servo's camera scaled to the video's size.
    const sim::PinholeCamera& c = s_.scene.camera;
    wrist_scale_ = std::min(static_cast<double>(options_.wrist_size.width) / c.width,
                            static_cast<double>(options_.wrist_size.height) / c.height);
    wrist_camera_ = c;
    wrist_camera_.width = static_cast<int>(std::lround(c.width * wrist_scale_));
    wrist_camera_.height = static_cast<int>(std::lround(c.height * wrist_scale_));
    wrist_camera_.fx = c.fx * wrist_scale_;
    wrist_camera_.fy = c.fy * wrist_scale_;
    wrist_camera_.cx = (c.cx + 0.5) * wrist_scale_ - 0.5;
    wrist_camera_.cy = (c.cy + 0.5) * wrist_scale_ - 0.5;
    video_frame();  // at t = 0
  }

  void set_video_state(grasp::State state) {
    if (!options_.video_sink) return;
    if (state != video_.state && state != grasp::State::kServo) {
      video_.marks.clear();
      video_.counts = false;
    }
    if (state == grasp::State::kServo && video_.state != grasp::State::kServo) video_.counts = false;
    video_.state = state;
  }

  void anchor_video_marks(const StepRecord& row, const std::string& phase, const std::vector<servo::Match>& matches,
                          const servo::KeypointSet& current, const TaughtTarget& taught) {
    VideoOverlay& o = video_.servo;
    o.step = row.step;
    o.phase = phase;
    o.detected = row.detected;
    o.matched = row.matched;
    o.used = row.used;
    o.residual_mm = 1e3 * row.residual_translation;
    o.residual_deg = row.residual_rotation * 180.0 / std::numbers::pi;
    o.status = row.status;
    video_.counts = true;
    video_.marks.clear();
    // Each match's ray through the camera, cut with the object's top face (ground truth, for the
    // picture only), kept in the object's frame.
    const Eigen::Isometry3d X_WO = world_->pose(taught.name);
    const Eigen::Isometry3d X_OR = taught.X_OR();
    const Eigen::Isometry3d X_RC = (X_WO * X_OR).inverse() * gripper_->camera_pose();
    const auto& reference = taught.model.features.keypoints;
    for (const servo::Match& m : matches) {
      const auto& c = current.keypoints[static_cast<std::size_t>(m.current)];
      const auto& r = reference[static_cast<std::size_t>(m.reference)];
      const Eigen::Vector3d ray =
          X_RC.linear() * Eigen::Vector3d(c.u / intrinsics_.lambda(), c.v / intrinsics_.lambda(), 1.0);
      if (std::abs(ray.z()) < 1e-9) continue;
      const double depth = (taught.model.z_ref - X_RC.translation().z()) / ray.z();
      if (!(depth > 0.0)) continue;
      const Eigen::Vector3d p_R = X_RC.translation() + depth * ray;
      video_.marks.push_back({X_OR * p_R, cv::Point2d(r.u + intrinsics_.cx, r.v + intrinsics_.cy)});
    }
  }

  void video_frame() {
    VideoFrame f;
    f.index = video_frames_++;
    f.target_index = video_.target;
    const std::string& target = s_.targets[video_.target].name;
    const std::vector<sim::DrawItem> robot = gripper_->draw_items();
    f.observer = renderer_.render(observer_view(s_, *world_, *observer_, robot, options_.observer_shadows));
    sim::SceneView wrist = sim::make_scene_view(s_.scene, *world_, 0);
    wrist.camera = wrist_camera_;
    wrist.X_WC = gripper_->camera_pose();
    wrist.items.insert(wrist.items.end(), robot.begin(), robot.end());
    wrist.noise_sigma = 0.0;
    f.wrist = renderer_.render(wrist);
    if (video_.state == grasp::State::kServo && !video_.marks.empty()) {
      const Eigen::Isometry3d X_WO = world_->pose(target);
      const Eigen::Isometry3d X_CW = gripper_->camera_pose().inverse();
      for (const AnchoredMark& m : video_.marks) {
        const auto px = wrist_camera_.project(X_CW * (X_WO * m.p_O));
        if (!px) continue;
        f.marks.push_back({cv::Point2d(px->x(), px->y()), cv::Point2d((m.reference.x + 0.5) * wrist_scale_ - 0.5,
                                                                      (m.reference.y + 0.5) * wrist_scale_ - 0.5)});
      }
    }
    // Labels on the observer view: the target, and the occluders.
    const Eigen::Isometry3d X_CW_observer = observer_->pose(world_->time()).inverse();
    auto label = [&](const Eigen::Vector3d& p_W, const std::string& text, bool is_target) {
      if (const auto px = observer_->camera().project(X_CW_observer * p_W))
        f.labels.push_back({{px->x(), px->y()}, text, is_target});
    };
    label(world_->pose(target).translation(), "target: " + target, true);
    for (const std::string& name : world_->occluder_names()) label(world_->pose(name).translation(), "occluder", false);

    VideoOverlay& o = f.overlay;
    if (video_.counts) o = video_.servo;
    o.counts = video_.counts && video_.state == grasp::State::kServo;
    o.target_number = static_cast<int>(video_.target) + 1;
    o.target_count = static_cast<int>(s_.targets.size());
    o.target = target;
    o.state = video_.state;
    o.time = world_->time();
    o.failure = video_.failure;
    if (video_.state != grasp::State::kServo) {
      o.step = -1;
      std::ostringstream os;
      os.setf(std::ios::fixed);
      os.precision(1);
      const double rise = world_->pose(target).translation().z() - video_.object_z0;
      os << "Gripper opening " << 1e3 * gripper_->opening() << " mm"
         << (gripper_->in_contact_with(target) ? ", both fingers on the object" : "") << "; " << target;
      if (rise < 0.003)
        os << " on the table";
      else
        os << " lifted " << 1e3 * rise << " mm";
      o.status = os.str();
    } else if (!video_.counts) {
      o.status = "waiting for the first servo frame";
    }
    options_.video_sink(f);
  }

  void check_distractors(TargetOutcome& outcome) {
    for (std::size_t k = 0; k < s_.distractors.size(); ++k) {
      const double rise = world_->pose(s_.distractors[k]).translation().z() - distractor_z0_[k];
      if (rise > 0.03 && outcome.failure.empty()) {
        outcome.failure = "distractor '" + s_.distractors[k] + "' was lifted";
        outcome.grasped = false;
      }
    }
  }

  void emit_frame(const cv::Mat& frame, const StepRecord& row, const std::vector<servo::Match>& matches,
                  const servo::KeypointSet& current, const TaughtTarget& taught) {
    FrameInfo info;
    info.index = frame_index_;
    info.target = row.target;
    info.state = row.state;
    info.step = row.step;
    const auto& ref = taught.model.features.keypoints;
    for (const servo::Match& m : matches) {
      const auto& c = current.keypoints[static_cast<std::size_t>(m.current)];
      const auto& r = ref[static_cast<std::size_t>(m.reference)];
      info.matches.push_back({cv::Point2d(c.u + intrinsics_.cx, c.v + intrinsics_.cy),
                              cv::Point2d(r.u + intrinsics_.cx, r.v + intrinsics_.cy)});
    }
    std::ostringstream os;
    os.setf(std::ios::fixed);
    os.precision(1);
    os << row.target << " step " << row.step << "  matched " << row.matched << " used " << row.used << "  |dx| "
       << row.task.max_translation_mm() << " mm";
    info.caption = os.str();
    const std::string phase = row.phase != servo::Phase::kNone ? " (" + row.phase_detail + ")" : "";
    char line1[200], line2[200];
    std::snprintf(line1, sizeof line1, "%s  SERVO step %d%s  t = %.2f s  frame %lld", row.target.c_str(), row.step,
                  phase.c_str(), row.time, frame_index_);
    if (std::isfinite(row.residual_translation))
      std::snprintf(line2, sizeof line2, "residual %.2f mm %.2f deg  matched %d  used %d  (%d detected)",
                    1e3 * row.residual_translation, row.residual_rotation * 180.0 / std::numbers::pi, row.matched,
                    row.used, row.detected);
    else
      std::snprintf(line2, sizeof line2, "residual -  matched %d  used %d  (%d detected)  %s", row.matched, row.used,
                    row.detected, row.status.c_str());
    info.caption_lines = {line1, line2};
    options_.frame_sink(frame, info);
  }

  /// The camera's xy-plane rotation axis that a 5-DOF arm can turn about: perpendicular to the
  /// rotational part of the camera twist it cannot make.
  Eigen::Vector2d aggregate_axis() const {
    const robot::Vector6d u_W = robot::uncontrollable_twist(gripper_->arm()->jacobian_world());
    const Eigen::Vector3d w_C = gripper_->camera_pose().linear().transpose() * u_W.tail<3>();
    const Eigen::Vector2d a(-w_C.y(), w_C.x());
    return a.norm() > 1e-6 ? Eigen::Vector2d(a.normalized()) : Eigen::Vector2d::UnitX();
  }

  const Scenario& s_;
  const std::vector<TaughtTarget>& taught_;
  grasp::GripperDescription gripper_description_;
  std::string arm_fault_;  ///< the arm's fault once it stopped
  sim::Renderer& renderer_;
  const EpisodeOptions& options_;
  servo::Intrinsics intrinsics_;
  servo::ControllerOptions controller_options_;

  std::unique_ptr<sim::World> world_;
  std::unique_ptr<grasp::Gripper> gripper_;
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
  // The demo video.
  std::optional<Observer> observer_;
  sim::PinholeCamera wrist_camera_;
  double wrist_scale_ = 1.0;
  double steps_per_video_frame_ = 16.0;
  long long video_frames_ = 0;
  VideoState video_;
};

}  // namespace

EpisodeResult run_episode(const Scenario& scenario, const std::vector<TaughtTarget>& taught, sim::Renderer& renderer,
                          const EpisodeOptions& options) {
  if (taught.size() != scenario.targets.size())
    throw ScenarioError(scenario.file.string() + ": taught targets do not match the scenario's targets");
  EpisodeRunner runner(scenario, taught, renderer, options);
  return runner.run();
}

}  // namespace siftservo::demo
