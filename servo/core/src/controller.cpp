#include "siftservo/servo/controller.hpp"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "controller_internal.hpp"
#include "siftservo/servo/geometry.hpp"

namespace siftservo::servo {

const char* controller_name(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::kJacobian:
      return "jacobian";
    case ControllerKind::kDecoupled:
      return "decoupled";
    case ControllerKind::kWeighted:
      return "weighted";
    case ControllerKind::kPoint:
      return "point";
    case ControllerKind::kStaged:
      return "staged";
  }
  return "unknown";
}

const char* to_string(StepStatus status) {
  switch (status) {
    case StepStatus::kOk:
      return "ok";
    case StepStatus::kHold:
      return "hold";
    case StepStatus::kSearch:
      return "search";
  }
  return "unknown";
}

const char* to_string(HoldReason reason) {
  switch (reason) {
    case HoldReason::kNone:
      return "none";
    case HoldReason::kNoMatches:
      return "no matches";
    case HoldReason::kTooFewPoints:
      return "too few points";
    case HoldReason::kSingularMatrix:
      return "singular matrix";
    case HoldReason::kNonFiniteTwist:
      return "non-finite twist";
    case HoldReason::kImplausibleResidual:
      return "implausible residual";
    case HoldReason::kNoReferenceView:
      return "no reference view";
    case HoldReason::kSearchGaveUp:
      return "search gave up";
    case HoldReason::kTooFewVerified:
      return "too few verified matches";
    case HoldReason::kPoseFailed:
      return "pose failed";
  }
  return "unknown";
}

const char* to_string(Phase phase) {
  switch (phase) {
    case Phase::kNone:
      return "";
    case Phase::kSearch:
      return "search";
    case Phase::kCoarse:
      return "coarse";
    case Phase::kFine:
      return "fine";
    case Phase::kHold:
      return "hold";
  }
  return "unknown";
}

std::string Diagnostics::status_text() const {
  switch (status) {
    case StepStatus::kOk:
      return "ok";
    case StepStatus::kHold:
      return "hold: " + message;
    case StepStatus::kSearch:
      return "search: " + message;
  }
  return "unknown";
}

std::optional<ControllerKind> parse_controller(const std::string& name) {
  for (ControllerKind k : {ControllerKind::kJacobian, ControllerKind::kDecoupled, ControllerKind::kWeighted,
                           ControllerKind::kPoint, ControllerKind::kStaged})
    if (name == controller_name(k)) return k;
  return std::nullopt;
}

using detail::axis_features;
using detail::finite;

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
  plane_ = FacePlane::fronto_parallel(z_ref_);
  reference_hull_area_ = hull_area(reference_);
  if (options_.kind == ControllerKind::kStaged) {
    const StagedOptions& so = options_.staged;
    if (so.fine != ControllerKind::kJacobian && so.fine != ControllerKind::kDecoupled &&
        so.fine != ControllerKind::kWeighted)
      throw std::invalid_argument(
          "Controller: the staged controller's fine phase must be jacobian, decoupled or weighted");
    if (so.min_matches < 4) throw std::invalid_argument("Controller: staged min_matches must be >= 4");
    if (!(so.gain > 0.0 && so.gain <= 1.0)) throw std::invalid_argument("Controller: staged gain must be in (0, 1]");
    if (!(so.fine_translation > 0.0 && so.fine_rotation > 0.0 && so.coarse_translation >= so.fine_translation &&
          so.coarse_rotation >= so.fine_rotation))
      throw std::invalid_argument("Controller: staged thresholds must be > 0 with coarse >= fine");
    if (so.residual_window < 1) throw std::invalid_argument("Controller: staged residual_window must be >= 1");
    if (so.research_after < 0) throw std::invalid_argument("Controller: staged research_after must be >= 0");
    if (!(so.visibility_start >= 0.0 && so.visibility_full > so.visibility_start))
      throw std::invalid_argument("Controller: staged visibility_full must exceed visibility_start >= 0");
    if (so.image_width < 0 || so.image_height < 0)
      throw std::invalid_argument("Controller: staged image size must be >= 0");
    if (!(so.search.step > 0.0 && so.search.pitch > 0.0 && so.search.max_tilt > 0.0 &&
          so.search.max_tilt < std::numbers::pi))
      throw std::invalid_argument("Controller: search step and pitch must be > 0, max_tilt in (0, pi)");
    ControllerOptions fine = options_;
    fine.kind = so.fine;
    fine_ = std::make_unique<Controller>(fine, reference_, z_ref_, lambda_);
  }
}

MomentOptions Controller::moment_options() const {
  // Only what this controller's law reads: point IBVS none of the pair features, the decoupled
  // laws the reference side's interaction rows (the nominal diagonal), the exact-Jacobian law
  // the current side's.
  // The staged controller forms the moments for its diagnostics only (its fine phase steps the
  // moment controller, which forms its own).
  MomentOptions o = options_.moments;
  const ControllerKind kind = options_.kind;
  o.pair_features = kind != ControllerKind::kPoint;
  o.reference_pair_gradients = o.pair_features && kind != ControllerKind::kStaged && kind != ControllerKind::kJacobian;
  o.current_pair_gradients = kind == ControllerKind::kJacobian && options_.jacobian_model == JacobianModel::kExact;
  return o;
}

Controller::Controller(Controller&&) noexcept = default;
Controller& Controller::operator=(Controller&&) noexcept = default;
Controller::~Controller() = default;

