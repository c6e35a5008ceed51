#include "siftservo/demo/estimate_bias.hpp"

#include <cmath>
#include <random>

#include "siftservo/servo/task_space.hpp"
#include "siftservo/servo/visual_servo.hpp"

namespace siftservo::demo {

namespace {

struct Sums {
  Eigen::Matrix<double, 6, 1> sum = Eigen::Matrix<double, 6, 1>::Zero(), squares = sum;
  int n = 0;
  void add(const Eigen::Matrix<double, 6, 1>& e) {
    if (!e.allFinite()) return;
    sum += e;
    squares += e.cwiseProduct(e);
    ++n;
  }
  [[nodiscard]] EstimateErrors errors() const {
    EstimateErrors out;
    out.poses = n;
    if (n == 0) return out;
    out.mean = sum / n;
    out.rms = (squares / n).cwiseSqrt();
    return out;
  }
};

}  // namespace

EstimateBias measure_estimate_bias(const Scenario& scenario, sim::Renderer& renderer, const TaughtTarget& target,
                                   int poses, std::uint64_t seed, double shift, double angle) {
  const auto world = make_teach_world(scenario);
  servo::VisualServoOptions options;
  options.sift = scenario.sift;
  options.matcher = scenario.matcher;
  options.controller = scenario.controller;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Sums pose, moments;
  for (int k = 0; k < poses; ++k) {
    const double dx = shift * u(rng), dy = shift * u(rng), dz = shift * u(rng);
    const double a = angle * u(rng), b = angle * u(rng), g = angle * u(rng);
    const Eigen::Isometry3d X_RC = servo::pose_from_task(dx, dy, dz, a, b, g);
    const Eigen::Matrix<double, 6, 1> truth = servo::camera_displacement(servo::task_error(X_RC));
    // Frames of their own noise (teaching renders from frame 0 up).
    const cv::Mat image =
        render_view(renderer, scenario, *world, target.geometry.X_WR * X_RC, 1000000U + static_cast<std::uint64_t>(k));
    for (const servo::ControllerKind kind : {servo::ControllerKind::kStaged, servo::ControllerKind::kJacobian}) {
      options.controller.kind = kind;
      servo::VisualServo pipeline(servo::borrowed(target.model), options);
      const servo::ServoOutput out = pipeline.step(image);
      if (out.control.diagnostics.status != servo::StepStatus::kOk) continue;
      (kind == servo::ControllerKind::kStaged ? pose : moments).add(out.control.diagnostics.axis_error - truth);
    }
  }
  return {pose.errors(), moments.errors()};
}

}  // namespace siftservo::demo
