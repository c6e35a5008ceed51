// Matching of reference features to current features (paper section II): nearest neighbours of
// the descriptors, Lowe's ratio test, one-to-one uniqueness, the online keypoint-orientation
// consistency filter ("the change in keypoint orientation ... consistent with the overall
// rotation"), and a geometric consistency check of the matched positions (RANSAC).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "siftservo/servo/types.hpp"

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
  /// Matching with a MatchPrior: the radius [px] around each reference feature's predicted
  /// position within which current keypoints are candidates (>= 1). A lone candidate is compared
  /// for Lowe's ratio with the keypoints just outside the radius.
  double search_radius = 24.0;
  /// ... widened by this factor once when the predicted search keeps too few matches, then
  /// exact brute force as the last fallback.
  double search_widening = 4.0;
  /// The predicted search is accepted when it keeps at least this share of
  /// MatchPrior::expected_matches (and at least geometric_min_matches).
  double search_accept_share = 0.6;
};

/// Where the reference features are expected in the current image, for a match() that does not
/// compare every reference descriptor with every current one.
struct MatchPrior {
  /// Homography from reference to current image coordinates (u, v relative to the principal
  /// point), e.g. the last frame's MatchResult::homography, possibly moved by the predicted
  /// camera motion.
  Eigen::Matrix3d homography = Eigen::Matrix3d::Identity();
  /// Matches the caller expects (e.g. the last frame's count): the search widens, then falls
  /// back to brute force, below MatcherOptions::search_accept_share of it.
  int expected_matches = 0;
};

/// How many matches survived each stage of one match() call.
struct MatchReport {
  int candidates = 0;             ///< reference features with a nearest neighbour
  int after_ratio = 0;            ///< ... that passed the ratio test
  int after_uniqueness = 0;       ///< ... that kept their current keypoint
  int after_orientation = 0;      ///< ... consistent with the overall rotation
  int after_geometry = 0;         ///< ... consistent with the geometric model (the final count)
  bool geometry_applied = false;  ///< the geometric check ran and found a model
  /// Overall image rotation, the robust circular mean of phi_cur - phi_ref [rad], (-pi, pi];
  /// 0 when there was nothing to estimate it from (rotation_valid false).
  double rotation = 0.0;
  bool rotation_valid = false;
  /// How the candidates were found: "brute force", or "predicted, R px" with a MatchPrior
  /// (R the radius of the search that was kept; "brute force after a predicted search" when the
  /// fallback ran).
  std::string search = "brute force";
  long descriptor_comparisons = 0;  ///< reference-current descriptor distances computed
};

struct MatchResult {
  std::vector<Match> matches;  ///< sorted by reference index
  MatchReport report;
  /// The geometric check's homography from reference to current image coordinates (u, v), when
  /// it ran with GeometricModel::kHomography and found one: the next frame's MatchPrior.
  std::optional<Eigen::Matrix3d> homography;
};

/// Robust estimate of the common rotation among angle differences [rad]: the angle with the most
/// others within `tolerance` (a consensus vote; ties go to the smaller circular spread, then the
/// lower index), refined as the circular mean of those inliers. Unlike a trimmed mean started from
/// the plain mean, it stays correct with up to half of the angles being outliers anywhere.
/// Returns 0 for an empty input. O(n log n): a sorted sliding window counts the neighbours; the
/// leading candidates are then scored exactly as above.
double estimate_rotation(std::span<const double> angle_differences, double tolerance);

/// For each row of `query`, the index of the nearest row of `train` (L2; ties: the lower index):
/// over bytes where both hold whole numbers in [0, 255] (SIFT's), else OpenCV's brute force.
/// Empty where either is empty or their widths or types differ.
[[nodiscard]] std::vector<int> nearest_descriptors(const cv::Mat& query, const cv::Mat& train);

/// Matches reference descriptors against current descriptors (cv::BFMatcher, NORM_L2, k = 2).
class Matcher {
 public:
  explicit Matcher(MatcherOptions options = {});

  /// Empty reference or current set gives an empty result (all counts 0). Throws
  /// std::invalid_argument when descriptor rows do not match the keypoint counts or the
  /// descriptor lengths differ. Deterministic for the same input.
  [[nodiscard]] MatchResult match(const KeypointSet& reference, const KeypointSet& current) const;

  /// The same stages with the candidates of each reference feature taken from around its
  /// predicted position (a grid over the current keypoints; Lowe's ratio among those
  /// candidates): time linear in the features instead of their product. Too few matches kept:
  /// the search widens once, then falls back to match() above (MatchReport::search says which).
  [[nodiscard]] MatchResult match(const KeypointSet& reference, const KeypointSet& current,
                                  const MatchPrior& prior) const;

  [[nodiscard]] const MatcherOptions& options() const { return options_; }
  /// The fewest matches a search or a tracked set must verify to count (geometric_min_matches,
  /// and at least the 4 a homography needs).
  [[nodiscard]] int min_verified() const { return std::max(options_.geometric_min_matches, 4); }

  /// The stages after the descriptors (uniqueness, orientation consistency, geometric check) on
  /// correspondences found otherwise, e.g. features tracked from a matched frame; `current` needs
  /// no descriptors. MatchReport::candidates and after_ratio are the count handed in.
  [[nodiscard]] MatchResult verify(const KeypointSet& reference, const KeypointSet& current,
                                   std::vector<Match> matches) const;

 private:
  /// The stages after the candidates: uniqueness, orientation, geometry.
  void filter(const KeypointSet& reference, const KeypointSet& current, std::vector<Match>& matches,
              MatchResult& result) const;
  /// Both sets' descriptors as bytes, converted once per match call (matcher.cpp).
  struct Bytes;
  /// match() above on the descriptors as given or as bytes.
  [[nodiscard]] MatchResult match_all(const KeypointSet& reference, const KeypointSet& current,
                                      const Bytes& bytes) const;
  [[nodiscard]] MatchResult match_near(const KeypointSet& reference, const KeypointSet& current,
                                       const Eigen::Matrix3d& homography, double radius, const Bytes& bytes) const;

  MatcherOptions options_;
};

}  // namespace siftservo::servo
