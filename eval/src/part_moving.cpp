// Part 14 of the evaluation: moving targets. The tea box rides a conveyor at each speed; full grasp
// episodes of the demonstrator (physics, rendering, SIFT, the default staged controller, the
// sequencer) from seeded starts, with the target's motion estimated and fed forward and without.
// The steady-state tracking error is the true error (relative to the moving box's reference pose)
// over the last settle_steps servo frames; without feedforward it is the lag the estimate removes.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <opencv2/core/utility.hpp>
#include <random>
#include <sstream>

#include "experiments.hpp"
#include "siftservo/demo/episode.hpp"
#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"
#include "siftservo/sim/renderer.hpp"
#include "stats.hpp"

namespace siftservo::eval {
namespace {

std::string moving_yaml(double speed_mm_s, bool feedforward, std::uint64_t seed, const double start[6]) {
  std::ostringstream y;
  y.precision(10);
  y << "seed: " << seed << "\n"
    << "physics: {time_step: 0.004166666666666667, settle_time: 0.5}\n"
    << "table: {asset: table, top_height: 0.75}\n"
    << "conveyor: {centre: [0.0, 0.0], size: [1.1, 0.22, 0.02], velocity_mm_s: [" << speed_mm_s
    << ", 0, 0], end: stop}\n"
    << "objects:\n  - {name: tea, asset: tea_box, scale: 0.8, mass: 0.12, shape: box, on_conveyor: true, "
       "pose: {xyz: [-0.40, 0.0, 0], rpy_deg: [-90, 0, 0]}}\n"
    << "camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}\n"
    << "lights:\n  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}\nambient: 0.35\nnoise: {sigma: 1.0}\n"
    << "episode:\n  targets: [tea]\n"
    << "  start:\n    displacement: {xyz_mm: [" << start[0] << ", " << start[1] << ", " << start[2] << "], rpy_deg: ["
    << start[3] << ", " << start[4] << ", " << start[5] << "]}\n"
    << "  control: {feedforward: " << (feedforward ? "true" : "false")
    << ", period: 0.3333333333333333, latency: 0.3, max_steps: 150}\n"
    << "  sequencer: {tolerance: precision, drop: {xyz: [0.0, 0.30, 0.95]}}\n";
  return y.str();
}

struct Run {
  bool converged = false;
  bool grasped = false;
  int iterations = 0;
  double steady_mm = NAN, steady_deg = NAN;  ///< last settle_steps servo frames, true error
  double velocity_error_mm_s = NAN;          ///< |estimate - belt| when the servo ended
  double moving_mm = NAN, moving_deg = NAN;  ///< tracking error while the belt carried the box
  double final_mm = NAN, final_deg = NAN;    ///< at the approach (converged runs)
  std::string failure;
};

double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double largest(const std::vector<double>& v) {
  double m = NAN;
  for (const double x : v)
    if (std::isfinite(x)) m = std::isfinite(m) ? std::max(m, x) : x;
  return m;
}

std::string number(double v, const char* format = "%.2f") { return table_number(v, format); }

}  // namespace

std::string experiment_moving(const RunContext& ctx) {
  const Params& p = ctx.params;
  const int starts = std::max(1, p.moving_starts);
  cv::setNumThreads(1);
  sim::EglRenderer renderer;
  const std::filesystem::path models =
      std::filesystem::temp_directory_path() / ("siftservo-moving-" + std::to_string(::getpid()));
  std::filesystem::remove_all(models);
  struct Cell {
    double speed;
    bool feedforward;
    std::vector<Run> runs;
  };
  std::vector<Cell> cells;
  for (const double speed : p.moving_speeds_mm_s)
    for (const bool ff : {true, false}) cells.push_back({speed, ff, {}});
  const auto begin = std::chrono::steady_clock::now();
  const int total = static_cast<int>(cells.size()) * starts;
  int done = 0;
  std::filesystem::create_directories(ctx.out / "moving-scenarios");
  for (Cell& cell : cells) {
    // The same starts for every speed and both settings: the table compares like with like.
    std::mt19937_64 rng(p.seed * 104729ULL);
    std::uniform_real_distribution<double> xy(-30.0, 30.0), z(-10.0, 40.0), tilt(-8.0, 8.0), roll(-40.0, 40.0);
    for (int s = 0; s < starts; ++s) {
      const double start[6] = {xy(rng), xy(rng), z(rng), tilt(rng), tilt(rng), roll(rng)};
      Run r;
      try {
        const std::string yaml =
            moving_yaml(cell.speed, cell.feedforward, p.seed + static_cast<std::uint64_t>(s), start);
        char name[96];
        std::snprintf(name, sizeof name, "belt-%.0f-%s-%d.yaml", cell.speed, cell.feedforward ? "ff" : "noff", s + 1);
        const std::filesystem::path file = ctx.out / "moving-scenarios" / name;
        std::ofstream(file) << "# siftservo-eval part 14 (moving): " << cell.speed << " mm/s, feedforward "
                            << (cell.feedforward ? "on" : "off") << ", start " << s + 1 << "\n"
                            << yaml;
        const demo::Scenario scenario = demo::parse_scenario(yaml, file);
        std::ostringstream teach_log;
        const auto taught = demo::teach_scenario(scenario, renderer, models, true, &teach_log);
        const demo::EpisodeResult e = demo::run_episode(scenario, taught, renderer, demo::EpisodeOptions{});
        const demo::TargetOutcome& t = e.targets.front();
        r.converged = t.converged;
        r.grasped = t.grasped;
        r.iterations = t.iterations;
        r.failure = t.failure;
        if (t.converged) {
          r.final_mm = t.final_task_error.max_translation_mm();
          r.final_deg = t.final_task_error.max_rotation_deg();
        }
        if (t.motion) {
          r.steady_mm = t.motion->steady_translation_mm;
          r.steady_deg = t.motion->steady_rotation_deg;
          r.moving_mm = t.motion->moving_translation_mm;
          r.moving_deg = t.motion->moving_rotation_deg;
          if (t.motion->estimated_velocity)
            r.velocity_error_mm_s = 1e3 * (*t.motion->estimated_velocity - t.motion->belt_velocity).norm();
        }
      } catch (const std::exception& error) {
        r.failure = error.what();
      }
      cell.runs.push_back(r);
      ++done;
      if (ctx.progress) {
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
        std::fprintf(stderr, "  moving: episode %d of %d (%.0f mm/s, feedforward %s), %.0f s left\n", done, total,
                     cell.speed, cell.feedforward ? "on" : "off", elapsed / done * (total - done));
      }
    }
  }
  std::filesystem::remove_all(models);

  std::ofstream csv(ctx.out / "moving.csv");
  if (!csv) throw std::runtime_error("cannot write " + (ctx.out / "moving.csv").string());
  csv.precision(9);
  csv << "speed_mm_s,feedforward,start,converged,grasped,iterations,steady_mm,steady_deg,final_mm,final_deg,"
         "velocity_error_mm_s,tracking_mm,tracking_deg,failure\n";
  std::ostringstream md;
  md << "## 14. Moving targets: a conveyor\n\n"
     << "Full grasp episodes with the tea box riding a conveyor (1 grey level of noise, the default staged controller, "
        "3 Hz look-then-move with 300 ms latency), "
     << starts
     << " seeded starts per row (x, y +-30 mm, z -10 ... +40 mm, tilts +-8 deg, roll +-40 deg; the same starts in "
        "every row). With feedforward the box's velocity is estimated from the servo's own pose estimates "
        "(servo::TargetMotionFilter) and every command, the approach and the close are relative to it until the box "
        "is off the belt; without it the loop is today's still-target loop. The steady-state error is the true error "
        "relative to the moving box's reference pose over the last 3 servo frames before the approach (largest axis; "
        "a run that ends otherwise: its last 3 frames); the tracking error is its median over the servo frames from "
        "step 10 on with the box in view at which the belt carried it (not held at the stop): the lag that feedforward "
        "removes; the "
        "velocity error is |estimate - belt| when the servo ended.\n\n"
     << "| belt mm/s | feedforward | grasped | converged | iterations (median) | steady-state error mm / deg (median; "
        "worst) | tracking error while carried mm / deg (median) | velocity error mm/s (median) | failures "
        "|\n|---|---|---|---|---|---|---|---|---|\n";
  for (const Cell& cell : cells) {
    int grasped = 0, converged = 0;
    std::vector<double> it, mm, deg, verr, lag_mm, lag_deg;
    std::map<std::string, int> reasons;
    for (std::size_t s = 0; s < cell.runs.size(); ++s) {
      const Run& r = cell.runs[s];
      grasped += r.grasped ? 1 : 0;
      converged += r.converged ? 1 : 0;
      it.push_back(r.iterations);
      mm.push_back(r.steady_mm);
      deg.push_back(r.steady_deg);
      verr.push_back(r.velocity_error_mm_s);
      lag_mm.push_back(r.moving_mm);
      lag_deg.push_back(r.moving_deg);
      std::string failure = r.failure;
      for (char& ch : failure)
        if (ch == '"' || ch == '\n') ch = '\'';
      if (!failure.empty()) ++reasons[failure.substr(0, std::min<std::size_t>(failure.size(), 60))];
      csv << cell.speed << ',' << cell.feedforward << ',' << s << ',' << r.converged << ',' << r.grasped << ','
          << r.iterations << ',' << r.steady_mm << ',' << r.steady_deg << ',' << r.final_mm << ',' << r.final_deg << ','
          << r.velocity_error_mm_s << ',' << r.moving_mm << ',' << r.moving_deg << ",\"" << failure << "\"\n";
    }
    std::ostringstream failures;
    for (const auto& [reason, n] : reasons) failures << (failures.tellp() > 0 ? "; " : "") << n << "x " << reason;
    md << "| " << number(cell.speed, "%.0f") << " | " << (cell.feedforward ? "on" : "off") << " | " << grasped << " / "
       << cell.runs.size() << " | " << converged << " / " << cell.runs.size() << " | " << number(median(it), "%.0f")
       << " | " << number(median(mm)) << " / " << number(median(deg)) << "; " << number(largest(mm)) << " / "
       << number(largest(deg)) << " | " << number(median(lag_mm)) << " / " << number(median(lag_deg)) << " | "
       << (cell.feedforward ? number(median(verr)) : std::string("-")) << " | "
       << (failures.str().empty() ? "-" : failures.str()) << " |\n";
  }
  md << "\nEach row's scenarios are kept in `moving-scenarios/` (`siftservo run FILE` reproduces a row); the "
        "committed `scenarios/conveyor.yaml` and `scenarios/conveyor_two.yaml` are the CI cases.\n\n"
        "![conveyor](report/conveyor_lift.jpg)\n\n`scenarios/conveyor.yaml` during LIFT (`siftservo run "
        "scenarios/conveyor.yaml --out OUT --video`, OUT/episode.mp4 at 8.5 s): the belt's slats move with its "
        "surface; the box is lifted off it on the move.\n\n";
  return md.str();
}

}  // namespace siftservo::eval
