// The episode's state machine, Episode::Impl (episode_impl.hpp): reset, the targets in turn, the
// servo step, the grasp; episode_step.cpp puts the step interface and run_episode over it.
#include "siftservo/demo/episode.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

#include "episode_impl.hpp"
#include "siftservo/demo/recording.hpp"
#include "siftservo/demo/robot_setup.hpp"
#include "siftservo/grasp/camera.hpp"
#include "siftservo/robot/kinematics.hpp"
#include "siftservo/servo/controller.hpp"
#include "siftservo/servo/geometry.hpp"

namespace siftservo::demo {

namespace {

/// Clutter's step-limit grasp: a residual within this many times the precision stop's tolerances
/// (a servo that hovers just above them; farther off, a true error of 3 mm passed the capture
/// region's test in the clutter part).
constexpr double kHoverFactor = 4.0;

/// splitmix64: the next seedless reset's seed from the last one.
std::uint64_t next_seed(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30U)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27U)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31U);
}

}  // namespace

Episode::Impl::Impl(Scenario scenario, std::vector<TaughtTarget> taught, sim::Renderer& renderer,
                    EpisodeOptions options)
    : s_(std::move(scenario)),
      taught_(std::move(taught)),
      renderer_(renderer),
      options_(std::move(options)),
      intrinsics_(grasp::servo_intrinsics(s_.scene.camera)) {
  if (taught_.size() != s_.targets.size())
    throw ScenarioError(s_.file.string() + ": taught targets do not match the scenario's targets");
  original_ = s_;
}

void Episode::Impl::start(std::optional<std::uint64_t> seed) {
  // A fresh episode on the scenario as written, randomised by the seed when it says so.
  gripper_.reset();
  world_.reset();
  s_ = original_;
  seed_ = seed.value_or(next_seed_.value_or(s_.scene.seed));
  next_seed_ = next_seed(seed_);
  s_.scene.seed = seed_;
  draw_ = apply_randomization(s_, taught_, seed_);
  arm_fault_.clear();
  step_count_ = frame_index_ = servo_frames_ = 0;
  pending_.clear();
  active_until_ = -1;
  distractor_z0_.clear();
  result_ = EpisodeResult{};
  started_at_ = std::chrono::steady_clock::now();
  next_ = 0;
  order_.resize(s_.targets.size());
  for (std::size_t k = 0; k < order_.size(); ++k) order_[k] = k;
  pick_.reset();
  neighbours_at_start_.clear();
  cleared_.clear();
  run_.reset();
  truncated_ = false;
  observation_.reset();
  perception_.reset();
  observer_.reset();
  video_frames_ = 0;
  video_ = VideoState{};
  last_failed_.reset();
  lift_start_z_.reset();

  controller_options_ = s_.controller;
  if (options_.controller) controller_options_.kind = *options_.controller;
  gripper_description_ = gripper_for_robot(s_);
  result_.controller = servo::controller_name(controller_options_.kind);
  world_ = sim::make_world(s_.scene);
  moving_scene_ = world_->has_conveyor();
  feedforward_ = s_.control.feedforward == ControlTiming::Feedforward::kOn ||
                 (s_.control.feedforward == ControlTiming::Feedforward::kAuto && moving_scene_);
  dt_ = world_->time_step();
  period_steps_ = std::max(1LL, std::llround(s_.control.period / dt_));
  latency_steps_ = std::llround(s_.control.latency / dt_);

  // The gripper starts at the first target's start pose (or the scenario's camera pose).
  Eigen::Isometry3d X_WC0 = s_.start_camera_pose.value_or(start_camera_pose(0));
  if (s_.start_camera_pose && draw_.moved) X_WC0 = X_WC0 * draw_.start_offsets[0];
  const Eigen::Isometry3d X_WP0 = palm_for_camera(gripper_description_, X_WC0);
  if (s_.robot.is_arm()) {
    // The arm stands in front of the targets; its joints start where the palm's start pose is.
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < taught_.size(); ++k) {
      const Eigen::Vector3d p = draw_.moved
                                    ? Eigen::Vector3d(draw_.placements[k] * taught_[k].geometry.X_WO.translation())
                                    : Eigen::Vector3d(taught_[k].geometry.X_WO.translation());
      centre += p / static_cast<double>(taught_.size());
    }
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
  result_.randomized = draw_.values;
}

