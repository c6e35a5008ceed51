// Episode recordings, see recording.hpp and docs/outputs.md ("Recordings").
#include "siftservo/demo/recording.hpp"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <numbers>
#include <opencv2/imgcodecs.hpp>

#include "siftservo/demo/outputs.hpp"

namespace siftservo::demo {

namespace {

namespace fs = std::filesystem;

std::string number(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  char text[40];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

/// A CSV field in double quotes (inner quotes doubled).
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"') out += '"';
    out += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return out + "\"";
}

std::string episode_name(int k) {
  char name[32];
  std::snprintf(name, sizeof name, "episode_%04d", k);
  return name;
}

void open_for_writing(std::ofstream& out, const fs::path& file) {
  out.open(file, std::ios::out | std::ios::trunc);
  if (!out) throw OutputError(file.string() + ": cannot be written");
}

}  // namespace

Recorder::Recorder(fs::path dir) : dir_(std::move(dir)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec || !fs::is_directory(dir_)) throw OutputError(dir_.string() + ": cannot create the recording folder");
  while (fs::exists(dir_ / episode_name(next_))) ++next_;
}

Recorder::~Recorder() = default;

void Recorder::begin(const Scenario& scenario, std::uint64_t seed,
                     const std::vector<std::pair<std::string, double>>& drawn) {
  episode_dir_ = dir_ / episode_name(next_++);
  std::error_code ec;
  fs::create_directories(episode_dir_ / "frames", ec);
  if (ec) throw OutputError((episode_dir_ / "frames").string() + ": cannot be created");
  scenario_file_ = scenario.file.string();
  targets_ = scenario.targets.size();
  scenario_name_ = scenario.name;
  seed_ = seed;
  drawn_ = drawn;
  steps_ = 0;
  open_ = true;
  steps_csv_.close();
  matches_csv_.close();
  open_for_writing(steps_csv_, episode_dir_ / "steps.csv");
  steps_csv_ << "index,target,step,time,frame";
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) steps_csv_ << ",x_wc_" << r << c;
  steps_csv_ << ",v_x,v_y,v_z,w_x,w_y,w_z,detected,matched,used,residual_mm,residual_deg,task_x_mm,task_y_mm,"
                "task_z_mm,task_alpha_deg,task_beta_deg,task_gamma_deg,status\n";
  open_for_writing(matches_csv_, episode_dir_ / "matches.csv");
  matches_csv_ << "index,reference,current,u,v,u_ref,v_ref\n";
  write_meta(nullptr);
}

void Recorder::add(const StepSample& s) {
  if (!open_) throw OutputError(dir_.string() + ": a step recorded outside an episode (begin() first)");
  char frame[40];
  std::snprintf(frame, sizeof frame, "frames/step_%06lld.png", steps_);
  const fs::path png = episode_dir_ / frame;
  bool written = false;
  try {
    written = cv::imwrite(png.string(), s.frame);
  } catch (const cv::Exception&) {
    written = false;
  }
  if (!written) throw OutputError(png.string() + ": cannot be written");
  const StepRecord& r = s.row;
  steps_csv_ << steps_ << ',' << quoted(r.target) << ',' << r.step << ',' << number(r.time) << ',' << frame;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) steps_csv_ << ',' << number(s.X_WC.matrix()(i, j));
  for (int i = 0; i < 6; ++i) steps_csv_ << ',' << number(s.period > 0.0 ? r.twist[i] / s.period : 0.0);
  steps_csv_ << ',' << r.detected << ',' << r.matched << ',' << r.used << ',' << number(1e3 * r.residual_translation)
             << ',' << number(r.residual_rotation * 180.0 / std::numbers::pi);
  const synth::TaskError& t = r.task;
  for (const double v : {t.x_mm, t.y_mm, t.z_mm, t.alpha_deg, t.beta_deg, t.gamma_deg}) steps_csv_ << ',' << number(v);
  steps_csv_ << ',' << quoted(r.status) << '\n';
  const auto& current = s.pipeline.current.keypoints;
  for (const servo::Match& m : s.pipeline.matched.matches) {
    const auto& c = current[static_cast<std::size_t>(m.current)];
    const auto& f = s.reference[static_cast<std::size_t>(m.reference)];
    matches_csv_ << steps_ << ',' << m.reference << ',' << m.current << ',' << number(c.u + s.intrinsics.cx) << ','
                 << number(c.v + s.intrinsics.cy) << ',' << number(f.u + s.intrinsics.cx) << ','
                 << number(f.v + s.intrinsics.cy) << '\n';
  }
  if (!steps_csv_ || !matches_csv_) throw OutputError((episode_dir_ / "steps.csv").string() + ": write failed");
  ++steps_;
}

void Recorder::end(const EpisodeResult& result) {
  if (!open_) return;
  steps_csv_.close();
  matches_csv_.close();
  if (!result.randomized.empty()) drawn_ = result.randomized;
  // An episode ended before its last target (a new reset, close()) did not succeed.
  success_ = result.success && result.targets.size() == targets_;
  write_meta(&result);
  const fs::path index = dir_ / "episodes.csv";
  const bool fresh = !fs::exists(index);
  std::ofstream out(index, std::ios::app);
  if (!out) throw OutputError(index.string() + ": cannot be written");
  if (fresh) out << "episode,scenario,seed,steps,success\n";
  out << episode_dir_.filename().string() << ',' << quoted(scenario_name_) << ',' << seed_ << ',' << steps_ << ','
      << (success_ ? "true" : "false") << '\n';
  open_ = false;
}

void Recorder::write_meta(const EpisodeResult* result) {
  nlohmann::ordered_json j;
  j["format"] = "siftservo-recording 1";
  j["scenario"] = scenario_file_;
  j["name"] = scenario_name_;
  j["seed"] = seed_;
  nlohmann::ordered_json drawn = nlohmann::ordered_json::object();
  for (const auto& [key, value] : drawn_) drawn[key] = value;
  j["randomized"] = drawn;
  j["steps"] = steps_;
  if (result != nullptr) {
    j["success"] = success_;
    j["finished"] = result->targets.size() == targets_;
    j["controller"] = result->controller;
    j["robot"] = result->robot;
    nlohmann::ordered_json targets = nlohmann::ordered_json::array();
    for (const TargetOutcome& t : result->targets)
      targets.push_back({{"name", t.name},
                         {"converged", t.converged},
                         {"iterations", t.iterations},
                         {"grasped", t.grasped},
                         {"failure", t.failure}});
    j["targets"] = targets;
  }
  write_text_atomically(episode_dir_ / "meta.json", [&](std::ostream& os) { os << j.dump(2) << "\n"; });
}

}  // namespace siftservo::demo
