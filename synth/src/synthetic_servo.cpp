#include "siftservo/synth/synthetic_servo.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include "siftservo/servo/geometry.hpp"

namespace siftservo::synth {

namespace {
// Bit-reproducible standard normal (Box-Muller over the raw engine output).
double unit_uniform(std::mt19937_64& rng) {
  return (static_cast<double>(rng() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}
double normal(std::mt19937_64& rng) {
  const double a = unit_uniform(rng);
  const double b = unit_uniform(rng);
  return std::sqrt(-2.0 * std::log(a)) * std::cos(2.0 * std::numbers::pi * b);
}
}  // namespace

SyntheticResult run_synthetic_servo(const SyntheticRunOptions& options,
                                    const std::function<void(const SyntheticIteration&)>& progress) {
  SyntheticResult result;
  const PlanarScene scene(options.scene);
  const double lambda = options.scene.intrinsics.lambda();

  // Teach: the reference view's keypoints are the reference model (ids map points to features).
  const Observation reference = scene.observe(Eigen::Isometry3d::Identity());
  std::vector<int> reference_index(scene.points().size(), -1);
  for (std::size_t i = 0; i < reference.ids.size(); ++i)
    reference_index[static_cast<std::size_t>(reference.ids[i])] = static_cast<int>(i);
  servo::Controller controller(options.controller, reference.keypoints, options.scene.z_ref, lambda);

  std::mt19937_64 rng(options.seed);
  Eigen::Isometry3d X_RC = pose_from_task(options.start[0], options.start[1], options.start[2], options.start[3],
                                          options.start[4], options.start[5]);
  result.min_features_used = static_cast<int>(reference.keypoints.size());
  result.straight_line_mm = 1000.0 * X_RC.translation().norm();
  for (int k = 0; k < options.max_iterations; ++k) {
    // Observe, corrupt, match by ground-truth id (the matcher is tested on its own).
    Observation obs = scene.observe(X_RC);
    std::vector<servo::Match> matches;
    for (std::size_t i = 0; i < obs.ids.size(); ++i) {
      const bool drop = options.noise.dropout > 0.0 && unit_uniform(rng) < options.noise.dropout;
      servo::Keypoint& kp = obs.keypoints[i];
      if (options.noise.pixel > 0.0) {
        kp.u += options.noise.pixel * normal(rng);
        kp.v += options.noise.pixel * normal(rng);
        kp.phi = servo::wrap_angle(kp.phi + options.noise.pixel / kp.sigma * normal(rng));
        kp.sigma = std::max(0.1, kp.sigma + options.noise.pixel * normal(rng));
      }
      const int ref = reference_index[static_cast<std::size_t>(obs.ids[i])];
      if (!drop && ref >= 0) matches.push_back({ref, static_cast<int>(i), 0.0F});
    }
    const servo::ControlOutput out = controller.step(servo::verified(matches), obs.keypoints);  // ground-truth ids

    SyntheticIteration it;
    it.iteration = k;
    it.task = task_error(X_RC);
    it.diagnostics = out.diagnostics;
    it.twist = out.twist;
    result.min_features_used = std::min(result.min_features_used, out.diagnostics.used);
    if (result.iterations_to_tolerance < 0 && it.task.max_translation_mm() < 1.0 && it.task.max_rotation_deg() < 0.5)
      result.iterations_to_tolerance = k;
    if (progress) progress(it);
    result.log.push_back(it);

    const Eigen::Vector3d before = X_RC.translation();
    X_RC = servo::integrate_twist(X_RC, out.twist.value, 1.0);
    result.path_length_mm += 1000.0 * (X_RC.translation() - before).norm();
    result.iterations = k + 1;
  }
  result.final_error = task_error(X_RC);
  result.converged = result.final_error.max_translation_mm() <= options.tolerance_mm &&
                     result.final_error.max_rotation_deg() <= options.tolerance_deg;
  if (!result.converged) {
    const bool lost = !result.log.empty() && result.log.back().diagnostics.used == 0;
    result.failure = lost ? "all features lost from view" : "task error above tolerance after the last iteration";
  }
  return result;
}

}  // namespace siftservo::synth
