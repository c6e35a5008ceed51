// The arms: URDF reading and its errors, forward kinematics against independent products of the
// published geometry, the Jacobian against finite differences, Bullet's multibody against our
// kinematics, twist tracking, joint limits, 5-DOF behaviour, reach and fault reasons.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <numbers>
#include <random>

#include "siftservo/robot/arm.hpp"
#include "siftservo/robot/kinematics.hpp"
#include "siftservo/robot/model.hpp"
#include "siftservo/sim/world.hpp"

namespace siftservo::robot {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTableTop = 0.75;

RobotModel arm6() { return load_urdf(builtin_robot_file("arm6")); }
RobotModel katana5() { return load_urdf(builtin_robot_file("katana5")); }

Eigen::VectorXd random_q(const RobotModel& m, std::mt19937& rng) {
  const Eigen::VectorXd lo = m.lower_limits(), hi = m.upper_limits();
  Eigen::VectorXd q(m.dofs());
  for (int j = 0; j < m.dofs(); ++j) {
    // Stay within +-pi where the ranges are wider: the interesting part of the workspace.
    const double a = std::max(lo(j), -kPi), b = std::min(hi(j), kPi);
    q(j) = std::uniform_real_distribution<double>(a, b)(rng);
  }
  return q;
}

Eigen::Isometry3d rot_z(double a) { return Eigen::Isometry3d(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ())); }
Eigen::Isometry3d rot_x(double a) { return Eigen::Isometry3d(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX())); }
Eigen::Isometry3d trans(double x, double y, double z) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

TEST(RobotModel, BuiltinArmsLoad) {
  const RobotModel a = arm6();
  EXPECT_EQ(a.dofs(), 6);
  EXPECT_EQ(a.links.back().name, "tool0");
  const RobotModel k = katana5();
  EXPECT_EQ(k.dofs(), 5);
  EXPECT_EQ(k.joint_names(), (std::vector<std::string>{"base_yaw", "shoulder", "elbow", "wrist_pitch", "wrist_roll"}));
  for (const RobotModel* m : {&a, &k}) {
    for (const Link& l : m->links) EXPECT_GT(l.mass, 0.0) << l.name;
    EXPECT_TRUE((m->velocity_limits().array() > 0).all());
    EXPECT_TRUE((m->effort_limits().array() > 0).all());
    EXPECT_TRUE((m->lower_limits().array() < m->upper_limits().array()).all());
  }
}

