// Episode outputs, see outputs.hpp.
#include "siftservo/demo/outputs.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "siftservo/cli/cli.hpp"
#include "siftservo/cli/version.hpp"
#include "siftservo/plot/plot.hpp"
#include "siftservo/sim/image_header.hpp"
#include "siftservo/sim/mesh.hpp"

namespace siftservo::demo {

namespace {

/// Shortest text that reads back to the same double (C locale); empty for NaN and infinities.
std::string number(double v) {
  if (!std::isfinite(v)) return {};
  char buffer[64];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, r.ptr);
}

nlohmann::ordered_json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::ordered_json(v) : nullptr; }

nlohmann::ordered_json task_json(const synth::TaskError& e) {
  return {{"x_mm", finite_or_null(e.x_mm)},         {"y_mm", finite_or_null(e.y_mm)},
          {"z_mm", finite_or_null(e.z_mm)},         {"alpha_deg", finite_or_null(e.alpha_deg)},
          {"beta_deg", finite_or_null(e.beta_deg)}, {"gamma_deg", finite_or_null(e.gamma_deg)}};
}

nlohmann::ordered_json text_or_null(const std::string& s) {
  return s.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(s);
}

nlohmann::ordered_json teaching_json(const TaughtTarget& t) {
  const auto& r = t.model.report;
  nlohmann::ordered_json views = nlohmann::ordered_json::array();
  for (const auto& v : r.views) views.push_back(v.passed);
  nlohmann::ordered_json refviews = nlohmann::ordered_json::array();
  for (const auto& v : t.model.views) refviews.push_back(v.features.size());
  // Relative to the summary's folder (--out), so that identical runs into two folders agree.
  return {{"model_file", (std::filesystem::path("models") / t.model_file.filename()).generic_string()},
          {"loaded", t.loaded},
          {"retaught_because", text_or_null(t.reteach_reason)},
          {"provenance", t.provenance},
          {"candidates", r.candidates},
          {"after_ambiguity", r.after_ambiguity},
          {"after_verification", r.after_verification},
          {"verification_views", r.views.size()},
          {"passed_per_view", views},
          {"reference_view_features", refviews},
          {"sift_search", text_or_null(t.sift_report)}};
}

}  // namespace

void write_text_atomically(const std::filesystem::path& file, const std::function<void(std::ostream&)>& write) {
  std::filesystem::path temporary = file;
  temporary += ".partial";
  // Only a regular file (or a missing name) is replaced: never a device, a FIFO, a folder or a link.
  for (const std::filesystem::path& p : {file, temporary}) {
    std::error_code ec;
    const auto status = std::filesystem::symlink_status(p, ec);
    if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
      throw OutputError(p.string() +
                        ": exists and is not a regular file (a device, FIFO, folder, socket or link): not replaced");
  }
  auto failed = [&](const std::string& what, int error) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw OutputError(file.string() + ": " + what +
                      (error != 0 ? std::string(": ") + std::strerror(error) : std::string()));
  };
  errno = 0;
  std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
  if (!out) failed("cannot open for writing", errno);
  write(out);
  out.flush();
  const int flush_error = errno;
  out.close();
  if (out.fail()) failed("write failed", flush_error != 0 ? flush_error : errno);
  std::error_code rename_error;
  std::filesystem::rename(temporary, file, rename_error);
  if (rename_error) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw OutputError(file.string() + ": cannot put the file in place: " + rename_error.message());
  }
}

