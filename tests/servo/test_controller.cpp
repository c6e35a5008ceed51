// Controllers: signs, options (mask, aggregation, saturation, budget) and degenerate input.
#include <gtest/gtest.h>

#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "siftservo/servo/controller.hpp"
#include "siftservo/servo/geometry.hpp"
#include "siftservo/synth/planar_scene.hpp"
#include "siftservo/synth/synthetic_servo.hpp"
#include "test_support.hpp"

namespace siftservo::servo {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
const ControllerKind kAll[] = {ControllerKind::kJacobian, ControllerKind::kDecoupled, ControllerKind::kWeighted,
                               ControllerKind::kPoint};

struct Fixture {
  synth::PlanarScene scene{synth::PlanarSceneOptions{}};
  synth::Observation ref = scene.observe(Eigen::Isometry3d::Identity());

  ControlOutput step(ControllerOptions o, const Eigen::Isometry3d& X, std::size_t keep = 1000) {
    Controller c(o, ref.keypoints, 0.13, 300.0);
    const synth::Observation cur = scene.observe(X);
    auto matches = test::match_by_id(ref, cur);
    if (matches.size() > keep) matches.resize(keep);
    return c.step(verified(matches), cur.keypoints);
  }
  /// One step of `kind` with the camera displaced along one axis by `translation` [m] (axes 0-2)
  /// or `rotation` [rad] (axes 3-5); `d` receives the displacement twist.
  ControlOutput step_displaced(ControllerKind kind, int axis, double translation, double rotation, Vector6d& d) {
    d = Vector6d::Zero();
    d(axis) = axis < 3 ? translation : rotation;
    ControllerOptions o;
    o.kind = kind;
    return step(o, integrate_twist(Eigen::Isometry3d::Identity(), d, 1.0));
  }
};

TEST(Controller, TwistOpposesTheDisplacementOnEveryAxis) {
  // A small displacement along one camera axis yields a twist that moves back along that axis.
  Fixture f;
  for (ControllerKind kind : kAll) {
    for (int axis = 0; axis < 6; ++axis) {
      Vector6d d;
      const ControlOutput out = f.step_displaced(kind, axis, 0.004, 2.0 * kDeg, d);
      ASSERT_EQ(out.diagnostics.status, StepStatus::kOk) << controller_name(kind);
      EXPECT_LT(out.twist.value(axis) * d(axis), 0.0) << controller_name(kind) << " axis " << axis;
      // Mostly along that axis: the correction removes at least 10 % of the displacement.
      EXPECT_GT(-out.twist.value(axis) / d(axis), 0.1) << controller_name(kind) << " axis " << axis;
    }
  }
}

TEST(Controller, AxisErrorEstimatesTheDisplacement) {
  // The residual the grasp sequencer reads: for a small displacement along one axis, the estimate
  // on that axis is the displacement (first order). The exact Jacobian and point IBVS invert the
  // whole matrix, so their other axes stay near zero too; the decoupled ones read only the
  // diagonal (a tilt also shows as a centroid shift there: alpha moves f_y by about z alpha).
  Fixture f;
  for (ControllerKind kind : kAll) {
    for (int axis = 0; axis < 6; ++axis) {
      Vector6d d;
      const ControlOutput out = f.step_displaced(kind, axis, 0.001, 0.5 * kDeg, d);
      const Vector6d& a = out.diagnostics.axis_error;
      EXPECT_NEAR(a(axis), d(axis), 0.1 * std::abs(d(axis))) << controller_name(kind) << " axis " << axis;
      EXPECT_DOUBLE_EQ(out.diagnostics.normalised_error, a.cwiseAbs().maxCoeff()) << controller_name(kind);
      if (kind == ControllerKind::kJacobian || kind == ControllerKind::kPoint) {
        for (int k = 0; k < 6; ++k) {
          if (k == axis) continue;
          EXPECT_LT(std::abs(a(k)), k < 3 ? 5e-5 : 0.03 * kDeg)
              << controller_name(kind) << " axis " << axis << " k " << k;
        }
      }
    }
  }
}

TEST(Controller, NoMatchesHoldsStill) {
  Fixture f;
  for (ControllerKind kind : kAll) {
    ControllerOptions o;
    o.kind = kind;
    Controller c(o, f.ref.keypoints, 0.13, 300.0);
    const ControlOutput out = c.step(MatchSet{}, {});
    EXPECT_TRUE(out.twist.value.isZero()) << controller_name(kind);
    EXPECT_TRUE(out.diagnostics.holds()) << out.diagnostics.status_text();
    EXPECT_EQ(out.diagnostics.status_text(), "hold: " + out.diagnostics.message);
    EXPECT_EQ(out.diagnostics.used, 0);
    for (const auto& r : out.diagnostics.reason) EXPECT_FALSE(r.empty());
  }
}

TEST(Controller, OneAndTwoMatchesControlOnlyWhatTheyCan) {
  Fixture f;
  const Eigen::Isometry3d X = synth::pose_from_task(0.01, 0.01, 0.01, 0.05, 0.05, 0.2);
  for (ControllerKind kind : {ControllerKind::kJacobian, ControllerKind::kDecoupled, ControllerKind::kWeighted}) {
    ControllerOptions o;
    o.kind = kind;
    const ControlOutput one = f.step(o, X, 1);
    EXPECT_EQ(one.diagnostics.used, 1);
    EXPECT_TRUE(one.twist.value.allFinite());
    EXPECT_EQ(one.twist.value(kAlpha), 0.0) << controller_name(kind);
    EXPECT_EQ(one.twist.value(kBeta), 0.0);
    EXPECT_FALSE(one.diagnostics.axis_controlled[kAlpha]);
    EXPECT_NE(one.diagnostics.reason[kAlpha].find("3 or more"), std::string::npos) << one.diagnostics.reason[kAlpha];
    EXPECT_NE(one.twist.value(kX), 0.0);
    EXPECT_NE(one.twist.value(kGamma), 0.0);
    const ControlOutput two = f.step(o, X, 2);
    EXPECT_EQ(two.twist.value(kAlpha), 0.0);
    EXPECT_TRUE(two.diagnostics.axis_controlled[kZ]) << controller_name(kind);
  }
  ControllerOptions o;
  o.kind = ControllerKind::kPoint;
  const ControlOutput two = f.step(o, X, 2);
  EXPECT_TRUE(two.twist.value.isZero());
  EXPECT_EQ(two.diagnostics.hold_reason, HoldReason::kTooFewPoints);
  EXPECT_NE(two.diagnostics.message.find("3 or more"), std::string::npos);
}

TEST(Controller, CollinearAndNonFiniteInput) {
  std::vector<Keypoint> line(8);
  for (std::size_t i = 0; i < line.size(); ++i) {
    line[i].u = -40.0 + 10.0 * static_cast<double>(i);
    line[i].v = 0.5 * line[i].u;
    line[i].sigma = 3.0;
  }
  std::vector<Match> matches;
  for (int i = 0; i < 8; ++i) matches.push_back({i, i, 0.F});
  std::vector<Keypoint> cur = line;
  for (auto& k : cur) k.u += 3.0;
  for (ControllerKind kind : kAll) {
    ControllerOptions o;
    o.kind = kind;
    Controller c(o, line, 0.13, 300.0);
    const ControlOutput out = c.step(verified(matches), cur);
    EXPECT_TRUE(out.twist.value.allFinite()) << controller_name(kind);
    if (kind != ControllerKind::kPoint) {
      EXPECT_EQ(out.twist.value(kAlpha), 0.0);
      EXPECT_NE(out.diagnostics.reason[kAlpha].find("collinear"), std::string::npos);
    } else {
      EXPECT_TRUE(out.twist.value.isZero());  // rank-deficient stack: hold
    }
    // NaN and infinite values are dropped and counted, never propagated.
    std::vector<Keypoint> bad = cur;
    bad[0].u = std::numeric_limits<double>::quiet_NaN();
    bad[1].sigma = std::numeric_limits<double>::infinity();
    const ControlOutput b = c.step(verified(matches), bad);
    EXPECT_EQ(b.diagnostics.invalid, 2);
    EXPECT_TRUE(b.twist.value.allFinite());
  }
}

TEST(Controller, MaskAggregationAndSaturation) {
  Fixture f;
  const Eigen::Isometry3d X = synth::pose_from_task(-0.05, -0.06, 0.05, 23 * kDeg, 5 * kDeg, -60 * kDeg);
  for (ControllerKind kind : kAll) {
    ControllerOptions o;
    o.kind = kind;
    o.saturation << 0.002, 0.002, 0.002, 0.01, 0.01, 0.01;
    o.dof_mask = {true, true, true, true, false, true};
    const ControlOutput out = f.step(o, X);
    EXPECT_EQ(out.twist.value(kBeta), 0.0) << controller_name(kind);
    EXPECT_FALSE(out.diagnostics.axis_controlled[kBeta]);
    for (int k = 0; k < 6; ++k) EXPECT_LE(std::abs(out.twist.value(k)), o.saturation(k) + 1e-15);
    ControllerOptions a;
    a.kind = kind;
    a.aggregate_alpha_beta = true;
    a.aggregate_axis = Eigen::Vector2d(1.0, 1.0);
    const ControlOutput agg = f.step(a, X);
    EXPECT_NEAR(agg.twist.value(kAlpha), agg.twist.value(kBeta), 1e-15) << controller_name(kind);
  }
}

TEST(Controller, CoarseToFineBudget) {
  Fixture f;
  ControllerOptions o;
  o.kind = ControllerKind::kDecoupled;
  o.budget = {6, 40, 0.05};
  Controller c(o, f.ref.keypoints, 0.13, 300.0);
  const Eigen::Isometry3d far = synth::pose_from_task(-0.05, -0.06, 0.05, 0.3, 0.0, -1.0);
  const synth::Observation cur = f.scene.observe(far);
  const auto matches = test::match_by_id(f.ref, cur);
  ASSERT_GT(matches.size(), 40U);
  EXPECT_EQ(c.step(verified(matches), cur.keypoints).diagnostics.used, 6);  // first step: coarse
  EXPECT_EQ(c.step(verified(matches), cur.keypoints).diagnostics.used, 6);  // still a large error
  const synth::Observation at = f.scene.observe(Eigen::Isometry3d::Identity());
  const auto all = test::match_by_id(f.ref, at);
  c.step(verified(all), at.keypoints);  // zero error recorded
  EXPECT_EQ(c.step(verified(all), at.keypoints).diagnostics.used, 40);
}

TEST(Controller, RejectsBadConstruction) {
  ControllerOptions o;
  EXPECT_THROW(Controller(o, {}, 0.0, 300.0), std::invalid_argument);
  EXPECT_THROW(Controller(o, {}, std::numeric_limits<double>::quiet_NaN(), 300.0), std::invalid_argument);
  o.gains(2) = -1.0;
  EXPECT_THROW(Controller(o, {}, 0.13, 300.0), std::invalid_argument);
}

TEST(Controller, ParseNames) {
  for (ControllerKind kind : kAll) EXPECT_EQ(parse_controller(controller_name(kind)), kind);
  EXPECT_FALSE(parse_controller("pid").has_value());
}

}  // namespace
}  // namespace siftservo::servo

