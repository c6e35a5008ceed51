// The episode's frame and video outputs (Episode::Impl, episode_impl.hpp): the annotated servo
// frames, the frames of the other states, and the demo video's observer and wrist views.
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

#include "episode_impl.hpp"

namespace siftservo::demo {

/// A row outside the servo; with render_all_states, its frame too.
void Episode::Impl::push_with_frame(StepRecord& row) {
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
    std::snprintf(line, sizeof line, "%s  %s  t = %.2f s  frame %lld", row.target.c_str(), grasp::to_string(row.state),
                  row.time, frame_index_);
    info.caption_lines = {line, row.status};
    // Frames of the other states draw their noise apart from the servo's, so that rendering
    // them (for --video or --every) never changes what the servo sees.
    const cv::Mat frame = timed(result_.times.video, [&] { return render(kStateFrameSeed + frame_index_++); });
    timed(result_.times.video, [&] { options_.frame_sink(frame, info); });
  }
}

void Episode::Impl::start_video(const Eigen::Isometry3d& X_WC0) {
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

void Episode::Impl::set_video_state(grasp::State state) {
  if (!options_.video_sink) return;
  if (state != video_.state && state != grasp::State::kServo) {
    video_.marks.clear();
    video_.counts = false;
  }
  if (state == grasp::State::kServo && video_.state != grasp::State::kServo) video_.counts = false;
  video_.state = state;
}

void Episode::Impl::anchor_video_marks(const StepRecord& row, const std::string& phase,
                                       const std::vector<servo::Match>& matches, const servo::KeypointSet& current,
                                       const TaughtTarget& taught) {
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

void Episode::Impl::video_frame() {
  VideoFrame f;
  f.index = video_frames_++;
  f.target_index = video_.target;
  const std::string& target = s_.targets[video_.target].name;
  const std::vector<sim::DrawItem> robot = gripper_->draw_items();
  f.observer = timed(result_.times.video, [&] {
    return renderer_.render(observer_view(s_, *world_, *observer_, robot, options_.observer_shadows));
  });
  sim::SceneView wrist = sim::make_scene_view(s_.scene, *world_, 0);
  wrist.camera = wrist_camera_;
  wrist.X_WC = gripper_->camera_pose();
  wrist.items.insert(wrist.items.end(), robot.begin(), robot.end());
  wrist.noise_sigma = 0.0;
  wrist.pixel_samples = 1;  // a picture of the wrist view for the video, not the servo's frame
  f.wrist = timed(result_.times.video, [&] { return renderer_.render(wrist); });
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
  label(world_->pose(target).translation(), "target: " + target + (video_.pick.empty() ? "" : " (" + video_.pick + ")"),
        true);
  for (const std::string& name : world_->occluder_names()) label(world_->pose(name).translation(), "occluder", false);

  VideoOverlay& o = f.overlay;
  if (video_.counts) o = video_.servo;
  o.counts = video_.counts && video_.state == grasp::State::kServo;
  o.target_number = video_.number > 0 ? video_.number : static_cast<int>(video_.target) + 1;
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
  timed(result_.times.video, [&] { options_.video_sink(f); });
}

void Episode::Impl::emit_frame(const cv::Mat& frame, const StepRecord& row, const std::vector<servo::Match>& matches,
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
  timed(result_.times.video, [&] { options_.frame_sink(frame, info); });
}

}  // namespace siftservo::demo
