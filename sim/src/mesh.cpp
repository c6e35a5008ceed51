#include "siftservo/sim/mesh.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <atomic>
#include <cmath>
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

cv::Mat read_texture_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return {};
  cv::Mat image = cv::imread(path.string(), cv::IMREAD_COLOR);
  if (!image.empty()) return image;
  // stb_image reads what OpenCV does not (TGA, ...).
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
