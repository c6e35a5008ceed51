#include "siftservo/sim/mesh.hpp"
#include "siftservo/sim/image_header.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#define STB_IMAGE_IMPLEMENTATION
#define STBI_NO_STDIO_WARNINGS
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#endif
#include <stb_image.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif

namespace siftservo::sim {

namespace {
std::atomic<std::uint64_t> next_model_id{1};
}

void Model::finalize() {
  auto fail = [&](const std::string& what) { throw ModelError(source + ": " + what); };
  if (meshes.empty()) fail("empty model: no meshes");
  if (materials.empty()) materials.push_back(Material{});
  bounds.setEmpty();
  std::size_t triangles = 0;
  for (std::size_t m = 0; m < meshes.size(); ++m) {
    const SubMesh& mesh = meshes[m];
    const std::string where = "mesh " + std::to_string(m) + " '" + mesh.name + "'";
    const std::size_t n = mesh.vertex_count();
    if (mesh.positions.size() % 3 != 0 || mesh.normals.size() != mesh.positions.size())
      fail(where + ": positions and normals arrays differ in size");
    if (!mesh.uvs.empty() && mesh.uvs.size() != 2 * n)
      fail(where + ": uv array size does not match the vertex count");
    if (mesh.indices.size() % 3 != 0) fail(where + ": index count is not a multiple of 3");
    if (mesh.material < 0 || mesh.material >= static_cast<int>(materials.size()))
      fail(where + ": material index " + std::to_string(mesh.material) + " out of range");
    for (std::size_t v = 0; v < n; ++v) {
      const float* p = &mesh.positions[3 * v];
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
        std::ostringstream os;
        os << where << ": vertex " << v << " is not finite (" << p[0] << ", " << p[1] << ", "
           << p[2] << ")";
        fail(os.str());
      }
      bounds.extend(Eigen::Vector3d(p[0], p[1], p[2]));
    }
    for (std::size_t i = 0; i < mesh.indices.size(); ++i) {
      if (mesh.indices[i] >= n) {
        fail(where + ": face " + std::to_string(i / 3) + " uses vertex index " +
             std::to_string(mesh.indices[i]) + " but the mesh has " + std::to_string(n) +
             " vertices");
      }
    }
    triangles += mesh.indices.size() / 3;
  }
  if (triangles == 0) fail("empty model: no triangles");
  id = next_model_id.fetch_add(1);
}

std::vector<Eigen::Vector3d> Model::all_positions() const {
  std::vector<Eigen::Vector3d> out;
  for (const SubMesh& mesh : meshes)
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
      out.emplace_back(mesh.positions[3 * v], mesh.positions[3 * v + 1],
                       mesh.positions[3 * v + 2]);
  return out;
}

std::shared_ptr<const Model> make_box_model(const Eigen::Vector3d& size, const Material& material) {
  auto model = std::make_shared<Model>();
  model->source = "box";
  model->materials.push_back(material);
  SubMesh mesh;
  mesh.name = "box";
  const Eigen::Vector3d h = 0.5 * size;
  // Six faces, each with its own four vertices (flat normals), uvs spanning each face.
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign = -1; sign <= 1; sign += 2) {
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      n[axis] = sign;
      const Eigen::Vector3d a = Eigen::Vector3d::Unit((axis + 1) % 3) * sign;
      const Eigen::Vector3d b = n.cross(a);
      const auto base = static_cast<std::uint32_t>(mesh.vertex_count());
      const double corners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
      for (const auto& c : corners) {
        const Eigen::Vector3d p = (n + c[0] * a + c[1] * b).cwiseProduct(h);
        for (int k = 0; k < 3; ++k) {
          mesh.positions.push_back(static_cast<float>(p[k]));
          mesh.normals.push_back(static_cast<float>(n[k]));
        }
        mesh.uvs.push_back(static_cast<float>(0.5 * (c[0] + 1)));
        mesh.uvs.push_back(static_cast<float>(0.5 * (1 - c[1])));
      }
      for (std::uint32_t i : {0U, 1U, 2U, 0U, 2U, 3U}) mesh.indices.push_back(base + i);
    }
  }
  model->meshes.push_back(std::move(mesh));
  model->finalize();
  return model;
}

