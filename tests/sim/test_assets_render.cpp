// Generated assets and third-party models, rendered: SIFT richness, textures shown.
#include <gtest/gtest.h>

#include <cstdio>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "sim_test_support.hpp"

namespace siftservo::sim {
namespace {

using test::asset_dir;
using test::output_dir;

class AssetRenderTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { renderer_ = std::make_unique<EglRenderer>(); }
  static void TearDownTestSuite() { renderer_.reset(); }
  static std::unique_ptr<EglRenderer> renderer_;
};
std::unique_ptr<EglRenderer> AssetRenderTest::renderer_;

SceneView lit_view(const PinholeCamera& camera, const Eigen::Isometry3d& X_WC) {
  SceneView view;
  view.camera = camera;
  view.X_WC = X_WC;
  Light key;
  key.direction_W = Eigen::Vector3d(0.3, 0.6, -0.8).normalized();
  key.intensity = 0.7;
  Light fill;
  fill.direction_W = Eigen::Vector3d(-0.5, 0.4, -0.3).normalized();
  fill.intensity = 0.25;
  view.lights = {key, fill};
  view.ambient = Eigen::Vector3d(0.35, 0.35, 0.35);
  return view;
}

// Every generated object (targets and distractors) gives SIFT at least 100 keypoints at 320x240
// seen from 130 mm.
TEST_F(AssetRenderTest, SiftFindsAtLeast100KeypointsOnEveryObjectFrom130mm) {
  const auto catalog = test::read_catalog();
  ASSERT_GE(catalog.size(), 8U) << "catalog missing in " << asset_dir();
  cv::setNumThreads(2);
  auto sift = cv::SIFT::create();
  int objects = 0;
  for (const auto& entry : catalog) {
    // The prints of the perception evaluation are meant to be poor in features (sparse, tiled, one word).
    if (entry.role == "table" || entry.role == "print") continue;
    ++objects;
    const auto model = load_model(asset_dir() / (entry.name + ".obj"));
    EXPECT_TRUE(model->warnings.empty()) << model->warnings.front();
    EXPECT_NEAR(model->bounds.sizes().x(), entry.size.x(), 1e-4) << entry.name;
    EXPECT_NEAR(model->bounds.sizes().z(), entry.size.z(), 1e-4) << entry.name;
    SceneView view = lit_view(PinholeCamera::centred(320, 240, 300.0), test::camera_facing(entry, 0.130));
    view.items.push_back({model, Eigen::Isometry3d::Identity()});
    const cv::Mat image = renderer_->render(view);
    cv::imwrite((output_dir() / (entry.name + "_130mm.png")).string(), image);
    std::vector<cv::KeyPoint> keypoints;
    cv::Mat grey;
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    sift->detect(grey, keypoints);
    std::printf("SIFT keypoints, %-24s 320x240 at 130 mm: %zu\n", entry.name.c_str(), keypoints.size());
    RecordProperty("sift_" + entry.name, static_cast<int>(keypoints.size()));
    EXPECT_GE(keypoints.size(), 100U) << entry.name;
  }
  EXPECT_GE(objects, 7);
}

// Textures show: the rendered object is not one flat colour.
double colour_spread(const cv::Mat& image) {
  cv::Scalar mean, stddev;
  cv::meanStdDev(image, mean, stddev);
  return stddev[0] + stddev[1] + stddev[2];
}

TEST_F(AssetRenderTest, ThirdPartyBoxTexturedGltfRendersTextured) {
  const std::filesystem::path file = "/usr/share/assimp/models/glTF2/BoxTextured-glTF/BoxTextured.gltf";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << "assimp-testmodels not installed";
  LoadOptions options;
  options.up_axis = UpAxis::kY;
  const auto model = load_model(file, options);
  ASSERT_FALSE(model->materials.empty());
  bool textured = false;
  for (const auto& m : model->materials) textured = textured || !m.texture.empty();
  EXPECT_TRUE(textured);
  EXPECT_TRUE(model->warnings.empty());
  SceneView view = lit_view(PinholeCamera::centred(320, 240, 300.0), pose_from_xyz_rpy(0.0, -2.2, 1.2, -2.1, 0.0, 0.0));
  view.items.push_back({model, pose_from_xyz_rpy(0, 0, 0, 0, 0, 0.5)});
  const cv::Mat image = renderer_->render(view);
  cv::imwrite((output_dir() / "box_textured_gltf.png").string(), image);
  EXPECT_GT(colour_spread(image(cv::Rect(110, 70, 100, 100))), 30.0);
}

TEST_F(AssetRenderTest, ThirdPartyColladaDuckRendersTextured) {
  const std::filesystem::path file = "/usr/share/assimp/models/Collada/duck.dae";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << "assimp-testmodels not installed";
  const auto model = load_model(file, LoadOptions{0.1, UpAxis::kY, true, {1, 0, 1}});
  bool textured = false;
  for (const auto& m : model->materials) textured = textured || !m.texture.empty();
  EXPECT_TRUE(textured) << "duckCM.tga must be read (stb_image)";
  EXPECT_TRUE(model->warnings.empty());
  const double size = model->bounds.sizes().maxCoeff();
  EXPECT_GT(size, 0.05);
  EXPECT_LT(size, 0.5);
  SceneView view =
      lit_view(PinholeCamera::centred(320, 240, 300.0), pose_from_xyz_rpy(0.0, -0.35, 0.1, -1.85, 0.0, 0.0));
  view.items.push_back({model, Eigen::Isometry3d::Identity()});
  const cv::Mat image = renderer_->render(view);
  cv::imwrite((output_dir() / "duck_dae.png").string(), image);
  // The duck texture is yellow-orange: many pixels with red and green well above blue.
  int yellow = 0;
  for (int r = 0; r < image.rows; ++r)
    for (int c = 0; c < image.cols; ++c) {
      const cv::Vec3b p = image.at<cv::Vec3b>(r, c);
      if (p[2] > 120 && p[1] > 80 && p[0] < p[1] - 30) ++yellow;
    }
  EXPECT_GT(yellow, 2000);
}

}  // namespace
}  // namespace siftservo::sim
