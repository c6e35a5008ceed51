// Tests of Matcher: a real image against a rotated and shifted copy, planted orientation outliers,
// planted position outliers (homography and fundamental-matrix checks), the ratio test,
// uniqueness, empty input, and the robust rotation estimate.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "siftservo/servo/matcher.hpp"
#include "siftservo/servo/sift_extractor.hpp"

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
  const cv::Mat map = (cv::Mat_<double>(2, 3) << c, -s, centre.x + shift.x - c * centre.x + s * centre.y, s, c,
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
  EXPECT_LE(result.report.after_orientation, result.report.after_uniqueness);
  EXPECT_LE(result.report.after_geometry, result.report.after_orientation);
  EXPECT_EQ(result.report.after_geometry, static_cast<int>(result.matches.size()));
  EXPECT_TRUE(result.report.geometry_applied);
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
      "%d geometric, %d within 2 px\n",
      result.report.candidates, result.report.after_ratio, result.report.after_uniqueness,
      result.report.after_orientation, result.report.rotation / kDegree, result.report.after_geometry,
      geometric_inliers);
  // The geometric check leaves (nearly) only matches that agree with the true image motion.
  EXPECT_GE(geometric_inliers, static_cast<int>(0.99 * static_cast<double>(result.matches.size())));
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
  // With the filter (and the geometric check) off they all come through; the geometric check
  // alone catches the swapped pair (their positions are exchanged), not the rotated five.
  MatcherOptions off;
  off.orientation_filter = false;
  off.geometric_model = GeometricModel::kNone;
  EXPECT_EQ(Matcher(off).match(pair.reference, pair.current).matches.size(), 60U);
  MatcherOptions geometry_only;
  geometry_only.orientation_filter = false;
  EXPECT_EQ(Matcher(geometry_only).match(pair.reference, pair.current).matches.size(), 58U);
}

namespace {

// Moves the current keypoints of `pair` by the homography H (reference -> current positions).
void apply_homography(SyntheticPair& pair, const cv::Matx33d& H) {
  for (std::size_t i = 0; i < pair.current.keypoints.size(); ++i) {
    const Keypoint& r = pair.reference.keypoints[i];
    const cv::Vec3d q = H * cv::Vec3d(r.u, r.v, 1.0);
    pair.current.keypoints[i].u = q[0] / q[2];
    pair.current.keypoints[i].v = q[1] / q[2];
  }
}

const std::vector<int> kPositionOutliers{3, 17, 29, 42, 55};

}  // namespace

TEST(Matcher, HomographyCheckRemovesPlantedPositionOutliers) {
  // A perspective image motion (the view of a tilted plane) with five matches displaced by 8 to
  // 40 px but orientation-consistent: only the geometric check can find them.
  SyntheticPair pair = make_pair(60, 0.2, 11);
  const cv::Matx33d H(0.93, -0.18, 6.0, 0.21, 0.95, -4.0, 4e-4, -3e-4, 1.0);
  apply_homography(pair, H);
  const double shifts[] = {8.0, 12.0, 20.0, 30.0, 40.0};
  for (std::size_t k = 0; k < kPositionOutliers.size(); ++k)
    pair.current.keypoints[static_cast<std::size_t>(kPositionOutliers[k])].v += shifts[k];

  const MatchResult result = Matcher().match(pair.reference, pair.current);
  EXPECT_EQ(result.report.after_orientation, 60);
  EXPECT_TRUE(result.report.geometry_applied);
  EXPECT_EQ(result.report.after_geometry, 55);
  ASSERT_EQ(result.matches.size(), 55U);
  for (const Match& m : result.matches)
    for (const int bad : kPositionOutliers) EXPECT_NE(m.reference, bad);

  // Sub-tolerance displacements (1.5 px < 2 px) stay.
  SyntheticPair near = make_pair(60, 0.2, 11);
  apply_homography(near, H);
  for (const int i : kPositionOutliers) near.current.keypoints[static_cast<std::size_t>(i)].u += 1.5;
  EXPECT_EQ(Matcher().match(near.reference, near.current).matches.size(), 60U);

  // Off: all 60 come through and the report says the check did not run.
  MatcherOptions off;
  off.geometric_model = GeometricModel::kNone;
  const MatchResult loose = Matcher(off).match(pair.reference, pair.current);
  EXPECT_EQ(loose.matches.size(), 60U);
  EXPECT_FALSE(loose.report.geometry_applied);
}

