#include "siftservo/sim/mesh.hpp"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <vector>

#include "siftservo/sim/image_header.hpp"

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
    if (!mesh.uvs.empty() && mesh.uvs.size() != 2 * n) fail(where + ": uv array size does not match the vertex count");
    if (mesh.indices.size() % 3 != 0) fail(where + ": index count is not a multiple of 3");
    if (mesh.material < 0 || mesh.material >= static_cast<int>(materials.size()))
      fail(where + ": material index " + std::to_string(mesh.material) + " out of range");
    for (std::size_t v = 0; v < n; ++v) {
      const float* p = &mesh.positions[3 * v];
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
        std::ostringstream os;
        os << where << ": vertex " << v << " is not finite (" << p[0] << ", " << p[1] << ", " << p[2] << ")";
        fail(os.str());
      }
      bounds.extend(Eigen::Vector3d(p[0], p[1], p[2]));
    }
    for (std::size_t i = 0; i < mesh.indices.size(); ++i) {
      if (mesh.indices[i] >= n) {
        fail(where + ": face " + std::to_string(i / 3) + " uses vertex index " + std::to_string(mesh.indices[i]) +
             " but the mesh has " + std::to_string(n) + " vertices");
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
      out.emplace_back(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]);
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

std::shared_ptr<const Model> make_cylinder_model(double radius, double length, const Material& material, int segments) {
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

namespace {

struct HeaderBytes {
  const unsigned char* data;
  std::size_t n;
  [[nodiscard]] std::size_t size() const { return n; }
  unsigned char operator[](std::size_t i) const { return data[i]; }
  [[nodiscard]] long long be16(std::size_t i) const { return static_cast<long long>(data[i]) << 8 | data[i + 1]; }
  [[nodiscard]] long long be32(std::size_t i) const { return be16(i) << 16 | be16(i + 2); }
  [[nodiscard]] long long le16(std::size_t i) const { return static_cast<long long>(data[i + 1]) << 8 | data[i]; }
  [[nodiscard]] long long le32(std::size_t i) const { return le16(i + 2) << 16 | le16(i); }
};

// No signature: the header's colour map type, image type and depth must be ones TGA has.
std::optional<std::pair<long long, long long>> tga_header_size(const HeaderBytes& b) {
  if (b.size() < 18) return std::nullopt;
  const unsigned char map = b[1], type = b[2], depth = b[16];
  const bool known_type = type == 1 || type == 2 || type == 3 || type == 9 || type == 10 || type == 11;
  const bool known_depth = depth == 8 || depth == 15 || depth == 16 || depth == 24 || depth == 32;
  if (map > 1 || !known_type || !known_depth) return std::nullopt;
  return std::pair{b.le16(12), b.le16(14)};
}

}  // namespace

std::optional<std::pair<long long, long long>> image_header_size(const unsigned char* data, std::size_t size,
                                                                 const std::string& extension) {
  const HeaderBytes b{data, size};
  if (b.size() >= 8 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') {
    // The IHDR chunk comes first: length 13, then width and height.
    if (b.size() < 24 || b.be32(8) != 13 || b[12] != 'I' || b[13] != 'H' || b[14] != 'D' || b[15] != 'R')
      return std::nullopt;
    return std::pair{b.be32(16), b.be32(20)};
  }
  if (b.size() >= 2 && b[0] == 'B' && b[1] == 'M') {
    if (b.size() < 26) return std::nullopt;
    const long long header = b.le32(14);
    if (header == 12) return std::pair{b.le16(18), b.le16(20)};  // BITMAPCOREHEADER: 16-bit sizes
    if (header < 40) return std::nullopt;
    // 32-bit signed sizes; a negative height is a top-down bitmap.
    const auto w = static_cast<std::int32_t>(static_cast<std::uint32_t>(b.le32(18)));
    const auto h = static_cast<std::int32_t>(static_cast<std::uint32_t>(b.le32(22)));
    return std::pair{static_cast<long long>(w), std::llabs(static_cast<long long>(h))};
  }
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8) {
    // JPEG: walk the marker segments to the frame header (SOF0-SOF15 but DHT, JPG, DAC).
    std::size_t i = 2;
    while (i + 9 < b.size()) {
      if (b[i] != 0xFF) return std::nullopt;
      const unsigned char m = b[i + 1];
      if (m == 0xFF) {
        ++i;
        continue;
      }
      if (m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC) return std::pair{b.be16(i + 7), b.be16(i + 5)};
      if (m == 0xD8 || (m >= 0xD0 && m <= 0xD7) || m == 0x01) {
        i += 2;
        continue;
      }
      i += 2 + static_cast<std::size_t>(b.be16(i + 2));
    }
    return std::nullopt;
  }
  // TGA has no signature: a file named .tga that is none of the above is read as one (and only as
  // one: decode_image reads the rest of its header next).
  if (extension == ".tga") return tga_header_size(b);
  if (b.size() >= 8 && ((b[0] == 'I' && b[1] == 'I' && b[2] == 42 && b[3] == 0) ||
                        (b[0] == 'M' && b[1] == 'M' && b[2] == 0 && b[3] == 42))) {
    // TIFF (not BigTIFF): the first image file directory's ImageWidth (256) and ImageLength (257),
    // SHORT or LONG; the first page is the one a decoder reads.
    const bool little = b[0] == 'I';
    const auto u16 = [&](std::size_t i) { return little ? b.le16(i) : b.be16(i); };
    const auto u32 = [&](std::size_t i) { return little ? b.le32(i) : b.be32(i); };
    const auto ifd = static_cast<std::size_t>(u32(4));
    if (ifd < 8 || ifd > b.size() || b.size() - ifd < 2) return std::nullopt;
    const auto entries = static_cast<std::size_t>(u16(ifd));
    if ((b.size() - ifd - 2) / 12 < entries) return std::nullopt;
    long long w = -1;
    long long h = -1;
    for (std::size_t e = 0; e < entries; ++e) {
      const std::size_t at = ifd + 2 + 12 * e;
      const long long tag = u16(at);
      const long long type = u16(at + 2);
      if ((tag != 256 && tag != 257) || u32(at + 4) != 1) continue;
      long long value = -1;
      if (type == 3)
        value = u16(at + 8);  // SHORT: in the first two bytes of the value field
      else if (type == 4)
        value = u32(at + 8);
      else
        return std::nullopt;
      (tag == 256 ? w : h) = value;
    }
    if (w < 0 || h < 0) return std::nullopt;
    return std::pair{w, h};
  }
  if (b.size() >= 3 && b[0] == 'P' && b[1] >= '1' && b[1] <= '6') {
    // PBM, PGM, PPM: the magic number, then width and height in decimal, separated by white space
    // and '#' comments to the end of the line.
    std::size_t i = 2;
    const auto number = [&]() -> std::optional<long long> {
      while (i < b.size()) {
        if (b[i] == '#') {
          while (i < b.size() && b[i] != '\n' && b[i] != '\r') ++i;
        } else if (b[i] == ' ' || b[i] == '\t' || b[i] == '\n' || b[i] == '\r' || b[i] == '\v' || b[i] == '\f') {
          ++i;
        } else {
          break;
        }
      }
      long long v = 0;
      int digits = 0;
      for (; i < b.size() && b[i] >= '0' && b[i] <= '9'; ++i, ++digits) {
        if (digits >= 12) return std::nullopt;  // far beyond any limit: not a size
        v = v * 10 + (b[i] - '0');
      }
      if (digits == 0) return std::nullopt;
      return v;
    };
    const auto ch = b[2];
    if (ch != ' ' && ch != '\t' && ch != '\n' && ch != '\r' && ch != '#') return std::nullopt;
    const auto w = number();
    if (!w) return std::nullopt;
    const auto h = number();
    if (!h) return std::nullopt;
    return std::pair{*w, *h};
  }
  return std::nullopt;
}

std::string texture_size_problem(long long w, long long h) {
  if (w <= kMaxTextureSide && h <= kMaxTextureSide && w * h <= kMaxTexturePixels) return {};
  return "image of " + std::to_string(w) + " x " + std::to_string(h) + " px is over the limit (" +
         std::to_string(kMaxTextureSide) + " px a side, " + std::to_string(kMaxTexturePixels / 1000000) +
         " Mpx in all)";
}

std::string quoted_start(const unsigned char* data, std::size_t size, std::size_t count) {
  std::string out = "\"";
  for (std::size_t i = 0; i < std::min(size, count); ++i) {
    const unsigned char c = data[i];
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '"' || c == '\\') {
      out += '\\';
      out += static_cast<char>(c);
    } else if (c >= 0x20 && c < 0x7F) {
      out += static_cast<char>(c);
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02X", c);
      out += hex;
    }
  }
  out += size > count ? "...\"" : "\"";
  return out;
}

