// Sequencer: servo-step counting, lost-feature timeout, and whole grasps on the table.
#include <gtest/gtest.h>

#include <cstdio>

#include "grasp_test_support.hpp"
#include "siftservo/grasp/sequencer.hpp"
#include "siftservo/sim/types.hpp"

namespace siftservo::grasp {
namespace {

using test::palm_down;
using test::table_object;
using test::table_world;

SequencerOptions options() {
  SequencerOptions o;
  o.translation_tolerance = 0.01;
  o.rotation_tolerance = 0.02;
  o.settle_steps = 3;
  o.lost_timeout = 1.0;
  return o;
}

ServoResidual near(double translation, double rotation = 0.0) { return {translation, rotation, true, ""}; }

/// The servo converged with the camera where the gripper stands: settle_steps good steps, a
/// tenth of a second apart, take the sequencer to APPROACH.
void converge(Gripper& g, Sequencer& s, const sim::World& world) {
  s.reset(world.time());
  for (int k = 0; k < s.options().settle_steps; ++k) {
    g.step(0.1);
    s.on_servo_step(near(0.001), true, world.time());
  }
  EXPECT_EQ(s.state(), State::kApproach);
}

TEST(Sequencer, NeedsKConsecutiveStepsWithinTolerance) {
  Sequencer s(options());
  s.reset(0.0);
  const double errors[] = {0.5, 0.005, 0.008, 0.02, 0.009, 0.001};
  double t = 0.0;
  for (double e : errors) {
    s.on_servo_step(near(e), true, t += 0.1);
    EXPECT_EQ(s.state(), State::kServo) << e;
  }
  EXPECT_EQ(s.settled_steps(), 2);
  s.on_servo_step(near(0.01, 0.02), true, t += 0.1);  // at both tolerances counts
  EXPECT_EQ(s.state(), State::kApproach);
  EXPECT_EQ(std::string(to_string(s.state())), "APPROACH");
  // Further servo steps are ignored.
  s.on_servo_step(near(1.0), false, t += 0.1);
  EXPECT_EQ(s.state(), State::kApproach);
}

// Within tolerance on an estimate the features cannot support is not convergence: it does not
// count, and a run of such steps fails with the doubt as the reason.
TEST(Sequencer, LowConfidenceNeverConverges) {
  SequencerOptions o = options();
  o.low_confidence_steps = 4;
  Sequencer s(o);
  s.reset(0.0);
  double t = 0.0;
  const ServoResidual doubtful{0.0001, 0.0, false, "features cover 4 % of the reference face"};
  for (int k = 0; k < 3; ++k) s.on_servo_step(doubtful, true, t += 0.1);
  EXPECT_EQ(s.state(), State::kServo);
  EXPECT_EQ(s.settled_steps(), 0);
  // A confident step in between restarts the doubt count.
  s.on_servo_step(near(0.0001), true, t += 0.1);
  EXPECT_EQ(s.settled_steps(), 1);
  for (int k = 0; k < 3; ++k) s.on_servo_step(doubtful, true, t += 0.1);
  EXPECT_EQ(s.state(), State::kServo);
  // Out of tolerance and doubtful: still servoing, the count is not advanced.
  s.on_servo_step({0.5, 0.0, false, "x"}, true, t += 0.1);
  s.on_servo_step(doubtful, true, t += 0.1);
  s.on_servo_step(doubtful, true, t += 0.1);
  s.on_servo_step(doubtful, true, t += 0.1);
  EXPECT_EQ(s.state(), State::kServo);
  s.on_servo_step(doubtful, true, t += 0.1);
  EXPECT_EQ(s.state(), State::kFailed);
  EXPECT_EQ(s.failure(), "SERVO: low confidence: features cover 4 % of the reference face");
}

TEST(Sequencer, TranslationAndRotationHaveTheirOwnTolerances) {
  // 0.015 rad is within the rotation tolerance (0.02) but would not be within the translation
  // one (0.01): the two parts are not compared against one number.
  Sequencer s(options());
  s.reset(0.0);
  double t = 0.0;
  s.on_servo_step(near(0.001, 0.015), true, t += 0.1);
  s.on_servo_step(near(0.001, 0.015), true, t += 0.1);
  EXPECT_EQ(s.settled_steps(), 2);
  s.on_servo_step(near(0.001, 0.025), true, t += 0.1);  // rotation out: the count restarts
  EXPECT_EQ(s.settled_steps(), 0);
  s.on_servo_step(near(0.012, 0.0), true, t += 0.1);  // translation out
  EXPECT_EQ(s.settled_steps(), 0);
  s.on_servo_step(near(-0.009, -0.019), true, t += 0.1);  // signs do not matter
  EXPECT_EQ(s.settled_steps(), 1);
  s.on_servo_step(near(0.0, std::nan("")), true, t += 0.1);  // a NaN part counts as lost
  EXPECT_EQ(s.settled_steps(), 0);
  EXPECT_EQ(s.state(), State::kServo);
}

TEST(Sequencer, LostFeaturesWaitThenResumeOrTimeOut) {
  Sequencer s(options());
  s.reset(0.0);
  s.on_servo_step(near(0.001), true, 0.1);
  s.on_servo_step(near(0.001), true, 0.2);
  // Lost for 0.9 s: waits, the count starts again.
  for (double t = 0.3; t < 1.15; t += 0.1) s.on_servo_step(near(0.0), false, t);
  EXPECT_EQ(s.state(), State::kServo);
  EXPECT_EQ(s.settled_steps(), 0);
  s.on_servo_step(near(0.001), true, 1.3);
  s.on_servo_step(near(0.001), true, 1.4);
  EXPECT_EQ(s.state(), State::kServo);
  // Lost for 1 s: FAILED with the reason.
  for (double t = 1.5; t <= 2.55; t += 0.1) s.on_servo_step(near(0.0), false, t);
  EXPECT_EQ(s.state(), State::kFailed);
  EXPECT_TRUE(s.finished());
  EXPECT_NE(s.failure().find("features lost"), std::string::npos) << s.failure();
  EXPECT_NE(s.failure().find("SERVO"), std::string::npos) << s.failure();
  // A NaN error counts as lost; reset starts over.
  s.reset(3.0);
  EXPECT_EQ(s.state(), State::kServo);
  EXPECT_TRUE(s.failure().empty());
  s.on_servo_step(near(std::nan("")), true, 3.1);
  EXPECT_EQ(s.settled_steps(), 0);
}

TEST(Sequencer, RejectsBadOptions) {
  SequencerOptions o = options();
  o.settle_steps = 0;
  EXPECT_THROW(Sequencer{o}, sim::SimError);
  o = options();
  o.lost_timeout = -1;
  EXPECT_THROW(Sequencer{o}, sim::SimError);
  o = options();
  o.rotation_tolerance = -0.1;
  EXPECT_THROW(Sequencer{o}, sim::SimError);
  o = options();
  o.translation_tolerance = std::nan("");
  EXPECT_THROW(Sequencer{o}, sim::SimError);
  o = options();
  o.X_W_drop.translation().x() = std::nan("");
  EXPECT_THROW(Sequencer{o}, sim::SimError);
}

struct Episode {
  State state;
  std::string failure;
  bool grasped;
  double lift;
  Eigen::Vector3d object_end;
  double time;
};

TEST(Sequencer, TaughtApproachOffset) {
  GripperDescription d;  // camera on the palm face, tips 0.10 m ahead of it
  // Low box: the tips stop 1 cm above the table: 0.075 + 0.13 - 0.10 - 0.01.
  EXPECT_NEAR(taught_approach_offset(d, 0.13, 0.075), 0.095, 1e-12);
  // Tall box: the palm face stops 1 cm above its top.
  EXPECT_NEAR(taught_approach_offset(d, 0.13, 0.27), 0.12, 1e-12);
  EXPECT_EQ(taught_approach_offset(d, 0.005, 0.27), 0.0);
  EXPECT_THROW((void)taught_approach_offset(d, -0.13, 0.075), sim::SimError);
}

/// One target: servo already converged with the camera at the reference pose 130 mm above the
/// object's top (fed as K good steps), then update() until finished. object_x: where the object
/// stands (0 = under the gripper).
Episode run_grasp(double object_x, const Eigen::Vector3d& size = {0.065, 0.15, 0.075}, double mass = 0.12,
                  bool cylinder = false) {
  sim::World world(table_world({table_object("target", size, mass, object_x, 0.0, cylinder)}));
  world.step(0.3);
  GripperDescription d;
  SequencerOptions o = options();
  const double reference_distance = 0.13;
  o.approach_offset = taught_approach_offset(d, reference_distance, size.z());
  const double z_camera = test::kTableTop + size.z() + reference_distance;
  const double z_palm = z_camera + d.X_PC.translation().z();  // palm z points down
  o.X_W_drop = palm_down(0.0, 0.25, z_palm - o.approach_offset + 0.02);
  Gripper g(world, d, palm_down(0, 0, z_palm));
  Sequencer s(o);
  converge(g, s, world);
  int guard = 0;
  while (!s.finished() && ++guard < 240 * 30) {
    s.update(g, world, "target", world.time());
    g.step(world.time_step());
  }
  g.step(0.5);  // let a released object settle
  return {s.state(), s.failure(), s.grasped(), s.lift_height_m(), world.pose("target").translation(), world.time()};
}

TEST(Sequencer, GraspsLiftsHoldsAndPlaces) {
  const Episode e = run_grasp(0.0);
  EXPECT_EQ(e.state, State::kDone) << e.failure;
  EXPECT_TRUE(e.grasped);
  EXPECT_GE(e.lift, 0.05);
  EXPECT_NEAR(e.lift, 0.06, 0.005);
  // Placed in the drop zone, standing on the table.
  EXPECT_NEAR(e.object_end.y(), 0.25, 0.01);
  EXPECT_NEAR(e.object_end.z(), test::kTableTop + 0.075 / 2, 0.005);
  EXPECT_LT(e.time, 15.0);
}

TEST(Sequencer, GraspsTheCanAndTheTallBox) {
  struct Case {
    const char* name;
    Eigen::Vector3d size;
    double mass;
    bool cylinder;
  };
  const Case cases[] = {{"soup_can", {0.066, 0.066, 0.115}, 0.4, true},
                        {"cereal_box", {0.07, 0.19, 0.27}, 0.4, false},
                        {"water_bottle", {0.07, 0.07, 0.2}, 0.55, true}};
  for (const Case& c : cases) {
    const Episode e = run_grasp(0.0, c.size, c.mass, c.cylinder);
    EXPECT_EQ(e.state, State::kDone) << c.name << ": " << e.failure;
    EXPECT_TRUE(e.grasped) << c.name;
    EXPECT_NEAR(e.lift, 0.06, 0.005) << c.name;
    EXPECT_NEAR(e.object_end.y(), 0.25, 0.01) << c.name;
    std::printf("%s: lift %.4f m, placed at (%.3f, %.3f), t = %.2f s\n", c.name, e.lift, e.object_end.x(),
                e.object_end.y(), e.time);
  }
}

TEST(Sequencer, ClosingOnNothingFailsTheCheck) {
  const Episode e = run_grasp(0.3);  // the object is elsewhere
  EXPECT_EQ(e.state, State::kFailed);
  EXPECT_FALSE(e.grasped);
  EXPECT_NEAR(e.lift, 0.0, 1e-3);
  EXPECT_NE(e.failure.find("VERIFY"), std::string::npos) << e.failure;
  EXPECT_NE(e.failure.find("rose"), std::string::npos) << e.failure;
}

TEST(Sequencer, IsDeterministic) {
  const Episode a = run_grasp(0.004);
  const Episode b = run_grasp(0.004);
  EXPECT_EQ(a.object_end, b.object_end);
  EXPECT_EQ(a.lift, b.lift);
  EXPECT_EQ(a.time, b.time);
}

}  // namespace
}  // namespace siftservo::grasp

