#include "siftservo/servo/controller.hpp"

#include <Eigen/SVD>

#include <algorithm>
#include <cmath>

namespace siftservo::servo {

const char* controller_name(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::kJacobian: return "jacobian";
    case ControllerKind::kDecoupled: return "decoupled";
    case ControllerKind::kWeighted: return "weighted";
    case ControllerKind::kPoint: return "point";
  }
  return "unknown";
}

std::optional<ControllerKind> parse_controller(const std::string& name) {
  for (ControllerKind k : {ControllerKind::kJacobian, ControllerKind::kDecoupled, ControllerKind::kWeighted,
                           ControllerKind::kPoint})
    if (name == controller_name(k)) return k;
  return std::nullopt;
}

namespace {

// The feature that drives each axis (x, y, z, alpha, beta, gamma) for a controller.
std::array<Feature, 6> axis_features(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::kJacobian:
      return {Feature::kX, Feature::kY, Feature::kZDistance, Feature::kAlpha, Feature::kBeta, Feature::kGamma};
    case ControllerKind::kWeighted:
      return {Feature::kXWeighted, Feature::kYWeighted, Feature::kZSigma,
              Feature::kAlpha,     Feature::kBeta,      Feature::kGamma};
    case ControllerKind::kDecoupled:
    case ControllerKind::kPoint:
      break;
  }
  return {Feature::kX, Feature::kY, Feature::kZSigma, Feature::kAlpha, Feature::kBeta, Feature::kGamma};
}

bool finite(const Vector6d& v) { return v.allFinite(); }

}  // namespace

Controller::Controller(ControllerOptions options, std::vector<Keypoint> reference, double z_ref, double lambda)
    : options_(std::move(options)), reference_(std::move(reference)), z_ref_(z_ref), lambda_(lambda) {
  if (!(z_ref_ > 0.0) || !std::isfinite(z_ref_))
    throw std::invalid_argument("Controller: z_ref must be finite and > 0, got " + std::to_string(z_ref_));
  if (!(lambda_ > 0.0) || !std::isfinite(lambda_))
    throw std::invalid_argument("Controller: lambda must be finite and > 0, got " + std::to_string(lambda_));
  if (!options_.gains.allFinite() || (options_.gains.array() < 0.0).any())
    throw std::invalid_argument("Controller: gains must be finite and >= 0");
  if (options_.aggregate_alpha_beta && !(options_.aggregate_axis.allFinite() && options_.aggregate_axis.norm() > 0.0))
    throw std::invalid_argument("Controller: aggregate_axis must be finite and non-zero");
}

std::vector<Match> Controller::apply_budget(std::span<const Match> matches) const {
  std::vector<Match> subset(matches.begin(), matches.end());
  std::sort(subset.begin(), subset.end(), [](const Match& a, const Match& b) {
    return a.reference != b.reference ? a.reference < b.reference : a.current < b.current;
  });
  const FeatureBudget& b = options_.budget;
  if (b.max_features <= 0) return subset;
  double share = 0.0;  // 0: coarse (min_features), 1: fine (max_features)
  if (last_normalised_error_ && b.coarse_error > 0.0)
    share = std::clamp(1.0 - *last_normalised_error_ / b.coarse_error, 0.0, 1.0);
  const int count = b.min_features + static_cast<int>(std::lround(share * (b.max_features - b.min_features)));
  if (static_cast<int>(subset.size()) > count) subset.resize(static_cast<std::size_t>(std::max(count, 0)));
  return subset;
}

ControlOutput Controller::step(std::span<const Match> matches, std::span<const Keypoint> current) {
  // The matched subset (after the budget) and its moments, common to every controller.
  ControlOutput out;
  out.diagnostics.matched = static_cast<int>(matches.size());
  out.moments = compute_moments(reference_, current, apply_budget(matches), z_ref_, options_.moments);
  out.diagnostics.used = out.moments.n;
  out.diagnostics.invalid = out.moments.invalid;
  out.diagnostics.depth_estimate = out.moments.depth_estimate;
  if (options_.kind == ControllerKind::kPoint) step_points(out);
  else step_moments(out);
  finish(out);
  if (out.diagnostics.used > 0) last_normalised_error_ = out.diagnostics.normalised_error;
  return out;
}