TEST(Matcher, FundamentalCheckKeepsNonPlanarPointsAndRemovesOffEpipolarOnes) {
  // Points at depths 0.3..0.9 m seen from two cameras 60 mm apart (with a rotation): no
  // homography explains them, one fundamental matrix does.
  SyntheticPair pair = make_pair(80, 0.0, 13);
  cv::RNG rng(5);
  const double f = 300.0;
  const cv::Matx33d R(0.9950, -0.0, 0.0998, 0.0, 1.0, 0.0, -0.0998, 0.0, 0.9950);  // 5.7 deg about y
  const cv::Vec3d t(0.06, 0.01, 0.0);
  for (std::size_t i = 0; i < pair.reference.keypoints.size(); ++i) {
    Keypoint& r = pair.reference.keypoints[i];
    const double z = rng.uniform(0.3, 0.9);
    const cv::Vec3d X(r.u / f * z, r.v / f * z, z);
    const cv::Vec3d Y = R * X + t;
    pair.current.keypoints[i].u = f * Y[0] / Y[2];
    pair.current.keypoints[i].v = f * Y[1] / Y[2];
  }
  // The epipoles lie far to the side, so a vertical shift moves a point off its line.
  for (const int i : kPositionOutliers) pair.current.keypoints[static_cast<std::size_t>(i)].v += 25.0;

  MatcherOptions fundamental;
  fundamental.geometric_model = GeometricModel::kFundamental;
  const MatchResult result = Matcher(fundamental).match(pair.reference, pair.current);
  EXPECT_TRUE(result.report.geometry_applied);
  EXPECT_EQ(result.report.after_geometry, 75);
  for (const Match& m : result.matches)
    for (const int bad : kPositionOutliers) EXPECT_NE(m.reference, bad);
  // The homography model (for planar faces) rejects much of this non-planar scene.
  EXPECT_LT(Matcher().match(pair.reference, pair.current).matches.size(), 60U);
}

TEST(Matcher, GeometricCheckIsSkippedBelowItsMinimumAndIsDeterministic) {
  SyntheticPair pair = make_pair(7, 0.0, 17);
  pair.current.keypoints[2].u += 50.0;
  const MatchResult few = Matcher().match(pair.reference, pair.current);
  EXPECT_FALSE(few.report.geometry_applied);
  EXPECT_EQ(few.matches.size(), 7U);  // 7 < geometric_min_matches = 8: nothing to vote with

  SyntheticPair many = make_pair(60, 0.3, 19);
  for (const int i : kPositionOutliers) many.current.keypoints[static_cast<std::size_t>(i)].u -= 15.0;
  const MatchResult a = Matcher().match(many.reference, many.current);
  const MatchResult b = Matcher().match(many.reference, many.current);
  ASSERT_EQ(a.matches.size(), b.matches.size());
  for (std::size_t k = 0; k < a.matches.size(); ++k) {
    EXPECT_EQ(a.matches[k].reference, b.matches[k].reference);
    EXPECT_EQ(a.matches[k].current, b.matches[k].current);
  }
  EXPECT_EQ(a.matches.size(), 55U);
}

