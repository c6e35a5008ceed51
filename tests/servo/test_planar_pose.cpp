// Planar pose from matched features: against synthetic projections of points on a known plane.
#include <gtest/gtest.h>

#include <limits>
#include <numbers>
#include <random>

#include "siftservo/servo/geometry.hpp"
#include "siftservo/servo/planar_pose.hpp"

namespace siftservo::servo {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kLambda = 300.0;

struct Projected {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> image;
};

// Points on `plane` seen from the reference camera at pixels spread over the image, and their
// images from a camera at X_CR.
Projected project(const FacePlane& plane, const Eigen::Isometry3d& X_CR, int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-140.0, 140.0);
  std::uniform_real_distribution<double> v(-100.0, 100.0);
  Projected p;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d P = plane.back_project(u(rng), v(rng), kLambda);
    const Eigen::Vector3d q = X_CR * P;
    p.points.push_back(P);
    p.image.emplace_back(kLambda * q.x() / q.z(), kLambda * q.y() / q.z());
  }
  return p;
}

Eigen::Isometry3d pose(double x, double y, double z, double a, double b, double g) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = rotation_z(g) * rotation_y(b) * rotation_x(a);
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

TEST(FacePlane, BackProjectionLiesOnThePlaneAndOnTheRay) {
  const FacePlane plane{Eigen::Vector3d(0.0, std::sin(0.3), std::cos(0.3)), 0.13};
  const Eigen::Vector3d P = plane.back_project(40.0, -25.0, kLambda);
  EXPECT_NEAR(plane.normal.dot(P), 0.13, 1e-12);
  EXPECT_NEAR(kLambda * P.x() / P.z(), 40.0, 1e-9);
  EXPECT_NEAR(kLambda * P.y() / P.z(), -25.0, 1e-9);
  EXPECT_NEAR(FacePlane::fronto_parallel(0.2).back_project(0.0, 0.0, kLambda).z(), 0.2, 1e-15);
}

TEST(RotationVector, RoundTripsThroughAngleAxis) {
  const Eigen::Vector3d w(0.3, -0.2, 0.9);
  const Eigen::Matrix3d R(Eigen::AngleAxisd(w.norm(), w.normalized()));
  EXPECT_LT((rotation_vector(R) - w).norm(), 1e-12);
  EXPECT_LT(rotation_vector(Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

TEST(PlanarPose, RecoversTheTruePoseFromNoiseFreeProjections) {
  // Fronto-parallel and tilted faces, small and large displacements (up to 45 deg and 180 deg of roll).
  const FacePlane planes[] = {FacePlane::fronto_parallel(0.13),
                              FacePlane{Eigen::Vector3d(0.0, std::sin(25 * kDeg), std::cos(25 * kDeg)), 0.13}};
  const Eigen::Isometry3d poses[] = {pose(0, 0, 0, 0, 0, 0),
                                     pose(0.001, -0.002, 0.0005, 0.5 * kDeg, -0.3 * kDeg, 1 * kDeg),
                                     pose(0.04, -0.03, 0.06, 20 * kDeg, -15 * kDeg, 60 * kDeg),
                                     pose(-0.02, 0.01, 0.1, -10 * kDeg, 30 * kDeg, 179 * kDeg)};
  for (const FacePlane& plane : planes) {
    for (const Eigen::Isometry3d& X : poses) {
      const Projected p = project(plane, X, 60, 3);
      const PlanarPose est = estimate_planar_pose(p.points, p.image, kLambda);
      ASSERT_TRUE(est.valid) << est.reason;
      EXPECT_LT((est.X_CR.translation() - X.translation()).norm(), 1e-7);
      EXPECT_LT(rotation_vector(est.X_CR.linear().transpose() * X.linear()).norm(), 1e-6);
      EXPECT_LT(est.rms_px, 1e-5);
      EXPECT_EQ(est.points, 60);
    }
  }
}

TEST(PlanarPose, NoiseOfATenthOfAPixelGivesAHundredthOfAMillimetreAtTheReference) {
  // What the staged controller's convergence decision relies on: the pose from ~200 features near
  // the reference is far better conditioned than the 0.25 mm / 0.1 deg tolerance.
  Projected p = project(FacePlane::fronto_parallel(0.13), Eigen::Isometry3d::Identity(), 200, 5);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 0.1);
  for (auto& q : p.image) q += Eigen::Vector2d(noise(rng), noise(rng));
  const PlanarPose est = estimate_planar_pose(p.points, p.image, kLambda);
  ASSERT_TRUE(est.valid);
  EXPECT_LT(est.X_CR.translation().norm(), 0.05e-3);
  EXPECT_LT(rotation_vector(est.X_CR.linear()).norm(), 0.05 * kDeg);
  EXPECT_NEAR(est.rms_px, 0.1 * std::sqrt(2.0), 0.03);
}

TEST(PlanarPose, DegenerateInputIsInvalidWithAReason) {
  const Projected p = project(FacePlane::fronto_parallel(0.13), pose(0.01, 0, 0, 0, 0, 0), 10, 1);
  const std::span<const Eigen::Vector3d> pts(p.points);
  const std::span<const Eigen::Vector2d> img(p.image);
  EXPECT_FALSE(estimate_planar_pose(pts.first(3), img.first(3), kLambda).valid);
  EXPECT_FALSE(estimate_planar_pose(pts, img.first(9), kLambda).valid);
  EXPECT_FALSE(estimate_planar_pose(pts, img, 0.0).valid);
  std::vector<Eigen::Vector2d> bad = p.image;
  bad[2].x() = std::numeric_limits<double>::quiet_NaN();
  const PlanarPose nan = estimate_planar_pose(p.points, bad, kLambda);
  EXPECT_FALSE(nan.valid);
  EXPECT_EQ(nan.reason, "non-finite point");
  // All points on one line: no plane pose; never a throw, never a NaN pose reported valid.
  std::vector<Eigen::Vector3d> line;
  std::vector<Eigen::Vector2d> line_img;
  for (int i = 0; i < 8; ++i) {
    line.push_back(FacePlane::fronto_parallel(0.13).back_project(10.0 * i, 0.0, kLambda));
    line_img.emplace_back(10.0 * i + 1.0, 0.0);
  }
  const PlanarPose collinear = estimate_planar_pose(line, line_img, kLambda);
  if (collinear.valid) {
    EXPECT_TRUE(collinear.X_CR.matrix().allFinite());
  }
}

// Points off one plane (a curved object's triangulated features): the pose is recovered too.
TEST(PlanarPose, PointsOffOnePlaneGiveThePose) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-120.0, 120.0), v(-90.0, 90.0), z(0.10, 0.16);
  const Eigen::Isometry3d X_CR = pose(0.01, -0.015, 0.02, 0.1, -0.05, 0.4);
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> image;
  for (int i = 0; i < 40; ++i) {
    const double depth = z(rng);
    const Eigen::Vector3d P = depth * Eigen::Vector3d(u(rng) / kLambda, v(rng) / kLambda, 1.0);
    const Eigen::Vector3d q = X_CR * P;
    points.push_back(P);
    image.emplace_back(kLambda * q.x() / q.z(), kLambda * q.y() / q.z());
  }
  const PlanarPose p = estimate_planar_pose(points, image, kLambda);
  ASSERT_TRUE(p.valid) << p.reason;
  EXPECT_LT((p.X_CR.translation() - X_CR.translation()).norm(), 1e-6);
  EXPECT_LT(rotation_vector(p.X_CR.linear() * X_CR.linear().transpose()).norm(), 1e-6);
  EXPECT_LT(p.rms_px, 1e-6);
}

