// Tests of the automatic feature identification (paper section II) on a synthetic planar scene
// seen from a reference camera and eight verification cameras at known poses, with planted
// ambiguous pairs, wrong matches off the epipolar line and wrong orientations; and once with real
// SIFT on a textured plane rendered by warpPerspective.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "siftservo/servo/identification.hpp"
#include "siftservo/servo/matcher.hpp"

namespace siftservo::servo::test {

cv::Mat make_textured_image(int width, int height, std::uint64_t seed);  // test_sift_extractor.cpp
cv::Mat random_descriptors(int n, cv::RNG& rng);                         // test_matcher.cpp

namespace {

constexpr double kDegree = std::numbers::pi / 180.0;
constexpr double kZRef = 0.13;  // [m]

Intrinsics camera() { return Intrinsics{300.0, 300.0, 160.0, 120.0, 320, 240}; }

Eigen::Matrix3d rot(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

// Eight poses X_RV looking at the plane centre O = (0, 0, z_ref) from ~z_ref away: tilts up to
// 25 deg about axes in the image plane (tens of mm of translation) plus a roll about the axis.
std::vector<Eigen::Isometry3d> verification_poses() {
  const double tilt[8] = {10, 25, 18, 22, 15, 25, 12, 20};
  const double azimuth[8] = {0, 45, 90, 135, 180, 225, 270, 315};
  const double roll[8] = {5, -20, 25, 0, -10, 15, -25, 8};
  const Eigen::Vector3d centre(0.0, 0.0, kZRef);
  std::vector<Eigen::Isometry3d> poses;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d axis(std::cos(azimuth[k] * kDegree), std::sin(azimuth[k] * kDegree), 0.0);
    const Eigen::Matrix3d R_RV = rot(axis, tilt[k] * kDegree) * rot(Eigen::Vector3d::UnitZ(), roll[k] * kDegree);
    Eigen::Isometry3d X_RV = Eigen::Isometry3d::Identity();
    X_RV.linear() = R_RV;
    X_RV.translation() = centre - (kZRef + 0.01 * (k % 3)) * (R_RV * Eigen::Vector3d::UnitZ());
    poses.push_back(X_RV);
  }
  return poses;
}

Eigen::Vector2d project(const Eigen::Isometry3d& X_RV, const Eigen::Vector3d& P_R, const Intrinsics& K) {
  const Eigen::Vector3d P_V = X_RV.inverse() * P_R;
  return {K.fx * P_V.x() / P_V.z() + K.cx, K.fy * P_V.y() / P_V.z() + K.cy};
}

// The planar scene: points on z = z_ref with an in-plane orientation direction each.
struct Scene {
  std::vector<Eigen::Vector3d> points;      // reference frame [m]
  std::vector<Eigen::Vector3d> directions;  // unit, in the plane
  KeypointSet reference;
  std::vector<VerificationView> views;
};

Keypoint observe(const Eigen::Isometry3d& X_RV, const Eigen::Vector3d& P, const Eigen::Vector3d& d,
                 const Intrinsics& K) {
  const Eigen::Vector2d x = project(X_RV, P, K);
  const Eigen::Vector2d x2 = project(X_RV, P + 1e-4 * d, K);
  Keypoint kp;
  kp.u = x.x() - K.cx;
  kp.v = x.y() - K.cy;
  kp.phi = std::atan2(x2.y() - x.y(), x2.x() - x.x());
  kp.sigma = 2.0;
  return kp;
}

// `relief` > 0: the points' depths spread uniformly over kZRef * (1 +- relief) (a non-planar object).
Scene make_scene(int n, std::uint64_t seed, double relief = 0.0) {
  const Intrinsics K = camera();
  cv::RNG rng(seed);
  Scene scene;
  scene.reference.descriptors = random_descriptors(n, rng);
  for (int i = 0; i < n; ++i) {
    const double x = rng.uniform(70.0, 250.0);
    const double y = rng.uniform(55.0, 185.0);
    const double z = relief > 0.0 ? kZRef * (1.0 + rng.uniform(-relief, relief)) : kZRef;
    scene.points.emplace_back((x - K.cx) / K.fx * z, (y - K.cy) / K.fy * z, z);
    const double a = rng.uniform(-std::numbers::pi, std::numbers::pi);
    scene.directions.emplace_back(std::cos(a), std::sin(a), 0.0);
    scene.reference.keypoints.push_back(
        observe(Eigen::Isometry3d::Identity(), scene.points.back(), scene.directions.back(), K));
  }
  for (const Eigen::Isometry3d& X_RV : verification_poses()) {
    VerificationView view;
    view.X_RV = X_RV;
    cv::Mat noise(n, 128, CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 0.02);
    cv::Mat descriptors = scene.reference.descriptors + noise;
    for (int i = 0; i < n; ++i) {
      Keypoint kp =
          observe(X_RV, scene.points[static_cast<std::size_t>(i)], scene.directions[static_cast<std::size_t>(i)], K);
      kp.u += rng.uniform(-0.2, 0.2);
      kp.v += rng.uniform(-0.2, 0.2);
      view.keypoints.keypoints.push_back(kp);
    }
    // Distractors: unrelated keypoints.
    const cv::Mat extra = random_descriptors(20, rng);
    for (int i = 0; i < 20; ++i) {
      Keypoint kp;
      kp.u = rng.uniform(-150.0, 150.0);
      kp.v = rng.uniform(-110.0, 110.0);
      kp.phi = rng.uniform(-3.0, 3.0);
      view.keypoints.keypoints.push_back(kp);
    }
    cv::vconcat(descriptors, extra, view.keypoints.descriptors);
    scene.views.push_back(view);
  }
  return scene;
}

// Moves feature i in view k by `offset` px perpendicular to its epipolar line, the line being
// found independently as the projection of two points on the reference ray.
void move_off_epipolar_line(Scene& scene, int i, int k, double offset) {
  const Intrinsics K = camera();
  VerificationView& view = scene.views[static_cast<std::size_t>(k)];
  const Eigen::Vector3d& P = scene.points[static_cast<std::size_t>(i)];
  const Eigen::Vector2d a = project(view.X_RV, P, K);
  const Eigen::Vector2d b = project(view.X_RV, 1.5 * P, K);
  const Eigen::Vector2d along = (b - a).normalized();
  const Eigen::Vector2d normal(-along.y(), along.x());
  Keypoint& kp = view.keypoints.keypoints[static_cast<std::size_t>(i)];
  kp.u = a.x() + offset * normal.x() - K.cx;
  kp.v = a.y() + offset * normal.y() - K.cy;
}

}  // namespace

TEST(Identification, SyntheticSceneIsVisibleInAllViews) {
  const Scene scene = make_scene(60, 1);
  const Intrinsics K = camera();
  for (const VerificationView& view : scene.views) {
    for (std::size_t i = 0; i < 60; ++i) {
      const Keypoint& kp = view.keypoints.keypoints[i];
      ASSERT_GT(kp.u + K.cx, 0.0);
      ASSERT_LT(kp.u + K.cx, 320.0);
      ASSERT_GT(kp.v + K.cy, 0.0);
      ASSERT_LT(kp.v + K.cy, 240.0);
    }
  }
}

TEST(Identification, EpipolarDistanceAgreesWithProjectedRay) {
  const Intrinsics K = camera();
  Scene scene = make_scene(10, 2);
  for (std::size_t k = 0; k < scene.views.size(); ++k) {
    const Eigen::Isometry3d& X_RV = scene.views[k].X_RV;
    for (std::size_t i = 0; i < 10; ++i) {
      const Eigen::Vector2d x_R(scene.reference.keypoints[i].u + K.cx, scene.reference.keypoints[i].v + K.cy);
      // Any point of the reference ray projects onto the epipolar line.
      for (const double depth : {0.5, 1.0, 3.0}) {
        const Eigen::Vector2d x_V = project(X_RV, depth * scene.points[i], K);
        EXPECT_NEAR(epipolar_distance(x_R, x_V, X_RV, K), 0.0, 1e-8);
      }
    }
    move_off_epipolar_line(scene, 3, static_cast<int>(k), 7.5);
    const Keypoint& kp = scene.views[k].keypoints.keypoints[3];
    EXPECT_NEAR(epipolar_distance({scene.reference.keypoints[3].u + K.cx, scene.reference.keypoints[3].v + K.cy},
                                  {kp.u + K.cx, kp.v + K.cy}, X_RV, K),
                7.5, 1e-6);
  }
  // Pure rotation: distance to the point predicted by K R K^-1.
  Eigen::Isometry3d rotation_only = Eigen::Isometry3d::Identity();
  rotation_only.linear() = rot(Eigen::Vector3d(1, 2, 0), 10 * kDegree);
  const Eigen::Vector3d P(0.01, -0.02, 0.13);
  const Eigen::Vector2d x_R = project(Eigen::Isometry3d::Identity(), P, K);
  const Eigen::Vector2d x_V = project(rotation_only, P, K);
  EXPECT_NEAR(epipolar_distance(x_R, x_V, rotation_only, K), 0.0, 1e-8);
  EXPECT_NEAR(epipolar_distance(x_R, x_V + Eigen::Vector2d(3.0, 4.0), rotation_only, K), 5.0, 1e-8);
}

TEST(Identification, PlantedFaultsAreRejectedAtTheirStage) {
  Scene scene = make_scene(60, 3);
  // (i) two ambiguous pairs in the reference image: 4~5, 30~31.
  for (const auto& [a, b] : {std::pair{4, 5}, std::pair{30, 31}}) {
    scene.reference.descriptors.row(a).copyTo(scene.reference.descriptors.row(b));
    scene.reference.descriptors.row(b) += 0.001F;
  }
  // (ii) wrong positions (the descriptor found off the epipolar line): feature 10 in views 1-3
  // (passes 5 of 8: dropped), feature 20 in view 5 (passes 7 of 8: kept).
  for (const int k : {1, 2, 3}) move_off_epipolar_line(scene, 10, k, 15.0);
  move_off_epipolar_line(scene, 20, 5, -9.0);
  // (iii) wrong orientations: feature 40 in views 0-2 (dropped), feature 45 in view 7 (kept).
  for (const int k : {0, 1, 2}) scene.views[static_cast<std::size_t>(k)].keypoints.keypoints[40].phi += 1.6;
  scene.views[7].keypoints.keypoints[45].phi -= 1.2;

  const ReferenceModel model = identify_features(scene.reference, camera(), kZRef, scene.views);
  const IdentificationReport& report = model.report;
  EXPECT_EQ(report.candidates, 60);
  EXPECT_EQ(report.after_ambiguity, 56);
  ASSERT_EQ(report.views.size(), 8U);
  const int orientation[8] = {1, 1, 1, 0, 0, 0, 0, 1};
  const int epipolar[8] = {0, 1, 1, 1, 0, 1, 0, 0};
  for (std::size_t k = 0; k < 8; ++k) {
    SCOPED_TRACE(k);
    EXPECT_EQ(report.views[k].matched, 56);
    EXPECT_EQ(report.views[k].rejected_orientation, orientation[k]);
    EXPECT_EQ(report.views[k].rejected_epipolar, epipolar[k]);
    EXPECT_EQ(report.views[k].passed, 56 - orientation[k] - epipolar[k]);
  }
  EXPECT_EQ(report.after_verification, 54);
  ASSERT_EQ(model.features.size(), 54U);
  ASSERT_EQ(model.stats.size(), 54U);
  EXPECT_EQ(model.features.descriptors.rows, 54);
  EXPECT_EQ(model.z_ref, kZRef);

  // Reference order, the right rows, the right stats.
  for (std::size_t k = 0; k < model.stats.size(); ++k) {
    const int c = model.stats[k].candidate_index;
    if (k > 0) {
      EXPECT_LT(model.stats[k - 1].candidate_index, c);
    }
    for (const int rejected : {4, 5, 30, 31, 10, 40}) EXPECT_NE(c, rejected);
    EXPECT_EQ(model.features.keypoints[k].u, scene.reference.keypoints[static_cast<std::size_t>(c)].u);
    EXPECT_EQ(
        cv::norm(model.features.descriptors.row(static_cast<int>(k)), scene.reference.descriptors.row(c), cv::NORM_INF),
        0.0);
    EXPECT_EQ(model.stats[k].views_matched, 8);
    EXPECT_EQ(model.stats[k].views_passed, (c == 20 || c == 45) ? 7 : 8);
  }

  // Stage (c) share: all views required drops 20 and 45 too; a quarter keeps 10 and 40.
  IdentificationOptions strict;
  strict.min_view_share = 1.0;
  EXPECT_EQ(identify_features(scene.reference, camera(), kZRef, scene.views, strict).report.after_verification, 52);
  IdentificationOptions lenient;
  lenient.min_view_share = 0.25;
  EXPECT_EQ(identify_features(scene.reference, camera(), kZRef, scene.views, lenient).report.after_verification, 56);
  // Without the ambiguity test the twins survive stage (a) and then compete for the same view
  // keypoints: uniqueness keeps one of each pair per view, possibly on its twin's keypoint (the
  // confusion that stage (a) avoids).
  IdentificationOptions no_ambiguity;
  no_ambiguity.ambiguity_median_ratio = 0.0;
  no_ambiguity.ambiguity_norm_ratio = 0.0;
  const ReferenceModel loose = identify_features(scene.reference, camera(), kZRef, scene.views, no_ambiguity);
  EXPECT_EQ(loose.report.after_ambiguity, 60);
  for (const ViewReport& view : loose.report.views) {
    EXPECT_GE(view.matched, 56);
    EXPECT_LE(view.matched, 58);
  }
  // An absolute threshold larger than every distance rejects everything.
  IdentificationOptions absolute;
  absolute.ambiguity_median_ratio = 0.0;
  absolute.ambiguity_distance = 10.0;
  EXPECT_EQ(identify_features(scene.reference, camera(), kZRef, scene.views, absolute).report.after_ambiguity, 0);
}

// Structure: the depths triangulated from the verification views match the points', and the
// planarity test tells a flat face from an object with relief.
TEST(Identification, TriangulatedDepthsAndPlanarity) {
  for (const double relief : {0.0, 0.2}) {
    const Scene scene = make_scene(40, 4, relief);
    const ReferenceModel model = identify_features(scene.reference, camera(), kZRef, scene.views);
    ASSERT_EQ(model.depths.size(), model.features.size());
    ASSERT_GT(model.features.size(), 30U);
    for (std::size_t k = 0; k < model.depths.size(); ++k) {
      const double truth = scene.points[static_cast<std::size_t>(model.stats[k].candidate_index)].z();
      EXPECT_NEAR(model.depths[k], truth, 0.01 * truth) << k;
    }
    if (relief == 0.0) {
      EXPECT_TRUE(model.planar) << model.plane_rms;
      EXPECT_LT(model.plane_rms, 0.005 * kZRef);
    } else {
      EXPECT_FALSE(model.planar) << model.plane_rms;
      EXPECT_GT(model.plane_rms, 0.05 * kZRef);
    }
  }
  // Without views nothing is known about the structure.
  const Scene scene = make_scene(40, 4);
  EXPECT_TRUE(identify_features(scene.reference, camera(), kZRef, {}).depths.empty());
}

// Repetitive texture: every feature has twins (a tiled print). The median nearest-neighbour
// distance collapses to the twins' distance, so the relative criterion alone keeps everything;
// the absolute one (a share of the descriptor length) rejects every twin and keeps the unique ones.
TEST(Identification, RepetitiveDescriptorsAreAmbiguous) {
  cv::RNG rng(7);
  const int tiles = 4;
  const int per_tile = 30;
  const int unique = 10;
  const cv::Mat base = random_descriptors(per_tile, rng);
  KeypointSet reference;
  reference.descriptors = cv::Mat(tiles * per_tile + unique, 128, CV_32F);
  for (int t = 0; t < tiles; ++t) {
    cv::Mat noise(per_tile, 128, CV_32F);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 0.01);
    cv::Mat copy = base + noise;
    copy.copyTo(reference.descriptors.rowRange(t * per_tile, (t + 1) * per_tile));
  }
  random_descriptors(unique, rng).copyTo(reference.descriptors.rowRange(tiles * per_tile, tiles * per_tile + unique));
  for (int i = 0; i < reference.descriptors.rows; ++i) {
    Keypoint kp;
    kp.u = rng.uniform(-150.0, 150.0);
    kp.v = rng.uniform(-110.0, 110.0);
    kp.sigma = 2.0;
    reference.keypoints.push_back(kp);
  }
  IdentificationOptions median_only;
  median_only.ambiguity_norm_ratio = 0.0;
  EXPECT_EQ(identify_features(reference, camera(), kZRef, {}, median_only).report.after_ambiguity,
            tiles * per_tile + unique);
  const ReferenceModel model = identify_features(reference, camera(), kZRef, {});
  EXPECT_EQ(model.report.after_ambiguity, unique);
  // The survivors are the unique features, in candidate order.
  for (std::size_t k = 0; k < model.stats.size(); ++k)
    EXPECT_EQ(model.stats[k].candidate_index, tiles * per_tile + static_cast<int>(k));
}

