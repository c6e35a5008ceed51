// The visual moments of section III against independent computations on synthetic projections.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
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

Moments moments_at(const synth::PlanarScene& scene, const Eigen::Isometry3d& X_RC) {
  const synth::Observation ref = scene.observe(Eigen::Isometry3d::Identity());
  const synth::Observation cur = scene.observe(X_RC);
  const auto matches = test::match_by_id(ref, cur);
  return compute_moments(ref.keypoints, cur.keypoints, matches, scene.options().z_ref);
}

std::vector<Keypoint> random_keypoints(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(-100.0, 100.0);
  std::uniform_real_distribution<double> ang(-std::numbers::pi, std::numbers::pi);
  std::uniform_real_distribution<double> scale(2.0, 9.0);
  std::vector<Keypoint> k(static_cast<std::size_t>(n));
  for (auto& p : k) {
    p.u = pos(rng);
    p.v = 0.75 * pos(rng);
    p.phi = ang(rng);
    p.sigma = scale(rng);
  }
  return k;
}

TEST(Moments, ImageRotationIsRecoveredAndDerotated) {
  // Current = reference rotated by theta about the principal point (points and orientations).
  const auto ref = random_keypoints(40, 3);
  for (double theta : {-170.0 * kDeg, -60.0 * kDeg, 5.0 * kDeg, 100.0 * kDeg, 179.0 * kDeg}) {
    std::vector<Keypoint> cur = ref;
    const Eigen::Matrix2d R = rotation2d(theta);
    for (auto& k : cur) {
      const Eigen::Vector2d p = R * Eigen::Vector2d(k.u, k.v);
      k.u = p.x();
      k.v = p.y();
      k.phi = wrap_angle(k.phi + theta);
    }
    const Moments m = compute_moments_aligned(ref, cur, 0.13);
    EXPECT_NEAR(m.delta_gamma, wrap_angle(-theta), 1e-12);
    // eq 4 as printed (difference of the two circular means) agrees for a rigid rotation.
    EXPECT_NEAR(wrap_angle(m.reference.f_gamma - m.current.f_gamma), wrap_angle(-theta), 1e-9);
    EXPECT_NEAR(m.error[static_cast<int>(Feature::kGamma)], wrap_angle(theta), 1e-12);
    for (std::size_t i = 0; i < ref.size(); ++i) {
      EXPECT_NEAR(m.derotated[i].x(), ref[i].u, 1e-9);
      EXPECT_NEAR(m.derotated[i].y(), ref[i].v, 1e-9);
    }
    for (Feature f : {Feature::kX, Feature::kY, Feature::kXWeighted, Feature::kYWeighted, Feature::kZSigma,
                      Feature::kZDistance, Feature::kAlpha, Feature::kBeta})
      EXPECT_NEAR(m.error[static_cast<int>(f)], 0.0, 1e-8) << feature_name(f);
  }
}

TEST(Moments, CameraRollRotatesOrientationsTheOtherWay) {
  // Rolling the camera by +g about its optical axis turns the image content by -g, so
  // Delta f_gamma = f^ - f = +g and e_gamma = -g (pinned sign convention).
  synth::PlanarScene scene({});
  for (double g : {-60.0 * kDeg, 10.0 * kDeg, 45.0 * kDeg}) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = rotation_z(g);
    const Moments m = moments_at(scene, X);
    ASSERT_GT(m.n, 10);
    EXPECT_NEAR(m.delta_gamma, g, 1e-12);
    EXPECT_NEAR(m.error[static_cast<int>(Feature::kX)], 0.0, 1e-9);
    EXPECT_NEAR(m.error[static_cast<int>(Feature::kY)], 0.0, 1e-9);
  }
}

TEST(Moments, ScaleAndDistanceFollowDepth) {
  // Fronto-parallel plane seen from farther away: sigma and pair distances scale with z^/z (eq 7, 8)
  // and eq 9 recovers the depth exactly.
  synth::PlanarScene scene({});
  for (double z : {0.10, 0.18, 0.26}) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation().z() = 0.13 - z;
    const Moments m = moments_at(scene, X);
    ASSERT_GT(m.n, 10);
    EXPECT_NEAR(m.depth_estimate, z, 1e-12);
    EXPECT_NEAR(m.current.f_z_sigma / m.reference.f_z_sigma, 0.13 / z, 1e-12);
    EXPECT_NEAR(m.current.f_z_d / m.reference.f_z_d, 0.13 / z, 1e-12);
    // Pure scaling about the principal point leaves f_alpha proportional too.
    EXPECT_NEAR(m.current.f_alpha, m.reference.f_alpha * 0.13 / z, 1e-8 * std::abs(m.reference.f_alpha) + 1e-9);
  }
}