TEST(RobotModel, BadFilesNameTheFileAndTheProblem) {
  auto message = [](const std::string& xml) {
    try {
      (void)parse_urdf(xml, "bad.urdf");
    } catch (const RobotError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("<robot name='x'><link name='a'/>").find("bad.urdf: not a valid URDF"), std::string::npos);
  const std::string prismatic =
      "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='prismatic'><parent link='a'/>"
      "<child link='b'/><limit lower='0' upper='1' velocity='1' effort='1'/></joint></robot>";
  EXPECT_NE(message(prismatic).find("joint 'j': only revolute, continuous and fixed"), std::string::npos);
  const std::string branch =
      "<robot name='x'><link name='a'/><link name='b'/><link name='c'/>"
      "<joint name='j1' type='fixed'><parent link='a'/><child link='b'/></joint>"
      "<joint name='j2' type='fixed'><parent link='a'/><child link='c'/></joint></robot>";
  EXPECT_NE(message(branch).find("link 'a' has 2 children"), std::string::npos);
  const std::string no_velocity =
      "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='revolute'><parent link='a'/>"
      "<child link='b'/><limit lower='-1' upper='1' velocity='0' effort='1'/></joint></robot>";
  EXPECT_NE(message(no_velocity).find("joint 'j': velocity limit must be > 0"), std::string::npos);
  const std::string mesh =
      "<robot name='x'><link name='a'><visual><geometry><mesh filename='a.stl'/></geometry></visual></link>"
      "<link name='b'/><joint name='j' type='continuous'><parent link='a'/><child link='b'/>"
      "<limit velocity='1' effort='1'/></joint></robot>";
  EXPECT_NE(message(mesh).find("only box, cylinder and sphere"), std::string::npos);
  EXPECT_THROW((void)builtin_robot_file("puma"), RobotError);
  try {
    (void)load_urdf("/nonexistent/arm.urdf");
    FAIL();
  } catch (const RobotError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/arm.urdf: cannot read"), std::string::npos);
  }
}

// A URDF nested 60,000 levels deep (the parser recurses per level) is refused before it is
// parsed; depth counts elements, not comments or self-closing tags; a FIFO is not read.
TEST(RobotModel, DeepNestingAndNonRegularFilesAreRefusedBeforeParsing) {
  std::string deep = "<robot name='x'>";
  for (int i = 0; i < 10000; ++i) deep += "<link name='a'>";
  for (int i = 0; i < 10000; ++i) deep += "</link>";
  deep += "</robot>";
  try {
    (void)parse_urdf(deep, "deep.urdf");
    FAIL() << "accepted";
  } catch (const RobotError& e) {
    EXPECT_NE(std::string(e.what()).find("deep.urdf: elements nested more than 64 levels deep"), std::string::npos)
        << e.what();
  }
  // 60 levels of comments and self-closing tags are no nesting: the text reaches the parser.
  std::string flat = "<robot name='x'>";
  for (int i = 0; i < 200; ++i) flat += "<!-- <a><b><c> --><link name='l" + std::to_string(i) + "'/>";
  flat += "</robot>";
  try {
    (void)parse_urdf(flat, "flat.urdf");
  } catch (const RobotError& e) {
    EXPECT_EQ(std::string(e.what()).find("nested"), std::string::npos) << e.what();
  }
  const auto fifo = std::filesystem::temp_directory_path() / "siftservo-test-arm.fifo";
  std::filesystem::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  try {
    (void)load_urdf(fifo);
    FAIL() << "a FIFO was read";
  } catch (const RobotError& e) {
    EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
  }
  std::filesystem::remove(fifo);
}

// With the depth scan lifted, the same text reaches urdfdom, which spins for seconds on it and
// then overflows its stack (7 s here): in the guarded child that is an error naming the file
// (here past a 1 s timeout, or the crash on a faster machine), and this process goes on. A
// valid arm parses the same guarded and unguarded.
TEST(RobotModel, TheParserRunsInAGuardedChild) {
  std::string deep = "<robot name='x'>";
  for (int i = 0; i < 60000; ++i) deep += "<link name='a'>";
  for (int i = 0; i < 60000; ++i) deep += "</link>";
  deep += "</robot>";
  UrdfReadLimits limits;
  limits.max_depth = 1 << 30;
  limits.parse_timeout_s = 1.0;
  try {
    (void)parse_urdf(deep, "deep.urdf", limits);
    FAIL() << "accepted";
  } catch (const RobotError& e) {
    const std::string what = e.what();
    EXPECT_TRUE(what.find("deep.urdf: the URDF parser did not finish within 1 s") != std::string::npos ||
                what.find("deep.urdf: the URDF parser crashed on this file (SIGSEGV)") != std::string::npos)
        << what;
  }
  UrdfReadLimits unguarded;
  unguarded.guarded = false;
  const RobotModel a = load_urdf(builtin_robot_file("arm6"));
  const RobotModel b = load_urdf(builtin_robot_file("arm6"), unguarded);
  ASSERT_EQ(a.links.size(), b.links.size());
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (std::size_t k = 0; k < a.joints.size(); ++k) {
    EXPECT_EQ(a.joints[k].name, b.joints[k].name);
    EXPECT_TRUE(a.joints[k].X_PJ.isApprox(b.joints[k].X_PJ, 0.0));
  }
  EXPECT_EQ(a.home, b.home);
}

// arm6's URDF against the UR5's published standard DH table, multiplied out independently.
TEST(Kinematics, Arm6MatchesTheUr5DhProduct) {
  const RobotModel m = arm6();
  const double d[6] = {0.089159, 0, 0, 0.10915, 0.09465, 0.0823};
  const double a[6] = {0, -0.425, -0.39225, 0, 0, 0};
  const double alpha[6] = {kPi / 2, 0, 0, kPi / 2, -kPi / 2, 0};
  std::mt19937 rng(7);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = random_q(m, rng);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (int i = 0; i < 6; ++i) T = T * rot_z(q(i)) * trans(a[i], 0, d[i]) * rot_x(alpha[i]);
    const Eigen::Isometry3d X = tool_pose(m, q);
    EXPECT_LT((X.translation() - T.translation()).norm(), 1e-9);
    EXPECT_LT((X.linear() - T.linear()).norm(), 1e-9);
  }
}

