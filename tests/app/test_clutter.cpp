// Clutter (scenarios/clutter_tray.yaml, scenarios/leaning_box.yaml): the episode chooses what can
// be picked now, grasps it with the fingers pre-shaped, tries a failed attempt once more and
// reports what it cannot servo; a box leaning on another goes first. Real rendering, physics, SIFT.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "siftservo/demo/episode.hpp"
#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"
#include "siftservo/sim/renderer.hpp"

namespace fs = std::filesystem;
using namespace siftservo;

namespace {

sim::EglRenderer& renderer() {
  static sim::EglRenderer r;
  return r;
}

struct ClutterRun {
  demo::Scenario scenario;
  demo::EpisodeResult result;
};

ClutterRun run(const std::string& name, const std::vector<demo::Override>& overrides = {}) {
  ClutterRun r{demo::load_scenario(fs::path(SIFTSERVO_SOURCE_DIR) / "scenarios" / name, overrides), {}};
  const fs::path models =
      fs::path(SIFTSERVO_BINARY_DIR) / "test_output" / "clutter" / (name + std::to_string(overrides.size())) / "models";
  fs::remove_all(models);
  const auto taught = demo::teach_scenario(r.scenario, renderer(), models, true, nullptr);
  r.result = demo::run_episode(r.scenario, taught, renderer(), demo::EpisodeOptions{});
  return r;
}

// The tray is cleared: every object is grasped (on the first or the second attempt), refused
// at teaching, or reported not reachable with the reason (e.g. toppled by an earlier pick, its
// taught face no longer on top); each attempt says why it was chosen then; what rests on a target
// is never under it when it is chosen while another is free; the neighbours' displacement is
// measured at every attempt; the settled clutter is in the scenario.
TEST(Clutter, TheTrayIsClearedOrReported) {
  const ClutterRun r = run("clutter_tray.yaml");
  EXPECT_EQ(r.scenario.scene.clutter.size(), 8U);
  EXPECT_EQ(r.scenario.order, demo::Scenario::Order::kAuto);
  std::map<std::string, bool> grasped;
  std::map<std::string, std::string> refused;  // at teaching, or not reachable now (with the reason)
  int ranks = 0;
  for (const demo::TargetOutcome& o : r.result.targets) {
    grasped[o.name] = grasped[o.name] || o.grasped;
    if (o.failure.rfind("teaching ", 0) == 0) refused[o.name] = o.failure;
    if (o.failure.rfind("not reachable: ", 0) == 0) {  // reported when nothing left can be attempted
      refused[o.name] = o.failure;
      EXPECT_FALSE(o.pick) << o.name;
      continue;
    }
    ASSERT_TRUE(o.pick) << o.name;
    EXPECT_EQ(o.pick->rank, ++ranks);
    EXPECT_EQ(o.pick->reason.rfind(o.name + ": top face ", 0), 0U) << o.pick->reason;
    EXPECT_GT(o.pick->opening, 0.0);
    ASSERT_TRUE(o.disturbance) << o.name;
    EXPECT_GE(o.disturbance->max_mm, 0.0);
  }
  ASSERT_EQ(grasped.size(), 8U);
  int held = 0;
  for (const auto& [name, g] : grasped) {
    EXPECT_TRUE(g || refused.count(name) == 1) << name << " neither grasped nor reported with a reason";
    held += g ? 1 : 0;
  }
  EXPECT_GE(held, 6);
  int pick_rows = 0;
  for (const demo::StepRecord& row : r.result.log)
    if (row.status.rfind("pick ", 0) == 0) ++pick_rows;
  EXPECT_EQ(pick_rows, ranks);
}

// The book leans on the tea box: the tea box is deferred with that reason, the book goes first,
// then the tea box; both are grasped.
TEST(Clutter, ABoxLeaningOnAnotherGoesFirst) {
  const ClutterRun r = run("leaning_box.yaml");
  ASSERT_EQ(r.result.targets.size(), 2U);
  const demo::TargetOutcome& first = r.result.targets[0];
  const demo::TargetOutcome& second = r.result.targets[1];
  EXPECT_EQ(first.name, "book");
  ASSERT_TRUE(first.pick);
  EXPECT_NE(first.pick->reason.find("later: tea (book on it)"), std::string::npos) << first.pick->reason;
  EXPECT_EQ(second.name, "tea");
  EXPECT_TRUE(first.grasped) << first.failure;
  EXPECT_TRUE(second.grasped) << second.failure;
  ASSERT_TRUE(second.pick);
  EXPECT_TRUE(second.pick->under.empty());
}

// With 24 servo steps the book is within the precision stop's tolerances but not yet settled
// there: it goes on to the grasp with its grasp frame inside the capture region (a log row says
// so); the tea box settles before. With 10 steps both are still millimetres off, more than four
// times the tolerances: neither is grasped, whatever the capture region would allow.
TEST(Clutter, AtTheStepLimitTheGraspStopDecidesOnlyJustAboveThePrecisionStop) {
  auto limit_rows = [](const demo::EpisodeResult& e, const std::string& name) {
    int rows = 0;
    for (const demo::StepRecord& row : e.log)
      if (row.target == name && row.status.rfind("the capture stop at the step limit", 0) == 0) ++rows;
    return rows;
  };
  const ClutterRun r = run("leaning_box.yaml", {{"episode.control.max_steps", "24"}});
  ASSERT_EQ(r.result.targets.size(), 2U);
  const demo::TargetOutcome& book = r.result.targets[0];
  EXPECT_EQ(book.name, "book");
  EXPECT_EQ(book.iterations, 24);
  EXPECT_TRUE(book.converged);
  EXPECT_TRUE(book.grasped) << book.failure;
  EXPECT_EQ(limit_rows(r.result, "book"), 1);
  EXPECT_LT(r.result.targets[1].iterations, 24);
  EXPECT_EQ(limit_rows(r.result, "tea"), 0);
  const ClutterRun short_run = run("leaning_box.yaml", {{"episode.control.max_steps", "10"}});
  for (const demo::TargetOutcome& o : short_run.result.targets) {
    EXPECT_FALSE(o.grasped) << o.name;
    EXPECT_EQ(o.failure.rfind("servo did not converge within 10 steps", 0), 0U) << o.failure;
    EXPECT_EQ(limit_rows(short_run.result, o.name), 0);
  }
}

}  // namespace
