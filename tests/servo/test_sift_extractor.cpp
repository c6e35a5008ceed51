// Tests of SiftExtractor: the orientation sign convention on a rotated image, counts, determinism,
// region of interest, empty and wrong-typed input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "siftservo/servo/identification.hpp"
#include "siftservo/servo/sift_extractor.hpp"

namespace siftservo::servo::test {

// Procedurally drawn texture (gradient, rectangles, circles, lines, text) from a seeded cv::RNG,
// slightly blurred so that SIFT sees it much as a rendered image. Shared by the vision tests.
cv::Mat make_textured_image(int width, int height, std::uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat image(height, width, CV_8UC3);
  // Background: a diagonal colour gradient.
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      image.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<uchar>(60 + 80 * x / width), static_cast<uchar>(70 + 90 * y / height),
                    static_cast<uchar>(120 + 60 * (x + y) / (width + height)));
    }
  }
  const auto colour = [&] { return cv::Scalar(rng.uniform(0, 256), rng.uniform(0, 256), rng.uniform(0, 256)); };
  const int count = width * height / 1500;
  for (int i = 0; i < count; ++i) {
    const cv::Point a(rng.uniform(0, width), rng.uniform(0, height));
    switch (rng.uniform(0, 4)) {
      case 0: {
        const cv::Point b = a + cv::Point(rng.uniform(4, 40), rng.uniform(4, 40));
        cv::rectangle(image, a, b, colour(), rng.uniform(0, 2) == 0 ? cv::FILLED : 2, cv::LINE_AA);
        break;
      }
      case 1:
        cv::circle(image, a, rng.uniform(3, 20), colour(), rng.uniform(0, 2) == 0 ? cv::FILLED : 2, cv::LINE_AA);
        break;
      case 2:
        cv::line(image, a, a + cv::Point(rng.uniform(-40, 40), rng.uniform(-40, 40)), colour(), 2, cv::LINE_AA);
        break;
      default: {
        std::string text(1, static_cast<char>('A' + rng.uniform(0, 26)));
        text.append(std::to_string(rng.uniform(0, 100)));
        cv::putText(image, text, a, cv::FONT_HERSHEY_SIMPLEX, rng.uniform(0.4, 1.2), colour(), 2, cv::LINE_AA);
      }
    }
  }
  cv::GaussianBlur(image, image, cv::Size(0, 0), 0.8);
  return image;
}

namespace {

Intrinsics camera_320x240() { return Intrinsics{}; }

// Rotates the image content about the image centre by theta (radians, from +x towards +y, i.e.
// clockwise as displayed). Returns the forward 2x3 map.
cv::Mat rotate_image(const cv::Mat& image, double theta, cv::Mat& rotated) {
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  const double cx = (image.cols - 1) / 2.0;
  const double cy = (image.rows - 1) / 2.0;
  cv::Mat map = (cv::Mat_<double>(2, 3) << c, -s, cx - c * cx + s * cy, s, c, cy - s * cx - c * cy);
  cv::warpAffine(image, rotated, map, image.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
  return map;
}

double wrap(double a) {
  double w = std::remainder(a, 2.0 * std::numbers::pi);
  return w <= -std::numbers::pi ? w + 2.0 * std::numbers::pi : w;
}

struct RotationCheck {
  int pairs = 0;
  double mean = 0.0;   // circular mean of phi_rotated - phi_original
  double inliers = 0;  // share of pairs within 10 deg of theta
};

// Pairs keypoints by predicted position (within 1.5 px) and the closest descriptor among those.
RotationCheck measure_rotation(double theta) {
  const Intrinsics K = camera_320x240();
  const cv::Mat image = make_textured_image(320, 240, 7);
  cv::Mat rotated;
  const cv::Mat map = rotate_image(image, theta, rotated);
  const SiftExtractor extractor;
  const KeypointSet a = extractor.extract(image, K);
  const KeypointSet b = extractor.extract(rotated, K);
  RotationCheck check;
  double sum_sin = 0.0;
  double sum_cos = 0.0;
  int close = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double x = a.keypoints[i].u + K.cx;
    const double y = a.keypoints[i].v + K.cy;
    const double px = map.at<double>(0, 0) * x + map.at<double>(0, 1) * y + map.at<double>(0, 2);
    const double py = map.at<double>(1, 0) * x + map.at<double>(1, 1) * y + map.at<double>(1, 2);
    if (px < 20 || py < 20 || px > K.width - 20 || py > K.height - 20) continue;
    int best = -1;
    double best_distance = 1e300;
    for (std::size_t j = 0; j < b.size(); ++j) {
      if (std::hypot(b.keypoints[j].u + K.cx - px, b.keypoints[j].v + K.cy - py) > 1.5) continue;
      const double d =
          cv::norm(a.descriptors.row(static_cast<int>(i)), b.descriptors.row(static_cast<int>(j)), cv::NORM_L2);
      if (d < best_distance) {
        best_distance = d;
        best = static_cast<int>(j);
      }
    }
    if (best < 0) continue;
    const double diff = wrap(b.keypoints[static_cast<std::size_t>(best)].phi - a.keypoints[i].phi);
    sum_sin += std::sin(diff);
    sum_cos += std::cos(diff);
    if (std::abs(wrap(diff - theta)) < 10.0 * std::numbers::pi / 180.0) ++close;
    ++check.pairs;
  }
  check.mean = std::atan2(sum_sin, sum_cos);
  check.inliers = check.pairs > 0 ? static_cast<double>(close) / check.pairs : 0.0;
  return check;
}

}  // namespace