// katana5 against its published geometry: base yaw, then a planar chain of three pitch links
// (201.5 mm base, 190, 139, 147.3 mm) measured from the vertical, and the wrist roll about the
// last link.
TEST(Kinematics, Katana5MatchesItsPlanarGeometry) {
  const RobotModel m = katana5();
  std::mt19937 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = random_q(m, rng);
    const double t2 = q(1), t23 = q(1) + q(2), t234 = q(1) + q(2) + q(3);
    const double r = 0.190 * std::sin(t2) + 0.139 * std::sin(t23) + 0.1473 * std::sin(t234);
    const double z = 0.2015 + 0.190 * std::cos(t2) + 0.139 * std::cos(t23) + 0.1473 * std::cos(t234);
    const Eigen::Vector3d p(r * std::cos(q(0)), r * std::sin(q(0)), z);
    const Eigen::Vector3d axis(std::sin(t234) * std::cos(q(0)), std::sin(t234) * std::sin(q(0)), std::cos(t234));
    const Eigen::Isometry3d X = tool_pose(m, q);
    EXPECT_LT((X.translation() - p).norm(), 1e-9);
    EXPECT_LT((X.linear().col(2) - axis).norm(), 1e-9);
    // Wrist roll turns the flange about its own z only.
    Eigen::VectorXd q2 = q;
    q2(4) += 0.3;
    const Eigen::Isometry3d X2 = tool_pose(m, q2);
    EXPECT_LT((X2.translation() - X.translation()).norm(), 1e-12);
    EXPECT_NEAR(Eigen::AngleAxisd(X.linear().transpose() * X2.linear()).angle(), 0.3, 1e-9);
    EXPECT_LT((X.linear().transpose() * X2.linear() * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitZ()).norm(),
              1e-9);
  }
}

TEST(Kinematics, JacobianMatchesFiniteDifferences) {
  Eigen::Isometry3d X_FT = trans(0.01, -0.02, 0.05);
  X_FT.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  std::mt19937 rng(3);
  for (const RobotModel& m : {arm6(), katana5()}) {
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::VectorXd q = random_q(m, rng);
      const Eigen::MatrixXd J = tool_jacobian(m, q, X_FT);
      const Eigen::Isometry3d X0 = tool_pose(m, q, X_FT);
      constexpr double h = 1e-6;
      for (int j = 0; j < m.dofs(); ++j) {
        Eigen::VectorXd qp = q, qm = q;
        qp(j) += h;
        qm(j) -= h;
        const Eigen::Isometry3d Xp = tool_pose(m, qp, X_FT), Xm = tool_pose(m, qm, X_FT);
        const Eigen::Vector3d v = (Xp.translation() - Xm.translation()) / (2 * h);
        const Eigen::AngleAxisd dR(Xp.linear() * Xm.linear().transpose());
        const Eigen::Vector3d w = dR.axis() * dR.angle() / (2 * h);
        EXPECT_LT((J.block<3, 1>(0, j) - v).norm(), 1e-6) << m.name << " joint " << j;
        EXPECT_LT((J.block<3, 1>(3, j) - w).norm(), 1e-6) << m.name << " joint " << j;
      }
      (void)X0;
    }
  }
}

