// The servo's estimates near the reference, where the fine phase ends (demo::measure_estimate_bias):
// rendered frames around the taught pose of the tea box, real SIFT, the planar pose and the moments.
// Centre-sampled rendering aliases the texture, so that the reference image's own sub-pixel
// errors become a fixed offset of every estimate near it (the servo settled 0.3-0.45 mm and
// 0.1-0.24 deg beside the truth, x with the tilt about y); 2 x 2 samples per pixel remove it.
#include <gtest/gtest.h>

#include <filesystem>

#include "siftservo/demo/estimate_bias.hpp"
#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"
#include "siftservo/sim/renderer.hpp"

namespace fs = std::filesystem;
using namespace siftservo;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

demo::EstimateBias measure(int samples) {
  static sim::EglRenderer renderer;
  const demo::Scenario s = demo::load_scenario(fs::path(SIFTSERVO_SOURCE_DIR) / "scenarios" / "paper_experiment.yaml",
                                               {{"camera.pixel_samples", std::to_string(samples)}});
  const fs::path models = fs::path(SIFTSERVO_BINARY_DIR) / "test_output" / "fine_phase" / std::to_string(samples);
  fs::remove_all(models);
  const auto taught = demo::teach_scenario(s, renderer, models, false, nullptr);
  return demo::measure_estimate_bias(s, renderer, taught.front(), 24, 3);
}

TEST(FinePhase, TheEstimatesNearTheReferenceAreUnbiasedWithPixelAreaSampling) {
  const demo::EstimateBias sampled = measure(2);
  ASSERT_EQ(sampled.pose.poses, 24);
  ASSERT_EQ(sampled.moments.poses, 24);
  for (const demo::EstimateErrors* e : {&sampled.pose, &sampled.moments}) {
    for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(e->mean(k)), 0.08e-3) << "axis " << k;
    for (int k = 3; k < 5; ++k) EXPECT_LT(std::abs(e->mean(k)), 0.04 * kDeg) << "axis " << k;
    EXPECT_LT(e->rms(0), 0.2e-3);
    EXPECT_LT(e->rms(4), 0.1 * kDeg);
  }
  // The planar pose's roll is exact to hundredths of a degree.
  EXPECT_LT(sampled.pose.rms(5), 0.02 * kDeg);
  // Centre sampling: both read an orbit about the face point (x with the tilt about y) as a
  // fraction of itself.
  const demo::EstimateBias centre = measure(1);
  EXPECT_LT(centre.pose.mean(0), -0.15e-3);
  EXPECT_GT(centre.pose.mean(4), 0.07 * kDeg);
  EXPECT_LT(centre.moments.mean(0), -0.15e-3);
}

}  // namespace