void Controller::step_moments(ControlOutput& out) const {
  Diagnostics& d = out.diagnostics;
  const Moments& m = out.moments;
  if (m.n == 0) {
    d.status = "hold: no matched features";
    for (auto& r : d.reason) r = "no matched features";
    return;
  }

  // Nominal diagonal at the reference pose: the subset's reference side seen at z_ref.
  const Moments at_reference = compute_moments_aligned(m.reference_points, m.reference_points, z_ref_,
                                                       options_.moments);
  const auto nominal = interaction_rows(at_reference, DepthModel::uniform(m.reference_points.size(), z_ref_),
                                        lambda_);
  std::array<Feature, 6> features = axis_features(options_.kind);
  Vector6d e = Vector6d::Zero();
  Vector6d diag = Vector6d::Zero();
  std::array<bool, 6> valid{};
  for (int k = 0; k < 6; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    Feature f = features[ku];
    // The weighted centroid falls back to the plain one where its weights are degenerate.
    if ((f == Feature::kXWeighted || f == Feature::kYWeighted) && !m.valid[static_cast<std::size_t>(f)])
      f = f == Feature::kXWeighted ? Feature::kX : Feature::kY;
    features[ku] = f;
    const auto fi = static_cast<std::size_t>(f);
    e(k) = m.error[fi];
    diag(k) = nominal[fi](k);
    valid[ku] = m.valid[fi] && std::isfinite(e(k));
    if (!m.valid[fi]) {
      d.reason[ku] = std::string(feature_name(f)) + ": " + m.reason[fi];
    } else if (!(std::abs(diag(k)) > 1e-12)) {
      valid[ku] = false;
      d.reason[ku] = std::string(feature_name(f)) + ": no sensitivity at the reference pose";
    } else if (!options_.dof_mask[ku]) {
      valid[ku] = false;
      d.reason[ku] = "axis masked";
    }
  }
  d.feature_error = e;
  for (int k = 0; k < 6; ++k) {
    if (!valid[static_cast<std::size_t>(k)]) continue;
    d.axis_error(k) = e(k) / diag(k);
    d.normalised_error = std::max(d.normalised_error, std::abs(d.axis_error(k)));
  }

  Vector6d twist = Vector6d::Zero();
  if (options_.kind == ControllerKind::kJacobian) {
    // Exact inverse-Jacobian law (eq 13) on the valid features and unmasked axes:
    // L_VC v_C = -K_V e_V (least squares where the mask leaves fewer axes than features).
    const double z = m.depth_estimate > 0.0 ? m.depth_estimate : z_ref_;
    const auto rows = options_.jacobian_model == JacobianModel::kPaper
                          ? paper_interaction_rows(m, z, lambda_)
                          : interaction_rows(m, DepthModel::uniform(static_cast<std::size_t>(m.n), z), lambda_);
    std::vector<int> used_rows;
    std::vector<int> used_cols;
    for (int k = 0; k < 6; ++k) {
      const auto fi = static_cast<std::size_t>(features[static_cast<std::size_t>(k)]);
      if (m.valid[fi] && std::isfinite(e(k))) used_rows.push_back(k);
      if (options_.dof_mask[static_cast<std::size_t>(k)] && m.valid[fi]) used_cols.push_back(k);
    }
    if (!used_rows.empty() && !used_cols.empty()) {
      Eigen::MatrixXd L(used_rows.size(), used_cols.size());
      Eigen::VectorXd rhs(used_rows.size());
      for (std::size_t r = 0; r < used_rows.size(); ++r) {
        const auto fi = static_cast<std::size_t>(features[static_cast<std::size_t>(used_rows[r])]);
        for (std::size_t c = 0; c < used_cols.size(); ++c) L(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[fi](used_cols[c]);
        rhs(static_cast<Eigen::Index>(r)) = -options_.gains(used_rows[r]) * e(used_rows[r]);
      }
      Eigen::JacobiSVD<Eigen::MatrixXd> svd(L, Eigen::ComputeThinU | Eigen::ComputeThinV);
      const auto& sv = svd.singularValues();
      d.condition_number = sv(sv.size() - 1) > 0.0 ? sv(0) / sv(sv.size() - 1) : INFINITY;
      if (std::isfinite(d.condition_number) && d.condition_number < 1e8) {
        const Eigen::VectorXd sol = svd.solve(rhs);
        for (std::size_t c = 0; c < used_cols.size(); ++c) twist(used_cols[c]) = sol(static_cast<Eigen::Index>(c));
        // The residual estimate through the whole matrix, L^+ e (not the diagonal alone).
        Eigen::VectorXd e_used(used_rows.size());
        for (std::size_t r = 0; r < used_rows.size(); ++r) e_used(static_cast<Eigen::Index>(r)) = e(used_rows[r]);
        const Eigen::VectorXd displacement = svd.solve(e_used);
        d.axis_error.setZero();
        for (std::size_t c = 0; c < used_cols.size(); ++c)
          d.axis_error(used_cols[c]) = displacement(static_cast<Eigen::Index>(c));
        d.normalised_error = d.axis_error.cwiseAbs().maxCoeff();
      } else {
        d.status = "hold: interaction matrix singular";
        for (auto& r : d.reason) r = "interaction matrix singular";
        return;
      }
    }
    for (int k = 0; k < 6; ++k) valid[static_cast<std::size_t>(k)] = valid[static_cast<std::size_t>(k)] && twist(k) == twist(k);
  } else {
    // Decoupled law: one feature per axis, v_k = -g_k e_k / K_k with the nominal diagonal K_k.
    for (int k = 0; k < 6; ++k)
      if (valid[static_cast<std::size_t>(k)]) twist(k) = -options_.gains(k) * e(k) / diag(k);
  }
  for (int k = 0; k < 6; ++k)
    if (!valid[static_cast<std::size_t>(k)]) twist(k) = 0.0;
  d.axis_controlled = valid;
  out.twist.value = twist;
  return;
}

void Controller::step_points(ControlOutput& out) const {
  Diagnostics& d = out.diagnostics;
  const Moments& m = out.moments;
  for (int k = 0; k < 6; ++k) d.feature_error(k) = m.error[static_cast<std::size_t>(axis_features(ControllerKind::kDecoupled)[static_cast<std::size_t>(k)])];
  if (m.n < 3) {
    d.status = m.n == 0 ? "hold: no matched features" : "hold: point IBVS needs 3 or more points";
    for (auto& r : d.reason) r = d.status.substr(6);
    return;
  }
  // Stacked point errors and interaction matrices; each point's depth from its scale (eq 9).
  const auto n = static_cast<Eigen::Index>(m.n);
  std::vector<int> cols;
  for (int k = 0; k < 6; ++k)
    if (options_.dof_mask[static_cast<std::size_t>(k)]) cols.push_back(k);
  Eigen::VectorXd e(2 * n);
  Eigen::MatrixXd L(2 * n, static_cast<Eigen::Index>(cols.size()));
  double sum_sq = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Keypoint& c = m.current_points[static_cast<std::size_t>(i)];
    const Keypoint& r = m.reference_points[static_cast<std::size_t>(i)];
    e(2 * i) = c.u - r.u;
    e(2 * i + 1) = c.v - r.v;
    sum_sq += e(2 * i) * e(2 * i) + e(2 * i + 1) * e(2 * i + 1);
    const double z_i = z_ref_ * r.sigma / c.sigma;
    Eigen::Matrix<double, 2, 6> Li;
    switch (options_.point_jacobian) {
      case PointJacobian::kCurrent: Li = point_interaction(c.u, c.v, z_i, lambda_); break;
      case PointJacobian::kDesired: Li = point_interaction(r.u, r.v, z_ref_, lambda_); break;
      case PointJacobian::kMean:
        Li = 0.5 * (point_interaction(c.u, c.v, z_i, lambda_) + point_interaction(r.u, r.v, z_ref_, lambda_));
        break;
    }
    for (std::size_t k = 0; k < cols.size(); ++k) L.block<2, 1>(2 * i, static_cast<Eigen::Index>(k)) = Li.col(cols[k]);
  }
  d.point_error_rms = std::sqrt(sum_sq / static_cast<double>(n));
  if (cols.empty()) return;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(L, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const auto& sv = svd.singularValues();
  d.condition_number = sv(sv.size() - 1) > 0.0 ? sv(0) / sv(sv.size() - 1) : INFINITY;
  if (!std::isfinite(d.condition_number) || d.condition_number > 1e8) {
    d.status = "hold: point interaction matrix singular (collinear points?)";
    for (auto& r : d.reason) r = "point interaction matrix singular";
    return;
  }
  const Eigen::VectorXd displacement = svd.solve(e);
  for (std::size_t k = 0; k < cols.size(); ++k) d.axis_error(cols[k]) = displacement(static_cast<Eigen::Index>(k));
  d.normalised_error = d.axis_error.cwiseAbs().maxCoeff();
  const Eigen::VectorXd sol = -options_.gains(0) * displacement;
  for (std::size_t k = 0; k < cols.size(); ++k) {
    out.twist.value(cols[k]) = sol(static_cast<Eigen::Index>(k));
    d.axis_controlled[static_cast<std::size_t>(cols[k])] = true;
  }
  for (int k = 0; k < 6; ++k)
    if (!options_.dof_mask[static_cast<std::size_t>(k)]) d.reason[static_cast<std::size_t>(k)] = "axis masked";
  return;
}

void Controller::finish(ControlOutput& out) const {
  Vector6d& v = out.twist.value;
  Diagnostics& d = out.diagnostics;
  if (!finite(v)) {  // never hand a NaN to the arm
    v.setZero();
    d.status = "hold: non-finite twist";
    d.axis_controlled.fill(false);
    return;
  }
  // 5-DOF arms: one rotation command for alpha and beta about the arm's available axis.
  if (options_.aggregate_alpha_beta) {
    const Eigen::Vector2d a = options_.aggregate_axis.normalized();
    const double w = a.dot(v.segment<2>(3));
    v.segment<2>(3) = w * a;
  }
  // Per-axis saturation, then the mask.
  for (int k = 0; k < 6; ++k) {
    const double limit = options_.saturation(k);
    if (limit > 0.0) v(k) = std::clamp(v(k), -limit, limit);
    if (!options_.dof_mask[static_cast<std::size_t>(k)]) v(k) = 0.0;
  }
  if (d.status.empty()) d.status = "ok";
}

}  // namespace siftservo::servo
