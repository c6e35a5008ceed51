#include "siftservo/servo/matcher.hpp"
#include "siftservo/servo/geometry.hpp"

#include <opencv2/calib3d.hpp>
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

// Indices of the matches whose positions agree with one RANSAC model; nullopt when no model was
// found (too few matches, degenerate configuration).
std::optional<std::vector<std::size_t>> geometric_inliers(const std::vector<Match>& matches,
                                                          const KeypointSet& reference,
                                                          const KeypointSet& current,
                                                          const MatcherOptions& options) {
  const std::size_t minimum = options.geometric_model == GeometricModel::kHomography ? 4 : 8;
  const std::size_t n = matches.size();
  if (n < std::max<std::size_t>(minimum, static_cast<std::size_t>(std::max(options.geometric_min_matches, 0))))
    return std::nullopt;
  std::vector<cv::Point2d> r(n);
  std::vector<cv::Point2d> c(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Keypoint& a = reference.keypoints[static_cast<std::size_t>(matches[k].reference)];
    const Keypoint& b = current.keypoints[static_cast<std::size_t>(matches[k].current)];
    r[k] = cv::Point2d(a.u, a.v);
    c[k] = cv::Point2d(b.u, b.v);
  }
  const double tol = options.geometric_tolerance;
  cv::Mat model;
  try {
    if (options.geometric_model == GeometricModel::kHomography)
      model = cv::findHomography(r, c, cv::RANSAC, tol, cv::noArray(), 2000, 0.995);
    else
      model = cv::findFundamentalMat(r, c, cv::FM_RANSAC, tol, 0.995, 2000, cv::noArray());
  } catch (const cv::Exception&) {
    return std::nullopt;  // degenerate input (e.g. all points equal)
  }
  if (model.rows != 3 || model.cols != 3) return std::nullopt;
  cv::Matx33d M;
  model.convertTo(cv::Mat(3, 3, CV_64F, M.val), CV_64F);
  if (!std::isfinite(M(0, 0) + M(0, 1) + M(0, 2) + M(1, 0) + M(1, 1) + M(1, 2) + M(2, 0) + M(2, 1) + M(2, 2)))
    return std::nullopt;
  // The inliers of the final (refined) model: transfer error for the homography, the larger of
  // the two distances to the epipolar lines for the fundamental matrix.
  std::vector<std::size_t> inliers;
  for (std::size_t k = 0; k < n; ++k) {
    const cv::Vec3d p(r[k].x, r[k].y, 1.0);
    const cv::Vec3d q(c[k].x, c[k].y, 1.0);
    double error = INFINITY;
    if (options.geometric_model == GeometricModel::kHomography) {
      const cv::Vec3d m = M * p;
      if (std::abs(m[2]) > 1e-12) error = std::hypot(m[0] / m[2] - q[0], m[1] / m[2] - q[1]);
    } else {
      const cv::Vec3d line_current = M * p;          // epipolar line of p in the current image
      const cv::Vec3d line_reference = M.t() * q;    // ... of q in the reference image
      const double n1 = std::hypot(line_current[0], line_current[1]);
      const double n2 = std::hypot(line_reference[0], line_reference[1]);
      if (n1 > 0.0 && n2 > 0.0)
        error = std::max(std::abs(line_current.dot(q)) / n1, std::abs(line_reference.dot(p)) / n2);
    }
    if (error <= tol) inliers.push_back(k);
  }
  return inliers;
}

}  // namespace

const char* geometric_model_name(GeometricModel model) {
  switch (model) {
    case GeometricModel::kNone: return "none";
    case GeometricModel::kHomography: return "homography";
    case GeometricModel::kFundamental: return "fundamental";
  }
  return "unknown";
}

std::optional<GeometricModel> parse_geometric_model(const std::string& name) {
  for (GeometricModel m : {GeometricModel::kNone, GeometricModel::kHomography, GeometricModel::kFundamental})
    if (name == geometric_model_name(m)) return m;
  return std::nullopt;
}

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
  if (!(options_.ratio > 0.0) || !(options_.orientation_tolerance >= 0.0) ||
      !(options_.geometric_tolerance > 0.0) || !std::isfinite(options_.geometric_tolerance)) {
    std::ostringstream message;
    message << "Matcher: invalid options: ratio=" << options_.ratio
            << " orientation_tolerance=" << options_.orientation_tolerance
            << " geometric_tolerance=" << options_.geometric_tolerance;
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

  // Geometric consistency of the positions.
  if (options_.geometric_model != GeometricModel::kNone) {
    if (const auto inliers = geometric_inliers(matches, reference, current, options_)) {
      std::vector<Match> consistent;
      consistent.reserve(inliers->size());
      for (const std::size_t k : *inliers) consistent.push_back(matches[k]);
      matches.swap(consistent);
      result.report.geometry_applied = true;
    }
  }
  result.report.after_geometry = static_cast<int>(matches.size());

  // knnMatch answers in query order already; sort anyway to make the contract explicit.
  std::sort(matches.begin(), matches.end(),
            [](const Match& a, const Match& b) { return a.reference < b.reference; });
  result.matches = std::move(matches);
  return result;
}

}  // namespace siftservo::servo