// The refinement reaches the least-squares pose: with pixel noise no small rotation or
// translation of the returned pose lowers the sum of squared reprojection errors (a
// first-order optimality check by finite steps), and it is at least as good as IPPE alone.
TEST(PlanarPose, TheRefinedPoseIsALocalMinimumOfTheReprojectionError) {
  const FacePlane plane{Eigen::Vector3d(0.0, std::sin(0.2), std::cos(0.2)), 0.13};
  for (const std::uint64_t seed : {1U, 2U, 3U}) {
    const Eigen::Isometry3d X_CR = pose(0.01, -0.02, 0.03, 8.0 * kDeg, -5.0 * kDeg, 30.0 * kDeg);
    Projected p = project(plane, X_CR, 300, seed);
    std::mt19937_64 rng(seed + 10U);
    std::normal_distribution<double> noise(0.0, 1.0);
    for (auto& q : p.image) q += Eigen::Vector2d(noise(rng), noise(rng));
    const PlanarPose est = estimate_planar_pose(p.points, p.image, kLambda, std::nullopt);
    ASSERT_TRUE(est.valid) << est.reason;
    const auto cost = [&](const Eigen::Isometry3d& X) {
      double c = 0.0;
      for (std::size_t i = 0; i < p.points.size(); ++i) {
        const Eigen::Vector3d q = X * p.points[i];
        c += (kLambda * q.head<2>() / q.z() - p.image[i]).squaredNorm();
      }
      return c;
    };
    const double c0 = cost(est.X_CR);
    EXPECT_NEAR(std::sqrt(c0 / 300.0), est.rms_px, 1e-9);
    EXPECT_GT(est.rms_px, 1.0);  // the noise is there (the minimum is not the true pose)
    EXPECT_LT(est.rms_px, 1.6);
    for (int k = 0; k < 6; ++k) {
      for (const double sign : {-1.0, 1.0}) {
        Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
        const double eps = sign * 1e-5;
        if (k < 3)
          step.linear() = Eigen::AngleAxisd(eps, Eigen::Vector3d::Unit(k)).toRotationMatrix();
        else
          step.translation()(k - 3) = 0.1 * eps;
        // A step of 1e-5 rad (1e-6 m) from the minimum raises the cost by second order only.
        EXPECT_GT(cost(step * est.X_CR), c0 - 1e-7 * c0) << seed << " axis " << k << " sign " << sign;
      }
    }
  }
}

}  // namespace
}  // namespace siftservo::servo
