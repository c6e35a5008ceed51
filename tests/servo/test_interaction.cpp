// Every analytic interaction-matrix row against central finite differences of its feature function,
// at random camera poses near and away from the reference, for a fronto-parallel and a tilted plane.
// Tolerance: |L_analytic - L_fd| <= 2e-5 * (1 + max |L_fd| of the row), h = 1e-6 m / rad.
#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "siftservo/servo/geometry.hpp"
#include "siftservo/servo/moments.hpp"
#include "siftservo/synth/planar_scene.hpp"
#include "siftservo/synth/synthetic_servo.hpp"
#include "test_support.hpp"

namespace siftservo::servo {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Case {
  double tilt_deg;
  bool near;
};

class InteractionFiniteDifference : public ::testing::TestWithParam<Case> {};

// Feature errors at pose X, using the reference-side subset fixed by `ids`.
std::array<double, kFeatureCount> errors_at(const synth::PlanarScene& scene, const synth::Observation& ref,
                                            const Eigen::Isometry3d& X, std::size_t expected_n) {
  const synth::Observation cur = scene.observe(X);
  const auto matches = test::match_by_id(ref, cur);
  const Moments m = compute_moments(ref.keypoints, cur.keypoints, matches, scene.options().z_ref);
  EXPECT_EQ(static_cast<std::size_t>(m.n), expected_n);
  return m.error;
}

TEST_P(InteractionFiniteDifference, RowsMatchFiniteDifferences) {
  const Case c = GetParam();
  synth::PlanarSceneOptions so;
  so.tilt = c.tilt_deg * kDeg;
  so.n_points = 40;
  so.border_px = -1e9;  // an unbounded sensor: the subset does not change under the perturbation
  const synth::PlanarScene scene(so);
  const synth::Observation ref = scene.observe(Eigen::Isometry3d::Identity());
  const double lambda = so.intrinsics.lambda();
  std::mt19937 rng(c.near ? 101U : 202U);
  const double t_range = c.near ? 0.005 : 0.04;
  const double r_range = c.near ? 3.0 * kDeg : 20.0 * kDeg;
  std::uniform_real_distribution<double> t(-t_range, t_range);
  std::uniform_real_distribution<double> r(-r_range, r_range);
  std::uniform_real_distribution<double> g(c.near ? -3.0 * kDeg : -80.0 * kDeg, c.near ? 3.0 * kDeg : 80.0 * kDeg);
  constexpr int kPoses = 12;
  constexpr double h = 1e-6;
  for (int pose = 0; pose < kPoses; ++pose) {
    const Eigen::Isometry3d X = synth::pose_from_task(t(rng), t(rng), t(rng), r(rng), r(rng), g(rng));
    const synth::Observation cur = scene.observe(X);
    const auto matches = test::match_by_id(ref, cur);
    const Moments m = compute_moments(ref.keypoints, cur.keypoints, matches, so.z_ref);
    ASSERT_GE(m.n, 20);
    // True per-feature depths and inverse-depth gradients, in the subset's order.
    DepthModel depth;
    for (const Match& mt : matches) {
      depth.depth.push_back(cur.depth[static_cast<std::size_t>(mt.current)]);
      depth.inverse_depth_gradient.push_back(cur.inverse_depth_gradient[static_cast<std::size_t>(mt.current)]);
    }
    const auto rows = interaction_rows(m, depth, lambda);
    std::array<RowVector6d, kFeatureCount> numeric;
    for (int k = 0; k < 6; ++k) {
      Vector6d dv = Vector6d::Zero();
      dv(k) = h;
      const auto plus = errors_at(scene, ref, integrate_twist(X, dv, 1.0), static_cast<std::size_t>(m.n));
      const auto minus = errors_at(scene, ref, integrate_twist(X, -dv, 1.0), static_cast<std::size_t>(m.n));
      for (int f = 0; f < kFeatureCount; ++f)
        numeric[static_cast<std::size_t>(f)](k) =
            (plus[static_cast<std::size_t>(f)] - minus[static_cast<std::size_t>(f)]) / (2.0 * h);
    }
    for (int f = 0; f < kFeatureCount; ++f) {
      const auto fi = static_cast<std::size_t>(f);
      ASSERT_TRUE(m.valid[fi]) << feature_name(static_cast<Feature>(f));
      const double scale = 1.0 + numeric[fi].cwiseAbs().maxCoeff();
      EXPECT_LE((rows[fi] - numeric[fi]).cwiseAbs().maxCoeff(), 2e-5 * scale)
          << feature_name(static_cast<Feature>(f)) << " pose " << pose << "\nanalytic " << rows[fi] << "\nnumeric  "
          << numeric[fi];
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Poses, InteractionFiniteDifference,
                         ::testing::Values(Case{0.0, true}, Case{0.0, false}, Case{30.0, true}, Case{30.0, false}),
                         [](const auto& info) {
                           return std::string(info.param.near ? "Near" : "Away") + "Tilt" +
                                  std::to_string(static_cast<int>(info.param.tilt_deg));
                         });

TEST(Interaction, PointJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> p(-0.05, 0.05);
  constexpr double lambda = 300.0;
  constexpr double h = 1e-7;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d P_R(p(rng), p(rng), 0.13 + p(rng));
    const Eigen::Isometry3d X = synth::pose_from_task(p(rng), p(rng), p(rng), 0.3 * p(rng), 0.3 * p(rng), p(rng));
    auto project = [&](const Eigen::Isometry3d& pose) {
      const Eigen::Vector3d P = pose.inverse() * P_R;
      return Eigen::Vector2d(lambda * P.x() / P.z(), lambda * P.y() / P.z());
    };
    const Eigen::Vector3d P = X.inverse() * P_R;
    const Eigen::Vector2d uv = project(X);
    const auto L = point_interaction(uv.x(), uv.y(), P.z(), lambda);
    for (int k = 0; k < 6; ++k) {
      Vector6d dv = Vector6d::Zero();
      dv(k) = h;
      const Eigen::Vector2d fd =
          (project(integrate_twist(X, dv, 1.0)) - project(integrate_twist(X, -dv, 1.0))) / (2 * h);
      EXPECT_NEAR(L(0, k), fd.x(), 1e-4 * (1.0 + std::abs(fd.x())));
      EXPECT_NEAR(L(1, k), fd.y(), 1e-4 * (1.0 + std::abs(fd.y())));
    }
  }
}

TEST(Interaction, DecouplingAtTheReferencePose) {
  // Eq 14's structure at the reference pose of a fronto-parallel plane: f_gamma sees omega_z and no
  // translation (the perspective terms in omega_x, omega_y that eq 14 neglects are small), the mean scale does not see
  // T_x, T_y, omega_z, and the weighted centroid has no T_z term (eq 16).
  const synth::PlanarScene scene({});
  const synth::Observation ref = scene.observe(Eigen::Isometry3d::Identity());
  const Moments m = compute_moments_aligned(ref.keypoints, ref.keypoints, 0.13);
  const auto rows = interaction_rows(m, DepthModel::uniform(ref.keypoints.size(), 0.13), 300.0);
  const RowVector6d gamma = rows[static_cast<int>(Feature::kGamma)];
  EXPECT_NEAR(gamma(5), -1.0, 1e-12);
  EXPECT_NEAR(gamma.head<3>().cwiseAbs().maxCoeff(), 0.0, 1e-12);
  EXPECT_LT(gamma.segment<2>(3).cwiseAbs().maxCoeff(), 0.05);
  const RowVector6d zs = rows[static_cast<int>(Feature::kZSigma)];
  EXPECT_GT(zs(2), 0.0);
  EXPECT_EQ(zs(0), 0.0);
  EXPECT_EQ(zs(1), 0.0);
  EXPECT_EQ(zs(5), 0.0);
  EXPECT_NEAR(rows[static_cast<int>(Feature::kXWeighted)](2), 0.0, 1e-9);
  EXPECT_NEAR(rows[static_cast<int>(Feature::kYWeighted)](2), 0.0, 1e-9);
  EXPECT_GT(std::abs(rows[static_cast<int>(Feature::kX)](2)), 1e-3);  // the plain centroid does couple
  EXPECT_NEAR(rows[static_cast<int>(Feature::kX)](0), -300.0 / 0.13, 1e-9);
  // The derotated centroid does not move with omega_z.
  EXPECT_NEAR(rows[static_cast<int>(Feature::kX)](5), 0.0, 1e-9);
}

}  // namespace
}  // namespace siftservo::servo

