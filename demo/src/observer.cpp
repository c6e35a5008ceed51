// The observer camera, see observer.hpp.
#include "siftservo/demo/observer.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "siftservo/sim/yaml_reader.hpp"

namespace siftservo::demo {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

/// Share of the image width and height left free on each side around the framed points.
constexpr double kMargin = 0.05;

bool all_inside(const sim::PinholeCamera& camera, const Eigen::Isometry3d& X_WC,
                const std::vector<Eigen::Vector3d>& points) {
  const Eigen::Isometry3d X_CW = X_WC.inverse();
  const double mx = kMargin * camera.width, my = kMargin * camera.height;
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector3d q = X_CW * p;
    if (q.z() <= camera.near * 2.0) return false;
    const auto px = camera.project(q);
    if (!px || px->x() < mx || px->x() > camera.width - 1 - mx || px->y() < my || px->y() > camera.height - 1 - my)
      return false;
  }
  return true;
}

}  // namespace

ObserverSpec read_observer(const sim::YamlReader& r, const YAML::Node& node) {
  const std::string k = "observer";
  r.only_keys(node, k,
              {"fov_deg", "eye", "look_at", "azimuth_deg", "elevation_deg", "distance", "orbit_period", "shadows"});
  ObserverSpec s;
  s.fov = r.number_in(node, k, "fov_deg", s.fov / kDeg, 5.0, 150.0) * kDeg;
  if (node["eye"]) {
    for (const char* other : {"azimuth_deg", "elevation_deg", "distance", "orbit_period"})
      if (node[other])
        r.fail(
            node[other], k + "." + other,
            "not with observer.eye (a fixed eye position; give azimuth_deg, elevation_deg, distance and orbit_period "
            "without eye instead)");
    s.eye = r.vector(node["eye"], k + ".eye", 3);
  }
  if (node["look_at"]) s.look_at = r.vector(node["look_at"], k + ".look_at", 3);
  if (s.eye && s.look_at && (*s.eye - *s.look_at).norm() < 1e-3)
    r.fail(node["eye"], k + ".eye", "must differ from observer.look_at (the camera would look nowhere)");
  s.azimuth = r.number_in(node, k, "azimuth_deg", s.azimuth / kDeg, -360.0, 360.0) * kDeg;
  s.elevation = r.number_in(node, k, "elevation_deg", s.elevation / kDeg, -80.0, 90.0) * kDeg;
  if (node["distance"]) s.distance = r.number_in(node, k, "distance", 1.0, 0.05, 100.0);
  s.orbit_period = r.number_in(node, k, "orbit_period", s.orbit_period, 0.0, 36000.0);
  if (s.orbit_period > 0.0 && s.orbit_period < 5.0)
    r.fail(node["orbit_period"], k + ".orbit_period",
           "must be 0 (fixed) or at least 5 s (a slow orbit), got " + node["orbit_period"].Scalar());
  s.shadows = r.boolean(node, k, "shadows", s.shadows);
  return s;
}

Eigen::Isometry3d look_at_pose(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  // Straight down (or up): image up is world +y.
  if (x.norm() < 1e-6) x = (-Eigen::Vector3d::UnitY()).cross(z);
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = y;
  X.linear().col(2) = z;
  X.translation() = eye;
  return X;
}

void append_item_corners(const std::vector<sim::DrawItem>& items, std::vector<Eigen::Vector3d>& points) {
  for (const sim::DrawItem& item : items) {
    if (!item.model || item.model->bounds.isEmpty()) continue;
    const Eigen::AlignedBox3d& b = item.model->bounds;
    for (int c = 0; c < 8; ++c) points.push_back(item.X_WO * b.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)));
  }
}

Observer::Observer(const ObserverSpec& spec, const std::vector<Eigen::Vector3d>& framed, int width, int height)
    : spec_(spec) {
  const double f = 0.5 * width / std::tan(0.5 * spec.fov);
  camera_ = sim::PinholeCamera::centred(width, height, f);
  camera_.near = 0.02;
  camera_.far = 50.0;
  if (spec.look_at) {
    look_at_ = *spec.look_at;
  } else if (!framed.empty()) {
    Eigen::AlignedBox3d box;
    for (const auto& p : framed) box.extend(p);
    look_at_ = box.center();
  }
  if (spec.eye) {
    if ((*spec.eye - look_at_).norm() < 1e-3)
      throw sim::SimError("observer.eye: must differ from the point it looks at");
    distance_ = (*spec.eye - look_at_).norm();
    return;
  }
  if (spec.distance) {
    distance_ = *spec.distance;
    return;
  }
  // The nearest distance that frames every point, at every azimuth the camera will take.
  const int azimuths = spec.orbit_period > 0.0 ? 24 : 1;
  distance_ = 0.05;
  for (int a = 0; a < azimuths; ++a) {
    const double azimuth = spec.azimuth + 2.0 * std::numbers::pi * a / azimuths;
    auto fits = [&](double d) { return all_inside(camera_, look_at_pose(eye_at(azimuth, d), look_at_), framed); };
    double lo = distance_, hi = 100.0;
    if (fits(lo)) continue;
    if (!fits(hi)) {
      distance_ = hi;
      continue;
    }
    for (int i = 0; i < 40; ++i) {
      const double mid = 0.5 * (lo + hi);
      (fits(mid) ? hi : lo) = mid;
    }
    distance_ = std::max(distance_, hi);
  }
}

Eigen::Vector3d Observer::eye_at(double azimuth, double distance) const {
  const double c = std::cos(spec_.elevation);
  return look_at_ + distance * Eigen::Vector3d(c * std::cos(azimuth), c * std::sin(azimuth), std::sin(spec_.elevation));
}

Eigen::Isometry3d Observer::pose(double t) const {
  if (spec_.eye) return look_at_pose(*spec_.eye, look_at_);
  const double azimuth =
      spec_.orbit_period > 0.0 ? spec_.azimuth + 2.0 * std::numbers::pi * (t / spec_.orbit_period) : spec_.azimuth;
  return look_at_pose(eye_at(azimuth, distance_), look_at_);
}

}  // namespace siftservo::demo
