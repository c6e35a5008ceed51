// The paper's laws over one matched subset: the moment laws (eq 13; one feature per degree of
// freedom; the weighted centroid, eq 15-18) and classical point IBVS, the baseline.
#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "controller_internal.hpp"
#include "siftservo/servo/controller.hpp"
#include "siftservo/servo/geometry.hpp"

namespace siftservo::servo {

using detail::axis_features;

MomentLaw::MomentLaw(ControllerOptions options, std::vector<Keypoint> reference, double z_ref, double lambda)
    : SubsetLaw(std::move(options), std::move(reference), z_ref, lambda) {
  const ControllerKind kind = options_.kind;
  if (kind != ControllerKind::kJacobian && kind != ControllerKind::kDecoupled && kind != ControllerKind::kWeighted)
    throw std::invalid_argument("MomentLaw: the kind must be jacobian, decoupled or weighted, not " +
                                std::string(controller_name(kind)));
}

PointLaw::PointLaw(ControllerOptions options, std::vector<Keypoint> reference, double z_ref, double lambda)
    : SubsetLaw(std::move(options), std::move(reference), z_ref, lambda) {
  if (options_.kind != ControllerKind::kPoint)
    throw std::invalid_argument("PointLaw: the kind must be point, not " + std::string(controller_name(options_.kind)));
}

void MomentLaw::control(ControlOutput& out) const {
  Diagnostics& d = out.diagnostics;
  const Moments& m = out.moments;
  if (m.n == 0) {
    d.hold(HoldReason::kNoMatches, "no matched features");
    for (auto& r : d.reason) r = "no matched features";
    return;
  }

  // The exact-Jacobian law inverts the interaction matrix at the current pose (one depth from
  // eq 9, or the printed approximation); its diagonal also says which axes have sensitivity.
  // The decoupled laws divide by the nominal diagonal at the reference pose: the subset's
  // reference side seen at z_ref.
  const bool jacobian = options_.kind == ControllerKind::kJacobian;
  const double z_now = m.depth_estimate > 0.0 ? m.depth_estimate : z_ref_;
  std::array<RowVector6d, kFeatureCount> rows;
  if (jacobian)
    rows = options_.jacobian_model == JacobianModel::kPaper
               ? paper_interaction_rows(m, z_now, lambda_)
               : interaction_rows(m, DepthModel::uniform(static_cast<std::size_t>(m.n), z_now), lambda_);
  const auto nominal = jacobian ? rows
                                : interaction_rows(reference_side_moments(m, z_ref_, options_.moments),
                                                   DepthModel::uniform(m.reference_points.size(), z_ref_), lambda_);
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
      d.reason[ku] = std::string(feature_name(f)) +
                     (jacobian ? ": no sensitivity at the current pose" : ": no sensitivity at the reference pose");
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
        for (std::size_t c = 0; c < used_cols.size(); ++c)
          L(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[fi](used_cols[c]);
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
        d.hold(HoldReason::kSingularMatrix, "interaction matrix singular");
        for (auto& r : d.reason) r = "interaction matrix singular";
        return;
      }
    }
    for (int k = 0; k < 6; ++k)
      valid[static_cast<std::size_t>(k)] = valid[static_cast<std::size_t>(k)] && twist(k) == twist(k);
  } else {
    // Decoupled law: one feature per axis, v_k = -g_k e_k / K_k with the nominal diagonal K_k.
    for (int k = 0; k < 6; ++k)
      if (valid[static_cast<std::size_t>(k)]) twist(k) = -options_.gains(k) * e(k) / diag(k);
    // The centroid and the dilations are taken over the derotated points p' = R(dg) p, so the
    // law above gives (T_x, T_y) and (omega_x, omega_y) in the derotated frame, the camera frame
    // turned by dg about its optical axis. The twist acts in the current camera frame: turn both
    // pairs back by R(-dg). Without this the translation and tilt commands point the wrong way
    // once the roll error exceeds 90 deg (the error spirals outwards). The residual estimate is
    // turned the same way, so that it too is a displacement in the current camera frame.
    const Eigen::Matrix2d back = rotation2d(-m.delta_gamma);
    twist.segment<2>(0) = back * Eigen::Vector2d(twist.segment<2>(0));
    twist.segment<2>(3) = back * Eigen::Vector2d(twist.segment<2>(3));
    d.axis_error.segment<2>(0) = back * Eigen::Vector2d(d.axis_error.segment<2>(0));
    d.axis_error.segment<2>(3) = back * Eigen::Vector2d(d.axis_error.segment<2>(3));
    d.normalised_error = d.axis_error.cwiseAbs().maxCoeff();
  }
  for (int k = 0; k < 6; ++k)
    if (!valid[static_cast<std::size_t>(k)]) twist(k) = 0.0;
  d.axis_controlled = valid;
  out.twist.value = twist;
  return;
}