namespace siftservo::grasp {
namespace {

/// A box on a belt at 40 mm/s along the jaws, the gripper above it (`carried`: moving with the
/// belt, the carrier dropped once the box is off the belt, as demo::Episode does).
Episode run_grasp_on_belt(bool carried) {
  const Eigen::Vector3d size(0.065, 0.15, 0.075), v(0.04, 0.0, 0.0);
  sim::WorldDescription w = table_world({table_object("target", size, 0.12, -0.25, 0.0)});
  sim::ConveyorDescription belt;
  belt.size = {1.0, 0.25, 0.02};
  belt.velocity = {{0.0, v}};
  w.conveyor = belt;
  w.objects[0].X_WO.translation().z() += belt.size.z() + 0.001;
  sim::World world(w);
  world.step(0.3);
  GripperDescription d;
  SequencerOptions o = options();
  const double reference_distance = 0.13;
  o.approach_offset = taught_approach_offset(d, reference_distance, size.z());
  const double top = test::kTableTop + belt.size.z();
  const double z_palm = top + size.z() + reference_distance + d.X_PC.translation().z();
  o.X_W_drop = palm_down(0.0, 0.3, z_palm - o.approach_offset + 0.02);
  Gripper g(world, d, palm_down(world.pose("target").translation().x(), 0, z_palm));
  if (carried) g.set_carrier_velocity(v);
  g.stop();
  Sequencer s(o);
  converge(g, s, world);
  int guard = 0;
  while (!s.finished() && ++guard < 240 * 40) {
    s.update(g, world, "target", world.time());
    if (carried && s.state() == State::kLift && !world.on_conveyor("target"))
      g.set_carrier_velocity(Eigen::Vector3d::Zero());
    g.step(world.time_step());
  }
  return {s.state(), s.failure(), s.grasped(), s.lift_height_m(), world.pose("target").translation(), world.time()};
}

// Grasp on the move: with the belt's velocity added to the palm's motion (and dropped once the box
// is off the belt) the box is grasped, lifted off the belt and placed in the drop zone.
TEST(Sequencer, GraspsABoxOnAMovingBeltWhenCarriedAlong) {
  const Episode moving = run_grasp_on_belt(true);
  EXPECT_EQ(moving.state, State::kDone) << moving.failure;
  EXPECT_TRUE(moving.grasped);
  EXPECT_GE(moving.lift, 0.05);
  EXPECT_NEAR(moving.object_end.y(), 0.3, 0.02);
  EXPECT_LT(moving.object_end.z(), test::kTableTop + 0.075 / 2 + 0.01);  // on the table in the drop zone
}

}  // namespace
}  // namespace siftservo::grasp