bool Episode::Impl::next_target() {
  run_.reset();
  perception_.reset();
  while (next_ < order_.size()) {
    pick_.reset();
    if (s_.order == Scenario::Order::kAuto && next_ > 0 && arm_fault_.empty()) settle_clutter();
    if (s_.order == Scenario::Order::kAuto && arm_fault_.empty() && !choose_next()) return false;
    const std::size_t i = order_[next_++];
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
    if (pick_) {
      gripper_->set_open_width(pick_->opening);
      gripper_->open();
      video_.number = pick_->rank;
      video_.pick = pick_->under.empty() ? "nothing on it" : "under " + pick_->under.front();
      video_.pick += pick_->jaw_contacts.empty() ? ", jaws free" : ", jaws touch " + pick_->jaw_contacts.front();
      char share[48];
      std::snprintf(share, sizeof share, ", face %.0f %% in view", 100.0 * pick_->visible_share);
      video_.pick += share;
    }
    if (s_.order == Scenario::Order::kAuto ? next_ > 1 || i > 0 : i > 0) transfer(i);
    const TaughtTarget& taught = taught_[i];
    TargetRun r;
    r.index = i;
    r.out.name = taught.name;
    r.out.pick = pick_;
    if (s_.order == Scenario::Order::kAuto) {
      r.X_WR_prior = world_->pose(taught.name) * taught.X_OR();
      start_disturbance(i);
      if (pick_) {
        StepRecord row;
        row.time = world_->time();
        row.target = taught.name;
        row.state = grasp::State::kTransfer;
        row.task = task_error(i);
        row.status = "pick " + pick_->reason;
        push(row);
      }
    }
    r.out.reference_features = static_cast<int>(taught.model.features.size());
    r.out.min_features_used = std::numeric_limits<int>::max();
    // A model that can never servo ends here with the reason.
    if (refused_at_teaching(i, taught, r.out)) {
      record_outcome(std::move(r.out));
      continue;
    }
    // Auto order: an object that fell off the table while the arm went to it is not servoed.
    if (s_.order == Scenario::Order::kAuto && off_table(taught.name)) {
      r.out.final_task_error = task_error(i);
      r.out.failure = "not attempted: " + taught.name + " fell off the table";
      record_outcome(std::move(r.out));
      continue;
    }
    video_.target = i;
    video_.object_z0 = world_->pose(taught.name).translation().z();
    set_video_state(grasp::State::kServo);
    r.so = s_.sequencer.options;
    r.so.approach_offset = pick_ ? pick_->approach_offset : taught.geometry.approach_offset;
    r.so.X_W_drop = drop_pose(s_, i);
    if (s_.order == Scenario::Order::kAuto) {
      // The palm keeps the yaw it grasps with on the way to the drop: the wrist turns only between
      // the drop and the next target (a fixed drop yaw let the turns add up to the wrist's limit).
      const Eigen::Matrix3d R =
          palm_for_camera(gripper_description_, world_->pose(taught.name) * taught.X_OR()).linear();
      r.so.X_W_drop.linear() = servo::rotation_z(std::atan2(R(1, 0), R(0, 0))) * servo::rotation_x(std::numbers::pi);
    }
    try {
      r.sequencer.emplace(r.so);
    } catch (const sim::SimError& e) {  // the sequencer's options out of range: name the file and the target
      throw ScenarioError(s_.file.string() + ": target " + taught.name + ": " + e.what());
    }
    r.sequencer->reset(world_->time());
    // The perception-to-twist pipeline for this target: the model's SIFT settings, its
    // geometric check, its views, the law with its face plane and depths; the fast pipeline when
    // the scenario asks (episode.tracking), a new one for each target.
    servo::VisualServoOptions vo;
    vo.sift = s_.sift;
    vo.matcher = s_.matcher;
    vo.controller = controller_options_;
    vo.tracking = s_.tracking;
    vo.first_octave_from_model = s_.sift_first_octave_from_model;
    // The taught targets outlive the pipeline: it refers to the model, no copy.
    r.pipeline.emplace(servo::borrowed(taught.model), vo);
    if (feedforward_) r.motion.emplace(s_.control.motion);
    run_.emplace(std::move(r));
    return true;
  }
  return false;
}