TEST(Kinematics, InverseKinematicsReachesAndExplainsWhatItCannot) {
  const RobotModel m = arm6();
  std::mt19937 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = random_q(m, rng);
    const Eigen::Isometry3d goal = tool_pose(m, q);
    IkOptions o;
    o.min_link_z = -1e9;  // random configurations may reach below the base
    const IkResult r = solve_ik(m, goal, Eigen::Isometry3d::Identity(), o);
    EXPECT_TRUE(r.converged) << trial;
    EXPECT_LT(pose_error(tool_pose(m, r.q), goal).head<3>().norm(), 1e-4);
  }
  // 2 m away: the arm reaches 0.425 + 0.392 + ~0.2 from the shoulder.
  const Eigen::Isometry3d far = trans(2.0, 0.0, 0.3);
  const std::string why = reach_problem(m, far, Eigen::Isometry3d::Identity(), {});
  ASSERT_EQ(why.rfind("out of reach by ", 0), 0U) << why;
  const double mm = std::stod(why.substr(16));
  EXPECT_GT(mm, 800.0);
  EXPECT_LT(mm, 1200.0);

  // The KATANA cannot tilt its flange out of its arm's vertical plane at a fixed position.
  const RobotModel k = katana5();
  Eigen::VectorXd qk(5);
  qk << 0.3, 0.9, 1.2, 1.0, 0.2;
  Eigen::Isometry3d goal = tool_pose(k, qk);
  goal.linear() = goal.linear() * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                  Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const std::string orient = reach_problem(k, goal, Eigen::Isometry3d::Identity(), {qk});
  EXPECT_EQ(orient.rfind("orientation not reachable", 0), 0U) << orient;
}

TEST(Kinematics, ResolvedTwistRespectsEveryLimit) {
  const RobotModel m = arm6();
  Eigen::VectorXd q(6);
  q << 0.1, -1.4, 1.6, -1.8, -1.57, 0.2;
  const Eigen::MatrixXd J = tool_jacobian(m, q);
  Vector6d twist;
  twist << 0.02, -0.01, 0.03, 0.05, -0.1, 0.2;
  const double h = 1.0 / 240;
  // Unlimited: the twist is reproduced.
  ResolveOptions o;
  o.max_acceleration = Eigen::VectorXd::Constant(6, 1e6);
  const Resolution r = resolve_twist(m, q, J, twist, Eigen::VectorXd::Zero(6), h, o);
  EXPECT_LT((J * r.qdot - twist).norm(), 1e-9);
  // Acceleration-limited from rest: one step of 4 rad/s^2 at most, same direction.
  const Resolution ra = resolve_twist(m, q, J, twist, Eigen::VectorXd::Zero(6), h, {});
  EXPECT_LE(ra.qdot.cwiseAbs().maxCoeff(), 4.0 * h + 1e-12);
  EXPECT_NEAR(ra.qdot.normalized().dot(r.qdot.normalized()), 1.0, 1e-9);
  // A twist 100 times too fast: scaled to the velocity limits, direction kept.
  const Resolution rv = resolve_twist(m, q, J, 100.0 * twist, r.qdot * 100.0, h, o);
  EXPECT_LE(rv.qdot.cwiseAbs().maxCoeff(), 3.15 + 1e-9);
  EXPECT_NEAR(rv.qdot.normalized().dot(r.qdot.normalized()), 1.0, 1e-9);
  EXPECT_LT(rv.scale, 1.0);
}

TEST(Kinematics, FiveDofArmHasOneUncontrollableTwistAndRollMovesOnlyTheWrist) {
  const RobotModel k = katana5();
  Eigen::VectorXd q(5);
  q << 0.4, 0.8, 1.3, 1.04, 0.3;  // flange pointing down (0.8 + 1.3 + 1.04 = pi)
  const Eigen::MatrixXd J = tool_jacobian(k, q);
  const Vector6d u = uncontrollable_twist(J);
  EXPECT_NEAR(u.norm(), 1.0, 1e-9);
  EXPECT_LT((J.transpose() * u).norm(), 1e-9);
  // A rotation about the flange axis is the wrist roll alone.
  const Eigen::Isometry3d X = tool_pose(k, q);
  Vector6d roll;
  roll << 0, 0, 0, 0.3 * X.linear().col(2);
  ResolveOptions o;
  o.max_acceleration = Eigen::VectorXd::Constant(5, 1e6);
  const Resolution r = resolve_twist(k, q, J, roll, Eigen::VectorXd::Zero(5), 1.0 / 240, o);
  EXPECT_NEAR(r.qdot(4), 0.3, 1e-6);
  EXPECT_LT(r.qdot.head<4>().norm(), 1e-6);
  // A twist along the uncontrollable direction gets no joint motion at all.
  const Resolution ru = resolve_twist(k, q, J, 0.1 * u, Eigen::VectorXd::Zero(5), 1.0 / 240, o);
  EXPECT_LT(ru.qdot.norm(), 1e-9);
  EXPECT_TRUE(uncontrollable_twist(tool_jacobian(arm6(), Eigen::VectorXd::Constant(6, 0.3))).isZero());
}

