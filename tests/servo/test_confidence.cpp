// Confidence of a residual estimate: the predicted standard deviations against a Monte Carlo run
// of an independent estimator (the planar pose from noisy synthetic projections), the homography
// residual against the noise put in, and the low-confidence cases (a small cluster, few features).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "siftservo/servo/confidence.hpp"
#include "siftservo/servo/controller.hpp"
#include "siftservo/servo/planar_pose.hpp"

namespace siftservo::servo {
namespace {

constexpr double kLambda = 300.0;
constexpr double kZ = 0.13;

std::vector<Keypoint> spread(int n, double half_u, double half_v, double cu, double cv, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-half_u, half_u);
  std::uniform_real_distribution<double> v(-half_v, half_v);
  std::vector<Keypoint> k(static_cast<std::size_t>(n));
  for (Keypoint& p : k) {
    p.u = cu + u(rng);
    p.v = cv + v(rng);
    p.sigma = 2.0;
  }
  return k;
}

TEST(Confidence, HullAreaOfASquareWithInteriorPoints) {
  std::vector<Keypoint> k(5);
  k[0].u = 0;
  k[0].v = 0;
  k[1].u = 10;
  k[1].v = 0;
  k[2].u = 10;
  k[2].v = 10;
  k[3].u = 0;
  k[3].v = 10;
  k[4].u = 5;
  k[4].v = 5;
  EXPECT_DOUBLE_EQ(hull_area(k), 100.0);
  EXPECT_EQ(hull_area(std::span<const Keypoint>(k.data(), 2)), 0.0);
}

// The predicted sigma is what least squares achieves: compare with the spread of the planar pose
// estimated from many noisy images of the same features at the reference pose.
TEST(Confidence, SigmaAgreesWithMonteCarloOfThePlanarPose) {
  const FacePlane plane{Eigen::Vector3d(0.0, std::sin(0.2), std::cos(0.2)), kZ};
  const std::vector<Keypoint> ref = spread(60, 90.0, 70.0, 10.0, -5.0, 3);
  ConfidenceOptions options;
  options.pixel_sigma = 0.2;
  const Confidence c = assess_confidence(ref, {}, plane, kLambda, hull_area(ref), options);
  std::vector<Eigen::Vector3d> points;
  for (const Keypoint& k : ref) points.push_back(plane.back_project(k.u, k.v, kLambda));
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, options.pixel_sigma);
  const int trials = 400;
  Vector6d sum = Vector6d::Zero();
  Vector6d sum_sq = Vector6d::Zero();
  for (int t = 0; t < trials; ++t) {
    std::vector<Eigen::Vector2d> image;
    for (const Keypoint& k : ref) image.emplace_back(k.u + noise(rng), k.v + noise(rng));
    const PlanarPose pose = estimate_planar_pose(points, image, kLambda, Eigen::Isometry3d::Identity());
    ASSERT_TRUE(pose.valid);
    Vector6d d;
    d.head<3>() = -pose.X_CR.translation();
    d.tail<3>() = rotation_vector(pose.X_CR.inverse().linear());
    sum += d;
    sum_sq += d.cwiseProduct(d);
  }
  for (int a = 0; a < 6; ++a) {
    const double mean = sum(a) / trials;
    const double sd = std::sqrt(sum_sq(a) / trials - mean * mean);
    EXPECT_NEAR(c.sigma(a), sd, 0.15 * sd) << "axis " << a;
  }
  EXPECT_TRUE(c.high);
  EXPECT_NEAR(c.coverage, 1.0, 1e-12);
}