namespace {

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

/// The file's bytes, at most `limit` + 1 of them.
std::vector<unsigned char> read_bytes(const std::filesystem::path& path, long long limit) {
  std::ifstream in(path, std::ios::binary);
  std::vector<unsigned char> bytes;
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec)
    bytes.reserve(
        static_cast<std::size_t>(std::min<unsigned long long>(size, static_cast<unsigned long long>(limit) + 1)));
  char buffer[1 << 16];
  while (in && static_cast<long long>(bytes.size()) <= limit) {
    in.read(buffer, sizeof buffer);
    bytes.insert(bytes.end(), buffer, buffer + in.gcount());
  }
  return bytes;
}

}  // namespace

DecodedImage decode_image(const unsigned char* data, std::size_t size, const std::string& extension) {
  enum class Format { kPng, kJpeg, kBmp, kTga };
  Format format = Format::kTga;
  const char* name = "TGA";
  if (size >= 8 && std::memcmp(data, "\x89PNG\r\n\x1A\n", 8) == 0) {
    format = Format::kPng;
    name = "PNG";
  } else if (size >= 3 && data[0] == 0xFF && data[1] == 0xD8 && data[2] == 0xFF) {
    format = Format::kJpeg;
    name = "JPEG";
  } else if (size >= 2 && data[0] == 'B' && data[1] == 'M') {
    format = Format::kBmp;
    name = "BMP";
  } else if (extension != ".tga") {
    if (size == 0) return {{}, "the file is empty"};
    return {{}, "not a PNG, JPEG, BMP or TGA image (starts with " + quoted_start(data, size) + ")"};
  }
  // The header of the format the signature (or, for TGA, the extension) names, and of that one
  // only (the TGA path below reads the 18 bytes its header check requires).
  const auto declared =
      format == Format::kTga ? tga_header_size(HeaderBytes{data, size}) : image_header_size(data, size, "");
  if (!declared) return {{}, std::string("not a readable ") + name + " image (its header is broken or cut short)"};
  const auto [w, h] = *declared;
  const std::string problem = texture_size_problem(w, h);
  if (!problem.empty()) throw TextureLimitError(problem);
  if (w <= 0 || h <= 0)
    return {{}, std::string(name) + " image of " + std::to_string(w) + " x " + std::to_string(h) + " px"};
  if (format == Format::kTga) {
    // TGA has no compression but run lengths (at most 128 px a packet): a file shorter than its
    // header, colour map and the least pixel data its size needs is cut short (else the decoder
    // would make up the missing millions of pixels, for seconds, from a few bytes).
    const long long type = data[2];
    const long long pixel_bytes = (data[16] + 7) / 8;
    const long long map_bytes = data[1] == 1 ? HeaderBytes{data, size}.le16(5) * ((data[7] + 7) / 8) : 0;
    const long long pixels = w * h;
    const long long pixel_data = type >= 9 ? (pixels + 127) / 128 * (1 + pixel_bytes) : pixels * pixel_bytes;
    const long long needed = 18 + data[0] + map_bytes + pixel_data;
    if (static_cast<long long>(size) < needed)
      return {{},
              "TGA image of " + std::to_string(w) + " x " + std::to_string(h) + " px cut short (" +
                  std::to_string(size) + " bytes, at least " + std::to_string(needed) + " needed)"};
    // Run-length data: its packets walked to the last pixel (a stream that ends early would be
    // filled with made-up pixels by the decoder).
    if (type >= 9) {
      long long at = 18 + data[0] + map_bytes;
      long long done = 0;
      while (done < pixels) {
        if (at >= static_cast<long long>(size))
          return {{},
                  "TGA image of " + std::to_string(w) + " x " + std::to_string(h) +
                      " px cut short (its run-length data ends after " + std::to_string(done) + " of " +
                      std::to_string(pixels) + " pixels)"};
        const unsigned char packet = data[at++];
        const long long run = (packet & 0x7F) + 1;
        at += (packet & 0x80) != 0 ? pixel_bytes : run * pixel_bytes;
        done += run;
        if (at > static_cast<long long>(size))
          return {{},
                  "TGA image of " + std::to_string(w) + " x " + std::to_string(h) +
                      " px cut short (its run-length data ends inside a packet, " + std::to_string(done) + " of " +
                      std::to_string(pixels) + " pixels)"};
      }
    }
  }
  DecodedImage out;
  if (format == Format::kTga) {
    // stb_image reads TGA, which OpenCV does not (assimp's Collada duck uses one); nothing else goes
    // to it (a corrupt JPEG made it read out of bounds).
    int sw = 0;
    int sh = 0;
    int channels = 0;
    unsigned char* rgb = stbi_load_from_memory(data, static_cast<int>(size), &sw, &sh, &channels, 3);
    if (rgb == nullptr) return {{}, "the TGA decoder could not read it"};
    cv::cvtColor(cv::Mat(sh, sw, CV_8UC3, rgb), out.image, cv::COLOR_RGB2BGR);
    stbi_image_free(rgb);
  } else {
    try {
      const cv::Mat bytes(1, static_cast<int>(size), CV_8UC1, const_cast<unsigned char*>(data));
      out.image = cv::imdecode(bytes, cv::IMREAD_COLOR);
    } catch (const cv::Exception& e) {
      return {{}, std::string("the ") + name + " decoder could not read it (" + e.what() + ")"};
    }
    if (out.image.empty()) out.problem = std::string("the ") + name + " decoder could not read it";
  }
  return out;
}

