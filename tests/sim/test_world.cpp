// Bullet world: rest poses, stacking, scripted occluders, determinism, input checks.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "siftservo/sim/world.hpp"
#include "sim_test_support.hpp"

namespace siftservo::sim {
namespace {

std::shared_ptr<const Model> box_model(const Eigen::Vector3d& size) { return make_box_model(size, Material{}); }

WorldDescription table_only() {
  WorldDescription d;
  d.table.top_height = 0.75;
  return d;
}

double tilt_deg(const Eigen::Isometry3d& X) {
  return std::acos(std::clamp(X.linear()(2, 2), -1.0, 1.0)) * 180.0 / M_PI;
}

// A box dropped flat from 5 cm comes to rest on the table: z = top + h/2, upright, still.
TEST(World, DroppedBoxRestsOnTable) {
  for (auto kind : {CollisionShape::Kind::kBox, CollisionShape::Kind::kConvexHull}) {
    WorldDescription d = table_only();
    ObjectDescription o;
    o.name = "box";
    o.model = box_model({0.19, 0.07, 0.27});
    o.shape.kind = kind;
    o.mass = 0.4;
    o.X_WO = pose_from_xyz_rpy(0.05, -0.02, 0.75 + 0.135 + 0.05, 0, 0, 0.3);
    d.objects.push_back(o);
    World world(d);
    world.step(2.0);
    const Eigen::Isometry3d X = world.pose("box");
    EXPECT_NEAR(X.translation().z(), 0.75 + 0.135, 0.002) << static_cast<int>(kind);
    EXPECT_NEAR(X.translation().x(), 0.05, 0.002);
    EXPECT_NEAR(X.translation().y(), -0.02, 0.002);
    EXPECT_LT(tilt_deg(X), 0.5);
    EXPECT_LT(world.linear_velocity("box").norm(), 1e-3);
    EXPECT_NEAR(world.time(), 2.0, 1e-9);
  }
}

// A duration beyond an int of steps is an error, not a silent zero-step overflow.
TEST(World, OverlongStepIsAnError) {
  World world(table_only());
  EXPECT_THROW(world.step(1e12), SimError);
  EXPECT_EQ(world.time(), 0.0);
  world.step(0.1);
  EXPECT_NEAR(world.time(), 0.1, 1e-9);
}

// A mesh of collinear points has no convex hull: the error names the object and the mesh file, for both
// hulls.
TEST(World, ADegenerateHullNamesTheMeshFile) {
  const auto file = std::filesystem::temp_directory_path() / "siftservo-test-flat.obj";
  std::ofstream(file) << "v 0 0 0\nv 0.1 0 0\nv 0.2 0 0\nf 1 2 3\n";
  for (auto kind : {CollisionShape::Kind::kConvexHull, CollisionShape::Kind::kFineHull}) {
    WorldDescription d = table_only();
    ObjectDescription o;
    o.name = "sheet";
    o.model = load_model(file);
    o.shape.kind = kind;
    o.X_WO = pose_from_xyz_rpy(0, 0, 0.8, 0, 0, 0);
    d.objects.push_back(o);
    try {
      World world(d);
      FAIL() << "accepted";
    } catch (const SimError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("sheet"), std::string::npos) << what;
      EXPECT_NE(what.find(file.string() + "): convex hull is degenerate (flat or empty mesh)"), std::string::npos)
          << what;
    }
  }
  std::filesystem::remove(file);
  // A flat plate keeps its simplified hull (Bullet makes it a thin box), as scenes have it.
  const auto plate = std::filesystem::temp_directory_path() / "siftservo-test-plate.obj";
  std::ofstream(plate) << "v 0 0 0\nv 0.1 0 0\nv 0.1 0.1 0\nv 0 0.1 0\nf 1 2 3\nf 1 3 4\n";
  WorldDescription d = table_only();
  ObjectDescription o;
  o.name = "plate";
  o.model = load_model(plate);
  o.X_WO = pose_from_xyz_rpy(0, 0, 0.8, 0, 0, 0);
  d.objects.push_back(o);
  EXPECT_NO_THROW(World world(d));
  std::filesystem::remove(plate);
}

// The generated can (convex hull of its mesh) lands upright at its half height.
TEST(World, GeneratedCanRestsUpright) {
  const auto model = load_model(test::asset_dir() / "soup_can.obj");
  WorldDescription d = table_only();
  ObjectDescription o;
  o.name = "can";
  o.model = model;
  o.mass = 0.4;
  o.X_WO = pose_from_xyz_rpy(0, 0, 0.75 + 0.0575 + 0.03, 0.05, 0.0, 0);
  d.objects.push_back(o);
  World world(d);
  world.step(2.0);
  const Eigen::Isometry3d X = world.pose("can");
  EXPECT_NEAR(X.translation().z(), 0.75 + 0.0575, 0.003);
  EXPECT_LT(tilt_deg(X), 1.0);
}

// A "vehicle": a body on four small wheels at its corners, under a dome of many vertices. The
// exact hull (fine_hull) keeps every wheel's contact corner, so it rests level on all four at the
// height of its lowest vertex.
TEST(World, FineHullKeepsSmallSupports) {
  auto model = std::make_shared<Model>();
  model->source = "vehicle";
  model->materials.push_back(Material{});
  SubMesh mesh;
  const auto add = [&](double x, double y, double z) {
    mesh.positions.push_back(static_cast<float>(x));
    mesh.positions.push_back(static_cast<float>(y));
    mesh.positions.push_back(static_cast<float>(z));
  };
  // Dome: rings of vertices over the body (z from 0 to 0.04), wider than the wheel base.
  for (int ring = 0; ring < 12; ++ring)
    for (int k = 0; k < 48; ++k) {
      const double a = 2 * M_PI * k / 48.0, r = 0.08 * std::cos(ring * M_PI / 24.0);
      add(r * std::cos(a), 0.6 * r * std::sin(a), 0.04 * std::sin(ring * M_PI / 24.0));
    }
  // Wheels: 1 cm cubes under the body, inset from its rim (z from -0.02 to -0.01).
  for (const double x : {-0.03, 0.03})
    for (const double y : {-0.02, 0.02})
      for (int c = 0; c < 8; ++c)
        add(x + 0.005 * ((c & 1) ? 1 : -1), y + 0.005 * ((c & 2) ? 1 : -1), (c & 4) ? -0.01 : -0.02);
  for (std::uint32_t i = 0; i + 2 < mesh.vertex_count(); i += 3) {
    mesh.indices.push_back(i);
    mesh.indices.push_back(i + 1);
    mesh.indices.push_back(i + 2);
  }
  mesh.normals.assign(mesh.positions.size(), 0.0F);
  for (std::size_t i = 2; i < mesh.normals.size(); i += 3) mesh.normals[i] = 1.0F;
  model->meshes.push_back(mesh);
  model->finalize();
  WorldDescription d = table_only();
  ObjectDescription o;
  o.name = "vehicle";
  o.model = model;
  o.shape.kind = CollisionShape::Kind::kFineHull;
  o.mass = 0.3;
  o.X_WO = pose_from_xyz_rpy(0, 0, 0.75 + 0.02 + 0.01, 0, 0, 0.2);
  d.objects.push_back(o);
  World world(d);
  world.step(2.0);
  const Eigen::Isometry3d X = world.pose("vehicle");
  EXPECT_LT(tilt_deg(X), 0.5);
  EXPECT_NEAR(X.translation().z(), 0.75 + 0.02, 0.002);
}

// A tea box placed on a cereal box lying flat stays there.
TEST(World, StackOfTwoStays) {
  WorldDescription d = table_only();
  ObjectDescription bottom;
  bottom.name = "bottom";
  bottom.model = box_model({0.27, 0.19, 0.07});
  bottom.shape.kind = CollisionShape::Kind::kBox;
  bottom.mass = 0.4;
  bottom.X_WO = pose_from_xyz_rpy(0, 0, 0.75 + 0.035 + 0.002, 0, 0, 0);
  ObjectDescription top;
  top.name = "top";
  top.model = box_model({0.15, 0.065, 0.075});
  top.shape.kind = CollisionShape::Kind::kBox;
  top.mass = 0.12;
  top.X_WO = pose_from_xyz_rpy(0.01, 0.02, 0.75 + 0.07 + 0.0375 + 0.004, 0, 0, 0.4);
  d.objects = {bottom, top};
  World world(d);
  world.step(3.0);
  const Eigen::Isometry3d Xb = world.pose("bottom");
  const Eigen::Isometry3d Xt = world.pose("top");
  EXPECT_NEAR(Xb.translation().z(), 0.75 + 0.035, 0.002);
  EXPECT_NEAR(Xt.translation().z(), 0.75 + 0.07 + 0.0375, 0.003);
  EXPECT_NEAR(Xt.translation().x(), 0.01, 0.003);
  EXPECT_NEAR(Xt.translation().y(), 0.02, 0.003);
  EXPECT_LT(tilt_deg(Xt), 0.5);
}

OccluderDescription sweeping_occluder(bool colliding) {
  OccluderDescription o;
  o.name = "hand";
  o.model = box_model({0.05, 0.05, 0.2});
  o.colliding = colliding;
  o.keyframes = {{0.5, pose_from_xyz_rpy(-0.3, 0, 0.9, 0, 0, 0)},
                 {1.5, pose_from_xyz_rpy(0.3, 0, 0.9, 0, 0, M_PI / 2)},
                 {2.0, pose_from_xyz_rpy(0.3, 0.2, 0.85, 0, 0, M_PI / 2)}};
  return o;
}

// Occluders follow the script: held before the first keyframe, interpolated between, held after.
TEST(World, OccluderFollowsKeyframes) {
  for (bool colliding : {false, true}) {
    WorldDescription d = table_only();
    d.occluders.push_back(sweeping_occluder(colliding));
    World world(d);
    const auto& kf = d.occluders[0].keyframes;
    for (double t : {0.25, 0.5, 1.0, 1.25, 1.75, 2.5}) {
      world.step(t - world.time());
      ASSERT_NEAR(world.time(), t, 1e-9);
      const Eigen::Isometry3d X = world.pose("hand");
      const Eigen::Isometry3d expected = occluder_pose_at(kf, t);
      EXPECT_LT((X.translation() - expected.translation()).norm(), 1e-5) << "t=" << t << " colliding=" << colliding;
      EXPECT_LT(Eigen::AngleAxisd(X.linear().transpose() * expected.linear()).angle(), 1e-5);
    }
    // Halfway between the first two keyframes: x = 0, yaw = 45 degrees.
    const Eigen::Isometry3d mid = occluder_pose_at(kf, 1.0);
    EXPECT_NEAR(mid.translation().x(), 0.0, 1e-12);
    EXPECT_NEAR(rpy_from_rotation(mid.linear()).z(), M_PI / 4, 1e-12);
  }
}

// A triggered script waits at its first keyframe until its event fires, then runs on the time
// since; other events and a second firing change nothing.
TEST(World, TriggeredOccluderStartsWhenItsEventFires) {
  for (bool colliding : {false, true}) {
    WorldDescription d = table_only();
    d.occluders.push_back(sweeping_occluder(colliding));
    d.occluders[0].trigger = "approach";
    World world(d);
    const auto& kf = d.occluders[0].keyframes;
    auto x_at = [&world]() { return world.pose("hand").translation().x(); };
    world.step(3.0);  // past every keyframe time: still waiting at the first
    EXPECT_NEAR(x_at(), kf.front().X_WO.translation().x(), 1e-6) << colliding;  // Bullet stores floats
    EXPECT_EQ(world.fire("lift"), 0);
    world.step(0.5);
    EXPECT_NEAR(x_at(), kf.front().X_WO.translation().x(), 1e-6) << colliding;  // Bullet stores floats
    const double t0 = world.time();
    EXPECT_EQ(world.fire("approach"), 1);
    for (double dt : {0.25, 0.75, 1.0, 1.25, 2.5}) {
      world.step(t0 + dt - world.time());
      EXPECT_LT((world.pose("hand").translation() - occluder_pose_at(kf, dt).translation()).norm(), 1e-5)
          << "dt=" << dt << " colliding=" << colliding;
      if (dt == 0.75) {
        EXPECT_EQ(world.fire("approach"), 0);  // already running: not restarted
      }
    }
  }
}

// A colliding occluder pushes an object out of its way; a visual-only one does not.
TEST(World, CollidingOccluderPushesObjects) {
  for (bool colliding : {false, true}) {
    WorldDescription d = table_only();
    ObjectDescription o;
    o.name = "box";
    o.model = box_model({0.06, 0.06, 0.06});
    o.shape.kind = CollisionShape::Kind::kBox;
    o.X_WO = pose_from_xyz_rpy(0, 0, 0.75 + 0.03, 0, 0, 0);
    d.objects.push_back(o);
    OccluderDescription pusher;
    pusher.name = "pusher";
    pusher.model = box_model({0.05, 0.2, 0.05});
    pusher.colliding = colliding;
    pusher.keyframes = {{0.0, pose_from_xyz_rpy(-0.2, 0, 0.78, 0, 0, 0)},
                        {1.0, pose_from_xyz_rpy(0.2, 0, 0.78, 0, 0, 0)}};
    d.occluders.push_back(pusher);
    World world(d);
    world.step(1.5);
    const double x = world.pose("box").translation().x();
    if (colliding)
      EXPECT_GT(x, 0.15);
    else
      EXPECT_NEAR(x, 0.0, 1e-3);
  }
}

// Same description, same calls: the same poses bit for bit.
TEST(World, DeterministicBitForBit) {
  auto make = [] {
    WorldDescription d = table_only();
    for (int i = 0; i < 4; ++i) {
      ObjectDescription o;
      o.name = std::string(1, static_cast<char>('a' + i));
      o.model = box_model({0.05 + 0.01 * i, 0.06, 0.07});
      o.shape.kind = i % 2 ? CollisionShape::Kind::kBox : CollisionShape::Kind::kConvexHull;
      o.X_WO = pose_from_xyz_rpy(0.02 * i, 0.01 * i, 0.8 + 0.08 * i, 0.3 * i, 0.2, 0.1 * i);
      o.restitution = 0.2;
      d.objects.push_back(o);
    }
    d.occluders.push_back(sweeping_occluder(true));
    return d;
  };
  World a(make());
  World b(make());
  a.step(2.0);
  b.step(2.0);
  for (const std::string& name : a.object_names()) {
    const Eigen::Matrix4d A = a.pose(name).matrix();
    const Eigen::Matrix4d B = b.pose(name).matrix();
    EXPECT_EQ(std::memcmp(A.data(), B.data(), sizeof(double) * 16), 0) << name;
  }
}

TEST(World, CameraMountFollowsBody) {
  WorldDescription d = table_only();
  d.occluders.push_back(sweeping_occluder(false));
  World world(d);
  const Eigen::Isometry3d X_BC = pose_from_xyz_rpy(0, 0, -0.1, M_PI, 0, 0);
  world.set_camera_mount("hand", X_BC);
  world.step(1.0);
  const Eigen::Isometry3d expected = world.pose("hand") * X_BC;
  EXPECT_LT((world.camera_pose().matrix() - expected.matrix()).norm(), 1e-12);
  EXPECT_THROW(world.set_camera_mount("nobody", X_BC), SimError);
}

TEST(World, RejectsBadInputNamingIt) {
  auto expect_error = [](const WorldDescription& d, const std::string& text) {
    try {
      World w(d);
      FAIL() << "no error, expected: " << text;
    } catch (const SimError& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  ObjectDescription o;
  o.name = "cup";
  o.model = box_model({0.05, 0.05, 0.05});
  WorldDescription d = table_only();
  d.objects = {o};
  d.objects[0].mass = -1;
  expect_error(d, "'cup': mass");
  d.objects[0].mass = 0.2;
  d.objects[0].restitution = 2.0;
  expect_error(d, "restitution");
  d.objects[0].restitution = 0.0;
  d.objects[0].X_WO.translation().x() = std::nan("");
  expect_error(d, "not finite");
  d.objects = {o, o};
  expect_error(d, "used twice");
  d.objects = {o};
  d.occluders.push_back(sweeping_occluder(false));
  d.occluders[0].keyframes[1].t = 0.1;
  expect_error(d, "increase");
  d.occluders.clear();
  d.time_step = 0.0;
  expect_error(d, "time_step");
}

}  // namespace
}  // namespace siftservo::sim
