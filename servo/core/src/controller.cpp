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

namespace detail {

void validate_common(const ControllerOptions& options, double z_ref, double lambda) {
  if (!(z_ref > 0.0) || !std::isfinite(z_ref))
    throw std::invalid_argument("Controller: z_ref must be finite and > 0, got " + std::to_string(z_ref));
  if (!(lambda > 0.0) || !std::isfinite(lambda))
    throw std::invalid_argument("Controller: lambda must be finite and > 0, got " + std::to_string(lambda));
  if (!options.gains.allFinite() || (options.gains.array() < 0.0).any())
    throw std::invalid_argument("Controller: gains must be finite and >= 0");
  if (options.aggregate_alpha_beta && !(options.aggregate_axis.allFinite() && options.aggregate_axis.norm() > 0.0))
    throw std::invalid_argument("Controller: aggregate_axis must be finite and non-zero");
}

MomentOptions moment_options_for(const ControllerOptions& options) {
  // Only what this controller's law reads: point IBVS none of the pair features, the decoupled
  // laws the reference side's interaction rows (the nominal diagonal), the exact-Jacobian law
  // the current side's.
  // The staged controller forms the moments for its diagnostics only (its fine phase steps the
  // moment controller, which forms its own).
  MomentOptions o = options.moments;
  const ControllerKind kind = options.kind;
  o.pair_features = kind != ControllerKind::kPoint;
  o.reference_pair_gradients = o.pair_features && kind != ControllerKind::kStaged && kind != ControllerKind::kJacobian;
  o.current_pair_gradients = kind == ControllerKind::kJacobian && options.jacobian_model == JacobianModel::kExact;
  return o;
}

void finish_twist(const ControllerOptions& options, ControlOutput& out) {
  Vector6d& v = out.twist.value;
  Diagnostics& d = out.diagnostics;
  if (!v.allFinite()) {  // never hand a NaN to the arm
    v.setZero();
    d.hold(HoldReason::kNonFiniteTwist, "non-finite twist");
    d.axis_controlled.fill(false);
    return;
  }
  // 5-DOF arms: one rotation command for alpha and beta about the arm's available axis.
  if (options.aggregate_alpha_beta) {
    const Eigen::Vector2d a = options.aggregate_axis.normalized();
    const double w = a.dot(v.segment<2>(3));
    v.segment<2>(3) = w * a;
  }
  // Per-axis saturation, then the mask.
  for (int k = 0; k < 6; ++k) {
    const double limit = options.saturation(k);
    if (limit > 0.0) v(k) = std::clamp(v(k), -limit, limit);
    if (!options.dof_mask[static_cast<std::size_t>(k)]) v(k) = 0.0;
  }
}

}  // namespace detail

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

// ---------------------------------------------------------------------------------------------
// The laws over one matched subset.

SubsetLaw::SubsetLaw(ControllerOptions options, std::vector<Keypoint> reference, double z_ref, double lambda)
    : options_(std::move(options)), reference_(std::move(reference)), z_ref_(z_ref), lambda_(lambda) {
  detail::validate_common(options_, z_ref_, lambda_);
  plane_ = FacePlane::fronto_parallel(z_ref_);
  reference_hull_area_ = hull_area(reference_);
}

void SubsetLaw::reset() { last_normalised_error_.reset(); }

void SubsetLaw::set_aggregate_axis(const Eigen::Vector2d& axis) { detail::set_aggregate_axis(options_, axis); }

std::vector<Match> SubsetLaw::apply_budget(std::span<const Match> matches) const {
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

ControlOutput SubsetLaw::step(const MatchSet& match_set, std::span<const Keypoint> current) {
  const std::span<const Match> matches = match_set.matches;
  ControlOutput out;
  // The matched subset (after the budget) and its moments, common to every controller.
  out.diagnostics.matched = static_cast<int>(matches.size());
  out.moments =
      compute_moments(reference_, current, apply_budget(matches), z_ref_, detail::moment_options_for(options_));
  out.diagnostics.used = out.moments.n;
  out.diagnostics.invalid = out.moments.invalid;
  out.diagnostics.depth_estimate = out.moments.depth_estimate;
  control(out);
  detail::finish_twist(options_, out);
  assess(out, out.moments.reference_points, out.moments.current_points);
  if (out.diagnostics.used > 0 && std::isfinite(out.diagnostics.normalised_error))
    last_normalised_error_ = out.diagnostics.normalised_error;
  return out;
}

void SubsetLaw::assess(ControlOutput& out, std::span<const Keypoint> used, std::span<const Keypoint> current) const {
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

// ---------------------------------------------------------------------------------------------
// A law chosen by kind.

Controller::Controller(ControllerOptions options, std::vector<Keypoint> reference, double z_ref, double lambda)
    : options_(options) {
  switch (options_.kind) {
    case ControllerKind::kStaged: {
      auto law = std::make_unique<StagedLaw>(std::move(options), std::move(reference), z_ref, lambda);
      staged_ = law.get();
      law_ = std::move(law);
      break;
    }
    case ControllerKind::kPoint: {
      auto law = std::make_unique<PointLaw>(std::move(options), std::move(reference), z_ref, lambda);
      subset_ = law.get();
      law_ = std::move(law);
      break;
    }
    case ControllerKind::kJacobian:
    case ControllerKind::kDecoupled:
    case ControllerKind::kWeighted: {
      auto law = std::make_unique<MomentLaw>(std::move(options), std::move(reference), z_ref, lambda);
      subset_ = law.get();
      law_ = std::move(law);
      break;
    }
  }
  if (!law_) throw std::invalid_argument("Controller: unknown controller kind");
}

Controller::Controller(Controller&&) noexcept = default;
Controller& Controller::operator=(Controller&&) noexcept = default;
Controller::~Controller() = default;

void Controller::set_face_plane(const FacePlane& plane) {
  if (staged_)
    staged_->set_face_plane(plane);
  else
    subset_->set_face_plane(plane);
}

void Controller::set_views(std::vector<ControllerView> views) {
  if (staged_) staged_->set_views(std::move(views));
}

void Controller::set_depths(std::vector<double> depths) {
  if (staged_) staged_->set_depths(std::move(depths));
}

void Controller::set_aggregate_axis(const Eigen::Vector2d& axis) {
  detail::set_aggregate_axis(options_, axis);
  law_->set_aggregate_axis(axis);
}

}  // namespace siftservo::servo