void write_summary(const std::filesystem::path& file, const Scenario& scenario, const EpisodeResult* result,
                   const SummaryContext& c) {
  constexpr double kDeg = 180.0 / std::numbers::pi;
  nlohmann::ordered_json j;
  j["schema"] = "siftservo-summary 2";
  j["tool"] = {{"name", "siftservo"}, {"version", tool_version()}, {"git_revision", git_revision()}};
  j["command"] = c.command;
  j["outcome"] = c.outcome;
  j["error"] = text_or_null(c.error);
  j["scenario"] = scenario.name;
  j["scenario_file"] = c.scenario_path;
  j["seed"] = scenario.scene.seed;
  j["controller"] = result ? result->controller : std::string(servo::controller_name(scenario.controller.kind));
  j["robot"] = {{"model", scenario.robot.model},
                {"description", result ? text_or_null(result->robot) : nullptr},
                {"control_mode", scenario.control.mode == ControlMode::kContinuous ? "continuous" : "look_then_move"}};
  j["success"] = result != nullptr && c.outcome == "success" && result->success;
  j["wall_time_s"] = c.wall_time_s;
  j["sim_time_s"] = result ? finite_or_null(result->sim_time) : nullptr;
  // What episode.randomize drew (only where the scenario has the section: older summaries unchanged).
  if (result != nullptr && !result->randomized.empty()) {
    nlohmann::ordered_json drawn = nlohmann::ordered_json::object();
    for (const auto& [key, value] : result->randomized) drawn[key] = value;
    j["randomized"] = drawn;
  }
  const auto& so = scenario.sequencer.options;
  j["tolerances"] = {{"translation_mm", so.translation_tolerance * 1e3},
                     {"rotation_deg", so.rotation_tolerance * kDeg},
                     {"settle_steps", so.settle_steps},
                     {"min_features", scenario.control.min_features},
                     {"max_steps", scenario.control.max_steps},
                     {"lost_timeout_s", so.lost_timeout}};
  nlohmann::ordered_json targets = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < scenario.targets.size(); ++i) {
    const std::string& name = scenario.targets[i].name;
    nlohmann::ordered_json t;
    t["name"] = name;
    const TargetOutcome* o = nullptr;
    if (result)
      for (const auto& candidate : result->targets)
        if (candidate.name == name) o = &candidate;
    int servo_frames = 0, held = 0, lost = 0;
    if (result)
      for (const StepRecord& r : result->log) {
        if (r.target != name || r.state != grasp::State::kServo) continue;
        ++servo_frames;
        if (r.holding()) ++held;
        if (r.matched == 0) ++lost;
      }
    t["done"] = o != nullptr;
    t["converged"] = o ? o->converged : false;
    t["iterations"] = o ? o->iterations : servo_frames;
    t["servo_frames"] = servo_frames;
    t["held_frames"] = held;
    t["lost_frames"] = lost;
    t["final_true_task_error"] = o ? task_json(o->final_task_error) : nullptr;
    t["reference_features"] = o ? o->reference_features : 0;
    t["min_features_used"] = o ? o->min_features_used : 0;
    t["grasped"] = o ? o->grasped : false;
    t["lift_height_m"] = o ? finite_or_null(o->lift_height_m) : nullptr;
    t["failure"] = o ? text_or_null(o->failure) : nlohmann::ordered_json(nullptr);
    if (o != nullptr && o->motion) {
      // A moving target (only there: other summaries unchanged).
      const TargetOutcome::Motion& m = *o->motion;
      auto mm_s = [](const Eigen::Vector3d& v) {
        return nlohmann::ordered_json::array({v.x() * 1e3, v.y() * 1e3, v.z() * 1e3});
      };
      t["motion"] = {{"feedforward", m.feedforward},
                     {"estimated_velocity_mm_s", m.estimated_velocity ? mm_s(*m.estimated_velocity) : nullptr},
                     {"belt_velocity_mm_s", mm_s(m.belt_velocity)},
                     {"steady_state_true_error",
                      {{"translation_mm", m.steady_translation_mm}, {"rotation_deg", m.steady_rotation_deg}}},
                     {"tracking_true_error",
                      {{"translation_mm", finite_or_null(m.moving_translation_mm)},
                       {"rotation_deg", finite_or_null(m.moving_rotation_deg)},
                       {"frames", m.moving_frames}}},
                     {"filter_restarts", m.filter_restarts}};
      if (std::isfinite(m.unfollowable_mm_s)) t["motion"]["unfollowable_mm_s"] = m.unfollowable_mm_s;
    }
    if (o != nullptr && o->pick) {
      // episode.order auto: when and why it was chosen (only there: other summaries unchanged).
      t["pick"] = {{"rank", o->pick->rank},
                   {"visible_share", o->pick->visible_share},
                   {"opening_mm", o->pick->opening * 1e3},
                   {"approach_offset_mm", o->pick->approach_offset * 1e3},
                   {"under", o->pick->under},
                   {"jaw_contacts", o->pick->jaw_contacts},
                   {"reason", o->pick->reason}};
    }
    if (o != nullptr && o->disturbance)
      t["neighbours"] = {{"max_displacement_mm", o->disturbance->max_mm},
                         {"most_moved", text_or_null(o->disturbance->object)},
                         {"moved_over_10mm", o->disturbance->over_10mm}};
    if (scenario.sequencer.stop == SequencerSettings::Stop::kCapture && c.taught && i < c.taught->size()) {
      // The grasp stop and its region (only with it: the precision stop is `tolerances`).
      const grasp::CaptureRegion& r = (*c.taught)[i].geometry.capture;
      t["stop"] = {{"mode", "capture"},
                   {"across_mm", r.across * 1e3},
                   {"along_mm", r.along * 1e3},
                   {"depth_mm", r.depth * 1e3},
                   {"yaw_deg", r.yaw * kDeg},
                   {"tilt_deg", r.tilt * kDeg},
                   {"grasp_point_mm", r.grasp_depth * 1e3}};
    }
    if (c.taught && i < c.taught->size())
      t["teaching"] = teaching_json((*c.taught)[i]);
    else
      t["teaching"] = nullptr;
    targets.push_back(std::move(t));
  }
  j["targets"] = std::move(targets);
  if (!scenario.scene.clutter.empty()) {
    // The clutter's settled objects in drop order, to full precision (a replay lists them as
    // `objects:` with these poses).
    nlohmann::ordered_json dropped = nlohmann::ordered_json::array();
    for (const sim::ClutterObject& d : scenario.scene.clutter) {
      const Eigen::Vector3d p = d.X_WO.translation();
      const Eigen::Vector3d rpy = sim::rpy_from_rotation(d.X_WO.linear()) * kDeg;
      dropped.push_back({{"name", d.name},
                         {"item", d.item},
                         {"xyz", {p.x(), p.y(), p.z()}},
                         {"rpy_deg", {rpy.x(), rpy.y(), rpy.z()}},
                         {"drops", d.tries}});
    }
    j["clutter"] = std::move(dropped);
  }
  write_text_atomically(file, [&](std::ostream& out) { out << j.dump(2) << "\n"; });
}

