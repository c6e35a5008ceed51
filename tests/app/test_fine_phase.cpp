// The servo's estimates near the reference, where the fine phase ends (demo::measure_estimate_bias):
// rendered frames around the taught pose of the tea box, real SIFT, the planar pose and the moments.
// Centre-sampled rendering aliases the texture, so that the reference image's own sub-pixel
// errors become a fixed offset of every estimate near it (the servo settled 0.3-0.45 mm and
// 0.1-0.24 deg beside the truth, x with the tilt about y); 2 x 2 samples per pixel remove it.
#include <gtest/gtest.h>

#include <filesystem>

#include "siftservo/demo/episode.hpp"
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

// The kinds of scene where the fine phase was seen to settle beside the truth: a look-alike pair
// side by side, and a cereal box alone. From starts with a roll of up to 60 deg, the servo
// converges with the truth within twice the precision stop's tolerances. (The held-out scenes
// of those reports are not in the repository; these rebuilt ones converge within twice the
// tolerance with centre sampling too, so they guard the result rather than reproduce the bias:
// the test above does that.)
TEST(FinePhase, ALookAlikePairAndTheCerealBoxEndWithinTwiceThePrecisionTolerance) {
  static sim::EglRenderer renderer;
  struct Case {
    std::string label, lookalike_xyz, start;
  };
  const Case cases[] = {{"pair", "[0.0, 0.15, 0]", "{xyz_mm: [-25, 10, 40], rpy_deg: [10, 4, 60]}"},
                        {"pair_2", "[0.0, 0.15, 0]", "{xyz_mm: [30, 20, -15], rpy_deg: [-8, 6, -50]}"},
                        {"alone", "[0.0, 0.0, 0.5]", "{xyz_mm: [-15, -20, 20], rpy_deg: [7, 7, -35]}"}};
  for (const Case& c : cases) {
    const demo::Scenario s =
        demo::load_scenario(fs::path(SIFTSERVO_SOURCE_DIR) / "tests" / "app" / "data" / "lookalike_pair.yaml",
                            {{"objects.1.pose.xyz", c.lookalike_xyz}, {"episode.start.displacement", c.start}});
    const fs::path models = fs::path(SIFTSERVO_BINARY_DIR) / "test_output" / "fine_phase" / c.label;
    const auto taught = demo::teach_scenario(s, renderer, models, true, nullptr);
    const demo::EpisodeResult e = demo::run_episode(s, taught, renderer, demo::EpisodeOptions{});
    const demo::TargetOutcome& t = e.targets.front();
    ASSERT_TRUE(t.converged) << c.label << ": " << t.failure;
    EXPECT_TRUE(t.grasped) << c.label << ": " << t.failure;
    EXPECT_LT(t.final_task_error.max_translation_mm(), 2.0 * 0.25) << c.label;
    EXPECT_LT(t.final_task_error.max_rotation_deg(), 2.0 * 0.1) << c.label;
  }
}

}  // namespace
