// `siftservo run SCENARIO.yaml --out DIR`: teach (unless a saved model of the same scene is
// found), then the episode; `siftservo teach SCENARIO.yaml --out DIR`: teaching alone.
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <numbers>
#include <optional>
#include <string>

#include "siftservo/cli/cli.hpp"
#include "siftservo/demo/episode.hpp"
#include "siftservo/demo/outputs.hpp"
#include "siftservo/demo/recording.hpp"
#include "siftservo/demo/robot_setup.hpp"
#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"
#include "siftservo/sim/renderer.hpp"

namespace siftservo::app {
using namespace siftservo::demo;  // the demonstrator library: scenario, teaching, episode, outputs

namespace {

using Clock = std::chrono::steady_clock;

struct Arguments {
  std::string scenario;
  std::string out;
  std::string controller;
  std::string robot;
  bool tracking = false;
  int every = 0;
  bool video = false;
  std::string video_file;
  double video_fps = 15.0;
  bool fast_video = false;
  bool reteach = false;
  std::string record;
  bool quiet = false;
  bool force = false;
};

// --- SIGINT / SIGTERM: the run stops at the next control step and writes a summary saying so ---

std::atomic<int> g_signal{0};

extern "C" void on_signal(int signal) {
  g_signal = signal;
  std::signal(signal, SIG_DFL);  // a second one ends the program at once
}

struct Interrupted {
  int signal;
};

void check_interrupt() {
  if (const int s = g_signal.load()) throw Interrupted{s};
}

/// The renderer with a signal check before every frame: teaching, settling and rendering stop
/// at the next frame once SIGINT or SIGTERM came (the episode also checks at every log row).
class InterruptibleRenderer final : public sim::Renderer {
 public:
  explicit InterruptibleRenderer(sim::Renderer& inner) : inner_(inner) {}
  [[nodiscard]] cv::Mat render(const sim::SceneView& view) override {
    check_interrupt();
    return inner_.render(view);
  }
  [[nodiscard]] std::string description() const override { return inner_.description(); }

