// Triangle meshes with materials, as loaded from files (assimp) or built procedurally.
//
// A Model is immutable once built and shared by std::shared_ptr<const Model> between the world
// (collision shapes) and the renderer (GPU buffers, cached per model id).
// Texture coordinates: (s, t) with t = 0 at the TOP row of the texture image (cv::Mat row 0);
// the loader converts file conventions (OBJ/Collada/glTF) to this one.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "siftservo/sim/types.hpp"

namespace siftservo::sim {

/// Error for model files that cannot be used; the message starts with the file path.
class ModelError : public SimError {
 public:
  using SimError::SimError;
};

/// Surface appearance for the Phong shader.
struct Material {
  std::string name;
  Eigen::Vector3f diffuse{0.8F, 0.8F, 0.8F};   ///< RGB in [0, 1]; multiplies the texture
  Eigen::Vector3f specular{0.2F, 0.2F, 0.2F};  ///< RGB in [0, 1]
  float shininess = 32.0F;                     ///< Phong exponent
  bool unlit = false;                          ///< true: colour = texture * diffuse, no lighting, no noise-free change
  cv::Mat texture;                             ///< 8-bit BGR (CV_8UC3), row 0 at t = 0; empty for none
  std::string texture_source;                  ///< file or "embedded:N", for reports
  std::string texture_problem;                 ///< why `texture` is empty although the material names one
};

/// One mesh with one material. Arrays are flat: 3 floats per position/normal, 2 per uv.
struct SubMesh {
  std::string name;
  std::vector<float> positions;        ///< [m] in the model frame, 3 per vertex
  std::vector<float> normals;          ///< unit, 3 per vertex
  std::vector<float> uvs;              ///< 2 per vertex, or empty (no texture coordinates)
  std::vector<std::uint32_t> indices;  ///< 3 per triangle
  int material = 0;                    ///< index into Model::materials
  [[nodiscard]] std::size_t vertex_count() const { return positions.size() / 3; }
};

/// Several meshes and materials in one model frame O.
struct Model {
  std::string source;  ///< file it came from, or a description
  std::vector<SubMesh> meshes;
  std::vector<Material> materials;
  Eigen::AlignedBox3d bounds;         ///< of all vertices, model frame [m]
  std::vector<std::string> warnings;  ///< non-fatal problems met while loading
  std::uint64_t id = 0;               ///< unique per built model (renderer cache key)

  /// Recomputes bounds, assigns a fresh id, and checks the model: throws ModelError when empty,
  /// when a vertex is not finite, when an index is out of range or arrays are inconsistent.
  void finalize();
  /// All vertex positions in the model frame (for collision hulls).
  [[nodiscard]] std::vector<Eigen::Vector3d> all_positions() const;
};

/// Mesh limits, checked right after the import (all meshes of a file together).
inline constexpr std::size_t kMaxModelVertices = 2'000'000;
inline constexpr std::size_t kMaxModelTriangles = 2'000'000;

/// Up axis of the file's coordinates; models are returned Z-up.
enum class UpAxis { kZ, kY };

/// Where the mesh importer (assimp) runs. Guarded: in a child process with a wall-clock timeout
/// and a memory limit, so that a file on which the importer crashes, hangs or allocates without
/// end is an error naming the file (the model is the same, bit for bit). InProcess: in this
/// process, unprotected (for fuzzing and debugging the importer).
enum class ImportMode { kGuarded, kInProcess };

/// Defaults of the guard; the environment variables SIFTSERVO_IMPORT_TIMEOUT_S and
/// SIFTSERVO_IMPORT_MEMORY_MIB replace them for loads that do not set their own.
inline constexpr double kDefaultImportTimeout = 20.0;         ///< [s] wall clock per file
inline constexpr std::size_t kDefaultImportMemoryMiB = 2048;  ///< the importer's own allocations

struct LoadOptions {
  double scale = 1.0;  ///< file units to metres (e.g. 0.001 for millimetre files)
  UpAxis up_axis = UpAxis::kZ;
  bool recentre = false;                              ///< move the model origin to the centre of its bounding box
  Eigen::Vector3f fallback_colour{1.0F, 0.0F, 1.0F};  ///< used when a texture cannot be read
  std::size_t max_vertices = kMaxModelVertices;       ///< a file with more is refused
  std::size_t max_triangles = kMaxModelTriangles;     ///< (faces, after triangulation)
  ImportMode import_mode = ImportMode::kGuarded;
  std::optional<double> import_timeout_s{};        ///< Guarded: default kDefaultImportTimeout
  std::optional<std::size_t> import_memory_mib{};  ///< Guarded: default kDefaultImportMemoryMiB
};

/// Loads OBJ+MTL, glTF/GLB (embedded textures too), PLY, Collada and the other formats assimp
/// reads. Throws ModelError naming the file and the problem. Non-fatal problems (a missing
/// texture, texture without uvs) end in Model::warnings and are printed to stderr. A file of
/// more than options.max_vertices vertices or options.max_triangles faces is refused, and so is
/// a file whose first bytes do not fit the format its extension names ("FILE: not a PLY file
/// (starts with ...)"). The importer runs as options.import_mode says: guarded, a crash is
/// "FILE: the mesh importer crashed (signal 11: SIGSEGV)", a hang "FILE: the mesh importer did
/// not finish within 20 s", an exhausted budget "FILE: the mesh importer ran out of its memory
/// limit (2048 MiB)". Textures are decoded here, after their header checks (read_texture_file);
/// one over the texture limits is "FILE: texture TEX: image of W x H px is over the limit ...".
[[nodiscard]] std::shared_ptr<const Model> load_model(const std::filesystem::path& path,
                                                      const LoadOptions& options = {});

/// Loads each file once: models keyed by the file's canonical path and the load options,
/// textures by their canonical path; the same key gives the same std::shared_ptr (one Model id,
/// so the renderer uploads it once too). Errors are not remembered: they are thrown each time.
class ModelCache {
 public:
  /// load_model() through the cache (its textures through texture()).
  [[nodiscard]] std::shared_ptr<const Model> load(const std::filesystem::path& path, const LoadOptions& options = {});
  /// read_texture_file() through the cache (an unreadable file is remembered as empty).
  [[nodiscard]] cv::Mat texture(const std::filesystem::path& path);
  /// Files actually read so far.
  [[nodiscard]] std::size_t model_loads() const { return model_loads_; }
  [[nodiscard]] std::size_t texture_loads() const { return texture_loads_; }

