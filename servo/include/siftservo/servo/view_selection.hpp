// Which reference view drives the servo (large-view servoing, the paper's section VI): the
// reference (grasp) view whenever it has enough verified matches, otherwise the additional view
// the current frame matches best, kept while it has enough (hysteresis: no switching between
// additional views while the active one still works).
//
// The views are not all matched on every frame. When the active view no longer has enough, its
// nearest views (by the angle between their optical axes) are tried first: the camera moves
// smoothly over the rings. Otherwise the views are ranked by a vote (each of the frame's strongest
// keypoints votes for the view of its nearest descriptor among all views' descriptors, one
// matrix) and only the best-voted few are matched in full.
#pragma once
#include <vector>

#include "siftservo/servo/matcher.hpp"
#include "siftservo/servo/reference_model.hpp"

namespace siftservo::servo {

struct ViewMatch {
  int view = 0;           ///< 0: the reference view; k >= 1: model.views[k - 1]
  MatchResult result;     ///< matches of that view's features (their indices) to the current frame
  int views_matched = 0;  ///< how many views were matched this frame
};

/// Verified matches of one result: the final count when the geometric check ran, else 0.
int verified_matches(const MatchResult& result);

class ViewSelector {
 public:
  /// min_verified: verified matches a view needs to drive (the reference view and the active
  /// additional view alike). The model must outlive the selector.
  ViewSelector(const ReferenceModel& model, MatcherOptions options = {}, int min_verified = 12);

  /// `reference`: the current frame already matched against the reference view's features.
  /// A `current` without descriptors (features tracked by FeatureTracker) gets `reference` back.
  [[nodiscard]] ViewMatch select(const KeypointSet& current, const MatchResult& reference);
  void reset() { active_ = 0; }
  [[nodiscard]] int active() const { return active_; }

  /// Views tried first when the active view fails (its nearest by optical axis), and how many of
  /// the best-voted views are matched in full otherwise; with at most kRankedViews views, all.
  static constexpr int kNeighbours = 4;
  static constexpr int kRankedViews = 4;
  /// The frame's strongest keypoints that vote.
  static constexpr int kVoters = 100;

 private:
  /// Additional views (1-based numbers) in the order to match them this frame, without `skip`.
  [[nodiscard]] std::vector<int> ranked_views(const KeypointSet& current, int skip) const;

  const ReferenceModel& model_;
  Matcher matcher_;
  int min_verified_;
  int active_ = 0;
  std::vector<std::vector<int>> neighbours_;  ///< per view (0-based), the nearest views' numbers
  cv::Mat all_descriptors_;                   ///< every view's descriptors, view after view
  std::vector<int> owner_;                    ///< the view number of each row
};

}  // namespace siftservo::servo
