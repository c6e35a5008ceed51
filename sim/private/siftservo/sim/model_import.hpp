// The two halves of load_model and the format between them. Private to sim.
//
// The mesh importer (assimp) reads the file and converts it to a Model without textures (the
// textures' references, or the bytes of embedded ones, ride along): import_with_assimp(). It
// runs in a child process (process_guard.hpp) unless LoadOptions::import_mode says otherwise;
// the child sends its ImportedModel through a pipe (serialise / deserialise, a length-prefixed
// binary format whose every count is checked against the limits and the bytes received). The
// loading process then decodes the textures itself, behind their header checks, and finishes
// the model (build_model in model_loader.cpp).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "siftservo/sim/mesh.hpp"

namespace siftservo::sim {

/// Where a material's diffuse texture comes from.
struct TextureSource {
  enum class Kind : std::uint8_t { kNone = 0, kFile = 1, kCompressed = 2, kRaw = 3 };
  Kind kind = Kind::kNone;
  std::string ref;           ///< as the model file names it (file:// and backslashes undone)
  std::string path;          ///< File: resolved against the model's folder
  std::string hint;          ///< Compressed: assimp's format hint, lower case with a dot (".png"), may be "."
  std::string data;          ///< Compressed: the encoded bytes; Raw: width x height BGRA texels
  std::uint32_t width = 0;   ///< Raw
  std::uint32_t height = 0;  ///< Raw
};

/// What the importer hands over: the model's meshes and materials (no texture decoded yet, no
/// bounds, no id), one TextureSource per material, and the meshes that have no texture
/// coordinates (the warning about them depends on whether their texture can be decoded).
struct ImportedModel {
  Model model;
  std::vector<TextureSource> textures;
  std::vector<std::pair<std::string, int>> meshes_without_uvs;  ///< ("mesh I 'NAME'", material index)
};

/// The first part of load_model: assimp and the conversion. Throws ModelError naming the file.
/// Safe to run in a forked child (no OpenCV, no output).
[[nodiscard]] ImportedModel import_with_assimp(const std::filesystem::path& path, const LoadOptions& options);

/// The format through the pipe: a tag ("siftservo-import 1"), then either an error message or the
/// model. Little-endian fixed-size integers, IEEE floats as bytes, strings and arrays prefixed by
/// their element count.
[[nodiscard]] std::string serialise_import(const ImportedModel& imported);
[[nodiscard]] std::string serialise_import_error(const std::string& message);
/// The inverse: throws ModelError "FILE: ..." for the error message the importer sent, and
/// "FILE: the mesh importer sent a malformed result (...)" for bytes that do not parse: a count
/// over the limits of `options` or over the bytes left, a bad tag, trailing bytes.
[[nodiscard]] ImportedModel deserialise_import(const std::string& bytes, const std::string& file,
                                               const LoadOptions& options);

/// Empty when the first bytes of `path` fit the format its extension names (PLY "ply", GLB
/// "glTF", glTF JSON "{", Collada "<?xml" or "<COLLADA", STL "solid" or the binary size, OBJ text
/// without NUL bytes, ...), else "not a PLY file (starts with "...")". Extensions without a known
/// signature pass.
[[nodiscard]] std::string mesh_format_problem(const std::filesystem::path& path);

}  // namespace siftservo::sim
