// Clutter: objects dropped one after another from above into a region of the table (or a tray),
// each with a random yaw and tilt drawn from a seed, and left to settle with the physics before
// the next one falls, so that they touch, overlap and lean on each other. The settled poses are
// the scene's objects; they are returned with each object's draw so that a run can be replayed.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "siftservo/sim/world.hpp"

namespace siftservo::sim {

/// One kind of object to drop: its description (name, model, shape, mass, friction; the pose is
/// ignored), the rotation it rests in before the random yaw and tilt, and how many copies.
struct ClutterItem {
  ObjectDescription object;
  Eigen::Matrix3d R_rest = Eigen::Matrix3d::Identity();
  int count = 1;  ///< copies: named NAME_1 .. NAME_count (NAME alone when 1)
};

struct ClutterDescription {
  Eigen::Vector2d centre_xy{0.0, 0.0};
  Eigen::Vector2d size{0.28, 0.2};  ///< [m] the region the drops are centred in (x, y)
  std::vector<ClutterItem> items;
  double drop_height = 0.02;  ///< [m] of the object's lowest point above the highest point so far
  double max_tilt = 0.0;      ///< [rad] random tilt about a horizontal axis, uniform in [0, max_tilt]
  double settle_time = 0.8;   ///< [s] simulated after each drop
  std::uint64_t seed = 0;
  std::optional<TrayDescription> tray;  ///< walls around the region (built with the world)
};

/// What one drop gave: the object's name, its item, the settled pose and the draws it took.
struct ClutterObject {
  std::string name;
  std::string item;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  int tries = 1;  ///< draws until it settled inside the region
};

/// Drops the clutter's objects into `base` (its table, objects, trays and the clutter's own tray)
/// one at a time in an order drawn from the seed, each from above the highest point so far, and
/// returns every object (base's and the clutter's) at its settled pose. A draw that settles off
/// the region (beyond the tray's walls or the region's edge by 2 cm) or off the table is drawn
/// again, at most 8 times (then SimError naming the item). Same description, same seed, same
/// build: the same poses, bit for bit.
[[nodiscard]] std::vector<ObjectDescription> drop_clutter(const WorldDescription& base, const ClutterDescription& c,
                                                          std::vector<ClutterObject>* log = nullptr);

}  // namespace siftservo::sim