void Controller::reset() {
  last_normalised_error_.reset();
  if (fine_) fine_->reset();
  acquired_ = false;
  fine_phase_ = false;
  reached_fine_ = false;
  held_steps_ = 0;
  search_steps_ = 0;
  search_psi_ = 0.0;
  search_tilt_ = 0.0;
  search_R_.setIdentity();
  last_pose_.reset();
  residuals_.clear();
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

Vector6d per_axis_median(const std::deque<Vector6d>& window) {
  Vector6d median = Vector6d::Zero();
  if (window.empty()) return median;
  std::vector<double> v(window.size());
  for (int k = 0; k < 6; ++k) {
    for (std::size_t i = 0; i < window.size(); ++i) v[i] = window[i](k);
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    median(k) = v[v.size() / 2];
  }
  return median;
}

ControlOutput Controller::step(const MatchSet& match_set, std::span<const Keypoint> current) {
  const std::span<const Match> matches = match_set.matches;
  const bool verified = match_set.verified;
  const int view = match_set.view;
  ControlOutput out;
  if (options_.kind == ControllerKind::kStaged) {
    if (view < 0 || static_cast<std::size_t>(view) > views_.size()) {
      out.diagnostics.hold(HoldReason::kNoReferenceView, "no reference view " + std::to_string(view));
      out.diagnostics.phase = Phase::kHold;
      return out;
    }
    step_staged(matches, current, verified, view, out);
    if (view == 0) {
      std::vector<Keypoint> used;
      std::vector<Keypoint> seen;
      used.reserve(matches.size());
      seen.reserve(matches.size());
      for (const Match& m : matches)
        if (m.reference >= 0 && static_cast<std::size_t>(m.reference) < reference_.size() && m.current >= 0 &&
            static_cast<std::size_t>(m.current) < current.size()) {
          used.push_back(reference_[static_cast<std::size_t>(m.reference)]);
          seen.push_back(current[static_cast<std::size_t>(m.current)]);
        }
      // The fine phase's moment controller assessed the same features already (its subset is
      // the matches in reference order, none dropped): the same numbers, not computed twice.
      const auto same = [](std::span<const Keypoint> a, std::span<const Keypoint> b) {
        return a.size() == b.size() &&
               std::equal(a.begin(), a.end(), b.begin(), [](const Keypoint& x, const Keypoint& y) {
                 return x.u == y.u && x.v == y.v && x.phi == y.phi && x.sigma == y.sigma;
               });
      };
      if (!(fine_assessed_ && same(used, out.moments.reference_points) && same(seen, out.moments.current_points)))
        out.diagnostics.confidence =
            assess_confidence(used, seen, plane_, lambda_, reference_hull_area_, options_.confidence);
    } else {
      out.diagnostics.confidence = Confidence{};
      out.diagnostics.confidence.reason = "matches of reference view " + std::to_string(view);
    }
    return out;
  }
  // The matched subset (after the budget) and its moments, common to every controller.
  out.diagnostics.matched = static_cast<int>(matches.size());
  out.moments = compute_moments(reference_, current, apply_budget(matches), z_ref_, moment_options());
  out.diagnostics.used = out.moments.n;
  out.diagnostics.invalid = out.moments.invalid;
  out.diagnostics.depth_estimate = out.moments.depth_estimate;
  if (options_.kind == ControllerKind::kPoint)
    step_points(out);
  else
    step_moments(out);
  finish(out);
  assess(out, out.moments.reference_points, out.moments.current_points);
  if (out.diagnostics.used > 0 && std::isfinite(out.diagnostics.normalised_error))
    last_normalised_error_ = out.diagnostics.normalised_error;
  return out;
}

void Controller::assess(ControlOutput& out, std::span<const Keypoint> used, std::span<const Keypoint> current) const {
  Diagnostics& d = out.diagnostics;
  d.confidence = assess_confidence(used, current, plane_, lambda_, reference_hull_area_, options_.confidence);
  if (d.used == 0 || d.holds()) return;
  // A residual estimate a handful of features cannot support (a few features in a cluster, an
  // ill-conditioned inverse): hold still with the reason rather than move on it or report it.
  // With more features a large estimate is the linearisation far from the goal: it moves (the
  // confidence keeps it from converging). One or two features control only some axes by design.
  if (d.used >= options_.confidence.min_features) return;
  const double limit = options_.confidence.implausible_share * z_ref_;
  const double translation = d.axis_error.head<3>().cwiseAbs().maxCoeff();
  if ((d.used >= 3 && !(d.confidence.sigma_translation <= limit)) || !(translation <= 2.0 * limit)) {
    char text[120];
    if (!(translation <= 2.0 * limit))
      std::snprintf(text, sizeof text, "residual estimate not credible (%.0f mm from %d features; ", 1e3 * translation,
                    d.used);
    else
      std::snprintf(text, sizeof text, "residual estimate not credible (%d features; ", d.used);
    d.hold(HoldReason::kImplausibleResidual, std::string(text) + d.confidence.reason + ")");
    out.twist.value.setZero();
    d.axis_controlled.fill(false);
    d.axis_error.setConstant(std::numeric_limits<double>::quiet_NaN());
    d.normalised_error = std::numeric_limits<double>::quiet_NaN();
  }
}

void Controller::step_moments(ControlOutput& out) const {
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

void Controller::step_points(ControlOutput& out) const {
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

void Controller::finish(ControlOutput& out) const {
  Vector6d& v = out.twist.value;
  Diagnostics& d = out.diagnostics;
  if (!finite(v)) {  // never hand a NaN to the arm
    v.setZero();
    d.hold(HoldReason::kNonFiniteTwist, "non-finite twist");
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
}

}  // namespace siftservo::servo
