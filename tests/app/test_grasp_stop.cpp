// The grasp stop (episode.sequencer.tolerance: capture): a logo cube that the precision stop
// refuses at teaching is servoed until the grasp frame's confident estimate is inside the capture
// region, and grasped, with its true grasp frame inside the region; the summary states the stop.
// Real rendering, physics and SIFT (assimp's test models).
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

const fs::path kScenario = fs::path(SIFTSERVO_SOURCE_DIR) / "tests" / "app" / "data" / "logo_cube_capture.yaml";

sim::EglRenderer& renderer() {
  static sim::EglRenderer r;
  return r;
}

demo::EpisodeResult run(const std::vector<demo::Override>& overrides, std::vector<demo::TaughtTarget>* taught_out) {
  const demo::Scenario s = demo::load_scenario(kScenario, overrides);
  const fs::path models = fs::path(SIFTSERVO_BINARY_DIR) / "test_output" / "grasp_stop" / "models";
  auto taught = demo::teach_scenario(s, renderer(), models, true, nullptr);
  demo::EpisodeResult e = demo::run_episode(s, taught, renderer(), demo::EpisodeOptions{});
  if (taught_out) *taught_out = std::move(taught);
  return e;
}

TEST(GraspStop, ServoesAndGraspsWhatThePrecisionStopRefuses) {
  if (!fs::exists("/usr/share/assimp/models/glTF2/BoxTextured-glTF/BoxTextured.gltf"))
    GTEST_SKIP() << "assimp's test models are not installed";
  std::vector<demo::TaughtTarget> taught;
  const demo::EpisodeResult capture = run({}, &taught);
  const demo::TargetOutcome& t = capture.targets.front();
  EXPECT_TRUE(t.converged) << t.failure;
  EXPECT_TRUE(t.grasped) << t.failure;
  // The true grasp frame is inside the region at the approach (no false convergence).
  ASSERT_EQ(taught.size(), 1U);
  const grasp::CaptureRegion& region = taught.front().geometry.capture;
  EXPECT_GT(region.across, 0.02);
  EXPECT_TRUE(grasp::inside_capture(region, servo::camera_displacement(t.final_task_error)));

  // The precision stop refuses the same cube at teaching, with the reason.
  const demo::EpisodeResult precision = run({{"episode.sequencer.tolerance", "precision"}}, nullptr);
  EXPECT_FALSE(precision.targets.front().grasped);
  EXPECT_NE(precision.targets.front().failure.find("cannot support a confident pose"), std::string::npos)
      << precision.targets.front().failure;
}

}  // namespace
