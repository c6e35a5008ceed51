// Matching of reference features to current features (paper section II): nearest neighbours of
// the descriptors, Lowe's ratio test, one-to-one uniqueness, and the online keypoint-orientation
// consistency filter ("the change in keypoint orientation ... consistent with the overall
// rotation").
#pragma once

#include "siftservo/servo/types.hpp"

#include <numbers>
#include <span>
#include <vector>

namespace siftservo::servo {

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
};

/// How many matches survived each stage of one match() call.
struct MatchReport {
  int candidates = 0;         ///< reference features with a nearest neighbour
  int after_ratio = 0;        ///< ... that passed the ratio test
  int after_uniqueness = 0;   ///< ... that kept their current keypoint
  int after_orientation = 0;  ///< ... consistent with the overall rotation (the final count)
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
