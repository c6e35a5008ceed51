// A moving target (scenarios/conveyor.yaml): the episode estimates the box's velocity from its own
// pose estimates, follows it, grasps it on the move and reports the motion; without feedforward
// the same start loses the box (the camera's saturated feedback cannot keep up with 40 mm/s); a
// scene without a conveyor keeps feedforward off. Real rendering, physics and SIFT.
#include <gtest/gtest.h>

#include <filesystem>

#include "siftservo/demo/episode.hpp"
#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"
#include "siftservo/sim/renderer.hpp"

namespace fs = std::filesystem;
using namespace siftservo;

namespace {

fs::path scenario_file(const std::string& name) { return fs::path(SIFTSERVO_SOURCE_DIR) / "scenarios" / name; }

sim::EglRenderer& renderer() {
  static sim::EglRenderer r;
  return r;
}

demo::EpisodeResult run(const std::vector<demo::Override>& overrides) {
  const demo::Scenario s = demo::load_scenario(scenario_file("conveyor.yaml"), overrides);
  const fs::path models = fs::path(SIFTSERVO_BINARY_DIR) / "test_output" / "moving_target" / "models";
  const auto taught = demo::teach_scenario(s, renderer(), models, true, nullptr);
  return demo::run_episode(s, taught, renderer(), demo::EpisodeOptions{});
}

TEST(MovingTarget, FollowsEstimatesAndGraspsABoxOnTheBelt) {
  const demo::EpisodeResult e = run({});
  ASSERT_EQ(e.targets.size(), 1U);
  const demo::TargetOutcome& t = e.targets.front();
  EXPECT_TRUE(t.converged) << t.failure;
  EXPECT_TRUE(t.grasped) << t.failure;
  ASSERT_TRUE(t.motion);
  EXPECT_TRUE(t.motion->feedforward);
  ASSERT_TRUE(t.motion->estimated_velocity);
  EXPECT_NEAR(t.motion->belt_velocity.x(), 0.04, 1e-12);
  // The estimate within 1 mm/s of the belt; the servo on the moving box within 1 mm / 0.5 deg.
  EXPECT_LT((*t.motion->estimated_velocity - t.motion->belt_velocity).norm(), 1e-3);
  EXPECT_LT(t.motion->steady_translation_mm, 1.0);
  EXPECT_LT(t.motion->steady_rotation_deg, 0.5);
  EXPECT_LT(t.final_task_error.max_translation_mm(), 1.0);
  // The log carries the estimate on the servo rows once two frames were seen.
  int with_velocity = 0;
  for (const demo::StepRecord& r : e.log)
    if (r.target_velocity) ++with_velocity;
  EXPECT_GE(with_velocity, t.iterations - 2);
}

TEST(MovingTarget, WithoutFeedforwardTheBoxGetsAway) {
  const demo::EpisodeResult e = run({{"episode.control.feedforward", "false"}});
  const demo::TargetOutcome& t = e.targets.front();
  EXPECT_FALSE(t.grasped);
  ASSERT_TRUE(t.motion);
  EXPECT_FALSE(t.motion->feedforward);
  EXPECT_FALSE(t.motion->estimated_velocity);
  // While the box was still in view the camera trailed it by centimetres.
  EXPECT_GT(t.motion->moving_translation_mm, 10.0);
  for (const demo::StepRecord& r : e.log) EXPECT_FALSE(r.target_velocity);
}

TEST(MovingTarget, FeedforwardKeyIsCheckedAndAutoIsOffWithoutAConveyor) {
  EXPECT_THROW((void)demo::load_scenario(scenario_file("conveyor.yaml"), {{"episode.control.feedforward", "maybe"}}),
               demo::ScenarioError);
  const demo::Scenario paper = demo::load_scenario(scenario_file("paper_experiment.yaml"));
  EXPECT_EQ(paper.control.feedforward, demo::ControlTiming::Feedforward::kAuto);
  EXPECT_FALSE(paper.scene.world.conveyor);
}

}  // namespace