void write_log(const std::filesystem::path& file, const std::vector<StepRecord>& log) {
  constexpr double kDeg = 180.0 / std::numbers::pi;
  write_text_atomically(file, [&](std::ostream& out) {
    out << "time_s,target,state,step,frame,detected,matched,used,"
           "e_x_px,e_y_px,e_z_px,e_alpha_px2,e_beta_px2,e_gamma_deg,residual_mm,residual_deg,"
           "twist_x_mm,twist_y_mm,twist_z_mm,twist_alpha_deg,twist_beta_deg,twist_gamma_deg,"
           "true_task_x_mm,true_task_y_mm,true_task_z_mm,true_task_alpha_deg,true_task_beta_deg,true_task_gamma_deg,";
    // A moving target's estimated velocity: three more columns, only in logs that have one.
    const bool motion =
        std::any_of(log.begin(), log.end(), [](const StepRecord& r) { return r.target_velocity.has_value(); });
    if (motion) out << "target_vx_mm_s,target_vy_mm_s,target_vz_mm_s,";
    out << "status\n";
    for (const StepRecord& r : log) {
      const bool servo = r.state == grasp::State::kServo;
      out << number(r.time) << ',' << r.target << ',' << grasp::to_string(r.state) << ',';
      out << (servo ? std::to_string(r.step) : std::string()) << ','
          << (r.frame >= 0 ? std::to_string(r.frame) : std::string());
      if (servo)
        out << ',' << r.detected << ',' << r.matched << ',' << r.used;
      else
        out << ",,,";
      // The moments exist when features were used; e_gamma is an angle (rad inside, deg here).
      const bool moments = servo && r.used > 0 && r.feature_error.allFinite();
      for (int k = 0; k < 6; ++k)
        out << ',' << (moments ? number(k == 5 ? r.feature_error[k] * kDeg : r.feature_error[k]) : std::string());
      out << ',' << (servo ? number(r.residual_translation * 1e3) : std::string()) << ','
          << (servo ? number(r.residual_rotation * kDeg) : std::string());
      for (int k = 0; k < 6; ++k) out << ',' << (servo ? number(r.twist[k] * (k < 3 ? 1e3 : kDeg)) : std::string());
      out << ',' << number(r.task.x_mm) << ',' << number(r.task.y_mm) << ',' << number(r.task.z_mm) << ','
          << number(r.task.alpha_deg) << ',' << number(r.task.beta_deg) << ',' << number(r.task.gamma_deg) << ',';
      if (motion)
        for (int k = 0; k < 3; ++k)
          out << (r.target_velocity ? number((*r.target_velocity)[k] * 1e3) : std::string()) << ',';
      std::string status = r.status;
      std::replace(status.begin(), status.end(), ',', ';');
      out << status << '\n';
    }
  });
}