DecodedImage read_image_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return {{}, "file not found"};
  if (!std::filesystem::is_regular_file(path, ec)) return {{}, "not a regular file"};
  const auto too_big = [] {
    return TextureLimitError("file of more than " + std::to_string(kMaxTextureFileBytes >> 20) +
                             " MiB is over the limit");
  };
  if (const auto size = std::filesystem::file_size(path, ec);
      !ec && size > static_cast<std::uintmax_t>(kMaxTextureFileBytes))
    throw too_big();
  const std::vector<unsigned char> bytes = read_bytes(path, kMaxTextureFileBytes);
  if (static_cast<long long>(bytes.size()) > kMaxTextureFileBytes) throw too_big();
  return decode_image(bytes.data(), bytes.size(), lower_extension(path));
}

std::optional<std::pair<long long, long long>> image_file_size(const std::filesystem::path& path) {
  const std::vector<unsigned char> b = read_bytes(path, kMaxTextureFileBytes);
  return image_header_size(b.data(), b.size(), lower_extension(path));
}

cv::Mat read_texture_file(const std::filesystem::path& path, std::string* problem) {
  try {
    DecodedImage d = read_image_file(path);
    if (problem != nullptr) *problem = d.problem;
    return d.image;
  } catch (const TextureLimitError& e) {
    throw SimError(path.string() + ": " + e.what());
  }
}

}  // namespace siftservo::sim
