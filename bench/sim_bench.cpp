// Render + readback time at 320x240 and 640x480 for the scene with every asset
// (scenarios/kitchen_table.yaml), SIFT time and keypoint counts on those frames, and SIFT
// keypoint counts per asset seen from 130 mm.
//
// Usage: siftservo_sim_bench [SCENE.yaml] [--frames N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <opencv2/core/utility.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "siftservo/sim/renderer.hpp"
#include "siftservo/sim/scene_file.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using siftservo::sim::EglRenderer;
using siftservo::sim::Light;
using siftservo::sim::SceneView;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

struct Stats {
  double mean = 0, min = 0, max = 0;
};

Stats stats(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  s.min = *std::min_element(v.begin(), v.end());
  s.max = *std::max_element(v.begin(), v.end());
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::string scene_file = std::string(SIFTSERVO_SOURCE_DIR) + "/scenarios/kitchen_table.yaml";
  int frames = 40;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--frames" && i + 1 < argc)
      frames = std::max(1, std::atoi(argv[++i]));
    else
      scene_file = a;
  }
  const auto scene = siftservo::sim::load_scene_file(scene_file);
  auto world = siftservo::sim::make_world(scene);
  world->step(scene.settle_time);
  EglRenderer renderer;
  std::printf("renderer: %s\nscene: %s (%zu objects), %d frames per size, OpenCV threads %d\n\n",
              renderer.description().c_str(), scene_file.c_str(), scene.world.objects.size(), frames,
              cv::getNumThreads());
  auto sift = cv::SIFT::create();
  std::printf("%-9s %-8s %-33s %-22s %s\n", "size", "shadows", "render+readback ms (mean/min/max)",
              "SIFT detect+compute ms", "keypoints (mean)");
  for (const bool shadows : {false, true})
    for (const cv::Size size : {cv::Size(320, 240), cv::Size(640, 480)}) {
      SceneView view = siftservo::sim::make_scene_view(scene, *world);
      view.shadows = shadows;
      const double k = size.width / static_cast<double>(scene.camera.width);
      view.camera.width = size.width;
      view.camera.height = size.height;
      view.camera.fx = scene.camera.fx * k;
      view.camera.fy = scene.camera.fy * k;
      view.camera.cx = (scene.camera.cx + 0.5) * k - 0.5;
      view.camera.cy = (scene.camera.cy + 0.5) * k - 0.5;
      for (int w = 0; w < 3; ++w) (void)renderer.render(view);  // upload textures, warm caches
      std::vector<double> render_ms;
      std::vector<double> sift_ms;
      double keypoints = 0;
      for (int f = 0; f < frames; ++f) {
        // Move the camera a little each frame, as in a servo loop.
        view.X_WC.translation().x() = 0.002 * f;
        auto t0 = Clock::now();
        const cv::Mat image = renderer.render(view);
        render_ms.push_back(ms_since(t0));
        cv::Mat grey;
        std::vector<cv::KeyPoint> kps;
        cv::Mat desc;
        t0 = Clock::now();
        cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
        sift->detectAndCompute(grey, cv::noArray(), kps, desc);
        sift_ms.push_back(ms_since(t0));
        keypoints += static_cast<double>(kps.size());
      }
      const Stats r = stats(render_ms);
      const Stats s = stats(sift_ms);
      char rtext[64];
      char stext[64];
      std::snprintf(rtext, sizeof(rtext), "%.2f / %.2f / %.2f", r.mean, r.min, r.max);
      std::snprintf(stext, sizeof(stext), "%.1f / %.1f / %.1f", s.mean, s.min, s.max);
      std::printf("%4dx%-4d %-8s %-33s %-22s %.0f\n", size.width, size.height, shadows ? "on" : "off", rtext, stext,
                  keypoints / frames);
    }

  // Each generated object alone, its printed face filling a 320x240 view from 130 mm.
  std::printf("\nper asset, 320x240, fx = 300 px, 130 mm in front of the printed face:\n");
  std::ifstream catalog(siftservo::sim::default_asset_dir() / "catalog.txt");
  std::string line;
  while (std::getline(catalog, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream is(line);
    std::string name, kind, view_face, role;
    Eigen::Vector3d size;
    double mass = 0;
    is >> name >> kind >> size.x() >> size.y() >> size.z() >> mass >> view_face >> role;
    if (role == "table") continue;
    SceneView view;
    view.camera = siftservo::sim::PinholeCamera::centred(320, 240, 300.0);
    Eigen::Matrix3d R;
    Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
    if (view_face == "+z") {
      R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
      X_WC.translation() = Eigen::Vector3d(0, 0, size.z() / 2 + 0.130);
    } else {
      R << 1, 0, 0, 0, 0, 1, 0, -1, 0;
      X_WC.translation() = Eigen::Vector3d(0, -size.y() / 2 - 0.130, 0);
    }
    X_WC.linear() = R;
    view.X_WC = X_WC;
    Light key;
    key.direction_W = Eigen::Vector3d(0.3, 0.6, -0.8).normalized();
    key.intensity = 0.7;
    Light fill;
    fill.direction_W = Eigen::Vector3d(-0.5, 0.4, -0.3).normalized();
    fill.intensity = 0.25;
    view.lights = {key, fill};
    view.items.push_back({siftservo::sim::load_model(siftservo::sim::default_asset_dir() / (name + ".obj")),
                          Eigen::Isometry3d::Identity()});
    const cv::Mat image = renderer.render(view);
    cv::Mat grey;
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    std::vector<cv::KeyPoint> kps;
    cv::Mat desc;
    const auto t0 = Clock::now();
    sift->detectAndCompute(grey, cv::noArray(), kps, desc);
    std::printf("  %-24s %-10s %5zu keypoints  %6.1f ms\n", name.c_str(), role.c_str(), kps.size(), ms_since(t0));
  }
  return 0;
}