TEST(Matcher, GeometricOptionsAreValidatedAndNamed) {
  MatcherOptions bad;
  bad.geometric_tolerance = 0.0;
  EXPECT_THROW(Matcher{bad}, std::invalid_argument);
  bad.geometric_tolerance = std::nan("");
  EXPECT_THROW(Matcher{bad}, std::invalid_argument);
  for (GeometricModel m : {GeometricModel::kNone, GeometricModel::kHomography, GeometricModel::kFundamental})
    EXPECT_EQ(parse_geometric_model(geometric_model_name(m)), m);
  EXPECT_FALSE(parse_geometric_model("affine").has_value());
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
       {Matcher().match(empty, pair.current), Matcher().match(pair.reference, empty), Matcher().match(empty, empty)}) {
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

namespace {

// The vote as it was before the sorted window: every angle against every other.
double quadratic_rotation_vote(const std::vector<double>& a, double tolerance) {
  const std::size_t n = a.size();
  std::size_t best = 0;
  int best_count = -1;
  double best_spread = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    int count = 0;
    double spread = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      const double deviation = std::abs(wrap(a[j] - a[i]));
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
  double centre = wrap(a[best]);
  for (int iteration = 0; iteration < 3; ++iteration) {
    double s = 0.0;
    double c = 0.0;
    for (const double angle : a)
      if (std::abs(wrap(angle - centre)) <= tolerance) {
        s += std::sin(angle);
        c += std::cos(angle);
      }
    if (s == 0.0 && c == 0.0) break;
    centre = wrap(std::atan2(s, c));
  }
  return centre;
}

}  // namespace

TEST(Matcher, TheSortedRotationVoteGivesTheQuadraticVotesEstimate) {
  cv::RNG rng(5);
  int cases = 0;
  for (const double rotation : {0.0, 0.3, -3.1, 3.1, 1.7}) {
    for (const int n : {1, 2, 5, 40, 300, 1500}) {
      for (const double outliers : {0.0, 0.3, 0.6}) {
        std::vector<double> a(static_cast<std::size_t>(n));
        for (double& x : a) {
          x = rng.uniform(0.0, 1.0) < outliers ? rng.uniform(-std::numbers::pi, std::numbers::pi)
                                               : wrap(rotation + rng.gaussian(0.05));
        }
        // Repeated values and exact ties too.
        if (n > 4) a[1] = a[0], a[3] = a[2];
        for (const double tolerance : {20.0 * kDegree, 5.0 * kDegree}) {
          EXPECT_EQ(estimate_rotation(a, tolerance), quadratic_rotation_vote(a, tolerance))
              << "rotation " << rotation << " n " << n << " outliers " << outliers;
          ++cases;
        }
      }
    }
  }
  EXPECT_EQ(cases, 180);
}

TEST(Matcher, APredictedSearchFindsTheBruteForceMatchesWithFarFewerComparisons) {
  const Intrinsics K;
  const cv::Mat image = make_textured_image(320, 240, 21);
  const double theta = 12.0 * kDegree;
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  const cv::Point2d centre(159.5, 119.5);
  const cv::Point2d shift(9.0, -6.0);
  const cv::Matx23d map(c, -s, centre.x + shift.x - c * centre.x + s * centre.y, s, c,
                        centre.y + shift.y - s * centre.x - c * centre.y);
  cv::Mat moved;
  cv::warpAffine(image, moved, cv::Mat(map), image.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  const SiftExtractor extractor;
  const KeypointSet reference = extractor.extract(image, K);
  const KeypointSet current = extractor.extract(moved, K);
  const Matcher matcher;
  const MatchResult exact = matcher.match(reference, current);
  ASSERT_TRUE(exact.homography.has_value());
  ASSERT_GT(exact.matches.size(), 100U);

  // The true motion in (u, v) coordinates, off by a few pixels and a degree as a prediction is.
  const double err = 1.0 * kDegree;
  Eigen::Matrix3d H;
  H << std::cos(theta + err), -std::sin(theta + err), shift.x + 4.0, std::sin(theta + err), std::cos(theta + err),
      shift.y - 3.0, 0.0, 0.0, 1.0;
  MatchPrior prior;
  prior.homography = H;
  prior.expected_matches = static_cast<int>(exact.matches.size());
  const MatchResult near = matcher.match(reference, current, prior);
  EXPECT_EQ(near.report.search, "predicted, 24 px");
  int common = 0;
  for (const Match& m : exact.matches)
    for (const Match& q : near.matches)
      if (q.reference == m.reference && q.current == m.current) ++common;
  std::printf("predicted search: %zu matches (%d of the brute force's %zu), %ld comparisons instead of %ld\n",
              near.matches.size(), common, exact.matches.size(), near.report.descriptor_comparisons,
              exact.report.descriptor_comparisons);
  EXPECT_GE(common, static_cast<int>(0.97 * static_cast<double>(exact.matches.size())));
  EXPECT_LE(near.matches.size(), exact.matches.size() + exact.matches.size() / 20);
  EXPECT_LT(near.report.descriptor_comparisons * 10, exact.report.descriptor_comparisons);
  ASSERT_TRUE(near.homography.has_value());
  EXPECT_LT((*near.homography / (*near.homography)(2, 2) - *exact.homography / (*exact.homography)(2, 2)).norm(), 0.05);

  // A prediction 80 px off: the widened search or the brute force, and still the matches.
  Eigen::Matrix3d off = H;
  off(0, 2) += 80.0;
  prior.homography = off;
  const MatchResult recovered = matcher.match(reference, current, prior);
  EXPECT_NE(recovered.report.search, "predicted, 24 px");
  EXPECT_GE(recovered.matches.size(), static_cast<std::size_t>(0.97 * static_cast<double>(exact.matches.size())));
  // A prediction that cannot be used at all.
  prior.homography = Eigen::Matrix3d::Zero();
  EXPECT_EQ(matcher.match(reference, current, prior).report.search,
            "brute force (the prior's homography is not usable)");
  // Deterministic.
  prior.homography = H;
  const MatchResult again = matcher.match(reference, current, prior);
  ASSERT_EQ(again.matches.size(), near.matches.size());
  for (std::size_t k = 0; k < near.matches.size(); ++k) {
    EXPECT_EQ(again.matches[k].reference, near.matches[k].reference);
    EXPECT_EQ(again.matches[k].current, near.matches[k].current);
  }
}

// SIFT descriptors are whole numbers 0..255 stored as floats; the matcher then compares bytes
// (exact integer sums). The same matches, distances bit for bit, as the float path (taken when one
// row is not whole: an extra far row here that never matches) and as OpenCV's brute force, with
// many exact ties (small values, duplicated rows) and a lone current keypoint.
TEST(Matcher, WholeNumberDescriptorsMatchAsTheFloatPathAndOpenCVsBruteForce) {
  cv::RNG rng(77);
  const int n = 300;
  KeypointSet reference;
  reference.descriptors = cv::Mat(n, 128, CV_32F);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 128; ++k) reference.descriptors.at<float>(i, k) = static_cast<float>(rng.uniform(0, 12));
  KeypointSet current;
  current.descriptors = reference.descriptors.clone();
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 128; ++k) {
      float& x = current.descriptors.at<float>(i, k);
      x = std::clamp(x + static_cast<float>(rng.uniform(-2, 3)), 0.0F, 255.0F);
    }
    if (i % 17 == 0 && i > 0) current.descriptors.row(i - 1).copyTo(current.descriptors.row(i));  // exact ties
    Keypoint kp;
    kp.u = rng.uniform(-150.0, 150.0);
    kp.v = rng.uniform(-110.0, 110.0);
    kp.phi = rng.uniform(-3.0, 3.0);
    kp.sigma = 2.0;
    reference.keypoints.push_back(kp);
    kp.u += rng.uniform(-1.0, 1.0);
    current.keypoints.push_back(kp);
  }
  KeypointSet with_float_row = current;
  with_float_row.descriptors.push_back(cv::Mat(1, 128, CV_32F, cv::Scalar(255.5F)));
  Keypoint far;
  far.u = 1000.0;
  with_float_row.keypoints.push_back(far);

  MatcherOptions o;
  o.unique = false;
  o.orientation_filter = false;
  o.geometric_model = GeometricModel::kNone;
  const Matcher matcher(o);
  const auto same = [](const MatchResult& a, const MatchResult& b) {
    ASSERT_EQ(a.matches.size(), b.matches.size());
    for (std::size_t k = 0; k < a.matches.size(); ++k) {
      EXPECT_EQ(a.matches[k].reference, b.matches[k].reference) << k;
      EXPECT_EQ(a.matches[k].current, b.matches[k].current) << k;
      EXPECT_EQ(a.matches[k].distance, b.matches[k].distance) << k;
    }
  };
  const MatchResult bytes = matcher.match(reference, current);
  same(bytes, matcher.match(reference, with_float_row));
  MatchPrior prior;
  prior.expected_matches = 10;
  same(matcher.match(reference, current, prior), matcher.match(reference, with_float_row, prior));

  // OpenCV's brute force and the same ratio test.
  cv::BFMatcher bf(cv::NORM_L2, false);
  std::vector<std::vector<cv::DMatch>> knn;
  bf.knnMatch(reference.descriptors, current.descriptors, knn, 2);
  MatchResult opencv;
  for (const auto& nb : knn)
    if (nb.size() == 2 && static_cast<double>(nb[0].distance) < o.ratio * static_cast<double>(nb[1].distance))
      opencv.matches.push_back(Match{nb[0].queryIdx, nb[0].trainIdx, nb[0].distance});
  same(bytes, opencv);
  EXPECT_GT(bytes.matches.size(), 100U);
  EXPECT_LT(bytes.matches.size(), static_cast<std::size_t>(n));  // the ties were rejected

  // A lone current keypoint: no second neighbour, accepted.
  KeypointSet one;
  one.descriptors = reference.descriptors.row(5).clone();
  one.keypoints.push_back(current.keypoints[5]);
  const MatchResult lone = matcher.match(reference, one);
  ASSERT_EQ(lone.matches.size(), static_cast<std::size_t>(n));
  EXPECT_EQ(lone.matches[5].distance, 0.0F);
}