namespace siftservo::servo {
namespace {

ControllerOptions staged() {
  ControllerOptions o;
  o.kind = ControllerKind::kStaged;
  return o;
}

TEST(StagedController, ResidualIsThePlanarPoseDisplacementInBothPhases) {
  // Noise-free synthetic frames: the residual estimate is the camera's displacement from the
  // reference in the current camera frame, exactly, near the reference (fine phase) and far
  // from it (coarse phase), on every axis.
  Fixture f;
  for (int axis = 0; axis < 6; ++axis) {
    for (double scale : {0.5, 8.0}) {
      Vector6d d = Vector6d::Zero();
      d(axis) = axis < 3 ? scale * 1e-3 : scale * 0.5 * kDeg;
      const Eigen::Isometry3d X_RC = integrate_twist(Eigen::Isometry3d::Identity(), d, 1.0);
      Controller c(staged(), f.ref.keypoints, 0.13, 300.0);
      const synth::Observation cur = f.scene.observe(X_RC);
      const ControlOutput out = c.step(verified(test::match_by_id(f.ref, cur)), cur.keypoints);
      EXPECT_EQ(out.diagnostics.phase, scale < 1.0 ? Phase::kFine : Phase::kCoarse) << axis;
      EXPECT_TRUE(out.diagnostics.pose_valid);
      Vector6d truth;
      truth.head<3>() = X_RC.linear().transpose() * X_RC.translation();
      truth.tail<3>() = rotation_vector(X_RC.linear());
      EXPECT_LT((out.diagnostics.axis_error - truth).cwiseAbs().maxCoeff(), 1e-6) << axis << " " << scale;
      EXPECT_DOUBLE_EQ(out.diagnostics.normalised_error, out.diagnostics.axis_error.cwiseAbs().maxCoeff());
      // The twist moves back along that axis.
      EXPECT_LT(out.twist.value(axis) * d(axis), 0.0) << axis << " " << scale;
    }
  }
}

TEST(StagedController, CoarseTwistKeepsItsDirectionUnderSaturation) {
  Fixture f;
  const Eigen::Isometry3d X = synth::pose_from_task(-0.05, -0.06, 0.05, 23 * kDeg, 0.0, -60 * kDeg);
  ControllerOptions o = staged();
  Controller c(o, f.ref.keypoints, 0.13, 300.0);
  const synth::Observation cur = f.scene.observe(X);
  const ControlOutput out = c.step(verified(test::match_by_id(f.ref, cur)), cur.keypoints);
  ASSERT_EQ(out.diagnostics.phase, Phase::kCoarse);
  for (int k = 0; k < 6; ++k) EXPECT_LE(std::abs(out.twist.value(k)), o.saturation(k) + 1e-15);
  // One axis is at its limit (the twist is scaled as a whole, not clipped per axis).
  double at_limit = 0.0;
  for (int k = 0; k < 6; ++k) at_limit = std::max(at_limit, std::abs(out.twist.value(k)) / o.saturation(k));
  EXPECT_NEAR(at_limit, 1.0, 1e-12);
}

TEST(StagedController, SearchesOnAnOutwardSpiralAndGivesUpWithAReason) {
  Fixture f;
  ControllerOptions o = staged();
  o.staged.search.max_tilt = 60.0 * kDeg;
  Controller c(o, f.ref.keypoints, 0.13, 300.0);
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  double last_tilt = 0.0;
  int steps = 0;
  for (; steps < 400; ++steps) {
    const ControlOutput out = c.step(MatchSet{}, {});
    if (out.diagnostics.phase != Phase::kSearch) {
      EXPECT_EQ(out.diagnostics.phase, Phase::kHold);
      EXPECT_EQ(out.diagnostics.hold_reason, HoldReason::kSearchGaveUp);
      EXPECT_NE(out.diagnostics.status_text().find("hold: search gave up"), std::string::npos)
          << out.diagnostics.status_text();
      EXPECT_TRUE(out.twist.value.isZero());
      break;
    }
    EXPECT_TRUE(out.twist.value.head<3>().isZero());
    // Each step turns the optical axis by about the search step (15 deg), never more than twice that.
    EXPECT_LT(out.twist.value.tail<3>().norm(), 2.0 * o.staged.search.step + 1e-9);
    R = R *
        Eigen::AngleAxisd(out.twist.value.tail<3>().norm(), out.twist.value.tail<3>().normalized()).toRotationMatrix();
    const double tilt = std::acos(std::clamp(R(2, 2), -1.0, 1.0));
    EXPECT_GE(tilt, last_tilt - 1e-9);  // outward
    last_tilt = tilt;
  }
  EXPECT_GT(steps, 10);
  EXPECT_LT(steps, 400);
  EXPECT_NEAR(last_tilt, 60.0 * kDeg, 3.0 * kDeg);
  // The search is cheap to restart: reset() begins a new one.
  c.reset();
  EXPECT_EQ(c.step(MatchSet{}, {}).diagnostics.phase, Phase::kSearch);
}

TEST(StagedController, RejectsBadOptions) {
  ControllerOptions o = staged();
  o.staged.fine = ControllerKind::kPoint;
  EXPECT_THROW(Controller(o, {}, 0.13, 300.0), std::invalid_argument);
  o = staged();
  o.staged.min_matches = 3;
  EXPECT_THROW(Controller(o, {}, 0.13, 300.0), std::invalid_argument);
  o = staged();
  o.staged.fine_translation = 0.01;  // above the coarse threshold: no hysteresis
  EXPECT_THROW(Controller(o, {}, 0.13, 300.0), std::invalid_argument);
  o = staged();
  o.staged.search.max_tilt = 4.0;
  EXPECT_THROW(Controller(o, {}, 0.13, 300.0), std::invalid_argument);
  EXPECT_EQ(parse_controller("staged"), ControllerKind::kStaged);
  EXPECT_EQ(ControllerOptions{}.kind, ControllerKind::kStaged);  // the default
}

}  // namespace
}  // namespace siftservo::servo

