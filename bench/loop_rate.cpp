// Servo loop rate at 320x240: render, SIFT, match, moments + control, each timed, over a short
// servo run of the paper experiment's first target (the gripper follows the commands).
// Run: <build>/bench/siftservo_loop_rate [SCENARIO.yaml] [steps]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <numeric>
#include <vector>

#include "siftservo/demo/episode.hpp"
#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"
#include "siftservo/grasp/camera.hpp"
#include "siftservo/grasp/gripper.hpp"
#include "siftservo/servo/sift_extractor.hpp"
#include "siftservo/servo/visual_servo.hpp"
#include "siftservo/sim/renderer.hpp"

using namespace siftservo;
using Clock = std::chrono::steady_clock;

namespace {
double ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }
}  // namespace

int main(int argc, char** argv) {
  siftservo::servo::keep_sift_memory();
  const std::string file = argc > 1 ? argv[1] : std::string(SIFTSERVO_SOURCE_DIR) + "/scenarios/paper_experiment.yaml";
  const int steps = argc > 2 ? std::max(1, std::atoi(argv[2])) : 60;
  demo::Scenario scenario;
  try {
    scenario = demo::load_scenario(file);
  } catch (const std::exception& e) {
    std::cerr << e.what() << "\n";
    return 2;
  }
  sim::EglRenderer renderer;
  const auto models = std::filesystem::temp_directory_path() / "siftservo_loop_rate_models";
  const auto taught = demo::teach_scenario(scenario, renderer, models, false, nullptr);
  const demo::TaughtTarget& target = taught.front();

  auto world = sim::make_world(scenario.scene);
  const Eigen::Isometry3d X_WC0 = target.geometry.X_WR * scenario.targets.front().start.pose(scenario.teach.z_ref);
  grasp::Gripper gripper(*world, scenario.gripper, X_WC0 * scenario.gripper.X_PC.inverse());
  gripper.step(scenario.scene.settle_time);
  // The pipeline as the episode builds it (the model's SIFT settings, its geometric check, views, law).
  servo::VisualServoOptions vo;
  vo.sift = scenario.sift;
  vo.matcher = scenario.matcher;
  vo.controller = scenario.controller;
  servo::VisualServo pipeline(std::make_shared<const servo::ReferenceModel>(target.model), vo);

  std::vector<double> render_ms, sift_ms, match_ms, control_ms, total_ms;
  std::vector<double> keypoints, matches;
  for (int k = 0; k < steps; ++k) {
    const auto t0 = Clock::now();
    const cv::Mat frame = demo::render_view(renderer, scenario, *world, gripper.camera_pose(),
                                            static_cast<std::uint64_t>(k), gripper.draw_items());
    const auto t1 = Clock::now();
    const servo::ServoOutput step = pipeline.step(frame);  // SIFT, match, moments + control law
    const auto t4 = Clock::now();
    const servo::KeypointSet& current = step.current;
    const servo::MatchResult& matched = step.matched;
    const servo::ControlOutput& out = step.control;
    render_ms.push_back(ms(t0, t1));
    sift_ms.push_back(step.times.sift.wall_ms);
    match_ms.push_back(step.times.match.wall_ms);
    control_ms.push_back(step.times.control.wall_ms);
    total_ms.push_back(ms(t0, t4));
    keypoints.push_back(static_cast<double>(current.size()));
    matches.push_back(static_cast<double>(matched.matches.size()));
    // Move as the episode does (not timed: simulated time, not the loop's compute).
    gripper.command_camera_twist(out.twist.value / scenario.control.period);
    gripper.step(scenario.control.period);
  }
  auto mean = [](const std::vector<double>& v) {
    return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  };
  std::printf("servo loop at %dx%d over %d steps of %s (%s)\n", scenario.scene.camera.width,
              scenario.scene.camera.height, steps, file.c_str(), renderer.description().c_str());
  std::printf("  keypoints per frame %.0f, matches %.0f of %zu reference features\n", mean(keypoints), mean(matches),
              target.model.features.size());
  std::printf("  render + readback  %7.2f ms\n", mean(render_ms));
  std::printf("  SIFT               %7.2f ms\n", mean(sift_ms));
  std::printf("  match              %7.2f ms\n", mean(match_ms));
  std::printf("  moments + control  %7.3f ms\n", mean(control_ms));
  std::printf("  total              %7.2f ms  -> loop rate %.1f Hz\n", mean(total_ms), 1000.0 / mean(total_ms));
  return 0;
}