const Observation& Episode::Impl::observe() {
  if (!observation_) {
    Observation o;
    o.image = timed(result_.times.servo_render, [&] { return render(servo_frames_++); });
    o.X_WC = gripper_->camera_pose();
    if (gripper_->arm() != nullptr) o.joints = gripper_->arm()->q();
    o.gripper_opening = gripper_->opening();
    o.time = world_->time();
    observation_.emplace(std::move(o));
  }
  return *observation_;
}

const Episode::Impl::Perception& Episode::Impl::perceive() {
  if (perception_) return *perception_;
  TargetRun& t = *run_;
  const cv::Mat frame = observe().image;
  const servo::ControllerOptions& co = controller_options_;
  if (co.aggregate_alpha_beta && gripper_->arm() != nullptr) t.pipeline->set_aggregate_axis(aggregate_axis());
  Perception p;
  apply_region_prior(t, observe().X_WC);
  // A target tracked by its edges starts from where the kinematics put it: the taught pose, or
  // where the pick saw it.
  if (taught_[t.index].model.edges)
    t.pipeline->set_pose_prior(observe().X_WC.inverse() *
                               (t.X_WR_prior ? *t.X_WR_prior : taught_[t.index].geometry.X_WR));
  p.out = timed(result_.times.perception, [&] { return t.pipeline->step(frame); });
  const servo::ControlOutput& control = p.out.control;
  const servo::Diagnostics& d = control.diagnostics;
  // The staged controller's search turns the camera with nothing matched yet: a motion, but no
  // residual to converge on.
  p.searching = d.phase == servo::Phase::kSearch;
  p.ok = (d.used >= s_.control.min_features || p.searching) && std::isfinite(d.normalised_error) &&
         control.twist.value.allFinite();
  // The convergence decision's residual: the per-axis median of the last few estimates (the
  // staged controller's own estimate is filtered already).
  servo::Vector6d estimate = d.axis_error;
  const int window = co.kind == servo::ControllerKind::kStaged ? 1 : s_.control.residual_window;
  if (p.ok && !p.searching && estimate.allFinite()) {
    t.recent.push_back(estimate);
    while (static_cast<int>(t.recent.size()) > window) t.recent.pop_front();
    estimate = servo::per_axis_median(t.recent);
  } else {
    t.recent.clear();
  }
  p.estimate = estimate;
  p.residual = p.searching ? grasp::ServoResidual{1.0, std::numbers::pi, false, "searching"}  // never within tolerance
                           : grasp::ServoResidual{estimate.head<3>().cwiseAbs().maxCoeff(),
                                                  estimate.tail<3>().cwiseAbs().maxCoeff(), d.confidence.high,
                                                  d.confidence.reason};
  if (s_.sequencer.stop == SequencerSettings::Stop::kCapture && !p.searching) {
    // The grasp stop: the grasp frame's estimate and its uncertainty inside the capture region.
    std::string why;
    p.residual.within =
        p.ok && grasp::within_capture(taught_[t.index].geometry.capture, estimate, d.confidence, 2.0, &why);
    p.residual.doubt = why;
  }
  // Clutter: matches that put the target elsewhere are a look-alike's: hold still, as when lost.
  t.elsewhere = p.searching ? std::string() : elsewhere(t, d, observe().X_WC);
  if (!t.elsewhere.empty()) p.ok = false;
  perception_.emplace(std::move(p));
  return *perception_;
}