namespace siftservo::grasp {
namespace {

/// The yaw of a box relative to the closed jaws after the close (rad), the box yawed by `yaw` and
/// shifted by `dx` across the jaws before; and whether it was grasped and held.
std::pair<double, bool> squared_yaw(double yaw, double dx) {
  const Eigen::Vector3d size(0.065, 0.15, 0.075);
  sim::ObjectDescription o = table_object("target", size, 0.12, dx, 0.0);
  o.X_WO.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  sim::World world(table_world({o}));
  world.step(0.3);
  GripperDescription d;
  SequencerOptions so = options();
  so.approach_offset = taught_approach_offset(d, 0.13, size.z());
  const double z_palm = test::kTableTop + size.z() + 0.13 + d.X_PC.translation().z();
  so.X_W_drop = palm_down(0.0, 0.25, z_palm - so.approach_offset + 0.02);
  Gripper g(world, d, palm_down(0, 0, z_palm));
  Sequencer s(so);
  converge(g, s, world);
  double relative = 0.0;
  int guard = 0;
  while (!s.finished() && ++guard < 240 * 30) {
    s.update(g, world, "target", world.time());
    if (s.state() == State::kVerify) {
      const Eigen::Matrix3d R = g.palm_pose().linear().transpose() * world.pose("target").linear();
      relative = std::atan2(R(1, 0), R(0, 0));
    }
    g.step(world.time_step());
  }
  // The box's x axis against the jaw axis (either sense).
  relative = std::remainder(relative, 3.14159265358979323846);
  return {std::abs(relative), s.grasped()};
}

// Measured: the closing jaws do not square a yawed box (friction holds it at its yaw), yet the
// grasp holds it. The capture region's yaw is therefore the one whose footprint fits between the
// open jaws; at that yaw (and 5 mm off across the jaws) the box is grasped and held, at its yaw.
TEST(Sequencer, AGraspToleratesTheCaptureYaw) {
  GripperDescription d;
  const CaptureRegion r = capture_region(d, 0.065, 0.15, 0.13, taught_approach_offset(d, 0.13, 0.075));
  EXPECT_GT(r.yaw, 15.0 * M_PI / 180.0);
  for (const double yaw : {-r.yaw, 0.5 * r.yaw, r.yaw}) {
    const auto [left, grasped] = squared_yaw(yaw, 0.005);
    EXPECT_TRUE(grasped) << yaw * 180.0 / M_PI;
    EXPECT_NEAR(left, std::abs(yaw), 2.0 * M_PI / 180.0) << yaw * 180.0 / M_PI;  // not squared
  }
}

TEST(Sequencer, CaptureRegionFromTheGripperAndTheObject) {
  GripperDescription d;  // 130 mm opening, 25 mm wide pads
  const double offset = taught_approach_offset(d, 0.13, 0.075);
  const CaptureRegion r = capture_region(d, 0.06, 0.15, 0.13, offset);
  EXPECT_NEAR(r.across, 0.5 * (0.13 - 0.06) - 0.005, 1e-12);
  EXPECT_NEAR(r.along, 0.5 * (0.15 - 0.025) - 0.005, 1e-12);
  EXPECT_NEAR(r.depth, 0.008, 1e-12);
  EXPECT_GT(r.grasp_depth, 0.13);  // below the top face, above the tips
  EXPECT_GT(r.tilt, 0.0);
  EXPECT_LE(r.tilt, kMaxCaptureTilt);
  EXPECT_EQ(capture_region(d, 0.14, 0.15, 0.13, offset).across, 0.0);  // wider than the opening
  EXPECT_THROW((void)capture_region(d, -0.01, 0.15, 0.13, offset), sim::SimError);
}

// The grasp stop: the grasp point's error and two standard deviations within the region. A tilt
// of the camera about the face point (an orbit) leaves the grasp point nearly in place.
TEST(Sequencer, WithinCaptureJudgesTheGraspPointWithItsUncertainty) {
  CaptureRegion r;
  r.across = 0.03;
  r.along = 0.05;
  r.depth = 0.008;
  r.yaw = 0.17;
  r.tilt = 0.2;
  r.grasp_depth = 0.16;
  servo::Confidence c;
  c.pixel_sigma = 0.1;
  c.information = Eigen::Matrix<double, 6, 6>::Identity() * 1e8;  // sigma 1e-5 on every axis
  servo::Vector6d e = servo::Vector6d::Zero();
  EXPECT_TRUE(within_capture(r, e, c));
  e(0) = 0.02;  // 20 mm across: inside 30 mm
  EXPECT_TRUE(within_capture(r, e, c));
  // The camera 16 mm to +x and tilted by -0.1 rad about y: the grasp point at 0.16 m moves by
  // t_x + d w_y = 0.016 - 0.016 = 0.
  e << 0.016, 0, 0, 0, -0.1, 0;
  EXPECT_TRUE(within_capture(r, e, c));
  e << 0.016, 0, 0, 0, 0.1, 0;  // the other way: 32 mm, outside
  std::string why;
  EXPECT_FALSE(within_capture(r, e, c, 2.0, &why));
  EXPECT_NE(why.find("x at the grasp point 32.00"), std::string::npos) << why;
  // An unconstrained direction is never inside.
  servo::Confidence none;
  EXPECT_FALSE(within_capture(r, servo::Vector6d::Zero(), none));
}

}  // namespace
}  // namespace siftservo::grasp