std::shared_ptr<const Model> make_cylinder_model(double radius, double length, const Material& material,
                                                int segments) {
  if (!(radius > 0.0) || !(length > 0.0) || !std::isfinite(radius) || !std::isfinite(length))
    throw ModelError("cylinder: radius and length must be finite and > 0");
  if (segments < 3 || segments > 256) throw ModelError("cylinder: segments must be in [3, 256]");
  auto model = std::make_shared<Model>();
  model->source = "cylinder";
  model->materials.push_back(material);
  SubMesh mesh;
  mesh.name = "cylinder";
  const double h = length / 2;
  auto push = [&](const Eigen::Vector3d& p, const Eigen::Vector3d& n, double s, double t) {
    for (int k = 0; k < 3; ++k) {
      mesh.positions.push_back(static_cast<float>(p[k]));
      mesh.normals.push_back(static_cast<float>(n[k]));
    }
    mesh.uvs.push_back(static_cast<float>(s));
    mesh.uvs.push_back(static_cast<float>(t));
  };
  // Sides: a ring of vertex pairs (bottom, top) with outward normals.
  for (int i = 0; i <= segments; ++i) {
    const double a = 2.0 * 3.14159265358979323846 * i / segments;
    const Eigen::Vector3d n(std::cos(a), std::sin(a), 0.0);
    push(Eigen::Vector3d(radius * n.x(), radius * n.y(), -h), n, static_cast<double>(i) / segments, 1.0);
    push(Eigen::Vector3d(radius * n.x(), radius * n.y(), h), n, static_cast<double>(i) / segments, 0.0);
  }
  for (int i = 0; i < segments; ++i) {
    const auto b = static_cast<std::uint32_t>(2 * i);
    for (std::uint32_t k : {b, b + 2, b + 3, b, b + 3, b + 1}) mesh.indices.push_back(k);
  }
  // Caps: a centre vertex and a ring each.
  for (int side = -1; side <= 1; side += 2) {
    const Eigen::Vector3d n(0, 0, side);
    const auto centre = static_cast<std::uint32_t>(mesh.vertex_count());
    push(Eigen::Vector3d(0, 0, side * h), n, 0.5, 0.5);
    for (int i = 0; i < segments; ++i) {
      const double a = 2.0 * 3.14159265358979323846 * i / segments;
      push(Eigen::Vector3d(radius * std::cos(a), radius * std::sin(a), side * h), n, 0.5 + 0.5 * std::cos(a),
           0.5 - 0.5 * std::sin(a));
    }
    for (int i = 0; i < segments; ++i) {
      const std::uint32_t a = centre + 1 + static_cast<std::uint32_t>(i);
      const std::uint32_t b = centre + 1 + static_cast<std::uint32_t>((i + 1) % segments);
      if (side > 0) {
        for (std::uint32_t k : {centre, a, b}) mesh.indices.push_back(k);
      } else {
        for (std::uint32_t k : {centre, b, a}) mesh.indices.push_back(k);
      }
    }
  }
  model->meshes.push_back(std::move(mesh));
  model->finalize();
  return model;
}

std::shared_ptr<const Model> make_sphere_model(double radius, const Material& material, int segments) {
  if (!(radius > 0.0) || !std::isfinite(radius)) throw ModelError("sphere: radius must be finite and > 0");
  if (segments < 4 || segments > 256) throw ModelError("sphere: segments must be in [4, 256]");
  auto model = std::make_shared<Model>();
  model->source = "sphere";
  model->materials.push_back(material);
  SubMesh mesh;
  mesh.name = "sphere";
  const int rings = segments / 2;
  for (int r = 0; r <= rings; ++r) {
    const double polar = 3.14159265358979323846 * r / rings;
    for (int i = 0; i <= segments; ++i) {
      const double a = 2.0 * 3.14159265358979323846 * i / segments;
      const Eigen::Vector3d n(std::sin(polar) * std::cos(a), std::sin(polar) * std::sin(a), std::cos(polar));
      for (int k = 0; k < 3; ++k) {
        mesh.positions.push_back(static_cast<float>(radius * n[k]));
        mesh.normals.push_back(static_cast<float>(n[k]));
      }
      mesh.uvs.push_back(static_cast<float>(static_cast<double>(i) / segments));
      mesh.uvs.push_back(static_cast<float>(static_cast<double>(r) / rings));
    }
  }
  const auto row = static_cast<std::uint32_t>(segments + 1);
  for (int r = 0; r < rings; ++r)
    for (int i = 0; i < segments; ++i) {
      const std::uint32_t a = static_cast<std::uint32_t>(r) * row + static_cast<std::uint32_t>(i);
      for (std::uint32_t k : {a, a + row, a + row + 1, a, a + row + 1, a + 1}) mesh.indices.push_back(k);
    }
  model->meshes.push_back(std::move(mesh));
  model->finalize();
  return model;
}

