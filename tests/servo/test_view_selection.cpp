// View selection for large-view servoing: the reference view when it has enough verified
// matches, otherwise the additional view the frame matches best, kept while it works.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "siftservo/servo/view_selection.hpp"

namespace siftservo::servo::test {

cv::Mat random_descriptors(int n, cv::RNG& rng);  // test_matcher.cpp

namespace {

KeypointSet grid(int n, cv::RNG& rng) {
  KeypointSet set;
  set.descriptors = random_descriptors(n, rng);
  for (int i = 0; i < n; ++i)
    set.keypoints.push_back(Keypoint{-100.0 + 20.0 * (i % 10), -80.0 + 20.0 * (i / 10), 0.2, 2.0});
  return set;
}

// `source` seen again: shifted by (du, dv), the same descriptors with a little noise.
KeypointSet seen(const KeypointSet& source, double du, double dv, cv::RNG& rng) {
  KeypointSet out;
  cv::Mat noise(source.descriptors.size(), CV_32F);
  rng.fill(noise, cv::RNG::NORMAL, 0.0, 0.005);
  out.descriptors = source.descriptors + noise;
  for (Keypoint k : source.keypoints) {
    k.u += du;
    k.v += dv;
    out.keypoints.push_back(k);
  }
  return out;
}

KeypointSet concat(const KeypointSet& a, const KeypointSet& b) {
  KeypointSet out = a;
  out.keypoints.insert(out.keypoints.end(), b.keypoints.begin(), b.keypoints.end());
  cv::vconcat(a.descriptors, b.descriptors, out.descriptors);
  return out;
}

TEST(ViewSelector, ReferenceViewFirstThenTheBestAdditionalViewWithHysteresis) {
  cv::RNG rng(3);
  ReferenceModel model;
  model.z_ref = 0.13;
  model.features = grid(40, rng);
  for (int v = 0; v < 3; ++v) model.views.push_back(ReferenceView{Eigen::Isometry3d::Identity(), grid(40, rng)});
  const Matcher matcher;
  ViewSelector selector(model);

  // The frame shows the reference view's features: view 0, one matching.
  const KeypointSet ref_frame = seen(model.features, 3.0, -2.0, rng);
  ViewMatch m = selector.select(ref_frame, matcher.match(model.features, ref_frame));
  EXPECT_EQ(m.view, 0);
  EXPECT_EQ(m.views_matched, 1);
  EXPECT_GE(verified_matches(m.result), 30);

  // Only view 2's features (index 2 of model.views, view number 3): every view is tried, view 3 wins.
  const KeypointSet v3_frame = seen(model.views[2].features, -4.0, 1.0, rng);
  m = selector.select(v3_frame, matcher.match(model.features, v3_frame));
  EXPECT_EQ(m.view, 3);
  EXPECT_EQ(m.views_matched, 4);
  EXPECT_EQ(selector.active(), 3);
  EXPECT_GE(verified_matches(m.result), 30);
  // Every match indexes view 3's features.
  for (const Match& x : m.result.matches) EXPECT_LT(x.reference, 40);

  // Views 1 and 3 both in the frame: the active view 3 is kept (tried first, still enough).
  const KeypointSet both =
      concat(seen(model.views[0].features, 1.0, 1.0, rng), seen(model.views[2].features, 2.0, 0.0, rng));
  m = selector.select(both, matcher.match(model.features, both));
  EXPECT_EQ(m.view, 3);
  EXPECT_EQ(m.views_matched, 2);

  // Nothing known in the frame: the reference view's (empty) result, no active view.
  const KeypointSet unknown = grid(40, rng);
  m = selector.select(unknown, matcher.match(model.features, unknown));
  EXPECT_EQ(m.view, 0);
  EXPECT_EQ(verified_matches(m.result), 0);
  EXPECT_EQ(selector.active(), 0);

  // The reference view back in the frame wins over any additional view.
  const KeypointSet mixed = concat(seen(model.features, 0.0, 0.0, rng), seen(model.views[1].features, 0.0, 0.0, rng));
  m = selector.select(mixed, matcher.match(model.features, mixed));
  EXPECT_EQ(m.view, 0);
  EXPECT_THROW(ViewSelector(model, {}, 3), std::invalid_argument);
}

// Eight views on a ring about the face (each turned 45 deg further about the face normal, tilted
// 40 deg off it). Not every view is matched: with no active view, the vote picks the few to
// match in full; when the active view is lost, its neighbours on the ring are tried first.
TEST(ViewSelector, TheVoteAndTheActiveViewsNeighboursSpareMatchingEveryView) {
  cv::RNG rng(5);
  ReferenceModel model;
  model.z_ref = 0.13;
  model.features = grid(40, rng);
  for (int v = 0; v < 8; ++v) {
    Eigen::Isometry3d X_RV = Eigen::Isometry3d::Identity();
    X_RV.linear() = (Eigen::AngleAxisd(v * M_PI / 4.0, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(40.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()))
                        .toRotationMatrix();
    model.views.push_back(ReferenceView{X_RV, grid(40, rng)});
  }
  const Matcher matcher;
  ViewSelector selector(model);
  // View 6's features only, nothing active: the vote ranks it first; 1 + kRankedViews matched.
  const KeypointSet v6 = seen(model.views[5].features, 2.0, -1.0, rng);
  ViewMatch m = selector.select(v6, matcher.match(model.features, v6));
  EXPECT_EQ(m.view, 6);
  EXPECT_EQ(m.views_matched, 1 + ViewSelector::kRankedViews);
  EXPECT_GE(verified_matches(m.result), 30);
  // The camera moves on to view 7: view 6 fails, its neighbours (5 and 7 first) have it.
  const KeypointSet v7 = seen(model.views[6].features, -1.0, 2.0, rng);
  m = selector.select(v7, matcher.match(model.features, v7));
  EXPECT_EQ(m.view, 7);
  EXPECT_EQ(selector.active(), 7);
  EXPECT_LE(m.views_matched, 2 + ViewSelector::kNeighbours);
  // A view far round the ring from the active one: neither it nor its neighbours have the
  // frame; the vote finds view 3 (the active view, its neighbours, the best-voted at most).
  const KeypointSet v3 = seen(model.views[2].features, 0.0, 0.0, rng);
  m = selector.select(v3, matcher.match(model.features, v3));
  EXPECT_EQ(m.view, 3);
  EXPECT_LE(m.views_matched, 2 + ViewSelector::kNeighbours + ViewSelector::kRankedViews);
}

}  // namespace
TEST(ViewSelector, TrackedFeaturesWithoutDescriptorsKeepTheReferenceViewsResult) {
  cv::RNG rng(4);
  ReferenceModel model;
  model.z_ref = 0.13;
  model.features = grid(40, rng);
  model.views.push_back(ReferenceView{Eigen::Isometry3d::Identity(), grid(40, rng)});
  ViewSelector selector(model);
  KeypointSet tracked = seen(model.views[0].features, 1.0, 1.0, rng);
  tracked.descriptors.release();  // as FeatureTracker hands out tracked features
  MatchResult few;
  few.matches = {Match{0, 0, 0.0F}, Match{1, 1, 0.0F}};
  const ViewMatch m = selector.select(tracked, few);
  EXPECT_EQ(m.view, 0);
  EXPECT_EQ(m.result.matches.size(), 2U);
}

}  // namespace siftservo::servo::test