// Rotating the content by +theta from +u towards +v adds +theta to phi (types.hpp convention).
TEST(SiftExtractor, OrientationFollowsImageRotationFromUTowardsV) {
  for (const double degrees : {30.0, -50.0, 100.0}) {
    const double theta = degrees * std::numbers::pi / 180.0;
    const RotationCheck check = measure_rotation(theta);
    SCOPED_TRACE(degrees);
    EXPECT_GT(check.pairs, 50);
    EXPECT_NEAR(wrap(check.mean - theta), 0.0, 2.0 * std::numbers::pi / 180.0)
        << "mean phi change " << check.mean * 180.0 / std::numbers::pi << " deg";
    EXPECT_GT(check.inliers, 0.8);
    std::printf("rotation %.1f deg: %d pairs, mean %.3f deg, inliers %.3f\n", degrees, check.pairs,
                check.mean * 180.0 / std::numbers::pi, check.inliers);
  }
}

TEST(SiftExtractor, OutputConventions) {
  const Intrinsics K = camera_320x240();
  const KeypointSet set = SiftExtractor().extract(make_textured_image(320, 240, 3), K);
  ASSERT_GT(set.size(), 100U);
  ASSERT_EQ(set.descriptors.rows, static_cast<int>(set.size()));
  EXPECT_EQ(set.descriptors.cols, 128);
  EXPECT_EQ(set.descriptors.type(), CV_32F);
  for (const Keypoint& kp : set.keypoints) {
    EXPECT_GE(kp.u, -K.cx);
    EXPECT_LT(kp.u, K.width - K.cx);
    EXPECT_GE(kp.v, -K.cy);
    EXPECT_LT(kp.v, K.height - K.cy);
    EXPECT_GT(kp.phi, -std::numbers::pi);
    EXPECT_LE(kp.phi, std::numbers::pi);
    EXPECT_GT(kp.sigma, 0.5);
  }
  // Sorted by response, strongest first.
  for (std::size_t i = 1; i < set.size(); ++i) {
    EXPECT_GE(set.keypoints[i - 1].response, set.keypoints[i].response);
  }
}

TEST(SiftExtractor, KeypointCountAndCap) {
  const Intrinsics K = camera_320x240();
  const cv::Mat image = make_textured_image(320, 240, 11);
  const std::size_t all = SiftExtractor().extract(image, K).size();
  EXPECT_GT(all, 150U);
  EXPECT_LT(all, 3000U);
  SiftOptions capped;
  capped.max_features = 50;
  const KeypointSet few = SiftExtractor(capped).extract(image, K);
  EXPECT_EQ(few.size(), 50U);
  EXPECT_EQ(few.descriptors.rows, 50);
  // A flat image has no features.
  EXPECT_EQ(SiftExtractor().extract(cv::Mat(240, 320, CV_8UC1, cv::Scalar(128)), K).size(), 0U);
}

TEST(SiftExtractor, SameImageGivesIdenticalOutput) {
  const Intrinsics K = camera_320x240();
  const cv::Mat image = make_textured_image(320, 240, 5);
  const SiftExtractor extractor;
  const KeypointSet a = extractor.extract(image, K);
  const KeypointSet b = extractor.extract(image.clone(), K);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.keypoints[i].u, b.keypoints[i].u);
    EXPECT_EQ(a.keypoints[i].v, b.keypoints[i].v);
    EXPECT_EQ(a.keypoints[i].phi, b.keypoints[i].phi);
    EXPECT_EQ(a.keypoints[i].sigma, b.keypoints[i].sigma);
    EXPECT_EQ(a.keypoints[i].response, b.keypoints[i].response);
  }
  EXPECT_EQ(cv::norm(a.descriptors, b.descriptors, cv::NORM_INF), 0.0);
  // One thread gives the same as the default thread count.
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const KeypointSet single = extractor.extract(image, K);
  cv::setNumThreads(threads);
  ASSERT_EQ(single.size(), a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(single.keypoints[i].u, a.keypoints[i].u);
    EXPECT_EQ(single.keypoints[i].phi, a.keypoints[i].phi);
  }
  EXPECT_EQ(cv::norm(a.descriptors, single.descriptors, cv::NORM_INF), 0.0);
  // Gray input gives the same as its BGR source (converted the same way).
  cv::Mat gray;
  cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  EXPECT_EQ(extractor.extract(gray, K).size(), a.size());
}