bool Episode::Impl::servo_once(const servo::Vector6d* user) {
  TargetRun& t = *run_;
  const TaughtTarget& taught = taught_[t.index];
  TargetOutcome& out = t.out;
  grasp::Sequencer& sequencer = *t.sequencer;
  const grasp::SequencerOptions& so = t.so;
  // A caller's step after the sequencer decided convergence: the servo goes on.
  if (user != nullptr && sequencer.state() == grasp::State::kApproach) sequencer.reset(world_->time());
  if (t.step >= s_.control.max_steps && s_.order == Scenario::Order::kAuto && t.last_estimate && t.elsewhere.empty() &&
      t.last_residual.translation <= kHoverFactor * so.translation_tolerance &&
      t.last_residual.rotation <= kHoverFactor * so.rotation_tolerance &&
      grasp::within_capture(taught.geometry.capture, *t.last_estimate, t.last_confidence, 2.0)) {
    // Clutter (episode.order auto): a servo that hovers just above the precision stop at its
    // step limit (within kHoverFactor times its tolerances), with the grasp frame's confident
    // estimate inside the gripper's capture region (the grasp stop of `sequencer.tolerance:
    // capture`), goes on to the grasp instead of failing.
    sequencer.begin_approach(world_->time());
    StepRecord row;
    row.time = world_->time();
    row.target = taught.name;
    row.state = grasp::State::kApproach;
    row.task = task_error(t.index);
    char text[200];
    std::snprintf(text, sizeof text, "the capture stop at the step limit (residual %.2f mm / %.2f deg)",
                  1e3 * t.last_residual.translation, t.last_residual.rotation * 180.0 / std::numbers::pi);
    row.status = text;
    push(row);
    t.servo_over = true;
    return false;
  }
  if (t.step >= s_.control.max_steps) {
    // Why not: the last residual against the tolerance, and what the features could resolve.
    char text[320];
    std::snprintf(text, sizeof text,
                  "servo did not converge within %d steps (residual %.2f mm / %.2f deg, tolerance %.2f mm / %.2f deg",
                  s_.control.max_steps, 1e3 * t.last_residual.translation,
                  t.last_residual.rotation * 180.0 / std::numbers::pi, 1e3 * so.translation_tolerance,
                  so.rotation_tolerance * 180.0 / std::numbers::pi);
    out.failure = text;
    if (std::isfinite(t.last_confidence.sigma_translation)) {
      std::snprintf(text, sizeof text, "; the features resolve %.2f mm / %.2f deg",
                    1e3 * t.last_confidence.sigma_translation,
                    t.last_confidence.sigma_rotation * 180.0 / std::numbers::pi);
      out.failure += text;
    }
    out.failure += ")";
    if (next_ == order_.size() && t.index + 1 == s_.targets.size()) truncated_ = true;
    t.servo_over = true;
    return false;
  }
  const Perception& p = perceive();
  const servo::KeypointSet& current = p.out.current;
  const servo::MatchResult& matched = p.out.matched;
  const bool described = p.out.sift_frame;  // `current` carries descriptors (a SIFT frame)
  const servo::ControlOutput& control = p.out.control;
  const servo::Diagnostics& d = control.diagnostics;
  const bool ok = p.ok;
  const bool searching = p.searching;
  const grasp::ServoResidual& residual = p.residual;

  StepRecord row;
  row.time = world_->time();
  row.target = taught.name;
  row.state = grasp::State::kServo;
  row.step = t.step;
  row.frame = frame_index_;
  row.detected = static_cast<int>(current.size());
  row.matched = static_cast<int>(matched.matches.size());
  row.used = d.used;
  row.feature_error = d.feature_error;
  // No residual exists while the staged controller searches: NaN in the log (not its sentinel).
  row.residual_translation = searching ? std::numeric_limits<double>::quiet_NaN() : residual.translation;
  row.residual_rotation = searching ? std::numeric_limits<double>::quiet_NaN() : residual.rotation;
  row.twist = ok ? control.twist.value : servo::Vector6d::Zero();
  row.task = task_error(t.index);
  if (t.motion && user == nullptr) track_target(p, row);
  if (moving_scene_ && ok && !searching) note_tracking_error(row.task);
  const std::string view_note = d.view > 0 ? " (reference view " + std::to_string(d.view) + ")" : "";
  // Which perception drove the step: the mesh's edges, or (with the fast pipeline) SIFT or tracking.
  const servo::EdgeTrack* edges = p.out.edge_track ? &*p.out.edge_track : nullptr;
  const std::string perception = edges != nullptr ? (edges->ok ? " [edges]" : " [" + edges->reason + "]")
                                 : s_.tracking    ? (described ? " [sift]" : " [tracked]")
                                                  : "";
  if (ok && d.status == servo::StepStatus::kOk && d.phase != servo::Phase::kNone) {
    row.phase = d.phase;
    row.phase_detail = servo::to_string(d.phase) + view_note + perception;
    row.status = "ok: " + row.phase_detail;
  } else {
    row.servo_status = ok || d.holds() ? d.status : servo::StepStatus::kHold;
    row.status = (ok || d.holds()       ? d.status_text()
                  : t.elsewhere.empty() ? "hold: features lost (" + std::to_string(d.used) + " used)"
                                        : "hold: " + t.elsewhere) +
                 perception;
  }
  if (user != nullptr) {
    // The caller's twist moved the camera; the pipeline's status stays beside it.
    row.twist = *user * s_.control.period;
    row.status = "external twist; pipeline " + row.status;
  }
  push(row);
  if (options_.step_sink)
    options_.step_sink(StepSample{observation_->image, observation_->X_WC, row, p.out, taught.model.features.keypoints,
                                  intrinsics_, s_.control.period});
  if (options_.video_sink) anchor_video_marks(row, servo::to_string(d.phase), matched.matches, current, taught);
  out.min_features_used = std::min(out.min_features_used, d.used);
  if (options_.frame_sink) emit_frame(observation_->image, row, matched.matches, current, taught);
  ++frame_index_;

  // Look-then-move: the command starts `latency` after the frame and lasts one period. Lost
  // features: drop what is queued and hold still. The caller's twist is always commanded.
  if (user != nullptr) {
    pending_.push_back({step_count_ + latency_steps_, *user});
  } else if (ok) {
    pending_.push_back({step_count_ + latency_steps_, control.twist.value / s_.control.period});
  } else {
    pending_.clear();
    active_until_ = -1;
    gripper_->stop();
  }
  if (ok && !searching) {
    t.last_residual = residual;
    t.last_confidence = d.confidence;
    t.last_estimate = p.estimate;
  }
  if (user == nullptr) sequencer.on_servo_step(residual, ok, world_->time());
  ++t.step;
  out.iterations = t.step;
  if (sequencer.state() != grasp::State::kServo) {
    t.servo_over = true;
    return false;
  }
  advance(period_steps_, taught.name, nullptr);
  if (!arm_fault_.empty()) {
    t.servo_over = true;
    return false;
  }
  return true;
}

