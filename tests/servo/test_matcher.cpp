// Tests of Matcher: a real image against a rotated and shifted copy, planted orientation outliers,
// the ratio test, uniqueness, empty input, and the robust rotation estimate.
#include "siftservo/servo/matcher.hpp"
#include "siftservo/servo/sift_extractor.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <numbers>

namespace siftservo::servo::test {

cv::Mat make_textured_image(int width, int height, std::uint64_t seed);  // test_sift_extractor.cpp

// n random unit-length 128-vectors (CV_32F rows), like normalized SIFT descriptors.
cv::Mat random_descriptors(int n, cv::RNG& rng) {
  cv::Mat descriptors(n, 128, CV_32F);
  rng.fill(descriptors, cv::RNG::NORMAL, 0.0, 1.0);
  for (int i = 0; i < n; ++i) cv::normalize(descriptors.row(i), descriptors.row(i));
  return descriptors;
}

namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

double wrap(double a) {
  double w = std::remainder(a, 2.0 * std::numbers::pi);
  return w <= -std::numbers::pi ? w + 2.0 * std::numbers::pi : w;
}

// A synthetic reference set and a current copy rotated in the image by `rotation`, with a little
// descriptor noise.
struct SyntheticPair {
  KeypointSet reference;
  KeypointSet current;
};

SyntheticPair make_pair(int n, double rotation, std::uint64_t seed) {
  cv::RNG rng(seed);
  SyntheticPair pair;
  pair.reference.descriptors = random_descriptors(n, rng);
  cv::Mat noise(n, 128, CV_32F);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 0.01);
  pair.current.descriptors = pair.reference.descriptors + noise;
  for (int i = 0; i < n; ++i) {
    Keypoint kp;
    kp.u = rng.uniform(-150.0, 150.0);
    kp.v = rng.uniform(-110.0, 110.0);
    kp.phi = wrap(rng.uniform(-std::numbers::pi, std::numbers::pi));
    kp.sigma = rng.uniform(1.0, 8.0);
    pair.reference.keypoints.push_back(kp);
    kp.phi = wrap(kp.phi + rotation + rng.uniform(-3.0, 3.0) * kDegree);
    pair.current.keypoints.push_back(kp);
  }
  return pair;
}

}  // namespace

TEST(Matcher, ImageMatchesItsRotatedAndShiftedCopyConsistently) {
  const Intrinsics K;
  const cv::Mat image = make_textured_image(320, 240, 21);
  const double theta = 35.0 * kDegree;
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  const cv::Point2d centre(159.5, 119.5);
  const cv::Point2d shift(12.0, -7.0);
  const cv::Mat map =
      (cv::Mat_<double>(2, 3) << c, -s, centre.x + shift.x - c * centre.x + s * centre.y, s, c,
       centre.y + shift.y - s * centre.x - c * centre.y);
  cv::Mat moved;
  cv::warpAffine(image, moved, map, image.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);

  const SiftExtractor extractor;
  const KeypointSet reference = extractor.extract(image, K);
  const KeypointSet current = extractor.extract(moved, K);
  const MatchResult result = Matcher().match(reference, current);

  EXPECT_EQ(result.report.candidates, static_cast<int>(reference.size()));
  EXPECT_LE(result.report.after_ratio, result.report.candidates);
  EXPECT_LE(result.report.after_uniqueness, result.report.after_ratio);
  EXPECT_EQ(result.report.after_orientation, static_cast<int>(result.matches.size()));
  ASSERT_GT(result.matches.size(), 60U);
  ASSERT_TRUE(result.report.rotation_valid);
  EXPECT_NEAR(wrap(result.report.rotation - theta), 0.0, 2.0 * kDegree);

  // Nearly all surviving matches agree with the known image motion; sorted by reference index.
  int geometric_inliers = 0;
  for (std::size_t k = 0; k < result.matches.size(); ++k) {
    const Match& m = result.matches[k];
    if (k > 0) {
      EXPECT_LT(result.matches[k - 1].reference, m.reference);
    }
    const Keypoint& r = reference.keypoints[static_cast<std::size_t>(m.reference)];
    const Keypoint& q = current.keypoints[static_cast<std::size_t>(m.current)];
    const double x = r.u + K.cx;
    const double y = r.v + K.cy;
    const double px = map.at<double>(0, 0) * x + map.at<double>(0, 1) * y + map.at<double>(0, 2);
    const double py = map.at<double>(1, 0) * x + map.at<double>(1, 1) * y + map.at<double>(1, 2);
    if (std::hypot(q.u + K.cx - px, q.v + K.cy - py) < 2.0) ++geometric_inliers;
    EXPECT_LE(std::abs(wrap(q.phi - r.phi - result.report.rotation)), 20.0 * kDegree);
  }
  std::printf(
      "matches: %d candidates, %d after ratio, %d unique, %d consistent, rotation %.2f deg, "
      "%d within 2 px\n",
      result.report.candidates, result.report.after_ratio, result.report.after_uniqueness,
      result.report.after_orientation, result.report.rotation / kDegree, geometric_inliers);
  EXPECT_GT(geometric_inliers, static_cast<int>(0.95 * static_cast<double>(result.matches.size())));
}