// ---- The arm in Bullet --------------------------------------------------------------------

std::unique_ptr<sim::World> make_world() {
  sim::WorldDescription d;
  d.table.top_height = kTableTop;
  return std::make_unique<sim::World>(d);
}

/// The base on the table near its -x edge, turned so that the arms reach over the table (+x).
Eigen::Isometry3d base_on_table(double x = -0.45, double y = 0.0) { return trans(x, y, kTableTop) * rot_z(kPi); }

TEST(Arm, BulletLinkFramesMatchOurKinematics) {
  auto world_ptr = make_world();
  sim::World& world = *world_ptr;
  std::mt19937 rng(9);
  for (const RobotModel& m : {arm6(), katana5()}) {
    const Eigen::VectorXd q0 = random_q(m, rng);
    const Arm arm(world, m, base_on_table(), q0, Eigen::Isometry3d::Identity());
    const auto bullet = arm.bullet_link_poses();
    const auto ours = link_poses(m, q0);
    ASSERT_EQ(bullet.size(), ours.size());
    for (std::size_t l = 0; l < ours.size(); ++l) {
      const Eigen::Isometry3d X = base_on_table() * ours[l];
      EXPECT_LT((bullet[l].translation() - X.translation()).norm(), 2e-5) << m.name << " link " << l;
      EXPECT_LT(Eigen::AngleAxisd(bullet[l].linear().transpose() * X.linear()).angle(), 2e-5)
          << m.name << " link " << l;
    }
    EXPECT_LT((arm.q() - q0).norm(), 1e-6);
  }
}

Eigen::VectorXd arm6_ready() {
  Eigen::VectorXd q(6);
  q << 0.0, -1.9, 1.9, -1.57, -1.57, 0.0;  // flange pointing down in front of the base
  return q;
}

TEST(Arm, TracksACommandedToolTwistAndHoldsStill) {
  auto world_ptr = make_world();
  sim::World& world = *world_ptr;
  Arm arm(world, arm6(), base_on_table(), arm6_ready(), trans(0, 0, 0.05));
  const double h = world.time_step();
  Vector6d twist;
  twist << 0.05, 0.03, -0.02, 0.1, -0.05, 0.2;
  const Eigen::Isometry3d X0 = arm.tool_pose();
  // Closed loop on the measured pose: follow the straight-line, constant-twist path for 2 s.
  double worst = 0.0;
  const int steps = 480;
  for (int i = 0; i < steps; ++i) {
    (void)arm.command_tool_twist(twist, h);
    arm.step(h);
    world.step_n(1);
    ASSERT_TRUE(arm.fault().empty()) << arm.fault();
    if (i > 60) {  // after the acceleration ramp: measured tool velocity against the command
      const Eigen::MatrixXd J = arm.jacobian_world();
      const Vector6d v = J * arm.qdot();
      worst = std::max(worst, (v - twist).norm() / twist.norm());
    }
  }
  EXPECT_LT(worst, 0.05) << "relative tool-twist tracking error";
  const Eigen::Isometry3d X1 = arm.tool_pose();
  const Eigen::Vector3d moved = X1.translation() - X0.translation();
  // 2 s at 0.05/0.03/-0.02 m/s minus the ramp (about 0.25 s at 4 rad/s^2 of joint acceleration).
  EXPECT_NEAR(moved.x(), 0.10, 0.01);
  EXPECT_NEAR(moved.y(), 0.06, 0.01);
  EXPECT_NEAR(moved.z(), -0.04, 0.01);
  // Hold: the arm comes to rest and stays (gravity is carried by the motors).
  for (int i = 0; i < 240; ++i) {
    arm.hold(h);
    arm.step(h);
    world.step_n(1);
  }
  const Eigen::Isometry3d Xh = arm.tool_pose();
  for (int i = 0; i < 480; ++i) {
    arm.hold(h);
    arm.step(h);
    world.step_n(1);
  }
  EXPECT_LT((arm.tool_pose().translation() - Xh.translation()).norm(), 2e-4);
  EXPECT_LT(arm.qdot().norm(), 1e-3);
}