bool Episode::Impl::waiting_for_grasp() const { return run_ && run_->sequencer->state() == grasp::State::kApproach; }

void Episode::Impl::end_target(bool force) {
  TargetRun& t = *run_;
  const std::size_t i = t.index;
  const TaughtTarget& taught = taught_[i];
  grasp::Sequencer& sequencer = *t.sequencer;
  TargetOutcome& out = t.out;
  // The approach starts from where the servo converged: stop (no queued motion), measure.
  pending_.clear();
  active_until_ = -1;
  gripper_->stop();
  for (int k = 0; k < 200 && !gripper_->motion_done() && arm_fault_.empty(); ++k) step_once();
  out.final_task_error = task_error(i);
  out.converged = sequencer.state() == grasp::State::kApproach;
  if (out.min_features_used == std::numeric_limits<int>::max()) out.min_features_used = 0;
  // A grasp asked for where the sequencer did not decide convergence (a caller's own law).
  if (force && sequencer.state() == grasp::State::kServo && arm_fault_.empty()) {
    sequencer.begin_approach(world_->time());
    out.failure.clear();
  }
  if (sequencer.state() == grasp::State::kApproach) {
    // Scripted occluders triggered by the approach start now (scenes: `trigger: approach`).
    world_->fire("approach");
    advance(std::llround(120.0 / dt_), taught.name, &sequencer, i);
    if (!sequencer.finished() && arm_fault_.empty()) out.failure = "grasp sequence did not finish within 120 s";
  }
  if (moving_scene_ || feedforward_) record_motion(out);
  finish_target(i, taught, sequencer, out);
  if (feedforward_) gripper_->set_carrier_velocity(Eigen::Vector3d::Zero());
  lift_start_z_.reset();
  if (out.motion && !out.grasped && out.motion->unfollowable_mm_s > 1.0) {
    char text[120];
    std::snprintf(text, sizeof text, "; the %d-DOF arm cannot follow %.1f mm/s of the target's motion",
                  gripper_->arm()->model().dofs(), out.motion->unfollowable_mm_s);
    out.failure += text;
  }
  TargetOutcome outcome = std::move(out);
  run_.reset();
  perception_.reset();
  record_outcome(std::move(outcome));
}

