// The assimp half of load_model, the format that carries its result out of the child process,
// and the signature checks of mesh files (model_import.hpp).
#include "siftservo/sim/model_import.hpp"

#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <new>
#include <sstream>
#include <type_traits>

#include "siftservo/sim/image_header.hpp"

namespace siftservo::sim {

namespace {

std::string strip_prefix(std::string s) {
  // Some exporters write "file://" or Windows separators.
  if (s.rfind("file://", 0) == 0) s = s.substr(7);
  for (char& c : s)
    if (c == '\\') c = '/';
  return s;
}

/// The texture a material names, as a TextureSource (embedded bytes copied, a raw one checked
/// against the texture limits first).
TextureSource texture_source(const aiScene* scene, const aiMaterial* am, const std::filesystem::path& dir,
                             const std::string& file) {
  TextureSource source;
  aiString texture_path;
  bool has_texture = am->GetTexture(aiTextureType_DIFFUSE, 0, &texture_path) == AI_SUCCESS;
  if (!has_texture) has_texture = am->GetTexture(aiTextureType_BASE_COLOR, 0, &texture_path) == AI_SUCCESS;
  if (!has_texture) return source;
  source.ref = strip_prefix(texture_path.C_Str());
  if (const aiTexture* embedded = scene->GetEmbeddedTexture(texture_path.C_Str())) {
    if (embedded->mHeight == 0) {
      source.kind = TextureSource::Kind::kCompressed;
      source.hint = std::string(".") + embedded->achFormatHint;
      for (char& c : source.hint) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      source.data.assign(reinterpret_cast<const char*>(embedded->pcData), embedded->mWidth);
    } else {
      const std::string problem = texture_size_problem(embedded->mWidth, embedded->mHeight);
      if (!problem.empty()) throw ModelError(file + ": embedded texture '" + source.ref + "': " + problem);
      source.kind = TextureSource::Kind::kRaw;
      source.width = embedded->mWidth;
      source.height = embedded->mHeight;
      source.data.assign(reinterpret_cast<const char*>(embedded->pcData),
                         std::size_t{4} * embedded->mWidth * embedded->mHeight);
    }
  } else {
    std::filesystem::path tex_path(source.ref);
    if (tex_path.is_relative()) tex_path = dir / tex_path;
    source.kind = TextureSource::Kind::kFile;
    source.path = tex_path.string();
  }
  return source;
}

// --- the format through the pipe ------------------------------------------------------------------

constexpr char kTag[] = "siftservo-import 1";
constexpr std::uint8_t kResultModel = 0;
constexpr std::uint8_t kResultError = 1;
/// Strings (names, paths, messages) are at most this long.
constexpr std::size_t kMaxString = 1 << 16;
/// All embedded textures of a file together.
constexpr std::size_t kMaxEmbeddedTextureBytes = std::size_t{512} << 20;

class Writer {
 public:
  explicit Writer(std::string file) : file_(std::move(file)) {}
  template <typename T>
  void value(T v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  void text(const std::string& s, std::size_t limit = kMaxString) {
    if (s.size() > limit)
      throw ModelError(file_ + ": a name or path of " + std::to_string(s.size()) + " bytes: too long (at most " +
                       std::to_string(limit) + ")");
    value<std::uint64_t>(s.size());
    out_.append(s);
  }
  template <typename T>
  void array(const std::vector<T>& v) {
    value<std::uint64_t>(v.size());
    out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  [[nodiscard]] std::string take() { return std::move(out_); }

 private:
  std::string file_;
  std::string out_;
};

class Reader {
 public:
  Reader(const std::string& bytes, std::string file) : bytes_(bytes), file_(std::move(file)) {}
  [[noreturn]] void malformed(const std::string& what) const {
    throw ModelError(file_ + ": the mesh importer sent a malformed result (" + what + " at byte " +
                     std::to_string(pos_) + " of " + std::to_string(bytes_.size()) + ")");
  }
  template <typename T>
  T value(const char* what) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (bytes_.size() - pos_ < sizeof(T)) malformed(std::string(what) + " cut short");
    T v;
    std::memcpy(&v, bytes_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return v;
  }
  /// A count of elements of `size` bytes each: at most `limit` and within the bytes left.
  std::size_t count(std::size_t size, std::size_t limit, const char* what) {
    const auto n = value<std::uint64_t>(what);
    if (n > limit)
      malformed(std::string(what) + ": " + std::to_string(n) + " is over the limit of " + std::to_string(limit));
    if (size > 0 && n > (bytes_.size() - pos_) / size)
      malformed(std::string(what) + ": " + std::to_string(n) + " do not fit in the bytes left");
    return static_cast<std::size_t>(n);
  }
  std::string text(const char* what, std::size_t limit = kMaxString) {
    const std::size_t n = count(1, limit, what);
    std::string s(bytes_.data() + pos_, n);
    pos_ += n;
    return s;
  }
  template <typename T>
  std::vector<T> array(std::size_t limit, const char* what) {
    const std::size_t n = count(sizeof(T), limit, what);
    std::vector<T> v(n);
    if (n > 0) std::memcpy(v.data(), bytes_.data() + pos_, n * sizeof(T));  // an empty v's data() may be null
    pos_ += n * sizeof(T);
    return v;
  }
  [[nodiscard]] bool at_end() const { return pos_ == bytes_.size(); }

 private:
  const std::string& bytes_;
  std::string file_;
  std::size_t pos_ = 0;
};

}  // namespace

ImportedModel import_with_assimp(const std::filesystem::path& path, const LoadOptions& options) {
  const std::string file = path.string();
  auto fail = [&](const std::string& what) -> void { throw ModelError(file + ": " + what); };

  // Import: triangulate, per-vertex normals where missing, uv origin at the top-left.
  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const unsigned flags = aiProcess_Triangulate | aiProcess_GenSmoothNormals | aiProcess_JoinIdenticalVertices |
                         aiProcess_FlipUVs | aiProcess_SortByPType | aiProcess_PreTransformVertices |
                         aiProcess_ValidateDataStructure;
  const aiScene* scene = importer.ReadFile(file, flags);
  if (scene == nullptr) {
    const std::string error = importer.GetErrorString();
    // assimp turns an allocation failure into its error text.
    if (error.find("bad_alloc") != std::string::npos) throw std::bad_alloc();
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

  ImportedModel out;
  Model& model = out.model;
  model.source = file;

  // Materials and their diffuse textures (decoded later, by the loading process).
  const std::filesystem::path dir = path.parent_path();
  std::size_t embedded_bytes = 0;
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
    if (am->Get(AI_MATKEY_SHININESS, shininess) == AI_SUCCESS && shininess > 0.0F) material.shininess = shininess;
    out.textures.push_back(texture_source(scene, am, dir, file));
    embedded_bytes += out.textures.back().data.size();
    if (embedded_bytes > kMaxEmbeddedTextureBytes)
      fail("embedded textures of more than " + std::to_string(kMaxEmbeddedTextureBytes >> 20) +
           " MiB in all: over the limit");
    model.materials.push_back(std::move(material));
  }

  // Meshes: positions to metres and Z up.
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  if (options.up_axis == UpAxis::kY) R << 1, 0, 0, 0, 0, -1, 0, 1, 0;  // file +y -> world +z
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
      if (am->HasNormals()) n = R * Eigen::Vector3d(am->mNormals[v].x, am->mNormals[v].y, am->mNormals[v].z);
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
    } else if (mesh.material < static_cast<int>(out.textures.size()) &&
               out.textures[static_cast<std::size_t>(mesh.material)].kind != TextureSource::Kind::kNone) {
      out.meshes_without_uvs.emplace_back(where, mesh.material);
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
    model.meshes.push_back(std::move(mesh));
  }
  if (model.meshes.empty()) fail("empty mesh: no triangles");

