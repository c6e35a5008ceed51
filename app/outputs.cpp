// Episode outputs, see outputs.hpp.
#include "outputs.hpp"

#include "siftservo/plot/plot.hpp"

#include "json_writer.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <numbers>
#include <sstream>

namespace siftservo::app {

namespace {

/// Rounds to 6 significant digits (a stable text form for the summary).
double rounded(double v) {
  if (!std::isfinite(v) || v == 0.0) return v;
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6g", v);
  return std::strtod(buffer, nullptr);
}

void write_task(JsonWriter& j, const synth::TaskError& e) {
  j.begin_object();
  j.key("x_mm").value(rounded(e.x_mm)).key("y_mm").value(rounded(e.y_mm)).key("z_mm").value(rounded(e.z_mm));
  j.key("alpha_deg").value(rounded(e.alpha_deg)).key("beta_deg").value(rounded(e.beta_deg));
  j.key("gamma_deg").value(rounded(e.gamma_deg));
  j.end_object();
}

std::string number(double v) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6g", v);
  return buffer;
}

}  // namespace

void write_text_atomically(const std::filesystem::path& file, const std::function<void(std::ostream&)>& write) {
  std::filesystem::path temporary = file;
  temporary += ".partial";
  auto failed = [&](const std::string& what, int error) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw OutputError(file.string() + ": " + what + (error != 0 ? std::string(": ") + std::strerror(error) : std::string()));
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

void write_summary(const std::filesystem::path& file, const Scenario& scenario, const EpisodeResult& result,
                   double wall_time_s) {
  write_text_atomically(file, [&](std::ostream& out) {
  JsonWriter j(out);
  j.begin_object();
  j.key("scenario").value(scenario.name);
  j.key("scenario_file").value(scenario.file.filename().string());
  j.key("seed").value(static_cast<double>(scenario.scene.seed));
  j.key("controller").value(result.controller);
  j.key("success").value(result.success);
  j.key("wall_time_s").value(rounded(wall_time_s));
  j.key("sim_time_s").value(rounded(result.sim_time));
  j.key("targets").begin_array();
  for (const TargetOutcome& t : result.targets) {
    j.begin_object();
    j.key("name").value(t.name);
    j.key("converged").value(t.converged);
    j.key("iterations").value(t.iterations);
    j.key("final_task_error");
    write_task(j, t.final_task_error);
    j.key("reference_features").value(t.reference_features);
    j.key("min_features_used").value(t.min_features_used);
    j.key("grasped").value(t.grasped);
    j.key("lift_height_m").value(rounded(t.lift_height_m));
    j.key("failure").text_or_null(t.failure);
    j.end_object();
  }
  j.end_array();
  j.end_object();
  out << "\n";
  });
}

void write_log(const std::filesystem::path& file, const EpisodeResult& result) {
  write_text_atomically(file, [&](std::ostream& out) {
  out << "time_s,target,state,step,detected,matched,used,e_x,e_y,e_z,e_alpha,e_beta,e_gamma,residual_mm,residual_deg,"
         "twist_x,twist_y,twist_z,twist_alpha,twist_beta,twist_gamma,task_x_mm,task_y_mm,task_z_mm,"
         "task_alpha_deg,task_beta_deg,task_gamma_deg,status\n";
  for (const StepRecord& r : result.log) {
    out << number(r.time) << ',' << r.target << ',' << r.state << ',' << r.step << ',' << r.detected << ','
        << r.matched << ',' << r.used;
    for (int k = 0; k < 6; ++k) out << ',' << number(r.feature_error[k]);
    out << ',' << number(r.residual_translation * 1e3) << ',' << number(r.residual_rotation * 180.0 / std::numbers::pi);
    for (int k = 0; k < 6; ++k) out << ',' << number(r.twist[k]);
    out << ',' << number(r.task.x_mm) << ',' << number(r.task.y_mm) << ',' << number(r.task.z_mm) << ','
        << number(r.task.alpha_deg) << ',' << number(r.task.beta_deg) << ',' << number(r.task.gamma_deg) << ',';
    std::string status = r.status;
    std::replace(status.begin(), status.end(), ',', ';');
    out << status << '\n';
  }
  });
}

std::vector<std::filesystem::path> write_plots(const std::filesystem::path& dir, const EpisodeResult& result) {
  std::vector<std::filesystem::path> written;
  std::filesystem::create_directories(dir / "plots");
  for (const TargetOutcome& t : result.targets) {
    std::vector<std::array<double, 6>> image, task;
    for (const StepRecord& r : result.log) {
      if (r.target != t.name || r.state != "SERVO") continue;
      image.push_back({r.feature_error[0], r.feature_error[1], r.feature_error[2], r.feature_error[3],
                       r.feature_error[4], r.feature_error[5]});
      task.push_back({r.task.x_mm, r.task.y_mm, r.task.z_mm, r.task.alpha_deg, r.task.beta_deg, r.task.gamma_deg});
    }
    if (image.empty()) continue;
    const auto fa = dir / "plots" / (t.name + "_image_error.png");
    const auto fb = dir / "plots" / (t.name + "_task_error.png");
    // f_z is the mean pair distance for the exact Jacobian (and the staged controller's fine phase).
    const bool pair_distance = result.controller == servo::controller_name(servo::ControllerKind::kJacobian) ||
                               result.controller == servo::controller_name(servo::ControllerKind::kStaged);
    try {
      plot::plot_image_error(image, pair_distance, "Image-space error, " + t.name + " (" + result.controller + ")", fa);
      plot::plot_task_error(task, "Task-space error, " + t.name + " (" + result.controller + ")", fb);
    } catch (const std::runtime_error& e) {
      throw OutputError(e.what());
    }
    written.push_back(fa);
    written.push_back(fb);
  }
  return written;
}

FrameOutput::FrameOutput(const std::filesystem::path& dir, int every, bool video, double fps) {
  if (every > 0) {
    plain_.emplace(dir / "frames", every);
    annotated_.emplace(dir / "annotated", every);
  }
  if (video) {
    video_file_ = dir / "episode.mp4";
    video_ = std::make_unique<sim::Mp4Writer>(*video_file_, fps);
  }
}

void FrameOutput::offer(const cv::Mat& frame, const FrameInfo& info) {
  const long long k = offered_++;
  const bool dump = plain_ && annotated_ && k % 1 == 0;
  if (!dump && !video_) return;
  std::vector<sim::Annotation> marks;
  for (const auto& [current, reference] : info.matches) {
    sim::Annotation a;
    a.point = current;
    a.line_to = reference;
    a.colour = cv::Scalar(0, 255, 0);
    a.radius = 2.5;
    marks.push_back(a);
  }
  const cv::Mat annotated = sim::annotate(frame, marks, info.caption.empty() ? info.target + " " + info.state
                                                                              : info.caption);
  if (dump) {
    plain_->offer(frame, k);
    annotated_->offer(annotated, k);
  }
  if (video_) video_->write(annotated);
}

void FrameOutput::close() {
  if (video_) video_->close();
}

}  // namespace siftservo::app
