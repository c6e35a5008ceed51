// Scene YAML: parse_scene, the code path of load_scene_file.
#include "fuzz_common.hpp"

#include "siftservo/sim/scene_file.hpp"

#include <cstddef>
#include <cstdint>
#include <string>

namespace {

/// One cache for the whole run: the meshes and textures a scene names are read once (the mesh
/// readers have targets of their own), so that the executions go to the YAML and its checks.
siftservo::sim::ModelCache& cache() {
  static siftservo::sim::ModelCache instance;
  return instance;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)siftservo::sim::parse_scene(text, siftservo::fuzz::scratch_dir() / "scene.yaml", {}, &cache());
  } catch (const siftservo::sim::SimError& e) {
    siftservo::fuzz::report(e);
  }
  return 0;
}