TEST(Arm, JointLimitsAreNeverExceededAndABlockedMotionIsReported) {
  auto world_ptr = make_world();
  sim::World& world = *world_ptr;
  Eigen::VectorXd q(5);
  q << 0.0, 0.8, 1.3, 1.04, 2.8;  // wrist roll 10 deg from its limit
  Arm arm(world, katana5(), base_on_table(), q, Eigen::Isometry3d::Identity());
  const double h = world.time_step();
  const Eigen::VectorXd hi = arm.model().upper_limits(), lo = arm.model().lower_limits();
  double worst = -1.0;
  for (int i = 0; i < 720 && arm.fault().empty(); ++i) {
    Vector6d twist = Vector6d::Zero();
    twist.tail<3>() = 1.0 * arm.tool_pose().linear().col(2);  // roll further
    (void)arm.command_tool_twist(twist, h);
    arm.step(h);
    world.step_n(1);
    worst = std::max(worst, ((arm.q() - hi).array().max((lo - arm.q()).array())).maxCoeff());
  }
  EXPECT_LT(worst, 1e-3) << "rad beyond a limit";
  EXPECT_EQ(arm.fault().rfind("joint limit: wrist_roll at 170", 0), 0U) << arm.fault();
}

TEST(Arm, SingularityAndTableCollisionAreReported) {
  {
    auto world_ptr = make_world();
    sim::World& world = *world_ptr;
    Eigen::VectorXd q = Eigen::VectorXd::Zero(5);  // standing straight up: singular
    q(1) = 0.01;
    Arm arm(world, katana5(), base_on_table(), q, Eigen::Isometry3d::Identity());
    const double h = world.time_step();
    Vector6d up = Vector6d::Zero();
    up(2) = 0.05;
    for (int i = 0; i < 480 && arm.fault().empty(); ++i) {
      (void)arm.command_tool_twist(up, h);
      arm.step(h);
      world.step_n(1);
    }
    EXPECT_EQ(arm.fault().rfind("singularity: ", 0), 0U) << arm.fault();
  }
  {
    auto world_ptr = make_world();
    sim::World& world = *world_ptr;
    Arm arm(world, arm6(), base_on_table(), arm6_ready(), Eigen::Isometry3d::Identity());
    const double h = world.time_step();
    Vector6d down = Vector6d::Zero();
    down(2) = -0.15;
    for (int i = 0; i < 2400 && arm.fault().empty(); ++i) {
      (void)arm.command_tool_twist(down, h);
      arm.step(h);
      world.step_n(1);
    }
    EXPECT_EQ(arm.fault().rfind("collision with the table: ", 0), 0U) << arm.fault();
  }
}

// Errors at run time name the arm's file as well as its name.
TEST(Kinematics, ErrorsNameTheArmsFile) {
  const RobotModel m = arm6();
  Eigen::VectorXd q = m.home;
  q(1) = std::numeric_limits<double>::quiet_NaN();
  try {
    (void)link_poses(m, q);
    FAIL() << "accepted";
  } catch (const RobotError& e) {
    EXPECT_EQ(std::string(e.what()), m.file.string() + " (arm arm6): joint vector is not finite");
  }
  RobotModel unnamed = m;
  unnamed.file.clear();
  EXPECT_EQ(unnamed.label(), "arm6");
}

TEST(Arm, RefusesAStartOutsideTheLimits) {
  auto world_ptr = make_world();
  sim::World& world = *world_ptr;
  Eigen::VectorXd q = arm6_ready();
  q(2) = 3.5;
  try {
    Arm arm(world, arm6(), base_on_table(), q, Eigen::Isometry3d::Identity());
    FAIL();
  } catch (const RobotError& e) {
    EXPECT_NE(std::string(e.what()).find("start joint elbow = 200.5 deg is outside its limits"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace siftservo::robot