 private:
  sim::Renderer& inner_;
};

const char* signal_name(int s) { return s == SIGINT ? "SIGINT" : s == SIGTERM ? "SIGTERM" : "a signal"; }

// --- the command lines ----------------------------------------------------------------------------

void add_common(CLI::App& app, Arguments& a) {
  app.add_option("scenario", a.scenario, "the scenario file (scenarios/README.md)")
      ->required()
      ->type_name("SCENARIO.yaml");
  app.add_option("--out", a.out, "output folder (created; see docs/outputs.md)")->required()->type_name("DIR");
  app.add_flag("--force", a.force,
               "replace the outputs of an earlier run in DIR (summary.json, log.csv, plots/, frames/, annotated/, "
               "episode.mp4); without it such a folder is refused");
  app.add_flag("--quiet", a.quiet, "progress every 10th servo step only");
}

void print_progress(const StepRecord& r, bool quiet, std::optional<grasp::State>& last_state) {
  const bool changed = r.state != last_state;
  last_state = r.state;
  if (r.state == grasp::State::kServo) {
    if (quiet && r.step % 10 != 0) return;
    std::printf(
        "%-10s SERVO  step %3d  features %4d detected %3d matched %3d used  residual %6.2f mm %5.2f deg  true task "
        "error %+7.2f %+7.2f %+7.2f mm %+6.2f %+6.2f %+7.2f deg%s\n",
        r.target.c_str(), r.step, r.detected, r.matched, r.used, r.residual_translation * 1e3,
        r.residual_rotation * 180.0 / std::numbers::pi, r.task.x_mm, r.task.y_mm, r.task.z_mm, r.task.alpha_deg,
        r.task.beta_deg, r.task.gamma_deg, r.holding() ? "  (holding: features lost)" : "");
  } else if (changed || (!quiet && r.state != grasp::State::kTransfer)) {
    std::printf("%-10s %-8s t = %7.2f s  %s\n", r.target.c_str(), grasp::to_string(r.state), r.time, r.status.c_str());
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
  std::printf("(x_mm ... g_deg: the true task error from the simulator when the approach started)\n");
  std::printf("robot: %s\n", result.robot.c_str());
  std::printf("success: %s (%d of %zu grasped), controller %s, simulated %.1f s, wall time %.1f s\n",
              result.success ? "yes" : "no", grasped, result.targets.size(), result.controller.c_str(), result.sim_time,
              wall);
  // Where the episode's time went (teaching and the outputs are the rest of the wall time).
  const EpisodeResult::Times& t = result.times;
  std::printf(
      "episode wall time %.1f s: servo frames rendered %.1f s, perception (SIFT, matching, law) %.1f s, "
      "physics %.1f s, video and frame outputs %.1f s, the rest %.1f s\n",
      t.total, t.servo_render, t.perception, t.physics, t.video,
      std::max(0.0, t.total - t.servo_render - t.perception - t.physics - t.video));
}

/// Loads the scenario and readies the output folder, before any work. Throws cli::UsageError.
Scenario prepare(const Arguments& args) {
  cli::check_input_file(args.scenario, "scenario");
  Scenario scenario;
  try {
    scenario = load_scenario(args.scenario);
    if (!args.robot.empty()) use_robot(scenario, args.robot);
    if (args.tracking && !scenario.tracking) scenario.tracking = servo::TrackerOptions{};
  } catch (const ScenarioError& e) {
    throw cli::UsageError(cli::kBadInput, e.what());
  }
  // A target out of view at the start is an error unless the scenario says the start is blind.
  // An arm that cannot reach a pose of the episode, or a target out of view for a law that
  // cannot search: refused before any work.
  const servo::ControllerKind kind =
      args.controller.empty() ? scenario.controller.kind : *servo::parse_controller(args.controller);
  const StartCheck check = check_start(scenario, kind);
  for (const std::string& note : check.notes) std::cout << note << "\n";
  if (!check.error.empty()) throw cli::UsageError(cli::kBadInput, check.error);
  const auto removed = prepare_output_folder(args.out, args.force);
  if (!removed.empty()) {
    std::cout << "--force: removed the earlier outputs in " << args.out << ":";
    for (const auto& r : removed) std::cout << ' ' << r;
    std::cout << "\n";
  }
  return scenario;
}

int run_run(int argc, char** argv) {
  Arguments args;
  CLI::App app(
      "Run a grasp scenario: teach every target (or reuse a model taught from the same scene), servo "
      "from rendered frames, approach, close, lift, verify, place.",
      argv[0]);
  cli::configure(app, "siftservo",
                 "Outputs in DIR: summary.json (written last, also when the run fails or is interrupted), log.csv, "
                 "plots/*.png, models/NAME.model (+ .provenance, _reference.png); frames/ and annotated/ with --every, "
                 "episode.mp4 with --video. Formats: docs/outputs.md.\n" +
                     cli::exit_status_text(true, true));
  add_common(app, args);
  app.add_option("--controller", args.controller,
                 "staged, jacobian, decoupled, weighted or point (default: the scenario's)")
      ->check(CLI::IsMember({"staged", "jacobian", "decoupled", "weighted", "point"}))
      ->type_name("NAME");
  app.add_option("--robot", args.robot,
                 "carry the gripper with this arm instead of the scenario's episode.robot, its base at the model's "
                 "default place")
      ->check(CLI::IsMember({"katana5", "arm6", "floating"}))
      ->type_name("MODEL");
  app.add_flag("--tracking", args.tracking,
               "the fast perception pipeline: SIFT in the predicted region every 8th frame, the matched features "
               "tracked between (the scenario's episode.tracking settings when it has them)");
  app.add_option(
         "--every", args.every,
         "write every K-th frame to DIR/frames and DIR/annotated, named by the `frame` column of log.csv (0: none)")
      ->check(CLI::Range(0, 1000000))
      ->type_name("K");
  app.add_option("--video", args.video_file,
                 "write the demo video: the observer view and the wrist view side by side with what happens, "
                 "every state, at --video-fps frames per simulated second (H.264 mp4; default FILE: DIR/episode.mp4)")
      ->expected(0, 1)
      ->type_name("[=FILE.mp4]");
  app.add_option("--video-fps", args.video_fps, "frames of the video per simulated second (default 15)")
      ->check(CLI::Range(1.0, 60.0))
      ->check(cli::kFinite)
      ->type_name("FPS");
  app.add_flag("--fast-video", args.fast_video,
               "a faster video: its two views rendered at 256x192 (a sixth of the pixels) and scaled to the "
               "640x480 panels, no shadows in the observer view, x264's superfast preset");
  app.add_flag("--reteach", args.reteach, "identify the reference models again even when DIR/models has them");
  app.add_option("--record", args.record,
                 "record the episode into the folder REC (created; an existing recording gains an episode): each "
                 "servo step's frame, camera pose, commanded twist, matches and true task error (docs/outputs.md, "
                 "\"Recordings\"; siftservo.load_recording reads it)")
      ->type_name("REC");
  const cli::Renamed renamed{
      {"--frames", "renamed to '--every K' (write every K-th frame); 'render --frames N' counts frames"}};
  if (const auto status = cli::parse(app, argc, argv, renamed)) return *status;
  args.video = app.count("--video") > 0;
  const std::filesystem::path out(args.out);
  if (args.video && args.video_file.empty()) args.video_file = (out / "episode.mp4").string();
  if (args.video && std::filesystem::path(args.video_file).extension() != ".mp4")
    throw cli::UsageError(cli::kBadInput, "--video: expected a .mp4 file name, got '" + args.video_file +
                                              "' (write --video=FILE.mp4 or put --video after the scenario)");
  // SIGINT and SIGTERM are caught from here on, also while the scenario loads (meshes import in
  // guarded children) and while teaching: the run stops at the next check with a summary.
  g_signal = 0;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const Scenario scenario = prepare(args);
  if (args.video) cli::check_output_file(args.video_file, "--video");
  std::optional<servo::ControllerKind> controller;
  if (!args.controller.empty()) controller = servo::parse_controller(args.controller);

  const auto start = Clock::now();
  auto wall = [&]() { return std::chrono::duration<double>(Clock::now() - start).count(); };

  std::vector<TaughtTarget> taught;
  EpisodeResult partial;  // what the episode logged so far, for a summary when it stops early
  partial.controller = servo::controller_name(controller.value_or(scenario.controller.kind));
  SummaryContext context;
  context.command = "run";
  context.scenario_path = args.scenario;
  context.taught = &taught;
  // A run that stops early still leaves a summary saying why (and the log so far).
  std::optional<EpisodeResult> finished;  // set once the episode ran to its end
  auto finish_early = [&](const std::string& outcome, const std::string& error) {
    context.outcome = outcome;
    context.error = error;
    context.wall_time_s = wall();
    // The log first (it may be what failed), the summary in any case.
    try {
      write_log(out / "log.csv", partial.log);
    } catch (const OutputError& e) {
      std::cerr << "siftservo run: " << e.what() << "\n";
    }
    try {
      write_summary(out / "summary.json", scenario, finished ? &*finished : &partial, context);
      std::cerr << "siftservo run: " << outcome << " (" << error << "); summary in " << (out / "summary.json").string()
                << "\n";
    } catch (const OutputError& e) {
      std::cerr << "siftservo run: " << e.what() << "\n";
    }
  };

  try {
    check_interrupt();  // a signal while the scenario loaded
    sim::EglRenderer egl;
    InterruptibleRenderer renderer(egl);
    std::cout << "scenario " << scenario.name << " (" << args.scenario << "), seed " << scenario.scene.seed << ", "
              << scenario.targets.size() << " target(s); renderer: " << renderer.description() << "\n";
    taught = teach_scenario(scenario, renderer, out / "models", !args.reteach, &std::cout);
    check_interrupt();

    std::optional<FrameOutput> frames;
    if (args.every > 0) frames.emplace(out, args.every);
    std::optional<VideoOutput> video;
    if (args.video)
      video.emplace(args.video_file, args.video_fps, reference_images(out / "models", taught), args.fast_video);
    EpisodeOptions options;
    options.controller = controller;
    std::optional<Recorder> recorder;
    if (!args.record.empty()) {
      recorder.emplace(args.record);
      recorder->begin(scenario, scenario.scene.seed, {});
      options.step_sink = [&](const StepSample& s) { recorder->add(s); };
    }
    // Frames of every state, so that every row of log.csv has its frame (the servo's own frames
    // are the same either way).
    options.render_all_states = args.every > 0;
    if (frames) options.frame_sink = [&](const cv::Mat& f, const FrameInfo& i) { frames->offer(f, i); };
    if (video) {
      options.video_sink = [&](const VideoFrame& f) { video->offer(f); };
      options.video_fps = args.video_fps;
      if (args.fast_video) {
        options.observer_size = options.wrist_size = cv::Size(kVideoPanelWidth * 2 / 5, kVideoPanelHeight * 2 / 5);
        options.observer_shadows = false;
      }
    }
    std::optional<grasp::State> last_state;
    std::string last_target;
    std::size_t target_number = 0;
    const auto episode_start = Clock::now();
    options.progress = [&](const StepRecord& r) {
      partial.log.push_back(r);
      if (r.target != last_target && r.state != grasp::State::kTransfer && r.state != grasp::State::kSettle) {
        last_target = r.target;
        ++target_number;
        const double so_far = std::chrono::duration<double>(Clock::now() - episode_start).count();
        std::printf("== target %zu of %zu: %s (%.0f s so far", target_number, scenario.targets.size(), r.target.c_str(),
                    wall());
        if (target_number > 1)
          std::printf("; about %.0f s left", so_far / static_cast<double>(target_number - 1) *
                                                 static_cast<double>(scenario.targets.size() - target_number + 1));
        std::printf(")\n");
      }
      print_progress(r, args.quiet, last_state);
      check_interrupt();
    };
    finished = run_episode(scenario, taught, renderer, options);
    const EpisodeResult& result = *finished;
    if (video) video->close();
    if (recorder) recorder->end(result);

    write_log(out / "log.csv", result.log);
    const auto plots = write_plots(out, result, scenario);
    context.outcome = result.success ? "success" : "target_failed";
    context.wall_time_s = wall();
    write_summary(out / "summary.json", scenario, &result, context);
    print_table(result, context.wall_time_s);
    std::cout << "outputs: " << (out / "summary.json").string() << ", " << (out / "log.csv").string() << ", "
              << plots.size() << " plots in " << (out / "plots").string();
    if (frames && args.every > 0)
      std::cout << ", frames in " << (out / "frames").string() << " and " << (out / "annotated").string();
    if (video)
      std::cout << ", video " << video->file().string() << " (" << video->frames() << " frames at " << args.video_fps
                << " per simulated second)";
    std::cout << "\n";
    return result.success ? cli::kOk : cli::kFailed;
  } catch (const Interrupted& i) {
    finish_early("interrupted", std::string("stopped by ") + signal_name(i.signal));
    return cli::kInterrupted;
  } catch (const OutputError& e) {
    finish_early("error", e.what());
    return cli::kOutputError;
  } catch (const sim::WriteError& e) {  // the video (ffmpeg failed, its pipe broke)
    finish_early("error", e.what());
    return cli::kOutputError;
  } catch (const servo::ModelFileError& e) {
    finish_early("error", e.what());
    return cli::kOutputError;
  } catch (const ScenarioError& e) {
    finish_early("error", e.what());
    return cli::kBadInput;
  } catch (const std::exception& e) {
    finish_early("error", e.what());
    return cli::kBadInput;
  }
}

int run_teach(int argc, char** argv) {
  Arguments args;
  CLI::App app(
      "Teach every target of a scenario: reference image at the pre-grasp pose, verification views, "
      "automatic feature identification. From photographs instead: 'siftservo teach --image REF.png --help'.",
      argv[0]);
  cli::configure(app, "siftservo",
                 "Outputs: DIR/models/NAME.model, NAME.provenance (what it was taught from) and NAME_reference.png; "
                 "'siftservo run' with the same --out reuses them while the scene is the same.\n" +
                     cli::exit_status_text(true, false) + " 1: a target has too few verified features.");
  add_common(app, args);
  if (const auto status = cli::parse(app, argc, argv)) return *status;
  const Scenario scenario = prepare(args);
  try {
    check_interrupt();  // a signal while the scenario loaded
    sim::EglRenderer renderer;
    const auto taught =
        teach_scenario(scenario, renderer, std::filesystem::path(args.out) / "models", false, &std::cout);
    bool ok = true;
    for (const auto& t : taught)
      if (static_cast<int>(t.model.features.size()) < scenario.control.min_features) {
        std::cout << "teach " << t.name << ": only " << t.model.features.size() << " verified features\n";
        ok = false;
      }
    return ok ? cli::kOk : cli::kFailed;
  } catch (const OutputError& e) {
    std::cerr << "siftservo teach: " << e.what() << "\n";
    return cli::kOutputError;
  } catch (const servo::ModelFileError& e) {
    std::cerr << "siftservo teach: " << e.what() << "\n";
    return cli::kOutputError;
  }
}

}  // namespace

int run_run_command(int argc, char** argv) { return run_run(argc, argv); }
int run_teach_command(int argc, char** argv) { return run_teach(argc, argv); }

}  // namespace siftservo::app
