// siftservo render SCENE.yaml --out FRAME.png [--camera x,y,z,roll,pitch,yaw] [--frames N] [...]
// Renders views of a scene file (see scenarios/README.md) with the headless EGL renderer.
#include "siftservo/cli/cli.hpp"
#ifdef SIFTSERVO_HAVE_GRASP
#include "siftservo/demo/episode.hpp"
#include "siftservo/demo/observer.hpp"
#include "siftservo/demo/robot_setup.hpp"
#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"
#include "siftservo/grasp/gripper.hpp"
#endif

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "siftservo/plot/plot.hpp"
#include "siftservo/sim/frame_io.hpp"
#include "siftservo/sim/renderer.hpp"
#include "siftservo/sim/scene_file.hpp"
#include "siftservo/sim/yaml_reader.hpp"

namespace siftservo::app {
using namespace siftservo::demo;  // the demonstrator library: scenario, teaching, episode, outputs

namespace {

double parse_number(const std::string& text, const std::string& option) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size() || !std::isfinite(v)) throw std::invalid_argument(text);
    return v;
  } catch (const std::exception&) {
    throw cli::UsageError(cli::kBadInput, option + ": expected a number, got '" + text + "'");
  }
}

Eigen::Isometry3d parse_camera(const std::string& text) {
  std::vector<double> v;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) v.push_back(parse_number(item, "--camera"));
  if (v.size() != 6)
    throw cli::UsageError(cli::kBadInput,
                          "--camera: expected 6 comma-separated numbers x,y,z,roll,pitch,yaw, got '" + text + "'");
  constexpr double kDegree = 3.14159265358979323846 / 180.0;
  return sim::pose_from_xyz_rpy(v[0], v[1], v[2], v[3] * kDegree, v[4] * kDegree, v[5] * kDegree);
}

}  // namespace

