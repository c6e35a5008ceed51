// How far a residual estimate can be trusted: the uncertainty of the camera's displacement that
// the matched features can resolve, from their number and their spread over the taught face.
//
// Near the reference pose, a displacement v of the camera moves feature i by L_i v (the point
// interaction matrix at its reference position and depth on the face plane). With independent
// position noise of sigma pixels per coordinate, the least-squares estimate of v from n features
// has covariance sigma^2 (sum_i L_i^T L_i)^-1: the best any estimator of the displacement can do
// from these features. A small cluster leaves x translation and the beta tilt (y and alpha) nearly
// indistinguishable: their variances grow without bound although every single estimate may look
// small. The convergence decision uses this to refuse "converged" on a feature set that cannot
// tell.
#pragma once

#include <limits>
#include <numbers>
#include <span>
#include <string>

#include "siftservo/servo/basic_types.hpp"
#include "siftservo/servo/planar_pose.hpp"

namespace siftservo::servo {

struct ConfidenceOptions {
  /// Position noise of a matched feature [px] per coordinate: measured each step as the rms
  /// distance of the used features from the homography that best maps the reference side to
  /// the current side (corrected for its 8 parameters; it also absorbs model error, e.g. a
  /// face that is not flat), never below this floor. SIFT localises to about 0.05-0.1 px on
  /// rendered frames.
  double pixel_sigma = 0.1;
  /// High confidence needs every axis' standard deviation within these (3 sigma then stays below
  /// 2 mm and 1 deg, the bounds of a false convergence).
  double max_sigma_translation = 0.6e-3;                       ///< [m]
  double max_sigma_rotation = 0.3 * std::numbers::pi / 180.0;  ///< [rad]
  /// Fewer features than this are never high confidence.
  int min_features = 6;
  /// With fewer than min_features (3 or more), a standard deviation of translation beyond this
  /// share of the reference depth, or a residual estimate beyond twice it, is not an estimate at
  /// all: the controllers hold with the reason.
  double implausible_share = 1.0;
};

struct Confidence {
  bool high = false;
  /// Standard deviation of the displacement estimate per axis (m for x, y, z; rad for alpha,
  /// beta, gamma); infinite where the features do not constrain an axis.
  Vector6d sigma = Vector6d::Constant(std::numeric_limits<double>::infinity());
  double sigma_translation = std::numeric_limits<double>::infinity();  ///< largest of x, y, z [m]
  double sigma_rotation = std::numeric_limits<double>::infinity();     ///< largest of the three [rad]
  /// Area of the used features' convex hull over that of all reference features (reference image).
  double coverage = 0.0;
  int features = 0;
  double pixel_sigma = 0.0;  ///< [px] the noise used: the measured homography residual or the floor
  /// Why not high, e.g. "features cover 4 % of the reference face (6 features; x uncertain by
  /// 3.2 mm)"; empty when high.
  std::string reason;
  /// The features' information about the displacement, sum_i L_i^T L_i (the covariance is
  /// pixel_sigma^2 times its inverse); zero when not assessed.
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Zero();

  /// Standard deviation of the linear function g . v of the displacement v (m and rad mixed as
  /// g says): a point of the camera frame, p, moves by v_t + v_w x p, so the grasp point's
  /// uncertainty along an axis is sigma_along((axis, p x axis)). Infinite where the features do
  /// not constrain g.
  [[nodiscard]] double sigma_along(const Vector6d& g) const;
};

/// Area [px^2] of the convex hull of the keypoints' (u, v) (0 for fewer than 3 or collinear).
[[nodiscard]] double hull_area(std::span<const Keypoint> points);

/// The confidence of a displacement estimate from the `used` reference-side features (their
/// positions in the reference image, u, v relative to the principal point [px]) and the same
/// features in the current frame (`current`, same order and size; empty: the noise floor is
/// used), the face plane in the reference camera frame (the depth of each feature), the focal
/// length [px] and the hull area of all reference features (for the coverage). Never throws;
/// empty input is low confidence.
[[nodiscard]] Confidence assess_confidence(std::span<const Keypoint> used, std::span<const Keypoint> current,
                                           const FacePlane& plane, double lambda, double reference_hull_area,
                                           const ConfidenceOptions& options = {});

/// Rms distance [px] of `current` from `reference` mapped by their least-squares homography
/// (normalised DLT), corrected for the 8 fitted parameters: sqrt(sum d^2 / (n - 4)). NaN for fewer
/// than 5 points or a degenerate configuration.
[[nodiscard]] double homography_residual(std::span<const Keypoint> reference, std::span<const Keypoint> current);

}  // namespace siftservo::servo