void Episode::Impl::record_outcome(TargetOutcome outcome) {
  check_distractors(outcome);
  if (s_.order == Scenario::Order::kAuto) {
    end_disturbance(outcome);
    if (outcome.grasped) cleared_.push_back(outcome.name);
    // A failed attempt (its servo ran, the object is still on the table) is tried once more after
    // the others: the tray is less cluttered then.
    const auto it =
        std::find_if(s_.targets.begin(), s_.targets.end(), [&](const TargetSpec& t) { return t.name == outcome.name; });
    const auto index = static_cast<std::size_t>(it - s_.targets.begin());
    if (!outcome.grasped && outcome.iterations > 0 && arm_fault_.empty() && it != s_.targets.end() &&
        std::count(order_.begin(), order_.end(), index) < 2 && !off_table(outcome.name))
      order_.push_back(index);
  }
  if (!outcome.grasped || !outcome.failure.empty()) {
    result_.success = false;
    last_failed_ = outcome;
  }
  result_.targets.push_back(std::move(outcome));
}

EpisodeResult Episode::Impl::finish() {
  result_.sim_time = world_->time();
  result_.times.total = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_at_).count();
  gripper_.reset();
  world_.reset();  // spent: started() is false until the next reset
  run_.reset();
  observation_.reset();
  perception_.reset();
  return std::move(result_);
}

grasp::State Episode::Impl::state() const {
  if (run_) return run_->sequencer->state();
  if (!result_.targets.empty()) return result_.targets.back().grasped ? grasp::State::kDone : grasp::State::kFailed;
  return grasp::State::kSettle;
}

const std::string& Episode::Impl::target_name() const {
  static const std::string none;
  if (run_) return s_.targets[run_->index].name;
  if (next_ < order_.size()) return s_.targets[order_[next_]].name;
  return s_.targets.empty() ? none : s_.targets.back().name;
}

synth::TaskError Episode::Impl::task_error_now() const {
  if (run_) return task_error(run_->index);
  if (next_ < order_.size()) return task_error(order_[next_]);
  return task_error(s_.targets.size() - 1);
}

Eigen::Isometry3d Episode::Impl::start_camera_pose(std::size_t i) const {
  const Eigen::Isometry3d start = taught_[i].geometry.X_WR * s_.targets[i].start.pose(s_.teach.z_ref);
  // Randomised: the start follows its object and takes the drawn offset.
  return draw_.moved ? Eigen::Isometry3d(draw_.placements[i] * start * draw_.start_offsets[i]) : start;
}