const std::vector<std::string>& known_output_names() {
  static const std::vector<std::string> names{"summary.json", "log.csv",     "plots", "frames",
                                              "annotated",    "episode.mp4", "models"};
  return names;
}

std::vector<std::string> prepare_output_folder(const std::filesystem::path& dir, bool force) {
  cli::check_output_folder(dir, "--out");
  const auto& known = known_output_names();
  std::vector<std::filesystem::path> earlier;
  std::vector<std::string> removed;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    std::string name = entry.path().filename().string();
    // Partial files of an interrupted write are ours too.
    const std::string base = name.size() > 8 && name.ends_with(".partial") ? name.substr(0, name.size() - 8) : name;
    if (std::find(known.begin(), known.end(), base) == known.end())
      throw cli::UsageError(cli::kOutputError, "--out: " + dir.string() + " holds '" + name +
                                                   "', which siftservo did not write: give an empty or new folder");
    if (base != "models") earlier.push_back(entry.path());
  }
  if (earlier.empty()) return removed;
  std::sort(earlier.begin(), earlier.end());
  std::string list;
  for (const auto& p : earlier) list += (list.empty() ? "" : ", ") + p.filename().string();
  if (!force)
    throw cli::UsageError(cli::kOutputError, "--out: " + dir.string() +
                                                 " already holds the outputs of an earlier run (" + list +
                                                 "): pass --force to replace them, or give another folder");
  for (const auto& p : earlier) {
    std::error_code ec;
    std::filesystem::remove_all(p, ec);
    if (ec) throw cli::UsageError(cli::kOutputError, p.string() + ": cannot remove: " + ec.message());
    removed.push_back(p.filename().string());
  }
  return removed;
}

