// Shared helpers of the sim tests: the generated asset catalogue and standard views.
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "siftservo/sim/mesh.hpp"
#include "siftservo/sim/renderer.hpp"

namespace siftservo::sim::test {

inline std::filesystem::path asset_dir() { return std::filesystem::path(SIFTSERVO_BINARY_DIR) / "assets"; }
inline std::filesystem::path output_dir() {
  const auto dir = std::filesystem::path(SIFTSERVO_BINARY_DIR) / "test_output" / "sim";
  std::filesystem::create_directories(dir);
  return dir;
}

struct CatalogEntry {
  std::string name, kind;
  Eigen::Vector3d size;
  double mass = 0;
  std::string view, role;
};

inline std::vector<CatalogEntry> read_catalog() {
  std::ifstream in(asset_dir() / "catalog.txt");
  std::vector<CatalogEntry> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream is(line);
    CatalogEntry e;
    is >> e.name >> e.kind >> e.size.x() >> e.size.y() >> e.size.z() >> e.mass >> e.view >> e.role;
    out.push_back(e);
  }
  return out;
}

/// Camera 'distance' [m] in front of the face named by `view` (-y: front, +z: top) of an object at
/// the origin, looking at the face centre, image upright.
inline Eigen::Isometry3d camera_facing(const CatalogEntry& e, double distance) {
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d R;
  if (e.view == "+z") {
    R.col(0) = Eigen::Vector3d::UnitX();
    R.col(1) = -Eigen::Vector3d::UnitY();
    R.col(2) = -Eigen::Vector3d::UnitZ();
    X_WC.translation() = Eigen::Vector3d(0, 0, e.size.z() / 2 + distance);
  } else {
    R.col(0) = Eigen::Vector3d::UnitX();
    R.col(1) = -Eigen::Vector3d::UnitZ();
    R.col(2) = Eigen::Vector3d::UnitY();
    X_WC.translation() = Eigen::Vector3d(0, -e.size.y() / 2 - distance, 0);
  }
  X_WC.linear() = R;
  return X_WC;
}

}  // namespace siftservo::sim::test
