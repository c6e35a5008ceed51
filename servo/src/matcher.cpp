#include "siftservo/servo/matcher.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <sstream>
#include <stdexcept>

#include "siftservo/servo/geometry.hpp"

namespace siftservo::servo {
namespace {

void check_set(const KeypointSet& set, const char* name) {
  if (set.descriptors.rows != static_cast<int>(set.size()) ||
      (set.descriptors.rows > 0 && set.descriptors.type() != CV_32F)) {
    std::ostringstream message;
    message << "Matcher::match: " << name << " set has " << set.size() << " keypoints but " << set.descriptors.rows
            << " descriptor rows of type " << cv::typeToString(set.descriptors.type())
            << " (expected CV_32F, one per keypoint)";
    throw std::invalid_argument(message.str());
  }
}

struct Inliers {
  std::vector<std::size_t> indices;
  Eigen::Matrix3d model;
};

// Indices of the matches whose positions agree with one RANSAC model, and the model; nullopt when
// no model was found (too few matches, degenerate configuration).
std::optional<Inliers> geometric_inliers(const std::vector<Match>& matches, const KeypointSet& reference,
                                         const KeypointSet& current, const MatcherOptions& options) {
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
  Inliers result;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) result.model(r, c) = M(r, c);
  std::vector<std::size_t>& inliers = result.indices;
  for (std::size_t k = 0; k < n; ++k) {
    const cv::Vec3d p(r[k].x, r[k].y, 1.0);
    const cv::Vec3d q(c[k].x, c[k].y, 1.0);
    double error = INFINITY;
    if (options.geometric_model == GeometricModel::kHomography) {
      const cv::Vec3d m = M * p;
      if (std::abs(m[2]) > 1e-12) error = std::hypot(m[0] / m[2] - q[0], m[1] / m[2] - q[1]);
    } else {
      const cv::Vec3d line_current = M * p;        // epipolar line of p in the current image
      const cv::Vec3d line_reference = M.t() * q;  // ... of q in the reference image
      const double n1 = std::hypot(line_current[0], line_current[1]);
      const double n2 = std::hypot(line_reference[0], line_reference[1]);
      if (n1 > 0.0 && n2 > 0.0)
        error = std::max(std::abs(line_current.dot(q)) / n1, std::abs(line_reference.dot(p)) / n2);
    }
    if (error <= tol) inliers.push_back(k);
  }
  return result;
}

// Squared L2 distance of two 128-float descriptors (or any length), in one fixed order: eight
// running sums (lane k takes elements k, k + 8, ...; the vectoriser maps them to SIMD registers of
// any width with the same result), added up in order at the end.
float squared_distance(const float* a, const float* b, int length) {
  constexpr int kLanes = 8;
  float lane[kLanes] = {};
  int k = 0;
  for (; k + kLanes <= length; k += kLanes) {
    for (int l = 0; l < kLanes; ++l) {
      const float d = a[k + l] - b[k + l];
      lane[l] += d * d;
    }
  }
  for (int l = 0; k < length; ++k, ++l) {
    const float d = a[k] - b[k];
    lane[l] += d * d;
  }
  float sum = 0.0F;
  for (const float x : lane) sum += x;
  return sum;
}

// SIFT descriptors as OpenCV writes them are whole numbers 0..255 stored as floats; their squared
// distances are then exact in float (at most 258 * 255^2 < 2^24, whatever the order of the sums),
// so the same sums over bytes in integers give the same numbers, several times faster. False
// (and `bytes` unusable) when some value is not such a whole number or the rows are longer.
__attribute__((target_clones("avx2", "default"))) bool as_bytes(const cv::Mat& descriptors,
                                                                std::vector<std::uint8_t>& bytes) {
  if (descriptors.type() != CV_32F || descriptors.cols > 258) return false;
  bytes.resize(descriptors.total());
  const int rows = descriptors.rows;
  const int cols = descriptors.cols;  // a local: the byte stores below may alias anything
  for (int r = 0; r < rows; ++r) {
    const float* row = descriptors.ptr<float>(r);
    std::uint8_t* out = bytes.data() + static_cast<std::size_t>(r) * static_cast<std::size_t>(cols);
    int whole = 1;  // branch-free (vectorisable); NaN fails the comparison
    for (int c = 0; c < cols; ++c) {
      const float x = row[c];
      const float clamped = x >= 0.0F ? (x <= 255.0F ? x : 255.0F) : 0.0F;
      const auto b = static_cast<std::int32_t>(clamped);
      whole &= static_cast<int>(static_cast<float>(b) == x);
      out[c] = static_cast<std::uint8_t>(b);
    }
    if (whole == 0) return false;
  }
  return true;
}

// Differences as 16-bit integers, products summed in 32 bits: the vectoriser's dot product.
// Inlined into each clone below, so that each is vectorised for its instruction set.
[[gnu::always_inline]] inline std::int32_t byte_distance(const std::uint8_t* a, const std::uint8_t* b, int length) {
  std::int32_t sum = 0;
  for (int k = 0; k < length; ++k) {
    const auto d = static_cast<std::int16_t>(static_cast<std::int16_t>(a[k]) - static_cast<std::int16_t>(b[k]));
    sum += static_cast<std::int32_t>(d) * static_cast<std::int32_t>(d);
  }
  return sum;
}

}  // namespace

