// The fast pipeline (FeatureTracker) on a print warped by known similarity transforms: SIFT frames
// and tracked frames alternate as configured, tracked features follow the true motion in
// position, orientation and scale, a lost frame is a handled state, and the output is
// deterministic.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "siftservo/servo/geometry.hpp"
#include "siftservo/servo/sift_extractor.hpp"
#include "siftservo/servo/tracker.hpp"

namespace siftservo::servo::test {

cv::Mat make_textured_image(int width, int height, std::uint64_t seed);  // test_sift_extractor.cpp

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Rotation by theta and scale s about the image centre, then a shift: the frame of step k.
cv::Matx23d motion(double theta, double s, double dx, double dy, cv::Point2d centre) {
  const double c = s * std::cos(theta);
  const double n = s * std::sin(theta);
  return {c, -n, centre.x + dx - c * centre.x + n * centre.y, n, c, centre.y + dy - n * centre.x - c * centre.y};
}

struct Sequence {
  Intrinsics K;
  cv::Mat print;
  KeypointSet reference;
  std::vector<cv::Matx23d> motions;
  std::vector<cv::Mat> frames;
};

Sequence make_sequence(int frames) {
  Sequence q;
  q.K = Intrinsics{};
  q.print = make_textured_image(320, 240, 33);
  q.reference = SiftExtractor().extract(q.print, q.K);
  const cv::Point2d centre(q.K.cx, q.K.cy);
  for (int k = 0; k < frames; ++k) {
    const cv::Matx23d m = motion(0.8 * kDeg * k, 1.0 + 0.006 * k, 0.7 * k, -0.5 * k, centre);
    cv::Mat frame;
    cv::warpAffine(q.print, frame, cv::Mat(m), q.print.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT);
    q.motions.push_back(m);
    q.frames.push_back(frame);
  }
  return q;
}

}  // namespace

TEST(FeatureTracker, TrackedFeaturesFollowTheTrueMotion) {
  const Sequence q = make_sequence(12);
  TrackerOptions o;
  o.sift_period = 4;
  FeatureTracker tracker(SiftOptions{}, MatcherOptions{}, o);
  int tracked_frames = 0;
  // The last SIFT frame's features by reference index, and its step.
  std::map<int, Keypoint> at_sift;
  std::size_t sift_step = 0;
  for (std::size_t k = 0; k < q.frames.size(); ++k) {
    const TrackedFrame f = tracker.process(q.frames[k], q.K, q.reference);
    EXPECT_EQ(f.sift, k % 4 == 0) << "frame " << k << ": " << f.source;
    ASSERT_GE(f.matched.matches.size(), 40U) << "frame " << k;
    EXPECT_LE(f.matched.matches.size(), static_cast<std::size_t>(o.max_features));
    EXPECT_TRUE(f.matched.report.geometry_applied);
    if (f.sift) {
      at_sift.clear();
      for (const Match& match : f.matched.matches)
        at_sift[match.reference] = f.current.keypoints[static_cast<std::size_t>(match.current)];
      sift_step = k;
      continue;
    }
    ++tracked_frames;
    EXPECT_EQ(f.source, "tracked");
    EXPECT_TRUE(f.current.descriptors.empty());
    // Where each reference feature truly is now, and how it turned and grew.
    const cv::Matx23d& m = q.motions[k];
    // Turned and grown since the SIFT frame (orientation and scale are carried from there).
    const double theta = 0.8 * kDeg * static_cast<double>(k - sift_step);
    const double scale = (1.0 + 0.006 * static_cast<double>(k)) / (1.0 + 0.006 * static_cast<double>(sift_step));
    int close = 0;
    for (const Match& match : f.matched.matches) {
      const Keypoint& r = q.reference.keypoints[static_cast<std::size_t>(match.reference)];
      const Keypoint& c = f.current.keypoints[static_cast<std::size_t>(match.current)];
      const double x = r.u + q.K.cx;
      const double y = r.v + q.K.cy;
      const double px = m(0, 0) * x + m(0, 1) * y + m(0, 2) - q.K.cx;
      const double py = m(1, 0) * x + m(1, 1) * y + m(1, 2) - q.K.cy;
      if (std::hypot(c.u - px, c.v - py) < 1.0) ++close;
      const Keypoint& s = at_sift.at(match.reference);
      EXPECT_NEAR(wrap_angle(c.phi - s.phi - theta), 0.0, 0.5 * kDeg);
      EXPECT_NEAR(c.sigma / s.sigma, scale, 0.005 * scale);
    }
    EXPECT_GE(close, static_cast<int>(0.97 * static_cast<double>(f.matched.matches.size()))) << "frame " << k;
  }
  EXPECT_EQ(tracked_frames, 9);
}

TEST(FeatureTracker, ALostFrameIsHandledAndTheNextOneRecovers) {
  const Sequence q = make_sequence(6);
  FeatureTracker tracker(SiftOptions{}, MatcherOptions{}, TrackerOptions{});
  ASSERT_GT(tracker.process(q.frames[0], q.K, q.reference).matched.matches.size(), 40U);
  ASSERT_EQ(tracker.process(q.frames[1], q.K, q.reference).source, "tracked");
  // Total occlusion: a flat frame. Tracking fails, the SIFT frame finds nothing to match.
  const cv::Mat blank(q.print.size(), q.print.type(), cv::Scalar::all(90));
  const TrackedFrame lost = tracker.process(blank, q.K, q.reference);
  EXPECT_TRUE(lost.sift);
  EXPECT_LT(lost.matched.matches.size(), 8U);
  // The object back: a whole-frame SIFT frame finds it again.
  const TrackedFrame back = tracker.process(q.frames[3], q.K, q.reference);
  EXPECT_TRUE(back.sift);
  EXPECT_EQ(back.source, "sift (full frame)");
  EXPECT_GT(back.matched.matches.size(), 40U);
  // A frame of the wrong size is refused with a message.
  EXPECT_THROW((void)tracker.process(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0)), q.K, q.reference), std::invalid_argument);
  TrackerOptions bad;
  bad.sift_period = 0;
  EXPECT_THROW(FeatureTracker(SiftOptions{}, MatcherOptions{}, bad), std::invalid_argument);
}

TEST(FeatureTracker, IsDeterministic) {
  const Sequence q = make_sequence(7);
  std::vector<std::vector<Keypoint>> runs[2];
  for (auto& run : runs) {
    FeatureTracker tracker(SiftOptions{}, MatcherOptions{}, TrackerOptions{});
    for (const cv::Mat& frame : q.frames) run.push_back(tracker.process(frame, q.K, q.reference).current.keypoints);
  }
  ASSERT_EQ(runs[0].size(), runs[1].size());
  for (std::size_t k = 0; k < runs[0].size(); ++k) {
    ASSERT_EQ(runs[0][k].size(), runs[1][k].size());
    for (std::size_t i = 0; i < runs[0][k].size(); ++i) {
      EXPECT_EQ(runs[0][k][i].u, runs[1][k][i].u);
      EXPECT_EQ(runs[0][k][i].phi, runs[1][k][i].phi);
      EXPECT_EQ(runs[0][k][i].sigma, runs[1][k][i].sigma);
    }
  }
}

}  // namespace siftservo::servo::test