  if (options.recentre) {
    Eigen::AlignedBox3d box;
    for (const SubMesh& mesh : model.meshes)
      for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
        box.extend(Eigen::Vector3d(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]));
    const Eigen::Vector3d c = box.center();
    for (SubMesh& mesh : model.meshes)
      for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
        for (int k = 0; k < 3; ++k) mesh.positions[3 * v + static_cast<std::size_t>(k)] -= static_cast<float>(c[k]);
  }
  return out;
}

std::string serialise_import(const ImportedModel& imported) {
  Writer w(imported.model.source);
  w.text(kTag);
  w.value(kResultModel);
  const Model& model = imported.model;
  w.value<std::uint64_t>(model.materials.size());
  for (std::size_t m = 0; m < model.materials.size(); ++m) {
    const Material& material = model.materials[m];
    w.text(material.name);
    for (int k = 0; k < 3; ++k) w.value(material.diffuse[k]);
    for (int k = 0; k < 3; ++k) w.value(material.specular[k]);
    w.value(material.shininess);
    const TextureSource& t = imported.textures.at(m);
    w.value(static_cast<std::uint8_t>(t.kind));
    w.text(t.ref);
    w.text(t.path);
    w.text(t.hint);
    w.text(t.data, kMaxEmbeddedTextureBytes);
    w.value(t.width);
    w.value(t.height);
  }
  w.value<std::uint64_t>(model.meshes.size());
  for (const SubMesh& mesh : model.meshes) {
    w.text(mesh.name);
    w.value<std::int32_t>(mesh.material);
    w.array(mesh.positions);
    w.array(mesh.normals);
    w.array(mesh.uvs);
    w.array(mesh.indices);
  }
  w.value<std::uint64_t>(imported.meshes_without_uvs.size());
  for (const auto& [where, material] : imported.meshes_without_uvs) {
    w.text(where);
    w.value<std::int32_t>(material);
  }
  return w.take();
}

std::string serialise_import_error(const std::string& message) {
  Writer w("");
  w.text(kTag);
  w.value(kResultError);
  w.text(message.size() > kMaxString ? message.substr(0, kMaxString) : message);
  return w.take();
}

ImportedModel deserialise_import(const std::string& bytes, const std::string& file, const LoadOptions& options) {
  Reader r(bytes, file);
  if (r.text("tag", sizeof kTag) != kTag) r.malformed("not the expected tag");
  const auto kind = r.value<std::uint8_t>("result kind");
  if (kind == kResultError) {
    std::string message = r.text("error message");
    if (!r.at_end()) r.malformed("bytes after the error message");
    // The importer's messages start with the file already.
    if (message.rfind(file + ": ", 0) != 0) message = file + ": " + message;
    throw ModelError(message);
  }
  if (kind != kResultModel) r.malformed("unknown result kind " + std::to_string(kind));
  ImportedModel out;
  Model& model = out.model;
  model.source = file;
  // Every count is held to the limits of the load and to the bytes that are left.
  const std::size_t materials =
      r.count(2 * sizeof(std::uint64_t), std::numeric_limits<std::uint32_t>::max(), "materials");
  std::size_t embedded_bytes = 0;
  for (std::size_t m = 0; m < materials; ++m) {
    Material material;
    material.name = r.text("material name");
    for (int k = 0; k < 3; ++k) material.diffuse[k] = r.value<float>("diffuse colour");
    for (int k = 0; k < 3; ++k) material.specular[k] = r.value<float>("specular colour");
    material.shininess = r.value<float>("shininess");
    TextureSource t;
    const auto texture_kind = r.value<std::uint8_t>("texture kind");
    if (texture_kind > static_cast<std::uint8_t>(TextureSource::Kind::kRaw))
      r.malformed("unknown texture kind " + std::to_string(texture_kind));
    t.kind = static_cast<TextureSource::Kind>(texture_kind);
    t.ref = r.text("texture reference");
    t.path = r.text("texture path");
    t.hint = r.text("texture format hint");
    t.data = r.text("texture bytes", kMaxEmbeddedTextureBytes - embedded_bytes);
    embedded_bytes += t.data.size();
    t.width = r.value<std::uint32_t>("texture width");
    t.height = r.value<std::uint32_t>("texture height");
    if (t.kind == TextureSource::Kind::kRaw) {
      if (!texture_size_problem(t.width, t.height).empty() || t.width == 0 || t.height == 0)
        r.malformed("raw texture of " + std::to_string(t.width) + " x " + std::to_string(t.height) + " px");
      if (t.data.size() != std::size_t{4} * t.width * t.height) r.malformed("raw texture of the wrong byte count");
    }
    model.materials.push_back(std::move(material));
    out.textures.push_back(std::move(t));
  }
  const std::size_t meshes = r.count(4 * sizeof(std::uint64_t), options.max_triangles, "meshes");
  std::size_t vertices = 0;
  std::size_t indices = 0;
  for (std::size_t i = 0; i < meshes; ++i) {
    SubMesh mesh;
    mesh.name = r.text("mesh name");
    mesh.material = r.value<std::int32_t>("mesh material");  // checked by Model::finalize
    mesh.positions = r.array<float>(3 * (options.max_vertices - vertices), "positions");
    if (mesh.positions.size() % 3 != 0) r.malformed("positions not a multiple of 3");
    vertices += mesh.positions.size() / 3;
    mesh.normals = r.array<float>(mesh.positions.size(), "normals");
    if (mesh.normals.size() != mesh.positions.size()) r.malformed("normals and positions differ in count");
    mesh.uvs = r.array<float>(2 * mesh.vertex_count(), "uvs");
    if (!mesh.uvs.empty() && mesh.uvs.size() != 2 * mesh.vertex_count())
      r.malformed("uvs and positions differ in count");
    mesh.indices = r.array<std::uint32_t>(3 * options.max_triangles - indices, "indices");
    indices += mesh.indices.size();
    model.meshes.push_back(std::move(mesh));
  }
  const std::size_t untextured = r.count(sizeof(std::uint64_t) + sizeof(std::int32_t), meshes, "meshes without uvs");
  for (std::size_t i = 0; i < untextured; ++i) {
    std::string where = r.text("mesh description");
    const auto material = r.value<std::int32_t>("mesh material");
    out.meshes_without_uvs.emplace_back(std::move(where), material);
  }
  if (!r.at_end()) r.malformed("bytes after the model");
  // Index ranges, finite positions and the rest: Model::finalize, once the textures are in.
  return out;
}

namespace {

/// The OBJ reader keeps names in fixed strings of 1024 bytes and drops a longer one silently (a
/// texture of 5000 characters was left out without a word): the OBJ's `mtllib` names and the
/// texture names of the MTL files they name are checked first. Returns "FILE:LINE: KEYWORD: a
/// name of N bytes: too long (at most 1000)" or "".
std::string long_mtl_names(const std::filesystem::path& obj) {
  constexpr std::size_t kMaxName = 1000;
  auto scan = [&](const std::filesystem::path& file, bool is_obj, std::vector<std::string>* mtllibs) -> std::string {
    std::ifstream in(file, std::ios::binary);
    std::string line;
    for (int number = 1; std::getline(in, line); ++number) {
      std::size_t start = line.find_first_not_of(" \t");
      if (start == std::string::npos) continue;
      const std::size_t end = line.find_first_of(" \t", start);
      if (end == std::string::npos) continue;
      const std::string keyword = line.substr(start, end - start);
      const bool named = is_obj ? keyword == "mtllib"
                                : keyword.rfind("map_", 0) == 0 || keyword == "bump" || keyword == "disp" ||
                                      keyword == "decal" || keyword == "refl" || keyword == "norm";
      if (!named) continue;
      std::string rest = line.substr(end);
      while (!rest.empty() && (rest.back() == '\r' || rest.back() == ' ' || rest.back() == '\t')) rest.pop_back();
      const std::size_t name_start = rest.find_first_not_of(" \t");
      const std::string name = name_start == std::string::npos ? std::string() : rest.substr(name_start);
      if (name.size() > kMaxName)
        return file.string() + ":" + std::to_string(number) + ": " + keyword + ": a name of " +
               std::to_string(name.size()) + " bytes: too long (at most " + std::to_string(kMaxName) + ")";
      if (mtllibs != nullptr && !name.empty()) mtllibs->push_back(name);
    }
    return {};
  };
  std::vector<std::string> mtllibs;
  if (std::string problem = scan(obj, true, &mtllibs); !problem.empty()) return problem;
  for (const std::string& name : mtllibs) {
    const std::filesystem::path mtl = obj.parent_path() / name;
    std::error_code ec;
    // A missing MTL is the importer's warning; a huge or odd one its own problem, not a name's.
    if (!std::filesystem::is_regular_file(mtl, ec) || std::filesystem::file_size(mtl, ec) > (64U << 20U)) continue;
    if (std::string problem = scan(mtl, false, nullptr); !problem.empty()) return problem;
  }
  return {};
}

}  // namespace

std::string mesh_format_problem(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  std::ifstream in(path, std::ios::binary);
  std::string head(512, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(in.gcount()));
  const auto* bytes = reinterpret_cast<const unsigned char*>(head.data());
  auto not_a = [&](const std::string& format) {
    const std::string article = format == "OBJ" || format == "FBX" || format == "STL" ? "an " : "a ";
    if (head.empty()) return "not " + article + format + " file (it is empty)";
    return "not " + article + format + " file (starts with " + quoted_start(bytes, head.size()) + ")";
  };
  // Text formats may start with a UTF-8 byte order mark and white space.
  std::size_t text_start = head.rfind("\xEF\xBB\xBF", 0) == 0 ? 3 : 0;
  while (text_start < head.size() && std::isspace(static_cast<unsigned char>(head[text_start])) != 0) ++text_start;
  const std::string text = head.substr(text_start);
  auto starts = [](const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; };
  const bool binary = head.find('\0') != std::string::npos;
  if (ext == ".ply") {
    if (!(starts(head, "ply\n") || starts(head, "ply\r\n"))) return not_a("PLY");
    // Each element count of the header must fit the importer's 32-bit count (4294967304 wrapped
    // to 8 and was read as 8) and the file (every element takes at least one byte).
    std::error_code ec;
    const auto size = std::filesystem::file_size(path, ec);
    std::ifstream header(path, std::ios::binary);
    std::string line;
    for (int n = 0; n < 200 && std::getline(header, line); ++n) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line == "end_header") break;
      std::istringstream words(line);
      std::string keyword, name, count;
      if (!(words >> keyword >> name >> count) || keyword != "element") continue;
      const bool digits = !count.empty() && count.size() <= 20 &&
                          std::all_of(count.begin(), count.end(), [](char c) { return c >= '0' && c <= '9'; });
      const unsigned long long value = digits && count.size() < 20 ? std::stoull(count) : ~0ULL;
      if (!digits || value > 0x7fffffffULL || (!ec && value > size))
        return "element " + name + " " + count + ": more elements than the file can hold (" +
               std::to_string(ec ? 0 : size) + " bytes)";
    }
  } else if (ext == ".glb") {
    if (!starts(head, "glTF")) return not_a("binary glTF");
  } else if (ext == ".gltf") {
    if (!starts(text, "{")) return not_a("glTF");
  } else if (ext == ".dae") {
    if (!(starts(text, "<?xml") || starts(text, "<COLLADA"))) return not_a("Collada");
  } else if (ext == ".stl") {
    // ASCII STL starts with "solid"; a binary one is an 80-byte header, a triangle count and 50
    // bytes per triangle.
    if (!starts(text, "solid")) {
      std::error_code ec;
      const auto size = std::filesystem::file_size(path, ec);
      std::uint32_t count = 0;
      if (head.size() >= 84) std::memcpy(&count, head.data() + 80, sizeof count);
      if (ec || head.size() < 84 || size != 84 + std::uintmax_t{50} * count) return not_a("STL");
    }
  } else if (ext == ".obj") {
    if (binary) return not_a("OBJ");
    if (std::string problem = long_mtl_names(path); !problem.empty()) return problem;
  } else if (ext == ".fbx") {
    if (!starts(head, "Kaydara FBX Binary") && binary) return not_a("FBX");
  } else if (ext == ".3ds") {
    if (head.size() < 2 || bytes[0] != 0x4D || bytes[1] != 0x4D) return not_a("3DS");
  } else if (ext == ".blend") {
    if (!starts(head, "BLENDER")) return not_a("Blender");
  } else if (ext == ".off") {
    const std::string first = text.substr(0, text.find_first_of(" \t\r\n"));
    if (first.size() < 3 || first.compare(first.size() - 3, 3, "OFF") != 0) return not_a("OFF");
  }
  return {};
}

}  // namespace siftservo::sim