// Real SIFT on a tiled print: the copies of each tile feature are rejected in stage (a).
TEST(Identification, RealSiftOnTiledTextureRejectsTheCopies) {
  const cv::Mat tile = make_textured_image(80, 60, 5);
  cv::Mat tiled(240, 320, tile.type());
  for (int y = 0; y < 240; y += 60)
    for (int x = 0; x < 320; x += 80) tile.copyTo(tiled(cv::Rect(x, y, 80, 60)));
  const SiftExtractor extractor;
  const KeypointSet candidates = extractor.extract(tiled, camera());
  ASSERT_GT(candidates.size(), 50U);
  const ReferenceModel model = identify_features(candidates, camera(), kZRef, {});
  std::printf("tiled print: %d candidates -> %d unambiguous\n", model.report.candidates, model.report.after_ambiguity);
  // Interior tiles repeat exactly; only features straddling the image border or seams may differ.
  EXPECT_LT(model.report.after_ambiguity, model.report.candidates / 5);
  // The same texture untiled keeps most of its features.
  const KeypointSet plain = extractor.extract(make_textured_image(320, 240, 5), camera());
  const ReferenceModel plain_model = identify_features(plain, camera(), kZRef, {});
  EXPECT_GT(plain_model.report.after_ambiguity, plain_model.report.candidates / 2);
}

