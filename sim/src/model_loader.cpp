// load_model: assimp import, checks, conversion to sim::Model.
#include "siftservo/sim/mesh.hpp"
#include "siftservo/sim/image_header.hpp"

#include <assimp/Importer.hpp>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cctype>
#include <cmath>
#include <cstdio>
#include <functional>
#include <iostream>
#include <sstream>

namespace siftservo::sim {

namespace {

/// Decodes an assimp embedded texture (compressed file bytes, or raw BGRA texels). Throws
/// ModelError naming the file when the size it declares is over the texture limits.
cv::Mat decode_embedded(const aiTexture* texture, const std::string& file, const std::string& ref) {
  auto check = [&](long long w, long long h) {
    const std::string problem = texture_size_problem(w, h);
    if (!problem.empty()) throw ModelError(file + ": embedded texture '" + ref + "': " + problem);
  };
  if (texture->mHeight == 0) {
    std::string hint = std::string(".") + texture->achFormatHint;
    for (char& c : hint) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    if (const auto size = image_header_size(reinterpret_cast<const unsigned char*>(texture->pcData), texture->mWidth, hint))
      check(size->first, size->second);
    const cv::Mat bytes(1, static_cast<int>(texture->mWidth), CV_8UC1,
                        const_cast<aiTexel*>(texture->pcData));
    cv::Mat image = cv::imdecode(bytes, cv::IMREAD_COLOR);
    return image;
  }
  check(texture->mWidth, texture->mHeight);
  cv::Mat bgra(static_cast<int>(texture->mHeight), static_cast<int>(texture->mWidth), CV_8UC4,
               const_cast<aiTexel*>(texture->pcData));  // aiTexel is b, g, r, a
  cv::Mat bgr;
  cv::cvtColor(bgra, bgr, cv::COLOR_BGRA2BGR);
  return bgr;
}

std::string strip_prefix(std::string s) {
  // Some exporters write "file://" or Windows separators.
  if (s.rfind("file://", 0) == 0) s = s.substr(7);
  for (char& c : s)
    if (c == '\\') c = '/';
  return s;
}

using TextureReader = std::function<cv::Mat(const std::filesystem::path&)>;

std::shared_ptr<const Model> import_model(const std::filesystem::path& path, const LoadOptions& options,
                                          const TextureReader& read_texture) {
  const std::string file = path.string();
  auto fail = [&](const std::string& what) -> void { throw ModelError(file + ": " + what); };
  if (!std::isfinite(options.scale) || options.scale <= 0.0)
    fail("load option scale must be finite and > 0 (got " + std::to_string(options.scale) + ")");
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) fail("file not found");
  if (!std::filesystem::is_regular_file(path, ec)) fail("not a regular file");

  // Import: triangulate, per-vertex normals where missing, uv origin at the top-left.
  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const unsigned flags = aiProcess_Triangulate | aiProcess_GenSmoothNormals |
                         aiProcess_JoinIdenticalVertices | aiProcess_FlipUVs |
                         aiProcess_SortByPType | aiProcess_PreTransformVertices |
                         aiProcess_ValidateDataStructure;
  const aiScene* scene = importer.ReadFile(file, flags);
  if (scene == nullptr) {
    const std::string error = importer.GetErrorString();
    if (error.find("no faces") != std::string::npos || error.find("no vertices") != std::string::npos ||
        error.find("No meshes") != std::string::npos || error.find("too small") != std::string::npos)
      fail("empty mesh: no triangles (" + error + ")");
    fail("cannot be read: " + error);
  }
  if ((scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0U || scene->mNumMeshes == 0)
    fail("empty mesh: the file holds no triangle meshes");

  // Limits before anything is copied or a texture read: the whole file's vertices and triangles.
  std::size_t vertices = 0;
  std::size_t triangles = 0;
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) {
    vertices += scene->mMeshes[i]->mNumVertices;
    triangles += scene->mMeshes[i]->mNumFaces;
  }
  if (vertices > options.max_vertices)
    fail(std::to_string(vertices) + " vertices: too many (at most " + std::to_string(options.max_vertices) + ")");
  if (triangles > options.max_triangles)
    fail(std::to_string(triangles) + " faces: too many (at most " + std::to_string(options.max_triangles) + ")");

  auto model = std::make_shared<Model>();
  model->source = file;
  auto warn = [&](const std::string& what) {
    model->warnings.push_back(file + ": " + what);
    std::cerr << "warning: " << file << ": " << what << '\n';
  };

