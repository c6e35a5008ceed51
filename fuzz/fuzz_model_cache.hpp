// Shared by the YAML fuzz targets (scenario, scene), which link the simulator.
#pragma once

#include "siftservo/sim/mesh.hpp"

namespace siftservo::fuzz {

/// One cache for the whole run: the meshes and textures a scene names are read once (the mesh
/// readers have targets of their own), so that the executions go to the YAML and its checks.
inline sim::ModelCache& model_cache() {
  static sim::ModelCache instance;
  return instance;
}

}  // namespace siftservo::fuzz