std::vector<std::filesystem::path> write_plots(const std::filesystem::path& dir, const EpisodeResult& result,
                                               const Scenario& scenario) {
  constexpr double kDeg = 180.0 / std::numbers::pi;
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::filesystem::path> written;
  std::filesystem::create_directories(dir / "plots");
  for (const TargetOutcome& t : result.targets) {
    std::vector<std::array<double, 6>> image, task;
    std::vector<plot::Mark> stages;
    plot::Series residual_mm{"residual [mm] (controller's estimate)", {}, {}, false};
    plot::Series residual_deg{"residual [deg] (controller's estimate)", {}, {}, false};
    plot::Series true_mm{"true error [mm] (simulator, largest axis)", {}, {}, false};
    plot::Series true_deg{"true error [deg] (simulator, largest axis)", {}, {}, false};
    std::string last_phase;
    for (const StepRecord& r : result.log) {
      if (r.target != t.name || r.state != grasp::State::kServo) continue;
      const double x = r.step;
      // Frames in which the features were lost (the gripper held still) are gaps in every curve.
      const bool lost = r.holding() || r.used == 0;
      if (lost) {
        image.push_back({kNaN, kNaN, kNaN, kNaN, kNaN, kNaN});
      } else {
        image.push_back({r.feature_error[0], r.feature_error[1], r.feature_error[2], r.feature_error[3],
                         r.feature_error[4], r.feature_error[5]});
      }
      task.push_back({r.task.x_mm, r.task.y_mm, r.task.z_mm, r.task.alpha_deg, r.task.beta_deg, r.task.gamma_deg});
      for (plot::Series* s : {&residual_mm, &residual_deg, &true_mm, &true_deg}) s->x.push_back(x);
      residual_mm.y.push_back(lost ? kNaN : r.residual_translation * 1e3);
      residual_deg.y.push_back(lost ? kNaN : r.residual_rotation * kDeg);
      true_mm.y.push_back(r.task.max_translation_mm());
      true_deg.y.push_back(r.task.max_rotation_deg());
      const std::string phase = servo::to_string(r.phase);
      if (!phase.empty() && phase != last_phase) {
        stages.push_back({x, phase});
        last_phase = phase;
      }
    }
    if (image.empty()) continue;
    const auto fa = dir / "plots" / (t.name + "_image_error.png");
    const auto fb = dir / "plots" / (t.name + "_task_error.png");
    const auto fc = dir / "plots" / (t.name + "_residual.png");
    // f_z is the mean pair distance for the exact Jacobian (and the staged controller's fine phase).
    const bool pair_distance = result.controller == servo::controller_name(servo::ControllerKind::kJacobian) ||
                               result.controller == servo::controller_name(servo::ControllerKind::kStaged);
    const auto& so = scenario.sequencer.options;
    plot::PlotOptions residual_options{
        "Residual and true error (log scale), " + t.name + " (" + result.controller + ")",
        "servo step",
        "mm, deg",
        800,
        420,
        true};
    char tolerance_mm[64], tolerance_deg[64];
    std::snprintf(tolerance_mm, sizeof tolerance_mm, "tolerance %.3g mm", so.translation_tolerance * 1e3);
    std::snprintf(tolerance_deg, sizeof tolerance_deg, "tolerance %.3g deg", so.rotation_tolerance * kDeg);
    residual_options.y_marks = {{so.translation_tolerance * 1e3, tolerance_mm},
                                {so.rotation_tolerance * kDeg, tolerance_deg}};
    residual_options.x_marks = stages;
    try {
      plot::plot_image_error(image, pair_distance, "Image-space error, " + t.name + " (" + result.controller + ")", fa,
                             stages);
      plot::plot_task_error(task, "True task-space error (simulator), " + t.name + " (" + result.controller + ")", fb,
                            stages);
      plot::plot({residual_mm, residual_deg, true_mm, true_deg}, residual_options, fc);
    } catch (const std::runtime_error& e) {
      throw OutputError(e.what());
    }
    written.push_back(fa);
    written.push_back(fb);
    written.push_back(fc);
  }
  return written;
}

FrameOutput::FrameOutput(const std::filesystem::path& dir, int every) {
  if (every > 0) {
    plain_.emplace(dir / "frames", every);
    annotated_.emplace(dir / "annotated", every);
  }
}