namespace siftservo::servo {
namespace {

TEST(Interaction, PrintedApproximationAgreesWhereItIsExact) {
  // At the reference pose of a fronto-parallel plane (uniform depth, no rotation to undo) the printed
  // section IV rows coincide with the exact ones for the centroid and for T_z of the pair features
  // (a pure approach scales every pair length uniformly); their omega_x, omega_y entries of f_alpha
  // are the isotropic approximation and differ, but keep the sign.
  const synth::PlanarScene scene({});
  const synth::Observation ref = scene.observe(Eigen::Isometry3d::Identity());
  const Moments m = compute_moments_aligned(ref.keypoints, ref.keypoints, 0.13);
  const auto exact = interaction_rows(m, DepthModel::uniform(ref.keypoints.size(), 0.13), 300.0);
  const auto paper = paper_interaction_rows(m, 0.13, 300.0);
  for (Feature f : {Feature::kX, Feature::kY, Feature::kZSigma, Feature::kGamma})
    EXPECT_LT((exact[static_cast<int>(f)].head<3>() - paper[static_cast<int>(f)].head<3>()).cwiseAbs().maxCoeff(), 1e-9)
        << feature_name(f);
  for (Feature f : {Feature::kZDistance, Feature::kAlpha, Feature::kBeta})
    EXPECT_NEAR(exact[static_cast<int>(f)](2), paper[static_cast<int>(f)](2),
                1e-9 * (1.0 + std::abs(exact[static_cast<int>(f)](2))))
        << feature_name(f);
  const double a_exact = exact[static_cast<int>(Feature::kAlpha)](3);
  const double a_paper = paper[static_cast<int>(Feature::kAlpha)](3);
  EXPECT_GT(a_exact * a_paper, 0.0);
  EXPECT_GT(std::abs(a_exact - a_paper), 0.05 * std::abs(a_exact));
}

}  // namespace
}  // namespace siftservo::servo