std::shared_ptr<const Model> make_quad_model(double side, const Material& material) {
  auto model = std::make_shared<Model>();
  model->source = "quad";
  model->materials.push_back(material);
  SubMesh mesh;
  mesh.name = "quad";
  const auto h = static_cast<float>(0.5 * side);
  mesh.positions = {-h, h, 0, h, h, 0, h, -h, 0, -h, -h, 0};
  mesh.normals = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
  mesh.uvs = {0, 0, 1, 0, 1, 1, 0, 1};
  mesh.indices = {0, 1, 2, 0, 2, 3};
  model->meshes.push_back(std::move(mesh));
  model->finalize();
  return model;
}

std::optional<std::pair<long long, long long>> image_header_size(const unsigned char* data, std::size_t size,
                                                                const std::string& extension) {
  struct Bytes {
    const unsigned char* data;
    std::size_t n;
    [[nodiscard]] std::size_t size() const { return n; }
    unsigned char operator[](std::size_t i) const { return data[i]; }
  };
  const Bytes b{data, size};
  auto be16 = [&b](std::size_t i) { return static_cast<long long>(b[i]) << 8 | b[i + 1]; };
  auto be32 = [&](std::size_t i) { return be16(i) << 16 | be16(i + 2); };
  auto le16 = [&b](std::size_t i) { return static_cast<long long>(b[i + 1]) << 8 | b[i]; };
  auto le32 = [&](std::size_t i) { return le16(i + 2) << 16 | le16(i); };
  if (b.size() >= 24 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') return std::pair{be32(16), be32(20)};
  if (b.size() >= 26 && b[0] == 'B' && b[1] == 'M') return std::pair{le32(18), std::llabs(static_cast<int>(le32(22)))};
  if (b.size() >= 4 && b[0] == 0xFF && b[1] == 0xD8) {
    // JPEG: walk the marker segments to the frame header (SOF0-SOF15 but DHT, JPG, DAC).
    std::size_t i = 2;
    while (i + 9 < b.size()) {
      if (b[i] != 0xFF) return std::nullopt;
      const unsigned char m = b[i + 1];
      if (m == 0xFF) {
        ++i;
        continue;
      }
      if (m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC) return std::pair{be16(i + 7), be16(i + 5)};
      if (m == 0xD8 || (m >= 0xD0 && m <= 0xD7) || m == 0x01) {
        i += 2;
        continue;
      }
      i += 2 + static_cast<std::size_t>(be16(i + 2));
    }
    return std::nullopt;
  }
  if (extension == ".tga" && b.size() >= 18) return std::pair{le16(12), le16(14)};
  return std::nullopt;
}

std::string texture_size_problem(long long w, long long h) {
  if (w <= kMaxTextureSide && h <= kMaxTextureSide && w * h <= kMaxTexturePixels) return {};
  return "image of " + std::to_string(w) + " x " + std::to_string(h) + " px is over the limit (" +
         std::to_string(kMaxTextureSide) + " px a side, " + std::to_string(kMaxTexturePixels / 1000000) + " Mpx in all)";
}

std::optional<std::pair<long long, long long>> image_file_size(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<unsigned char> b(1 << 20);
  in.read(reinterpret_cast<char*>(b.data()), static_cast<std::streamsize>(b.size()));
  b.resize(static_cast<std::size_t>(in.gcount()));
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return image_header_size(b.data(), b.size(), ext);
}

cv::Mat read_texture_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return {};
  // The declared size is checked before any decoder allocates for it.
  if (const auto size = image_file_size(path)) {
    const std::string problem = texture_size_problem(size->first, size->second);
    if (!problem.empty()) throw SimError(path.string() + ": " + problem);
  }
  cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
  if (!image.empty()) return image;
  // stb_image reads what OpenCV does not: TGA only (assimp's Collada duck uses one). Files that
  // OpenCV refused in its own formats are not handed to a second decoder (a corrupt JPEG made
  // stb_image read out of bounds).
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext != ".tga") return {};
  int w = 0;
  int h = 0;
  int channels = 0;
  unsigned char* data = stbi_load(path.string().c_str(), &w, &h, &channels, 3);
  if (data == nullptr) return {};
  cv::Mat rgb(h, w, CV_8UC3, data);
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  stbi_image_free(data);
  return bgr;
}

}  // namespace siftservo::sim
