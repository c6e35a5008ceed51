// Which reference view drives the servo (large-view servoing, the paper's section VI): the
// reference (grasp) view whenever it has enough verified matches, otherwise the additional view
// the current frame matches best, kept while it has enough (hysteresis: no switching between
// additional views while the active one still works).
#pragma once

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

 private:
  const ReferenceModel& model_;
  Matcher matcher_;
  int min_verified_;
  int active_ = 0;
};

}  // namespace siftservo::servo