// The predicted search against a direct scan: for each reference feature, the current keypoints
// within the radius of its predicted position (all of them, no grid), the two nearest descriptors
// among them (ties to the lower index) and Lowe's ratio. A feature with a lone candidate takes its
// second neighbour from the grid's cells, so it is checked only where it has none or two and more.
// Byte descriptors (with exact ties) and float ones, dense keypoints in a few clusters.
TEST(Matcher, APredictedSearchIsTheRatioTestAmongTheKeypointsWithinTheRadius) {
  for (const bool whole : {true, false}) {
    cv::RNG rng(whole ? 5 : 6);
    const int n = 400;
    KeypointSet reference;
    KeypointSet current;
    reference.descriptors = cv::Mat(n, 128, CV_32F);
    current.descriptors = cv::Mat(n, 128, CV_32F);
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k < 128; ++k) {
        const float x = static_cast<float>(rng.uniform(0, 8));
        reference.descriptors.at<float>(i, k) = whole ? x : x + 0.25F;
        current.descriptors.at<float>(i, k) = whole ? x + static_cast<float>(rng.uniform(0, 2)) : x + 0.5F;
      }
      if (i % 13 == 0 && i > 0) current.descriptors.row(i - 1).copyTo(current.descriptors.row(i));  // exact ties
      Keypoint kp;
      const double cluster = 60.0 * static_cast<double>(i % 4);
      kp.u = cluster + rng.uniform(-40.0, 40.0);
      kp.v = rng.uniform(-50.0, 50.0);
      kp.sigma = 2.0;
      reference.keypoints.push_back(kp);
      kp.u = cluster + rng.uniform(-40.0, 40.0);
      kp.v = rng.uniform(-50.0, 50.0);
      current.keypoints.push_back(kp);
    }
    MatcherOptions o;
    o.unique = false;
    o.orientation_filter = false;
    o.geometric_tolerance = 1e9;  // the homography check applied (the search needs it) but keeping every match
    o.search_accept_share = 0.0;  // the first search is kept: no widening
    const Matcher matcher(o);
    Eigen::Matrix3d H;
    const double a = 0.2;
    H << 1.1 * std::cos(a), -1.1 * std::sin(a), 7.0, 1.1 * std::sin(a), 1.1 * std::cos(a), -5.0, 0.0, 0.0, 1.0;
    MatchPrior prior;
    prior.homography = H;
    prior.expected_matches = 1;
    const MatchResult near = matcher.match(reference, current, prior);
    ASSERT_EQ(near.report.search, "predicted, 24 px");

    std::vector<int> found(n, -1);
    for (const Match& m : near.matches) found[static_cast<std::size_t>(m.reference)] = m.current;
    const double radius = o.search_radius;
    long direct_comparisons = 0;
    int checked = 0;
    int expected_matches = 0;
    for (int i = 0; i < n; ++i) {
      const Keypoint& r = reference.keypoints[static_cast<std::size_t>(i)];
      const Eigen::Vector3d q = H * Eigen::Vector3d(r.u, r.v, 1.0);
      std::vector<std::pair<double, int>> candidates;  // (squared distance in double, index)
      for (int k = 0; k < n; ++k) {
        const Keypoint& c = current.keypoints[static_cast<std::size_t>(k)];
        const double du = c.u - q.x() / q.z();
        const double dv = c.v - q.y() / q.z();
        if (du * du + dv * dv > radius * radius) continue;
        double d2 = 0.0;
        for (int j = 0; j < 128; ++j) {
          const double d = static_cast<double>(reference.descriptors.at<float>(i, j)) -
                           static_cast<double>(current.descriptors.at<float>(k, j));
          d2 += d * d;
        }
        candidates.emplace_back(d2, k);
      }
      direct_comparisons += static_cast<long>(candidates.size());
      if (candidates.size() == 1) continue;
      ++checked;
      std::sort(candidates.begin(), candidates.end());
      int expected = -1;
      if (!candidates.empty() &&
          (candidates.size() == 1 || candidates[0].first < o.ratio * o.ratio * candidates[1].first))
        expected = candidates[0].second;
      expected_matches += expected >= 0 ? 1 : 0;
      EXPECT_EQ(found[static_cast<std::size_t>(i)], expected) << "reference " << i << (whole ? " bytes" : " floats");
    }
    EXPECT_GT(checked, n / 2);
    EXPECT_GT(expected_matches, 20);
    EXPECT_GE(near.report.descriptor_comparisons, direct_comparisons);
  }
}

