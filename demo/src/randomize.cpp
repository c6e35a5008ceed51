// The draw of `episode.randomize` at a reset (episode_impl.hpp). One generator seeded from the
// reset's seed; the entries are drawn in a fixed order (lights, ambient, noise, then per object,
// then per target), each uniformly in its range, so that a seed gives the same world on every
// run of the same build.
#include <cmath>
#include <numbers>
#include <random>

#include "episode_impl.hpp"
#include "siftservo/servo/task_space.hpp"

namespace siftservo::demo {

RandomDraw apply_randomization(Scenario& scenario, const std::vector<TaughtTarget>& taught, std::uint64_t seed) {
  RandomDraw draw;
  draw.placements.assign(taught.size(), Eigen::Isometry3d::Identity());
  draw.start_offsets.assign(taught.size(), Eigen::Isometry3d::Identity());
  if (!scenario.randomize) return draw;
  const Randomization& z = *scenario.randomize;
  constexpr double kDeg = std::numbers::pi / 180.0;
  std::mt19937_64 rng(seed ^ 0x5eed5eedULL);
  // Uniform in [lo, hi] from 53 random bits (the same on every standard library).
  auto uniform = [&](const Range& r) {
    const double u = static_cast<double>(rng() >> 11U) * 0x1.0p-53;
    return r.lo + (r.hi - r.lo) * u;
  };
  auto note = [&](const std::string& key, double value) { draw.values.emplace_back(key, value); };

  sim::SceneDescription& scene = scenario.scene;
  if (z.light_rotation_deg) {
    const double a = uniform(*z.light_rotation_deg);
    note("light_rotation_deg", a);
    const Eigen::Matrix3d R = Eigen::AngleAxisd(a * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    for (sim::SceneLight& l : scene.lights) {
      l.light.direction_W = R * l.light.direction_W;
      for (sim::LightKeyframe& k : l.keyframes) k.direction_W = R * k.direction_W;
    }
  }
  if (z.light_intensity) {
    const double f = uniform(*z.light_intensity);
    note("light_intensity", f);
    for (sim::SceneLight& l : scene.lights) {
      l.light.intensity *= f;
      for (sim::LightKeyframe& k : l.keyframes) k.intensity *= f;
    }
  }
  if (z.ambient) {
    const double a = uniform(*z.ambient);
    note("ambient", a);
    scene.ambient = Eigen::Vector3d::Constant(a);
  }
  if (z.noise_sigma) {
    const double n = uniform(*z.noise_sigma);
    note("noise_sigma", n);
    scene.noise_sigma = n;
  }
  if (z.object_xy_mm || z.object_yaw_deg) {
    for (sim::ObjectDescription& o : scene.world.objects) {
      const double dx = z.object_xy_mm ? 1e-3 * uniform(*z.object_xy_mm) : 0.0;
      const double dy = z.object_xy_mm ? 1e-3 * uniform(*z.object_xy_mm) : 0.0;
      const double yaw = z.object_yaw_deg ? uniform(*z.object_yaw_deg) : 0.0;
      if (z.object_xy_mm) {
        note(o.name + ".x_mm", 1e3 * dx);
        note(o.name + ".y_mm", 1e3 * dy);
      }
      if (z.object_yaw_deg) note(o.name + ".yaw_deg", yaw);
      // Turned about the vertical through the object's position, then moved.
      const Eigen::Vector3d p = o.X_WO.translation();
      const Eigen::Isometry3d T = Eigen::Translation3d(p + Eigen::Vector3d(dx, dy, 0.0)) *
                                  Eigen::AngleAxisd(yaw * kDeg, Eigen::Vector3d::UnitZ()) * Eigen::Translation3d(-p);
      o.X_WO = T * o.X_WO;
      for (std::size_t i = 0; i < taught.size(); ++i)
        if (taught[i].name == o.name) draw.placements[i] = T;
    }
    draw.moved = true;
  }
  if (z.start_xyz_mm || z.start_rpy_deg) {
    for (std::size_t i = 0; i < taught.size(); ++i) {
      double v[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
      static const char* const kNames[6] = {"x_mm", "y_mm", "z_mm", "alpha_deg", "beta_deg", "gamma_deg"};
      for (int k = 0; k < 6; ++k) {
        const std::optional<Range>& r = k < 3 ? z.start_xyz_mm : z.start_rpy_deg;
        if (!r) continue;
        v[k] = uniform(*r);
        note(taught[i].name + ".start_" + kNames[k], v[k]);
      }
      draw.start_offsets[i] =
          servo::pose_from_task(1e-3 * v[0], 1e-3 * v[1], 1e-3 * v[2], v[3] * kDeg, v[4] * kDeg, v[5] * kDeg);
    }
    draw.moved = true;
  }
  return draw;
}

}  // namespace siftservo::demo
