// The pipeline object: the same frames through VisualServo and through the parts wired by hand
// with the same rules give identical twists; the rules it applies for a model (SIFT settings,
// geometric check, face plane, depths, views) and its handling of bad frames.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <vector>

#include "siftservo/servo/identification.hpp"
#include "siftservo/servo/visual_servo.hpp"

namespace siftservo::servo {
namespace {

// A textured print: random discs, bars and words on grey.
cv::Mat print_image() {
  cv::Mat image(240, 320, CV_8UC1, cv::Scalar(128));
  cv::RNG rng(7);
  for (int k = 0; k < 120; ++k) {
    const cv::Point c(rng.uniform(20, 300), rng.uniform(20, 220));
    const cv::Scalar grey(rng.uniform(0, 255));
    if (k % 3 == 0)
      cv::circle(image, c, rng.uniform(3, 14), grey, -1, cv::LINE_AA);
    else if (k % 3 == 1)
      cv::rectangle(image, cv::Rect(c.x, c.y, rng.uniform(4, 24), rng.uniform(3, 10)), grey, -1);
    else
      cv::putText(image, "SIFT", c, cv::FONT_HERSHEY_SIMPLEX, 0.4, grey, 1, cv::LINE_AA);
  }
  return image;
}

// The print turned by `degrees` about the image centre and scaled by `scale` (closer when > 1).
cv::Mat warped(const cv::Mat& image, double degrees, double scale, double shift) {
  cv::Mat m = cv::getRotationMatrix2D({159.5, 119.5}, degrees, scale);
  m.at<double>(0, 2) += shift;
  cv::Mat out;
  cv::warpAffine(image, out, m, image.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(128));
  return out;
}

std::shared_ptr<const ReferenceModel> taught_print() {
  static const std::shared_ptr<const ReferenceModel> model =
      std::make_shared<const ReferenceModel>(identify_features(print_image(), Intrinsics{}, 0.13, {}, SiftExtractor()));
  return model;
}

TEST(VisualServo, GivesTheTwistsOfThePartsWiredByHandWithTheModelsRules) {
  const auto model = taught_print();
  ASSERT_GE(model->features.size(), 40U);
  for (const ControllerKind kind :
       {ControllerKind::kStaged, ControllerKind::kJacobian, ControllerKind::kDecoupled, ControllerKind::kPoint}) {
    VisualServoOptions options;
    options.controller.kind = kind;
    VisualServo pipeline(model, options);
    // By hand: the extractor with the model's settings, the matcher with its check, the law.
    const SiftExtractor extractor(sift_options_for(*model));
    const Matcher matcher(matcher_options_for(*model));
    const std::unique_ptr<Controller> law = make_controller(*model, options.controller);
    int moved = 0;
    for (int f = 0; f < 6; ++f) {
      const cv::Mat frame = warped(print_image(), 4.0 * f - 8.0, 1.0 + 0.01 * f, 2.0 * f);
      const ServoOutput out = pipeline.step(frame);
      const KeypointSet current = extractor.extract(frame, model->intrinsics);
      const MatchResult matched = matcher.match(model->features, current);
      const ControlOutput expected =
          law->step(MatchSet{matched.matches, matched.report.geometry_applied}, current.keypoints);
      EXPECT_EQ(out.matched.matches.size(), matched.matches.size()) << controller_name(kind) << " frame " << f;
      EXPECT_EQ(out.control.twist.value, expected.twist.value) << controller_name(kind) << " frame " << f;
      EXPECT_EQ(out.control.diagnostics.status_text(), expected.diagnostics.status_text());
      EXPECT_EQ(out.control.diagnostics.phase, expected.diagnostics.phase);
      moved += out.control.twist.value.norm() > 0.0 ? 1 : 0;
    }
    EXPECT_GT(moved, 0) << controller_name(kind);  // the comparison is of real motion, not of zeros
  }
}

TEST(VisualServo, AppliesTheModelsSiftSettingsGeometricCheckAndViews) {
  ReferenceModel model = *taught_print();
  SiftOptions base;
  base.contrast_threshold = 0.09;
  model.sift = SiftSettings{0.02, 7.0, 1.4, 4};
  EXPECT_EQ(sift_options_for(model, base).contrast_threshold, 0.02);
  EXPECT_EQ(sift_options_for(model, base).edge_threshold, 7.0);
  model.sift.reset();
  EXPECT_EQ(sift_options_for(model, base).contrast_threshold, 0.09);  // a format-2 model: the base

  EXPECT_EQ(matcher_options_for(model).geometric_model, GeometricModel::kHomography);
  model.planar = false;
  EXPECT_EQ(matcher_options_for(model).geometric_model, GeometricModel::kFundamental);
  MatcherOptions none;
  none.geometric_model = GeometricModel::kNone;
  EXPECT_EQ(matcher_options_for(model, none).geometric_model, GeometricModel::kNone);  // the caller's choice

  // The staged law servos on the model's additional views; the others have none.
  model.planar = true;
  model.views.push_back(ReferenceView{Eigen::Isometry3d::Identity(), model.features});
  ControllerOptions staged;
  EXPECT_EQ(make_controller(model, staged)->views(), 1);
  ControllerOptions decoupled;
  decoupled.kind = ControllerKind::kDecoupled;
  EXPECT_EQ(make_controller(model, decoupled)->views(), 0);
  EXPECT_EQ(make_controller(model, staged)->options().staged.image_width, model.intrinsics.width);

  // The first octave teaching chose applies only when asked (episode.sift.first_octave: model).
  model.sift = SiftSettings{};
  model.sift->first_octave = 0;
  EXPECT_EQ(sift_options_for(model, base).first_octave, -1);
  auto shared = std::make_shared<const ReferenceModel>(model);
  EXPECT_EQ(VisualServo(shared).sift_options().first_octave, -1);
  VisualServoOptions from_model;
  from_model.first_octave_from_model = true;
  EXPECT_EQ(VisualServo(shared, from_model).sift_options().first_octave, 0);
}

TEST(VisualServo, UnverifiedMatchesNeverMoveTheStagedLaw) {
  const auto model = taught_print();
  const std::unique_ptr<Controller> law = make_controller(*model, ControllerOptions{});
  const SiftExtractor extractor(sift_options_for(*model));
  const KeypointSet current = extractor.extract(warped(print_image(), 3.0, 1.0, 0.0), model->intrinsics);
  const MatchResult matched = Matcher(matcher_options_for(*model)).match(model->features, current);
  ASSERT_GE(matched.matches.size(), 20U);
  // A MatchSet is unverified unless said: the law searches (nothing verified yet), never servos.
  const ControlOutput out = law->step(MatchSet{matched.matches}, current.keypoints);
  EXPECT_EQ(out.diagnostics.phase, Phase::kSearch);
  EXPECT_EQ(out.twist.value.head<3>().norm(), 0.0);
  const ControlOutput moved = law->step(MatchSet{matched.matches, true}, current.keypoints);
  EXPECT_EQ(moved.diagnostics.phase, Phase::kCoarse);
  EXPECT_GT(moved.twist.value.head<3>().norm(), 0.0);
}

TEST(VisualServo, HoldsOnAnEmptyFrameAndRefusesAFrameOfAnotherSize) {
  VisualServoOptions options;
  options.controller.kind = ControllerKind::kDecoupled;
  VisualServo pipeline(taught_print(), options);
  const ServoOutput blank = pipeline.step(cv::Mat(240, 320, CV_8UC1, cv::Scalar(128)));
  EXPECT_TRUE(blank.control.diagnostics.holds());
  EXPECT_EQ(blank.control.diagnostics.hold_reason, HoldReason::kNoMatches);
  EXPECT_EQ(blank.control.twist.value, Vector6d::Zero());
  EXPECT_THROW((void)pipeline.step(cv::Mat(120, 160, CV_8UC1, cv::Scalar(128))), std::invalid_argument);
  EXPECT_THROW(VisualServo(nullptr), std::invalid_argument);
  EXPECT_THROW(VisualServo(std::make_shared<const ReferenceModel>()), std::invalid_argument);
}

TEST(VisualServo, TheFastPipelineFollowsTheSameFramesDeterministically) {
  VisualServoOptions options;
  options.tracking = TrackerOptions{};
  VisualServo a(taught_print(), options);
  VisualServo b(taught_print(), options);
  int tracked = 0;
  for (int f = 0; f < 5; ++f) {
    const cv::Mat frame = warped(print_image(), 1.0 * f, 1.0, 1.0 * f);
    const ServoOutput x = a.step(frame);
    const ServoOutput y = b.step(frame);
    EXPECT_EQ(x.control.twist.value, y.control.twist.value);
    EXPECT_EQ(x.sift_frame, y.sift_frame);
    tracked += x.sift_frame ? 0 : 1;
  }
  EXPECT_GT(tracked, 0);  // frames after the first are tracked
  a.reset();
  EXPECT_TRUE(a.step(warped(print_image(), 0.0, 1.0, 0.0)).sift_frame);  // a reset starts with SIFT
}

TEST(TeachReferenceViews, RendersEachViewsVerificationViewsThenTheViewWithSeedsInOrder) {
  ReferenceModel model = *taught_print();
  model.plane = FacePlane::fronto_parallel(model.z_ref);
  ReferenceViewTeaching rings;
  rings.tilts = {30.0 * std::numbers::pi / 180.0};
  rings.azimuths = 2;
  for (int k = 0; k < 3; ++k) rings.verification.push_back(Eigen::Isometry3d(Eigen::Translation3d(0.01 * k, 0.0, 0.0)));
  struct Call {
    Eigen::Isometry3d X_RV;
    std::optional<Eigen::Isometry3d> X_VW;
    std::uint64_t frame;
  };
  std::vector<Call> calls;
  const cv::Mat image = print_image();
  const auto render = [&](const Eigen::Isometry3d& X_RV, const std::optional<Eigen::Isometry3d>& X_VW,
                          std::uint64_t frame) {
    calls.push_back({X_RV, X_VW, frame});
    return image;
  };
  const std::uint64_t next = teach_reference_views(model, render, rings, SiftExtractor(), {}, 100);
  const auto poses = reference_view_poses(model.face_plane(), rings.tilts, rings.azimuths, rings.distance);
  ASSERT_EQ(poses.size(), 2U);
  ASSERT_EQ(calls.size(), 8U);  // per view: its 3 verification views, then the view
  for (std::size_t c = 0; c < calls.size(); ++c) {
    EXPECT_EQ(calls[c].frame, 101 + c);
    EXPECT_TRUE(calls[c].X_RV.isApprox(poses[c / 4]));
    EXPECT_EQ(calls[c].X_VW.has_value(), c % 4 != 3);
    if (calls[c].X_VW) {
      EXPECT_TRUE(calls[c].X_VW->isApprox(rings.verification[c % 4]));
    }
  }
  EXPECT_EQ(next, 108U);
  EXPECT_LE(model.views.size(), 2U);
  // No rings: nothing rendered, nothing added.
  calls.clear();
  EXPECT_EQ(teach_reference_views(model, render, ReferenceViewTeaching{}, SiftExtractor(), {}, 7), 7U);
  EXPECT_TRUE(calls.empty());
}

// The region prior: the print shifted by 12 px; a prior that expects it 12 px to the right keeps
// every match (all lie within 4 px of their prediction); one that expects it 60 px to the left
// drops them all (another object's, as an identical copy beside the target would be), and the
// rest is not verified, so the staged law does not servo on it. reset() clears the prior.
TEST(VisualServo, TheRegionPriorDropsMatchesFarFromWhereTheObjectIsExpected) {
  const auto model = taught_print();
  const cv::Mat frame = warped(print_image(), 0.0, 1.0, 12.0);
  auto shift = [](double du) {
    Eigen::Matrix3d H = Eigen::Matrix3d::Identity();
    H(0, 2) = du;
    return H;
  };
  VisualServo pipeline(model, VisualServoOptions{});
  const ServoOutput free = pipeline.step(frame);
  ASSERT_GE(free.driving.result.matches.size(), 20U);
  pipeline.reset();
  pipeline.set_region_prior(shift(12.0), 4.0);
  const ServoOutput kept = pipeline.step(frame);
  EXPECT_EQ(pipeline.dropped_by_prior(), 0);
  EXPECT_EQ(kept.driving.result.matches.size(), free.driving.result.matches.size());
  pipeline.reset();
  pipeline.set_region_prior(shift(-60.0), 10.0);
  const ServoOutput dropped = pipeline.step(frame);
  EXPECT_EQ(pipeline.dropped_by_prior(), static_cast<int>(free.driving.result.matches.size()));
  EXPECT_TRUE(dropped.driving.result.matches.empty());
  EXPECT_FALSE(dropped.driving.result.report.geometry_applied);
  EXPECT_EQ(dropped.control.diagnostics.used, 0);  // the law holds or searches, it servoes on nothing
  pipeline.reset();                                // clears the prior
  EXPECT_EQ(pipeline.step(frame).driving.result.matches.size(), free.driving.result.matches.size());
  EXPECT_EQ(pipeline.dropped_by_prior(), 0);
  EXPECT_THROW(pipeline.set_region_prior(shift(0.0), 0.0), std::invalid_argument);
  EXPECT_THROW(pipeline.set_region_prior(shift(std::nan("")), 5.0), std::invalid_argument);
}

}  // namespace
}  // namespace siftservo::servo
