// The closed servo loop over the synthetic planar scene: observe -> match by id -> controller ->
// twist -> integrate the camera pose. Optional pixel noise and random per-step dropout.
// Task-space displacements (the paper's Fig. 1): siftservo/servo/task_space.hpp.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "siftservo/servo/controller.hpp"
#include "siftservo/servo/task_space.hpp"
#include "siftservo/synth/planar_scene.hpp"

namespace siftservo::synth {

// The task-space displacement moved to the servo core (siftservo/servo/task_space.hpp).
using servo::pose_from_task;
using servo::task_error;
using servo::TaskError;

struct SyntheticNoise {
  double pixel = 0.0;    ///< [px] std of Gaussian noise on u and v. Orientation and scale noise
                         ///< follow from it: std(phi) = pixel / sigma rad, std(sigma) = pixel px.
  double dropout = 0.0;  ///< probability that a matched feature is lost in a step
};

struct SyntheticRunOptions {
  PlanarSceneOptions scene{};
  servo::ControllerOptions controller{};
  SyntheticNoise noise{};
  /// Start displacement (m, rad): the paper's dx=-50 mm, dy=-60 mm, dz=+50 mm, dalpha=23 deg, dgamma=-60 deg.
  double start[6] = {
      -0.050, -0.060, 0.050, 23.0 * 3.14159265358979323846 / 180.0, 0.0, -60.0 * 3.14159265358979323846 / 180.0};
  int max_iterations = 400;
  std::uint64_t seed = 1;
  /// Converged when the final task error is within these (mm, deg).
  double tolerance_mm = 1.0;
  double tolerance_deg = 0.5;
};

struct SyntheticIteration {
  int iteration = 0;
  TaskError task;
  servo::Diagnostics diagnostics;
  servo::Twist twist;
};

struct SyntheticResult {
  bool converged = false;
  int iterations = 0;
  int iterations_to_tolerance = -1;  ///< first iteration within 1 mm / 0.5 deg (-1: never)
  TaskError final_error;
  int min_features_used = 0;
  double path_length_mm = 0.0;    ///< length of the camera centre's path
  double straight_line_mm = 0.0;  ///< distance from the start to the reference camera centre
  std::string failure;            ///< empty on success
  std::vector<SyntheticIteration> log;
};

/// Runs the loop; `progress` (if set) is called after every iteration.
SyntheticResult run_synthetic_servo(const SyntheticRunOptions& options,
                                    const std::function<void(const SyntheticIteration&)>& progress = {});

}  // namespace siftservo::synth
