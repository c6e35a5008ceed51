#include "siftservo/servo/moments.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "pair_sums.hpp"
#include "siftservo/servo/geometry.hpp"

namespace siftservo::servo {

const char* feature_name(Feature f) {
  static constexpr const char* kNames[kFeatureCount] = {"f_x",   "f_y",     "f_x_weighted", "f_y_weighted", "f_z_sigma",
                                                        "f_z_d", "f_alpha", "f_beta",       "f_gamma"};
  const int i = static_cast<int>(f);
  return (i >= 0 && i < kFeatureCount) ? kNames[i] : "unknown";
}

namespace {

bool finite_keypoint(const Keypoint& k) {
  return std::isfinite(k.u) && std::isfinite(k.v) && std::isfinite(k.phi) && std::isfinite(k.sigma) && k.sigma > 0.0;
}

constexpr int idx(Feature f) { return static_cast<int>(f); }

// Eq 18 weights over coordinates c, normalised to sum to one; empty when degenerate.
std::vector<double> centroid_weights(const std::vector<double>& c, double min_weight_sum) {
  const std::size_t n = c.size();
  double mean = 0.0;
  double square_sum = 0.0;
  for (double x : c) {
    mean += x;
    square_sum += x * x;
  }
  mean /= static_cast<double>(n);
  std::vector<double> w(n, 1.0 / static_cast<double>(n));
  if (square_sum <= 0.0) return w;  // all at the principal point: the constraint already holds
  double total = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    w[i] = 1.0 / static_cast<double>(n) - c[i] * mean / square_sum;
    total += w[i];
  }
  if (total < min_weight_sum) return {};
  for (double& x : w) x /= total;
  return w;
}

// The reference points' smaller principal axis is at least `ratio` of the larger one.
bool spread_enough(const std::vector<Keypoint>& points, double ratio) {
  const double inv_n = 1.0 / static_cast<double>(points.size());
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& k : points) mean += Eigen::Vector2d(k.u, k.v) * inv_n;
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& k : points) {
    const Eigen::Vector2d d = Eigen::Vector2d(k.u, k.v) - mean;
    cov += d * d.transpose() * inv_n;
  }
  const Eigen::Vector2d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(cov).eigenvalues();
  return ev(1) > 0.0 && std::sqrt(std::max(ev(0), 0.0) / ev(1)) >= ratio;
}

}  // namespace

Moments compute_moments(std::span<const Keypoint> reference, std::span<const Keypoint> current,
                        std::span<const Match> matches, double z_ref, const MomentOptions& options) {
  std::vector<Keypoint> ref;
  std::vector<Keypoint> cur;
  ref.reserve(matches.size());
  cur.reserve(matches.size());
  int invalid = 0;
  for (const Match& m : matches) {
    if (m.reference < 0 || m.current < 0 || static_cast<std::size_t>(m.reference) >= reference.size() ||
        static_cast<std::size_t>(m.current) >= current.size()) {
      ++invalid;
      continue;
    }
    ref.push_back(reference[static_cast<std::size_t>(m.reference)]);
    cur.push_back(current[static_cast<std::size_t>(m.current)]);
  }
  Moments m = compute_moments_aligned(ref, cur, z_ref, options);
  m.invalid += invalid;
  return m;
}