TEST(Moments, PairFeaturesMatchHandComputation) {
  // A square of side 2 centred at the principal point (Fig. 6 of the paper).
  std::vector<Keypoint> sq(4);
  const double pts[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  for (int i = 0; i < 4; ++i) {
    sq[static_cast<std::size_t>(i)].u = pts[i][0];
    sq[static_cast<std::size_t>(i)].v = pts[i][1];
    sq[static_cast<std::size_t>(i)].sigma = 2.0;
  }
  const Moments m = compute_moments_aligned(sq, sq, 0.13);
  EXPECT_NEAR(m.current.f_z_d, (4.0 * 2.0 + 2.0 * 2.0 * std::sqrt(2.0)) / 6.0, 1e-12);
  EXPECT_NEAR(m.current.f_alpha, 0.0, 1e-12);
  // Tilt-like distortion: top edge (v = -1) stretched to length 3, bottom kept at 2.
  std::vector<Keypoint> cur = sq;
  cur[0].u = -1.5;
  cur[1].u = 1.5;
  const Moments t = compute_moments_aligned(sq, cur, 0.13);
  // Independent evaluation of eq 10: sum over unordered pairs of -(v^_i + v^_j)(l_ij - f_zd) / 6.
  double fzd = 0.0;
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j)
      fzd += std::hypot(cur[static_cast<std::size_t>(j)].u - cur[static_cast<std::size_t>(i)].u,
                        cur[static_cast<std::size_t>(j)].v - cur[static_cast<std::size_t>(i)].v) /
             6.0;
  double fa = 0.0;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      if (i == j) continue;
      const auto& a = cur[static_cast<std::size_t>(i)];
      const auto& b = cur[static_cast<std::size_t>(j)];
      fa += 0.5 * -(sq[static_cast<std::size_t>(i)].v + sq[static_cast<std::size_t>(j)].v) *
            (std::hypot(a.u - b.u, a.v - b.v) - fzd) / 6.0;
    }
  EXPECT_NEAR(t.current.f_z_d, fzd, 1e-12);
  EXPECT_NEAR(t.current.f_alpha, fa, 1e-12);
  EXPECT_GT(t.current.f_alpha, 0.0);  // the upper line (v < 0) got longer: positive f_alpha
}

TEST(Moments, WeightedCentroidIsTheMinimalChangeSatisfyingEq16) {
  const auto ref = random_keypoints(30, 7);
  std::vector<Keypoint> cur = ref;
  for (auto& k : cur) {
    k.u = 0.9 * k.u + 25.0;  // shifted and scaled: the centroid is off the principal point
    k.v = 0.9 * k.v - 12.0;
  }
  const Moments m = compute_moments_aligned(ref, cur, 0.13);
  const std::size_t n = cur.size();
  ASSERT_EQ(m.weights_x.size(), n);
  // Independent solution: project the uniform weights onto the plane u^T w = 0.
  Eigen::VectorXd u(static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) u(static_cast<Eigen::Index>(i)) = m.derotated[i].x();
  const Eigen::VectorXd uniform = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(n), 1.0 / static_cast<double>(n));
  Eigen::VectorXd w = uniform - u * (u.dot(uniform) / u.squaredNorm());
  w /= w.sum();
  double constraint = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_NEAR(m.weights_x[i], w(static_cast<Eigen::Index>(i)), 1e-12);
    constraint += m.weights_x[i] * m.derotated[i].x();
  }
  EXPECT_NEAR(constraint, 0.0, 1e-9);  // eq 16: sum w_i u_i = 0, the weighted centroid is at the origin
}

