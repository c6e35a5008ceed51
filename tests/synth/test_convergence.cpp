// Closed-loop convergence on the synthetic scene from the paper's start
// (dx = -50 mm, dy = -60 mm, dz = +50 mm, dalpha = 23 deg, dgamma = -60 deg; z_ref = 130 mm).
#include <gtest/gtest.h>

#include <algorithm>
#include <numbers>

#include "siftservo/synth/synthetic_servo.hpp"

namespace siftservo::synth {
namespace {

using servo::ControllerKind;
constexpr double kDeg = std::numbers::pi / 180.0;

SyntheticRunOptions paper_start(ControllerKind kind) {
  SyntheticRunOptions o;
  o.controller.kind = kind;
  return o;
}

// Every controller, for the parameterised suites, named after it.
const ControllerKind kControllers[] = {ControllerKind::kJacobian, ControllerKind::kDecoupled, ControllerKind::kWeighted,
                                       ControllerKind::kPoint, ControllerKind::kStaged};
std::string controller_test_name(const ::testing::TestParamInfo<ControllerKind>& info) {
  return servo::controller_name(info.param);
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

INSTANTIATE_TEST_SUITE_P(Controllers, Convergence, ::testing::ValuesIn(kControllers), controller_test_name);

TEST(TiltedPlane, EveryControllerConvergesUpTo30Degrees) {
  for (ControllerKind kind :
       {ControllerKind::kJacobian, ControllerKind::kDecoupled, ControllerKind::kWeighted, ControllerKind::kPoint}) {
    for (double tilt : {0.0, 15.0, 30.0}) {
      SyntheticRunOptions o = paper_start(kind);
      o.scene.tilt = tilt * kDeg;
      const SyntheticResult r = run_synthetic_servo(o);
      EXPECT_TRUE(r.converged) << servo::controller_name(kind) << " tilt " << tilt << ": " << r.failure;
    }
  }
}

// The roll sweep: a pure roll error of any size, and the same roll with the paper's translation and
// tilt, converges with every controller. The moment controllers take the centroid and dilation
// errors over the derotated points; their translation and tilt commands must be turned back into
// the current camera frame, or beyond 90 deg of roll they push the camera the wrong way.
class RollSweep : public ::testing::TestWithParam<ControllerKind> {};

TEST_P(RollSweep, EveryRollFromMinus180To180Converges) {
  for (int roll = -180; roll <= 180; roll += 15) {
    for (bool with_offsets : {false, true}) {
      SyntheticRunOptions o = paper_start(GetParam());
      // Offsets that keep the face in view at every roll (the paper's 23 deg tilt about the camera
      // centre swings it out of view beyond 90 deg of roll: the staged controller's test below).
      const double offsets[5] = {-0.03, -0.03, 0.03, 10.0 * kDeg, -5.0 * kDeg};
      for (int k = 0; k < 5; ++k) o.start[k] = with_offsets ? offsets[k] : 0.0;
      // The scene's plane is wider than the view at the paper's start; at +-180 deg the circular
      // mean of the orientation change sits on the branch cut: 179.9 deg stands for 180 there.
      o.start[5] = std::clamp(roll * kDeg, -179.9 * kDeg, 179.9 * kDeg);
      const SyntheticResult r = run_synthetic_servo(o);
      EXPECT_TRUE(r.converged) << servo::controller_name(GetParam()) << " roll " << roll
                               << (with_offsets ? " with offsets" : " alone") << ": " << r.failure;
      EXPECT_LT(r.final_error.max_translation_mm(), 1.0) << roll;
      // The path stays near the straight line (the old frame error spiralled: 5x beyond 90 deg).
      // Point IBVS is exempt: its straight image paths make the camera retreat along the optical
      // axis for large rolls (Chaumette 1998), up to 2.5x the straight line here.
      if (with_offsets && GetParam() != ControllerKind::kPoint) {
        EXPECT_LT(r.path_length_mm, 2.5 * r.straight_line_mm) << roll;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Controllers, RollSweep, ::testing::ValuesIn(kControllers), controller_test_name);

TEST(StagedController, ThePapersOffsetsAtEveryRollIncludingBlindStarts) {
  // The paper's start (23 deg of tilt about the camera centre, 50-60 mm off) at rolls of 105 deg
  // and more puts the whole face out of view: nothing matches at the start. The staged controller
  // searches (a spiral of the optical axis), then servos on the planar pose, then on the moments.
  int blind = 0;
  for (int roll = -180; roll <= 180; roll += 15) {
    SyntheticRunOptions o = paper_start(ControllerKind::kStaged);
    o.start[5] = std::clamp(roll * kDeg, -179.9 * kDeg, 179.9 * kDeg);
    o.max_iterations = 200;
    const SyntheticResult r = run_synthetic_servo(o);
    EXPECT_TRUE(r.converged) << "roll " << roll << ": " << r.failure;
    EXPECT_LT(r.final_error.max_translation_mm(), 0.1) << roll;
    EXPECT_LT(r.final_error.max_rotation_deg(), 0.1) << roll;
    ASSERT_FALSE(r.log.empty());
    if (r.log.front().diagnostics.phase == servo::Phase::kSearch) ++blind;
    // Every phase the run went through is one of the three, in order.
    servo::Phase last = servo::Phase::kSearch;
    for (const auto& it : r.log) {
      const servo::Phase p = it.diagnostics.phase;
      EXPECT_TRUE(p == servo::Phase::kSearch || p == servo::Phase::kCoarse || p == servo::Phase::kFine)
          << roll << ": " << servo::to_string(p) << " " << it.diagnostics.status_text();
      if (p == servo::Phase::kSearch) {
        EXPECT_EQ(last, servo::Phase::kSearch) << roll;   // no return to the search once the face was seen
        EXPECT_EQ(it.twist.value.head<3>().norm(), 0.0);  // the search only turns the camera
      }
      last = p;
    }
    EXPECT_EQ(r.log.back().diagnostics.phase, servo::Phase::kFine) << roll;
  }
  EXPECT_GE(blind, 6);  // the sweep really includes blind starts
}

TEST(StagedController, NeverMovesOnUnverifiedMatches) {
  const servo::Keypoint ref{10.0, 5.0, 0.1, 2.0};
  std::vector<servo::Keypoint> reference(20, ref);
  for (int i = 0; i < 20; ++i) {
    reference[static_cast<std::size_t>(i)].u = 10.0 * (i % 5) - 20.0;
    reference[static_cast<std::size_t>(i)].v = 12.0 * (i / 5) - 18.0;
  }
  servo::ControllerOptions co;
  co.kind = ControllerKind::kStaged;
  servo::Controller c(co, reference, 0.13, 300.0);
  std::vector<servo::Match> matches;
  for (int i = 0; i < 20; ++i) matches.push_back({i, i, 0.0F});
  // Seen once (verified), then the same matches unverified: the controller holds.
  ASSERT_EQ(c.step(servo::MatchSet{matches, true}, reference).diagnostics.phase, servo::Phase::kFine);
  const servo::ControlOutput held = c.step(servo::MatchSet{matches, false}, reference);
  EXPECT_EQ(held.diagnostics.phase, servo::Phase::kHold);
  EXPECT_EQ(held.twist.value, servo::Vector6d::Zero());
  EXPECT_EQ(held.diagnostics.hold_reason, servo::HoldReason::kTooFewVerified);
  EXPECT_NE(held.diagnostics.message.find("not verified"), std::string::npos) << held.diagnostics.message;
  // Too few verified matches: hold too.
  const std::vector<servo::Match> few(matches.begin(), matches.begin() + 5);
  EXPECT_EQ(c.step(servo::MatchSet{few, true}, reference).twist.value, servo::Vector6d::Zero());
  // Before anything was seen, unverified matches make it search (turn only), not servo.
  c.reset();
  const servo::ControlOutput searching = c.step(servo::MatchSet{matches, false}, reference);
  EXPECT_EQ(searching.diagnostics.phase, servo::Phase::kSearch);
  EXPECT_EQ(searching.twist.value.head<3>().norm(), 0.0);
  EXPECT_GT(searching.twist.value.tail<3>().norm(), 0.0);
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
