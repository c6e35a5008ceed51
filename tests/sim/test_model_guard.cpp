// The guarded mesh import: files on which assimp crashes, aborts, spins or allocates without end
// are errors naming the file (through load_model and the cache); the guarded import gives the same
// model bit for bit as the in-process one; the result format from the child is checked.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <string>
#include <vector>

#include "siftservo/sim/mesh.hpp"
#include "siftservo/sim/model_import.hpp"
#include "sim_test_support.hpp"

namespace siftservo::sim {
namespace {

const std::filesystem::path kHostile = std::filesystem::path(SIFTSERVO_SOURCE_DIR) / "tests" / "data" / "hostile";

/// The message of the ModelError that loading `file` throws ("" when it loads), through
/// load_model and through a cache (whose count must not move).
std::string load_error(const std::filesystem::path& file, const LoadOptions& options = {}) {
  std::string direct;
  try {
    (void)load_model(file, options);
  } catch (const ModelError& e) {
    direct = e.what();
  }
  ModelCache cache;
  std::string cached;
  try {
    (void)cache.load(file, options);
  } catch (const ModelError& e) {
    cached = e.what();
  }
  EXPECT_EQ(cached, direct);
  EXPECT_EQ(cache.model_loads(), direct.empty() ? 1U : 0U);
  return direct;
}

void expect_error(const std::filesystem::path& file, const std::string& problem, const LoadOptions& options = {}) {
  const std::string what = load_error(file, options);
  EXPECT_EQ(what.rfind(file.string() + ": ", 0), 0U) << what;
  EXPECT_NE(what.find(problem), std::string::npos) << what;
}

// assimp's MTL reader dereferences the current material before any `newmtl`.
TEST(ModelGuard, AnMtlWithoutNewmtlCrashesTheImporterNotTheProcess) {
  expect_error(kHostile / "mtl_without_newmtl.obj", "the mesh importer crashed (signal 11: SIGSEGV)");
}

// A GLB accessor whose "componentType" key is misspelt: assimp's glTF 2 reader compares a string
// it never got (SIGSEGV in strcmp; found by fuzz_mesh_gltf).
TEST(ModelGuard, AGlbAccessorWithoutItsComponentTypeCrashesTheImporterNotTheProcess) {
  expect_error(kHostile / "accessor_without_component_type.glb", "the mesh importer crashed (signal 11: SIGSEGV)");
}

// A face with -1 indices: assimp's triangulation asserts (abort).
TEST(ModelGuard, APlyFaceOfNegativeCountAbortsTheImporterNotTheProcess) {
  expect_error(kHostile / "negative_face_count.ply", "the mesh importer crashed (signal 6: SIGABRT)");
}

// A PLY header without end_header: assimp's reader never returns.
TEST(ModelGuard, APlyWithoutEndHeaderIsStoppedAtTheTimeout) {
  LoadOptions options;
  options.import_timeout_s = 0.5;
  const auto start = std::chrono::steady_clock::now();
  expect_error(kHostile / "no_end_header.ply", "the mesh importer did not finish within 0.5 s", options);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(took, 4.0);  // two loads of 0.5 s each
}

// Text inside a Collada <p>: assimp's reader allocates until memory runs out.
TEST(ModelGuard, ColladaTextInsideAnIndexListRunsOutOfTheMemoryLimit) {
  LoadOptions options;
  options.import_memory_mib = 128;
  expect_error(kHostile / "text_in_p.dae", "the mesh importer ran out of its memory limit (128 MiB)", options);
}

TEST(ModelGuard, TheLimitsComeFromTheLoadOrTheEnvironment) {
  ::setenv("SIFTSERVO_IMPORT_TIMEOUT_S", "0.25", 1);
  expect_error(kHostile / "no_end_header.ply", "did not finish within 0.25 s");
  ::setenv("SIFTSERVO_IMPORT_TIMEOUT_S", "soon", 1);
  expect_error(kHostile / "no_end_header.ply", "SIFTSERVO_IMPORT_TIMEOUT_S must be a number of seconds");
  ::unsetenv("SIFTSERVO_IMPORT_TIMEOUT_S");
  ::setenv("SIFTSERVO_IMPORT_MEMORY_MIB", "100", 1);
  expect_error(kHostile / "text_in_p.dae", "ran out of its memory limit (100 MiB)");
  ::unsetenv("SIFTSERVO_IMPORT_MEMORY_MIB");
  EXPECT_EQ(LoadOptions{}.import_mode, ImportMode::kGuarded);
  EXPECT_DOUBLE_EQ(kDefaultImportTimeout, 20.0);
  EXPECT_EQ(kDefaultImportMemoryMiB, 2048U);
}

/// Every field of two models but their ids, bit for bit.
void expect_same_model(const Model& a, const Model& b, const std::string& name) {
  SCOPED_TRACE(name);
  EXPECT_EQ(a.source, b.source);
  EXPECT_EQ(a.warnings, b.warnings);
  EXPECT_EQ(a.bounds.min(), b.bounds.min());
  EXPECT_EQ(a.bounds.max(), b.bounds.max());
  ASSERT_EQ(a.meshes.size(), b.meshes.size());
  auto same_bytes = [](const auto& x, const auto& y) {
    return x.size() == y.size() && (x.empty() || std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0);
  };
  for (std::size_t i = 0; i < a.meshes.size(); ++i) {
    EXPECT_EQ(a.meshes[i].name, b.meshes[i].name);
    EXPECT_EQ(a.meshes[i].material, b.meshes[i].material);
    EXPECT_TRUE(same_bytes(a.meshes[i].positions, b.meshes[i].positions));
    EXPECT_TRUE(same_bytes(a.meshes[i].normals, b.meshes[i].normals));
    EXPECT_TRUE(same_bytes(a.meshes[i].uvs, b.meshes[i].uvs));
    EXPECT_TRUE(same_bytes(a.meshes[i].indices, b.meshes[i].indices));
  }
  ASSERT_EQ(a.materials.size(), b.materials.size());
  for (std::size_t i = 0; i < a.materials.size(); ++i) {
    const Material& x = a.materials[i];
    const Material& y = b.materials[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.diffuse, y.diffuse);
    EXPECT_EQ(x.specular, y.specular);
    EXPECT_EQ(x.shininess, y.shininess);
    EXPECT_EQ(x.texture_source, y.texture_source);
    EXPECT_EQ(x.texture_problem, y.texture_problem);
    ASSERT_EQ(x.texture.size(), y.texture.size());
    ASSERT_EQ(x.texture.type(), y.texture.type());
    if (!x.texture.empty()) {
      EXPECT_EQ(cv::norm(x.texture, y.texture, cv::NORM_INF), 0.0);
    }
  }
}

// The guard changes where the importer runs, not what it gives: the committed (generated) assets
// and the third-party models (OBJ, glTF, GLB with embedded textures, Collada with a TGA, PLY,
// STL) give the same models guarded and in this process.
TEST(ModelGuard, GuardedAndInProcessImportsGiveTheSameModel) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : test::read_catalog()) files.push_back(test::asset_dir() / (e.name + ".obj"));
  ASSERT_FALSE(files.empty());
  const std::filesystem::path root = "/usr/share/assimp/models";
  if (std::filesystem::exists(root)) {
    for (const char* f : {"glTF2/BoxTextured-glTF/BoxTextured.gltf", "glTF2/BoxTextured-glTF-Binary/BoxTextured.glb",
                          "glTF2/BoxTextured-glTF-Embedded/BoxTextured.gltf", "Collada/duck.dae", "PLY/cube.ply",
                          "STL/Spider_ascii.stl", "OBJ/spider.obj"})
      files.push_back(root / f);
  }
  LoadOptions in_process;
  in_process.import_mode = ImportMode::kInProcess;
  LoadOptions scaled = in_process;
  scaled.scale = 0.01;
  scaled.up_axis = UpAxis::kY;
  scaled.recentre = true;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const auto& file = files[i];
    expect_same_model(*load_model(file), *load_model(file, in_process), file.string());
    // The load options travel too (on a few of the files: each guarded load is a fork).
    if (i % 5 == 0) {
      LoadOptions scaled_guarded = scaled;
      scaled_guarded.import_mode = ImportMode::kGuarded;
      expect_same_model(*load_model(file, scaled_guarded), *load_model(file, scaled), file.string() + " scaled");
    }
  }
}

