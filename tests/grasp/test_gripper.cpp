// Gripper: twist and motion limits measured on the palm, finger opening, grasps on the table.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "grasp_test_support.hpp"
#include "siftservo/grasp/gripper.hpp"
#include "siftservo/sim/types.hpp"

namespace siftservo::grasp {
namespace {

using test::palm_down;
using test::table_object;
using test::table_world;

struct Rates {
  double max_speed = 0, max_accel = 0, max_rate = 0, max_angular_accel = 0;
  Eigen::Vector3d last_v = Eigen::Vector3d::Zero(), last_w = Eigen::Vector3d::Zero();
};

/// Steps n times, measuring the camera's linear/angular speed and acceleration from its poses.
Rates measure(Gripper& g, int n, double h, Rates r = {}) {
  for (int i = 0; i < n; ++i) {
    const Eigen::Isometry3d a = g.camera_pose();
    g.step_n(1);
    const Eigen::Isometry3d b = g.camera_pose();
    const Eigen::Vector3d v = (b.translation() - a.translation()) / h;
    const Eigen::AngleAxisd aa(b.linear() * a.linear().transpose());
    const Eigen::Vector3d w = aa.axis() * aa.angle() / h;
    r.max_speed = std::max(r.max_speed, v.norm());
    r.max_rate = std::max(r.max_rate, w.norm());
    r.max_accel = std::max(r.max_accel, (v - r.last_v).norm() / h);
    r.max_angular_accel = std::max(r.max_angular_accel, (w - r.last_w).norm() / h);
    r.last_v = v;
    r.last_w = w;
  }
  return r;
}

TEST(Gripper, LinearTwistIsSpeedAndAccelerationLimited) {
  sim::World world(table_world({}));
  GripperDescription d;
  Gripper g(world, d, palm_down(0, 0, 1.3));
  const double h = world.time_step();
  const Eigen::Isometry3d X_WC0 = g.camera_pose();
  servo::Vector6d twist = servo::Vector6d::Zero();
  twist(2) = 1.0;  // along the optical axis, far over the limit
  g.command_camera_twist(twist);
  const Rates r = measure(g, 120, h);
  EXPECT_LE(r.max_speed, d.max_linear_speed * (1 + 1e-6));
  EXPECT_NEAR(r.last_v.norm(), d.max_linear_speed, 1e-6);
  EXPECT_LE(r.max_accel, d.max_linear_accel * (1 + 1e-6));
  EXPECT_GE(r.max_accel, d.max_linear_accel * 0.99);
  // Camera +Z is the optical axis: the camera moved down (palm pointing down), nothing else.
  const Eigen::Vector3d moved = g.camera_pose().translation() - X_WC0.translation();
  EXPECT_LT(moved.z(), -0.05);
  EXPECT_NEAR(moved.x(), 0.0, 1e-9);
  EXPECT_NEAR(moved.y(), 0.0, 1e-9);
  // Speed reached after v / a = 0.15 s: distance = 0.5 a t1^2 + v (T - t1).
  const double T = 120 * h, t1 = d.max_linear_speed / d.max_linear_accel;
  EXPECT_NEAR(-moved.z(), 0.5 * d.max_linear_accel * t1 * t1 + d.max_linear_speed * (T - t1), 2e-3);
  // Stop: decelerates within the limit and ends at rest.
  g.stop();
  EXPECT_FALSE(g.motion_done());
  const Rates s = measure(g, 60, h, r);
  EXPECT_TRUE(g.motion_done());
  EXPECT_LE(s.max_accel, d.max_linear_accel * (1 + 1e-6));
  EXPECT_EQ(g.camera_twist().norm(), 0.0);
}

TEST(Gripper, AngularTwistIsSpeedAndAccelerationLimited) {
  sim::World world(table_world({}));
  GripperDescription d;
  Gripper g(world, d, palm_down(0, 0, 1.3));
  const double h = world.time_step();
  const Eigen::Vector3d p_WC0 = g.camera_pose().translation();
  servo::Vector6d twist = servo::Vector6d::Zero();
  twist(5) = 5.0;  // about the optical axis
  g.command_camera_twist(twist);
  const Rates r = measure(g, 120, h);
  EXPECT_LE(r.max_rate, d.max_angular_speed * (1 + 1e-6));
  EXPECT_NEAR(r.last_w.norm(), d.max_angular_speed, 1e-6);
  EXPECT_LE(r.max_angular_accel, d.max_angular_accel * (1 + 1e-4));
  // Rotation about the optical axis keeps the camera centre in place.
  EXPECT_LT((g.camera_pose().translation() - p_WC0).norm(), 1e-6);
}

TEST(Gripper, PalmMotionIsStraightLimitedAndEndsAtTheGoal) {
  sim::World world(table_world({}));
  GripperDescription d;
  const Eigen::Isometry3d start = palm_down(0, 0, 1.3);
  Gripper g(world, d, start);
  Eigen::Isometry3d goal = start;
  goal.translation() += Eigen::Vector3d(0.08, -0.05, -0.1);
  goal.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix() * start.linear();
  const double speed = 0.05;
  g.command_palm_motion(goal, speed);
  const Eigen::Vector3d dir = (goal.translation() - start.translation()).normalized();
  double max_speed = 0, max_off_line = 0;
  int steps = 0;
  while (!g.motion_done() && steps < 2400) {
    const Eigen::Vector3d a = g.palm_pose().translation();
    g.step_n(1);
    ++steps;
    const Eigen::Vector3d b = g.palm_pose().translation();
    max_speed = std::max(max_speed, (b - a).norm() / world.time_step());
    const Eigen::Vector3d off = b - start.translation();
    max_off_line = std::max(max_off_line, (off - off.dot(dir) * dir).norm());
  }
  ASSERT_TRUE(g.motion_done());
  EXPECT_LE(max_speed, speed * (1 + 1e-6));
  EXPECT_LT(max_off_line, 1e-5);
  EXPECT_TRUE(g.palm_pose().isApprox(goal, 1e-12));
  // About 0.137 m at 0.05 m/s: a bit under 3 s plus the ramps.
  EXPECT_GT(steps * world.time_step(), 2.7);
  EXPECT_LT(steps * world.time_step(), 3.5);
}

TEST(Gripper, OpensAndClosesOnNothing) {
  sim::World world(table_world({}));
  GripperDescription d;
  Gripper g(world, d, palm_down(0, 0, 1.3));
  EXPECT_NEAR(g.opening(), d.max_opening, 1e-4);
  g.close();
  EXPECT_FALSE(g.fingers_settled());
  g.step(0.2);
  EXPECT_NEAR(g.opening(), d.max_opening - 2 * d.finger_speed * 0.2, 2e-3);  // both fingers move
  g.step(0.6);
  EXPECT_TRUE(g.fingers_settled());
  EXPECT_NEAR(g.opening(), 0.0, 1e-3);
  g.open();
  g.step(1.0);
  EXPECT_TRUE(g.fingers_settled());
  EXPECT_NEAR(g.opening(), d.max_opening, 1e-3);
  // Camera mount: on the palm face, looking along the fingers.
  const Eigen::Isometry3d X_PC = g.palm_pose().inverse() * g.camera_pose();
  EXPECT_TRUE(X_PC.isApprox(d.X_PC, 1e-12));
  EXPECT_EQ(g.draw_items().size(), 3U);
}

TEST(Gripper, OpenFingersAreOutsideTheDefaultImage) {
  GripperDescription d;
  const sim::PinholeCamera camera;  // 320 x 240, f = 300
  // Inner edge of finger "a" along its length, in camera coordinates.
  for (double z = 0.0; z <= d.finger_length; z += 0.01) {
    Eigen::Vector3d p_P(d.max_opening / 2, 0.0, d.palm_size.z() / 2 + z);
    const Eigen::Vector3d p_C = d.X_PC.inverse() * p_P;
    const auto px = camera.project(p_C);
    if (px) {
      EXPECT_GT(px->x(), camera.width - 0.5) << "z " << z;
    }
  }
}

TEST(Gripper, RejectsBadInput) {
  sim::World world(table_world({}));
  GripperDescription d;
  d.finger_force = -1.0;
  EXPECT_THROW(Gripper(world, d, palm_down(0, 0, 1.3)), sim::SimError);
  d = GripperDescription{};
  d.max_opening = std::nan("");
  EXPECT_THROW(Gripper(world, d, palm_down(0, 0, 1.3)), sim::SimError);
  d = GripperDescription{};
  Eigen::Isometry3d bad = palm_down(0, 0, 1.3);
  bad.linear() *= 2.0;
  EXPECT_THROW(Gripper(world, d, bad), sim::SimError);
  Gripper g(world, d, palm_down(0, 0, 1.3));
  servo::Vector6d twist = servo::Vector6d::Zero();
  twist(1) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(g.command_camera_twist(twist), sim::SimError);
  EXPECT_THROW(g.command_palm_motion(palm_down(0, 0, 1.0), 0.0), sim::SimError);
  EXPECT_THROW(g.step(-1.0), sim::SimError);
}

struct GraspCase {
  const char* name;
  Eigen::Vector3d size;
  double mass;
  bool cylinder;
};

/// Puts the open gripper around the object, closes, lifts 6 cm, holds 2 s. Returns the rise.
double grasp_and_hold(const GraspCase& c, bool* held_in_contact, double* final_opening) {
  sim::World world(table_world({table_object("target", c.size, c.mass, 0, 0, c.cylinder)}));
  world.step(0.5);  // settle on the table
  GripperDescription d;
  // Finger tips 1 cm above the table, or the palm face 1 cm above the top of a tall object.
  const double z_palm =
      std::max(test::palm_height_for_tips(d, 0.01), test::kTableTop + c.size.z() + 0.01 + d.palm_size.z() / 2);
  Gripper g(world, d, palm_down(0, 0, z_palm + 0.08));
  g.command_palm_motion(palm_down(0, 0, z_palm), 0.05);
  while (!g.motion_done()) g.step_n(1);
  g.close();
  g.step(0.1);
  while (!g.fingers_settled()) g.step_n(1);
  const double z0 = world.pose("target").translation().z();
  g.command_palm_motion(palm_down(0, 0, z_palm + 0.06), 0.05);
  while (!g.motion_done()) g.step_n(1);
  g.step(2.0);
  *held_in_contact = g.in_contact_with("target");
  *final_opening = g.opening();
  return world.pose("target").translation().z() - z0;
}

TEST(Gripper, GraspsAndHoldsTheAssetSizedObjects) {
  // Sizes and masses of the generated assets (assets/catalog.txt), grasped across their narrow
  // side: tea box, soup can, cracker box (0.06 x 0.16 x 0.21 laid across), bottle-like can.
  const GraspCase cases[] = {
      {"tea_box", {0.065, 0.15, 0.075}, 0.12, false},
      {"soup_can", {0.066, 0.066, 0.115}, 0.4, true},
      {"cracker_box", {0.06, 0.16, 0.21}, 0.25, false},
      {"water_bottle", {0.07, 0.07, 0.2}, 0.55, true},
  };
  for (const GraspCase& c : cases) {
    bool contact = false;
    double opening = 0;
    const double rise = grasp_and_hold(c, &contact, &opening);
    EXPECT_NEAR(rise, 0.06, 0.005) << c.name;
    EXPECT_TRUE(contact) << c.name;
    EXPECT_NEAR(opening, c.size.x(), 0.004) << c.name;
    std::printf("%s (%.2f kg): rise after a 2 s hold %.4f m, opening %.4f m\n", c.name, c.mass, rise, opening);
  }
}

TEST(Gripper, CentresAnOffCentreObjectAndHoldsItStill) {
  // A light, flat box 15 mm off the jaws' centre (the scenarios' small boxes): the fingers close
  // symmetrically like a parallel linkage, so the box ends centred and stays still during the hold.
  // (The rocking that the centring force removed showed in the episodes, not in this bench set-up:
  // e2e_multi_object_demo is its regression test.)
  sim::World world(table_world({table_object("target", {0.08, 0.10, 0.03}, 0.12, 0.015, 0.0)}));
  world.step(0.5);
  GripperDescription d;
  const double z_palm = test::palm_height_for_tips(d, 0.005);
  Gripper g(world, d, palm_down(0, 0, z_palm + 0.08));
  g.command_palm_motion(palm_down(0, 0, z_palm), 0.05);
  while (!g.motion_done()) g.step_n(1);
  g.close();
  g.step(0.1);
  while (!g.fingers_settled()) g.step_n(1);
  g.command_palm_motion(palm_down(0, 0, z_palm + 0.06), 0.05);
  while (!g.motion_done()) g.step_n(1);
  const auto offset = [&]() -> Eigen::Vector3d {
    return (g.palm_pose().inverse() * world.pose("target")).translation();
  };
  const Eigen::Vector3d held = offset();
  double drift = 0.0;
  for (int k = 0; k < 20; ++k) {
    g.step(0.1);
    drift = std::max(drift, (offset() - held).norm());
  }
  EXPECT_LT(std::abs(held.x()), 0.003);  // centred between the pads
  EXPECT_LT(drift, 0.002);               // still during the 2 s hold
  EXPECT_TRUE(g.in_contact_with("target"));
}

TEST(Gripper, IsDeterministic) {
  auto run = [] {
    sim::World world(table_world({table_object("target", {0.065, 0.15, 0.075}, 0.12)}));
    GripperDescription d;
    const double z_palm = test::palm_height_for_tips(d, 0.01);
    Gripper g(world, d, palm_down(0.003, 0.002, z_palm + 0.05));
    servo::Vector6d twist;
    twist << 0.01, -0.02, 0.05, 0.1, -0.05, 0.3;
    g.command_camera_twist(twist);
    g.step(0.5);
    g.command_palm_motion(palm_down(0.0, 0.0, z_palm), 0.05);
    g.step(1.5);
    g.close();
    g.step(1.0);
    return std::make_pair(g.palm_pose(), world.pose("target"));
  };
  const auto a = run();
  const auto b = run();
  EXPECT_EQ(a.first.matrix(), b.first.matrix());
  EXPECT_EQ(a.second.matrix(), b.second.matrix());
}

}  // namespace
}  // namespace siftservo::grasp