cv::Mat read_user_image(const std::filesystem::path& file, int imread_flags, const std::string& what) {
  const auto fail = [&](const std::string& problem) {
    throw cli::UsageError(cli::kBadInput, (what.empty() ? "" : what + ": ") + file.string() + ": " + problem);
  };
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) fail("not found or not a regular file");
  const std::uintmax_t bytes = std::filesystem::file_size(file, ec);
  if (!ec && bytes > static_cast<std::uintmax_t>(sim::kMaxTextureFileBytes))
    fail("file of more than " + std::to_string(sim::kMaxTextureFileBytes >> 20) + " MiB is over the limit");
  // Only formats whose declared size is checked first reach the decoder (OpenCV's decoders
  // allocate what a header declares, up to 2^30 pixels).
  const auto size = sim::image_file_size(file);
  if (!size) fail("not a PNG, JPEG, BMP, TIFF or PBM/PGM/PPM image, or its header is broken (convert it to PNG)");
  if (const std::string problem = sim::texture_size_problem(size->first, size->second); !problem.empty()) fail(problem);
  if (size->first <= 0 || size->second <= 0)
    fail("the image declares " + std::to_string(size->first) + " x " + std::to_string(size->second) + " px");
  cv::Mat image;
  try {
    image = cv::imread(file.string(), imread_flags);
  } catch (const cv::Exception& e) {
    fail(std::string("cannot read the image: ") + e.what());
  }
  if (image.empty()) fail("cannot read the image");
  return image;
}

std::vector<cv::Mat> reference_images(const std::filesystem::path& model_dir, const std::vector<TaughtTarget>& taught) {
  std::vector<cv::Mat> images;
  for (const TaughtTarget& t : taught) {
    cv::Mat image;
    try {
      image = read_user_image(model_dir / (t.name + "_reference.png"), cv::IMREAD_COLOR, "");
    } catch (const cli::UsageError&) {
      // No reference inset in the video for this target.
    }
    images.push_back(image);
  }
  return images;
}

cv::Mat annotated_frame(const cv::Mat& frame, const FrameInfo& info) {
  // Small frames are drawn at twice their size (nearest neighbour) so that the marks and the
  // caption under the frame stay legible.
  const double zoom = frame.cols < 640 ? 2.0 : 1.0;
  cv::Mat big;
  cv::resize(frame, big, cv::Size(), zoom, zoom, cv::INTER_NEAREST);
  auto scaled = [zoom](const cv::Point2d& p) {
    return cv::Point2d((p.x + 0.5) * zoom - 0.5, (p.y + 0.5) * zoom - 0.5);
  };
  std::vector<sim::Annotation> marks;
  for (const auto& [current, reference] : info.matches) {
    sim::Annotation a;
    a.point = scaled(current);
    a.line_to = scaled(reference);
    a.colour = cv::Scalar(0, 255, 0);
    a.radius = 2.5 * zoom;
    marks.push_back(a);
  }
  cv::Mat annotated = sim::annotate(big, marks);
  const std::vector<std::string> lines =
      info.caption_lines.empty()
          ? std::vector<std::string>{info.caption.empty() ? info.target + " " + grasp::to_string(info.state)
                                                          : info.caption}
          : info.caption_lines;
  cv::Mat banner(8 + 20 * static_cast<int>(lines.size()), annotated.cols, annotated.type(), cv::Scalar(32, 32, 32));
  for (std::size_t i = 0; i < lines.size(); ++i) {
    // A line too long for the frame is drawn smaller rather than cut off at the right edge.
    double scale = 0.5;
    int baseline = 0;
    while (scale > 0.3 &&
           cv::getTextSize(lines[i], cv::FONT_HERSHEY_SIMPLEX, scale, 1, &baseline).width > banner.cols - 12)
      scale *= 0.95;
    cv::putText(banner, lines[i], {6, 20 + 20 * static_cast<int>(i)}, cv::FONT_HERSHEY_SIMPLEX, scale,
                cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  cv::vconcat(annotated, banner, annotated);
  return annotated;
}

void FrameOutput::offer(const cv::Mat& frame, const FrameInfo& info) {
  // Frames are named by the episode's frame counter: frame_NNNNNN.png is the row of log.csv whose
  // `frame` column is NNNNNN.
  ++offered_;
  const long long k = info.index;
  if (!plain_ || !annotated_) return;
  try {
    plain_->offer(frame, k);
    annotated_->offer(annotated_frame(frame, info), k);
  } catch (const sim::WriteError& e) {
    throw OutputError(e.what());
  }
}

}  // namespace siftservo::demo