void PointLaw::control(ControlOutput& out) const {
  Diagnostics& d = out.diagnostics;
  const Moments& m = out.moments;
  // The moments' errors for the log; point IBVS forms no pair moments (their errors stay 0).
  for (int k = 0; k < 6; ++k)
    d.feature_error(k) =
        m.error[static_cast<std::size_t>(axis_features(ControllerKind::kDecoupled)[static_cast<std::size_t>(k)])];
  if (m.n < 3) {
    if (m.n == 0)
      d.hold(HoldReason::kNoMatches, "no matched features");
    else
      d.hold(HoldReason::kTooFewPoints, "point IBVS needs 3 or more points");
    for (auto& r : d.reason) r = d.message;
    return;
  }
  // Stacked point errors and interaction matrices; each point's depth from its scale (eq 9). The
  // least-squares solution through a Householder QR of the stacked 2n x k matrix and an SVD of its
  // k x k triangle (the singular values of L itself): linear in the number of points.
  const auto n = static_cast<std::size_t>(m.n);
  std::vector<int> cols;
  for (int k = 0; k < 6; ++k)
    if (options_.dof_mask[static_cast<std::size_t>(k)]) cols.push_back(k);
  const auto rows = static_cast<Eigen::Index>(2 * n);
  const auto k = static_cast<Eigen::Index>(cols.size());
  Eigen::MatrixXd L(rows, std::max<Eigen::Index>(k, 1));
  Eigen::VectorXd e(rows);
  double sum_sq = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Keypoint& c = m.current_points[i];
    const Keypoint& r = m.reference_points[i];
    const auto row = static_cast<Eigen::Index>(2 * i);
    e(row) = c.u - r.u;
    e(row + 1) = c.v - r.v;
    sum_sq += e(row) * e(row) + e(row + 1) * e(row + 1);
    const double z_i = z_ref_ * r.sigma / c.sigma;
    const Eigen::Matrix<double, 2, 6> Li =
        options_.point_jacobian == PointJacobian::kCurrent ? point_interaction(c.u, c.v, z_i, lambda_)
        : options_.point_jacobian == PointJacobian::kDesired
            ? point_interaction(r.u, r.v, z_ref_, lambda_)
            : Eigen::Matrix<double, 2, 6>(
                  0.5 * (point_interaction(c.u, c.v, z_i, lambda_) + point_interaction(r.u, r.v, z_ref_, lambda_)));
    for (Eigen::Index c2 = 0; c2 < k; ++c2) L.block<2, 1>(row, c2) = Li.col(cols[static_cast<std::size_t>(c2)]);
  }
  d.point_error_rms = std::sqrt(sum_sq / static_cast<double>(n));
  if (cols.empty()) return;
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(L);
  const Eigen::MatrixXd R = qr.matrixQR().topRows(k).triangularView<Eigen::Upper>();
  const Eigen::VectorXd b = (qr.householderQ().transpose() * e).head(k);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  d.condition_number = sv(sv.size() - 1) > 0.0 ? sv(0) / sv(sv.size() - 1) : INFINITY;
  if (!std::isfinite(d.condition_number) || d.condition_number > 1e8) {
    d.hold(HoldReason::kSingularMatrix, "point interaction matrix singular (collinear points?)");
    for (auto& r : d.reason) r = "point interaction matrix singular";
    return;
  }
  const Eigen::VectorXd displacement = svd.solve(b);
  for (std::size_t c = 0; c < cols.size(); ++c) d.axis_error(cols[c]) = displacement(static_cast<Eigen::Index>(c));
  d.normalised_error = d.axis_error.cwiseAbs().maxCoeff();
  const Eigen::VectorXd sol = -options_.gains(0) * displacement;
  for (std::size_t c = 0; c < cols.size(); ++c) {
    out.twist.value(cols[c]) = sol(static_cast<Eigen::Index>(c));
    d.axis_controlled[static_cast<std::size_t>(cols[c])] = true;
  }
  for (int a = 0; a < 6; ++a)
    if (!options_.dof_mask[static_cast<std::size_t>(a)]) d.reason[static_cast<std::size_t>(a)] = "axis masked";
}

}  // namespace siftservo::servo
