// The target-motion filter (target_motion.hpp) on synthetic motion: a constant velocity, a step in
// velocity, white noise against the closed-form variance ratios, jumps and gaps, and the reference
// position's sign convention.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "siftservo/servo/target_motion.hpp"

namespace siftservo::servo {
namespace {

constexpr double kDt = 1.0 / 3.0;

TEST(TargetMotion, TracksAConstantVelocityWithoutLag) {
  TargetMotionFilter f;
  const Eigen::Vector3d v(0.04, -0.01, 0.0), p0(0.1, 0.2, 0.8);
  EXPECT_FALSE(f.has_velocity());
  for (int k = 0; k < 20; ++k) {
    ASSERT_TRUE(f.update(k * kDt, p0 + v * k * kDt));
    if (k >= 1) {
      EXPECT_NEAR((f.velocity() - v).norm(), 0.0, 1e-12) << k;
      EXPECT_NEAR((f.position_at(k * kDt + 0.3) - (p0 + v * (k * kDt + 0.3))).norm(), 0.0, 1e-12) << k;
    }
  }
  EXPECT_EQ(f.measurements(), 20);
  EXPECT_EQ(f.restarts(), 0);
}

// A step in velocity: the error decays as a critically damped system, below 5 % after 4 / (1 -
// theta) frames, and without overshoot.
TEST(TargetMotion, SettlesAfterAStepInVelocity) {
  for (const double theta : {0.4, 0.6, 0.75}) {
    TargetMotionOptions o;
    o.theta = theta;
    TargetMotionFilter f(o);
    const Eigen::Vector3d v1(0.02, 0.0, 0.0);
    Eigen::Vector3d p(0.0, 0.0, 0.0);
    for (int k = 0; k < 10; ++k) f.update(k * kDt, Eigen::Vector3d::Zero());
    const int settle = static_cast<int>(std::ceil(4.0 / (1.0 - theta)));
    double peak = 0.0;
    for (int k = 10; k < 10 + settle + 5; ++k) {
      p += v1 * kDt;
      f.update(k * kDt, p);
      peak = std::max(peak, f.velocity().x());
      if (k - 10 >= settle) {
        EXPECT_LT(std::abs(f.velocity().x() - v1.x()), 0.05 * v1.x()) << theta << " " << k;
      }
    }
    EXPECT_LT(peak, 1.001 * v1.x()) << theta;
  }
}

// White noise: the steady-state standard deviations of position and velocity match the closed
// forms in the header within 5 %.
TEST(TargetMotion, NoiseMatchesTheVarianceRatios) {
  const double sigma = 3e-4, theta = 0.6;
  TargetMotionOptions o;
  o.theta = theta;
  TargetMotionFilter f(o);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, sigma);
  const Eigen::Vector3d v(0.04, 0.0, 0.0);
  double sum_p = 0.0, sum_v = 0.0;
  int n = 0;
  for (int k = 0; k < 40000; ++k) {
    const double t = k * kDt;
    f.update(t, v * t + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    if (k < 100) continue;
    sum_p += (f.position_at(t) - v * t).squaredNorm();
    sum_v += (f.velocity() - v).squaredNorm();
    n += 3;
  }
  const Eigen::Vector2d gh = TargetMotionFilter::gains(theta);
  const double g = gh(0), h = gh(1), denominator = g * (4.0 - 2.0 * g - h);
  const double sd_p = sigma * std::sqrt((2 * g * g + 2 * h - 3 * g * h) / denominator);
  const double sd_v = sigma / kDt * std::sqrt(2 * h * h / denominator);
  EXPECT_NEAR(std::sqrt(sum_p / n), sd_p, 0.05 * sd_p);
  EXPECT_NEAR(std::sqrt(sum_v / n), sd_v, 0.05 * sd_v);
  EXPECT_NEAR(sd_v / sigma, 0.53, 0.01);  // the header's figure at 3 Hz
  EXPECT_NEAR(sd_p / sigma, 0.71, 0.01);
}

TEST(TargetMotion, JumpsGapsAndBadInputRestartOrAreIgnored) {
  TargetMotionFilter f;
  f.update(0.0, Eigen::Vector3d::Zero());
  f.update(kDt, Eigen::Vector3d(0.01, 0, 0));
  ASSERT_TRUE(f.has_velocity());
  // A jump of 5 cm: another view, not a motion.
  f.update(2 * kDt, Eigen::Vector3d(0.07, 0, 0));
  EXPECT_FALSE(f.has_velocity());
  EXPECT_EQ(f.restarts(), 1);
  // A gap longer than max_gap.
  f.update(3 * kDt, Eigen::Vector3d(0.07, 0, 0));
  EXPECT_TRUE(f.has_velocity());
  f.update(3 * kDt + 5.0, Eigen::Vector3d(0.07, 0, 0));
  EXPECT_FALSE(f.has_velocity());
  EXPECT_EQ(f.restarts(), 2);
  EXPECT_FALSE(f.update(std::nan(""), Eigen::Vector3d::Zero()));
  EXPECT_FALSE(f.update(10.0, Eigen::Vector3d(NAN, 0, 0)));
  EXPECT_FALSE(f.update(1.0, Eigen::Vector3d::Zero()));  // not after the last
  TargetMotionOptions bad;
  bad.theta = 1.0;
  EXPECT_THROW(TargetMotionFilter{bad}, std::invalid_argument);
  // The speed is clamped.
  TargetMotionOptions slow;
  slow.max_speed = 0.01;
  TargetMotionFilter g(slow);
  g.update(0.0, Eigen::Vector3d::Zero());
  g.update(kDt, Eigen::Vector3d(0.02, 0, 0));
  EXPECT_NEAR(g.velocity().norm(), 0.01, 1e-12);
  // Below min_speed nothing is fed forward.
  TargetMotionFilter still;
  still.update(0.0, Eigen::Vector3d::Zero());
  still.update(kDt, Eigen::Vector3d(0.0005, 0, 0));  // 1.5 mm/s
  EXPECT_GT(still.velocity().norm(), 0.0);
  EXPECT_TRUE(still.feedforward().isZero(0.0));
  still.update(2 * kDt, Eigen::Vector3d(0.003, 0, 0));
  EXPECT_EQ(still.feedforward(), still.velocity());
}

// The sign convention: a camera 10 mm to the right of (camera +x) and 50 mm farther than the
// reference (the displacement (10, 0, -50) mm: camera z points at the object) puts the reference
// 10 mm to the camera's left and 50 mm nearer.
TEST(TargetMotion, ReferencePositionFromTheCameraAndItsDisplacement) {
  Eigen::Matrix3d R_WC;  // looking straight down: camera x = world x, camera z = -world z
  R_WC << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const Eigen::Vector3d p_WC(0.2, 0.1, 1.1);
  const Eigen::Vector3d p_WR = reference_position(R_WC, p_WC, Eigen::Vector3d(0.01, 0.0, -0.05));
  EXPECT_NEAR((p_WR - Eigen::Vector3d(0.19, 0.1, 1.05)).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace siftservo::servo