Moments compute_moments_aligned(std::span<const Keypoint> reference, std::span<const Keypoint> current, double z_ref,
                                const MomentOptions& options) {
  Moments m;
  // Keep the pairs whose both sides are finite with a positive scale.
  const std::size_t pairs = std::min(reference.size(), current.size());
  m.invalid = static_cast<int>(std::max(reference.size(), current.size()) - pairs);
  for (std::size_t i = 0; i < pairs; ++i) {
    if (finite_keypoint(reference[i]) && finite_keypoint(current[i])) {
      m.reference_points.push_back(reference[i]);
      m.current_points.push_back(current[i]);
    } else {
      ++m.invalid;
    }
  }
  const std::size_t n = m.current_points.size();
  m.n = static_cast<int>(n);

  auto mark = [&m](Feature f, const std::string& why) {
    m.valid[static_cast<std::size_t>(idx(f))] = false;
    m.reason[static_cast<std::size_t>(idx(f))] = why;
  };
  for (int f = 0; f < kFeatureCount; ++f) m.valid[static_cast<std::size_t>(f)] = true;
  if (n == 0) {
    for (int f = 0; f < kFeatureCount; ++f) mark(static_cast<Feature>(f), "no matched features");
    return m;
  }
  const auto& cp = m.current_points;
  const auto& rp = m.reference_points;

  // f_gamma (eq 3) on each side, and its error (eq 4, corrected: mean of the differences).
  std::vector<double> angles(n);
  for (std::size_t i = 0; i < n; ++i) angles[i] = cp[i].phi;
  m.current.f_gamma = circular_mean(angles).mean;
  for (std::size_t i = 0; i < n; ++i) angles[i] = rp[i].phi;
  m.reference.f_gamma = circular_mean(angles).mean;
  for (std::size_t i = 0; i < n; ++i) angles[i] = wrap_angle(rp[i].phi - cp[i].phi);
  const CircularMean difference = circular_mean(angles);
  if (difference.resultant < 1e-6 * static_cast<double>(n)) {
    mark(Feature::kGamma, "keypoint orientation changes cancel out (no consistent rotation)");
    m.delta_gamma = 0.0;
  } else {
    m.delta_gamma = difference.mean;
  }

  // Derotation (eq 5) of the current points onto the reference orientation.
  const Eigen::Matrix2d R = rotation2d(m.delta_gamma);
  m.derotated.resize(n);
  for (std::size_t i = 0; i < n; ++i) m.derotated[i] = R * Eigen::Vector2d(cp[i].u, cp[i].v);

  // Centroid (eq 6) and mean scale (eq 8).
  const double inv_n = 1.0 / static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i) {
    m.current.f_x += m.derotated[i].x() * inv_n;
    m.current.f_y += m.derotated[i].y() * inv_n;
    m.current.f_z_sigma += cp[i].sigma * inv_n;
    m.reference.f_x += rp[i].u * inv_n;
    m.reference.f_y += rp[i].v * inv_n;
    m.reference.f_z_sigma += rp[i].sigma * inv_n;
  }

  // Depth from scale (eq 9).
  if (z_ref > 0.0) {
    double ratio = 0.0;
    for (std::size_t i = 0; i < n; ++i) ratio += rp[i].sigma / cp[i].sigma;
    m.depth_estimate = z_ref * ratio * inv_n;
  }

  // Weighted centroid (eq 15-18) over the current derotated coordinates.
  {
    std::vector<double> cu(n);
    std::vector<double> cv(n);
    for (std::size_t i = 0; i < n; ++i) {
      cu[i] = m.derotated[i].x();
      cv[i] = m.derotated[i].y();
    }
    m.weights_x = centroid_weights(cu, options.min_weight_sum);
    m.weights_y = centroid_weights(cv, options.min_weight_sum);
  }

  // Pair features need two points (f_z_d) or three non-collinear ones (f_alpha, f_beta). One
  // pass over the pairs of each side; pair lengths do not change under the derotation, so the
  // current side uses the points as seen.
  detail::PairSums cur_pairs;
  detail::PairSums ref_pairs;
  if (n >= 2 && options.pair_features) {
    cur_pairs = detail::pair_sums(cp, rp, options.current_pair_gradients ? &m.current_pair_gradients : nullptr);
    ref_pairs = detail::pair_sums(rp, rp, options.reference_pair_gradients ? &m.reference_pair_gradients : nullptr);
    m.current.f_z_d = cur_pairs.length / cur_pairs.pairs;
    m.reference.f_z_d = ref_pairs.length / ref_pairs.pairs;
  } else {
    mark(Feature::kZDistance, options.pair_features ? "needs 2 or more features" : "not computed");
  }
  const bool spread = options.pair_features && n >= 3 && spread_enough(rp, options.min_spread_ratio);
  if (spread) {
    // eq 10, 11: mean over pairs of c_ij (l_ij - f_z_d) = (sum c_ij l_ij - f_z_d sum c_ij) / pairs.
    m.current.f_alpha = (cur_pairs.ca_length - m.current.f_z_d * cur_pairs.ca) / cur_pairs.pairs;
    m.current.f_beta = (cur_pairs.cb_length - m.current.f_z_d * cur_pairs.cb) / cur_pairs.pairs;
    m.reference.f_alpha = (ref_pairs.ca_length - m.reference.f_z_d * ref_pairs.ca) / ref_pairs.pairs;
    m.reference.f_beta = (ref_pairs.cb_length - m.reference.f_z_d * ref_pairs.cb) / ref_pairs.pairs;
  } else {
    const std::string why = !options.pair_features ? "not computed"
                            : n < 3                ? "needs 3 or more features"
                                                   : "features are collinear";
    mark(Feature::kAlpha, why);
    mark(Feature::kBeta, why);
  }

  // Errors e = f - f^ (and e_gamma = -delta_gamma).
  auto set = [&m](Feature f, double e) { m.error[static_cast<std::size_t>(idx(f))] = e; };
  set(Feature::kX, m.current.f_x - m.reference.f_x);
  set(Feature::kY, m.current.f_y - m.reference.f_y);
  double ex = 0.0;
  double ey = 0.0;
  if (!m.weights_x.empty() && !m.weights_y.empty()) {
    for (std::size_t i = 0; i < n; ++i) {
      ex += m.weights_x[i] * (m.derotated[i].x() - rp[i].u);
      ey += m.weights_y[i] * (m.derotated[i].y() - rp[i].v);
    }
  } else {
    mark(Feature::kXWeighted, "weighted centroid degenerate (one feature or no spread)");
    mark(Feature::kYWeighted, "weighted centroid degenerate (one feature or no spread)");
  }
  set(Feature::kXWeighted, ex);
  set(Feature::kYWeighted, ey);
  set(Feature::kZSigma, m.current.f_z_sigma - m.reference.f_z_sigma);
  set(Feature::kZDistance, m.valid[idx(Feature::kZDistance)] ? m.current.f_z_d - m.reference.f_z_d : 0.0);
  set(Feature::kAlpha, spread ? m.current.f_alpha - m.reference.f_alpha : 0.0);
  set(Feature::kBeta, spread ? m.current.f_beta - m.reference.f_beta : 0.0);
  set(Feature::kGamma, m.valid[idx(Feature::kGamma)] ? -m.delta_gamma : 0.0);
  return m;
}