TEST(Moments, DegenerateSubsetsAreReportedNotFatal) {
  const auto ref = random_keypoints(5, 11);
  // No features.
  Moments m = compute_moments_aligned({}, {}, 0.13);
  EXPECT_EQ(m.n, 0);
  for (int f = 0; f < kFeatureCount; ++f) EXPECT_FALSE(m.valid[static_cast<std::size_t>(f)]);
  // One feature: centroid, scale and orientation only.
  m = compute_moments_aligned(std::span(ref).first(1), std::span(ref).first(1), 0.13);
  EXPECT_TRUE(m.valid[static_cast<int>(Feature::kX)]);
  EXPECT_TRUE(m.valid[static_cast<int>(Feature::kZSigma)]);
  EXPECT_TRUE(m.valid[static_cast<int>(Feature::kGamma)]);
  EXPECT_FALSE(m.valid[static_cast<int>(Feature::kZDistance)]);
  EXPECT_FALSE(m.valid[static_cast<int>(Feature::kAlpha)]);
  EXPECT_FALSE(m.valid[static_cast<int>(Feature::kXWeighted)]);
  EXPECT_FALSE(m.reason[static_cast<int>(Feature::kAlpha)].empty());
  // Two features: f_z_d but no alpha/beta.
  m = compute_moments_aligned(std::span(ref).first(2), std::span(ref).first(2), 0.13);
  EXPECT_TRUE(m.valid[static_cast<int>(Feature::kZDistance)]);
  EXPECT_FALSE(m.valid[static_cast<int>(Feature::kBeta)]);
  // Collinear points.
  std::vector<Keypoint> line(6);
  for (std::size_t i = 0; i < line.size(); ++i) {
    line[i].u = 10.0 * static_cast<double>(i);
    line[i].v = 5.0 * static_cast<double>(i);
    line[i].sigma = 3.0;
  }
  m = compute_moments_aligned(line, line, 0.13);
  EXPECT_FALSE(m.valid[static_cast<int>(Feature::kAlpha)]);
  EXPECT_NE(m.reason[static_cast<int>(Feature::kAlpha)].find("collinear"), std::string::npos);
  // NaN, infinity and a zero scale are dropped and counted.
  std::vector<Keypoint> bad = ref;
  bad[0].u = std::numeric_limits<double>::quiet_NaN();
  bad[1].sigma = 0.0;
  bad[2].phi = std::numeric_limits<double>::infinity();
  m = compute_moments_aligned(ref, bad, 0.13);
  EXPECT_EQ(m.n, 2);
  EXPECT_EQ(m.invalid, 3);
  for (int f = 0; f < kFeatureCount; ++f) EXPECT_TRUE(std::isfinite(m.error[static_cast<std::size_t>(f)]));
  // Out-of-range match indices are dropped too.
  const std::vector<Match> matches{{0, 0, 0.F}, {9, 1, 0.F}, {1, -1, 0.F}};
  m = compute_moments(ref, ref, matches, 0.13);
  EXPECT_EQ(m.n, 1);
  EXPECT_EQ(m.invalid, 2);
}

// The pair features as eq 7, 10 and 11 print them: one term per pair, summed directly.
struct DirectPairs {
  double f_z_d = 0.0;
  double f_alpha = 0.0;
  double f_beta = 0.0;
};
DirectPairs direct_pairs(const std::vector<Eigen::Vector2d>& p, const std::vector<Keypoint>& weights) {
  DirectPairs d;
  const std::size_t n = p.size();
  const double pairs = 0.5 * static_cast<double>(n) * static_cast<double>(n - 1);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) d.f_z_d += (p[j] - p[i]).norm() / pairs;
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const double l = (p[j] - p[i]).norm() - d.f_z_d;
      d.f_alpha += -(weights[i].v + weights[j].v) * l / pairs;
      d.f_beta += -(weights[i].u + weights[j].u) * l / pairs;
    }
  return d;
}

TEST(Moments, PairFeaturesAgreeWithTheDirectSumOverThePairs) {
  for (const int n : {3, 4, 17, 250}) {
    const std::vector<Keypoint> ref = random_keypoints(n, 11U + static_cast<unsigned>(n));
    std::vector<Keypoint> cur = random_keypoints(n, 90U + static_cast<unsigned>(n));
    const Moments m = compute_moments_aligned(ref, cur, 0.13);
    std::vector<Eigen::Vector2d> rp;
    for (const auto& k : ref) rp.emplace_back(k.u, k.v);
    const DirectPairs r = direct_pairs(rp, ref);
    const DirectPairs c = direct_pairs(m.derotated, ref);
    const double tol = 1e-9;
    EXPECT_NEAR(m.reference.f_z_d, r.f_z_d, tol * std::abs(r.f_z_d)) << n;
    EXPECT_NEAR(m.reference.f_alpha, r.f_alpha, tol * 1e4) << n;
    EXPECT_NEAR(m.reference.f_beta, r.f_beta, tol * 1e4) << n;
    EXPECT_NEAR(m.current.f_z_d, c.f_z_d, tol * std::abs(c.f_z_d)) << n;
    EXPECT_NEAR(m.current.f_alpha, c.f_alpha, tol * 1e4) << n;
    EXPECT_NEAR(m.current.f_beta, c.f_beta, tol * 1e4) << n;
  }
}

