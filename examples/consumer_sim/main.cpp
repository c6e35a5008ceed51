// The installed simulator from a project of its own: a table world, the 6-DOF arm carrying the
// gripper, a straight-line palm motion through the arm's joints, and where the palm ended.
#include <cmath>
#include <cstdio>
#include <exception>
#include <numbers>

#include "siftservo/grasp/gripper.hpp"
#include "siftservo/robot/kinematics.hpp"
#include "siftservo/sim/world.hpp"

int main() {
  using namespace siftservo;
  try {
    sim::WorldDescription world_description;
    world_description.table.top_height = 0.75;
    sim::World world(world_description);

    // The palm pointing down 25 cm above the table; the arm's base 0.45 m away, facing it.
    Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
    X_WP.linear() = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix();
    X_WP.translation() = Eigen::Vector3d(0.0, 0.0, 1.0);
    grasp::GripperDescription gripper;
    grasp::ArmMount mount;
    mount.model = robot::load_urdf(robot::builtin_robot_file("arm6"));
    mount.X_WB.translation() = Eigen::Vector3d(-0.45, 0.0, 0.75);
    mount.X_WB.linear() = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const robot::IkResult ik = robot::solve_ik(mount.model, mount.X_WB.inverse() * X_WP, gripper.X_FP);
    if (!ik.converged) {
      std::printf("no joint solution for the start\n");
      return 1;
    }
    mount.q0 = ik.q;
    grasp::Gripper g(world, gripper, mount);

    Eigen::Isometry3d goal = X_WP;
    goal.translation() += Eigen::Vector3d(0.05, -0.04, -0.06);
    g.command_palm_motion(goal, 0.05);
    for (int i = 0; i < 4800 && !g.motion_done(); ++i) g.step_n(1);
    const double error = (g.palm_pose().translation() - goal.translation()).norm();
    std::printf("arm %s, %d joints; palm %.2f mm from the goal after %.2f s; fault: %s\n",
                g.arm()->model().name.c_str(), g.arm()->model().dofs(), 1e3 * error, world.time(),
                g.fault().empty() ? "none" : g.fault().c_str());
    if (!g.motion_done() || error > 5e-4 || !g.fault().empty()) return 1;
    std::printf("ok\n");
    return 0;
  } catch (const std::exception& e) {
    std::printf("error: %s\n", e.what());
    return 1;
  }
}
