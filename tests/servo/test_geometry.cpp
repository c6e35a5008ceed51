#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "siftservo/servo/geometry.hpp"
#include "siftservo/servo/task_space.hpp"

namespace siftservo::servo {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(Geometry, WrapAngleIntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(wrap_angle(kPi), kPi);
  EXPECT_DOUBLE_EQ(wrap_angle(-kPi), kPi);
  EXPECT_NEAR(wrap_angle(3.0 * kPi / 2.0), -kPi / 2.0, 1e-15);
  EXPECT_NEAR(wrap_angle(-5.0 * kPi / 2.0), -kPi / 2.0, 1e-15);
  EXPECT_NEAR(wrap_angle(0.1 + 20.0 * kPi), 0.1, 1e-12);
}

// wrap_angle's shortcuts give the remainder's result bit for bit: on random angles over +-8 pi,
// on the differences of wrapped angles, and at the edges of each shortcut.
TEST(Geometry, WrapAngleIsTheRemainderBitForBit) {
  const auto by_remainder = [](double angle) {
    double a = std::remainder(angle, 2.0 * kPi);
    if (a <= -kPi) a += 2.0 * kPi;
    return a;
  };
  std::vector<double> angles{0.0,
                             -0.0,
                             kPi,
                             -kPi,
                             2.0 * kPi,
                             -2.0 * kPi,
                             std::nextafter(kPi, 10.0),
                             std::nextafter(-kPi, -10.0),
                             std::nextafter(2.0 * kPi, 10.0),
                             std::nextafter(-2.0 * kPi, -10.0),
                             std::nextafter(2.0 * kPi, 0.0),
                             3.0 * kPi,
                             -3.0 * kPi,
                             1e300,
                             -1e300,
                             5e-324};
  std::mt19937_64 rng(5U);
  std::uniform_real_distribution<double> wide(-8.0 * kPi, 8.0 * kPi);
  std::uniform_real_distribution<double> wrapped(-kPi, kPi);
  for (int k = 0; k < 200000; ++k) {
    angles.push_back(wide(rng));
    angles.push_back(wrapped(rng) - wrapped(rng));
  }
  for (const double a : angles) {
    const double expected = by_remainder(a);
    ASSERT_EQ(std::signbit(wrap_angle(a)), std::signbit(expected)) << a;
    ASSERT_EQ(wrap_angle(a), expected) << a;
  }
  EXPECT_TRUE(std::isnan(wrap_angle(std::nan(""))));
  EXPECT_TRUE(std::isnan(wrap_angle(INFINITY)));
}

TEST(Geometry, CircularMeanAcrossTheSeam) {
  const std::vector<double> a{kPi - 0.1, -kPi + 0.1, kPi - 0.05, -kPi + 0.05};
  const CircularMean m = circular_mean(a);
  EXPECT_NEAR(std::abs(wrap_angle(m.mean - kPi)), 0.0, 1e-12);
  EXPECT_GT(m.resultant, 3.9);
  const std::vector<double> opposite{0.0, kPi};
  EXPECT_LT(circular_mean(opposite).resultant, 1e-12);
}

TEST(Geometry, Rotation2dTurnsUTowardsV) {
  const Eigen::Vector2d p = rotation2d(kPi / 2.0) * Eigen::Vector2d(1.0, 0.0);
  EXPECT_NEAR(p.x(), 0.0, 1e-15);
  EXPECT_NEAR(p.y(), 1.0, 1e-15);
}

TEST(Geometry, IntegrateTwistMatchesExponentialMap) {
  // A pure rotation about z and a pure translation compose as expected; small steps converge to
  // the same pose as one large step of the exponential map.
  Vector6d twist;
  twist << 0.01, -0.02, 0.03, 0.1, -0.2, 0.3;
  const Eigen::Isometry3d one = integrate_twist(Eigen::Isometry3d::Identity(), twist, 1.0);
  Eigen::Isometry3d many = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 1000; ++i) many = integrate_twist(many, twist, 1e-3);
  EXPECT_LT((one.matrix() - many.matrix()).norm(), 1e-9);
  Vector6d rz = Vector6d::Zero();
  rz(5) = kPi / 2.0;
  const Eigen::Isometry3d r = integrate_twist(Eigen::Isometry3d::Identity(), rz, 1.0);
  EXPECT_LT((r.linear() - rotation_z(kPi / 2.0)).norm(), 1e-12);
}

TEST(Geometry, IntrinsicsValidation) {
  Intrinsics k;
  EXPECT_NO_THROW(k.validate());
  k.fy = 310.0;
  EXPECT_THROW(k.validate(), std::invalid_argument);
  k = Intrinsics{};
  k.fx = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(k.validate(), std::invalid_argument);
  k = Intrinsics{};
  k.width = 0;
  EXPECT_THROW(k.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace siftservo::servo

namespace siftservo::servo {
namespace {

// The controllers' displacement convention from a task-space error: the camera's position in the
// reference frame in camera axes, and R_RC's rotation vector (independently: from the pose).
TEST(TaskSpace, CameraDisplacementFromATaskErrorMatchesThePose) {
  const Eigen::Isometry3d X_RC = pose_from_task(0.012, -0.007, 0.02, 0.1, -0.05, 0.3);
  const Eigen::Matrix<double, 6, 1> d = camera_displacement(task_error(X_RC));
  const Eigen::AngleAxisd aa(X_RC.linear());
  EXPECT_NEAR((d.head<3>() - X_RC.linear().transpose() * X_RC.translation()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((d.tail<3>() - aa.angle() * aa.axis()).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace siftservo::servo
