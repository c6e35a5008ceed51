// Closed-loop convergence on the synthetic scene from the paper's start
// (dx = -50 mm, dy = -60 mm, dz = +50 mm, dalpha = 23 deg, dgamma = -60 deg; z_ref = 130 mm).
#include "siftservo/synth/synthetic_servo.hpp"

#include <gtest/gtest.h>

#include <numbers>

namespace siftservo::synth {
namespace {

using servo::ControllerKind;
constexpr double kDeg = std::numbers::pi / 180.0;

SyntheticRunOptions paper_start(ControllerKind kind) {
  SyntheticRunOptions o;
  o.controller.kind = kind;
  return o;
}

class Convergence : public ::testing::TestWithParam<ControllerKind> {};

TEST_P(Convergence, NoiseFreeReachesATenthOfAMillimetreAndDegree) {
  const SyntheticResult r = run_synthetic_servo(paper_start(GetParam()));
  EXPECT_TRUE(r.converged) << r.failure;
  EXPECT_LT(r.final_error.max_translation_mm(), 0.1);
  EXPECT_LT(r.final_error.max_rotation_deg(), 0.1);
  EXPECT_GT(r.iterations_to_tolerance, 0);
  EXPECT_LT(r.iterations_to_tolerance, 150);
}

TEST_P(Convergence, StillConvergesWithNoiseAndDropout) {
  SyntheticRunOptions o = paper_start(GetParam());
  o.noise.pixel = 0.3;
  o.noise.dropout = 0.5;
  const SyntheticResult r = run_synthetic_servo(o);
  EXPECT_TRUE(r.converged) << r.failure;
  EXPECT_LT(r.iterations_to_tolerance, 200);
  // Over the last 100 iterations the error stays small (it converged; it is not a lucky last step).
  double worst_mm = 0.0;
  double worst_deg = 0.0;
  for (std::size_t i = r.log.size() - 100; i < r.log.size(); ++i) {
    worst_mm = std::max(worst_mm, r.log[i].task.max_translation_mm());
    worst_deg = std::max(worst_deg, r.log[i].task.max_rotation_deg());
  }
  EXPECT_LT(worst_mm, 1.0);
  EXPECT_LT(worst_deg, 1.0);
  EXPECT_LT(r.min_features_used, 60);  // dropout really removed features
}

TEST_P(Convergence, SameSeedSameRunBitForBit) {
  SyntheticRunOptions o = paper_start(GetParam());
  o.noise.pixel = 0.3;
  o.noise.dropout = 0.5;
  o.max_iterations = 60;
  const SyntheticResult a = run_synthetic_servo(o);
  const SyntheticResult b = run_synthetic_servo(o);
  ASSERT_EQ(a.log.size(), b.log.size());
  for (std::size_t i = 0; i < a.log.size(); ++i) EXPECT_EQ(a.log[i].twist.value, b.log[i].twist.value);
}

INSTANTIATE_TEST_SUITE_P(Controllers, Convergence,
                         ::testing::Values(ControllerKind::kJacobian, ControllerKind::kDecoupled,
                                           ControllerKind::kWeighted, ControllerKind::kPoint),
                         [](const auto& info) { return std::string(servo::controller_name(info.param)); });

TEST(TiltedPlane, EveryControllerConvergesUpTo30Degrees) {
  for (ControllerKind kind : {ControllerKind::kJacobian, ControllerKind::kDecoupled, ControllerKind::kWeighted,
                              ControllerKind::kPoint}) {
    for (double tilt : {0.0, 15.0, 30.0}) {
      SyntheticRunOptions o = paper_start(kind);
      o.scene.tilt = tilt * kDeg;
      const SyntheticResult r = run_synthetic_servo(o);
      EXPECT_TRUE(r.converged) << servo::controller_name(kind) << " tilt " << tilt << ": " << r.failure;
    }
  }
}

TEST(FiveDof, AggregatedAlphaBetaConvergesWithoutRoll) {
  // The paper's KATANA: one rotation command for alpha and beta about the camera x axis. From the
  // paper's start without the roll the five axes reach the reference; with the -60 deg roll the
  // camera-fixed axis accumulates a beta offset that five features cannot see (pinned below).
  SyntheticRunOptions o = paper_start(ControllerKind::kDecoupled);
  o.controller.aggregate_alpha_beta = true;
  o.controller.aggregate_axis = Eigen::Vector2d(1.0, 0.0);
  o.start[5] = 0.0;
  const SyntheticResult r = run_synthetic_servo(o);
  EXPECT_TRUE(r.converged) << r.failure;
  EXPECT_LT(r.final_error.max_translation_mm(), 1.0);
  EXPECT_EQ(r.log.back().twist.value(servo::kBeta), 0.0);
  o.start[5] = -60.0 * kDeg;
  const SyntheticResult rolled = run_synthetic_servo(o);
  EXPECT_GT(std::abs(rolled.final_error.beta_deg), 5.0);
}

}  // namespace
}  // namespace siftservo::synth
