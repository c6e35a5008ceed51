// Untrusted input files through the real commands: a mesh on which the importer crashes, aborts,
// spins or allocates without end, and a texture whose header declares a huge image, are bad input
// (exit status 2) with a message naming the file and the problem; nothing is written. No
// rendering: the scenes fail while they load.
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "command.hpp"

namespace siftservo::test {
namespace {

struct HostileMesh {
  const char* file;     ///< under tests/data/hostile
  const char* problem;  ///< what the message says after "FILE: "
  /// The importer's limits made short for the test (the defaults are 20 s and 2048 MiB): the
  /// spinning reader stopped at 1 s, the runaway allocation at 128 MiB with time to reach it on
  /// a loaded machine.
  const char* limits = "SIFTSERVO_IMPORT_TIMEOUT_S=1 SIFTSERVO_IMPORT_MEMORY_MIB=128 ";
  const char* or_problem = nullptr;  ///< another message that is right too
};

#if defined(__SANITIZE_ADDRESS__)
// Under AddressSanitizer (scripts/run-sanitizers) the runtime's allocator may end the child itself
// when it reaches the memory limit, with status 1, before the guard sees an out-of-memory end.
constexpr const char* kOutOfMemoryUnderAsan = "the mesh importer failed: it exited with status 1";
#else
constexpr const char* kOutOfMemoryUnderAsan = nullptr;
#endif

/// The output says `where` (ending in the mesh file's name), ": " and the mesh's problem.
bool names_problem(const std::string& output, const std::string& where, const HostileMesh& h) {
  return contains(output, where + ": " + h.problem) ||
         (h.or_problem != nullptr && contains(output, where + ": " + h.or_problem));
}

const std::vector<HostileMesh>& hostile_meshes() {
  static const std::vector<HostileMesh> list{
      {"mtl_without_newmtl.obj", "the mesh importer crashed (signal 11: SIGSEGV)"},
      {"negative_face_count.ply", "the mesh importer crashed (signal 6: SIGABRT)"},
      {"accessor_without_component_type.glb", "the mesh importer crashed (signal 11: SIGSEGV)"},
      {"no_end_header.ply", "the mesh importer did not finish within 1 s"},
      {"text_in_p.dae", "the mesh importer ran out of its memory limit (128 MiB)",
       "SIFTSERVO_IMPORT_TIMEOUT_S=60 SIFTSERVO_IMPORT_MEMORY_MIB=128 ", kOutOfMemoryUnderAsan},
  };
  return list;
}

TEST(Untrusted, HostileMeshesAreBadInputOfRender) {
  const auto dir = output_dir("untrusted_render");
  std::filesystem::create_directories(dir);
  for (const HostileMesh& h : hostile_meshes()) {
    const std::filesystem::path mesh = source("tests/data/hostile") / h.file;
    const auto scene = dir / (std::string(h.file) + ".yaml");
    std::ofstream(scene) << "objects:\n  - name: thing\n    mesh: " << mesh.string() << "\n";
    const auto out = dir / (std::string(h.file) + ".png");
    const auto [status, output] =
        shell(std::string(h.limits) + SIFTSERVO_EXE + " render " + scene.string() + " --out " + out.string());
    EXPECT_EQ(status, 2) << output;
    EXPECT_TRUE(names_problem(output, scene.string() + ":3:11: objects[0]: " + mesh.string(), h)) << output;
    EXPECT_FALSE(std::filesystem::exists(out)) << out;
  }
}

TEST(Untrusted, HostileMeshesAreBadInputOfRun) {
  const auto dir = output_dir("untrusted_run");
  std::filesystem::create_directories(dir);
  for (const HostileMesh& h : hostile_meshes()) {
    const std::filesystem::path mesh = source("tests/data/hostile") / h.file;
    const auto scenario = dir / (std::string(h.file) + ".yaml");
    std::ofstream(scenario) << "objects:\n  - {name: thing, mesh: " << mesh.string()
                            << "}\nepisode:\n  targets: [thing]\n";
    const auto out = dir / (std::string(h.file) + "_out");
    const auto [status, output] =
        shell(std::string(h.limits) + SIFTSERVO_EXE + " run " + scenario.string() + " --out " + out.string());
    EXPECT_EQ(status, 2) << output;
    EXPECT_TRUE(names_problem(output, mesh.string(), h)) << output;
    EXPECT_FALSE(std::filesystem::exists(out / "summary.json")) << out;
  }
}

// A texture file of 875 KB whose PNG header declares 30000 x 30000 px: refused by its header,
// naming the mesh and the texture (decoding it took 120 s and 3.2 GB).
TEST(Untrusted, AHugeTextureOfAMeshIsBadInput) {
  const auto dir = output_dir("untrusted_texture");
  std::filesystem::create_directories(dir);
  std::vector<unsigned char> png{0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A, 0,    0,    0,   13,  'I', 'H',
                                 'D',  'R', 0,   0,   0x75, 0x30, 0,    0,    0x75, 0x30, 8,   2,   0,   0,
                                 0,    0,   0,   0,   0,    0,    0x0D, 0x59, 0xD8, 'I',  'D', 'A', 'T'};
  png.resize(png.size() + 875 * 1000, 0x5A);
  std::ofstream(dir / "huge.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  std::ofstream(dir / "plate.mtl") << "newmtl painted\nKd 1 1 1\nmap_Kd huge.png\n";
  std::ofstream(dir / "plate.obj") << "mtllib plate.mtl\nv 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                                      "usemtl painted\nf 1/1 2/2 3/3\n";
  // With a fallback colour too: the limit is not a missing texture.
  std::ofstream(dir / "scene.yaml") << "objects:\n  - {name: plate, mesh: plate.obj, texture_fallback: 0.5}\n";
  const auto [status, output] =
      siftservo("render " + (dir / "scene.yaml").string() + " --out " + (dir / "a.png").string());
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, (dir / "plate.obj").string() + ": texture " + (dir / "huge.png").string() +
                                   ": image of 30000 x 30000 px is over the limit"))
      << output;
  EXPECT_FALSE(std::filesystem::exists(dir / "a.png"));
}

// A FIFO or a device where a command expects a file is bad input at once (an open of a FIFO
// would wait for ever, a device would be read without end).
TEST(Untrusted, FifosAndDevicesAreNotReadAsInputFiles) {
  const auto dir = output_dir("untrusted_special");
  std::filesystem::create_directories(dir);
  const auto fifo = dir / "scenario.yaml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string exe = std::string("timeout 20 ") + SIFTSERVO_EXE;
  for (const std::string& input : {fifo.string(), std::string("/dev/zero")}) {
    const auto [status, output] = shell(exe + " run " + input + " --out " + (dir / "out").string());
    EXPECT_EQ(status, 2) << output;
    EXPECT_TRUE(contains(output, "scenario: " + input + ": is not a regular file")) << output;
  }
  const auto camera = scratch_file("untrusted_camera.yaml", "fx: 300\n");
  const auto [status, output] = shell(exe + " teach --image " + fifo.string() + " --camera " + camera.string() +
                                      " --z-ref 0.13 --out " + (dir / "models").string());
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, "--image: " + fifo.string() + ": is not a regular file")) << output;
  const auto [model_status, model_output] =
      shell(exe + " servo --model " + fifo.string() + " --images " + dir.string() + " --out " + (dir / "s").string());
  EXPECT_EQ(model_status, 2) << model_output;
  EXPECT_TRUE(contains(model_output, "--model: " + fifo.string() + ": is not a regular file")) << model_output;
  EXPECT_TRUE(std::filesystem::is_fifo(fifo));
  // A number too long for a camera is tried as a file (it was a bare std::stoi out of range).
  const auto [images_status, images_output] =
      shell(exe + " servo --model " + source("tests/data/four_features.model").string() +
            " --images 99999999999999999999 --out " + (dir / "s").string());
  EXPECT_EQ(images_status, 2) << images_output;
  EXPECT_TRUE(contains(images_output, "--images: cannot open '99999999999999999999' (not a folder of images"))
      << images_output;
}