TEST(SiftExtractor, RegionOfInterestAndMaskRestrictKeypoints) {
  const Intrinsics K = camera_320x240();
  const cv::Mat image = make_textured_image(320, 240, 9);
  SiftOptions options;
  options.region_of_interest = cv::Rect(100, 60, 120, 100);
  const KeypointSet set = SiftExtractor(options).extract(image, K);
  ASSERT_GT(set.size(), 10U);
  EXPECT_LT(set.size(), SiftExtractor().extract(image, K).size());
  for (const Keypoint& kp : set.keypoints) {
    EXPECT_GE(kp.u + K.cx, 100.0);
    EXPECT_LT(kp.u + K.cx, 220.0);
    EXPECT_GE(kp.v + K.cy, 60.0);
    EXPECT_LT(kp.v + K.cy, 160.0);
  }
  // A mask keeping only the left half, combined with the ROI: only the overlap survives.
  options.mask = cv::Mat::zeros(image.size(), CV_8UC1);
  options.mask(cv::Rect(0, 0, 160, 240)).setTo(255);
  const KeypointSet both = SiftExtractor(options).extract(image, K);
  EXPECT_GT(both.size(), 0U);
  EXPECT_LT(both.size(), set.size());
  for (const Keypoint& kp : both.keypoints) EXPECT_LT(kp.u + K.cx, 160.0);
  // A ROI outside the image gives nothing.
  options.mask = cv::Mat();
  options.region_of_interest = cv::Rect(400, 300, 10, 10);
  EXPECT_EQ(SiftExtractor(options).extract(image, K).size(), 0U);
}

TEST(SiftExtractor, EmptyImageGivesEmptyOutput) {
  const KeypointSet set = SiftExtractor().extract(cv::Mat(), camera_320x240());
  EXPECT_EQ(set.size(), 0U);
  EXPECT_EQ(set.descriptors.rows, 0);
}

TEST(SiftExtractor, WrongImageTypeThrowsNamingTheType) {
  const cv::Mat floats(240, 320, CV_32FC1, cv::Scalar(0.5));
  try {
    (void)SiftExtractor().extract(floats, camera_320x240());
    FAIL() << "no exception";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("CV_32FC1"), std::string::npos) << error.what();
  }
}

}  // namespace siftservo::servo::test

namespace siftservo::servo::test {
namespace {

// First octave 0: the half-size frame's doubled octave is the frame itself. Its keypoints are in
// the frame's pixels and octaves (none from the doubled octave, sigma above 1.7 px), they are
// found where the default detector finds its own octave >= 0 keypoints, and it is deterministic.
TEST(SiftExtractor, FirstOctaveZeroSkipsTheDoubledOctave) {
  const Intrinsics K = camera_320x240();
  const cv::Mat image = make_textured_image(320, 240, 13);
  const KeypointSet all = SiftExtractor().extract(image, K);
  SiftOptions o;
  o.first_octave = 0;
  const KeypointSet coarse = SiftExtractor(o).extract(image, K);
  ASSERT_GT(coarse.size(), 30U);
  EXPECT_LT(coarse.size(), all.size());
  int doubled = 0, found = 0;
  for (const Keypoint& k : all.keypoints)
    if (static_cast<signed char>(k.octave & 255) < 0) ++doubled;
  EXPECT_GT(doubled, 0);
  for (const Keypoint& k : coarse.keypoints) {
    EXPECT_GE(static_cast<signed char>(k.octave & 255), 0);
    EXPECT_GT(k.sigma, 1.7);
    // The nearest default keypoint of a similar scale.
    double best = 1e9;
    for (const Keypoint& a : all.keypoints)
      if (std::abs(std::log(a.sigma / k.sigma)) < 0.3) best = std::min(best, std::hypot(a.u - k.u, a.v - k.v));
    if (best < 1.5) ++found;
  }
  EXPECT_GT(found, static_cast<int>(0.6 * coarse.size())) << found << " of " << coarse.size();
  const KeypointSet again = SiftExtractor(o).extract(image, K);
  ASSERT_EQ(again.size(), coarse.size());
  for (std::size_t i = 0; i < coarse.size(); ++i) EXPECT_EQ(again.keypoints[i].u, coarse.keypoints[i].u);
  o.first_octave = 1;
  EXPECT_THROW(SiftExtractor{o}, std::invalid_argument);
}

TEST(SiftExtractor, TeachingChoosesTheFirstOctaveFromTheVerifiedFeatures) {
  KeypointSet set;
  Keypoint doubled, own;
  doubled.octave = 255;  // OpenCV's octave -1 in the low byte
  own.octave = 1 | (2 << 8);
  for (int i = 0; i < 100; ++i) set.keypoints.push_back(i < 20 ? doubled : own);
  double share = 0.0;
  EXPECT_EQ(choose_first_octave(set, 0.25, 40, &share), 0);
  EXPECT_NEAR(share, 0.2, 1e-12);
  for (int i = 20; i < 40; ++i) set.keypoints[static_cast<std::size_t>(i)] = doubled;
  EXPECT_EQ(choose_first_octave(set, 0.25, 40, &share), -1);  // 40 % from the doubled octave
  EXPECT_EQ(choose_first_octave(KeypointSet{}), -1);
  KeypointSet few;
  few.keypoints.assign(30, own);
  EXPECT_EQ(choose_first_octave(few, 0.25, 40), -1);  // too few would remain
}

}  // namespace
}  // namespace siftservo::servo::test
