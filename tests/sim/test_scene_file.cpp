// Scene files: the examples load; errors name file, line and key; lights change over time.
#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <opencv2/imgcodecs.hpp>

#include "siftservo/sim/frame_io.hpp"
#include "siftservo/sim/scene_file.hpp"
#include "sim_test_support.hpp"

namespace siftservo::sim {
namespace {

const std::filesystem::path kScenarios = std::filesystem::path(SIFTSERVO_SOURCE_DIR) / "scenarios";

TEST(SceneFile, ExampleScenesLoad) {
  ModelCache cache;  // the two files share assets: each imported once
  for (const char* name : {"kitchen_table.yaml", "eye_in_hand_can.yaml"}) {
    const SceneDescription s = load_scene_file(kScenarios / name, {}, &cache);
    EXPECT_FALSE(s.world.objects.empty()) << name;
    EXPECT_NO_THROW(s.camera.validate());
  }
  const SceneDescription k = load_scene_file(kScenarios / "kitchen_table.yaml", {}, &cache);
  EXPECT_EQ(k.seed, 7U);
  EXPECT_EQ(k.world.objects.size(), 8U);
  EXPECT_EQ(k.world.occluders.size(), 1U);
  EXPECT_NEAR(k.world.time_step, 1.0 / 240.0, 1e-15);
  EXPECT_EQ(k.camera.width, 320);
  EXPECT_DOUBLE_EQ(k.camera.cx, 159.5);
}

// Objects set on the table stay put (the scene is physically at rest) and the world is
// deterministic: two builds give the same poses bit for bit.
TEST(SceneFile, KitchenTableSettlesAndIsDeterministic) {
  const SceneDescription s = load_scene_file(kScenarios / "kitchen_table.yaml");
  auto a = make_world(s);
  auto b = make_world(s);
  a->step(2.0);
  b->step(2.0);
  for (std::size_t i = 0; i < s.world.objects.size(); ++i) {
    const auto& o = s.world.objects[i];
    const Eigen::Isometry3d X = a->pose(o.name);
    EXPECT_LT((X.translation() - o.X_WO.translation()).norm(), 0.01) << o.name;
    const Eigen::Matrix4d A = X.matrix();
    const Eigen::Matrix4d B = b->pose(o.name).matrix();
    EXPECT_EQ(std::memcmp(A.data(), B.data(), sizeof(double) * 16), 0) << o.name;
  }
}

/// Parses `text` and expects an error mentioning each of `parts`.
void expect_scene_error(const std::string& text, const std::vector<std::string>& parts) {
  try {
    (void)parse_scene(text, "/scenes/test.yaml");
    FAIL() << "no error for:\n" << text;
  } catch (const SimError& e) {
    for (const auto& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

// Every value of a scene replaced by a node of another kind (a number, a list, a mapping, null):
// the reader either takes it or reports an error with the file, never a yaml-cpp exception
// without one (a list item given as a number once escaped as yaml-cpp's "operator[] call on a
// scalar" from keyframes: fuzz/corpus/scene/keyframe_scalar.yaml).
TEST(SceneFile, EveryValueOfAnotherKindIsAcceptedOrAnErrorWithTheFile) {
  const std::vector<std::string> lines{
      "seed: 3",
      "physics: {time_step: 0.004, settle_time: 0.1}",
      "table: {size: [1.0, 0.8, 0.05], top_height: 0.75}",
      "objects:",
      "  - {name: a, box: [0.05, 0.05, 0.05], mass: 0.1, on_table: true, pose: {xyz: [0, 0, 0], rpy_deg: [0, 0, 10]}}",
      "occluders:",
      "  - name: h",
      "    box: [0.1, 0.1, 0.1]",
      "    keyframes:",
      "      - {t: 0, xyz: [0.2, 0, 0.9]}",
      "      - {t: 1, xyz: [-0.2, 0, 0.9]}",
      "camera: {fx: 300, width: 64, height: 48, near: 0.01, far: 5}",
      "lights:",
      "  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}",
      "ambient: 0.35",
      "noise: {sigma: 1.0}",
  };
  const std::vector<std::string> others{"5", "[5]", "{z: 1}", "~", "'x'", "[[1, 2], {a: 1}]"};
  int mutated = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    // Every value position: after each ': ' and each '- ' (a list item).
    for (std::size_t at = 0; at < lines[i].size(); ++at) {
      const bool value = lines[i].compare(at, 2, ": ") == 0 || lines[i].compare(at, 2, "- ") == 0;
      if (!value) continue;
      const std::size_t start = at + 2;
      // The value ends at the next ',' or '}' at the same nesting depth, or the end of the line.
      int depth = 0;
      std::size_t end = start;
      for (; end < lines[i].size(); ++end) {
        const char c = lines[i][end];
        if (c == '[' || c == '{') ++depth;
        if (c == ']' || c == '}') {
          if (depth == 0) break;
          --depth;
        }
        if (c == ',' && depth == 0) break;
      }
      for (const std::string& other : others) {
        std::string text;
        for (std::size_t k = 0; k < lines.size(); ++k)
          text += (k == i ? lines[k].substr(0, start) + other + lines[k].substr(end) : lines[k]) + "\n";
        ++mutated;
        try {
          (void)parse_scene(text, "/scenes/test.yaml");
        } catch (const SimError& e) {
          EXPECT_NE(std::string(e.what()).find("/scenes/test.yaml"), std::string::npos) << e.what() << "\n" << text;
        } catch (const std::exception& e) {
          ADD_FAILURE() << "not a SimError: " << e.what() << "\nfor:\n" << text;
        }
      }
    }
  }
  EXPECT_GT(mutated, 200);
  expect_scene_error("occluders:\n  - name: h\n    box: [0.1, 0.1, 0.1]\n    keyframes:\n      - 6]}\n",
                     {"test.yaml:5:9", "occluders[0].keyframes[0]", "expected a mapping"});
}

TEST(SceneFile, ErrorsNameFileLineAndKey) {
  expect_scene_error("seed: 1\nobjects:\n  - name: a\n    asset: soup_can\n    mass: -2\n",
                     {"/scenes/test.yaml:5:", "objects[0].mass", "(got -2)"});
  expect_scene_error("objects:\n  - name: a\n    asset: soup_can\n    mas: 2\n",
                     {"test.yaml:4:", "objects[0].mas", "unknown key"});
  expect_scene_error("objects:\n  - name: a\n    asset: no_such_asset\n",
                     {"test.yaml:3:", "objects[0].asset", "no generated asset"});
  expect_scene_error("objects:\n  - name: a\n    mesh: missing.obj\n",
                     {"objects[0].mesh", "file not found", "/scenes/missing.obj"});
  expect_scene_error("camera:\n  fx: abc\n", {"test.yaml:2:", "camera.fx", "expected a number"});
  expect_scene_error("camera: {near: 2, far: 1}\n", {"camera.far"});
  expect_scene_error("camera: {width: 320.5}\n", {"camera.width", "whole number"});
  expect_scene_error("camera:\n  mount: {body: arm}\n", {"camera.mount.body", "no body named 'arm'"});
  expect_scene_error(
      "occluders:\n  - name: h\n    box: [0.1, 0.1, 0.1]\n    keyframes:\n      - {t: 1}\n      - {t: 0.5}\n",
      {"test.yaml:6:", "occluders[0].keyframes[1].t", "increase"});
  expect_scene_error("occluders:\n  - name: h\n    box: [0.1, 0.1]\n    keyframes: [{t: 0}]\n",
                     {"occluders[0].box", "3 numbers"});
  expect_scene_error("occluders:\n  - name: h\n    box: [0.1, 0.1, 0.1]\n    trigger: ''\n    keyframes: [{t: 0}]\n",
                     {"test.yaml:4:", "occluders[0].trigger", "must not be empty"});
  expect_scene_error("lights:\n  - {direction: [0, 0, 0]}\n", {"lights[0].direction", "zero"});
  expect_scene_error("objects: [\n", {"test.yaml:", "YAML syntax error"});
  expect_scene_error("objects:\n  - {name: a, asset: soup_can}\n  - {name: a, asset: soup_can}\n", {"used twice"});
  expect_scene_error("table: {size: [1, 1, -1]}\n", {"table.size"});
  expect_scene_error("colour_of_sky: blue\n", {"colour_of_sky", "unknown key"});
}

// camera.pixel_samples: 2 x 2 samples per pixel by default, 1 the pixel centre only (as
// before); a camera whose 2 x 2 samples would pass the 16 M limit falls back to 1 unless the file
// asks for more, which is an error at its line.
TEST(SceneFile, PixelSamplesDefaultToTwoAndAreChecked) {
  EXPECT_EQ(parse_scene("seed: 1\n", "/scenes/test.yaml").pixel_samples, 2);
  EXPECT_EQ(parse_scene("camera: {width: 640, height: 480}\n", "/scenes/test.yaml").pixel_samples, 2);
  EXPECT_EQ(parse_scene("camera: {pixel_samples: 1}\n", "/scenes/test.yaml").pixel_samples, 1);
  EXPECT_EQ(parse_scene("camera: {pixel_samples: 4}\n", "/scenes/test.yaml").pixel_samples, 4);
  EXPECT_EQ(parse_scene("camera: {width: 4096, height: 4096}\n", "/scenes/test.yaml").pixel_samples, 1);
  expect_scene_error("camera: {pixel_samples: 1.5}\n", {"test.yaml:1:", "camera.pixel_samples", "whole number"});
  expect_scene_error("camera: {pixel_samples: 5}\n", {"test.yaml:1:", "camera.pixel_samples", "must be in [1, 4]"});
  expect_scene_error("camera: {pixel_samples: 0}\n", {"camera.pixel_samples", "must be in [1, 4]"});
  expect_scene_error("camera:\n  width: 4096\n  height: 4096\n  pixel_samples: 2\n",
                     {"test.yaml:4:", "camera.pixel_samples", "2 x 2 samples of a 4096 x 4096 px camera are too many"});
  // Every frame of the scene carries it.
  const SceneDescription s = parse_scene("camera: {pixel_samples: 3}\n", "/scenes/test.yaml");
  const auto world = make_world(s);
  EXPECT_EQ(make_scene_view(s, *world).pixel_samples, 3);
}

/// A scene of `n` objects of the same asset in a row on the floor.
std::string many_objects(std::size_t n) {
  std::string text = "objects:\n";
  for (std::size_t i = 0; i < n; ++i)
    text += "  - {name: can" + std::to_string(i) + ", asset: soup_can, pose: {xyz: [" +
            std::to_string(0.1 * static_cast<double>(i)) + ", 0, 1]}}\n";
  return text;
}

// 50 objects of one asset: the mesh is read once (every object holds the same model) and the
// scene loads in a moment (it used to read the mesh and the texture once per object).
TEST(SceneFile, TheSameAssetIsLoadedOnce) {
  const auto start = std::chrono::steady_clock::now();
  const SceneDescription s = parse_scene(many_objects(50), "/scenes/many.yaml");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  ASSERT_EQ(s.world.objects.size(), 50U);
  for (const auto& o : s.world.objects) EXPECT_EQ(o.model.get(), s.world.objects[0].model.get()) << o.name;
  EXPECT_LT(seconds, 10.0);
}

// Limits (scenarios/README.md): counts of objects, occluders, lights and keyframes, keyframe times.
TEST(SceneFile, LimitsAreErrorsAtTheirLine) {
  EXPECT_NO_THROW((void)parse_scene(many_objects(kMaxSceneObjects), "/scenes/test.yaml"));
  expect_scene_error(many_objects(kMaxSceneObjects + 1),
                     {"/scenes/test.yaml:2:", "objects: 65 objects: too many (at most 64)"});
  std::string occluders = "occluders:\n";
  for (std::size_t i = 0; i <= kMaxSceneOccluders; ++i)
    occluders += "  - {name: o" + std::to_string(i) + ", box: [0.1, 0.1, 0.1], keyframes: [{t: 0}]}\n";
  expect_scene_error(occluders, {"test.yaml:2:", "occluders: 33 occluders: too many (at most 32)"});
  std::string lights = "lights:\n";
  for (std::size_t i = 0; i <= kMaxSceneLights; ++i) lights += "  - {intensity: 0.1}\n";
  expect_scene_error(lights, {"test.yaml:2:", "lights: 9 lights: too many (at most 8)"});
  std::string keyframes = "occluders:\n  - name: h\n    box: [0.1, 0.1, 0.1]\n    keyframes:\n";
  for (std::size_t i = 0; i <= kMaxKeyframes; ++i) keyframes += "      - {t: " + std::to_string(i) + "}\n";
  expect_scene_error(keyframes, {"test.yaml:5:", "occluders[0].keyframes: 1001 keyframes: too many (at most 1000)"});
  std::string light_keyframes = "lights:\n  - keyframes:\n";
  for (std::size_t i = 0; i <= kMaxKeyframes; ++i) light_keyframes += "      - {t: " + std::to_string(i) + "}\n";
  expect_scene_error(light_keyframes, {"test.yaml:3:", "lights[0].keyframes: 1001 keyframes: too many (at most 1000)"});
  expect_scene_error("occluders:\n  - name: h\n    box: [0.1, 0.1, 0.1]\n    keyframes: [{t: 0}, {t: 3601}]\n",
                     {"test.yaml:4:", "occluders[0].keyframes[1].t", "must be in [0, 3600] (got 3601)"});
  expect_scene_error("occluders:\n  - name: h\n    box: [0.1, 0.1, 0.1]\n    keyframes: [{t: -1}]\n",
                     {"occluders[0].keyframes[0].t", "must be in [0, 3600]"});
  // A time step so small that settling would run for days (1e-9 s: 5e8 steps for 0.5 s).
  expect_scene_error("physics: {time_step: 1e-9, settle_time: 0.5}\n",
                     {"test.yaml:1:", "physics.time_step", "must be in [1e-05, 0.1] (got 1e-09)"});
  expect_scene_error("lights:\n  - keyframes: [{t: 1e12}]\n",
                     {"test.yaml:2:", "lights[0].keyframes[0].t", "must be in [0, 3600]"});
  expect_scene_error("occluders:\n  - name: h\n    box: [0.1, 0.1, 0.1]\n    keyframes: [{t: .inf}]\n",
                     {"occluders[0].keyframes[0].t", "must be finite"});
}

TEST(SceneFile, OccluderTriggerIsRead) {
  const SceneDescription s = parse_scene(
      "occluders:\n  - name: bar\n    box: [0.1, 0.1, 0.1]\n    trigger: approach\n    keyframes: [{t: 0}, {t: 1}]\n"
      "  - name: clock\n    box: [0.1, 0.1, 0.1]\n    keyframes: [{t: 0}]\n",
      "/scenes/trigger.yaml");
  ASSERT_EQ(s.world.occluders.size(), 2U);
  EXPECT_EQ(s.world.occluders[0].trigger, "approach");
  EXPECT_TRUE(s.world.occluders[1].trigger.empty());
}

TEST(SceneFile, LightsChangeOverTime) {
  const SceneDescription s = parse_scene(
      "lights:\n  - direction: [0, 0, -1]\n    keyframes:\n      - {t: 0, intensity: 1.0, direction: [0, 0, -1]}\n"
      "      - {t: 2, intensity: 0.2, direction: [1, 0, 0]}\n",
      "/scenes/lights.yaml");
  EXPECT_DOUBLE_EQ(lights_at(s, -1.0)[0].intensity, 1.0);
  EXPECT_DOUBLE_EQ(lights_at(s, 1.0)[0].intensity, 0.6);
  EXPECT_LT((lights_at(s, 1.0)[0].direction_W - Eigen::Vector3d(1, 0, -1).normalized()).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(lights_at(s, 5.0)[0].intensity, 0.2);
}

TEST(FrameIo, DumpsEveryKthFrame) {
  const auto dir = test::output_dir() / "dumps";
  std::filesystem::remove_all(dir);
  FrameDumper dumper(dir, 3);
  const cv::Mat image(24, 32, CV_8UC3, cv::Scalar(1, 2, 3));
  for (int k = 0; k < 10; ++k) dumper.offer(image, k);
  EXPECT_EQ(dumper.written(), 4);
  EXPECT_TRUE(std::filesystem::exists(dir / "frame_000009.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "frame_000001.png"));
  EXPECT_THROW(FrameDumper(dir, 0), SimError);
  // A write that fails (a full disk behind the frame's name) is a WriteError naming the file.
  if (std::filesystem::exists("/dev/full")) {
    std::filesystem::create_symlink("/dev/full", dir / "frame_000012.png");
    try {
      dumper.offer(image, 12);
      ADD_FAILURE() << "no error";
    } catch (const WriteError& e) {
      EXPECT_EQ(std::string(e.what()),
                (dir / "frame_000012.png").string() + ": cannot write the frame: No space left on device");
    }
    EXPECT_EQ(dumper.written(), 4);
  }
}

TEST(FrameIo, AnnotatesPoints) {
  const cv::Mat image(60, 80, CV_8UC3, cv::Scalar(0, 0, 0));
  Annotation a;
  a.point = {40.0, 30.0};
  a.line_to = cv::Point2d(10.0, 10.0);
  a.colour = cv::Scalar(0, 255, 0);
  a.label = "7";
  const cv::Mat out = annotate(image, {a}, "frame 3");
  EXPECT_EQ(cv::norm(image, cv::NORM_INF), 0.0);  // input untouched
  EXPECT_GT(out.at<cv::Vec3b>(27, 40)[1], 100);   // on the circle
  EXPECT_GT(out.at<cv::Vec3b>(20, 25)[1], 50);    // on the line
}

TEST(FrameIo, WritesMp4WithFfmpeg) {
  if (ffmpeg_codec().empty()) GTEST_SKIP() << "ffmpeg not installed";
  const auto file = test::output_dir() / "video.mp4";
  std::filesystem::remove(file);
  {
    Mp4Writer writer(file, 10.0);
    for (int k = 0; k < 10; ++k) {
      cv::Mat frame(48, 64, CV_8UC3, cv::Scalar(k * 20, 100, 255 - k * 20));
      writer.write(frame);
    }
    EXPECT_THROW(writer.write(cv::Mat(10, 10, CV_8UC3)), SimError);
    writer.close();
    EXPECT_EQ(writer.frames(), 10);
  }
  ASSERT_TRUE(std::filesystem::exists(file));
  EXPECT_GT(std::filesystem::file_size(file), 500U);
}

}  // namespace
}  // namespace siftservo::sim