// `teach --image --name` names a file inside --out: absolute names, '..' and hidden or empty
// names are refused before any work, and nothing is written outside the folder.
TEST(Untrusted, TeachImageNameStaysInsideTheOutputFolder) {
  const auto dir = output_dir("untrusted_name");
  std::filesystem::create_directories(dir);
  const auto image = scratch_file("untrusted_name_image.png", "not read: the name is checked first");
  const auto camera = scratch_file("untrusted_name_camera.yaml", "fx: 300\n");
  const auto out = dir / "models";
  for (const std::string& name :
       {(dir / "escaped").string(), std::string("../../escaped"), std::string("a/b"), std::string(".hidden")}) {
    const auto [status, output] =
        shell(std::string(SIFTSERVO_EXE) + " teach --image " + image.string() + " --camera " + camera.string() +
              " --z-ref 0.13 --out " + out.string() + " --name '" + name + "'");
    EXPECT_EQ(status, 2) << name << ": " << output;
    EXPECT_TRUE(contains(output, "--name: '" + name + "' is not a file name")) << output;
  }
  const auto [status, output] = shell(std::string(SIFTSERVO_EXE) + " teach --image " + image.string() + " --camera " +
                                      camera.string() + " --z-ref 0.13 --out " + out.string() + " --name ''");
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, "--name: '' is not a file name")) << output;
  EXPECT_FALSE(std::filesystem::exists(dir / "escaped.model"));
  EXPECT_FALSE(std::filesystem::exists(dir.parent_path().parent_path() / "escaped.model"));
  EXPECT_FALSE(std::filesystem::exists(out / ".model"));
}