  // Materials and their diffuse textures (file next to the model, or embedded).
  const std::filesystem::path dir = path.parent_path();
  for (unsigned m = 0; m < scene->mNumMaterials; ++m) {
    const aiMaterial* am = scene->mMaterials[m];
    Material material;
    aiString name;
    if (am->Get(AI_MATKEY_NAME, name) == AI_SUCCESS) material.name = name.C_Str();
    aiColor4D colour;
    if (aiGetMaterialColor(am, AI_MATKEY_COLOR_DIFFUSE, &colour) == AI_SUCCESS)
      material.diffuse = Eigen::Vector3f(colour.r, colour.g, colour.b);
    if (aiGetMaterialColor(am, AI_MATKEY_COLOR_SPECULAR, &colour) == AI_SUCCESS)
      material.specular = Eigen::Vector3f(colour.r, colour.g, colour.b).cwiseMin(1.0F);
    float shininess = 0.0F;
    if (am->Get(AI_MATKEY_SHININESS, shininess) == AI_SUCCESS && shininess > 0.0F)
      material.shininess = shininess;
    aiString texture_path;
    bool has_texture = am->GetTexture(aiTextureType_DIFFUSE, 0, &texture_path) == AI_SUCCESS;
    if (!has_texture) has_texture = am->GetTexture(aiTextureType_BASE_COLOR, 0, &texture_path) == AI_SUCCESS;
    if (has_texture) {
      const std::string ref = strip_prefix(texture_path.C_Str());
      if (const aiTexture* embedded = scene->GetEmbeddedTexture(texture_path.C_Str())) {
        material.texture = decode_embedded(embedded, file, ref);
        material.texture_source = "embedded:" + ref;
      } else {
        std::filesystem::path tex_path(ref);
        if (tex_path.is_relative()) tex_path = dir / tex_path;
        material.texture = read_texture(tex_path);
        material.texture_source = tex_path.string();
      }
      if (material.texture.empty()) {
        warn("material '" + material.name + "': texture '" + ref +
             "' is missing or unreadable; using the fallback colour");
        material.diffuse = options.fallback_colour;
      } else {
        // A texture replaces the diffuse colour unless the file gave a tint explicitly.
        if (material.diffuse.minCoeff() <= 0.0F) material.diffuse = Eigen::Vector3f::Ones();
      }
    }
    model->materials.push_back(std::move(material));
  }

  // Meshes: positions to metres and Z up.
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  if (options.up_axis == UpAxis::Y) R << 1, 0, 0, 0, 0, -1, 0, 1, 0;  // file +y -> world +z
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) {
    const aiMesh* am = scene->mMeshes[i];
    if ((am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) == 0U) continue;
    SubMesh mesh;
    mesh.name = am->mName.C_Str();
    mesh.material = static_cast<int>(am->mMaterialIndex);
    const std::string where = "mesh " + std::to_string(i) + " '" + mesh.name + "'";
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      const aiVector3D& p = am->mVertices[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        std::ostringstream os;
        os << where << ": vertex " << v << " is not finite (" << p.x << ", " << p.y << ", " << p.z << ")";
        fail(os.str());
      }
      const Eigen::Vector3d q = options.scale * (R * Eigen::Vector3d(p.x, p.y, p.z));
      Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
      if (am->HasNormals())
        n = R * Eigen::Vector3d(am->mNormals[v].x, am->mNormals[v].y, am->mNormals[v].z);
      if (!n.allFinite() || n.norm() < 1e-12) n = Eigen::Vector3d::UnitZ();
      n.normalize();
      for (int k = 0; k < 3; ++k) {
        mesh.positions.push_back(static_cast<float>(q[k]));
        mesh.normals.push_back(static_cast<float>(n[k]));
      }
    }
    if (am->HasTextureCoords(0)) {
      for (unsigned v = 0; v < am->mNumVertices; ++v) {
        mesh.uvs.push_back(am->mTextureCoords[0][v].x);
        mesh.uvs.push_back(am->mTextureCoords[0][v].y);
      }
    } else if (mesh.material < static_cast<int>(model->materials.size()) &&
               !model->materials[static_cast<std::size_t>(mesh.material)].texture.empty()) {
      warn(where + ": has a texture but no texture coordinates (no UVs); drawn in the material colour");
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;
      for (unsigned k = 0; k < 3; ++k) {
        if (face.mIndices[k] >= am->mNumVertices)
          fail(where + ": face " + std::to_string(f) + " index " + std::to_string(face.mIndices[k]) +
               " out of range (" + std::to_string(am->mNumVertices) + " vertices)");
        mesh.indices.push_back(face.mIndices[k]);
      }
    }
    if (mesh.indices.empty()) continue;
    model->meshes.push_back(std::move(mesh));
  }
  if (model->meshes.empty()) fail("empty mesh: no triangles");

  if (options.recentre) {
    Eigen::AlignedBox3d box;
    for (const SubMesh& mesh : model->meshes)
      for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
        box.extend(Eigen::Vector3d(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]));
    const Eigen::Vector3d c = box.center();
    for (SubMesh& mesh : model->meshes)
      for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
        for (int k = 0; k < 3; ++k)
          mesh.positions[3 * v + static_cast<std::size_t>(k)] -= static_cast<float>(c[k]);
  }
  model->finalize();  // its errors name the file (model->source)
  return model;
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
  return import_model(path, options, [](const std::filesystem::path& p) { return read_texture_file(p); });
}

std::shared_ptr<const Model> ModelCache::load(const std::filesystem::path& path, const LoadOptions& options) {
  char key_options[160];
  std::snprintf(key_options, sizeof key_options, "|%.17g|%d|%d|%.9g,%.9g,%.9g|%zu|%zu", options.scale,
                options.up_axis == UpAxis::Y ? 1 : 0, options.recentre ? 1 : 0,
                static_cast<double>(options.fallback_colour.x()), static_cast<double>(options.fallback_colour.y()),
                static_cast<double>(options.fallback_colour.z()), options.max_vertices, options.max_triangles);
  const std::string key = canonical_key(path) + key_options;
  if (const auto it = models_.find(key); it != models_.end()) return it->second;
  auto model = import_model(path, options, [this](const std::filesystem::path& p) { return texture(p); });
  ++model_loads_;
  models_.emplace(key, model);
  return model;
}

cv::Mat ModelCache::texture(const std::filesystem::path& path) {
  const std::string key = canonical_key(path);
  if (const auto it = textures_.find(key); it != textures_.end()) return it->second;
  cv::Mat image = read_texture_file(path);
  ++texture_loads_;
  textures_.emplace(key, image);
  return image;
}

}  // namespace siftservo::sim