TEST(Matcher, SearchOptionsAreValidated) {
  MatcherOptions o;
  o.search_radius = 0.0;
  EXPECT_THROW(Matcher{o}, std::invalid_argument);
  o = {};
  o.search_widening = 0.5;
  EXPECT_THROW(Matcher{o}, std::invalid_argument);
  o = {};
  o.search_accept_share = 1.5;
  EXPECT_THROW(Matcher{o}, std::invalid_argument);
}

// nearest_descriptors: the nearest train row of each query row, over bytes for SIFT-like whole
// numbers and over floats otherwise, the same as OpenCV's brute force either way.
TEST(Matcher, NearestDescriptorsAreOpenCvsBruteForceOverBytesOrFloats) {
  cv::RNG rng(11);
  for (const bool whole : {true, false}) {
    cv::Mat train(300, 128, CV_32F), query(40, 128, CV_32F);
    rng.fill(train, cv::RNG::UNIFORM, 0.0, 255.0);
    rng.fill(query, cv::RNG::UNIFORM, 0.0, 255.0);
    if (whole) {
      train.convertTo(train, CV_8U);
      train.convertTo(train, CV_32F);
      query.convertTo(query, CV_8U);
      query.convertTo(query, CV_32F);
    }
    std::vector<cv::DMatch> expected;
    cv::BFMatcher(cv::NORM_L2, false).match(query, train, expected);
    const std::vector<int> nearest = nearest_descriptors(query, train);
    ASSERT_EQ(nearest.size(), 40U);
    for (const cv::DMatch& m : expected) EXPECT_EQ(nearest[static_cast<std::size_t>(m.queryIdx)], m.trainIdx) << whole;
  }
  EXPECT_TRUE(
      nearest_descriptors(cv::Mat(3, 64, CV_32F, cv::Scalar(1)), cv::Mat(3, 128, CV_32F, cv::Scalar(1))).empty());
  EXPECT_TRUE(nearest_descriptors(cv::Mat(), cv::Mat(3, 128, CV_32F, cv::Scalar(1))).empty());
}

}  // namespace siftservo::servo::test
