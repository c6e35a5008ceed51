// load_model: the format check, the assimp import (in a guarded child process by default), the
// textures decoded here behind their header checks, and the model's final checks.
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <iostream>
#include <new>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "siftservo/sim/image_header.hpp"
#include "siftservo/sim/mesh.hpp"
#include "siftservo/sim/model_import.hpp"
#include "siftservo/sim/process_guard.hpp"

namespace siftservo::sim {

namespace {

/// Decodes an embedded texture (compressed file bytes, or raw BGRA texels) behind the texture
/// limits. Throws ModelError naming the file when the size it declares is over them.
DecodedImage decode_embedded(const TextureSource& texture, const std::string& file) {
  const auto* data = reinterpret_cast<const unsigned char*>(texture.data.data());
  try {
    if (texture.kind == TextureSource::Kind::kCompressed) return decode_image(data, texture.data.size(), texture.hint);
    const std::string problem = texture_size_problem(texture.width, texture.height);
    if (!problem.empty()) throw TextureLimitError(problem);
  } catch (const TextureLimitError& e) {
    throw ModelError(file + ": embedded texture '" + texture.ref + "': " + e.what());
  }
  const cv::Mat bgra(static_cast<int>(texture.height), static_cast<int>(texture.width), CV_8UC4,
                     const_cast<unsigned char*>(data));  // aiTexel is b, g, r, a
  DecodedImage out;
  cv::cvtColor(bgra, out.image, cv::COLOR_BGRA2BGR);
  return out;
}

/// Reads a texture file: the image, or empty with the reason; throws TextureLimitError.
using TextureReader = std::function<DecodedImage(const std::filesystem::path&)>;

/// The second part of load_model, in this process: textures decoded, warnings, the final checks.
std::shared_ptr<const Model> build_model(ImportedModel imported, const LoadOptions& options,
                                         const TextureReader& read_texture) {
  auto model = std::make_shared<Model>(std::move(imported.model));
  const std::string file = model->source;
  auto warn = [&](const std::string& what) {
    model->warnings.push_back(file + ": " + what);
    std::cerr << "warning: " << file << ": " << what << '\n';
  };
  // Materials and their diffuse textures (a file next to the model, or embedded).
  for (std::size_t m = 0; m < model->materials.size() && m < imported.textures.size(); ++m) {
    Material& material = model->materials[m];
    const TextureSource& source = imported.textures[m];
    if (source.kind == TextureSource::Kind::kNone) continue;
    DecodedImage decoded;
    if (source.kind == TextureSource::Kind::kFile) {
      try {
        decoded = read_texture(source.path);
      } catch (const TextureLimitError& e) {
        throw ModelError(file + ": texture " + source.path + ": " + e.what());
      }
      material.texture_source = source.path;
    } else {
      decoded = decode_embedded(source, file);
      material.texture_source = "embedded:" + source.ref;
    }
    material.texture = decoded.image;
    if (material.texture.empty()) {
      material.texture_problem = decoded.problem;
      warn("material '" + material.name + "': texture '" + source.ref + "' is missing or unreadable (" +
           decoded.problem + "); using the fallback colour");
      material.diffuse = options.fallback_colour;
    } else if (material.diffuse.minCoeff() <= 0.0F) {
      // A texture replaces the diffuse colour unless the file gave a tint explicitly.
      material.diffuse = Eigen::Vector3f::Ones();
    }
  }
  for (const auto& [where, material] : imported.meshes_without_uvs)
    if (material >= 0 && material < static_cast<int>(model->materials.size()) &&
        !model->materials[static_cast<std::size_t>(material)].texture.empty())
      warn(where + ": has a texture but no texture coordinates (no UVs); drawn in the material colour");
  model->finalize();  // its errors name the file (model->source)
  return model;
}

/// A limit of the guard: the load's own, else the environment variable, else the default.
double import_timeout(const LoadOptions& options, const std::string& file) {
  if (options.import_timeout_s) return *options.import_timeout_s;
  if (const char* env = std::getenv("SIFTSERVO_IMPORT_TIMEOUT_S"); env != nullptr && *env != '\0') {
    char* end = nullptr;
    const double v = std::strtod(env, &end);
    if (*end != '\0' || !std::isfinite(v) || v <= 0.0 || v > 3600.0)
      throw ModelError(file + ": SIFTSERVO_IMPORT_TIMEOUT_S must be a number of seconds in (0, 3600], not '" + env +
                       "'");
    return v;
  }
  return kDefaultImportTimeout;
}

std::size_t import_memory(const LoadOptions& options, const std::string& file) {
  if (options.import_memory_mib) return *options.import_memory_mib;
  if (const char* env = std::getenv("SIFTSERVO_IMPORT_MEMORY_MIB"); env != nullptr && *env != '\0') {
    char* end = nullptr;
    const unsigned long long v = std::strtoull(env, &end, 10);
    if (*end != '\0' || v < 16 || v > (1ULL << 22))
      throw ModelError(file + ": SIFTSERVO_IMPORT_MEMORY_MIB must be a whole number of MiB in [16, 4194304], not '" +
                       env + "'");
    return static_cast<std::size_t>(v);
  }
  return kDefaultImportMemoryMiB;
}

std::string seconds_text(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", s);
  return text;
}

/// import_with_assimp in a child process under the guard's limits.
ImportedModel import_guarded(const std::filesystem::path& path, const LoadOptions& options) {
  const std::string file = path.string();
  GuardLimits limits;
  limits.timeout_s = import_timeout(options, file);
  limits.memory_mib = import_memory(options, file);
  if (!(limits.timeout_s > 0.0) || limits.memory_mib == 0)
    throw ModelError(file + ": the import's timeout and memory limit must be > 0");
  // What a model within the load's limits can take (positions, normals, uvs, indices), the
  // embedded textures and the names.
  limits.max_result_bytes = (std::size_t{576} << 20) + 32 * options.max_vertices + 12 * options.max_triangles;
  const GuardResult result = run_guarded(
      [&]() -> std::string {
        try {
          return serialise_import(import_with_assimp(path, options));
        } catch (const ModelError& e) {
          return serialise_import_error(e.what());
        }
      },
      limits);
  switch (result.outcome) {
    case GuardOutcome::kFinished:
      return deserialise_import(result.bytes, file, options);
    case GuardOutcome::kSignalled:
      throw ModelError(file + ": the mesh importer crashed (signal " + std::to_string(result.signal) + ": " +
                       result.detail + ")");
    case GuardOutcome::kTimedOut:
      throw ModelError(file + ": the mesh importer did not finish within " + seconds_text(limits.timeout_s) + " s");
    case GuardOutcome::kOutOfMemory:
      throw ModelError(file + ": the mesh importer ran out of its memory limit (" + std::to_string(limits.memory_mib) +
                       " MiB)");
    case GuardOutcome::kFailed:
      break;
  }
  throw ModelError(file + ": the mesh importer failed: " + result.detail);
}

std::shared_ptr<const Model> import_model(const std::filesystem::path& path, const LoadOptions& options,
                                          const TextureReader& read_texture) {
  const std::string file = path.string();
  auto fail = [&](const std::string& what) -> void { throw ModelError(file + ": " + what); };
  if (!std::isfinite(options.scale) || options.scale <= 0.0)
    fail("load option scale must be finite and > 0 (got " + std::to_string(options.scale) + ")");
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) fail("file not found");
  if (!std::filesystem::is_regular_file(path, ec)) fail("not a regular file");
  if (const std::string problem = mesh_format_problem(path); !problem.empty()) fail(problem);
  ImportedModel imported =
      options.import_mode == ImportMode::kInProcess ? import_with_assimp(path, options) : import_guarded(path, options);
  return build_model(std::move(imported), options, read_texture);
}

/// The canonical form of a path for the cache keys (the absolute path where it cannot be resolved).
std::string canonical_key(const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::path p = std::filesystem::weakly_canonical(path, ec);
  if (ec) p = std::filesystem::absolute(path, ec);
  return (ec ? path : p).string();
}

}  // namespace

