// The asset generator is deterministic: a second run writes the same bytes as the build's.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <iterator>

#include "siftservo/sim/renderer.hpp"
#include "sim_test_support.hpp"

namespace siftservo::sim {
namespace {

std::string read_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

#ifdef SIFTSERVO_ASSET_GENERATOR
TEST(AssetGenerator, SecondRunGivesIdenticalFiles) {
  const auto dir = test::output_dir() / "assets_again";
  std::filesystem::remove_all(dir);
  const std::string command = std::string("'") + SIFTSERVO_ASSET_GENERATOR + "' '" + dir.string() + "'";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  int compared = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const auto name = entry.path().filename();
    ASSERT_TRUE(std::filesystem::exists(test::asset_dir() / name)) << name;
    EXPECT_TRUE(read_bytes(entry.path()) == read_bytes(test::asset_dir() / name)) << name << " differs";
    ++compared;
  }
  EXPECT_GE(compared, 9 * 3 + 1);  // 9 models x (obj, mtl, png) + catalog
}
#endif

TEST(AssetGenerator, RealMetricSizes) {
  const auto catalog = test::read_catalog();
  for (const auto& e : catalog) {
    if (e.name == "soup_can") {
      EXPECT_NEAR(e.size.x(), 0.066, 1e-9);
      EXPECT_NEAR(e.size.z(), 0.115, 1e-9);
    }
    if (e.role != "table") {
      EXPECT_GT(e.size.minCoeff(), 0.02) << e.name;
      EXPECT_LT(e.size.maxCoeff(), 0.35) << e.name;
      EXPECT_GT(e.mass, 0.05) << e.name;
    }
  }
  int distractors = 0;
  int targets = 0;
  for (const auto& e : catalog) {
    distractors += e.role == "distractor" ? 1 : 0;
    targets += e.role == "target" ? 1 : 0;
  }
  EXPECT_GE(targets, 5);
  EXPECT_GE(distractors, 2);
}

TEST(FakeRenderer, ReturnsBackgroundOrCallsFunction) {
  FakeRenderer plain;
  SceneView view;
  view.camera = PinholeCamera::centred(40, 30, 40.0);
  view.background_colour = cv::Vec3b(1, 2, 3);
  const cv::Mat image = plain.render(view);
  EXPECT_EQ(image.size(), cv::Size(40, 30));
  EXPECT_EQ(image.at<cv::Vec3b>(10, 10), cv::Vec3b(1, 2, 3));
  FakeRenderer custom(
      [](const SceneView& v) { return cv::Mat(v.camera.height, v.camera.width, CV_8UC3, cv::Scalar(9, 9, 9)); });
  EXPECT_EQ(custom.render(view).at<cv::Vec3b>(0, 0), cv::Vec3b(9, 9, 9));
  EXPECT_EQ(custom.frames_rendered(), 1);
}

TEST(Noise, GaussianNoiseIsSeededAndZeroMean) {
  cv::Mat a(100, 100, CV_8UC3, cv::Scalar(128, 128, 128));
  cv::Mat b = a.clone();
  add_gaussian_noise(a, 5.0, 3);
  add_gaussian_noise(b, 5.0, 3);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  cv::Scalar mean, stddev;
  cv::meanStdDev(a, mean, stddev);
  EXPECT_NEAR(mean[0], 128.0, 0.3);
  EXPECT_NEAR(stddev[0], 5.0, 0.3);
}

TEST(Projection, GlMatrixMatchesPinholeAtPixelCentres) {
  PinholeCamera c;
  c.fx = 310;
  c.fy = 290;
  c.cx = 150.25;
  c.cy = 130.5;
  const Eigen::Matrix4d P = gl_projection_from_pinhole(c);
  const Eigen::Vector4d p(0.03, -0.02, 0.4, 1.0);
  const Eigen::Vector4d clip = P * p;
  const double x_window = (clip.x() / clip.w() + 1.0) * 0.5 * c.width;   // GL: corners at integers
  const double y_window = (clip.y() / clip.w() + 1.0) * 0.5 * c.height;  // from the bottom
  const Eigen::Vector2d uv = *c.project(p.head<3>());
  EXPECT_NEAR(x_window - 0.5, uv.x(), 1e-9);
  EXPECT_NEAR(c.height - y_window - 0.5, uv.y(), 1e-9);
  EXPECT_NEAR((P * Eigen::Vector4d(0, 0, c.near, 1)).z() / c.near, -1.0, 1e-12);
  EXPECT_NEAR((P * Eigen::Vector4d(0, 0, c.far, 1)).z() / c.far, 1.0, 1e-12);
}

}  // namespace
}  // namespace siftservo::sim
