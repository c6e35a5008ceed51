#include "siftservo/servo/visual_servo.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

namespace siftservo::servo {

SiftOptions sift_options_for(const ReferenceModel& model, SiftOptions base) {
  return model.sift ? with_settings(std::move(base), *model.sift) : base;
}

MatcherOptions matcher_options_for(const ReferenceModel& model, MatcherOptions base) {
  if (!model.planar && base.geometric_model == GeometricModel::kHomography)
    base.geometric_model = GeometricModel::kFundamental;
  return base;
}

std::unique_ptr<Controller> make_controller(const ReferenceModel& model, ControllerOptions options) {
  options.staged.image_width = model.intrinsics.width;
  options.staged.image_height = model.intrinsics.height;
  auto law = std::make_unique<Controller>(std::move(options), model.features.keypoints, model.z_ref,
                                          model.intrinsics.lambda());
  law->set_face_plane(model.face_plane());
  // An object whose features do not fit one plane: the staged law's pose uses each feature's
  // triangulated depth.
  if (!model.planar) law->set_depths(model.depths);
  // The staged law servos on the additional reference views when the reference view is out of sight.
  if (law->options().kind == ControllerKind::kStaged && !model.views.empty()) {
    std::vector<ControllerView> views;
    views.reserve(model.views.size());
    for (const ReferenceView& v : model.views) views.push_back({v.features.keypoints, v.X_RV});
    law->set_views(std::move(views));
  }
  return law;
}

namespace {

std::shared_ptr<const ReferenceModel> checked(std::shared_ptr<const ReferenceModel> model) {
  if (!model) throw std::invalid_argument("VisualServo: no reference model");
  if (model->features.size() == 0) throw std::invalid_argument("VisualServo: the reference model has no features");
  return model;
}

}  // namespace

VisualServo::VisualServo(std::shared_ptr<const ReferenceModel> model, VisualServoOptions options)
    : VisualServo(model, options, make_controller(*checked(model), options.controller)) {}

VisualServo::VisualServo(std::shared_ptr<const ReferenceModel> model, VisualServoOptions options,
                         std::shared_ptr<ControlLaw> law)
    : model_(checked(std::move(model))),
      extractor_([&] {
        SiftOptions o = sift_options_for(*model_, options.sift);
        if (options.first_octave_from_model && model_->sift) o.first_octave = model_->sift->first_octave;
        return o;
      }()),
      matcher_(matcher_options_for(*model_, options.matcher)),
      law_(std::move(law)) {
  if (!law_) throw std::invalid_argument("VisualServo: no control law");
  if (model_->edges) {
    edges_.emplace(*model_->edges, model_->intrinsics);
    const auto diagonal = [](double t, double r) {
      Vector6d d;
      d << t * t, t * t, t * t, r * r, r * r, r * r;
      return Matrix6d(d.asDiagonal());
    };
    initial_covariance_ = initial_edge_covariance(options);
    step_covariance_ = diagonal(options.edge_step_translation, options.edge_step_rotation);
    if (!initial_covariance_.allFinite() || !(initial_covariance_.diagonal().minCoeff() > 0.0) ||
        !step_covariance_.allFinite() || step_covariance_.diagonal().minCoeff() < 0.0)
      throw std::invalid_argument(
          "VisualServo: the edge prior's standard deviations must be finite, the first ones > 0");
    offset_covariance_ = initial_covariance_;
    confidence_options_ = options.controller.confidence;
    return;
  }
  if (options.tracking) tracker_.emplace(extractor_.options(), matcher_.options(), *options.tracking);
  // The view that matches best drives a law with additional reference views.
  if (law_->views() > 0 && !model_->views.empty()) selector_.emplace(*model_, matcher_.options());
}

ServoOutput VisualServo::step(const cv::Mat& image) {
  ServoOutput out;
  const Intrinsics& intrinsics = model_->intrinsics;
  if (!image.empty() && (image.cols != intrinsics.width || image.rows != intrinsics.height))
    throw std::invalid_argument("VisualServo: the image is " + std::to_string(image.cols) + "x" +
                                std::to_string(image.rows) + ", the model's camera " +
                                std::to_string(intrinsics.width) + "x" + std::to_string(intrinsics.height));
  if (edges_) return step_edges(image);
  // Look: SIFT and matching, or the fast pipeline.
  if (tracker_) {
    TrackedFrame tracked = tracker_->process(image, intrinsics, model_->features);
    out.times.sift = tracked.sift_time;
    out.times.match = tracked.match_time;
    out.times.track = tracked.track_time;
    out.sift_frame = tracked.sift;
    out.current = std::move(tracked.current);
    out.matched = std::move(tracked.matched);
  } else {
    {
      const StageClock clock(out.times.sift);
      out.current = extractor_.extract(image, intrinsics);
    }
    const StageClock clock(out.times.match);
    out.matched = matcher_.match(model_->features, out.current);
  }
  // Which view drives: the other reference views are matched on SIFT frames; tracked frames
  // follow the reference view's features.
  {
    const StageClock clock(out.times.match);
    if (selector_ && out.sift_frame)
      out.driving = selector_->select(out.current, out.matched);
    else
      out.driving.result = out.matched;
  }
  // The caller's region prior: the reference view's matches far from where it expects them are
  // another object's (the subset left is still verified: the check's inliers, fewer).
  dropped_by_prior_ = 0;
  if (prior_ && out.driving.view == 0) {
    std::vector<Match>& m = out.driving.result.matches;
    const auto far = [&](const Match& x) {
      const Keypoint& r = model_->features.keypoints[static_cast<std::size_t>(x.reference)];
      const Keypoint& c = out.current.keypoints[static_cast<std::size_t>(x.current)];
      const Eigen::Vector3d q = *prior_ * Eigen::Vector3d(r.u, r.v, 1.0);
      if (!(q.z() > 0.0)) return true;
      return std::hypot(q.x() / q.z() - c.u, q.y() / q.z() - c.v) > prior_radius_;
    };
    const std::size_t before = m.size();
    m.erase(std::remove_if(m.begin(), m.end(), far), m.end());
    dropped_by_prior_ = static_cast<int>(before - m.size());
    if (dropped_by_prior_ > 0 && static_cast<int>(m.size()) < matcher_.min_verified())
      out.driving.result.report.geometry_applied = false;  // too few of the target's own to verify
  }
  // Another reference view drives: the tracker follows the reference view's features only, so
  // the next frame is a whole-frame SIFT frame again.
  if (tracker_ && out.driving.view != 0) tracker_->reset();
  // Move: the law on the driving matches, verified as the matcher's report says.
  const StageClock clock(out.times.control);
  out.control =
      law_->step(MatchSet{out.driving.result.matches, out.driving.result.report.geometry_applied, out.driving.view},
                 out.current.keypoints);
  return out;
}

void VisualServo::set_region_prior(const std::optional<Eigen::Matrix3d>& homography, double radius) {
  if (homography && (!homography->allFinite() || !std::isfinite(radius) || radius <= 0.0))
    throw std::invalid_argument(
        "VisualServo::set_region_prior: the homography and the radius must be finite, the radius > 0");
  prior_ = homography;
  prior_radius_ = radius;
}

ServoOutput VisualServo::step_edges(const cv::Mat& image) {
  ServoOutput out;
  out.sift_frame = false;
  {
    const StageClock clock(out.times.track);
    // The prediction: the last track moved with the camera (the object's offset from where the
    // kinematics put it is kept), or the kinematics' pose itself.
    Eigen::Isometry3d predicted = Eigen::Isometry3d::Identity();
    if (pose_prior_)
      predicted = offset_ ? *pose_prior_ * *offset_ : *pose_prior_;
    else if (offset_)
      predicted = *offset_;
    // The object is static between steps up to step_covariance_: a Kalman filter on its offset.
    const Matrix6d prior = offset_ ? Matrix6d(offset_covariance_ + step_covariance_) : initial_covariance_;
    EdgeTrack track = image.empty() ? EdgeTrack{} : edges_->track(image, predicted, acquire_, prior);
    if (image.empty()) track.reason = "edges: no image";
    offset_covariance_ = prior;
    if (track.ok) {
      offset_ = pose_prior_ ? pose_prior_->inverse() * track.X_CR : track.X_CR;
      offset_covariance_ = track.covariance;
      acquire_ = false;
      out.current.keypoints = model_->edges->keypoints_at(track.X_CR, model_->intrinsics);
      for (int i = 0; i < static_cast<int>(out.current.keypoints.size()); ++i) {
        const Keypoint& kp = out.current.keypoints[static_cast<std::size_t>(i)];
        if (std::isfinite(kp.u) && std::isfinite(kp.v)) out.driving.result.matches.push_back({i, i, 0.0F});
      }
    } else {
      acquire_ = true;
    }
    out.edge_track = std::move(track);
  }
  // The virtual keypoints of a track are verified by the track itself.
  MatchReport& report = out.driving.result.report;
  report.candidates = report.after_ratio = report.after_uniqueness = report.after_orientation = report.after_geometry =
      static_cast<int>(out.driving.result.matches.size());
  report.geometry_applied = !out.driving.result.matches.empty();
  out.matched = out.driving.result;
  const StageClock clock(out.times.control);
  out.control = law_->step(MatchSet{out.driving.result.matches, out.driving.result.report.geometry_applied, 0},
                           out.current.keypoints);
  // The residual's confidence is the track's own (the virtual keypoints are exact by making).
  if (out.edge_track->ok) out.control.diagnostics.confidence = edge_confidence(*out.edge_track, confidence_options_);
  return out;
}

Matrix6d initial_edge_covariance(const VisualServoOptions& o) {
  Vector6d d;
  d << o.edge_prior_translation, o.edge_prior_translation, o.edge_prior_height, o.edge_prior_tilt, o.edge_prior_tilt,
      o.edge_prior_rotation;
  return Matrix6d(d.cwiseProduct(d).asDiagonal());
}

Confidence reference_edge_confidence(const ReferenceModel& model, const VisualServoOptions& options,
                                     double noise_factor) {
  if (!model.edges) return {};
  const EdgeTracker tracker(*model.edges, model.intrinsics);
  const Matrix6d information = tracker.information_at(Eigen::Isometry3d::Identity()) / (noise_factor * noise_factor) +
                               Matrix6d(initial_edge_covariance(options).diagonal().cwiseInverse().asDiagonal());
  EdgeTrack whole;
  whole.ok = true;
  whole.samples = whole.inliers = static_cast<int>(tracker.contour(Eigen::Isometry3d::Identity()).size());
  whole.covariance = information.ldlt().solve(Matrix6d::Identity());
  return edge_confidence(whole, options.controller.confidence);
}

Confidence edge_confidence(const EdgeTrack& track, const ConfidenceOptions& options) {
  Confidence c;
  c.features = track.inliers;
  c.coverage = 1.0;
  c.pixel_sigma = 1.0;  // information is the inverse covariance itself
  const Eigen::LDLT<Matrix6d> ldlt(track.covariance);
  if (!track.covariance.allFinite() || ldlt.info() != Eigen::Success || !ldlt.isPositive()) {
    c.reason = "edges: the pose is not constrained";
    return c;
  }
  c.information = ldlt.solve(Matrix6d::Identity());
  for (int k = 0; k < 6; ++k) c.sigma(k) = std::sqrt(std::max(0.0, track.covariance(k, k)));
  c.sigma_translation = c.sigma.head<3>().maxCoeff();
  c.sigma_rotation = c.sigma.tail<3>().maxCoeff();
  c.high = c.sigma_translation <= options.max_sigma_translation && c.sigma_rotation <= options.max_sigma_rotation;
  if (!c.high) {
    // The axis furthest beyond its bound.
    const auto excess = [&](int k) {
      return c.sigma(k) / (k < 3 ? options.max_sigma_translation : options.max_sigma_rotation);
    };
    int worst = 0;
    for (int k = 1; k < 6; ++k)
      if (excess(k) > excess(worst)) worst = k;
    char text[160];
    if (worst < 3)
      std::snprintf(text, sizeof text, "the edges leave %s uncertain by %.1f mm (%d contour samples)",
                    kAxisNames[worst], 1e3 * c.sigma(worst), track.inliers);
    else
      std::snprintf(text, sizeof text, "the edges leave %s uncertain by %.2f deg (%d contour samples)",
                    kAxisNames[worst], c.sigma(worst) * 180.0 / std::numbers::pi, track.inliers);
    c.reason = text;
  }
  return c;
}

void VisualServo::set_pose_prior(const std::optional<Eigen::Isometry3d>& X_CR) {
  if (X_CR && !X_CR->matrix().allFinite())
    throw std::invalid_argument("VisualServo::set_pose_prior: the pose must be finite");
  pose_prior_ = X_CR;
}

void VisualServo::reset() {
  pose_prior_.reset();
  offset_.reset();
  offset_covariance_ = initial_covariance_;
  acquire_ = true;
  prior_.reset();
  law_->reset();
  if (tracker_) tracker_->reset();
  if (selector_) selector_->reset();
}

}  // namespace siftservo::servo
