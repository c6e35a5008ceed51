#include "visp_baseline.hpp"

#include "visp_law.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

namespace siftservo::eval {

bool visp_available() { return true; }
std::string visp_version() { return SIFTSERVO_VISP_VERSION; }

TwistFunction make_visp_controller(const servo::ReferenceModel& model, double gain, const servo::Vector6d& saturation) {
  auto reference = std::make_shared<std::vector<servo::Keypoint>>(model.features.keypoints);
  const double lambda = model.intrinsics.lambda();
  const double z_ref = model.z_ref;
  return [reference, lambda, z_ref, gain, saturation](const servo::MatchResult& matched,
                                                      const servo::KeypointSet& current) {
    const std::vector<servo::Match>& matches = matched.matches;
    servo::ControlOutput out;
    out.diagnostics.matched = static_cast<int>(matches.size());
    if (matches.size() < 3) {
      out.diagnostics.status = "hold: fewer than 3 points";
      return out;
    }
    std::vector<VispPoint> points;
    double sum_sq = 0.0;
    for (const servo::Match& m : matches) {
      const servo::Keypoint& c = current.keypoints[static_cast<std::size_t>(m.current)];
      const servo::Keypoint& r = (*reference)[static_cast<std::size_t>(m.reference)];
      points.push_back({c.u / lambda, c.v / lambda, z_ref * r.sigma / c.sigma, r.u / lambda, r.v / lambda, z_ref});
      sum_sq += (c.u - r.u) * (c.u - r.u) + (c.v - r.v) * (c.v - r.v);
    }
    double v[6];
    visp_control_law(points, gain, v);
    for (int k = 0; k < 6; ++k) {
      double value = v[k];
      if (saturation(k) > 0.0) value = std::clamp(value, -saturation(k), saturation(k));
      out.twist.value(k) = value;
    }
    out.diagnostics.used = static_cast<int>(matches.size());
    out.diagnostics.point_error_rms = std::sqrt(sum_sq / static_cast<double>(matches.size()));
    out.diagnostics.status = "ok";
    return out;
  };
}

TwistFunction make_visp_pbvs_controller(const servo::ReferenceModel& model, double gain, const servo::Vector6d& saturation) {
  auto reference = std::make_shared<std::vector<servo::Keypoint>>(model.features.keypoints);
  const double lambda = model.intrinsics.lambda();
  const double z_ref = model.z_ref;
  const servo::FacePlane plane = model.face_plane();
  return [reference, lambda, z_ref, plane, gain, saturation](const servo::MatchResult& matched,
                                                             const servo::KeypointSet& current) {
    servo::ControlOutput out;
    const std::vector<servo::Match>& matches = matched.matches;
    out.diagnostics.matched = static_cast<int>(matches.size());
    if (!matched.report.geometry_applied || matches.size() < 8) {
      out.diagnostics.status = "hold: fewer than 8 verified matches";
      return out;
    }
    std::vector<VispPoint> points;
    for (const servo::Match& m : matches) {
      const servo::Keypoint& c = current.keypoints[static_cast<std::size_t>(m.current)];
      const servo::Keypoint& r = (*reference)[static_cast<std::size_t>(m.reference)];
      points.push_back({c.u / lambda, c.v / lambda, z_ref, r.u / lambda, r.v / lambda, z_ref});
    }
    const double normal[3] = {plane.normal.x(), plane.normal.y(), plane.normal.z()};
    double v[6];
    if (!visp_pbvs_control_law(points, normal, plane.distance, gain, v)) {
      out.diagnostics.status = "hold: homography decomposition failed";
      return out;
    }
    for (int k = 0; k < 6; ++k) {
      double value = v[k];
      if (saturation(k) > 0.0) value = std::clamp(value, -saturation(k), saturation(k));
      out.twist.value(k) = value;
    }
    out.diagnostics.used = static_cast<int>(matches.size());
    out.diagnostics.status = "ok";
    return out;
  };
}

}  // namespace siftservo::eval