const char* geometric_model_name(GeometricModel model) {
  switch (model) {
    case GeometricModel::kNone:
      return "none";
    case GeometricModel::kHomography:
      return "homography";
    case GeometricModel::kFundamental:
      return "fundamental";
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
  // Consensus vote: the angle with most neighbours within the tolerance. Exact score of one
  // candidate (count, then spread):
  const auto score = [&](std::size_t i, int& count, double& spread) {
    count = 0;
    spread = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      const double deviation = std::abs(wrap_angle(angle_differences[j] - angle_differences[i]));
      if (deviation <= tolerance) {
        ++count;
        spread += deviation;
      }
    }
  };
  // Approximate counts of every angle from a sliding window over the sorted angles (doubled
  // around the circle), then the exact score of the leading candidates: those within one of the
  // largest approximate count (rounding at the window's edge), at most kCandidates (8) of them by
  // approximate count and spread, ties by index.
  std::vector<std::pair<double, std::size_t>> sorted(n);
  for (std::size_t i = 0; i < n; ++i) sorted[i] = {wrap_angle(angle_differences[i]), i};
  std::sort(sorted.begin(), sorted.end());
  // Three copies: a[k] - 2 pi, a[k], a[k] + 2 pi, so that every window about the middle copy
  // (half-width at most pi) lies inside the array.
  std::vector<double> a(3 * n);
  for (std::size_t k = 0; k < n; ++k) {
    a[k] = sorted[k].first - 2.0 * std::numbers::pi;
    a[k + n] = sorted[k].first;
    a[k + 2 * n] = sorted[k].first + 2.0 * std::numbers::pi;
  }
  std::vector<double> prefix(3 * n + 1, 0.0);
  for (std::size_t k = 0; k < 3 * n; ++k) prefix[k + 1] = prefix[k] + a[k];
  struct Candidate {
    int count;
    double spread;
    std::size_t index;
  };
  std::vector<Candidate> approx(n);
  const double window = std::min(tolerance, std::numbers::pi);
  std::size_t lo = 0;
  std::size_t hi = n;
  for (std::size_t k = n; k < 2 * n; ++k) {
    while (a[lo] < a[k] - window) ++lo;
    if (hi < k) hi = k;
    while (hi + 1 < 3 * n && a[hi + 1] <= a[k] + window) ++hi;
    const std::size_t count = std::min<std::size_t>(hi - lo + 1, n);
    const double left = static_cast<double>(k - lo) * a[k] - (prefix[k] - prefix[lo]);
    const double right = (prefix[hi + 1] - prefix[k + 1]) - static_cast<double>(hi - k) * a[k];
    approx[k - n] = {static_cast<int>(count), left + right, sorted[k - n].second};
  }
  int top = 0;
  for (const Candidate& c : approx) top = std::max(top, c.count);
  std::vector<Candidate> leading;
  for (const Candidate& c : approx)
    if (c.count + 1 >= top) leading.push_back(c);
  constexpr std::size_t kCandidates = 8;
  if (leading.size() > kCandidates) {
    std::partial_sort(leading.begin(), leading.begin() + kCandidates, leading.end(),
                      [](const Candidate& x, const Candidate& y) {
                        if (x.count != y.count) return x.count > y.count;
                        if (x.spread != y.spread) return x.spread < y.spread;
                        return x.index < y.index;
                      });
    leading.resize(kCandidates);
  }
  std::sort(leading.begin(), leading.end(), [](const Candidate& x, const Candidate& y) { return x.index < y.index; });
  std::size_t best = leading.front().index;
  int best_count = -1;
  double best_spread = 0.0;
  for (const Candidate& c : leading) {
    int count = 0;
    double spread = 0.0;
    score(c.index, count, spread);
    if (count > best_count || (count == best_count && spread < best_spread)) {
      best = c.index;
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
  if (!(options_.ratio > 0.0) || !(options_.orientation_tolerance >= 0.0) || !(options_.geometric_tolerance > 0.0) ||
      !std::isfinite(options_.geometric_tolerance)) {
    std::ostringstream message;
    message << "Matcher: invalid options: ratio=" << options_.ratio
            << " orientation_tolerance=" << options_.orientation_tolerance
            << " geometric_tolerance=" << options_.geometric_tolerance;
    throw std::invalid_argument(message.str());
  }
  if (!(options_.search_radius >= 1.0) || !std::isfinite(options_.search_radius) ||
      !(options_.search_widening >= 1.0) || !std::isfinite(options_.search_widening) ||
      !(options_.search_accept_share >= 0.0 && options_.search_accept_share <= 1.0)) {
    std::ostringstream message;
    message << "Matcher: invalid options: search_radius=" << options_.search_radius
            << " (>= 1 px), search_widening=" << options_.search_widening
            << " (>= 1), search_accept_share=" << options_.search_accept_share << " (in [0, 1])";
    throw std::invalid_argument(message.str());
  }
}

namespace {

void check_pair(const KeypointSet& reference, const KeypointSet& current) {
  check_set(reference, "reference");
  check_set(current, "current");
  if (reference.descriptors.cols != current.descriptors.cols) {
    std::ostringstream message;
    message << "Matcher::match: descriptor lengths differ: reference " << reference.descriptors.cols << ", current "
            << current.descriptors.cols;
    throw std::invalid_argument(message.str());
  }
}

// Squared distances of one byte descriptor `a` to each of `rows` byte descriptors in `b` (the
// brute force's inner loop, vectorised for the instruction set found at run time; integer sums,
// so the same numbers on every one).
__attribute__((target_clones("avx2", "default"))) void squared_distances_bytes(const std::uint8_t* a,
                                                                               const std::uint8_t* b, int rows,
                                                                               int length, float* out) {
  for (int r = 0; r < rows; ++r)
    out[r] = static_cast<float>(
        byte_distance(a, b + static_cast<std::size_t>(r) * static_cast<std::size_t>(length), length));
}

// Squared distances of one byte descriptor `a` to the rows `rows[0..count)` of `b` (the
// predicted search's candidates, gathered first so that this loop runs without a call per pair).
__attribute__((target_clones("avx2", "default"))) void squared_distances_bytes_at(const std::uint8_t* a,
                                                                                  const std::uint8_t* b,
                                                                                  const int* rows, int count,
                                                                                  int length, float* out) {
  if (length == 128) {  // SIFT's length: the loop unrolled for it
    for (int j = 0; j < count; ++j)
      out[j] = static_cast<float>(byte_distance(a, b + static_cast<std::size_t>(rows[j]) * 128U, 128));
    return;
  }
  for (int j = 0; j < count; ++j)
    out[j] = static_cast<float>(
        byte_distance(a, b + static_cast<std::size_t>(rows[j]) * static_cast<std::size_t>(length), length));
}

// The two nearest current descriptors of each reference descriptor, as cv::BFMatcher::knnMatch
// (NORM_L2, k = 2) gives them: the distances are the same numbers (exact sums, then the float
// square root), ties keep the lower index.
std::vector<std::vector<cv::DMatch>> two_nearest_bytes(const std::vector<std::uint8_t>& reference, int reference_rows,
                                                       const std::vector<std::uint8_t>& current, int current_rows,
                                                       int length) {
  std::vector<std::vector<cv::DMatch>> knn(static_cast<std::size_t>(reference_rows));
  std::vector<float> d(static_cast<std::size_t>(current_rows));
  for (int i = 0; i < reference_rows; ++i) {
    squared_distances_bytes(reference.data() + static_cast<std::size_t>(i) * static_cast<std::size_t>(length),
                            current.data(), current_rows, length, d.data());
    int best = -1;
    int second = -1;
    for (int k = 0; k < current_rows; ++k) {
      const float x = d[static_cast<std::size_t>(k)];
      if (best < 0 || x < d[static_cast<std::size_t>(best)]) {
        second = best;
        best = k;
      } else if (second < 0 || x < d[static_cast<std::size_t>(second)]) {
        second = k;
      }
    }
    auto& out = knn[static_cast<std::size_t>(i)];
    if (best >= 0) out.emplace_back(i, best, std::sqrt(d[static_cast<std::size_t>(best)]));
    if (second >= 0) out.emplace_back(i, second, std::sqrt(d[static_cast<std::size_t>(second)]));
  }
  return knn;
}

}  // namespace

std::vector<int> nearest_descriptors(const cv::Mat& query, const cv::Mat& train) {
  if (query.empty() || train.empty() || query.cols != train.cols || query.type() != train.type()) return {};
  std::vector<int> out(static_cast<std::size_t>(query.rows), -1);
  std::vector<std::uint8_t> q, t;
  if (as_bytes(query, q) && as_bytes(train, t)) {
    std::vector<float> d(static_cast<std::size_t>(train.rows));
    for (int i = 0; i < query.rows; ++i) {
      squared_distances_bytes(q.data() + static_cast<std::size_t>(i) * static_cast<std::size_t>(query.cols), t.data(),
                              train.rows, query.cols, d.data());
      out[static_cast<std::size_t>(i)] = static_cast<int>(std::min_element(d.begin(), d.end()) - d.begin());
    }
    return out;
  }
  std::vector<cv::DMatch> nearest;
  cv::BFMatcher(cv::NORM_L2, false).match(query, train, nearest);
  for (const cv::DMatch& m : nearest)
    if (m.queryIdx >= 0 && m.queryIdx < query.rows) out[static_cast<std::size_t>(m.queryIdx)] = m.trainIdx;
  return out;
}

struct Matcher::Bytes {
  std::vector<std::uint8_t> reference;
  std::vector<std::uint8_t> current;
  bool usable = false;  // both sets are whole numbers 0..255 (as_bytes)
  Bytes(const KeypointSet& r, const KeypointSet& c)
      : usable(as_bytes(r.descriptors, reference) && as_bytes(c.descriptors, current)) {}
};

MatchResult Matcher::match(const KeypointSet& reference, const KeypointSet& current) const {
  if (reference.size() == 0 || current.size() == 0) return MatchResult{};
  check_pair(reference, current);
  return match_all(reference, current, Bytes(reference, current));
}

MatchResult Matcher::match_all(const KeypointSet& reference, const KeypointSet& current, const Bytes& bytes) const {
  MatchResult result;
  // Two nearest current descriptors for each reference descriptor: over bytes where the
  // descriptors are whole numbers (as_bytes), else OpenCV's brute force.
  std::vector<std::vector<cv::DMatch>> knn;
  if (bytes.usable) {
    knn = two_nearest_bytes(bytes.reference, reference.descriptors.rows, bytes.current, current.descriptors.rows,
                            reference.descriptors.cols);
  } else {
    cv::BFMatcher matcher(cv::NORM_L2, false);
    matcher.knnMatch(reference.descriptors, current.descriptors, knn, 2);
  }
  result.report.descriptor_comparisons = static_cast<long>(reference.size()) * static_cast<long>(current.size());

  // Ratio test (a single current keypoint has no second neighbour: accepted).
  std::vector<Match> matches;
  for (const std::vector<cv::DMatch>& neighbours : knn) {
    if (neighbours.empty()) continue;
    ++result.report.candidates;
    const cv::DMatch& first = neighbours[0];
    if (options_.ratio < 1.0 && neighbours.size() > 1 &&
        !(static_cast<double>(first.distance) < options_.ratio * static_cast<double>(neighbours[1].distance))) {
      continue;
    }
    matches.push_back(Match{first.queryIdx, first.trainIdx, first.distance});
  }
  result.report.after_ratio = static_cast<int>(matches.size());
  filter(reference, current, matches, result);
  return result;
}

MatchResult Matcher::match(const KeypointSet& reference, const KeypointSet& current, const MatchPrior& prior) const {
  if (reference.size() == 0 || current.size() == 0) return MatchResult{};
  check_pair(reference, current);
  const Bytes bytes(reference, current);
  if (!prior.homography.allFinite() || !(std::abs(prior.homography.determinant()) > 1e-12)) {
    MatchResult result = match_all(reference, current, bytes);
    result.report.search = "brute force (the prior's homography is not usable)";
    return result;
  }
  const int floor = min_verified();
  const auto enough = [&](const MatchResult& r) {
    return r.report.geometry_applied && r.report.after_geometry >= floor &&
           static_cast<double>(r.report.after_geometry) >= options_.search_accept_share * prior.expected_matches;
  };
  long comparisons = 0;
  MatchResult result = match_near(reference, current, prior.homography, options_.search_radius, bytes);
  comparisons += result.report.descriptor_comparisons;
  if (!enough(result) && options_.search_widening > 1.0) {
    MatchResult wide =
        match_near(reference, current, prior.homography, options_.search_radius * options_.search_widening, bytes);
    comparisons += wide.report.descriptor_comparisons;
    // A wider search can make the ratio test stricter: keep whichever verified more.
    if (wide.report.after_geometry >= result.report.after_geometry) result = std::move(wide);
  }
  if (!enough(result)) {
    MatchResult exact = match_all(reference, current, bytes);
    comparisons += exact.report.descriptor_comparisons;
    // The brute force is the last word unless the predicted search kept more.
    if (exact.report.after_geometry >= result.report.after_geometry) {
      result = std::move(exact);
      result.report.search = "brute force after a predicted search";
    }
  }
  result.report.descriptor_comparisons = comparisons;
  return result;
}

MatchResult Matcher::match_near(const KeypointSet& reference, const KeypointSet& current,
                                const Eigen::Matrix3d& homography, double radius, const Bytes& bytes) const {
  MatchResult result;
  char text[48];
  std::snprintf(text, sizeof text, "predicted, %.0f px", radius);
  result.report.search = text;
  // A grid of cells of the radius' size over the current keypoints.
  double min_u = INFINITY;
  double min_v = INFINITY;
  double max_u = -INFINITY;
  double max_v = -INFINITY;
  for (const Keypoint& k : current.keypoints) {
    if (!std::isfinite(k.u) || !std::isfinite(k.v)) continue;
    min_u = std::min(min_u, k.u);
    min_v = std::min(min_v, k.v);
    max_u = std::max(max_u, k.u);
    max_v = std::max(max_v, k.v);
  }
  if (!(max_u >= min_u) || !(radius > 0.0)) return result;
  // At most 1024 x 1024 cells (a radius below the keypoints' extent / 1024 gets larger cells).
  const double cell = std::max(radius, std::max(max_u - min_u, max_v - min_v) / 1024.0);
  const int columns = static_cast<int>(std::min(1024.0, std::floor((max_u - min_u) / cell)) + 1.0);
  const int rows = static_cast<int>(std::min(1024.0, std::floor((max_v - min_v) / cell)) + 1.0);
  const auto cell_of = [&](double u, double v, int& cx, int& cy) {
    cx = static_cast<int>(std::clamp(std::floor((u - min_u) / cell), 0.0, static_cast<double>(columns - 1)));
    cy = static_cast<int>(std::clamp(std::floor((v - min_v) / cell), 0.0, static_cast<double>(rows - 1)));
  };
  // Counting sort of the keypoints by cell: start[c] .. start[c + 1] in `order`.
  const std::size_t cells = static_cast<std::size_t>(columns) * static_cast<std::size_t>(rows);
  std::vector<int> start(cells + 1, 0);
  std::vector<int> cell_index(current.size(), -1);
  for (std::size_t k = 0; k < current.size(); ++k) {
    const Keypoint& p = current.keypoints[k];
    if (!std::isfinite(p.u) || !std::isfinite(p.v)) continue;
    int cx = 0;
    int cy = 0;
    cell_of(p.u, p.v, cx, cy);
    cell_index[k] = cy * columns + cx;
    ++start[static_cast<std::size_t>(cell_index[k]) + 1];
  }
  for (std::size_t c = 0; c < cells; ++c) start[c + 1] += start[c];
  std::vector<int> order(static_cast<std::size_t>(start[cells]));
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (std::size_t k = 0; k < current.size(); ++k)
      if (cell_index[k] >= 0)
        order[static_cast<std::size_t>(fill[static_cast<std::size_t>(cell_index[k])]++)] = static_cast<int>(k);
  }
  // The keypoints' positions in the same order, side by side: the radius test reads them in a row.
  std::vector<double> cell_u(order.size());
  std::vector<double> cell_v(order.size());
  for (std::size_t t = 0; t < order.size(); ++t) {
    cell_u[t] = current.keypoints[static_cast<std::size_t>(order[t])].u;
    cell_v[t] = current.keypoints[static_cast<std::size_t>(order[t])].v;
  }

  const int length = reference.descriptors.cols;
  // The distances of reference feature i to the current keypoints `rows[0..count)`.
  const auto distances = [&](std::size_t i, const int* rows, int count, float* out) {
    if (bytes.usable) {
      squared_distances_bytes_at(bytes.reference.data() + i * static_cast<std::size_t>(length), bytes.current.data(),
                                 rows, count, length, out);
      return;
    }
    const float* a = reference.descriptors.ptr<float>(static_cast<int>(i));
    for (int j = 0; j < count; ++j) out[j] = squared_distance(a, current.descriptors.ptr<float>(rows[j]), length);
  };
  const double r2 = radius * radius;
  const double ratio2 = options_.ratio * options_.ratio;
  // Each reference feature's candidates are gathered first (the keypoints within the radius),
  // then their distances computed in one call: the result does not depend on the order.
  std::vector<int> inside(order.size());
  std::vector<int> outside(order.size());
  std::vector<float> distance(order.size());
  std::vector<Match> matches;
  for (std::size_t i = 0; i < reference.size(); ++i) {
    const Keypoint& r = reference.keypoints[i];
    const Eigen::Vector3d q = homography * Eigen::Vector3d(r.u, r.v, 1.0);
    if (!(q.z() > 1e-9) && !(q.z() < -1e-9)) continue;
    const double pu = q.x() / q.z();
    const double pv = q.y() / q.z();
    if (!std::isfinite(pu) || !std::isfinite(pv) || pu < min_u - radius || pu > max_u + radius || pv < min_v - radius ||
        pv > max_v + radius)
      continue;
    int cx0 = 0;
    int cy0 = 0;
    int cx1 = 0;
    int cy1 = 0;
    cell_of(pu - radius, pv - radius, cx0, cy0);
    cell_of(pu + radius, pv + radius, cx1, cy1);
    int count = 0;
    for (int cy = cy0; cy <= cy1; ++cy) {
      const std::size_t row = static_cast<std::size_t>(cy) * static_cast<std::size_t>(columns);
      const int t0 = start[row + static_cast<std::size_t>(cx0)];
      const int t1 = start[row + static_cast<std::size_t>(cx1) + 1];  // the cells cx0..cx1 lie side by side
      for (int t = t0; t < t1; ++t) {
        const double du = cell_u[static_cast<std::size_t>(t)] - pu;
        const double dv = cell_v[static_cast<std::size_t>(t)] - pv;
        inside[static_cast<std::size_t>(count)] = order[static_cast<std::size_t>(t)];
        count += static_cast<int>(du * du + dv * dv <= r2);
      }
    }
    distances(i, inside.data(), count, distance.data());
    float best = INFINITY;
    float second = INFINITY;
    int best_index = -1;
    for (int j = 0; j < count; ++j) {
      const float d = distance[static_cast<std::size_t>(j)];
      const int k = inside[static_cast<std::size_t>(j)];
      // Ties go to the lower current index, as in the brute force.
      if (d < best || (d == best && k < best_index)) {
        second = best;
        best = d;
        best_index = k;
      } else if (d < second) {
        second = d;
      }
    }
    int seen = count;
    if (count == 1 && options_.ratio < 1.0) {
      // A lone candidate: its second neighbour for the ratio test is the nearest descriptor among
      // the keypoints of the same cells outside the radius (a twin nearby still rejects it).
      int others = 0;
      for (int cy = cy0; cy <= cy1; ++cy) {
        const std::size_t row = static_cast<std::size_t>(cy) * static_cast<std::size_t>(columns);
        const int t0 = start[row + static_cast<std::size_t>(cx0)];
        const int t1 = start[row + static_cast<std::size_t>(cx1) + 1];
        for (int t = t0; t < t1; ++t) {
          const double du = cell_u[static_cast<std::size_t>(t)] - pu;
          const double dv = cell_v[static_cast<std::size_t>(t)] - pv;
          outside[static_cast<std::size_t>(others)] = order[static_cast<std::size_t>(t)];
          others += static_cast<int>(du * du + dv * dv > r2);
        }
      }
      distances(i, outside.data(), others, distance.data());
      for (int j = 0; j < others; ++j) second = std::min(second, distance[static_cast<std::size_t>(j)]);
      seen += others;
    }
    result.report.descriptor_comparisons += seen;
    if (best_index < 0) continue;
    ++result.report.candidates;
    if (options_.ratio < 1.0 && seen > 1 && !(static_cast<double>(best) < ratio2 * static_cast<double>(second)))
      continue;
    matches.push_back(Match{static_cast<int>(i), best_index, std::sqrt(best)});
  }
  result.report.after_ratio = static_cast<int>(matches.size());
  filter(reference, current, matches, result);
  return result;
}

MatchResult Matcher::verify(const KeypointSet& reference, const KeypointSet& current,
                            std::vector<Match> matches) const {
  MatchResult result;
  result.report.search = "given";
  std::erase_if(matches, [&](const Match& m) {
    return m.reference < 0 || m.current < 0 || static_cast<std::size_t>(m.reference) >= reference.size() ||
           static_cast<std::size_t>(m.current) >= current.size();
  });
  result.report.candidates = static_cast<int>(matches.size());
  result.report.after_ratio = result.report.candidates;
  filter(reference, current, matches, result);
  return result;
}

void Matcher::filter(const KeypointSet& reference, const KeypointSet& current, std::vector<Match>& matches,
                     MatchResult& result) const {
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
      differences.push_back(wrap_angle(current.keypoints[static_cast<std::size_t>(m.current)].phi -
                                       reference.keypoints[static_cast<std::size_t>(m.reference)].phi));
    }
    result.report.rotation = estimate_rotation(differences, options_.orientation_tolerance);
    result.report.rotation_valid = true;
    if (options_.orientation_filter) {
      std::vector<Match> consistent;
      for (std::size_t k = 0; k < matches.size(); ++k) {
        if (std::abs(wrap_angle(differences[k] - result.report.rotation)) <= options_.orientation_tolerance) {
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
      consistent.reserve(inliers->indices.size());
      for (const std::size_t k : inliers->indices) consistent.push_back(matches[k]);
      matches.swap(consistent);
      result.report.geometry_applied = true;
      if (options_.geometric_model == GeometricModel::kHomography) result.homography = inliers->model;
    }
  }
  result.report.after_geometry = static_cast<int>(matches.size());

  // Both searches answer in reference order already; sort anyway to make the contract explicit.
  std::sort(matches.begin(), matches.end(), [](const Match& a, const Match& b) { return a.reference < b.reference; });
  result.matches = std::move(matches);
}

}  // namespace siftservo::servo