// The pass over the pairs in plain scalar code, in the order servo_core fixes for every build
// (pair_sums.cpp: j summed in lane (j - i - 1) mod 8 of each i, the eight lanes added in order;
// the per-point sums added in i order): servo_core's vectorised pass must give the same numbers
// bit for bit, whatever the instruction set it chose at run time.
struct ScalarPairs {
  double length = 0.0, ca_length = 0.0, cb_length = 0.0, ca = 0.0, cb = 0.0, pairs = 0.0;
  std::vector<double> gradients;  // 6 per point, as Moments::current_pair_gradients
};

ScalarPairs scalar_pairs(const std::vector<Eigen::Vector2d>& p, const std::vector<Keypoint>& w) {
  const std::size_t n = p.size();
  ScalarPairs s;
  s.pairs = 0.5 * static_cast<double>(n) * static_cast<double>(n - 1);
  double su = 0.0;
  double sv = 0.0;
  for (const Keypoint& k : w) {
    su += k.u;
    sv += k.v;
  }
  s.ca = -static_cast<double>(n - 1) * sv;
  s.cb = -static_cast<double>(n - 1) * su;
  std::vector<std::array<double, 6>> g(n, std::array<double, 6>{});
  for (std::size_t i = 0; i + 1 < n; ++i) {
    std::array<std::array<double, 9>, 8> lane{};
    for (std::size_t j = i + 1; j < n; ++j) {
      auto& a = lane[(j - i - 1) % 8];
      const double dx = p[j].x() - p[i].x();
      const double dy = p[j].y() - p[i].y();
      const double l = std::sqrt(dx * dx + dy * dy);
      const double inv = l > 0.0 ? 1.0 / l : 0.0;
      const double cx = dx * inv;
      const double cy = dy * inv;
      const double e[9] = {l, w[j].u * l, w[j].v * l, cx, cy, w[j].u * cx, w[j].u * cy, w[j].v * cx, w[j].v * cy};
      for (int c = 0; c < 9; ++c) a[static_cast<std::size_t>(c)] += e[c];
      const double f[6] = {cx, cy, w[i].u * cx, w[i].u * cy, w[i].v * cx, w[i].v * cy};
      for (int c = 0; c < 6; ++c) g[j][static_cast<std::size_t>(c)] += f[c];
    }
    std::array<double, 9> r{};
    for (const auto& a : lane)
      for (int c = 0; c < 9; ++c) r[static_cast<std::size_t>(c)] += a[static_cast<std::size_t>(c)];
    s.length += r[0];
    s.ca_length -= w[i].v * r[0] + r[2];
    s.cb_length -= w[i].u * r[0] + r[1];
    for (int c = 0; c < 6; ++c) g[i][static_cast<std::size_t>(c)] -= r[static_cast<std::size_t>(c) + 3];
  }
  for (const auto& k : g) s.gradients.insert(s.gradients.end(), k.begin(), k.end());
  return s;
}

TEST(Moments, ThePairPassIsTheScalarOrderBitForBit) {
  for (const int n : {2, 3, 8, 9, 17, 250, 1001}) {
    const std::vector<Keypoint> ref = random_keypoints(n, 21U + static_cast<unsigned>(n));
    std::vector<Keypoint> cur = random_keypoints(n, 7U + static_cast<unsigned>(n));
    cur[1] = cur[0];  // coincident points: a pair of length 0
    for (const bool gradients : {false, true}) {
      MomentOptions o;
      o.current_pair_gradients = gradients;
      o.reference_pair_gradients = gradients;
      const Moments m = compute_moments_aligned(ref, cur, 0.13, o);
      ASSERT_EQ(m.n, n);
      // The current side's pass is over the points as seen (lengths do not change under the
      // derotation).
      std::vector<Eigen::Vector2d> cp;
      std::vector<Eigen::Vector2d> rp;
      for (const auto& k : m.current_points) cp.emplace_back(k.u, k.v);
      for (const auto& k : m.reference_points) rp.emplace_back(k.u, k.v);
      const ScalarPairs c = scalar_pairs(cp, m.reference_points);
      const ScalarPairs r = scalar_pairs(rp, m.reference_points);
      const double cz = c.length / c.pairs;
      const double rz = r.length / r.pairs;
      EXPECT_EQ(m.current.f_z_d, cz) << n;
      EXPECT_EQ(m.reference.f_z_d, rz) << n;
      if (m.valid[static_cast<std::size_t>(Feature::kAlpha)]) {
        EXPECT_EQ(m.current.f_alpha, (c.ca_length - cz * c.ca) / c.pairs) << n;
        EXPECT_EQ(m.current.f_beta, (c.cb_length - cz * c.cb) / c.pairs) << n;
        EXPECT_EQ(m.reference.f_alpha, (r.ca_length - rz * r.ca) / r.pairs) << n;
        EXPECT_EQ(m.reference.f_beta, (r.cb_length - rz * r.cb) / r.pairs) << n;
      }
      if (gradients) {
        ASSERT_EQ(m.current_pair_gradients.size(), c.gradients.size()) << n;
        ASSERT_EQ(m.reference_pair_gradients.size(), r.gradients.size()) << n;
        for (std::size_t k = 0; k < c.gradients.size(); ++k) {
          ASSERT_EQ(m.current_pair_gradients[k], c.gradients[k]) << n << " " << k;
          ASSERT_EQ(m.reference_pair_gradients[k], r.gradients[k]) << n << " " << k;
        }
      }
    }
  }
}

