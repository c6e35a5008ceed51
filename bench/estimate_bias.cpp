// The servo's estimates of the remaining displacement near the reference, where the fine phase
// ends (demo::measure_estimate_bias): for each scenario's first target, the mean (bias) and rms of
// estimate minus truth over random poses within 0.5 mm / 0.3 deg of the reference, for the planar
// pose (the staged law's residual) and the moment law's L^+ e, rendered with 1 (the pixel centre)
// and 2 x 2 samples per pixel (camera.pixel_samples).
// Run: <build>/bench/siftservo_estimate_bias [SCENARIO.yaml ...] [--poses N]
#include "siftservo/demo/estimate_bias.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"
#include "siftservo/sim/renderer.hpp"

using namespace siftservo;

namespace {

void row(const char* scene, int samples, const char* estimate, const demo::EstimateErrors& e) {
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  std::printf("| %s | %d | %s | %d | %+.3f %+.3f %+.3f / %+.3f %+.3f %+.3f | %.3f %.3f %.3f / %.3f %.3f %.3f |\n",
              scene, samples, estimate, e.poses, 1e3 * e.mean(0), 1e3 * e.mean(1), 1e3 * e.mean(2), kDeg * e.mean(3),
              kDeg * e.mean(4), kDeg * e.mean(5), 1e3 * e.rms(0), 1e3 * e.rms(1), 1e3 * e.rms(2), kDeg * e.rms(3),
              kDeg * e.rms(4), kDeg * e.rms(5));
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> files;
  int poses = 40;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--poses" && i + 1 < argc) {
      poses = std::max(1, std::atoi(argv[++i]));
    } else {
      files.push_back(a);
    }
  }
  if (files.empty())
    for (const char* name : {"paper_experiment", "oblique_view", "dim_light", "multi_object_demo"})
      files.push_back(std::string(SIFTSERVO_SOURCE_DIR) + "/scenarios/" + name + ".yaml");
  sim::EglRenderer renderer;
  std::printf("%d poses within 0.5 mm / 0.3 deg of the reference; estimate minus truth, camera frame\n\n", poses);
  std::printf(
      "| scene (first target) | samples per pixel | estimate | poses | mean x y z mm / about x y z deg | rms x y "
      "z mm / about x y z deg |\n|---|---|---|---|---|---|\n");
  for (const std::string& file : files) {
    for (const int samples : {1, 2}) {
      demo::Scenario scenario;
      try {
        scenario = demo::load_scenario(file, {{"camera.pixel_samples", std::to_string(samples)}});
      } catch (const std::exception& e) {
        std::cerr << e.what() << "\n";
        return 2;
      }
      const auto models = std::filesystem::temp_directory_path() / "siftservo_estimate_bias_models";
      const auto taught = demo::teach_scenario(scenario, renderer, models, false, nullptr);
      const demo::EstimateBias b = demo::measure_estimate_bias(scenario, renderer, taught.front(), poses, 1);
      const std::string scene = std::filesystem::path(file).stem().string() + " (" + taught.front().name + ")";
      row(scene.c_str(), samples, "planar pose", b.pose);
      row(scene.c_str(), samples, "moments L^+ e", b.moments);
    }
  }
  return 0;
}