// Dim light: a print at a fifth of its contrast gives few SIFT features at the default threshold;
// teaching lowers the threshold until it keeps the target, and the model records the choice.
TEST(Identification, TeachingAdaptsTheContrastThresholdToDimLight) {
  cv::Mat dim;
  make_textured_image(320, 240, 21).convertTo(dim, -1, 0.15, 40.0);
  SiftAdaptation adaptation;
  adaptation.target_features = 80;
  std::vector<SiftTrial> trials;
  const ReferenceModel model =
      identify_features_adaptive(dim, cv::Mat(), camera(), kZRef, {}, SiftOptions{}, {}, adaptation, &trials);
  const std::string report = describe_trials(trials, *model.sift, adaptation.target_features);
  std::printf("%s\n", report.c_str());
  ASSERT_GE(trials.size(), 2U);
  EXPECT_LT(trials.front().verified, adaptation.target_features);
  EXPECT_EQ(trials.front().settings.contrast_threshold, 0.04);
  ASSERT_TRUE(model.sift.has_value());
  EXPECT_LT(model.sift->contrast_threshold, 0.04);
  EXPECT_GE(model.report.after_verification, adaptation.target_features);
  EXPECT_EQ(model.report.after_verification, trials.back().verified);
  EXPECT_NE(report.find("chose contrast"), std::string::npos);
  // Off: the given settings only.
  adaptation.enabled = false;
  trials.clear();
  const ReferenceModel fixed =
      identify_features_adaptive(dim, cv::Mat(), camera(), kZRef, {}, SiftOptions{}, {}, adaptation, &trials);
  EXPECT_EQ(trials.size(), 1U);
  EXPECT_EQ(fixed.sift->contrast_threshold, 0.04);
  // Enough features already: kept at the first try.
  adaptation.enabled = true;
  trials.clear();
  (void)identify_features_adaptive(make_textured_image(320, 240, 21), cv::Mat(), camera(), kZRef, {}, SiftOptions{}, {},
                                   adaptation, &trials);
  EXPECT_EQ(trials.size(), 1U);
}