TEST(Moments, TheReferenceSideIsTheReferenceAgainstItself) {
  const std::vector<Keypoint> ref = random_keypoints(60, 3U);
  const std::vector<Keypoint> cur = random_keypoints(60, 4U);
  const double z = 0.13;
  const double lambda = 300.0;
  const Moments m = compute_moments_aligned(ref, cur, z);
  const Moments direct = compute_moments_aligned(ref, ref, z);
  const Moments side = reference_side_moments(m, z);
  EXPECT_EQ(side.n, direct.n);
  EXPECT_EQ(side.valid, direct.valid);
  EXPECT_NEAR(side.current.f_z_d, direct.current.f_z_d, 1e-9);
  EXPECT_NEAR(side.current.f_alpha, direct.current.f_alpha, 1e-7);
  EXPECT_NEAR(side.depth_estimate, direct.depth_estimate, 1e-15);
  const auto a = interaction_rows(side, DepthModel::uniform(ref.size(), z), lambda);
  const auto b = interaction_rows(direct, DepthModel::uniform(ref.size(), z), lambda);
  for (int f = 0; f < kFeatureCount; ++f)
    EXPECT_LT((a[static_cast<std::size_t>(f)] - b[static_cast<std::size_t>(f)]).norm(),
              1e-9 * (1.0 + b[static_cast<std::size_t>(f)].norm()))
        << feature_name(static_cast<Feature>(f));
}

TEST(Moments, InteractionRowsAreTheSameWithOrWithoutTheStoredPairSums) {
  const std::vector<Keypoint> ref = random_keypoints(80, 5U);
  const std::vector<Keypoint> cur = random_keypoints(80, 6U);
  MomentOptions without;
  without.current_pair_gradients = false;
  without.reference_pair_gradients = false;
  const Moments kept = compute_moments_aligned(ref, cur, 0.13);
  const Moments bare = compute_moments_aligned(ref, cur, 0.13, without);
  ASSERT_EQ(kept.current_pair_gradients.size(), 6U * 80U);
  EXPECT_TRUE(bare.current_pair_gradients.empty());
  EXPECT_EQ(kept.error, bare.error);
  const auto a = interaction_rows(kept, DepthModel::uniform(80, 0.2), 300.0);
  const auto b = interaction_rows(bare, DepthModel::uniform(80, 0.2), 300.0);
  for (int f = 0; f < kFeatureCount; ++f) EXPECT_EQ(a[static_cast<std::size_t>(f)], b[static_cast<std::size_t>(f)]);
  // Without the pair features at all: marked, the others unchanged.
  MomentOptions none;
  none.pair_features = false;
  const Moments cheap = compute_moments_aligned(ref, cur, 0.13, none);
  for (const Feature f : {Feature::kZDistance, Feature::kAlpha, Feature::kBeta}) {
    EXPECT_FALSE(cheap.valid[static_cast<std::size_t>(f)]);
    EXPECT_EQ(cheap.reason[static_cast<std::size_t>(f)], "not computed");
  }
  EXPECT_EQ(cheap.error[static_cast<std::size_t>(Feature::kX)], kept.error[static_cast<std::size_t>(Feature::kX)]);
  EXPECT_EQ(cheap.error[static_cast<std::size_t>(Feature::kGamma)],
            kept.error[static_cast<std::size_t>(Feature::kGamma)]);
}

}  // namespace
}  // namespace siftservo::servo
