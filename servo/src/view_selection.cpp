#include "siftservo/servo/view_selection.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace siftservo::servo {

int verified_matches(const MatchResult& result) {
  return result.report.geometry_applied ? static_cast<int>(result.matches.size()) : 0;
}

ViewSelector::ViewSelector(const ReferenceModel& model, MatcherOptions options, int min_verified)
    : model_(model), matcher_(options), min_verified_(min_verified) {
  if (min_verified_ < 4) throw std::invalid_argument("ViewSelector: min_verified must be >= 4");
  const std::size_t n = model_.views.size();
  // Each view's nearest views: the smallest angle between the optical axes, then the nearest
  // camera centre, then the lower number.
  neighbours_.resize(n);
  for (std::size_t a = 0; a < n; ++a) {
    std::vector<int> others;
    for (std::size_t b = 0; b < n; ++b)
      if (b != a) others.push_back(static_cast<int>(b + 1));
    const Eigen::Isometry3d& A = model_.views[a].X_RV;
    auto key = [&](int view) {
      const Eigen::Isometry3d& B = model_.views[static_cast<std::size_t>(view - 1)].X_RV;
      const double cosine = std::clamp(A.linear().col(2).dot(B.linear().col(2)), -1.0, 1.0);
      return std::make_pair(-cosine, (A.translation() - B.translation()).norm());
    };
    std::stable_sort(others.begin(), others.end(), [&](int x, int y) { return key(x) < key(y); });
    if (others.size() > static_cast<std::size_t>(kNeighbours)) others.resize(kNeighbours);
    neighbours_[a] = std::move(others);
  }
  // One matrix of every view's descriptors for the vote.
  for (std::size_t k = 0; k < n; ++k) {
    const cv::Mat& d = model_.views[k].features.descriptors;
    if (d.empty() || d.rows != static_cast<int>(model_.views[k].features.size())) continue;
    if (!all_descriptors_.empty() && (d.cols != all_descriptors_.cols || d.type() != all_descriptors_.type())) {
      all_descriptors_.release();
      owner_.clear();
      break;
    }
    all_descriptors_.push_back(d);
    owner_.insert(owner_.end(), static_cast<std::size_t>(d.rows), static_cast<int>(k + 1));
  }
}

std::vector<int> ViewSelector::ranked_views(const KeypointSet& current, int skip) const {
  const int n = static_cast<int>(model_.views.size());
  std::vector<int> order;
  for (int k = 1; k <= n; ++k)
    if (k != skip) order.push_back(k);
  const bool comparable = !all_descriptors_.empty() && current.descriptors.cols == all_descriptors_.cols &&
                          current.descriptors.type() == all_descriptors_.type();
  if (static_cast<int>(order.size()) <= kRankedViews || !comparable) return order;
  // The vote: the strongest keypoints (the largest response; ties: the lower index), each for the
  // view of its nearest descriptor among all views'.
  std::vector<int> voters(current.size());
  std::iota(voters.begin(), voters.end(), 0);
  std::stable_sort(voters.begin(), voters.end(), [&](int a, int b) {
    return current.keypoints[static_cast<std::size_t>(a)].response >
           current.keypoints[static_cast<std::size_t>(b)].response;
  });
  if (voters.size() > static_cast<std::size_t>(kVoters)) voters.resize(kVoters);
  cv::Mat query(static_cast<int>(voters.size()), current.descriptors.cols, current.descriptors.type());
  for (std::size_t i = 0; i < voters.size(); ++i)
    current.descriptors.row(voters[i]).copyTo(query.row(static_cast<int>(i)));
  const std::vector<int> nearest = nearest_descriptors(query, all_descriptors_);
  std::vector<int> votes(static_cast<std::size_t>(n) + 1, 0);
  for (const int row : nearest)
    if (row >= 0 && static_cast<std::size_t>(row) < owner_.size())
      ++votes[static_cast<std::size_t>(owner_[static_cast<std::size_t>(row)])];
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return votes[static_cast<std::size_t>(a)] > votes[static_cast<std::size_t>(b)];
  });
  order.resize(kRankedViews);
  return order;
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
  const int n = static_cast<int>(model_.views.size());
  std::vector<bool> tried(static_cast<std::size_t>(n) + 1, false);
  int best = 0;
  int best_count = verified_matches(reference);
  MatchResult best_result;
  // Matches the views (1-based numbers) not tried yet; the most verified matches wins (ties: the
  // first tried).
  auto try_views = [&](const std::vector<int>& views) {
    for (const int k : views) {
      if (tried[static_cast<std::size_t>(k)]) continue;
      tried[static_cast<std::size_t>(k)] = true;
      MatchResult r = matcher_.match(model_.views[static_cast<std::size_t>(k - 1)].features, current);
      ++out.views_matched;
      const int count = verified_matches(r);
      if (count > best_count) {
        best = k;
        best_count = count;
        best_result = std::move(r);
      }
    }
    return best > 0 && best_count >= min_verified_;
  };
  const bool had_active = active_ > 0 && active_ <= n;
  // The active additional view while it still has enough (hysteresis).
  if (had_active && try_views({active_}) && best == active_) {
    out.view = active_;
    out.result = std::move(best_result);
    return out;
  }
  // Its neighbours, then the best-voted views.
  if ((had_active && try_views(neighbours_[static_cast<std::size_t>(active_ - 1)])) ||
      try_views(ranked_views(current, had_active ? active_ : 0))) {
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