int run_render_command(int argc, char** argv) {
  std::string scene_file;
  std::string out;
  std::string camera_text;
  std::optional<double> time;
  int frames = 1;
  double fps = 30.0;
  std::string dump;
  int every = 1;
  std::string video;
  CLI::App app(
      "Render views of a scene file (scenarios/README.md) with the headless EGL renderer; episode "
      "scenarios render too (their episode section is not used).",
      argv[0]);
  cli::configure(app, "siftservo", cli::exit_status_text(false, false));
  app.add_option("scene", scene_file, "the scene or scenario file")->required()->type_name("SCENE.yaml");
  app.add_option("--out", out, "the image written (the last frame); PNG, JPEG, ... by its extension")
      ->required()
      ->type_name("FRAME.png");
  app.add_option("--camera", camera_text,
                 "camera pose X_WC in the world: metres and degrees, R = Rz(yaw) Ry(pitch) Rx(roll) applied to the "
                 "camera frame (OpenCV: x right, y down, z optical axis); roll 180 looks straight down; 'start': the "
                 "gripper's camera at the start pose (episode scenarios); 'observer': the demo video's outside view "
                 "(the file's observer: key or its default, 640x480; episode scenarios with the gripper at its start "
                 "pose). Default: the scene's camera mount")
      ->type_name("x,y,z,roll,pitch,yaw");
  app.add_option("--time", time, "simulated time before the first frame [s] (default: the scene's settle_time)")
      ->check(CLI::Range(0.0, sim::kMaxSimulatedTime).description("in [0, 3600] s"))
      ->type_name("SECONDS");
  app.add_option("--frames", frames, "how many frames to render, 1/FPS s of simulation apart")
      ->check(CLI::Range(1, 100000))
      ->type_name("N");
  app.add_option("--fps", fps, "frame rate of the sequence and the video")
      ->check(CLI::PositiveNumber)
      ->check(cli::within(0.01, 1000.0));
  app.add_option("--dump", dump, "write every K-th frame (--every) as DIR/frame_NNNNNN.png")->type_name("DIR");
  app.add_option("--every", every, "with --dump: write every K-th frame")
      ->check(CLI::Range(1, 1000000))
      ->type_name("K");
  app.add_option("--video", video, "make a video of the frames with ffmpeg (default FILE: --out with .mp4)")
      ->expected(0, 1)
      ->type_name("[=FILE.mp4]");
#ifdef SIFTSERVO_HAVE_GRASP
  std::string start_target;
  app.add_option("--gripper-at-start", start_target,
                 "episode scenarios: draw the gripper at the start pose of TARGET (default: the first target), "
                 "where 'siftservo run' starts its servo")
      ->expected(0, 1)
      ->type_name("[=TARGET]");
#endif
  if (const auto status = cli::parse(app, argc, argv)) return *status;
  // The range check lets a NaN through (no comparison holds for it).
  if (time && !std::isfinite(*time))
    throw cli::UsageError(
        cli::kBadInput, "--time: must be a finite number of seconds in [0, 3600] (got " + std::to_string(*time) + ")");
  std::optional<Eigen::Isometry3d> camera;
  // --camera start: the eye-in-hand camera of the gripper at its start pose.
  const bool camera_at_start = camera_text == "start";
  // --camera observer: the outside view of the demo video.
  const bool camera_observer = camera_text == "observer";
  if (!camera_text.empty() && !camera_at_start && !camera_observer) camera = parse_camera(camera_text);
#ifdef SIFTSERVO_HAVE_GRASP
  bool gripper_at_start = app.count("--gripper-at-start") > 0 || camera_at_start;
#else
  const bool gripper_at_start = false;
  if (camera_at_start) throw cli::UsageError(cli::kBadInput, "--camera start: this build has no gripper");
  if (camera_observer) throw cli::UsageError(cli::kBadInput, "--camera observer: this build has no episode scenarios");
#endif
  const bool want_video = app.count("--video") > 0;
  if (want_video && video.empty()) video = std::filesystem::path(out).replace_extension(".mp4").string();
  // Every path before any work.
  cli::check_input_file(scene_file, "scene");
  if (!cv::haveImageWriter(out))
    throw cli::UsageError(cli::kBadInput, "--out: " + out + ": no image format for this extension (use .png or .jpg)");
  cli::check_output_file(out, "--out");
  if (!dump.empty()) cli::check_output_folder(dump, "--dump");
  if (want_video) {
    if (std::filesystem::path(video).extension() != ".mp4")
      throw cli::UsageError(cli::kBadInput,
                            "--video: expected a .mp4 file name, got '" + video + "' (write --video=FILE.mp4)");
    cli::check_output_file(video, "--video");
  }

  sim::SceneDescription scene;
  bool episode_file = false;  // the file has an episode: section
  // The scene and, for the start pose, the scenario: one cache, each mesh and texture read once.
  sim::ModelCache models;
  try {
    // Scenario files render too (their episode is not used but for the gripper's start).
    scene = sim::load_scene_file(scene_file, {"episode", "observer"}, &models);
    const sim::YamlReader reader(scene_file);
    episode_file = static_cast<bool>(reader.parse_mapping(reader.read_file("scene"), "scene")["episode"]);
  } catch (const sim::SimError& e) {
    std::cerr << "siftservo render: " << e.what() << "\n";
    return cli::kBadInput;
  }
#ifdef SIFTSERVO_HAVE_GRASP
  // The observer's preview of an episode shows its start state: the gripper where the servo starts.
  if (camera_observer && episode_file) gripper_at_start = true;
#else
  (void)episode_file;
#endif
  auto world = sim::make_world(scene);
  if (camera) world->set_camera_mount("world", *camera);
  std::function<void(double)> step = [&](double seconds) { world->step(seconds); };
  std::function<void(sim::SceneView&)> decorate = [](sim::SceneView&) {};
#ifdef SIFTSERVO_HAVE_GRASP
  std::unique_ptr<grasp::Gripper> gripper;
  Scenario scenario;  // the episode scenario (with --gripper-at-start or --camera start|observer)
  std::vector<Eigen::Isometry3d> start_cameras;  // where each target's servo starts
  if (gripper_at_start) {
    // Where `run` starts the servo for this target: its taught pre-grasp pose and start.
    try {
      scenario = load_scenario(scene_file, &models);
    } catch (const ScenarioError& e) {
      throw cli::UsageError(cli::kBadInput, std::string(camera_observer ? "" : "--gripper-at-start: ") + e.what());
    }
    std::size_t index = 0;
    if (!start_target.empty()) {
      std::vector<std::string> names;
      for (const auto& t : scenario.targets) names.push_back(t.name);
      const auto it = std::find(names.begin(), names.end(), start_target);
      if (it == names.end()) {
        const auto guess = cli::closest(start_target, names);
        throw cli::UsageError(cli::kBadInput, "--gripper-at-start: no target '" + start_target + "' in " + scene_file +
                                                  (guess ? "; did you mean '" + *guess + "'?" : std::string()));
      }
      index = static_cast<std::size_t>(it - names.begin());
    }
    const auto teach_world = make_teach_world(scenario);
    for (std::size_t i = 0; i < scenario.targets.size(); ++i) {
      const TargetGeometry g = target_geometry(scenario, *teach_world, scenario.targets[i]);
      start_cameras.push_back(i == 0 && scenario.start_camera_pose
                                  ? *scenario.start_camera_pose
                                  : g.X_WR * scenario.targets[i].start.pose(scenario.teach.z_ref));
    }
    const Eigen::Isometry3d X_WC = start_cameras[index];
    const grasp::GripperDescription description = gripper_for_robot(scenario);
    const Eigen::Isometry3d X_WP = palm_for_camera(description, X_WC);
    if (scenario.robot.is_arm()) {
      // The arm as `run` builds it: in front of the targets, its joints solved for the start.
      Eigen::Vector3d centre = Eigen::Vector3d::Zero();
      for (const auto& t : scenario.targets)
        centre += target_geometry(scenario, *teach_world, t).X_WO.translation() /
                  static_cast<double>(scenario.targets.size());
      try {
        gripper = std::make_unique<grasp::Gripper>(*world, description, arm_mount(scenario, centre, X_WP));
      } catch (const ScenarioError& e) {
        throw cli::UsageError(cli::kBadInput, e.what());
      }
    } else {
      gripper = std::make_unique<grasp::Gripper>(*world, description, X_WP);
    }
    step = [&](double seconds) { gripper->step(seconds); };
    decorate = [&](sim::SceneView& view) {
      const auto items = gripper->draw_items();
      view.items.insert(view.items.end(), items.begin(), items.end());
      if (camera_at_start) view.X_WC = gripper->camera_pose();
    };
    std::cout << "gripper at the start pose of " << scenario.targets[index].name << ": camera at "
              << X_WC.translation().transpose() << "\n";
  }
#endif
  if (time && *time / scene.world.time_step > sim::kMaxSettleSteps)
    throw cli::UsageError(cli::kBadInput, "--time " + std::to_string(*time) + " s at the time step of " + scene_file +
                                              " (" + std::to_string(scene.world.time_step) + " s) is " +
                                              std::to_string(std::llround(*time / scene.world.time_step)) +
                                              " physics steps (at most 2000000)");
  step(time.value_or(scene.settle_time));
#ifdef SIFTSERVO_HAVE_GRASP
  // The observer frames the scene as it is now (the gripper at its start pose).
  std::optional<Observer> observer;
  if (camera_observer) {
    if (!gripper) {
      // A scene without an episode: its own observer: key, framing the table and the objects.
      scenario = Scenario{};
      scenario.scene = scene;
      try {
        const sim::YamlReader reader(scene_file);
        if (const YAML::Node node = reader.parse_mapping(reader.read_file("scene"), "scene")["observer"])
          scenario.observer = read_observer(reader, node);
      } catch (const sim::SimError& e) {
        std::cerr << "siftservo render: " << e.what() << "\n";
        return cli::kBadInput;
      }
    }
    const std::vector<sim::DrawItem> robot = gripper ? gripper->draw_items() : std::vector<sim::DrawItem>{};
    observer.emplace(make_observer(scenario, *world, robot, start_cameras, {kVideoPanelWidth, kVideoPanelHeight}));
    decorate = [&](sim::SceneView& view) {
      view = observer_view(scenario, *world, *observer, gripper ? gripper->draw_items() : std::vector<sim::DrawItem>{});
    };
  }
#endif

  sim::EglRenderer renderer;
  std::optional<sim::FrameDumper> dumper;
  if (!dump.empty()) dumper.emplace(dump, every);
  std::optional<sim::Mp4Writer> writer;
  if (!video.empty()) writer.emplace(video, fps);
  cv::Mat image;
  try {
    for (int k = 0; k < frames; ++k) {
      if (k > 0) step(1.0 / fps);
      sim::SceneView view = sim::make_scene_view(scene, *world, static_cast<std::uint64_t>(k));
      decorate(view);
      image = renderer.render(view);
      if (dumper) dumper->offer(image, k);
      if (writer) writer->write(image);
    }
    if (writer) writer->close();
  } catch (const sim::WriteError& e) {  // a frame of --dump
    std::cerr << "siftservo render: " << e.what() << "\n";
    return cli::kOutputError;
  }
  try {
    // Encoded in memory, written and checked (a full disk is an error naming the file and why).
    plot::write_image(image, out, "image");
  } catch (const std::runtime_error& e) {
    std::cerr << "siftservo render: " << e.what() << "\n";
    return cli::kOutputError;
  }
  Eigen::Isometry3d X_WC = world->camera_pose();
#ifdef SIFTSERVO_HAVE_GRASP
  if (camera_at_start) X_WC = gripper->camera_pose();
  if (observer) X_WC = observer->pose(world->time());
#endif
  std::cout << "rendered " << frames << " frame(s) of " << scene_file << " at t = " << world->time() << " s with "
            << renderer.description() << "; camera at " << X_WC.translation().transpose() << " -> " << out << "\n";
  return 0;
}

}  // namespace siftservo::app
