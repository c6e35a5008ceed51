// The full-frame-SIFT pipeline and the fast pipeline (servo::FeatureTracker) on the same rendered
// episode from the paper's start, at 320x240 and 640x480, in one process: per-stage CPU and wall
// time per frame, the servo's overhead over SIFT, the loop speedup and both final task errors
// (docs/report.md, part 9, shows the same).
// Run: <build>/bench/siftservo_pipeline_bench [--json] [--params eval/params.yaml] [--quick]
#include <cstdio>
#include <cstring>
#include <exception>
#include <iostream>
#include <string>

#include "experiments.hpp"
#include "siftservo/servo/sift_extractor.hpp"

int main(int argc, char** argv) {
  siftservo::servo::keep_sift_memory();
  bool json = false;
  bool quick = false;
  std::string params = std::string(SIFTSERVO_SOURCE_DIR) + "/eval/params.yaml";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--json")
      json = true;
    else if (a == "--quick")
      quick = true;
    else if (a == "--params" && i + 1 < argc)
      params = argv[++i];
    else {
      std::cerr << "usage: siftservo_pipeline_bench [--json] [--quick] [--params FILE]\n";
      return 2;
    }
  }
  try {
    const siftservo::eval::Params p = siftservo::eval::load_params(params, quick);
    const auto comparisons = siftservo::eval::compare_pipelines(p);
    if (json) {
      std::cout << siftservo::eval::pipeline_json(comparisons);
    } else {
      for (const auto& c : comparisons)
        std::printf(
            "%dx%d: full frame %.2f ms/frame (SIFT %.2f, match %.3f, control %.3f), fast %.2f ms/frame "
            "(%d SIFT frames of %d), overhead over SIFT %.3f, loop speedup %.2f, final error full %.3f mm / "
            "%.3f deg, fast %.3f mm / %.3f deg\n",
            c.width, c.height, c.full.loop.cpu_ms, c.full.sift.cpu_ms, c.full.match.cpu_ms, c.full.control.cpu_ms,
            c.fast.loop.cpu_ms, c.fast.sift_frames, c.fast.frames, c.overhead_over_sift, c.loop_speedup,
            c.full.final_mm, c.full.final_deg, c.fast.final_mm, c.fast.final_deg);
    }
  } catch (const std::exception& e) {
    std::cerr << "siftservo_pipeline_bench: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
