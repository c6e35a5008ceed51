// The controller on keypoints from your own tracker, with only siftservo::servo_core (Eigen; no
// OpenCV header is reachable from here): reference features on a plane 0.13 m in front of the
// camera, the same features seen from a camera 1 cm to the right and turned by 5 deg about its
// optical axis; the decoupled moment controller's twist brings it back.
#include "siftservo/servo/basic_types.hpp"
#include "siftservo/servo/confidence.hpp"
#include "siftservo/servo/controller.hpp"
#include "siftservo/servo/geometry.hpp"
#include "siftservo/servo/moments.hpp"
#include "siftservo/servo/planar_pose.hpp"
#include "siftservo/servo/task_space.hpp"

#if defined(CV_VERSION) || __has_include(<opencv2/core.hpp>)
#error "servo_core's headers and include path must not bring OpenCV"
#endif

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

int main() {
  namespace sv = siftservo::servo;
  const double lambda = 300.0, z_ref = 0.13;
  // A tracker's features: 6 x 5 points with a scale and an orientation each.
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 5; ++j) points.emplace_back(-0.05 + 0.02 * i, -0.04 + 0.02 * j, z_ref);
  auto observe = [&](const Eigen::Isometry3d& X_RC) {
    const Eigen::Isometry3d X_CR = X_RC.inverse();
    const double roll = std::atan2(X_CR.linear()(1, 0), X_CR.linear()(0, 0));
    std::vector<sv::Keypoint> out;
    for (std::size_t k = 0; k < points.size(); ++k) {
      const Eigen::Vector3d p = X_CR * points[k];
      out.push_back({lambda * p.x() / p.z(), lambda * p.y() / p.z(),
                     sv::wrap_angle(0.3 * static_cast<double>(k) + roll), lambda * 0.003 / p.z(), 0.0F, 0});
    }
    return out;
  };
  const std::vector<sv::Keypoint> reference = observe(Eigen::Isometry3d::Identity());
  Eigen::Isometry3d X_RC = Eigen::Isometry3d::Identity();
  X_RC.translation() = Eigen::Vector3d(0.01, 0.0, 0.0);
  X_RC.linear() = sv::rotation_z(5.0 * std::numbers::pi / 180.0);
  const std::vector<sv::Keypoint> current = observe(X_RC);
  std::vector<sv::Match> matches;
  for (int k = 0; k < static_cast<int>(points.size()); ++k) matches.push_back({k, k, 0.0F});

  sv::ControllerOptions options;
  options.kind = sv::ControllerKind::kDecoupled;
  sv::Controller controller(options, reference, z_ref, lambda);
  const sv::ControlOutput out = controller.step(sv::verified(matches), current);
  const auto& v = out.twist.value;
  const sv::TaskError e = sv::task_error(X_RC);
  std::printf("displacement x %.1f mm, gamma %.1f deg (task frame); status %s\n", e.x_mm, e.gamma_deg,
              out.diagnostics.status_text().c_str());
  std::printf("twist: T = (%.5f, %.5f, %.5f) m, omega = (%.5f, %.5f, %.5f) rad per step\n", v(0), v(1), v(2), v(3),
              v(4), v(5));
  // Back to the left (T_x < 0) and turn back (omega_z < 0).
  const bool ok = out.diagnostics.used == static_cast<int>(points.size()) && v(0) < 0.0 && v(5) < 0.0;
  std::printf("%s\n", ok ? "ok" : "unexpected result");
  return ok ? 0 : 1;
}