// A small cluster cannot tell x translation from the beta tilt: low confidence, with the reason.
TEST(Confidence, SmallClusterIsLowConfidence) {
  const FacePlane plane = FacePlane::fronto_parallel(kZ);
  const std::vector<Keypoint> all = spread(200, 100.0, 80.0, 0.0, 0.0, 5);
  const std::vector<Keypoint> cluster = spread(8, 8.0, 4.0, 20.0, 10.0, 6);
  const Confidence c = assess_confidence(cluster, {}, plane, kLambda, hull_area(all));
  std::printf("cluster of 8: sigma x %.2f mm, beta %.2f deg, coverage %.3f: %s\n", 1e3 * c.sigma(0),
              c.sigma(4) * 180.0 / std::numbers::pi, c.coverage, c.reason.c_str());
  EXPECT_FALSE(c.high);
  EXPECT_GT(c.sigma_translation, 2e-3);
  EXPECT_LT(c.coverage, 0.01);
  EXPECT_NE(c.reason.find("features cover 0 % of the reference face (8 features;"), std::string::npos);
  // The whole face at 0.1 px: high.
  const Confidence whole = assess_confidence(all, {}, plane, kLambda, hull_area(all));
  EXPECT_TRUE(whole.high) << whole.reason;
  EXPECT_TRUE(whole.reason.empty());
  // Too few features, however spread.
  EXPECT_FALSE(assess_confidence(std::span<const Keypoint>(all.data(), 4), {}, plane, kLambda, hull_area(all)).high);
  EXPECT_FALSE(assess_confidence({}, {}, plane, kLambda, 0.0).high);
}

// The measured noise: the residual of the homography fit recovers the noise put on points
// mapped by a homography, and it raises sigma above the floor.
TEST(Confidence, HomographyResidualMeasuresTheNoise) {
  const std::vector<Keypoint> ref = spread(300, 120.0, 90.0, 0.0, 0.0, 8);
  Eigen::Matrix3d H;
  H << 1.02, 0.05, 3.0, -0.04, 0.97, -2.0, 1e-4, -2e-4, 1.0;
  std::mt19937_64 rng(9);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::vector<Keypoint> cur = ref;
  std::vector<Keypoint> exact = ref;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    const Eigen::Vector3d p = H * Eigen::Vector3d(ref[i].u, ref[i].v, 1.0);
    exact[i].u = p.x() / p.z();
    exact[i].v = p.y() / p.z();
    cur[i].u = exact[i].u + noise(rng);
    cur[i].v = exact[i].v + noise(rng);
  }
  EXPECT_LT(homography_residual(ref, exact), 1e-8);
  // Two coordinates per point: the rms distance is sqrt(2) sigma.
  EXPECT_NEAR(homography_residual(ref, cur), 0.3 * std::sqrt(2.0), 0.05);
  EXPECT_TRUE(std::isnan(homography_residual(std::span<const Keypoint>(ref.data(), 4), cur)));
  const Confidence c = assess_confidence(ref, cur, FacePlane::fronto_parallel(kZ), kLambda, hull_area(ref));
  EXPECT_NEAR(c.pixel_sigma, 0.3 * std::sqrt(2.0), 0.05);
  const Confidence floor = assess_confidence(ref, exact, FacePlane::fronto_parallel(kZ), kLambda, hull_area(ref));
  EXPECT_DOUBLE_EQ(floor.pixel_sigma, ConfidenceOptions{}.pixel_sigma);
  EXPECT_NEAR(c.sigma(0) / floor.sigma(0), c.pixel_sigma / floor.pixel_sigma, 1e-9);
}

// Few features in a cluster: no controller reports a residual of metres; it holds with a reason.
TEST(Confidence, ControllersHoldOnAnEstimateThatIsNoEstimate) {
  const std::vector<Keypoint> ref = spread(4, 3.0, 2.0, 0.0, 0.0, 12);
  std::vector<Keypoint> cur = ref;
  for (std::size_t i = 0; i < cur.size(); ++i) {
    cur[i].u += 0.7 * static_cast<double>(i % 2) - 0.3;
    cur[i].v -= 0.4 * static_cast<double>(i % 3);
  }
  std::vector<Match> matches;
  for (int i = 0; i < 4; ++i) matches.push_back({i, i, 0.0F});
  for (const ControllerKind kind : {ControllerKind::kJacobian, ControllerKind::kDecoupled, ControllerKind::kPoint}) {
    ControllerOptions options;
    options.kind = kind;
    Controller controller(options, ref, kZ, kLambda);
    const ControlOutput out = controller.step(verified(matches), cur);
    const Diagnostics& d = out.diagnostics;
    EXPECT_FALSE(d.confidence.high);
    const bool holds = d.holds();
    if (holds) {
      EXPECT_TRUE(out.twist.value.isZero());
    } else {
      EXPECT_LE(d.axis_error.head<3>().cwiseAbs().maxCoeff(), 2.0 * kZ) << controller_name(kind);
    }
    std::printf("%s: %s\n", controller_name(kind), d.status_text().c_str());
  }
}

}  // namespace
}  // namespace siftservo::servo
