// Model loading: generated and third-party files, and every broken-file case.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "siftservo/sim/mesh.hpp"
#include "sim_test_support.hpp"

namespace siftservo::sim {
namespace {

std::filesystem::path scratch() {
  const auto dir = test::output_dir() / "broken";
  std::filesystem::create_directories(dir);
  return dir;
}

std::filesystem::path write(const std::string& name, const std::string& text) {
  const auto path = scratch() / name;
  std::ofstream(path) << text;
  return path;
}

/// Loads and expects a ModelError whose message names the file and contains `problem`.
void expect_model_error(const std::filesystem::path& path, const std::string& problem) {
  try {
    (void)load_model(path);
    FAIL() << "no error for " << path;
  } catch (const ModelError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path.string()), std::string::npos) << what;
    EXPECT_NE(what.find(problem), std::string::npos) << what;
  }
}

/// A textured unit quad in OBJ, using the material file `mtl`.
std::string quad_obj(const std::string& mtl) {
  return "mtllib " + mtl +
         "\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
         "usemtl m\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n";
}

TEST(ModelLoading, MissingFile) { expect_model_error(scratch() / "does_not_exist.obj", "file not found"); }

TEST(ModelLoading, EmptyMesh) {
  expect_model_error(write("nothing.obj", "# nothing here\n"), "empty mesh");
  expect_model_error(write("points_only.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"), "empty mesh");
}

TEST(ModelLoading, NanVertex) {
  expect_model_error(write("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"), "not finite");
}

TEST(ModelLoading, FaceIndexOutOfRange) {
  // assimp rejects out-of-range OBJ indices itself; the message still names the file.
  try {
    (void)load_model(write("bad_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n"));
    FAIL() << "no error";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("bad_index.obj"), std::string::npos) << e.what();
  }
  // A PLY whose face references a missing vertex.
  const auto ply = write("bad_index.ply",
                         "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                         "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
                         "0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n");
  try {
    (void)load_model(ply);
    FAIL() << "no error";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("bad_index.ply"), std::string::npos) << e.what();
  }
  // And the model check itself, for models built in code.
  Model m;
  m.source = "in-code model";
  SubMesh s;
  s.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  s.normals = {0, 0, 1, 0, 0, 1, 0, 0, 1};
  s.indices = {0, 1, 5};
  m.meshes.push_back(s);
  try {
    m.finalize();
    FAIL();
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("index 5"), std::string::npos) << e.what();
  }
}

TEST(ModelLoading, MissingTextureFallsBackWithWarning) {
  write("missing_texture.mtl", "newmtl m\nKd 1 1 1\nmap_Kd no_such_texture.png\n");
  const auto model = load_model(write("missing_texture.obj", quad_obj("missing_texture.mtl")));
  ASSERT_EQ(model->warnings.size(), 1U);
  EXPECT_NE(model->warnings[0].find("no_such_texture.png"), std::string::npos) << model->warnings[0];
  EXPECT_NE(model->warnings[0].find("missing_texture.obj"), std::string::npos);
  const Material& material = model->materials.at(static_cast<std::size_t>(model->meshes.at(0).material));
  EXPECT_TRUE(material.texture.empty());
  EXPECT_EQ(material.diffuse, LoadOptions{}.fallback_colour);
}

TEST(ModelLoading, TextureWithoutUvsWarns) {
  const auto dir = scratch() / "nouv";
  std::filesystem::create_directories(dir);
  cv::imwrite((dir / "t.png").string(), cv::Mat(4, 4, CV_8UC3, cv::Scalar(0, 255, 0)));
  std::ofstream(dir / "nouv.mtl") << "newmtl m\nKd 1 1 1\nmap_Kd t.png\n";
  std::ofstream(dir / "nouv.obj") << "mtllib nouv.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n";
  const auto model = load_model(dir / "nouv.obj");
  ASSERT_EQ(model->warnings.size(), 1U);
  EXPECT_NE(model->warnings[0].find("no UVs"), std::string::npos) << model->warnings[0];
  EXPECT_TRUE(model->meshes.at(0).uvs.empty());
}

