// Shared helpers of the grasp tests: a table world with one object and a downward gripper.
#pragma once

#include <optional>

#include "siftservo/grasp/gripper.hpp"
#include "siftservo/sim/mesh.hpp"
#include "siftservo/sim/world.hpp"

namespace siftservo::grasp::test {

inline constexpr double kTableTop = 0.75;

/// Object on the table, centred at (x, y): a box (or a z cylinder of diameter size.x).
inline sim::ObjectDescription table_object(const std::string& name, const Eigen::Vector3d& size, double mass,
                                           double x = 0.0, double y = 0.0, bool cylinder = false) {
  sim::ObjectDescription o;
  o.name = name;
  o.model = sim::make_box_model(size, sim::Material{});
  o.shape.kind = cylinder ? sim::CollisionShape::Kind::kCylinder : sim::CollisionShape::Kind::kBox;
  o.shape.size = size;
  o.mass = mass;
  o.X_WO.translation() = Eigen::Vector3d(x, y, kTableTop + size.z() / 2);
  return o;
}

inline sim::WorldDescription table_world(std::vector<sim::ObjectDescription> objects) {
  sim::WorldDescription d;
  d.table.top_height = kTableTop;
  d.objects = std::move(objects);
  return d;
}

/// Palm pointing down (approach = -world z), jaws along world x, palm origin at (x, y, z).
inline Eigen::Isometry3d palm_down(double x, double y, double z) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d::UnitX();
  R.col(1) = -Eigen::Vector3d::UnitY();
  R.col(2) = -Eigen::Vector3d::UnitZ();
  X.linear() = R;
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

/// Palm height at which the finger tips are `clearance` above the table.
inline double palm_height_for_tips(const GripperDescription& d, double clearance) {
  return kTableTop + clearance + d.finger_length + d.palm_size.z() / 2;
}

}  // namespace siftservo::grasp::test