// An image without texture teaches nothing: exit 1 with the reason, and no model of 0 features
// is written for `servo` to refuse later.
TEST(Untrusted, ATexturelessImageWritesNoModel) {
  const auto dir = output_dir("untrusted_black");
  std::filesystem::create_directories(dir);
  const auto image = dir / "black.pgm";
  std::ofstream(image, std::ios::binary) << "P5\n320 240\n255\n" << std::string(320 * 240, '\0');
  const auto camera = scratch_file("untrusted_black_camera.yaml", "fx: 300\n");
  const auto [status, output] = shell(std::string(SIFTSERVO_EXE) + " teach --image " + image.string() + " --camera " +
                                      camera.string() + " --z-ref 0.13 --out " + (dir / "models").string());
  EXPECT_EQ(status, 1) << output;
  EXPECT_TRUE(contains(output, "teach black failed: no feature was verified")) << output;
  EXPECT_FALSE(std::filesystem::exists(dir / "models" / "black.model"));
}

// Camera files are checked before OpenCV parses them (a file nested 200,000 levels deep crashed
// its recursive parser) and their values where they enter: numbers that are numbers, finite, a
// principal point inside the image, a stated size that is the image's, a camera_matrix declared
// 3x3 before it is allocated.
TEST(Untrusted, CameraFilesAreCheckedBeforeAndAfterTheyAreParsed) {
  const auto image = std::filesystem::path(SIFTSERVO_BINARY_DIR) / "assets" / "tea_box.png";
  ASSERT_TRUE(std::filesystem::is_regular_file(image));
  const auto out = output_dir("untrusted_camera") / "models";
  const std::string deep = "fx: " + std::string(200000, '[') + "300" + std::string(200000, ']') + "\n";
  const std::vector<std::pair<std::string, std::string>> cases{
      {deep, "nested more than 32 levels deep; not a camera file"},
      {"fx: [300]\n", "fx: expected a number"},
      {"fx: .inf\n", "fx: not finite"},
      {"fx: 300\ncx: .nan\n", "cx: not finite"},
      {"fx: 300\ncx: -400\n", "is outside the"},
      {"fx: 300\nwidth: 10\n", "width 10"},
      {"fx: 300\nfy: 310\n", "square pixels required"},
      {"fx: 300\nfx: 200\n", "key 'fx' given twice (line 2)"},
      {"camera_matrix: !!opencv-matrix\n  rows: 100000\n  cols: 100000\n  dt: d\n  data: [1]\n",
       "camera_matrix is not 3x3"},
  };
  int k = 0;
  for (const auto& [text, problem] : cases) {
    const auto camera = scratch_file("untrusted_camera_" + std::to_string(k++) + ".yaml", text);
    const auto [status, output] = shell(std::string(SIFTSERVO_EXE) + " teach --image " + image.string() + " --camera " +
                                        camera.string() + " --z-ref 0.13 --out " + out.string());
    EXPECT_EQ(status, 2) << problem << ": " << output;
    EXPECT_TRUE(contains(output, "--camera: " + camera.string() + ": ")) << output;
    EXPECT_TRUE(contains(output, problem)) << problem << ": " << output;
  }
  // Nothing written.
  EXPECT_TRUE(!std::filesystem::exists(out) || std::filesystem::is_empty(out));
}