Moments reference_side_moments(const Moments& moments, double z_ref, const MomentOptions& options) {
  Moments r;
  const std::size_t n = moments.reference_points.size();
  r.n = static_cast<int>(n);
  r.reference_points = moments.reference_points;
  r.current_points = moments.reference_points;
  r.valid = moments.valid;
  r.reason = moments.reason;
  if (n == 0) return r;
  // The reference side against itself: no rotation, the reference features' values and depth.
  r.current = moments.reference;
  r.reference = moments.reference;
  r.valid[static_cast<std::size_t>(idx(Feature::kGamma))] = true;
  r.reason[static_cast<std::size_t>(idx(Feature::kGamma))].clear();
  r.delta_gamma = 0.0;
  r.current.f_gamma = moments.reference.f_gamma;
  r.depth_estimate = z_ref > 0.0 ? z_ref : 0.0;
  r.derotated.resize(n);
  std::vector<double> ru(n);
  std::vector<double> rv(n);
  for (std::size_t i = 0; i < n; ++i) {
    r.derotated[i] = Eigen::Vector2d(r.reference_points[i].u, r.reference_points[i].v);
    ru[i] = r.reference_points[i].u;
    rv[i] = r.reference_points[i].v;
  }
  r.weights_x = centroid_weights(ru, options.min_weight_sum);
  r.weights_y = centroid_weights(rv, options.min_weight_sum);
  const bool weighted = !r.weights_x.empty() && !r.weights_y.empty();
  for (const Feature f : {Feature::kXWeighted, Feature::kYWeighted}) {
    r.valid[static_cast<std::size_t>(idx(f))] = weighted;
    r.reason[static_cast<std::size_t>(idx(f))] =
        weighted ? std::string() : "weighted centroid degenerate (one feature or no spread)";
  }
  r.error.fill(0.0);
  if (moments.reference_pair_gradients.size() == 6 * n) r.current_pair_gradients = moments.reference_pair_gradients;
  r.reference_pair_gradients = r.current_pair_gradients;
  return r;
}

}  // namespace siftservo::servo