TEST(Matcher, OrientationFilterRemovesPlantedWrongMatches) {
  const double rotation = 0.5;
  SyntheticPair pair = make_pair(60, rotation, 3);
  // (i) wrong orientation on five current keypoints;
  for (const int i : {4, 11, 23, 37, 50}) {
    pair.current.keypoints[static_cast<std::size_t>(i)].phi =
        wrap(pair.current.keypoints[static_cast<std::size_t>(i)].phi + 90.0 * kDegree);
  }
  // (ii) swapped descriptors of 2 and 7 (their orientations differ by 120 deg, so each matches
  // the other's keypoint with an inconsistent orientation change).
  pair.reference.keypoints[2].phi = 0.0;
  pair.reference.keypoints[7].phi = 120.0 * kDegree;
  pair.current.keypoints[2].phi = wrap(0.0 + rotation);
  pair.current.keypoints[7].phi = wrap(120.0 * kDegree + rotation);
  cv::Mat row2 = pair.current.descriptors.row(2).clone();
  pair.current.descriptors.row(7).copyTo(pair.current.descriptors.row(2));
  row2.copyTo(pair.current.descriptors.row(7));

  const MatchResult result = Matcher().match(pair.reference, pair.current);
  EXPECT_EQ(result.report.candidates, 60);
  EXPECT_EQ(result.report.after_ratio, 60);
  EXPECT_EQ(result.report.after_uniqueness, 60);
  EXPECT_EQ(result.report.after_orientation, 53);
  EXPECT_NEAR(result.report.rotation, rotation, 1.0 * kDegree);
  for (const Match& m : result.matches) {
    EXPECT_EQ(m.reference, m.current);
    for (const int bad : {2, 4, 7, 11, 23, 37, 50}) EXPECT_NE(m.reference, bad);
  }
  // With the filter off they all come through.
  MatcherOptions off;
  off.orientation_filter = false;
  EXPECT_EQ(Matcher(off).match(pair.reference, pair.current).matches.size(), 60U);
}

TEST(Matcher, RatioTestRejectsAmbiguousAndUniquenessKeepsTheBest) {
  SyntheticPair pair = make_pair(40, 0.0, 5);
  // Current keypoint 9 gets a near twin (39 copies 9): reference 9 becomes ambiguous.
  pair.current.descriptors.row(9).copyTo(pair.current.descriptors.row(39));
  pair.current.descriptors.row(39) += 0.005F;
  // Reference 20 gets a twin 21 in the reference set: both point at current 20; the closer stays.
  pair.reference.descriptors.row(20).copyTo(pair.reference.descriptors.row(21));
  pair.reference.descriptors.row(21) += 0.01F;
  pair.current.keypoints[20].phi = pair.reference.keypoints[20].phi;
  pair.reference.keypoints[21].phi = pair.reference.keypoints[20].phi;

  const MatchResult result = Matcher().match(pair.reference, pair.current);
  EXPECT_EQ(result.report.candidates, 40);
  // Rejected by the ratio test: 9 (two equally close current twins) and 39 (its own current
  // descriptor is gone, so its two nearest are both far).
  EXPECT_EQ(result.report.after_ratio, 38);
  EXPECT_EQ(result.report.after_uniqueness, 37);
  for (const Match& m : result.matches) {
    EXPECT_NE(m.reference, 9);
    EXPECT_NE(m.reference, 21);
  }
  // Without uniqueness 21 keeps its (wrong) claim on current 20.
  MatcherOptions no_unique;
  no_unique.unique = false;
  const MatchResult loose = Matcher(no_unique).match(pair.reference, pair.current);
  EXPECT_EQ(loose.report.after_uniqueness, 38);
  // Disabling the ratio test keeps 9 as well.
  MatcherOptions no_ratio;
  no_ratio.ratio = 1.0;
  EXPECT_EQ(Matcher(no_ratio).match(pair.reference, pair.current).report.after_ratio, 40);
}

TEST(Matcher, EmptyInputGivesEmptyResult) {
  const SyntheticPair pair = make_pair(10, 0.0, 1);
  const KeypointSet empty;
  for (const MatchResult& r :
       {Matcher().match(empty, pair.current), Matcher().match(pair.reference, empty),
        Matcher().match(empty, empty)}) {
    EXPECT_TRUE(r.matches.empty());
    EXPECT_EQ(r.report.candidates, 0);
    EXPECT_FALSE(r.report.rotation_valid);
  }
}

TEST(Matcher, InconsistentInputThrows) {
  SyntheticPair pair = make_pair(10, 0.0, 1);
  pair.current.keypoints.pop_back();
  EXPECT_THROW((void)Matcher().match(pair.reference, pair.current), std::invalid_argument);
}

TEST(Matcher, EstimateRotationSurvivesManyOutliers) {
  cv::RNG rng(17);
  std::vector<double> angles;
  for (int i = 0; i < 55; ++i) angles.push_back(wrap(3.0 + rng.uniform(-0.05, 0.05)));  // near +-pi
  for (int i = 0; i < 45; ++i) angles.push_back(rng.uniform(-std::numbers::pi, std::numbers::pi));
  const double estimate = estimate_rotation(angles, 20.0 * kDegree);
  EXPECT_NEAR(wrap(estimate - 3.0), 0.0, 2.0 * kDegree);
  EXPECT_EQ(estimate_rotation({}, 0.3), 0.0);
}

}  // namespace siftservo::servo::test