TEST(Identification, DeterministicAndWithoutViews) {
  const Scene scene = make_scene(40, 4);
  const ReferenceModel a = identify_features(scene.reference, camera(), kZRef, scene.views);
  const ReferenceModel b = identify_features(scene.reference, camera(), kZRef, scene.views);
  ASSERT_EQ(a.features.size(), b.features.size());
  EXPECT_EQ(a.report.after_verification, 40);
  for (std::size_t k = 0; k < a.features.size(); ++k) {
    EXPECT_EQ(a.stats[k].candidate_index, b.stats[k].candidate_index);
    EXPECT_EQ(a.features.keypoints[k].phi, b.features.keypoints[k].phi);
  }
  const ReferenceModel none = identify_features(scene.reference, camera(), kZRef, {});
  EXPECT_EQ(none.report.after_verification, none.report.after_ambiguity);
  EXPECT_TRUE(none.report.views.empty());
  const ReferenceModel empty = identify_features(KeypointSet{}, camera(), kZRef, scene.views);
  EXPECT_EQ(empty.report.candidates, 0);
  EXPECT_EQ(empty.report.after_verification, 0);
  EXPECT_THROW((void)identify_features(scene.reference, camera(), 0.0, scene.views), std::invalid_argument);
}

// Real SIFT: a textured plane at z_ref facing the reference camera, rendered into each view by
// the plane-induced homography H = K (R + t n^T / d) K^-1.
TEST(Identification, RealSiftOnRenderedPlane) {
  const Intrinsics K = camera();
  Eigen::Matrix3d K_matrix;
  K_matrix << K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1;
  const cv::Mat reference_image = make_textured_image(320, 240, 31);
  std::vector<VerificationImage> views;
  std::vector<Eigen::Matrix3d> homographies;
  for (const Eigen::Isometry3d& X_RV : verification_poses()) {
    const Eigen::Matrix3d R = X_RV.linear().transpose();
    const Eigen::Vector3d t = -R * X_RV.translation();
    const Eigen::Matrix3d H = K_matrix * (R + t * Eigen::Vector3d::UnitZ().transpose() / kZRef) * K_matrix.inverse();
    cv::Mat H_cv(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) H_cv.at<double>(r, c) = H(r, c);
    cv::Mat image;
    cv::warpPerspective(reference_image, image, H_cv, reference_image.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                        cv::Scalar(90, 90, 90));
    views.push_back({image, X_RV});
    homographies.push_back(H);
  }
  const SiftExtractor extractor;
  const ReferenceModel model = identify_features(reference_image, K, kZRef, views, extractor);
  const IdentificationReport& report = model.report;
  std::printf("real SIFT identification: %d candidates -> %d unambiguous -> %d verified\n", report.candidates,
              report.after_ambiguity, report.after_verification);
  for (const ViewReport& v : report.views) {
    std::printf("  view: matched %d, orientation %d, epipolar %d, passed %d, rotation %.1f deg\n", v.matched,
                v.rejected_orientation, v.rejected_epipolar, v.passed, v.rotation / kDegree);
  }
  EXPECT_GT(report.candidates, 80);
  EXPECT_LT(report.after_ambiguity, report.candidates);
  EXPECT_GE(report.after_verification, 20);
  EXPECT_LT(report.after_verification, report.after_ambiguity);
  // Real SIFT positions triangulate the flat face at its depth.
  EXPECT_TRUE(model.planar) << model.plane_rms;
  ASSERT_EQ(model.depths.size(), model.features.size());
  for (const double z : model.depths) EXPECT_NEAR(z, kZRef, 0.02 * kZRef);

  // The verified features, matched into each view, land where the homography puts them.
  int matches = 0;
  int inliers = 0;
  for (std::size_t k = 0; k < views.size(); ++k) {
    const KeypointSet current = extractor.extract(views[k].image, K);
    for (const Match& m : Matcher().match(model.features, current).matches) {
      const Keypoint& r = model.features.keypoints[static_cast<std::size_t>(m.reference)];
      const Keypoint& q = current.keypoints[static_cast<std::size_t>(m.current)];
      const Eigen::Vector2d predicted = (homographies[k] * Eigen::Vector3d(r.u + K.cx, r.v + K.cy, 1.0)).hnormalized();
      ++matches;
      if ((predicted - Eigen::Vector2d(q.u + K.cx, q.v + K.cy)).norm() < 3.0) ++inliers;
    }
  }
  EXPECT_GT(matches, 8 * 15);
  EXPECT_GE(inliers, static_cast<int>(0.98 * matches));
}

}  // namespace siftservo::servo::test
