// siftservo render SCENE.yaml [--camera x,y,z,roll,pitch,yaw] --out frame.png [...]
// Renders views of a scene file (see scenarios/README.md) with the headless EGL renderer.
#include "siftservo/sim/frame_io.hpp"
#include "siftservo/sim/renderer.hpp"
#include "siftservo/sim/scene_file.hpp"

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace siftservo::app {

namespace {

constexpr const char* kRenderUsage =
    "usage: siftservo render SCENE.yaml --out FRAME.png [options]\n"
    "  --camera x,y,z,roll,pitch,yaw  camera pose X_WC in the world: metres and degrees,\n"
    "                                 R = Rz(yaw) Ry(pitch) Rx(roll) applied to the camera frame\n"
    "                                 (OpenCV: x right, y down, z optical axis); all angles zero\n"
    "                                 looks up along world +z, roll 180 looks straight down.\n"
    "                                 Default: the scene's camera mount.\n"
    "  --time SECONDS                 simulated time before the (first) frame (default: the\n"
    "                                 scene's physics.settle_time)\n"
    "  --frames N                     render N frames, 1/FPS s of simulation apart (default 1);\n"
    "                                 --out then receives the last frame\n"
    "  --fps FPS                      frame rate of the sequence and the video (default 30)\n"
    "  --dump DIR  --every K          write every K-th frame as DIR/frame_NNNNNN.png\n"
    "  --video FILE.mp4               make a video of the frames with ffmpeg\n"
    "exit status: 0 ok, 2 bad input (the message names the file, key or option)\n";

struct BadInput : std::runtime_error {
  using std::runtime_error::runtime_error;
};

double parse_number(const std::string& text, const std::string& option) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size() || !std::isfinite(v)) throw std::invalid_argument(text);
    return v;
  } catch (const std::exception&) {
    throw BadInput(option + ": expected a number, got '" + text + "'");
  }
}

Eigen::Isometry3d parse_camera(const std::string& text) {
  std::vector<double> v;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) v.push_back(parse_number(item, "--camera"));
  if (v.size() != 6) throw BadInput("--camera: expected 6 comma-separated numbers x,y,z,roll,pitch,yaw, got '" + text + "'");
  constexpr double kDegree = 3.14159265358979323846 / 180.0;
  return sim::pose_from_xyz_rpy(v[0], v[1], v[2], v[3] * kDegree, v[4] * kDegree, v[5] * kDegree);
}

}  // namespace

int run_render_command(int argc, char** argv) {
  std::string scene_file;
  std::string out;
  std::optional<Eigen::Isometry3d> camera;
  std::optional<double> time;
  int frames = 1;
  double fps = 30.0;
  std::string dump;
  int every = 1;
  std::string video;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw BadInput(a + ": missing value");
        return argv[++i];
      };
      if (a == "--help" || a == "-h") {
        std::cout << kRenderUsage;
        return 0;
      } else if (a == "--camera") {
        camera = parse_camera(value());
      } else if (a == "--out") {
        out = value();
      } else if (a == "--time") {
        time = parse_number(value(), a);
        if (*time < 0 || *time > 3600.0) throw BadInput("--time: must be in [0, 3600] s");
      } else if (a == "--frames") {
        const double f = parse_number(value(), a);  // a whole number in range, checked before the conversion
        if (f != std::floor(f) || f < 1 || f > 100000) throw BadInput("--frames: must be a whole number in [1, 100000]");
        frames = static_cast<int>(f);
      } else if (a == "--fps") {
        fps = parse_number(value(), a);
        if (!(fps > 0)) throw BadInput("--fps: must be > 0");
      } else if (a == "--dump") {
        dump = value();
      } else if (a == "--every") {
        every = static_cast<int>(parse_number(value(), a));
        if (every < 1) throw BadInput("--every: must be >= 1");
      } else if (a == "--video") {
        video = value();
      } else if (!a.empty() && a[0] == '-') {
        throw BadInput("unknown option '" + a + "'");
      } else if (scene_file.empty()) {
        scene_file = a;
      } else {
        throw BadInput("unexpected argument '" + a + "' (one scene file only)");
      }
    }
    if (scene_file.empty()) throw BadInput("missing SCENE.yaml");
    if (out.empty()) throw BadInput("missing --out FRAME.png");
  } catch (const BadInput& e) {
    std::cerr << "siftservo render: " << e.what() << "\n" << kRenderUsage;
    return 2;
  }

  sim::SceneDescription scene;
  try {
    scene = sim::load_scene_file(scene_file, {"episode"});  // scenario files render too (their episode is not used)
  } catch (const sim::SimError& e) {
    std::cerr << "siftservo render: " << e.what() << "\n";
    return 2;
  }
  auto world = sim::make_world(scene);
  if (camera) world->set_camera_mount("world", *camera);
  world->step(time.value_or(scene.settle_time));

  sim::EglRenderer renderer;
  std::optional<sim::FrameDumper> dumper;
  if (!dump.empty()) dumper.emplace(dump, every);
  std::optional<sim::Mp4Writer> writer;
  if (!video.empty()) writer.emplace(video, fps);
  cv::Mat image;
  for (int k = 0; k < frames; ++k) {
    if (k > 0) world->step(1.0 / fps);
    image = renderer.render(sim::make_scene_view(scene, *world, static_cast<std::uint64_t>(k)));
    if (dumper) dumper->offer(image, k);
    if (writer) writer->write(image);
  }
  if (writer) writer->close();
  if (!cv::imwrite(out, image)) {
    std::cerr << "siftservo render: " << out << ": cannot write the image\n";
    return 2;
  }
  const Eigen::Isometry3d X_WC = world->camera_pose();
  std::cout << "rendered " << frames << " frame(s) of " << scene_file << " at t = " << world->time() << " s with "
            << renderer.description() << "; camera at " << X_WC.translation().transpose() << " -> " << out << "\n";
  return 0;
}

}  // namespace siftservo::app
