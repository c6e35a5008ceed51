#include "siftservo/servo/matcher.hpp"
#include "siftservo/servo/geometry.hpp"

#include <opencv2/features2d.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace siftservo::servo {
namespace {

void check_set(const KeypointSet& set, const char* name) {
  if (set.descriptors.rows != static_cast<int>(set.size()) ||
      (set.descriptors.rows > 0 && set.descriptors.type() != CV_32F)) {
    std::ostringstream message;
    message << "Matcher::match: " << name << " set has " << set.size() << " keypoints but "
            << set.descriptors.rows << " descriptor rows of type "
            << cv::typeToString(set.descriptors.type()) << " (expected CV_32F, one per keypoint)";
    throw std::invalid_argument(message.str());
  }
}

}  // namespace

double estimate_rotation(std::span<const double> angle_differences, double tolerance) {
  const std::size_t n = angle_differences.size();
  if (n == 0) return 0.0;
  // Consensus vote: the angle with most neighbours within the tolerance.
  std::size_t best = 0;
  int best_count = -1;
  double best_spread = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    int count = 0;
    double spread = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      const double deviation = std::abs(wrap_angle(angle_differences[j] - angle_differences[i]));
      if (deviation <= tolerance) {
        ++count;
        spread += deviation;
      }
    }
    if (count > best_count || (count == best_count && spread < best_spread)) {
      best = i;
      best_count = count;
      best_spread = spread;
    }
  }
  // Refine: circular mean of the inliers around the winner, re-centred a few times.
  double centre = wrap_angle(angle_differences[best]);
  for (int iteration = 0; iteration < 3; ++iteration) {
    double sum_sin = 0.0;
    double sum_cos = 0.0;
    for (const double angle : angle_differences) {
      if (std::abs(wrap_angle(angle - centre)) <= tolerance) {
        sum_sin += std::sin(angle);
        sum_cos += std::cos(angle);
      }
    }
    if (sum_sin == 0.0 && sum_cos == 0.0) break;
    centre = wrap_angle(std::atan2(sum_sin, sum_cos));
  }
  return centre;
}

Matcher::Matcher(MatcherOptions options) : options_(options) {
  if (!(options_.ratio > 0.0) || !(options_.orientation_tolerance >= 0.0)) {
    std::ostringstream message;
    message << "Matcher: invalid options: ratio=" << options_.ratio
            << " orientation_tolerance=" << options_.orientation_tolerance;
    throw std::invalid_argument(message.str());
  }
}

MatchResult Matcher::match(const KeypointSet& reference, const KeypointSet& current) const {
  MatchResult result;
  if (reference.size() == 0 || current.size() == 0) return result;
  check_set(reference, "reference");
  check_set(current, "current");
  if (reference.descriptors.cols != current.descriptors.cols) {
    std::ostringstream message;
    message << "Matcher::match: descriptor lengths differ: reference " << reference.descriptors.cols
            << ", current " << current.descriptors.cols;
    throw std::invalid_argument(message.str());
  }

  // Two nearest current descriptors for each reference descriptor.
  cv::BFMatcher matcher(cv::NORM_L2, false);
  std::vector<std::vector<cv::DMatch>> knn;
  knn.clear();
  matcher.knnMatch(reference.descriptors, current.descriptors, knn, 2);

  // Ratio test (a single current keypoint has no second neighbour: accepted).
  std::vector<Match> matches;
  for (const std::vector<cv::DMatch>& neighbours : knn) {
    if (neighbours.empty()) continue;
    ++result.report.candidates;
    const cv::DMatch& first = neighbours[0];
    if (options_.ratio < 1.0 && neighbours.size() > 1 &&
        !(static_cast<double>(first.distance) <
          options_.ratio * static_cast<double>(neighbours[1].distance))) {
      continue;
    }
    matches.push_back(Match{first.queryIdx, first.trainIdx, first.distance});
  }
  result.report.after_ratio = static_cast<int>(matches.size());

  // Uniqueness: for each current keypoint keep the closest reference feature (ties: lower index).
  if (options_.unique) {
    std::vector<int> owner(current.size(), -1);
    for (std::size_t k = 0; k < matches.size(); ++k) {
      int& slot = owner[static_cast<std::size_t>(matches[k].current)];
      if (slot < 0 || matches[k].distance < matches[static_cast<std::size_t>(slot)].distance) {
        slot = static_cast<int>(k);
      }
    }
    std::vector<Match> unique;
    for (std::size_t k = 0; k < matches.size(); ++k) {
      if (owner[static_cast<std::size_t>(matches[k].current)] == static_cast<int>(k)) {
        unique.push_back(matches[k]);
      }
    }
    matches.swap(unique);
  }
  result.report.after_uniqueness = static_cast<int>(matches.size());

  // Orientation consistency: deviation from the overall rotation within the tolerance.
  if (!matches.empty()) {
    std::vector<double> differences;
    differences.reserve(matches.size());
    for (const Match& m : matches) {
      differences.push_back(
          wrap_angle(current.keypoints[static_cast<std::size_t>(m.current)].phi -
                     reference.keypoints[static_cast<std::size_t>(m.reference)].phi));
    }
    result.report.rotation = estimate_rotation(differences, options_.orientation_tolerance);
    result.report.rotation_valid = true;
    if (options_.orientation_filter) {
      std::vector<Match> consistent;
      for (std::size_t k = 0; k < matches.size(); ++k) {
        if (std::abs(wrap_angle(differences[k] - result.report.rotation)) <=
            options_.orientation_tolerance) {
          consistent.push_back(matches[k]);
        }
      }
      matches.swap(consistent);
    }
  }
  result.report.after_orientation = static_cast<int>(matches.size());

  // knnMatch answers in query order already; sort anyway to make the contract explicit.
  std::sort(matches.begin(), matches.end(),
            [](const Match& a, const Match& b) { return a.reference < b.reference; });
  result.matches = std::move(matches);
  return result;
}

}  // namespace siftservo::servo