namespace siftservo::grasp {
namespace {

// The carrier frame: a stop holds the palm still relative to it (moving at its velocity), a palm
// motion's goal moves with it and is reached at rest in it, and zero carrier is today's behaviour.
TEST(Gripper, CommandsAreRelativeToTheCarrierFrame) {
  sim::World world(test::table_world({}));
  GripperDescription d;
  const Eigen::Isometry3d X0 = test::palm_down(0.0, 0.0, 1.1);
  Gripper g(world, d, X0);
  const Eigen::Vector3d v(0.03, -0.02, 0.0);
  g.set_carrier_velocity(v);
  EXPECT_EQ(g.carrier_velocity(), v);
  g.stop();
  g.step(1.0);
  EXPECT_TRUE(g.motion_done());
  const Eigen::Vector3d p1 = g.palm_pose().translation();
  g.step(1.0);
  EXPECT_NEAR(((g.palm_pose().translation() - p1) - v).norm(), 0.0, 1e-9);
  // A goal 5 cm down in the moving frame: reached there, at rest in the frame.
  Eigen::Isometry3d goal = g.palm_pose();
  goal.translation().z() -= 0.05;
  g.command_palm_motion(goal, 0.05);
  const double t0 = world.time();
  int guard = 0;
  while (!g.motion_done() && ++guard < 240 * 10) g.step_n(1);
  ASSERT_TRUE(g.motion_done());
  const Eigen::Vector3d expected = goal.translation() + v * (world.time() - t0);
  EXPECT_NEAR((g.palm_pose().translation() - expected).norm(), 0.0, 1e-6);
  // Dropped: the palm comes to rest in the world.
  g.set_carrier_velocity(Eigen::Vector3d::Zero());
  g.stop();
  g.step(1.0);
  EXPECT_TRUE(g.motion_done());
  EXPECT_TRUE(g.camera_twist().isZero(0.0));
  EXPECT_THROW(g.set_carrier_velocity(Eigen::Vector3d(NAN, 0, 0)), sim::SimError);
}

}  // namespace
}  // namespace siftservo::grasp
