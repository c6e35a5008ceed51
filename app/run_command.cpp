// `siftservo run SCENARIO.yaml --out DIR`: teach (when no saved model is found), then the episode;
// `siftservo teach SCENARIO.yaml --out DIR`: teaching alone.
#include "episode.hpp"
#include "outputs.hpp"
#include "scenario.hpp"
#include "teach.hpp"

#include "siftservo/sim/renderer.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <numbers>
#include <optional>
#include <string>

namespace siftservo::app {

namespace {

constexpr const char* kRunUsage =
    "usage: siftservo run SCENARIO.yaml --out DIR [options]\n"
    "  --controller NAME   staged, jacobian, decoupled, weighted or point (default: the scenario's)\n"
    "  --frames K          write every K-th frame to DIR/frames and DIR/annotated (0 = none, default 0)\n"
    "  --video             write DIR/episode.mp4 (annotated frames, every state)\n"
    "  --reteach           identify the reference models again even when DIR/models has them\n"
    "  --quiet             progress every 10th servo step only\n"
    "outputs: DIR/summary.json, DIR/log.csv, DIR/plots/*.png, DIR/models/*.model\n"
    "exit status: 0 every target grasped, 1 a target failed, 2 bad input, 3 an output could not be written\n";

constexpr const char* kTeachUsage =
    "usage: siftservo teach SCENARIO.yaml --out DIR\n"
    "  teaches every target: reference image at the pre-grasp pose, verification views, automatic\n"
    "  feature identification; writes DIR/models/NAME.model and NAME_reference.png\n"
    "exit status: 0 ok, 1 a target has too few verified features, 2 bad input, 3 an output could not be written\n";

struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct Arguments {
  std::string scenario;
  std::string out;
  std::optional<servo::ControllerKind> controller;
  int frames = 0;
  bool video = false;
  bool reteach = false;
  bool quiet = false;
  bool help = false;
};

Arguments parse_arguments(int argc, char** argv, bool run) {
  Arguments a;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw BadInput(arg + ": missing value");
      return argv[++i];
    };
    if (arg == "--help" || arg == "-h") {
      a.help = true;
    } else if (arg == "--out") {
      a.out = value();
    } else if (run && arg == "--controller") {
      const std::string name = value();
      a.controller = servo::parse_controller(name);
      if (!a.controller) throw BadInput("--controller: expected staged, jacobian, decoupled, weighted or point, got '" + name + "'");
    } else if (run && arg == "--frames") {
      const std::string text = value();
      try {
        std::size_t used = 0;
        a.frames = std::stoi(text, &used);
        if (used != text.size() || a.frames < 0) throw std::invalid_argument(text);
      } catch (const std::exception&) {
        throw BadInput("--frames: expected a whole number >= 0, got '" + text + "'");
      }
    } else if (run && arg == "--video") {
      a.video = true;
    } else if (run && arg == "--reteach") {
      a.reteach = true;
    } else if (arg == "--quiet") {
      a.quiet = true;
    } else if (!arg.empty() && arg[0] == '-') {
      throw BadInput("unknown option '" + arg + "'");
    } else if (a.scenario.empty()) {
      a.scenario = arg;
    } else {
      throw BadInput("unexpected argument '" + arg + "' (one scenario file only)");
    }
  }
  if (!a.help) {
    if (a.scenario.empty()) throw BadInput("missing SCENARIO.yaml");
    if (a.out.empty()) throw BadInput("missing --out DIR");
  }
  return a;
}

void print_progress(const StepRecord& r, bool quiet, std::string& last_state) {
  const bool changed = r.state != last_state;
  last_state = r.state;
  if (r.state == "SERVO") {
    if (quiet && r.step % 10 != 0) return;
    std::printf("%-10s SERVO  step %3d  features %4d detected %3d matched %3d used  residual %6.2f mm %5.2f deg  task %+7.2f %+7.2f %+7.2f mm %+6.2f %+6.2f %+7.2f deg%s\n",
                r.target.c_str(), r.step, r.detected, r.matched, r.used, r.residual_translation * 1e3, r.residual_rotation * 180.0 / std::numbers::pi, r.task.x_mm, r.task.y_mm,
                r.task.z_mm, r.task.alpha_deg, r.task.beta_deg, r.task.gamma_deg,
                r.status.rfind("hold", 0) == 0 ? "  (holding: features lost)" : "");
  } else if (changed || (!quiet && r.state != "TRANSFER")) {
    std::printf("%-10s %-8s t = %7.2f s  %s\n", r.target.c_str(), r.state.c_str(), r.time, r.status.c_str());
  }
  std::fflush(stdout);
}

