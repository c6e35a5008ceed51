#include "siftservo/servo/view_selection.hpp"

#include <stdexcept>

namespace siftservo::servo {

int verified_matches(const MatchResult& result) {
  return result.report.geometry_applied ? static_cast<int>(result.matches.size()) : 0;
}

ViewSelector::ViewSelector(const ReferenceModel& model, MatcherOptions options, int min_verified)
    : model_(model), matcher_(options), min_verified_(min_verified) {
  if (min_verified_ < 4) throw std::invalid_argument("ViewSelector: min_verified must be >= 4");
}

ViewMatch ViewSelector::select(const KeypointSet& current, const MatchResult& reference) {
  ViewMatch out;
  out.result = reference;
  out.views_matched = 1;
  if (verified_matches(reference) >= min_verified_ || model_.views.empty()) {
    active_ = 0;
    return out;
  }
  // Tracked features carry no descriptors: only the reference view's matches (FeatureTracker)
  // exist for them.
  if (current.descriptors.rows != static_cast<int>(current.size())) return out;
  // The active additional view while it still has enough.
  if (active_ > 0 && static_cast<std::size_t>(active_) <= model_.views.size()) {
    MatchResult r = matcher_.match(model_.views[static_cast<std::size_t>(active_ - 1)].features, current);
    ++out.views_matched;
    if (verified_matches(r) >= min_verified_) {
      out.view = active_;
      out.result = std::move(r);
      return out;
    }
  }
  // Every additional view: the most verified matches wins (ties: the lower index).
  int best = 0;
  int best_count = verified_matches(reference);
  MatchResult best_result;
  for (std::size_t k = 0; k < model_.views.size(); ++k) {
    if (static_cast<int>(k + 1) == active_) continue;  // just tried
    MatchResult r = matcher_.match(model_.views[k].features, current);
    ++out.views_matched;
    const int count = verified_matches(r);
    if (count > best_count) {
      best = static_cast<int>(k + 1);
      best_count = count;
      best_result = std::move(r);
    }
  }
  if (best > 0 && best_count >= min_verified_) {
    active_ = best;
    out.view = best;
    out.result = std::move(best_result);
    return out;
  }
  // Nothing drives: the reference view's result (the controller holds or searches).
  active_ = 0;
  return out;
}

}  // namespace siftservo::servo
