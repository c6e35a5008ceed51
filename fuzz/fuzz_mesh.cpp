// Mesh import, one target per format (FUZZ_MESH_EXT: ".obj", ".ply", ".gltf", ".dae"): the bytes
// are written to a scratch file of that extension and loaded with load_model. The OBJ target
// takes the first byte as a switch: below 0x80 the bytes are one OBJ file; else the rest splits
// at the first NUL into an OBJ file and the MTL file it may name (`mtllib in.mtl`). The glTF
// target loads bytes starting with "glTF" as .glb, others as .gltf.
//
// The import runs in this process (ImportMode::kInProcess, so that the sanitizers see the parser
// and the conversion), or guarded in a child process when SIFTSERVO_FUZZ_IMPORT=guarded (then the
// sanitizers see the parent's part: the checks of the importer's result, the texture decoding and
// the model's final checks; fuzz/README.md says why scripts/run-fuzz uses it for some formats).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <system_error>

#include "fuzz_common.hpp"
#include "siftservo/sim/mesh.hpp"

#ifndef FUZZ_MESH_EXT
#error "FUZZ_MESH_EXT must name the format's extension"
#endif

namespace {

siftservo::sim::LoadOptions options() {
  siftservo::sim::LoadOptions o;
  const char* mode = std::getenv("SIFTSERVO_FUZZ_IMPORT");
  o.import_mode = mode != nullptr && std::strcmp(mode, "guarded") == 0 ? siftservo::sim::ImportMode::kGuarded
                                                                       : siftservo::sim::ImportMode::kInProcess;
  o.import_timeout_s = 5.0;    // below libFuzzer's -timeout=10
  o.import_memory_mib = 1024;  // below -rss_limit_mb=2048
  o.max_vertices = 200'000;
  o.max_triangles = 200'000;
  return o;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const siftservo::sim::LoadOptions load_options = options();
  const std::string ext = FUZZ_MESH_EXT;
  std::filesystem::path path;
  if (ext == ".obj" && size > 0 && data[0] >= 0x80) {
    const std::uint8_t* end = data + size;
    const std::uint8_t* split = std::find(data + 1, end, std::uint8_t{0});
    path = siftservo::fuzz::write_scratch("in.obj", data + 1, static_cast<std::size_t>(split - (data + 1)));
    const std::uint8_t* mtl = split == end ? end : split + 1;
    (void)siftservo::fuzz::write_scratch("in.mtl", mtl, static_cast<std::size_t>(end - mtl));
  } else if (ext == ".gltf" && size >= 4 && std::memcmp(data, "glTF", 4) == 0) {
    path = siftservo::fuzz::write_scratch("in.glb", data, size);
  } else {
    path = siftservo::fuzz::write_scratch("in" + ext, data, size);
    if (ext == ".obj") {
      std::error_code ec;
      std::filesystem::remove(siftservo::fuzz::scratch_dir() / "in.mtl", ec);  // none of an earlier input
    }
  }
  try {
    (void)siftservo::sim::load_model(path, load_options);
  } catch (const siftservo::sim::ModelError& e) {
    siftservo::fuzz::report(e);
  } catch (const siftservo::sim::SimError& e) {  // a texture over the limits
    siftservo::fuzz::report(e);
  }
  return 0;
}