void print_table(const EpisodeResult& result, double wall) {
  std::printf("\n%-12s %-5s %5s %8s %8s %8s %8s %8s %8s %5s %7s %6s  %s\n", "target", "conv", "iter", "x_mm", "y_mm",
              "z_mm", "a_deg", "b_deg", "g_deg", "minF", "grasped", "lift_m", "failure");
  for (const TargetOutcome& t : result.targets) {
    const auto& e = t.final_task_error;
    std::printf("%-12s %-5s %5d %+8.3f %+8.3f %+8.3f %+8.3f %+8.3f %+8.3f %5d %7s %6.3f  %s\n", t.name.c_str(),
                t.converged ? "yes" : "no", t.iterations, e.x_mm, e.y_mm, e.z_mm, e.alpha_deg, e.beta_deg, e.gamma_deg,
                t.min_features_used, t.grasped ? "yes" : "no", t.lift_height_m,
                t.failure.empty() ? "-" : t.failure.c_str());
  }
  int grasped = 0;
  for (const auto& t : result.targets) grasped += t.grasped ? 1 : 0;
  std::printf("success: %s (%d of %zu grasped), controller %s, simulated %.1f s, wall time %.1f s\n",
              result.success ? "yes" : "no", grasped, result.targets.size(), result.controller.c_str(), result.sim_time,
              wall);
}

// Parses the command's arguments and loads its scenario. Returns the exit status when the command
// ends here: 0 after --help, 2 for bad arguments (with the usage) or a bad scenario.
std::optional<int> prepare(int argc, char** argv, bool run, const char* usage, Arguments& args, Scenario& scenario) {
  const char* command = run ? "siftservo run: " : "siftservo teach: ";
  try {
    args = parse_arguments(argc, argv, run);
    if (args.help) {
      std::cout << usage;
      return 0;
    }
    scenario = load_scenario(args.scenario);
  } catch (const BadInput& e) {
    std::cerr << command << e.what() << "\n" << usage;
    return 2;
  } catch (const ScenarioError& e) {
    std::cerr << command << e.what() << "\n";
    return 2;
  }
  return std::nullopt;
}

}  // namespace

namespace {

int run_run(int argc, char** argv) {
  Arguments args;
  Scenario scenario;
  if (const auto status = prepare(argc, argv, true, kRunUsage, args, scenario)) return *status;
  const auto start = std::chrono::steady_clock::now();
  const std::filesystem::path out(args.out);
  std::filesystem::create_directories(out);

  sim::EglRenderer renderer;
  std::cout << "scenario " << scenario.name << " (" << args.scenario << "), seed " << scenario.scene.seed << ", "
            << scenario.targets.size() << " target(s); renderer: " << renderer.description() << "\n";
  const auto taught = teach_scenario(scenario, renderer, out / "models", !args.reteach, &std::cout);

  std::optional<FrameOutput> frames;
  if (args.frames > 0 || args.video) frames.emplace(out, args.frames, args.video, 1.0 / scenario.control.period);
  EpisodeOptions options;
  options.controller = args.controller;
  options.render_all_states = args.video;
  if (frames) options.frame_sink = [&](const cv::Mat& f, const FrameInfo& i) { frames->offer(f, i); };
  std::string last_state;
  options.progress = [&](const StepRecord& r) { print_progress(r, args.quiet, last_state); };
  const EpisodeResult result = run_episode(scenario, taught, renderer, options);
  if (frames) frames->close();

  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  write_summary(out / "summary.json", scenario, result, wall);
  write_log(out / "log.csv", result);
  const auto plots = write_plots(out, result);
  print_table(result, wall);
  std::cout << "outputs: " << (out / "summary.json").string() << ", " << (out / "log.csv").string() << ", "
            << plots.size() << " plots in " << (out / "plots").string();
  if (frames && args.frames > 0) std::cout << ", frames in " << (out / "frames").string() << " and " << (out / "annotated").string();
  if (frames && frames->video_file()) std::cout << ", video " << frames->video_file()->string();
  std::cout << "\n";
  return result.success ? 0 : 1;
}

int run_teach(int argc, char** argv) {
  Arguments args;
  Scenario scenario;
  if (const auto status = prepare(argc, argv, false, kTeachUsage, args, scenario)) return *status;
  sim::EglRenderer renderer;
  const auto taught = teach_scenario(scenario, renderer, std::filesystem::path(args.out) / "models", false, &std::cout);
  bool ok = true;
  for (const auto& t : taught)
    if (static_cast<int>(t.model.features.size()) < scenario.control.min_features) {
      std::cout << "teach " << t.name << ": only " << t.model.features.size() << " verified features\n";
      ok = false;
    }
  return ok ? 0 : 1;
}

// Outputs that cannot be written end the command with status 3, naming the file and the reason.
int with_output_errors(const char* command, int (*body)(int, char**), int argc, char** argv) {
  try {
    return body(argc, argv);
  } catch (const OutputError& e) {
    std::cerr << "siftservo " << command << ": " << e.what() << "\n";
    return 3;
  } catch (const servo::ModelFileError& e) {
    std::cerr << "siftservo " << command << ": " << e.what() << "\n";
    return 3;
  }
}

}  // namespace

int run_run_command(int argc, char** argv) { return with_output_errors("run", run_run, argc, argv); }
int run_teach_command(int argc, char** argv) { return with_output_errors("teach", run_teach, argc, argv); }

}  // namespace siftservo::app
