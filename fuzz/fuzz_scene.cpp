// Scene YAML: parse_scene, the code path of load_scene_file.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_common.hpp"
#include "fuzz_model_cache.hpp"
#include "siftservo/sim/scene_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)siftservo::sim::parse_scene(text, siftservo::fuzz::scratch_dir() / "scene.yaml", {},
                                      &siftservo::fuzz::model_cache());
  } catch (const siftservo::sim::SimError& e) {
    siftservo::fuzz::report(e);
  }
  return 0;
}
