#include "siftservo/synth/planar_scene.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "siftservo/servo/geometry.hpp"

namespace siftservo::synth {

namespace {
// Uniform double in [lo, hi) from the raw 64-bit engine output (bit-reproducible everywhere,
// unlike std::uniform_real_distribution whose algorithm is implementation-defined).
double uniform(std::mt19937_64& rng, double lo, double hi) {
  const double unit = static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
  return lo + (hi - lo) * unit;
}
}  // namespace

PlanarScene::PlanarScene(const PlanarSceneOptions& options) : options_(options) {
  options_.intrinsics.validate();
  if (!(options_.z_ref > 0.0) || !(options_.width > 0.0) || !(options_.height > 0.0) || options_.n_points < 0 ||
      !(options_.min_size > 0.0) || options_.max_size < options_.min_size)
    throw std::invalid_argument("PlanarSceneOptions: z_ref, width, height, sizes must be positive");
  const Eigen::Matrix3d R_plane = servo::rotation_x(options_.tilt);
  const Eigen::Vector3d e1 = R_plane.col(0);
  const Eigen::Vector3d e2 = R_plane.col(1);
  normal_R_ = R_plane.col(2);
  const Eigen::Vector3d centre(0.0, 0.0, options_.z_ref);
  std::mt19937_64 rng(options_.seed);
  points_.reserve(static_cast<std::size_t>(options_.n_points));
  for (int i = 0; i < options_.n_points; ++i) {
    const double a = uniform(rng, -0.5 * options_.width, 0.5 * options_.width);
    const double b = uniform(rng, -0.5 * options_.height, 0.5 * options_.height);
    const double theta = uniform(rng, -std::numbers::pi, std::numbers::pi);
    const double size = uniform(rng, options_.min_size, options_.max_size);
    points_.push_back({centre + a * e1 + b * e2, std::cos(theta) * e1 + std::sin(theta) * e2, size});
  }
}

Observation PlanarScene::observe(const Eigen::Isometry3d& X_RC) const {
  Observation obs;
  const servo::Intrinsics& K = options_.intrinsics;
  const double lambda = K.lambda();
  const Eigen::Isometry3d X_CR = X_RC.inverse();
  const Eigen::Vector3d n_C = X_CR.linear() * normal_R_;
  const double offset = n_C.dot(X_CR * points_.front().position_R);  // plane: n_C . P = offset
  if (points_.empty() || !(offset > 0.0)) return obs;                // camera behind the plane: nothing visible
  for (std::size_t i = 0; i < points_.size(); ++i) {
    const Eigen::Vector3d P = X_CR * points_[i].position_R;
    if (P.z() <= 1e-6) continue;
    const double x = P.x() / P.z();
    const double y = P.y() / P.z();
    const double u = lambda * x;
    const double v = lambda * y;
    const double col = u + K.cx;
    const double row = v + K.cy;
    if (col < options_.border_px || col > K.width - options_.border_px || row < options_.border_px ||
        row > K.height - options_.border_px)
      continue;
    // Image direction of the in-plane direction d: d/de of the projection of P + e d.
    const Eigen::Vector3d d = X_CR.linear() * points_[i].direction_R;
    const double phi = std::atan2(d.y() - y * d.z(), d.x() - x * d.z());
    servo::Keypoint k;
    k.u = u;
    k.v = v;
    k.phi = servo::wrap_angle(phi);
    k.sigma = lambda * points_[i].size / P.z();
    k.response = 1.0F;
    obs.keypoints.push_back(k);
    obs.ids.push_back(static_cast<int>(i));
    obs.depth.push_back(P.z());
    obs.inverse_depth_gradient.emplace_back(n_C.x() / offset, n_C.y() / offset);
  }
  return obs;
}

}  // namespace siftservo::synth
