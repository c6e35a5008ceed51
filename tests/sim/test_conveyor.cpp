// The conveyor: a belt whose surface velocity carries what stands on it by friction, its end stop,
// its keyframed velocity, the contact query and the scene key.
#include <gtest/gtest.h>

#include "siftservo/sim/scene_file.hpp"
#include "siftservo/sim/world.hpp"
#include "sim_test_support.hpp"

namespace siftservo::sim {
namespace {

constexpr double kTop = 0.75;
constexpr double kBelt = 0.02;

WorldDescription belt_world(const Eigen::Vector3d& v, bool stop, double length = 0.9) {
  WorldDescription d;
  d.table.top_height = kTop;
  d.table.size = {1.6, 0.8, 0.03};
  ConveyorDescription c;
  c.size = {length, 0.2, kBelt};
  c.velocity = {{0.0, v}};
  c.stop = stop;
  d.conveyor = c;
  ObjectDescription o;
  o.name = "box";
  o.model = make_box_model({0.06, 0.06, 0.08}, Material{});
  o.shape.kind = CollisionShape::Kind::kBox;
  o.mass = 0.2;
  o.X_WO = pose_from_xyz_rpy(-0.2, 0.0, kTop + kBelt + 0.04 + 0.001, 0, 0, 0);
  d.objects.push_back(o);
  return d;
}

// A box on a belt running at 40 mm/s reaches the belt's velocity within a fraction of a second and
// then travels with it: the friction of the moving surface carries it (sign and speed pinned).
TEST(Conveyor, CarriesABoxAtTheBeltVelocity) {
  const Eigen::Vector3d v(0.04, 0.0, 0.0);
  World world(belt_world(v, false));
  world.step(0.5);
  const Eigen::Vector3d p0 = world.pose("box").translation();
  EXPECT_NEAR(world.linear_velocity("box").x(), 0.04, 0.002);
  EXPECT_TRUE(world.on_conveyor("box"));
  world.step(2.0);
  const Eigen::Vector3d p1 = world.pose("box").translation();
  EXPECT_NEAR(p1.x() - p0.x(), 0.08, 0.002);
  EXPECT_NEAR(p1.y() - p0.y(), 0.0, 0.001);
  EXPECT_NEAR(p1.z(), kTop + kBelt + 0.04, 0.002);  // standing on the belt, not sinking
  EXPECT_EQ(world.conveyor_velocity(), v);
  EXPECT_TRUE(world.has_conveyor());
}

// Along a yawed belt and backwards: the velocity is a world vector.
TEST(Conveyor, CarriesInAnyHorizontalDirection) {
  WorldDescription d = belt_world(Eigen::Vector3d(0.0, -0.03, 0.0), false);
  d.conveyor->yaw = M_PI / 2;
  d.objects[0].X_WO.translation().x() = 0.0;
  World world(d);
  world.step(1.0);
  EXPECT_NEAR(world.linear_velocity("box").y(), -0.03, 0.002);
  EXPECT_NEAR(world.linear_velocity("box").x(), 0.0, 0.002);
}

// A stop at the downstream end holds the box there while the belt slides under it; an open end
// lets it fall off onto the table.
TEST(Conveyor, EndsAtAStopOrAnOpenEnd) {
  const Eigen::Vector3d v(0.2, 0.0, 0.0);
  {
    World world(belt_world(v, true, 0.6));
    world.step(4.0);
    const Eigen::Isometry3d X = world.pose("box");
    EXPECT_NEAR(X.translation().x(), 0.3 - 0.03, 0.005);  // against the wall at the belt's end
    EXPECT_LT(world.linear_velocity("box").norm(), 0.01);
    EXPECT_TRUE(world.on_conveyor("box"));
  }
  {
    World world(belt_world(v, false, 0.6));
    world.step(4.0);
    const Eigen::Isometry3d X = world.pose("box");
    EXPECT_GT(X.translation().x(), 0.3);
    EXPECT_LT(X.translation().z(), kTop + 0.05);  // fell off the belt onto the table
    EXPECT_FALSE(world.on_conveyor("box"));
  }
}

// Keyframes: still, then starting: the box does not move before the belt does (and it never fell
// asleep meanwhile).
TEST(Conveyor, FollowsItsKeyframes) {
  WorldDescription d = belt_world(Eigen::Vector3d::Zero(), false);
  d.conveyor->velocity = {
      {0.0, Eigen::Vector3d::Zero()}, {3.0, Eigen::Vector3d::Zero()}, {3.5, Eigen::Vector3d(0.05, 0.0, 0.0)}};
  EXPECT_EQ(belt_velocity_at(d.conveyor->velocity, 3.25), Eigen::Vector3d(0.025, 0.0, 0.0));
  World world(d);
  world.step(3.0);
  EXPECT_NEAR(world.pose("box").translation().x(), -0.2, 0.001);
  world.step(2.0);
  EXPECT_NEAR(world.linear_velocity("box").x(), 0.05, 0.003);
}

TEST(Conveyor, IsDeterministic) {
  World a(belt_world(Eigen::Vector3d(0.04, 0.01, 0.0), true));
  World b(belt_world(Eigen::Vector3d(0.04, 0.01, 0.0), true));
  a.step(3.0);
  b.step(3.0);
  EXPECT_EQ(a.pose("box").matrix(), b.pose("box").matrix());
}

TEST(Conveyor, BadDescriptionsAreRefused) {
  WorldDescription d = belt_world(Eigen::Vector3d(0.04, 0.0, 0.01), false);
  EXPECT_THROW(World{d}, SimError);  // not horizontal
  d = belt_world(Eigen::Vector3d(0.04, 0.0, 0.0), false);
  d.conveyor->velocity.clear();
  EXPECT_THROW(World{d}, SimError);
  d = belt_world(Eigen::Vector3d(0.04, 0.0, 0.0), false);
  d.conveyor->name = "box";
  EXPECT_THROW(World{d}, SimError);  // the object's name
}

TEST(Conveyor, SceneKeyIsReadAndCheckedWithItsKey) {
  const std::string base =
      "table: {top_height: 0.75}\n"
      "objects:\n  - {name: b, asset: tea_box, shape: box, on_conveyor: true, pose: {xyz: [0, 0, 0]}}\n";
  const SceneDescription s = parse_scene(
      "conveyor: {centre: [0.1, 0.0], size: [0.8, 0.2, 0.03], yaw_deg: 90, velocity_mm_s: [0, 40, 0], end: stop}\n" +
          base,
      "/scenes/belt.yaml");
  ASSERT_TRUE(s.world.conveyor);
  EXPECT_TRUE(s.world.conveyor->stop);
  EXPECT_NEAR(s.world.conveyor->velocity.front().velocity_W.y(), 0.04, 1e-12);
  EXPECT_NEAR(s.world.conveyor->yaw, M_PI / 2, 1e-12);
  // The object stands on the belt's top, not on the table.
  const Eigen::Isometry3d X = s.world.objects[0].X_WO;
  EXPECT_GT(X.translation().z(), 0.75 + 0.03);
  auto message = [&](const std::string& text) {
    try {
      (void)parse_scene(text, "/scenes/belt.yaml");
    } catch (const SimError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("conveyor: {velocity_mm_s: [0, 40, 5]}\n")
                .find("conveyor.velocity_mm_s: the belt moves "
                      "horizontally"),
            std::string::npos);
  EXPECT_NE(message("conveyor: {size: [1, 0.2, 0.02]}\n").find("conveyor: needs velocity_mm_s"), std::string::npos);
  EXPECT_NE(message("conveyor: {velocity_mm_s: [40, 0, 0], end: wall}\n").find("conveyor.end: expected open or stop"),
            std::string::npos);
  EXPECT_NE(message(base).find("on_conveyor: the scene has no conveyor"), std::string::npos);
  EXPECT_NE(message("conveyor: {keyframes: [{t: 1, velocity_mm_s: [1, 0, 0]}, {t: 1, velocity_mm_s: [2, 0, 0]}]}\n")
                .find("conveyor.keyframes[1].t: keyframe times must increase"),
            std::string::npos);
  EXPECT_NE(message("conveyor: {velocity_mm_s: [40, 0, 0], speed: 3}\n").find("speed"), std::string::npos);
}

}  // namespace
}  // namespace siftservo::sim
