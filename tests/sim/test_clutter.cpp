// Clutter and the world's queries: drops that settle inside their tray, the same poses for the
// same seed, what rests on what, rays and the overlap test of a box.
#include <gtest/gtest.h>

#include <fstream>

#include "siftservo/sim/clutter.hpp"
#include "siftservo/sim/scene_file.hpp"
#include "siftservo/sim/world.hpp"
#include "sim_test_support.hpp"

namespace siftservo::sim {
namespace {

WorldDescription table_only() {
  WorldDescription d;
  d.table.top_height = 0.75;
  return d;
}

ObjectDescription box(const std::string& name, const Eigen::Vector3d& size, const Eigen::Vector3d& centre) {
  ObjectDescription o;
  o.name = name;
  o.model = make_box_model(size, Material{});
  o.shape.kind = CollisionShape::Kind::kBox;
  o.mass = 0.2;
  o.X_WO.translation() = centre;
  return o;
}

ClutterDescription boxes(int count, std::uint64_t seed) {
  ClutterDescription c;
  c.size = Eigen::Vector2d(0.2, 0.16);
  c.seed = seed;
  c.max_tilt = 0.2;
  TrayDescription tray;
  tray.inner_size = c.size + Eigen::Vector2d::Constant(0.04);
  c.tray = tray;
  ClutterItem item;
  item.object = box("b", {0.12, 0.07, 0.04}, Eigen::Vector3d::Zero());
  item.count = count;
  c.items.push_back(item);
  return c;
}

// Eight boxes in a tray a little larger than two of them: every one settles inside the walls,
// above the table and still; some lie on others; the same seed gives the same poses bit for
// bit, another seed other poses.
TEST(Clutter, DropsSettleInsideTheTrayAndRepeatBitForBit) {
  std::vector<ClutterObject> log;
  const std::vector<ObjectDescription> a = drop_clutter(table_only(), boxes(8, 5), &log);
  ASSERT_EQ(a.size(), 8U);
  ASSERT_EQ(log.size(), 8U);
  WorldDescription d = table_only();
  d.objects = a;
  d.trays.push_back(*boxes(8, 5).tray);
  World world(d);
  // The settled poses stay put in a world built from them.
  world.step(1.0);
  int stacked = 0;
  for (const ObjectDescription& o : a) {
    const Eigen::Vector3d p = o.X_WO.translation();
    EXPECT_LT(std::abs(p.x()), 0.12 + 0.01) << o.name;
    EXPECT_LT(std::abs(p.y()), 0.10 + 0.01) << o.name;
    EXPECT_GT(p.z(), 0.75) << o.name;
    EXPECT_LT((world.pose(o.name).translation() - p).norm(), 0.005) << o.name;
    if (!world.resting_on(o.name).empty()) ++stacked;
  }
  EXPECT_GE(stacked, 2);
  for (const ClutterObject& c : log) {
    EXPECT_EQ(c.item, "b");
    EXPECT_GE(c.tries, 1);
  }
  const std::vector<ObjectDescription> b = drop_clutter(table_only(), boxes(8, 5));
  const std::vector<ObjectDescription> other = drop_clutter(table_only(), boxes(8, 6));
  bool differs = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].name, b[i].name);
    EXPECT_TRUE(a[i].X_WO.matrix() == b[i].X_WO.matrix()) << a[i].name;
    differs = differs || !(a[i].X_WO.matrix() == other[i].X_WO.matrix());
  }
  EXPECT_TRUE(differs);
}

// A box on another rests on it; a box beside it does not; the top box rests on nothing.
TEST(Clutter, RestingOnFollowsTheContactGraph) {
  WorldDescription d = table_only();
  d.objects.push_back(box("low", {0.2, 0.1, 0.04}, {0.0, 0.0, 0.771}));
  d.objects.push_back(box("high", {0.1, 0.08, 0.04}, {0.02, 0.0, 0.812}));
  d.objects.push_back(box("beside", {0.1, 0.1, 0.04}, {0.0, 0.1005, 0.771}));
  World world(d);
  world.step(0.5);
  EXPECT_EQ(world.resting_on("low"), std::vector<std::string>{"high"});
  EXPECT_TRUE(world.resting_on("high").empty());
  EXPECT_TRUE(world.resting_on("beside").empty());
  EXPECT_THROW((void)world.resting_on("nothing"), SimError);
  // A board leaning on a box's edge (its centre below the contact) rests on the box too.
  WorldDescription lean = table_only();
  lean.objects.push_back(box("box", {0.06, 0.12, 0.05}, {0.0, 0.0, 0.776}));
  ObjectDescription board = box("board", {0.09, 0.13, 0.018}, {0.0, 0.085, 0.79});
  board.X_WO.linear() = Eigen::AngleAxisd(-0.44, Eigen::Vector3d::UnitX()).toRotationMatrix();
  lean.objects.push_back(board);
  World leaning(lean);
  leaning.step(1.0);
  ASSERT_GT(leaning.pose("board").translation().z(), 0.76);  // still leaning, not flat on the table
  EXPECT_EQ(leaning.resting_on("box"), std::vector<std::string>{"board"});
  EXPECT_TRUE(leaning.resting_on("board").empty());
}

