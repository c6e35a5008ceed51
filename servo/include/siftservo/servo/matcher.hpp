// Matching of reference features to current features (paper section II): nearest neighbours of
// the descriptors, Lowe's ratio test, one-to-one uniqueness, the online keypoint-orientation
// consistency filter ("the change in keypoint orientation ... consistent with the overall
// rotation"), and a geometric consistency check of the matched positions (RANSAC).
#pragma once

#include "siftservo/servo/types.hpp"

#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace siftservo::servo {

/// The model every match's positions must agree with in the geometric check.
enum class GeometricModel {
  kNone,        ///< no check
  kHomography,  ///< one homography: a planar taught face (every face the simulator teaches)
  kFundamental  ///< one fundamental matrix: any rigid scene (weaker: only the epipolar line)
};
const char* geometric_model_name(GeometricModel model);
/// Parses "none", "homography", "fundamental"; std::nullopt otherwise.
std::optional<GeometricModel> parse_geometric_model(const std::string& name);

struct MatcherOptions {
  /// Lowe's ratio: a match is kept when d1 < ratio * d2 (d1, d2: L2 distances to the nearest and
  /// second nearest current descriptor). 1.0 or more disables the test.
  double ratio = 0.8;
  /// A current keypoint claimed by several reference features keeps only the closest one.
  bool unique = true;
  /// Reject matches whose orientation change deviates from the overall rotation.
  bool orientation_filter = true;
  /// Largest accepted |(phi_cur - phi_ref) - rotation| [rad].
  double orientation_tolerance = 20.0 * std::numbers::pi / 180.0;
  /// Geometric check: the matches left after the orientation filter must agree with one model
  /// fitted by RANSAC (OpenCV's, with its fixed seed: deterministic). A few wrong matches that
  /// pass the ratio and orientation tests land tens of pixels from their true place; each one
  /// shifts the pair-dilation moments (eq 10, 11) by more than a degree's worth of tilt.
  GeometricModel geometric_model = GeometricModel::kHomography;
  /// Largest accepted transfer error (homography) or distance to the epipolar line in either
  /// image (fundamental) [px].
  double geometric_tolerance = 2.0;
  /// Fewer matches than this (at least 4 for a homography, 8 for a fundamental matrix): the
  /// check is skipped (MatchReport::geometry_applied false).
  int geometric_min_matches = 8;
};

/// How many matches survived each stage of one match() call.
struct MatchReport {
  int candidates = 0;         ///< reference features with a nearest neighbour
  int after_ratio = 0;        ///< ... that passed the ratio test
  int after_uniqueness = 0;   ///< ... that kept their current keypoint
  int after_orientation = 0;  ///< ... consistent with the overall rotation
  int after_geometry = 0;     ///< ... consistent with the geometric model (the final count)
  bool geometry_applied = false;  ///< the geometric check ran and found a model
  /// Overall image rotation, the robust circular mean of phi_cur - phi_ref [rad], (-pi, pi];
  /// 0 when there was nothing to estimate it from (rotation_valid false).
  double rotation = 0.0;
  bool rotation_valid = false;
};

struct MatchResult {
  std::vector<Match> matches;  ///< sorted by reference index
  MatchReport report;
};

/// Robust estimate of the common rotation among angle differences [rad]: the angle with the most
/// others within `tolerance` (a consensus vote; ties go to the smaller circular spread, then the
/// lower index), refined as the circular mean of those inliers. Unlike a trimmed mean started from
/// the plain mean, it stays correct with up to half of the angles being outliers anywhere.
/// Returns 0 for an empty input.
double estimate_rotation(std::span<const double> angle_differences, double tolerance);

/// Matches reference descriptors against current descriptors (cv::BFMatcher, NORM_L2, k = 2).
class Matcher {
 public:
  explicit Matcher(MatcherOptions options = {});

  /// Empty reference or current set gives an empty result (all counts 0). Throws
  /// std::invalid_argument when descriptor rows do not match the keypoint counts or the
  /// descriptor lengths differ. Deterministic for the same input.
  [[nodiscard]] MatchResult match(const KeypointSet& reference, const KeypointSet& current) const;

  [[nodiscard]] const MatcherOptions& options() const { return options_; }

 private:
  MatcherOptions options_;
};

}  // namespace siftservo::servo