#include "siftservo/servo/identification.hpp"

namespace siftservo::servo {
namespace {

TEST(ReferenceViewPoses, LookAtTheFaceCentreFromTheirTiltAndDistance) {
  const FacePlane planes[] = {FacePlane::fronto_parallel(0.13),
                              FacePlane{Eigen::Vector3d(0.0, std::sin(0.3), std::cos(0.3)), 0.12}};
  for (const FacePlane& plane : planes) {
    const auto poses = reference_view_poses(plane, {30 * kDeg, 60 * kDeg}, 5, 1.5);
    ASSERT_EQ(poses.size(), 10U);
    const Eigen::Vector3d centre(0.0, 0.0, plane.distance / plane.normal.z());
    for (std::size_t k = 0; k < poses.size(); ++k) {
      const Eigen::Isometry3d& X = poses[k];
      EXPECT_LT((X.linear().transpose() * X.linear() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
      EXPECT_NEAR(X.linear().determinant(), 1.0, 1e-12);
      // The optical axis goes through the face centre, 1.5 reference distances away.
      const Eigen::Vector3d to_centre = centre - X.translation();
      EXPECT_NEAR(to_centre.norm(), 1.5 * centre.norm(), 1e-12);
      EXPECT_LT((to_centre.normalized() - X.linear().col(2)).norm(), 1e-12);
      // Its tilt off the face normal.
      const double tilt = std::acos(X.linear().col(2).dot(plane.normal));
      EXPECT_NEAR(tilt, k < 5 ? 30 * kDeg : 60 * kDeg, 1e-9);
      // The camera is on the camera's side of the face.
      EXPECT_LT(plane.normal.dot(X.translation()), plane.distance);
    }
  }
  EXPECT_THROW((void)reference_view_poses(FacePlane::fronto_parallel(0.13), {95 * kDeg}, 4, 1.0),
               std::invalid_argument);
  EXPECT_THROW((void)reference_view_poses(FacePlane::fronto_parallel(0.13), {30 * kDeg}, 0, 1.0),
               std::invalid_argument);
}

TEST(StagedController, ServosOnAnAdditionalReferenceViewsPlanarPose) {
  // The matches are of a view taught 50 deg off the face normal: the residual is still the
  // displacement from the reference pose, the phase coarse (the moments need the reference view).
  Fixture f;
  const auto poses = reference_view_poses(FacePlane::fronto_parallel(0.13), {40 * kDeg}, 4, 1.2);
  const Eigen::Isometry3d& X_RV = poses[1];
  const synth::Observation view = f.scene.observe(X_RV);
  ASSERT_GT(view.keypoints.size(), 30U);
  Eigen::Isometry3d X_RC = X_RV;
  X_RC.translation() += Eigen::Vector3d(0.01, -0.005, 0.0);
  const synth::Observation cur = f.scene.observe(X_RC);
  {
    // The view's own planar pose first.
    const FacePlane pv{X_RV.linear().transpose() * Eigen::Vector3d::UnitZ(), 0.13 - X_RV.translation().z()};
    std::vector<Eigen::Vector3d> pts;
    std::vector<Eigen::Vector2d> img;
    for (const Match& m : test::match_by_id(view, cur)) {
      const Keypoint& r = view.keypoints[static_cast<std::size_t>(m.reference)];
      const Keypoint& k = cur.keypoints[static_cast<std::size_t>(m.current)];
      pts.push_back(pv.back_project(r.u, r.v, 300.0));
      img.emplace_back(k.u, k.v);
      EXPECT_NEAR((X_RV * pts.back()).z(), 0.13, 1e-9);
    }
    const PlanarPose p = estimate_planar_pose(pts, img, 300.0);
    ASSERT_TRUE(p.valid);
    EXPECT_LT((p.X_CR.matrix() - (X_RC.inverse() * X_RV).matrix()).cwiseAbs().maxCoeff(), 1e-6)
        << p.X_CR.matrix() << "\n truth\n"
        << (X_RC.inverse() * X_RV).matrix() << "\n rms " << p.rms_px << " n " << pts.size() << "\n first "
        << pts.front().transpose() << " -> " << img.front().transpose();
  }
  Controller c(staged(), f.ref.keypoints, 0.13, 300.0);
  c.set_views({{view.keypoints, X_RV}});
  const ControlOutput out = c.step(MatchSet{test::match_by_id(view, cur), true, 1}, cur.keypoints);
  EXPECT_EQ(out.diagnostics.phase, Phase::kCoarse);
  EXPECT_EQ(out.diagnostics.view, 1);
  Vector6d truth;
  truth.head<3>() = X_RC.linear().transpose() * X_RC.translation();
  truth.tail<3>() = rotation_vector(X_RC.linear());
  EXPECT_LT((out.diagnostics.axis_error - truth).cwiseAbs().maxCoeff(), 1e-6) << out.diagnostics.axis_error.transpose();
  // An unknown view holds.
  EXPECT_EQ(c.step(MatchSet{test::match_by_id(view, cur), true, 2}, cur.keypoints).diagnostics.phase, Phase::kHold);
}

}  // namespace
}  // namespace siftservo::servo

namespace siftservo::servo {
namespace {

// Each law is its own class; Controller (chosen by kind) steps exactly as the law itself.
TEST(ControlLaws, ControllerByKindStepsAsTheLawItself) {
  synth::PlanarScene scene{synth::PlanarSceneOptions{}};
  const synth::Observation ref = scene.observe(Eigen::Isometry3d::Identity());
  for (const ControllerKind kind : {ControllerKind::kJacobian, ControllerKind::kDecoupled, ControllerKind::kWeighted,
                                    ControllerKind::kPoint, ControllerKind::kStaged}) {
    ControllerOptions o;
    o.kind = kind;
    Controller by_kind(o, ref.keypoints, 0.13, 300.0);
    std::unique_ptr<ControlLaw> law;
    if (kind == ControllerKind::kStaged)
      law = std::make_unique<StagedLaw>(o, ref.keypoints, 0.13, 300.0);
    else if (kind == ControllerKind::kPoint)
      law = std::make_unique<PointLaw>(o, ref.keypoints, 0.13, 300.0);
    else
      law = std::make_unique<MomentLaw>(o, ref.keypoints, 0.13, 300.0);
    // A few steps from a displaced pose: the state (budget, phases, windows) evolves alike.
    Eigen::Isometry3d X = synth::pose_from_task(0.004, -0.003, 0.005, 1.0 * kDeg, -1.0 * kDeg, 5.0 * kDeg);
    for (int k = 0; k < 4; ++k) {
      const synth::Observation cur = scene.observe(X);
      const auto matches = test::match_by_id(ref, cur);
      const ControlOutput a = by_kind.step(verified(matches), cur.keypoints);
      const ControlOutput b = law->step(verified(matches), cur.keypoints);
      EXPECT_EQ(a.twist.value, b.twist.value) << controller_name(kind) << " step " << k;
      EXPECT_EQ(a.diagnostics.phase, b.diagnostics.phase);
      EXPECT_GT(a.twist.value.norm(), 0.0) << controller_name(kind);
      X = integrate_twist(X, a.twist.value, 1.0);
    }
  }
}

TEST(ControlLaws, EachLawTakesOnlyItsKindsAndOnlyTheStagedLawHasViews) {
  const std::vector<Keypoint> reference(10, Keypoint{1.0, 2.0, 0.0, 2.0});
  ControllerOptions o;
  o.kind = ControllerKind::kPoint;
  EXPECT_THROW(MomentLaw(o, reference, 0.13, 300.0), std::invalid_argument);
  o.kind = ControllerKind::kDecoupled;
  EXPECT_THROW(PointLaw(o, reference, 0.13, 300.0), std::invalid_argument);
  EXPECT_NO_THROW(MomentLaw(o, reference, 0.13, 300.0));
  MomentLaw moments(o, reference, 0.13, 300.0);
  EXPECT_EQ(moments.views(), 0);
  o.kind = ControllerKind::kStaged;
  StagedLaw staged(o, reference, 0.13, 300.0);
  EXPECT_EQ(staged.views(), 0);
  staged.set_views({ControllerView{reference, Eigen::Isometry3d::Identity()}});
  EXPECT_EQ(staged.views(), 1);
  // A view the law does not have: hold, with the reason.
  const std::vector<Match> none;
  const ControlOutput out = staged.step(MatchSet{none, true, 2}, {});
  EXPECT_EQ(out.diagnostics.hold_reason, HoldReason::kNoReferenceView);
  EXPECT_EQ(out.diagnostics.phase, Phase::kHold);
}

}  // namespace
}  // namespace siftservo::servo
