// demo::Episode, the step interface: the built-in loop through it is run_episode's episode row
// for row; a zero twist leaves the camera still; the caller's twist moves it; episode.randomize
// is the same world for the same seed and another for another; misuse is refused with a message;
// the recorder writes one row per servo step. Real rendering, physics and SIFT.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "siftservo/demo/episode.hpp"
#include "siftservo/demo/outputs.hpp"
#include "siftservo/demo/recording.hpp"
#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"
#include "siftservo/sim/renderer.hpp"

namespace fs = std::filesystem;
using namespace siftservo;
using demo::Episode;

namespace {

fs::path scenario_file(const std::string& name) { return fs::path(SIFTSERVO_SOURCE_DIR) / "scenarios" / name; }
fs::path work(const std::string& name) {
  const fs::path dir = fs::path(SIFTSERVO_BINARY_DIR) / "test_output" / "episode_step" / name;
  fs::create_directories(dir);
  return dir;
}

std::string read(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

sim::EglRenderer& renderer() {
  static sim::EglRenderer r;
  return r;
}

/// The paper's experiment, taught once for every test (the models in one folder).
struct Taught {
  demo::Scenario scenario;
  std::vector<demo::TaughtTarget> targets;
};
const Taught& paper() {
  static const Taught t = [] {
    Taught x;
    x.scenario = demo::load_scenario(scenario_file("paper_experiment.yaml"));
    x.targets = demo::teach_scenario(x.scenario, renderer(), work("models"), true, nullptr);
    return x;
  }();
  return t;
}

/// The built-in loop through the step interface.
demo::EpisodeResult step_through(Episode& e) {
  e.reset();
  while (!e.done()) {
    const demo::Transition t = e.servo_step();
    if (t.info.converged) (void)e.grasp();
  }
  return e.finish();
}

}  // namespace

TEST(EpisodeStep, TheBuiltInLoopThroughTheStepInterfaceIsRunEpisodeRowForRow) {
  const Taught& p = paper();
  const demo::EpisodeResult direct = demo::run_episode(p.scenario, p.targets, renderer(), {});
  Episode e(p.scenario, p.targets, renderer());
  const demo::EpisodeResult stepped = step_through(e);
  ASSERT_TRUE(direct.success);
  EXPECT_TRUE(stepped.success);
  ASSERT_EQ(direct.targets.size(), stepped.targets.size());
  EXPECT_EQ(direct.targets[0].iterations, stepped.targets[0].iterations);
  const fs::path dir = work("same");
  demo::write_log(dir / "direct.csv", direct.log);
  demo::write_log(dir / "stepped.csv", stepped.log);
  const std::string a = read(dir / "direct.csv");
  EXPECT_GT(a.size(), 1000U);
  EXPECT_EQ(a, read(dir / "stepped.csv"));
  EXPECT_DOUBLE_EQ(direct.sim_time, stepped.sim_time);
}

TEST(EpisodeStep, AZeroTwistLeavesTheCameraStillAndACallersTwistMovesIt) {
  const Taught& p = paper();
  Episode e(p.scenario, p.targets, renderer());
  const Eigen::Isometry3d X0 = e.reset(1).X_WC;
  for (int k = 0; k < 3; ++k) {
    const demo::Transition t = e.step(servo::Vector6d::Zero());
    EXPECT_LT((t.observation.X_WC.translation() - X0.translation()).norm(), 1e-9);
    EXPECT_LT(Eigen::AngleAxisd(t.observation.X_WC.linear().transpose() * X0.linear()).angle(), 1e-9);
    EXPECT_FALSE(t.terminated || t.truncated);
    EXPECT_GT(t.info.pipeline.matched.matches.size(), 20U);  // the pipeline saw the target
    EXPECT_LT(t.reward, 0.0);
  }
  // 10 mm/s along the camera's x for one period (after the latency): the camera moves along its
  // own x and not much else.
  (void)e.step((servo::Vector6d() << 0.01, 0, 0, 0, 0, 0).finished());
  const Eigen::Isometry3d X1 = e.step(servo::Vector6d::Zero()).observation.X_WC;
  const Eigen::Vector3d moved_C = X0.linear().transpose() * (X1.translation() - X0.translation());
  EXPECT_GT(moved_C.x(), 0.002);
  EXPECT_LT(std::abs(moved_C.y()) + std::abs(moved_C.z()), 0.2 * moved_C.x());
}

TEST(EpisodeStep, ASeedIsTheSameWorldAndAnotherSeedAnother) {
  const Taught& p = paper();
  demo::Scenario s = demo::load_scenario(scenario_file("paper_experiment.yaml"),
                                         {{"episode.randomize",
                                           "{light_rotation_deg: [-30, 30], ambient: [0.3, 0.4], noise_sigma: [1, 2], "
                                           "object_xy_mm: [-10, 10], start_xyz_mm: [-5, 5]}"}});
  Episode e(s, p.targets, renderer());
  const cv::Mat a = e.reset(7).image.clone();
  const auto drawn = e.randomized();
  ASSERT_EQ(drawn.size(), 3U + 2U * 2U + 3U);  // lights, ambient, noise; x, y per object; x, y, z start
  const demo::Transition ta = e.step(servo::Vector6d::Zero());
  const cv::Mat b = e.reset(7).image.clone();
  EXPECT_EQ(e.randomized(), drawn);
  const demo::Transition tb = e.step(servo::Vector6d::Zero());
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(ta.observation.image, tb.observation.image, cv::NORM_INF), 0.0);
  const cv::Mat c = e.reset(8).image.clone();
  EXPECT_NE(e.randomized(), drawn);
  EXPECT_GT(cv::norm(a, c, cv::NORM_L1), 1000.0);
  // Without the section nothing is drawn and the first seedless reset is the scenario's own seed.
  Episode plain(p.scenario, p.targets, renderer());
  (void)plain.reset();
  EXPECT_TRUE(plain.randomized().empty());
  EXPECT_EQ(plain.seed(), p.scenario.scene.seed);
  (void)plain.reset();
  EXPECT_NE(plain.seed(), p.scenario.scene.seed);
}