// Work before refusal: a scenario file past 4 MiB is refused before the YAML parser reads it
// (100,000 objects took 52 s and 2.4 GB before "too many"); a camera of 16384 x 16384 px before
// any frame is rendered; a poses file of 300 views before any image is read; a FIFO given as an
// output file is left as it was and refused (the write would block).
TEST(Untrusted, ProhibitiveInputsAreRefusedBeforeTheWork) {
  const std::string exe = SIFTSERVO_EXE;
  {
    std::string big = "seed: 1\nobjects:\n";
    while (big.size() < (5U << 20U)) big += "  - {name: o, asset: tea_box, shape: box, pose: {xyz: [0, 0, 0]}}\n";
    const auto file = scratch_file("untrusted_big.yaml", big);
    const auto [status, output] =
        shell(exe + " run " + file.string() + " --out " + output_dir("untrusted_big").string());
    EXPECT_EQ(status, 2) << output;
    EXPECT_TRUE(contains(output, file.string() + ": ")) << output;
    EXPECT_TRUE(contains(output, "larger than 4 MiB; not a scenario file")) << output;
  }
  {
    const auto file = scratch_file("untrusted_camera_size.yaml",
                                   "seed: 1\ntable: {asset: table, top_height: 0.75}\n"
                                   "camera: {fx: 300, width: 16384, height: 16384}\n");
    const auto [status, output] =
        shell(exe + " render " + file.string() + " --out " + (output_dir("untrusted_camera_size") / "f.png").string());
    EXPECT_EQ(status, 2) << output;
    EXPECT_TRUE(contains(output, "camera: 16384 x 16384 px: too many pixels (at most 16 Mpx")) << output;
  }
  {
    // Settling of 600 s at a time step of 1e-5 s: 60 million physics steps before the first frame.
    const auto file =
        scratch_file("untrusted_settle.yaml",
                     "seed: 1\nphysics: {time_step: 0.00001, settle_time: 600}\n"
                     "table: {asset: table, top_height: 0.75}\ncamera: {fx: 300, width: 320, height: 240}\n");
    auto [status, output] =
        shell(exe + " render " + file.string() + " --out " + (output_dir("untrusted_settle") / "f.png").string());
    EXPECT_EQ(status, 2) << output;
    EXPECT_TRUE(contains(output, file.string() + ":2:")) << output;
    EXPECT_TRUE(contains(output,
                         "physics.settle_time: 600 s at a time step of 1e-05 s is 60000000 physics steps "
                         "(at most 2e+06)"))
        << output;
    const auto fine = scratch_file("untrusted_time.yaml",
                                   "seed: 1\nphysics: {time_step: 0.0001}\n"
                                   "table: {asset: table, top_height: 0.75}\n"
                                   "camera: {fx: 300, width: 320, height: 240}\n");
    std::tie(status, output) = shell(exe + " render " + fine.string() + " --time 3600 --out " +
                                     (output_dir("untrusted_time") / "f.png").string());
    EXPECT_EQ(status, 2) << output;
    EXPECT_TRUE(contains(output, "physics steps (at most 2000000)")) << output;
  }
  {
    std::string poses;
    for (int i = 0; i < 300; ++i) poses += "view.png 0 0 0 0 0 0\n";
    const auto file = scratch_file("untrusted_poses.txt", poses);
    const auto image = std::filesystem::path(SIFTSERVO_BINARY_DIR) / "assets" / "tea_box.png";
    const auto camera = scratch_file("untrusted_poses_camera.yaml", "fx: 300\n");
    const auto [status, output] = shell(exe + " teach --image " + image.string() + " --camera " + camera.string() +
                                        " --z-ref 0.13 --views " + file.parent_path().string() + " --poses " +
                                        file.string() + " --out " + output_dir("untrusted_poses").string());
    EXPECT_EQ(status, 2) << output;
    EXPECT_TRUE(contains(output, file.string() + ":257: more than 256 verification views")) << output;
  }
  {
    const auto dir = output_dir("untrusted_fifo_out");
    std::filesystem::create_directories(dir);
    const auto fifo = dir / "frame.png";
    std::filesystem::remove(fifo);
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    const auto [status, output] =
        shell(exe + " render " + source("scenarios/paper_experiment.yaml").string() + " --out " + fifo.string());
    EXPECT_NE(status, 0) << output;
    EXPECT_TRUE(contains(output, fifo.string() + ": is a FIFO, not a file (the write would block)")) << output;
    EXPECT_TRUE(std::filesystem::is_fifo(fifo));
    std::filesystem::remove(fifo);
  }
}

}  // namespace
}  // namespace siftservo::test