 private:
  struct Texture {
    cv::Mat image;
    std::string problem;  ///< why `image` is empty
  };
  [[nodiscard]] const Texture& texture_entry(const std::filesystem::path& path);
  std::map<std::string, std::shared_ptr<const Model>> models_;
  std::map<std::string, Texture> textures_;
  std::size_t model_loads_ = 0;
  std::size_t texture_loads_ = 0;
};

/// Box centred at the origin, size [m] along x, y, z, one material.
[[nodiscard]] std::shared_ptr<const Model> make_box_model(const Eigen::Vector3d& size, const Material& material);
/// Cylinder centred at the origin along z: radius and length [m], `segments` sides (3..256),
/// smooth sides and flat caps, one material.
[[nodiscard]] std::shared_ptr<const Model> make_cylinder_model(double radius, double length, const Material& material,
                                                               int segments = 24);
/// Sphere centred at the origin, radius [m], `segments` around (4..256), one material.
[[nodiscard]] std::shared_ptr<const Model> make_sphere_model(double radius, const Material& material,
                                                             int segments = 16);
/// Square in the model's z = 0 plane, side [m], normal +z, texture spanning it (s along +x,
/// t along -y, so the image reads upright when seen from +z with the camera's y pointing -y).
[[nodiscard]] std::shared_ptr<const Model> make_quad_model(double side, const Material& material);

/// Texture limits: pixels per side and in all.
inline constexpr long long kMaxTextureSide = 16384;
inline constexpr long long kMaxTexturePixels = 64LL * 1000 * 1000;

/// Texture files larger than this are refused before they are read.
inline constexpr long long kMaxTextureFileBytes = 256LL << 20;

/// Width and height an image file declares in its header (PNG, JPEG, BMP, TIFF, PBM/PGM/PPM; TGA
/// by extension), read without decoding; nullopt when the format is not recognised or the header
/// is broken. Textures are only PNG, JPEG, BMP and TGA (read_texture_file); the images a user gives
/// the commands may be any of these.
[[nodiscard]] std::optional<std::pair<long long, long long>> image_file_size(const std::filesystem::path& path);

/// Reads an image file to 8-bit BGR. The format comes from the file's signature (PNG, JPEG,
/// BMP; TGA by the extension, with its header checked), and its header's size is checked against
/// the limits before any decoder sees the bytes; PNG, JPEG and BMP are decoded by OpenCV, TGA by
/// stb_image (no other format, and nothing OpenCV refused, goes to a second decoder). Empty when
/// missing or unreadable (`problem`, when given, says why). Throws SimError naming the file when
/// the file or its declared size is over the limits.
[[nodiscard]] cv::Mat read_texture_file(const std::filesystem::path& path, std::string* problem = nullptr);

}  // namespace siftservo::sim