synth::TaskError Episode::Impl::task_error(std::size_t i) const {
  const Eigen::Isometry3d X_WR = world_->pose(taught_[i].name) * taught_[i].X_OR();
  return synth::task_error(X_WR.inverse() * gripper_->camera_pose());
}

void Episode::Impl::advance(long long n, const std::string& target, grasp::Sequencer* sequencer,
                            std::size_t target_index) {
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
      if (feedforward_) release_carrier(sequencer->state());
      if (sequencer->finished()) return;
      set_video_state(sequencer->state());
      if (step_count_ % period_steps_ == 0) log_state(sequencer->state(), target_index);
    }
    step_once();
  }
}

void Episode::Impl::step_once() {
  physics_step();
  if (arm_fault_.empty() && !gripper_->fault().empty()) {
    arm_fault_ = gripper_->fault();
    gripper_->stop();
  }
}

void Episode::Impl::physics_step() {
  timed(result_.times.physics, [&] { gripper_->step_n(1); });
  ++step_count_;
  observation_.reset();  // the world moved: the next observation is a new frame
  perception_.reset();
  if (options_.video_sink && step_count_ >= std::llround(static_cast<double>(video_frames_) * steps_per_video_frame_))
    video_frame();
}

void Episode::Impl::log_state(grasp::State state, std::size_t target_index) {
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

void Episode::Impl::push(const StepRecord& row) {
  result_.log.push_back(row);
  if (options_.progress) options_.progress(row);
}

cv::Mat Episode::Impl::render(long long index) {
  return render_view(renderer_, s_, *world_, gripper_->camera_pose(), static_cast<std::uint64_t>(index),
                     gripper_->draw_items());
}

void Episode::Impl::finish_target(std::size_t i, const TaughtTarget& taught, const grasp::Sequencer& sequencer,
                                  TargetOutcome& out) {
  if (!arm_fault_.empty() && out.failure.empty()) out.failure = "arm: " + arm_fault_;
  if (sequencer.state() == grasp::State::kFailed && out.failure.empty())
    out.failure = sequencer.failure() + (run_ && !run_->elsewhere.empty() ? " (" + run_->elsewhere + ")" : "");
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

void Episode::Impl::check_distractors(TargetOutcome& outcome) {
  for (std::size_t k = 0; k < s_.distractors.size(); ++k) {
    const double rise = world_->pose(s_.distractors[k]).translation().z() - distractor_z0_[k];
    if (rise > 0.03 && outcome.failure.empty()) {
      outcome.failure = "distractor '" + s_.distractors[k] + "' was lifted";
      outcome.grasped = false;
    }
  }
}

Eigen::Vector2d Episode::Impl::aggregate_axis() const {
  // The camera's xy-plane rotation axis that a 5-DOF arm can turn about: perpendicular to the
  // rotational part of the camera twist it cannot make.
  const robot::Vector6d u_W = robot::uncontrollable_twist(gripper_->arm()->jacobian_world());
  const Eigen::Vector3d w_C = gripper_->camera_pose().linear().transpose() * u_W.tail<3>();
  const Eigen::Vector2d a(-w_C.y(), w_C.x());
  return a.norm() > 1e-6 ? Eigen::Vector2d(a.normalized()) : Eigen::Vector2d::UnitX();
}

cv::Mat Episode::Impl::render_observer(cv::Size size) {
  std::vector<Eigen::Isometry3d> cameras{gripper_->camera_pose()};
  for (std::size_t i = 0; i < s_.targets.size(); ++i) cameras.push_back(start_camera_pose(i));
  const Observer observer = make_observer(s_, *world_, gripper_->draw_items(), cameras, size);
  return renderer_.render(observer_view(s_, *world_, observer, gripper_->draw_items(), options_.observer_shadows));
}

}  // namespace siftservo::demo