// The bytes from the child are untrusted too: every cut of a real result, a count over the bytes
// left or over the limits, a wrong tag and trailing bytes are errors, never a crash or a huge
// allocation.
TEST(ModelGuard, MalformedResultsFromTheImporterAreRefused) {
  const auto file = test::asset_dir() / "soup_can.obj";
  const std::string name = file.string();
  const std::string bytes = serialise_import(import_with_assimp(file, {}));
  const ImportedModel back = deserialise_import(bytes, name, {});
  ASSERT_EQ(back.model.meshes.size(), 1U);
  const auto material = static_cast<std::size_t>(back.model.meshes[0].material);
  EXPECT_EQ(back.textures.at(material).kind, TextureSource::Kind::kFile);
  EXPECT_EQ(back.textures.at(material).path, (test::asset_dir() / "soup_can.png").string());
  auto error = [&](const std::string& b, const LoadOptions& options = {}) -> std::string {
    try {
      (void)deserialise_import(b, name, options);
    } catch (const ModelError& e) {
      return e.what();
    }
    return "";
  };
  for (std::size_t cut = 0; cut < bytes.size(); cut += 1 + cut / 8)
    EXPECT_NE(error(bytes.substr(0, cut)).find("malformed result"), std::string::npos) << cut;
  EXPECT_NE(error(bytes + "x").find("bytes after the model"), std::string::npos);
  std::string tag = bytes;
  tag[8] = 'X';
  EXPECT_NE(error(tag).find("not the expected tag"), std::string::npos);
  // The material count (right after the tag and the kind) set to 2^40.
  std::string huge = bytes;
  const std::uint64_t many = 1ULL << 40;
  std::memcpy(huge.data() + 8 + 18 + 1, &many, sizeof many);
  EXPECT_NE(error(huge).find("materials"), std::string::npos) << error(huge);
  // The same model against a lower vertex limit.
  LoadOptions few;
  few.max_vertices = 10;
  EXPECT_NE(error(bytes, few).find("positions"), std::string::npos) << error(bytes, few);
  // An error message from the importer becomes the error, naming the file once.
  EXPECT_EQ(error(serialise_import_error(name + ": cannot be read: broken")), name + ": cannot be read: broken");
}

}  // namespace
}  // namespace siftservo::sim