// A PLY header's element counts are checked before the importer reads them: a count past its
// 32-bit field (4294967304 wrapped to 8 and was read as 8 vertices) or past the file's bytes.
TEST(ModelLoading, PlyElementCountsMustFitTheFile) {
  auto ply = [](const std::string& vertices) {
    return "ply\nformat ascii 1.0\nelement vertex " + vertices +
           "\nproperty float x\nproperty float y\nproperty float z\nelement face 1\n"
           "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  };
  expect_model_error(write("wrapped.ply", ply("4294967304")),
                     "element vertex 4294967304: more elements than the file can hold");
  expect_model_error(write("too_many.ply", ply("100000")),
                     "element vertex 100000: more elements than the file can hold");
  expect_model_error(write("negative.ply", ply("-3")), "element vertex -3: more elements than the file can hold");
  const auto model = load_model(write("fits.ply", ply("3")));
  EXPECT_EQ(model->meshes.at(0).vertex_count(), 3U);
}

// The OBJ reader drops a name longer than its 1024-byte strings without a word: a texture name
// of 5000 characters is an error naming the MTL file, the line and the keyword.
TEST(ModelLoading, OverlongMtlNamesAreErrorsNotDropped) {
  const std::string long_name(5000, 't');
  const auto mtl = write("long_name.mtl", "newmtl m\nKd 1 1 1\nmap_Kd " + long_name + ".png\n");
  const auto obj = write("long_name.obj", "mtllib long_name.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n");
  expect_model_error(obj, mtl.string() + ":3: map_Kd: a name of 5004 bytes: too long (at most 1000)");
  const auto obj2 = write("long_mtllib.obj", "mtllib " + long_name + ".mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  expect_model_error(obj2, ":1: mtllib: a name of 5004 bytes: too long");
}

TEST(ModelLoading, GarbageFile) {
  // The signature fits, the rest does not: assimp's error.
  expect_model_error(write("garbage.glb", "glTF is what this is not"), "cannot be read");
}

// The first bytes must fit the format the extension names (assimp picks its reader by the
// extension): refused before any reader sees the file.
TEST(ModelLoading, FileSignaturesMustFitTheirExtension) {
  expect_model_error(write("not_a.glb", "this is not a binary glTF"),
                     "not a binary glTF file (starts with \"this is not ...\")");
  expect_model_error(write("not_a.ply", "solid cube\nfacet normal 0 0 1\n"),
                     "not a PLY file (starts with \"solid cube\\nf...\")");
  expect_model_error(write("empty.ply", ""), "not a PLY file (it is empty)");
  expect_model_error(write("not_a.dae", "{\"asset\": {}}"),
                     "not a Collada file (starts with \"{\\\"asset\\\": {}...\")");
  expect_model_error(write("not_a.gltf", "<?xml version=\"1.0\"?>"), "not a glTF file");
  expect_model_error(write("not_a.obj", std::string("v 0 0 0\0\x01\x02", 10)),
                     "not an OBJ file (starts with \"v 0 0 0\\x00\\x01\\x02\")");
  expect_model_error(write("not_a.stl", std::string(100, 'x')), "not an STL file");
  expect_model_error(write("not_a.3ds", "MM"), "cannot be read");  // the signature fits
  expect_model_error(write("not_a_3ds.3ds", "3DS?"), "not a 3DS file");
  // What fits its signature goes on (white space and a byte order mark before text formats too).
  expect_model_error(write("fits.dae", "\xEF\xBB\xBF\n  <?xml version=\"1.0\"?><COLLADA></COLLADA>"), "cannot be read");
  auto message = [](const std::filesystem::path& p) {
    try {
      (void)load_model(p);
    } catch (const ModelError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string stl(84, '\0');  // a binary STL of no triangles: the size fits
  EXPECT_EQ(message(write("fits.stl", stl)).find("not an STL"), std::string::npos);
  EXPECT_NE(message(write("cut.stl", stl + "x")).find("not an STL file"), std::string::npos);
  EXPECT_EQ(load_model(write("tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"))->meshes.size(), 1U);
}

TEST(ModelLoading, ObjWithTextureLoadsTopLeftUvs) {
  write("quad.mtl", "newmtl m\nKd 1 1 1\nmap_Kd quad.png\n");
  cv::Mat tex(8, 8, CV_8UC3, cv::Scalar(255, 0, 0));
  cv::imwrite((scratch() / "quad.png").string(), tex);
  const auto model = load_model(write("quad.obj", quad_obj("quad.mtl")));
  EXPECT_TRUE(model->warnings.empty());
  ASSERT_FALSE(model->materials.at(static_cast<std::size_t>(model->meshes.at(0).material)).texture.empty());
  // OBJ vt (0, 0) is the bottom-left; in the model, t = 0 is the top row: vertex 0 has t = 1.
  const auto& mesh = model->meshes.at(0);
  bool found = false;
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
    if (mesh.positions[3 * v] == 0.0F && mesh.positions[3 * v + 1] == 0.0F) {
      EXPECT_FLOAT_EQ(mesh.uvs[2 * v + 1], 1.0F);
      found = true;
    }
  EXPECT_TRUE(found);
}

TEST(ModelLoading, ScaleAndUpAxis) {
  LoadOptions o;
  o.scale = 0.001;
  o.up_axis = UpAxis::kY;
  const auto model = load_model(write("tall.obj", "v 0 0 0\nv 1000 0 0\nv 0 500 0\nf 1 2 3\n"), o);
  EXPECT_NEAR(model->bounds.max().x(), 1.0, 1e-9);
  EXPECT_NEAR(model->bounds.max().z(), 0.5, 1e-9);  // file +y is up
  EXPECT_NEAR(model->bounds.sizes().y(), 0.0, 1e-9);
  o.scale = -1;
  EXPECT_THROW((void)load_model(scratch() / "tall.obj", o), ModelError);
}

TEST(ModelLoading, ThirdPartyModels) {
  const std::filesystem::path root = "/usr/share/assimp/models";
  if (!std::filesystem::exists(root)) GTEST_SKIP() << "assimp-testmodels not installed";
  for (const char* file : {"glTF2/BoxTextured-glTF/BoxTextured.gltf", "glTF2/BoxTextured-glTF-Binary/BoxTextured.glb",
                           "glTF2/BoxTextured-glTF-Embedded/BoxTextured.gltf", "Collada/duck.dae"}) {
    const auto model = load_model(root / file);
    bool textured = false;
    for (const auto& m : model->materials) textured = textured || !m.texture.empty();
    EXPECT_TRUE(textured) << file;
    EXPECT_TRUE(model->warnings.empty()) << file;
    EXPECT_FALSE(model->meshes.at(0).uvs.empty()) << file;
  }
}

TEST(ModelLoading, SeveralMeshesAndMaterialsInOneFile) {
  write("two.mtl", "newmtl red\nKd 1 0 0\nnewmtl blue\nKd 0 0 1\n");
  const auto model = load_model(write("two.obj",
                                      "mtllib two.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\no a\nusemtl red\nf 1 2 3\n"
                                      "o b\nusemtl blue\nf 1 2 4\n"));
  ASSERT_EQ(model->meshes.size(), 2U);
  const Material& m0 = model->materials.at(static_cast<std::size_t>(model->meshes[0].material));
  const Material& m1 = model->materials.at(static_cast<std::size_t>(model->meshes[1].material));
  EXPECT_NE(m0.diffuse, m1.diffuse);
}

TEST(ModelLoading, PlyLoads) {
  const auto model = load_model(write("tri.ply",
                                      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                                      "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
                                      "end_header\n0 0 0\n0.1 0 0\n0 0.2 0\n3 0 1 2\n"));
  EXPECT_NEAR(model->bounds.sizes().y(), 0.2, 1e-6);
  EXPECT_EQ(model->meshes.at(0).indices.size(), 3U);
}

TEST(ModelLoading, GeneratedAssetsLoadClean) {
  const auto catalog = test::read_catalog();
  ASSERT_FALSE(catalog.empty());
  for (const auto& e : catalog) {
    const auto model = load_model(test::asset_dir() / (e.name + ".obj"));
    EXPECT_TRUE(model->warnings.empty()) << e.name;
    EXPECT_LT((model->bounds.sizes() - e.size).norm(), 1e-4) << e.name;
    EXPECT_LT(model->bounds.center().norm(), 1e-4) << e.name;
  }
}

// The mesh limits are checked on the imported counts, before anything is copied.
TEST(ModelLoading, TooManyVerticesOrFacesAreRefused) {
  const auto file = write("limit_quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n");
  EXPECT_NO_THROW((void)load_model(file));
  LoadOptions few_vertices;
  few_vertices.max_vertices = 3;
  try {
    (void)load_model(file, few_vertices);
    FAIL() << "no error";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find(file.string() + ": 4 vertices: too many (at most 3)"), std::string::npos)
        << e.what();
  }
  LoadOptions few_faces;
  few_faces.max_triangles = 1;
  try {
    (void)load_model(file, few_faces);
    FAIL() << "no error";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("2 faces: too many (at most 1)"), std::string::npos) << e.what();
  }
  EXPECT_EQ(LoadOptions{}.max_vertices, 2'000'000U);
  EXPECT_EQ(LoadOptions{}.max_triangles, 2'000'000U);
}

// A texture embedded in a model file is held to the same limits as a texture file, from its
// header, before it is decoded (it went straight to the decoder).
TEST(ModelLoading, AHugeEmbeddedTextureIsRefusedBeforeDecoding) {
  // Three vertices, their uvs, the indices and a PNG header declaring 30000 x 30000 px.
  std::string bin(68, '\0');
  const float positions[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const float uvs[6] = {0, 0, 1, 0, 0, 1};
  const std::uint16_t indices[3] = {0, 1, 2};
  std::memcpy(bin.data(), positions, sizeof positions);
  std::memcpy(bin.data() + 36, uvs, sizeof uvs);
  std::memcpy(bin.data() + 60, indices, sizeof indices);
  const unsigned char png[33] = {0x89, 'P',  'N',  'G', 0x0D, 0x0A, 0x1A, 0x0A, 0, 0, 0, 13, 'I', 'H', 'D', 'R', 0,
                                 0,    0x75, 0x30, 0,   0,    0x75, 0x30, 8,    2, 0, 0, 0,  0,   0,   0,   0};
  bin.append(reinterpret_cast<const char*>(png), sizeof png);
  write("huge_embedded.bin", bin);
  const std::string gltf = R"({"asset": {"version": "2.0"},
  "buffers": [{"uri": "huge_embedded.bin", "byteLength": 101}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 24},
                  {"buffer": 0, "byteOffset": 60, "byteLength": 6}, {"buffer": 0, "byteOffset": 68, "byteLength": 33}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
                {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"},
                {"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"}],
  "images": [{"bufferView": 3, "mimeType": "image/png"}],
  "textures": [{"source": 0}],
  "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}],
  "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0})";
  expect_model_error(write("huge_embedded.gltf", gltf),
                     "embedded texture '*0': image of 30000 x 30000 px is over the limit");
}

// The cache reads a file once per key (canonical path and options): the same pointer back, and a
// texture shared by two keys of the same file is read once.
TEST(ModelCache, LoadsEachFileOnce) {
  write("cached.mtl", "newmtl m\nKd 1 1 1\nmap_Kd cached.png\n");
  cv::imwrite((scratch() / "cached.png").string(), cv::Mat(8, 8, CV_8UC3, cv::Scalar(0, 255, 0)));
  const auto file = write("cached.obj", quad_obj("cached.mtl"));
  ModelCache cache;
  const auto a = cache.load(file);
  const auto b = cache.load(scratch() / "." / ".." / "broken" / "cached.obj");  // another spelling
  EXPECT_EQ(a.get(), b.get());
  EXPECT_EQ(cache.model_loads(), 1U);
  EXPECT_EQ(cache.texture_loads(), 1U);
  LoadOptions scaled;
  scaled.scale = 0.5;
  const auto c = cache.load(file, scaled);
  EXPECT_NE(c.get(), a.get());
  EXPECT_FLOAT_EQ(static_cast<float>(c->bounds.sizes().x()), 0.5F);
  EXPECT_EQ(cache.model_loads(), 2U);
  EXPECT_EQ(cache.texture_loads(), 1U);  // the texture is the same file
  EXPECT_EQ(cache.load(file, scaled).get(), c.get());
  EXPECT_EQ(cache.model_loads(), 2U);
  // Errors are not cached: a missing file fails every time.
  EXPECT_THROW((void)cache.load(scratch() / "no_such_cached.obj"), ModelError);
  EXPECT_THROW((void)cache.load(scratch() / "no_such_cached.obj"), ModelError);
  EXPECT_EQ(cache.model_loads(), 2U);
}

}  // namespace
}  // namespace siftservo::sim

// Texture files: sizes read from the header without decoding, limits enforced before any decoder
// allocates, and stb_image used for TGA only.
namespace siftservo::sim {
namespace {

std::filesystem::path texture_scratch(const std::string& name) {
  const auto dir = std::filesystem::path(SIFTSERVO_BINARY_DIR) / "test_output" / "textures";
  std::filesystem::create_directories(dir);
  return dir / name;
}

void write_bytes(const std::filesystem::path& file, const std::vector<unsigned char>& bytes) {
  std::ofstream out(file, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

TEST(TextureFiles, HeaderSizesMatchTheDecodedImages) {
  const cv::Mat image(37, 53, CV_8UC3, cv::Scalar(10, 200, 30));
  for (const char* ext : {".png", ".jpg", ".bmp"}) {
    const auto file = texture_scratch(std::string("small") + ext);
    ASSERT_TRUE(cv::imwrite(file.string(), image));
    const auto size = image_file_size(file);
    ASSERT_TRUE(size.has_value()) << ext;
    EXPECT_EQ(size->first, 53) << ext;
    EXPECT_EQ(size->second, 37) << ext;
    EXPECT_EQ(read_texture_file(file).size(), cv::Size(53, 37)) << ext;
  }
}

// TIFF and PBM/PGM/PPM (a user's images, not textures): the header's size is the one OpenCV's
// encoders wrote and its decoders read, for both byte orders and both integer types of TIFF.
TEST(TextureFiles, TiffAndNetpbmHeaderSizesMatchTheDecodedImages) {
  const cv::Mat colour(37, 53, CV_8UC3, cv::Scalar(10, 200, 30));
  cv::Mat grey;
  cv::cvtColor(colour, grey, cv::COLOR_BGR2GRAY);
  for (const char* ext : {".tif", ".ppm", ".pgm", ".pbm"}) {
    const auto file = texture_scratch(std::string("small") + ext);
    ASSERT_TRUE(cv::imwrite(file.string(), std::string(ext) == ".ppm" ? colour : grey)) << ext;
    EXPECT_EQ(image_file_size(file), (std::pair<long long, long long>{53, 37})) << ext;
    EXPECT_EQ(cv::imread(file.string()).size(), cv::Size(53, 37)) << ext;
    // Not a texture format.
    std::string problem;
    EXPECT_TRUE(read_texture_file(file, &problem).empty()) << ext;
    EXPECT_NE(problem.find("not a PNG, JPEG, BMP or TGA image"), std::string::npos) << problem;
  }
  // Hand-made headers: comments and odd white space in a PGM; TIFF in both byte orders with
  // SHORT and LONG sizes (ImageLength before ImageWidth, another tag first).
  const auto file = texture_scratch("header");
  const auto size_of = [&](const std::vector<unsigned char>& bytes) {
    write_bytes(file, bytes);
    return image_file_size(file);
  };
  const auto text = [](const std::string& t) { return std::vector<unsigned char>(t.begin(), t.end()); };
  using Size = std::optional<std::pair<long long, long long>>;
  EXPECT_EQ(size_of(text("P5\n# made by hand\n 640\t# width\r\n480\n255\n")), (Size{{640, 480}}));
  EXPECT_EQ(size_of(text("P1 3 2 0 1 0 1 0 1")), (Size{{3, 2}}));
  EXPECT_EQ(size_of(text("P6\n30000 30000\n255\n")), (Size{{30000, 30000}}));
  EXPECT_EQ(size_of(text("P5\n640\n")), Size{});                   // no height
  EXPECT_EQ(size_of(text("P5 999999999999999 1 255\n")), Size{});  // no size
  EXPECT_EQ(size_of(text("P7\nWIDTH 4\nHEIGHT 4\n")), Size{});     // PAM: not read
  EXPECT_EQ(size_of(text("P5x 4 4 255\n")), Size{});
  const auto tiff = [](bool little, int type, std::uint32_t w, std::uint32_t h) {
    std::vector<unsigned char> b = little ? std::vector<unsigned char>{'I', 'I', 42, 0, 8, 0, 0, 0}
                                          : std::vector<unsigned char>{'M', 'M', 0, 42, 0, 0, 0, 8};
    const auto put = [&](std::uint32_t v, int bytes) {
      for (int k = 0; k < bytes; ++k) b.push_back(static_cast<unsigned char>(v >> (8 * (little ? k : bytes - 1 - k))));
    };
    put(3, 2);  // three entries
    const auto entry = [&](std::uint32_t tag, std::uint32_t value) {
      put(tag, 2);
      put(static_cast<std::uint32_t>(type), 2);
      put(1, 4);
      if (type == 3) {
        put(value, 2);
        put(0, 2);
      } else {
        put(value, 4);
      }
    };
    entry(254, 0);  // NewSubfileType
    entry(257, h);
    entry(256, w);
    put(0, 4);  // no next directory
    return b;
  };
  for (const bool little : {true, false}) {
    EXPECT_EQ(size_of(tiff(little, 3, 640, 480)), (Size{{640, 480}})) << little;
    EXPECT_EQ(size_of(tiff(little, 4, 30000, 70000)), (Size{{30000, 70000}})) << little;
    EXPECT_EQ(size_of(tiff(little, 5, 640, 480)), Size{}) << little;  // RATIONAL: no size
    std::vector<unsigned char> cut = tiff(little, 3, 640, 480);
    cut.erase(cut.end() - 10, cut.end());
    EXPECT_EQ(size_of(cut), Size{}) << little;  // the directory cut short
  }
}

TEST(TextureFiles, AHugeDeclaredSizeIsRefusedBeforeDecoding) {
  // A PNG whose header declares 30000 x 30000 px (it took 120 s and 3.2 GB to decode).
  std::vector<unsigned char> png{0x89, 'P',  'N',  'G', 0x0D, 0x0A, 0x1A, 0x0A, 0, 0, 0, 13, 'I', 'H', 'D', 'R', 0,
                                 0,    0x75, 0x30, 0,   0,    0x75, 0x30, 8,    2, 0, 0, 0,  0,   0,   0,   0};
  const auto file = texture_scratch("huge.png");
  write_bytes(file, png);
  try {
    (void)read_texture_file(file);
    ADD_FAILURE() << "accepted";
  } catch (const SimError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(file.string()), std::string::npos) << what;
    EXPECT_NE(what.find("30000 x 30000 px is over the limit"), std::string::npos) << what;
  }
}

/// A PNG whose IHDR declares w x h px, followed by an IDAT chunk of `garbage` bytes.
std::vector<unsigned char> png_declaring(std::uint32_t w, std::uint32_t h, std::size_t garbage) {
  std::vector<unsigned char> png{0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A, 0, 0, 0, 13, 'I', 'H', 'D', 'R'};
  for (const std::uint32_t v : {w, h})
    for (int shift = 24; shift >= 0; shift -= 8) png.push_back(static_cast<unsigned char>(v >> shift));
  png.insert(png.end(), {8, 2, 0, 0, 0, 0, 0, 0, 0});  // depth, colour type, ..., CRC
  for (int shift = 24; shift >= 0; shift -= 8) png.push_back(static_cast<unsigned char>(garbage >> shift));
  png.insert(png.end(), {'I', 'D', 'A', 'T'});
  for (std::size_t i = 0; i < garbage; ++i) png.push_back(static_cast<unsigned char>(i * 7919 % 256));
  return png;
}

// The 875 KB PNG of 30000 x 30000 px: its header alone refuses it, as a texture file, as a mesh's
// texture (naming the mesh and the texture) and through the cache.
TEST(TextureFiles, AHugePngIsRefusedByItsHeaderAlsoAsAMeshTexture) {
  const auto dir = texture_scratch("huge_mesh");
  std::filesystem::create_directories(dir);
  const auto png = dir / "huge.png";
  write_bytes(png, png_declaring(30000, 30000, 875 * 1000));
  EXPECT_EQ(image_file_size(png), (std::pair<long long, long long>{30000, 30000}));
  EXPECT_THROW((void)read_texture_file(png), SimError);
  std::ofstream(dir / "huge.mtl") << "newmtl m\nKd 1 1 1\nmap_Kd huge.png\n";
  std::ofstream(dir / "huge.obj") << "mtllib huge.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                                     "usemtl m\nf 1/1 2/2 3/3\n";
  const std::string expected = (dir / "huge.obj").string() + ": texture " + png.string() +
                               ": image of 30000 x 30000 px is over the limit (16384 px a side, 64 Mpx in all)";
  try {
    (void)load_model(dir / "huge.obj");
    ADD_FAILURE() << "accepted";
  } catch (const ModelError& e) {
    EXPECT_EQ(std::string(e.what()), expected);
  }
  ModelCache cache;
  try {
    (void)cache.load(dir / "huge.obj");
    ADD_FAILURE() << "accepted";
  } catch (const ModelError& e) {
    EXPECT_EQ(std::string(e.what()), expected);
  }
  EXPECT_THROW((void)cache.texture(png), SimError);
}

// Only PNG, JPEG, BMP (by their signature) and TGA (by its extension, with a header that is one)
// reach a decoder; anything else is unreadable, with the reason.
TEST(TextureFiles, OnlyCheckedPngJpegBmpAndTgaReachADecoder) {
  auto problem_of = [](const std::filesystem::path& file) {
    std::string problem;
    EXPECT_TRUE(read_texture_file(file, &problem).empty()) << file;
    return problem;
  };
  // A PPM that declares 30000 x 30000 px (OpenCV's PxM decoder would allocate 2.7 GB for it).
  const std::string ppm = "P6\n30000 30000\n255\n";
  for (const char* name : {"huge.ppm", "ppm_named.png"}) {
    const auto file = texture_scratch(name);
    write_bytes(file, std::vector<unsigned char>(ppm.begin(), ppm.end()));
    EXPECT_NE(problem_of(file).find("not a PNG, JPEG, BMP or TGA image (starts with \"P6\\n30000 300...\")"),
              std::string::npos)
        << problem_of(file);
  }
  // A .tga whose header is of no TGA type.
  const auto tga = texture_scratch("not_a.tga");
  write_bytes(tga, {0, 0, 77, 0, 0, 0, 0, 0, 0, 0, 0, 0, 4, 0, 3, 0, 24, 0, 1, 2, 3});
  EXPECT_EQ(problem_of(tga), "not a readable TGA image (its header is broken or cut short)");
  // A run-length TGA of 162 bytes that declares 4096 x 6144 px (stb_image would decode 25 Mpx
  // of made-up pixels from it), and an uncompressed one without its last pixel.
  std::vector<unsigned char> rle = {49, 0, 10, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 16, 0, 24, 32, 0x81};
  rle.resize(162, 0x81);
  const auto bomb = texture_scratch("bomb.tga");
  write_bytes(bomb, rle);
  EXPECT_EQ(problem_of(bomb), "TGA image of 4096 x 6144 px cut short (162 bytes, at least 983107 needed)");
  std::vector<unsigned char> raw = {0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 2, 0, 2, 0, 24, 0};
  raw.resize(18 + 3 * 4, 200);
  const auto whole = texture_scratch("whole.tga");
  write_bytes(whole, raw);
  EXPECT_EQ(read_texture_file(whole).size(), cv::Size(2, 2));
  raw.pop_back();
  const auto cut = texture_scratch("cut.tga");
  write_bytes(cut, raw);
  EXPECT_EQ(problem_of(cut), "TGA image of 2 x 2 px cut short (29 bytes, at least 30 needed)");
  // Run-length data long enough for the least size but ending early: the packets are walked.
  // 16 x 16 px of 24 bits in raw packets of 1 px (4 bytes each) need 1024 bytes; 100 px given.
  std::vector<unsigned char> short_rle = {0, 0, 10, 0, 0, 0, 0, 0, 0, 0, 0, 0, 16, 0, 16, 0, 24, 0};
  for (int k = 0; k < 100; ++k) short_rle.insert(short_rle.end(), {0x00, 10, 20, 30});
  short_rle.resize(18 + 8 + 400, 0x00);  // still above the least size (two 128-px runs: 8 bytes)
  const auto rle_cut = texture_scratch("rle_cut.tga");
  write_bytes(rle_cut, short_rle);
  EXPECT_NE(problem_of(rle_cut).find("TGA image of 16 x 16 px cut short (its run-length data ends"), std::string::npos)
      << problem_of(rle_cut);
  // The same stream completed decodes.
  std::vector<unsigned char> whole_rle(short_rle.begin(), short_rle.begin() + 18);
  for (int k = 0; k < 256; ++k) whole_rle.insert(whole_rle.end(), {0x00, 10, 20, 30});
  const auto rle_whole = texture_scratch("rle_whole.tga");
  write_bytes(rle_whole, whole_rle);
  EXPECT_EQ(read_texture_file(rle_whole).size(), cv::Size(16, 16));
  // A JPEG without a frame header, a PNG without its IHDR.
  const auto jpeg = texture_scratch("no_frame.jpg");
  write_bytes(jpeg, {0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x04, 0x00, 0x00, 0xFF, 0xD9, 0, 0, 0});
  EXPECT_EQ(problem_of(jpeg), "not a readable JPEG image (its header is broken or cut short)");
  const auto png = texture_scratch("no_ihdr.png");
  write_bytes(png,
              {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A, 0, 0, 0, 13, 'I', 'D', 'A', 'T', 0, 0, 0, 4, 0, 0, 0, 4});
  EXPECT_EQ(problem_of(png), "not a readable PNG image (its header is broken or cut short)");
  EXPECT_EQ(problem_of(texture_scratch("no_such_texture.png")), "file not found");
  // Textures named by a mesh: the warning says why.
  const auto dir = texture_scratch("why");
  std::filesystem::create_directories(dir);
  write_bytes(dir / "t.png", {'G', 'I', 'F', '8', '9', 'a', 1, 0, 1, 0});
  std::ofstream(dir / "why.mtl") << "newmtl m\nKd 1 1 1\nmap_Kd t.png\n";
  std::ofstream(dir / "why.obj") << "mtllib why.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                                    "usemtl m\nf 1/1 2/2 3/3\n";
  const auto model = load_model(dir / "why.obj");
  ASSERT_EQ(model->warnings.size(), 1U);
  EXPECT_NE(model->warnings[0].find("texture 't.png' is missing or unreadable (not a PNG, JPEG, BMP or TGA image "
                                    "(starts with \"GIF89a\\x01\\x00\\x01\\x00\"))"),
            std::string::npos)
      << model->warnings[0];
  EXPECT_EQ(model->materials.at(static_cast<std::size_t>(model->meshes.at(0).material)).texture_problem,
            "not a PNG, JPEG, BMP or TGA image (starts with \"GIF89a\\x01\\x00\\x01\\x00\")");
}

// A .tga of 13 bytes that starts like a PGM (fuzz_texture's finding): read as TGA only, its header
// is cut short; the JPEG-like one of 9 bytes too (the TGA path reads 18 bytes of header).
TEST(TextureFiles, AShortTgaIsCutShortWhateverItStartsWith) {
  for (const std::vector<unsigned char>& bytes :
       {std::vector<unsigned char>{'P', '5', '\n', '5', '5', '\n', '5', '\f', 0, 0, 0, '\n', 0},
        std::vector<unsigned char>{0xFF, 0xD8, 0xFF - 1, 0xC0, 0, 17, 8, 0, 4}}) {
    const auto file = texture_scratch("short.tga");
    write_bytes(file, bytes);
    std::string problem;
    EXPECT_TRUE(read_texture_file(file, &problem).empty());
    EXPECT_EQ(problem, "not a readable TGA image (its header is broken or cut short)");
  }
}

TEST(TextureFiles, ACorruptJpegIsUnreadableAndATgaIsReadByStb) {
  std::vector<unsigned char> jpeg{0xFF, 0xD8, 0xFF, 0xC4, 0x00, 0x05, 0xFF, 0xFF, 0xFF};
  for (int i = 0; i < 300; ++i) jpeg.push_back(static_cast<unsigned char>(i * 37));
  const auto bad = texture_scratch("corrupt.jpg");
  write_bytes(bad, jpeg);
  // Its header has no frame: refused before OpenCV, and never handed to stb_image.
  std::string problem;
  EXPECT_TRUE(read_texture_file(bad, &problem).empty());
  EXPECT_EQ(problem, "not a readable JPEG image (its header is broken or cut short)");
  // One whose header is fine but whose data OpenCV cannot decode: OpenCV's refusal stands.
  std::vector<unsigned char> broken{0xFF, 0xD8, 0xFF, 0xC0, 0x00, 0x11, 0x08, 0x00, 0x10, 0x00, 0x10, 0x03,
                                    0x01, 0x22, 0x00, 0x02, 0x11, 0x01, 0x03, 0x11, 0x01, 0xFF, 0xDA};
  for (int i = 0; i < 300; ++i) broken.push_back(static_cast<unsigned char>(i * 53));
  const auto broken_file = texture_scratch("broken_data.jpg");
  write_bytes(broken_file, broken);
  EXPECT_TRUE(read_texture_file(broken_file, &problem).empty());
  EXPECT_EQ(problem, "the JPEG decoder could not read it");
  // An uncompressed 24-bit TGA of 4 x 3 px.
  std::vector<unsigned char> tga{0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 4, 0, 3, 0, 24, 0};
  for (int i = 0; i < 12; ++i) tga.insert(tga.end(), {20, 40, 60});
  const auto file = texture_scratch("tiny.tga");
  write_bytes(file, tga);
  const cv::Mat t = read_texture_file(file);
  EXPECT_EQ(t.size(), cv::Size(4, 3));
  EXPECT_EQ(image_file_size(file), (std::pair<long long, long long>{4, 3}));
}

}  // namespace
}  // namespace siftservo::sim
