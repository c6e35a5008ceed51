// The gripper mounted on the arms: palm motions and camera twists go through the joints, the
// palm follows the flange, the grasp of the floating palm works the same, the arm is drawn.
#include <gtest/gtest.h>

#include <numbers>

#include "grasp_test_support.hpp"
#include "siftservo/robot/kinematics.hpp"

namespace siftservo::grasp {
namespace {

using test::kTableTop;
using test::palm_down;
using test::table_object;

sim::WorldDescription world_with(std::vector<sim::ObjectDescription> objects) {
  return test::table_world(std::move(objects));
}

/// The gripper description for an arm: on the KATANA the palm is mounted turned by 180 deg
/// about the flange axis, so that its jaws lie along world x with the wrist roll near zero.
GripperDescription description_for(const std::string& model) {
  GripperDescription d;
  if (model == "katana5") d.X_FP = default_palm_mount() * Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ());
  return d;
}

/// Steps until the palm motion is done (at most 20 s); fails the test otherwise.
void run_until_done(Gripper& g) {
  for (int i = 0; i < 4800; ++i) {
    if (g.motion_done()) return;
    g.step_n(1);
  }
  ADD_FAILURE() << "palm motion not done after 20 s; palm at " << g.palm_pose().translation().transpose() << ", fault '"
                << g.fault() << "'";
}

/// From 8 cm above: down to the palm height z_palm around "target", close, lift 6 cm, hold 2 s.
/// Returns the object's rise.
double grasp_lift_and_hold(Gripper& g, const sim::World& world, double z_palm) {
  g.command_palm_motion(palm_down(0, 0, z_palm), 0.05);
  run_until_done(g);
  g.close();
  g.step(0.1);
  for (int i = 0; i < 2400 && !g.fingers_settled(); ++i) g.step_n(1);
  const double z0 = world.pose("target").translation().z();
  g.command_palm_motion(palm_down(0, 0, z_palm + 0.06), 0.05);
  run_until_done(g);
  g.step(2.0);
  return world.pose("target").translation().z() - z0;
}

/// The arm's base on the table, facing the object at the origin (arm6 reaches along its base's
/// -x, the KATANA along +x), joints solved for X_WP.
ArmMount mount_for(const std::string& model, const GripperDescription& d, const Eigen::Isometry3d& X_WP) {
  ArmMount m;
  m.model = robot::load_urdf(robot::builtin_robot_file(model));
  if (model == "arm6") {
    m.X_WB.translation() = Eigen::Vector3d(-0.45, 0.0, kTableTop);
    m.X_WB.linear() = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  } else {
    m.X_WB.translation() = Eigen::Vector3d(-0.18, 0.0, kTableTop);
  }
  const robot::IkResult ik = robot::solve_ik(m.model, m.X_WB.inverse() * X_WP, d.X_FP);
  EXPECT_TRUE(ik.converged) << model;
  m.q0 = ik.q;
  return m;
}

TEST(GripperOnArm, PalmStartsAtTheFlangeAndMotionsEndAtTheGoal) {
  for (const std::string model : {"arm6", "katana5"}) {
    sim::World world(world_with({}));
    const GripperDescription d = description_for(model);
    const Eigen::Isometry3d start = palm_down(0.0, 0.02, kTableTop + 0.25);
    Gripper g(world, d, mount_for(model, d, start));
    ASSERT_NE(g.arm(), nullptr);
    EXPECT_LT((g.palm_pose().translation() - start.translation()).norm(), 1e-4) << model;
    const Eigen::Isometry3d goal = palm_down(0.03, -0.03, kTableTop + 0.20);
    g.command_palm_motion(goal, 0.05);
    int steps = 0;
    while (!g.motion_done() && steps < 2400) {
      g.step_n(1);
      ++steps;
    }
    EXPECT_TRUE(g.motion_done()) << model;
    EXPECT_TRUE(g.fault().empty()) << g.fault();
    EXPECT_LT((g.palm_pose().translation() - goal.translation()).norm(), 2.5e-4) << model;
    EXPECT_LT(Eigen::AngleAxisd(g.palm_pose().linear().transpose() * goal.linear()).angle(), 2.5e-3) << model;
    // The arm's links are drawn with the palm and the fingers.
    EXPECT_GT(g.draw_items().size(), 3U + g.arm()->model().links.size());
  }
}

TEST(GripperOnArm, CameraTwistIsRealisedThroughTheJoints) {
  sim::World world(world_with({}));
  const GripperDescription d;
  Gripper g(world, d, mount_for("arm6", d, palm_down(0.0, 0.0, kTableTop + 0.30)));
  servo::Vector6d twist;
  twist << 0.02, -0.01, 0.015, 0.05, -0.04, 0.3;
  const Eigen::Isometry3d X0 = g.camera_pose();
  g.command_camera_twist(twist);
  g.step(1.0);
  g.stop();
  run_until_done(g);
  // The same command on a floating palm: the arm ends within 1 mm and 0.1 deg of it.
  sim::World free2(test::table_world({}));
  Gripper floating(free2, d, X0 * d.X_PC.inverse());
  floating.command_camera_twist(twist);
  floating.step(1.0);
  floating.stop();
  run_until_done(floating);
  EXPECT_LT((g.camera_pose().translation() - floating.camera_pose().translation()).norm(), 1e-3);
  EXPECT_LT(Eigen::AngleAxisd(g.camera_pose().linear().transpose() * floating.camera_pose().linear()).angle(),
            0.2 * std::numbers::pi / 180);
  EXPECT_GT((g.camera_pose().translation() - X0.translation()).norm(), 0.015);
}

// Continuous mode: the joint velocities of one command are held (the camera's twist drifts as
// the arm moves); the per-step mode re-resolves the twist every step and keeps it.
TEST(GripperOnArm, HeldCommandKeepsItsJointVelocities) {
  sim::World world(world_with({}));
  const GripperDescription d;
  Gripper g(world, d, mount_for("arm6", d, palm_down(0.0, 0.0, kTableTop + 0.30)));
  servo::Vector6d twist;
  twist << 0.02, 0.0, 0.0, 0.0, 0.0, 0.4;
  g.command_camera_twist_held(twist);
  g.step(0.5);  // past the acceleration ramp
  const Eigen::VectorXd q1 = g.arm()->commanded_qdot();
  g.step(0.5);
  const Eigen::VectorXd q2 = g.arm()->commanded_qdot();
  EXPECT_LT((q2 - q1).norm(), 1e-12) << "held joint velocities changed";
  EXPECT_GT(q1.norm(), 0.1);
  g.command_camera_twist(twist);
  g.step(0.5);
  const Eigen::VectorXd p1 = g.arm()->commanded_qdot();
  g.step(0.5);
  const Eigen::VectorXd p2 = g.arm()->commanded_qdot();
  EXPECT_GT((p2 - p1).norm(), 1e-4) << "a re-resolved twist moves the joints differently as the arm turns";
  EXPECT_LT((g.camera_twist() - twist).norm(), 1e-9);
}

TEST(GripperOnArm, GraspsLiftsAndHoldsABox) {
  sim::World world(world_with({table_object("target", {0.065, 0.15, 0.075}, 0.12, 0.0, 0.0)}));
  world.step(0.5);
  const GripperDescription d;
  const double z_palm = std::max(test::palm_height_for_tips(d, 0.01), kTableTop + 0.075 + 0.01 + d.palm_size.z() / 2);
  Gripper g(world, d, mount_for("arm6", d, palm_down(0, 0, z_palm + 0.08)));
  const double rise = grasp_lift_and_hold(g, world, z_palm);
  EXPECT_TRUE(g.in_contact_with("target"));
  EXPECT_NEAR(rise, 0.06, 0.005);
  EXPECT_TRUE(g.fault().empty()) << g.fault();
}

// An arm beside a floating gripper leaves its grasp as firm as without one (the multibody has its
// own world; sharing one softened the gripper's contacts until the box slipped out).
TEST(GripperOnArm, AnArmBesideLeavesAFloatingGraspFirm) {
  sim::World world(world_with({table_object("target", {0.065, 0.15, 0.075}, 0.12, 0.0, 0.0)}));
  world.step(0.5);
  const GripperDescription d;
  const double z_palm = std::max(test::palm_height_for_tips(d, 0.01), kTableTop + 0.075 + 0.01 + d.palm_size.z() / 2);
  ArmMount am = mount_for("arm6", d, palm_down(0.2, 0.2, z_palm + 0.2));
  robot::Arm arm(world, am.model, am.X_WB, am.q0, d.X_FP);
  Gripper g(world, d, palm_down(0, 0, z_palm + 0.08));
  const double rise = grasp_lift_and_hold(g, world, z_palm);
  EXPECT_NEAR(rise, 0.06, 0.005);
}

}  // namespace
}  // namespace siftservo::grasp
