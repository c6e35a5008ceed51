// The observer camera of the demo video: an outside view of the table, the gripper (and the arm
// that carries it) and the objects, fixed or slowly orbiting (scenario key `observer:`,
// scenarios/README.md). Only the video draws from it; the servo never sees it.
//
// Without `eye`, the camera looks at `look_at` (default: the centre of what it frames) from
// `azimuth_deg` (world xy, 0 = +x, -90 = from -y) and `elevation_deg` above the horizontal, at
// `distance` (default: the nearest distance at which every framed point projects inside the
// image with a margin; with an orbit, at every azimuth of the orbit). With `eye`, from there.
// `orbit_period` turns the azimuth by a full turn in that many simulated seconds.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "siftservo/sim/renderer.hpp"
#include "siftservo/sim/types.hpp"

namespace YAML {
class Node;
}  // namespace YAML
namespace siftservo::sim {
class YamlReader;
}  // namespace siftservo::sim

namespace siftservo::demo {

/// What the scenario says about the observer (empty fields: the defaults).
struct ObserverSpec {
  double fov = 50.0 * 3.14159265358979323846 / 180.0;  ///< [rad] horizontal field of view
  std::optional<Eigen::Vector3d> eye;      ///< [m] fixed position (excludes azimuth/elevation/distance/orbit)
  std::optional<Eigen::Vector3d> look_at;  ///< [m] default: the centre of the framed points
  double azimuth = -90.0 * 3.14159265358979323846 / 180.0;   ///< [rad] at t = 0
  double elevation = 45.0 * 3.14159265358979323846 / 180.0;  ///< [rad]
  std::optional<double> distance;                            ///< [m] default: frame everything
  double orbit_period = 0.0;                                 ///< [s] one turn of the azimuth; 0: fixed
  bool shadows = true;                                       ///< the first light casts shadows in the observer view
};

/// Reads `observer:` (a mapping); fails through the reader with file:line:col and the key.
[[nodiscard]] ObserverSpec read_observer(const sim::YamlReader& reader, const YAML::Node& node);

/// The observer camera resolved for one scenario: its intrinsics and its pose over time.
class Observer {
 public:
  /// `framed`: world points the default view must show (table corners, object bounds, gripper).
  /// Throws sim::SimError when the spec cannot make a view (eye at look_at).
  Observer(const ObserverSpec& spec, const std::vector<Eigen::Vector3d>& framed, int width = 640, int height = 480);
  [[nodiscard]] const sim::PinholeCamera& camera() const { return camera_; }
  /// X_WC (OpenCV camera frame, image up = world +z as far as it can be) at simulated time t.
  [[nodiscard]] Eigen::Isometry3d pose(double t) const;
  [[nodiscard]] const ObserverSpec& spec() const { return spec_; }
  [[nodiscard]] const Eigen::Vector3d& look_at() const { return look_at_; }
  [[nodiscard]] double distance() const { return distance_; }

 private:
  [[nodiscard]] Eigen::Vector3d eye_at(double azimuth, double distance) const;
  ObserverSpec spec_;
  sim::PinholeCamera camera_;
  Eigen::Vector3d look_at_ = Eigen::Vector3d::Zero();
  double distance_ = 1.0;
};

/// A camera at `eye` looking at `target`, image x to the right, image y down (world -z as far as
/// the view direction allows; straight down or up, image up is world +y).
[[nodiscard]] Eigen::Isometry3d look_at_pose(const Eigen::Vector3d& eye, const Eigen::Vector3d& target);

/// The 8 corners of every item's model bounding box, in the world.
void append_item_corners(const std::vector<sim::DrawItem>& items, std::vector<Eigen::Vector3d>& points);

}  // namespace siftservo::demo