TEST(EpisodeStep, MisuseIsRefusedWithAMessage) {
  const Taught& p = paper();
  Episode e(p.scenario, p.targets, renderer());
  EXPECT_THROW((void)e.servo_step(), demo::EpisodeError);
  (void)e.reset();
  servo::Vector6d bad = servo::Vector6d::Zero();
  bad[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)e.step(bad), std::invalid_argument);
  // A grasp asked for far from the target fails honestly; the episode then ends.
  const demo::TargetOutcome out = e.grasp();
  EXPECT_FALSE(out.grasped);
  EXPECT_FALSE(out.converged);
  EXPECT_FALSE(out.failure.empty());
  EXPECT_TRUE(e.done());
  try {
    (void)e.step(servo::Vector6d::Zero());
    FAIL() << "a step after the end was taken";
  } catch (const demo::EpisodeError& err) {
    EXPECT_NE(std::string(err.what()).find("call reset()"), std::string::npos) << err.what();
  }
  // Finished: the world is released and every call but reset() is refused, then reset() starts anew.
  const demo::EpisodeResult r = e.finish();
  EXPECT_FALSE(r.success);
  EXPECT_THROW((void)e.step(servo::Vector6d::Zero()), demo::EpisodeError);
  EXPECT_THROW((void)e.observe(), demo::EpisodeError);
  EXPECT_THROW((void)e.finish(), demo::EpisodeError);
  (void)e.reset();
  EXPECT_FALSE(e.done());
  EXPECT_GT(e.servo_step().info.pipeline.matched.matches.size(), 20U);
}

TEST(EpisodeStep, TheRecorderWritesOneRowPerServoStep) {
  const Taught& p = paper();
  const fs::path dir = work("recording");
  fs::remove_all(dir);
  demo::Recorder recorder(dir);
  demo::EpisodeOptions options;
  options.step_sink = [&](const demo::StepSample& s) { recorder.add(s); };
  recorder.begin(p.scenario, p.scenario.scene.seed, {});
  const demo::EpisodeResult r = demo::run_episode(p.scenario, p.targets, renderer(), options);
  recorder.end(r);
  int servo_rows = 0;
  for (const auto& row : r.log) servo_rows += row.state == grasp::State::kServo ? 1 : 0;
  std::ifstream steps(dir / "episode_0000" / "steps.csv");
  int lines = 0;
  for (std::string line; std::getline(steps, line);) ++lines;
  EXPECT_EQ(lines, servo_rows + 1);  // the header
  EXPECT_TRUE(fs::is_regular_file(dir / "episode_0000" / "frames" / "step_000000.png"));
  EXPECT_NE(read(dir / "episode_0000" / "meta.json").find("\"success\": true"), std::string::npos);
  EXPECT_NE(read(dir / "episodes.csv").find("episode_0000,\"paper_experiment\",1,"), std::string::npos);
}

TEST(ScenarioOverrides, SetKeysByTheirDottedPathAndNameTheKeyWhenWrong) {
  const fs::path file = scenario_file("paper_experiment.yaml");
  const demo::Scenario s = demo::load_scenario(file, {{"episode.controller.kind", "staged"},
                                                      {"objects.0.mass", "0.2"},
                                                      {"episode.control.max_steps", "99"},
                                                      {"episode.robot", "arm6"}});
  EXPECT_EQ(s.controller.kind, servo::ControllerKind::kStaged);
  EXPECT_DOUBLE_EQ(s.scene.world.objects[0].mass, 0.2);
  EXPECT_EQ(s.control.max_steps, 99);
  EXPECT_EQ(s.robot.model, "arm6");
  auto message = [&](const std::vector<demo::Override>& o) {
    try {
      (void)demo::load_scenario(file, o);
    } catch (const demo::ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(message({{"objects.9.mass", "1"}}).find("override objects.9.mass: objects.9: the list has 2 entries"),
            std::string::npos)
      << message({{"objects.9.mass", "1"}});
  EXPECT_NE(message({{"seed.x", "1"}}).find("override seed.x: seed is a value"), std::string::npos)
      << message({{"seed.x", "1"}});
  EXPECT_NE(message({{"episode.controller.kind", "fast"}}).find("episode.controller.kind: expected staged"),
            std::string::npos);
  EXPECT_NE(message({{"episode.colour", "red"}}).find("episode.colour: unknown key"), std::string::npos);
  EXPECT_NE(message({{"episode.randomize.ambient", "[0.5, 0.1]"}}).find("episode.randomize.ambient: expected [lo, hi]"),
            std::string::npos);
  EXPECT_NE(message({{"..", "1"}}).find("expected a dotted key path"), std::string::npos);
  EXPECT_NE(message({{"episode.robot", "{model: arm6, base: {xyz: [1e300, 0, 0.75]}}"}})
                .find("episode.robot.base.xyz: must be within 100 m of the world origin"),
            std::string::npos)
      << message({{"episode.robot", "{model: arm6, base: {xyz: [1e300, 0, 0.75]}}"}});
}