// A ray down onto the stack hits the top box first; one beside it the table; one into the air
// nothing. A box overlapping two objects lists both (but the ignored), one in free air nothing.
TEST(Clutter, RaysAndBoxOverlapsNameTheBodies) {
  WorldDescription d = table_only();
  d.objects.push_back(box("low", {0.2, 0.1, 0.04}, {0.0, 0.0, 0.771}));
  d.objects.push_back(box("high", {0.1, 0.08, 0.04}, {0.02, 0.0, 0.812}));
  TrayDescription tray;
  tray.name = "bin";
  tray.centre_xy = Eigen::Vector2d(0.3, 0.0);
  d.trays.push_back(tray);
  World world(d);
  world.step(0.3);
  EXPECT_EQ(world.ray_hit({0.02, 0.0, 1.2}, {0.02, 0.0, 0.5}), std::optional<std::string>("high"));
  EXPECT_EQ(world.ray_hit({-0.09, 0.0, 1.2}, {-0.09, 0.0, 0.5}), std::optional<std::string>("low"));
  EXPECT_EQ(world.ray_hit({0.0, 0.3, 1.2}, {0.0, 0.3, 0.5}), std::optional<std::string>("table"));
  EXPECT_EQ(world.ray_hit({0.0, 0.0, 1.2}, {0.0, 0.0, 1.0}), std::nullopt);
  EXPECT_EQ(world.ray_hits({0.02, 0.0, 1.2}, {0.02, 0.0, 0.5}), (std::vector<std::string>{"high", "low", "table"}));
  // The bin's wall at x = 0.3 - 0.16 - 0.005.
  EXPECT_EQ(world.ray_hit({0.3 - 0.165, 0.0, 1.2}, {0.3 - 0.165, 0.0, 0.7}), std::optional<std::string>("bin"));
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0.0, 0.0, 0.79);
  EXPECT_EQ(world.box_overlaps(X, {0.01, 0.01, 0.01}), (std::vector<std::string>{"high", "low"}));
  EXPECT_EQ(world.box_overlaps(X, {0.01, 0.01, 0.01}, {"high"}), std::vector<std::string>{"low"});
  X.translation() = Eigen::Vector3d(0.0, 0.0, 1.0);
  EXPECT_TRUE(world.box_overlaps(X, {0.01, 0.01, 0.01}).empty());
  EXPECT_THROW((void)world.box_overlaps(X, {0.0, 0.01, 0.01}), SimError);
}

// The scene key: objects named by item (NAME_k for copies), after the listed ones, the tray
// built, the log filled; bad values are errors at their line.
TEST(Clutter, TheSceneKeyDropsNamedObjectsAndChecksItsValues) {
  const std::string scene = R"(seed: 4
table: {asset: table, top_height: 0.75}
objects:
  - {name: listed, asset: tea_box, scale: 0.8, shape: box, on_table: true, pose: {xyz: [0.4, 0.2, 0], rpy_deg: [-90, 0, 0]}}
clutter:
  size: [0.24, 0.18]
  tray: true
  items:
    - {name: tea, asset: tea_box, scale: 0.8, mass: 0.12, shape: box, rpy_deg: [-90, 0, 0], count: 2}
    - {name: book, asset: book, scale: 0.6, mass: 0.12, shape: box}
)";
  const SceneDescription s = parse_scene(scene, test::output_dir() / "clutter.yaml");
  ASSERT_EQ(s.world.objects.size(), 4U);
  EXPECT_EQ(s.world.objects[0].name, "listed");
  std::set<std::string> names;
  for (const auto& o : s.world.objects) names.insert(o.name);
  EXPECT_EQ(names, (std::set<std::string>{"listed", "tea_1", "tea_2", "book"}));
  ASSERT_EQ(s.world.trays.size(), 1U);
  EXPECT_EQ(s.world.trays[0].name, "tray");
  EXPECT_NEAR(s.world.trays[0].inner_size.x(), 0.28, 1e-12);
  EXPECT_EQ(s.clutter.size(), 3U);
  auto rejected = [&](const std::string& from, const std::string& to, const std::string& needle) {
    std::string text = scene;
    text.replace(text.find(from), from.size(), to);
    try {
      (void)parse_scene(text, "bad.yaml");
      ADD_FAILURE() << to << ": accepted";
    } catch (const SimError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  rejected("count: 2", "count: 0", "bad.yaml:9:");
  rejected("count: 2", "count: 1.5", "must be a whole number");
  rejected("count: 2", "count: 40", "clutter.items[0].count");
  rejected("size: [0.24, 0.18]", "size: [0.24, -1]", "clutter.size: sizes must be in (0, 10] m");
  rejected("tray: true", "tray: {wall_height: 0}", "clutter.tray.wall_height");
  rejected("tray: true", "trays: 1", "unknown key");
}

}  // namespace
}  // namespace siftservo::sim
