// The staged controller (ControllerKind::kStaged): search, coarse position-based servoing from
// the planar pose of the verified matches, then the paper's moment controller (controller.cpp).
#include <algorithm>
#include <cmath>

#include "controller_internal.hpp"
#include "siftservo/servo/controller.hpp"
#include "siftservo/servo/geometry.hpp"

namespace siftservo::servo {

using detail::axis_features;

StagedLaw::StagedLaw(ControllerOptions options, std::vector<Keypoint> reference, double z_ref, double lambda)
    : options_(std::move(options)), reference_(std::move(reference)), z_ref_(z_ref), lambda_(lambda) {
  detail::validate_common(options_, z_ref_, lambda_);
  plane_ = FacePlane::fronto_parallel(z_ref_);
  reference_hull_area_ = hull_area(reference_);
  {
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
  }
  // The fine phase's moment controller keeps its own options (and its fronto-parallel plane).
  ControllerOptions fine = options_;
  fine.kind = options_.staged.fine;
  fine_ = std::make_unique<MomentLaw>(fine, reference_, z_ref_, lambda_);
}

StagedLaw::StagedLaw(StagedLaw&&) noexcept = default;
StagedLaw& StagedLaw::operator=(StagedLaw&&) noexcept = default;
StagedLaw::~StagedLaw() = default;

void StagedLaw::reset() {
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

void StagedLaw::set_aggregate_axis(const Eigen::Vector2d& axis) { detail::set_aggregate_axis(options_, axis); }

ControlOutput StagedLaw::step(const MatchSet& match_set, std::span<const Keypoint> current) {
  const std::span<const Match> matches = match_set.matches;
  const bool verified = match_set.verified;
  const int view = match_set.view;
  ControlOutput out;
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

void StagedLaw::search_step(ControlOutput& out) {
  Diagnostics& d = out.diagnostics;
  const SearchOptions& so = options_.staged.search;
  d.phase = Phase::kSearch;
  // Next point of the spiral: tilt grows by `pitch` per turn; the azimuth advances so that the
  // optical axis moves by about `step` of arc (sin(tilt) dpsi on the sphere).
  if (search_steps_ == 0) {
    search_tilt_ = so.step;
    search_psi_ = 0.0;
  } else {
    const double dpsi = so.step / std::max(std::sin(search_tilt_), std::sin(so.step));
    search_psi_ += dpsi;
    search_tilt_ += so.pitch * dpsi / (2.0 * std::numbers::pi);
  }
  if (search_tilt_ > so.max_tilt) {
    d.phase = Phase::kHold;
    d.hold(HoldReason::kSearchGaveUp,
           "search gave up: no verified matches within " +
               std::to_string(static_cast<int>(std::lround(so.max_tilt * 180.0 / std::numbers::pi))) +
               " deg of the start view");
    for (auto& r : d.reason) r = "object not found";
    return;
  }
  ++search_steps_;
  const Eigen::Vector3d axis(std::cos(search_psi_), std::sin(search_psi_), 0.0);
  // The optical axis tilted by search_tilt_ towards `axis` (a rotation about z x axis).
  const Eigen::Matrix3d target(Eigen::AngleAxisd(search_tilt_, Eigen::Vector3d::UnitZ().cross(axis)));
  const Eigen::Vector3d omega = rotation_vector(search_R_.transpose() * target);
  search_R_ = target;  // the arm is assumed to execute the command
  out.twist.value.head<3>().setZero();
  out.twist.value.tail<3>() = omega;
  d.status = StepStatus::kSearch;
  d.message = "step " + std::to_string(search_steps_) + ", axis " +
              std::to_string(static_cast<int>(std::lround(search_tilt_ * 180.0 / std::numbers::pi))) +
              " deg from the start view";
}

void StagedLaw::step_staged(std::span<const Match> matches, std::span<const Keypoint> current, bool verified, int view,
                            ControlOutput& out) {
  Diagnostics& d = out.diagnostics;
  d.view = view;
  fine_assessed_ = false;
  // The features the matches refer to, and the face plane in that view's camera frame.
  const std::vector<Keypoint>& ref = view == 0 ? reference_ : views_[static_cast<std::size_t>(view - 1)].keypoints;
  const Eigen::Isometry3d X_RV =
      view == 0 ? Eigen::Isometry3d::Identity() : views_[static_cast<std::size_t>(view - 1)].X_RV;
  const FacePlane plane_V = plane_.in_frame(X_RV);
  const StagedOptions& so = options_.staged;
  d.matched = static_cast<int>(matches.size());
  const bool enough = verified && static_cast<int>(matches.size()) >= so.min_matches;
  if (!enough) {
    // Never move on unverified matches: search while the object has not been seen, hold after.
    if (view == 0)
      out.moments = compute_moments(reference_, current, matches, z_ref_, detail::moment_options_for(options_));
    d.used = 0;
    d.invalid = out.moments.invalid;
    if (acquired_ && !reached_fine_ && ++held_steps_ > so.research_after) {
      // Glimpsed, never servoed close, lost again: a new search from the current view.
      acquired_ = false;
      search_steps_ = 0;
      search_R_.setIdentity();
      last_pose_.reset();
    }
    if (!acquired_) {
      search_step(out);
      if (d.phase == Phase::kSearch) {
        // The search is not a servo command: no per-axis saturation (the arm limits its speed).
        if (!out.twist.value.allFinite()) out.twist.value.setZero();
        return;
      }
    } else {
      d.phase = Phase::kHold;
      if (matches.empty())
        d.hold(HoldReason::kNoMatches, "no matched features");
      else
        d.hold(HoldReason::kTooFewVerified, std::to_string(matches.size()) + " matches, " +
                                                (verified ? "" : "not verified by the geometric check, ") + "need " +
                                                std::to_string(so.min_matches) + " verified");
      for (auto& r : d.reason) r = "too few verified matches";
    }
    out.twist.value.setZero();
    return;
  }
  acquired_ = true;
  held_steps_ = 0;

  // Planar pose of the verified matches: reference features back-projected on the taught face.
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector2d> image;
  points.reserve(matches.size());
  image.reserve(matches.size());
  for (const Match& m : matches) {
    if (m.reference < 0 || m.current < 0 || static_cast<std::size_t>(m.reference) >= ref.size() ||
        static_cast<std::size_t>(m.current) >= current.size())
      continue;
    const Keypoint& r = ref[static_cast<std::size_t>(m.reference)];
    const Keypoint& c = current[static_cast<std::size_t>(m.current)];
    if (!std::isfinite(c.u) || !std::isfinite(c.v) || !std::isfinite(r.u) || !std::isfinite(r.v)) continue;
    const auto ri = static_cast<std::size_t>(m.reference);
    if (view == 0 && ri < depths_.size() && std::isfinite(depths_[ri]))
      points.push_back(depths_[ri] * Eigen::Vector3d(r.u / lambda_, r.v / lambda_, 1.0));
    else
      points.push_back(plane_V.back_project(r.u, r.v, lambda_));
    image.emplace_back(c.u, c.v);
  }
  std::optional<Eigen::Isometry3d> prior;
  if (last_pose_) prior = *last_pose_ * X_RV;  // X_CV from the last X_CR
  PlanarPose pose = estimate_planar_pose(points, image, lambda_, prior);
  if (pose.valid && view != 0) {
    // The pose of the reference camera: X_CR = X_CV X_VR; the points into the reference frame.
    pose.X_CR = pose.X_CR * X_RV.inverse();
    for (auto& p : points) p = X_RV * p;
  }
  d.pose_valid = pose.valid;
  d.pose_rms_px = pose.rms_px;
  if (!pose.valid) {
    if (view == 0)
      out.moments = compute_moments(reference_, current, matches, z_ref_, detail::moment_options_for(options_));
    d.used = 0;
    d.phase = Phase::kHold;
    d.hold(HoldReason::kPoseFailed, "planar pose failed: " + pose.reason);
    for (auto& r : d.reason) r = "no pose";
    out.twist.value.setZero();
    return;
  }
  last_pose_ = pose.X_CR;
  // The current camera in the reference frame, and the displacement in the current frame.
  const Eigen::Isometry3d X_RC = pose.X_CR.inverse();
  const Eigen::Vector3d theta_u = rotation_vector(X_RC.linear());  // c*R_c
  Vector6d displacement;
  displacement.head<3>() = -pose.X_CR.translation();  // R_CR t_RC
  displacement.tail<3>() = theta_u;
  const double t_err = displacement.head<3>().norm();
  const double r_err = theta_u.norm();
  if (view != 0)
    fine_phase_ = false;  // only the reference view's features give the paper's moments
  else if (fine_phase_ && (t_err > so.coarse_translation || r_err > so.coarse_rotation))
    fine_phase_ = false;
  else if (!fine_phase_ && t_err < so.fine_translation && r_err < so.fine_rotation)
    fine_phase_ = true;

  reached_fine_ = reached_fine_ || fine_phase_;
  // A model that is not one flat face (per-feature depths): the moments' one-plane model does
  // not hold, so the pose law drives to the end; the pose of the 3D points is exact there.
  const bool moments_fine = fine_phase_ && depths_.empty();
  if (moments_fine) {
    // The paper's moment controller near the reference.
    out = fine_->step(MatchSet{matches, verified}, current);
    fine_assessed_ = true;
    out.diagnostics.phase = Phase::kFine;
    out.diagnostics.view = 0;
    out.diagnostics.pose_valid = true;
    out.diagnostics.pose_rms_px = pose.rms_px;
  } else {
    // Position-based servoing from the planar pose (Chaumette and Hutchinson 2006), two laws:
    //  - camera-centred, s = (c*_t_c, theta u): v = -g R^T c*_t_c, omega = -g theta u; the camera
    //    centre moves on a straight line to the reference (the shortest path);
    //  - object-centred, s = (c_t_o, theta u): v = -g ((c*_t_o - c_t_o) + [c_t_o]x theta u),
    //    omega = -g theta u, o the centroid of the matched features on the face; the object's
    //    centre moves on a straight line in the image (it stays in view).
    // The first drives while the object's centre is well inside the image; towards the border
    // the second takes over, fully from `visibility_full` of the half image.
    if (view == 0)
      out.moments = compute_moments(reference_, current, matches, z_ref_, detail::moment_options_for(options_));
    d.used = static_cast<int>(points.size());
    d.invalid = static_cast<int>(matches.size()) - d.used;
    d.depth_estimate = out.moments.depth_estimate;
    for (int k = 0; k < 6; ++k)
      d.feature_error(k) =
          out.moments.error[static_cast<std::size_t>(axis_features(so.fine)[static_cast<std::size_t>(k)])];
    Eigen::Vector3d o_R = Eigen::Vector3d::Zero();
    for (const auto& p : points) o_R += p;
    o_R /= static_cast<double>(points.size());
    const Eigen::Vector3d o_C = pose.X_CR * o_R;
    Vector6d object_centred;
    object_centred.head<3>() = -so.gain * ((o_R - o_C) + skew(o_C) * theta_u);
    object_centred.tail<3>() = -so.gain * theta_u;
    const Vector6d camera_centred = -so.gain * displacement;
    // Where the object's centre is in the image, as a share of the half image (1: on the border).
    const double half_w = so.image_width > 0 ? 0.5 * so.image_width : 160.0;
    const double half_h = so.image_height > 0 ? 0.5 * so.image_height : 120.0;
    double border = 1.0;
    if (o_C.z() > 0.0)
      border = std::max(std::abs(lambda_ * o_C.x() / o_C.z()) / half_w, std::abs(lambda_ * o_C.y() / o_C.z()) / half_h);
    const double w = std::clamp((border - so.visibility_start) / (so.visibility_full - so.visibility_start), 0.0, 1.0);
    const Vector6d twist = (1.0 - w) * camera_centred + w * object_centred;
    // One scale for the whole twist so that every axis stays within its saturation: the
    // direction (and so the straight image path of the object's centre) is kept.
    double scale = 1.0;
    for (int k = 0; k < 6; ++k) {
      const double limit = options_.saturation(k);
      if (limit > 0.0 && std::abs(twist(k)) > limit) scale = std::max(scale, std::abs(twist(k)) / limit);
    }
    out.twist.value = twist / scale;
    d.axis_controlled.fill(true);
    d.phase = fine_phase_ ? Phase::kFine : Phase::kCoarse;
    d.status = StepStatus::kOk;
    d.hold_reason = HoldReason::kNone;
    d.message.clear();
  }
  // Residual estimate: the pose, robust (per-axis median) over the last few fine-phase frames.
  Diagnostics& dd = out.diagnostics;
  dd.pose_displacement = displacement;
  if (fine_phase_) {
    residuals_.push_back(displacement);
    while (static_cast<int>(residuals_.size()) > so.residual_window) residuals_.pop_front();
    dd.axis_error = per_axis_median(residuals_);
    // Until the window is full, the estimate is not trusted for convergence: report the worst.
    if (static_cast<int>(residuals_.size()) < so.residual_window)
      for (const Vector6d& r : residuals_)
        for (int k = 0; k < 6; ++k)
          if (std::abs(r(k)) > std::abs(dd.axis_error(k))) dd.axis_error(k) = r(k);
  } else {
    residuals_.clear();
    dd.axis_error = displacement;
  }
  dd.normalised_error = dd.axis_error.cwiseAbs().maxCoeff();
  detail::finish_twist(options_, out);
  if (!out.twist.value.allFinite()) out.twist.value.setZero();
}

}  // namespace siftservo::servo
