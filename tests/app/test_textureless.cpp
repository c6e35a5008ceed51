// Objects SIFT cannot drive, end to end (real rendering, physics, the edge tracker): teaching
// verifies fewer than teach.edge_tracking_below features and gives the target an edge model, the
// servo runs on the tracked mesh (every servo row's status says [edges]), and the grasp succeeds
// with the true grasp frame inside the capture region. scenarios/textureless.yaml (a sparse and a
// tiled print) and the Collada duck (assimp's test models).
#include <gtest/gtest.h>

#include <filesystem>

#include "siftservo/demo/episode.hpp"
#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"
#include "siftservo/servo/task_space.hpp"
#include "siftservo/sim/renderer.hpp"

namespace fs = std::filesystem;
using namespace siftservo;

namespace {

sim::EglRenderer& renderer() {
  static sim::EglRenderer r;
  return r;
}

void expect_grasped_by_edges(const demo::Scenario& s, const std::string& label) {
  const fs::path models = fs::path(SIFTSERVO_BINARY_DIR) / "test_output" / "textureless" / label;
  fs::remove_all(models);
  const auto taught = demo::teach_scenario(s, renderer(), models, false, nullptr);
  for (const demo::TaughtTarget& t : taught) {
    ASSERT_TRUE(t.model.edges) << t.name << ": " << t.model.report.after_verification << " verified";
    EXPECT_LT(t.model.report.after_verification, s.teach.edge_tracking_below) << t.name;
    // The saved model reads back with its edge model.
    const servo::ReferenceModel loaded = servo::ReferenceModel::load(t.model_file);
    ASSERT_TRUE(loaded.edges) << t.model_file;
    EXPECT_EQ(loaded.edges->triangles.size(), t.model.edges->triangles.size());
  }
  const demo::EpisodeResult e = demo::run_episode(s, taught, renderer(), demo::EpisodeOptions{});
  ASSERT_EQ(e.targets.size(), taught.size());
  for (std::size_t i = 0; i < taught.size(); ++i) {
    const demo::TargetOutcome& t = e.targets[i];
    EXPECT_TRUE(t.converged) << t.name << ": " << t.failure;
    EXPECT_TRUE(t.grasped) << t.name << ": " << t.failure;
    EXPECT_TRUE(grasp::inside_capture(taught[i].geometry.capture, servo::camera_displacement(t.final_task_error)))
        << t.name << ": " << t.final_task_error.max_translation_mm() << " mm, " << t.final_task_error.max_rotation_deg()
        << " deg";
    int servo_rows = 0, edge_rows = 0;
    for (const demo::StepRecord& row : e.log)
      if (row.target == t.name && row.state == grasp::State::kServo) {
        ++servo_rows;
        edge_rows += row.status.find("[edges]") != std::string::npos ? 1 : 0;
      }
    EXPECT_GT(servo_rows, 0) << t.name;
    EXPECT_EQ(edge_rows, servo_rows) << t.name;
  }
}

TEST(Textureless, PrintsWithoutStableFeaturesAreGraspedByTheirEdges) {
  expect_grasped_by_edges(demo::load_scenario(fs::path(SIFTSERVO_SOURCE_DIR) / "scenarios" / "textureless.yaml", {}),
                          "prints");
}

// A saved model is reused while teach.edge_tracking_below asks for the same perception, and taught
// again when it does not (the threshold is not part of the provenance).
TEST(Textureless, ASavedModelIsTaughtAgainWhenTheThresholdAsksForTheOtherPerception) {
  const fs::path file = fs::path(SIFTSERVO_SOURCE_DIR) / "scenarios" / "textureless.yaml";
  const fs::path models = fs::path(SIFTSERVO_BINARY_DIR) / "test_output" / "textureless" / "reuse";
  fs::remove_all(models);
  const demo::Scenario edges = demo::load_scenario(file, {});
  const demo::Scenario sift = demo::load_scenario(file, {{"episode.teach.edge_tracking_below", "0"}});
  (void)demo::teach_scenario(edges, renderer(), models, true, nullptr);
  for (const demo::TaughtTarget& t : demo::teach_scenario(edges, renderer(), models, true, nullptr)) {
    EXPECT_TRUE(t.loaded) << t.name << ": " << t.reteach_reason;
    EXPECT_TRUE(t.model.edges) << t.name;
  }
  for (const demo::TaughtTarget& t : demo::teach_scenario(sift, renderer(), models, true, nullptr)) {
    EXPECT_FALSE(t.loaded) << t.name;
    EXPECT_FALSE(t.model.edges) << t.name;
    EXPECT_NE(t.reteach_reason.find("no longer asks for"), std::string::npos) << t.reteach_reason;
  }
  for (const demo::TaughtTarget& t : demo::teach_scenario(edges, renderer(), models, true, nullptr)) {
    EXPECT_FALSE(t.loaded) << t.name;
    EXPECT_TRUE(t.model.edges) << t.name;
    EXPECT_NE(t.reteach_reason.find("no edge model"), std::string::npos) << t.reteach_reason;
  }
}

TEST(Textureless, TheDuckIsGraspedByItsSilhouette) {
  const char* duck = "/usr/share/assimp/models/Collada/duck.dae";
  if (!fs::exists(duck)) GTEST_SKIP() << "assimp's test models are not installed";
  const std::string yaml =
      std::string(R"(seed: 2
physics: {time_step: 0.004166666666666667, settle_time: 0.5}
table: {asset: table, top_height: 0.75}
objects:
  - {name: duck, mesh: )") +
      duck +
      R"(, scale: 0.05, up_axis: y, recentre: true, mass: 0.1, shape: hull, on_table: true, pose: {xyz: [0.02, -0.01, 0], rpy_deg: [0, 0, 40]}}
camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}
noise: {sigma: 1}
episode:
  targets: [duck]
  start:
    displacement: {xyz_mm: [20, -15, 25], rpy_deg: [5, -6, -25]}
  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}
  sequencer: {tolerance: capture, drop: {xyz: [0.0, 0.30, 0.95]}}
)";
  expect_grasped_by_edges(demo::parse_scenario(yaml, "duck.yaml"), "duck");
}

}  // namespace