std::shared_ptr<const Model> load_model(const std::filesystem::path& path, const LoadOptions& options) {
  return import_model(path, options, [](const std::filesystem::path& p) { return read_image_file(p); });
}

std::shared_ptr<const Model> ModelCache::load(const std::filesystem::path& path, const LoadOptions& options) {
  char key_options[160];
  std::snprintf(key_options, sizeof key_options, "|%.17g|%d|%d|%.9g,%.9g,%.9g|%zu|%zu", options.scale,
                options.up_axis == UpAxis::kY ? 1 : 0, options.recentre ? 1 : 0,
                static_cast<double>(options.fallback_colour.x()), static_cast<double>(options.fallback_colour.y()),
                static_cast<double>(options.fallback_colour.z()), options.max_vertices, options.max_triangles);
  const std::string key = canonical_key(path) + key_options;
  if (const auto it = models_.find(key); it != models_.end()) return it->second;
  auto model = import_model(path, options, [this](const std::filesystem::path& p) {
    const Texture& t = texture_entry(p);
    return DecodedImage{t.image, t.problem};
  });
  ++model_loads_;
  models_.emplace(key, model);
  return model;
}

const ModelCache::Texture& ModelCache::texture_entry(const std::filesystem::path& path) {
  const std::string key = canonical_key(path);
  if (const auto it = textures_.find(key); it != textures_.end()) return it->second;
  DecodedImage decoded = read_image_file(path);  // a texture over the limits is not remembered
  ++texture_loads_;
  return textures_.emplace(key, Texture{decoded.image, decoded.problem}).first->second;
}

cv::Mat ModelCache::texture(const std::filesystem::path& path) {
  try {
    return texture_entry(path).image;
  } catch (const TextureLimitError& e) {
    throw SimError(path.string() + ": " + e.what());
  }
}

}  // namespace siftservo::sim
