// Pinhole projection accuracy and rendering determinism of the EGL renderer.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "siftservo/sim/renderer.hpp"

namespace siftservo::sim {
namespace {

/// A white Gaussian spot on black: its intensity centroid is the quad centre when the quad is
/// fronto-parallel (the image of the quad is then an affine map of the texture).
Material gaussian_spot_material() {
  constexpr int kSize = 64;
  cv::Mat spot(kSize, kSize, CV_8UC3);
  const double centre = 0.5 * (kSize - 1);
  const double sigma = kSize / 7.0;
  for (int r = 0; r < kSize; ++r)
    for (int c = 0; c < kSize; ++c) {
      const double d2 = (r - centre) * (r - centre) + (c - centre) * (c - centre);
      const auto value = static_cast<unsigned char>(std::lround(255.0 * std::exp(-0.5 * d2 / (sigma * sigma))));
      spot.at<cv::Vec3b>(r, c) = cv::Vec3b(value, value, value);
    }
  Material m;
  m.diffuse = Eigen::Vector3f::Ones();
  m.unlit = true;
  m.texture = spot;
  return m;
}

/// Intensity-weighted centroid of the window around (x, y).
Eigen::Vector2d centroid_near(const cv::Mat& image, const Eigen::Vector2d& guess, int radius) {
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  double sum = 0.0;
  double sx = 0.0;
  double sy = 0.0;
  const int x0 = static_cast<int>(std::lround(guess.x()));
  const int y0 = static_cast<int>(std::lround(guess.y()));
  for (int y = std::max(0, y0 - radius); y <= std::min(grey.rows - 1, y0 + radius); ++y)
    for (int x = std::max(0, x0 - radius); x <= std::min(grey.cols - 1, x0 + radius); ++x) {
      const double w = grey.at<unsigned char>(y, x);
      sum += w;
      sx += w * x;
      sy += w * y;
    }
  return {sx / sum, sy / sum};
}

class RenderTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { renderer_ = std::make_unique<EglRenderer>(); }
  static void TearDownTestSuite() { renderer_.reset(); }
  static std::unique_ptr<EglRenderer> renderer_;
};
std::unique_ptr<EglRenderer> RenderTest::renderer_;

TEST_F(RenderTest, DescribesContext) {
  EXPECT_NE(renderer_->description().find("EGL"), std::string::npos) << renderer_->description();
}

// Markers at known 3D points render within 0.1 px of their pinhole projection, for several
// cameras (off-centre principal point, fx != fy, odd sizes) and an arbitrary camera pose.
TEST_F(RenderTest, MarkersLandOnPinholeProjection) {
  struct Case {
    PinholeCamera camera;
  };
  std::vector<PinholeCamera> cameras;
  cameras.push_back(PinholeCamera::centred(320, 240, 300.0));
  {
    PinholeCamera c;
    c.fx = 420.0;
    c.fy = 405.5;
    c.cx = 301.3;
    c.cy = 247.8;
    c.width = 640;
    c.height = 480;
    cameras.push_back(c);
  }
  {
    PinholeCamera c;
    c.fx = 250.0;
    c.fy = 250.0;
    c.cx = 170.25;
    c.cy = 100.75;
    c.width = 333;
    c.height = 211;
    cameras.push_back(c);
  }
  const Eigen::Isometry3d X_WC = pose_from_xyz_rpy(0.1, -0.2, 0.9, 2.9, 0.2, -0.4);
  const Material spot = gaussian_spot_material();
  double worst = 0.0;
  // Centre sampling and k x k samples per pixel (the finer image's camera, sampling_camera).
  for (const int samples : {1, 2, 3})
    for (const PinholeCamera& camera : cameras) {
      SceneView view;
      view.pixel_samples = samples;
      view.camera = camera;
      view.X_WC = X_WC;
      view.background_colour = cv::Vec3b(0, 0, 0);
      view.lights.clear();
      std::vector<Eigen::Vector3d> points_C;
      std::vector<Eigen::Vector2d> expected;
      // A grid of points over the image, at depths 0.3 to 0.8 m.
      for (int i = 0; i < 5; ++i)
        for (int j = 0; j < 4; ++j) {
          const double x = (0.1 + 0.2 * i) * camera.width + 0.37 * j;
          const double y = (0.12 + 0.25 * j) * camera.height + 0.21 * i;
          const double Z = 0.3 + 0.025 * (i * 4 + j);
          const Eigen::Vector3d p_C((x - camera.cx) * Z / camera.fx, (y - camera.cy) * Z / camera.fy, Z);
          points_C.push_back(p_C);
          expected.emplace_back(*camera.project(p_C));
          // Fronto-parallel quad, about 14 px wide at that depth.
          const double side = 14.0 * Z / camera.fx;
          Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();
          X_CO.translation() = p_C;
          view.items.push_back({make_quad_model(side, spot), X_WC * X_CO});
        }
      const cv::Mat image = renderer_->render(view);
      ASSERT_EQ(image.cols, camera.width);
      ASSERT_EQ(image.rows, camera.height);
      for (std::size_t k = 0; k < expected.size(); ++k) {
        const Eigen::Vector2d found = centroid_near(image, expected[k], 10);
        const double error = (found - expected[k]).norm();
        worst = std::max(worst, error);
        EXPECT_LT(error, 0.1) << "camera " << camera.width << "x" << camera.height << ", " << samples
                              << " samples per pixel, marker " << k << " expected " << expected[k].transpose()
                              << " found " << found.transpose();
      }
    }
  std::printf("worst marker projection error: %.4f px\n", worst);
  RecordProperty("worst_projection_error_px", std::to_string(worst));
}

TEST_F(RenderTest, SameSceneTwiceGivesIdenticalBytes) {
  SceneView view;
  view.camera = PinholeCamera::centred(320, 240, 300.0);
  view.X_WC = pose_from_xyz_rpy(0.0, 0.0, 0.5, M_PI, 0.0, 0.0);
  Material m;
  m.texture = cv::Mat(64, 64, CV_8UC3);
  cv::randu(m.texture, 0, 255);
  view.items.push_back({make_box_model({0.1, 0.15, 0.05}, m), pose_from_xyz_rpy(0, 0, 0, 0.1, 0.2, 0.3)});
  view.noise_sigma = 3.0;
  view.noise_seed = 42;
  const cv::Mat a = renderer_->render(view);
  const cv::Mat b = renderer_->render(view);
  EglRenderer other;
  const cv::Mat c = other.render(view);
  ASSERT_EQ(a.total(), b.total());
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a, c, cv::NORM_INF), 0.0);
  view.noise_seed = 43;
  const cv::Mat d = renderer_->render(view);
  EXPECT_GT(cv::norm(a, d, cv::NORM_INF), 0.0);
}

// k x k pixel sampling is the k-times finer image of the same view, each pixel the mean of its
// k x k block (exactly, to the rounding of 8 bits); the noise is added to the camera's pixels.
TEST_F(RenderTest, PixelSamplesAreTheMeanOfAFinerImage) {
  SceneView view;
  view.camera = PinholeCamera::centred(160, 120, 150.0);
  view.camera.cx = 81.3;
  view.X_WC = pose_from_xyz_rpy(0.01, 0.02, 0.5, M_PI - 0.1, 0.05, 0.2);
  Material m;
  m.texture = cv::Mat(256, 256, CV_8UC3);
  cv::randu(m.texture, 0, 255);
  view.items.push_back({make_box_model({0.2, 0.15, 0.05}, m), pose_from_xyz_rpy(0, 0, 0, 0.1, 0.2, 0.3)});
  const cv::Mat centre = renderer_->render(view);
  for (const int k : {2, 3}) {
    SceneView fine = view;
    fine.camera = sampling_camera(view.camera, k);
    fine.pixel_samples = 1;
    cv::Mat expected;
    cv::resize(renderer_->render(fine), expected, centre.size(), 0.0, 0.0, cv::INTER_AREA);
    view.pixel_samples = k;
    const cv::Mat sampled = renderer_->render(view);
    ASSERT_EQ(sampled.size(), centre.size());
    EXPECT_EQ(cv::norm(sampled, expected, cv::NORM_INF), 0.0) << k;
    EXPECT_GT(cv::norm(sampled, centre, cv::NORM_INF), 0.0) << k;  // the texture is sampled, not point-read
  }
  view.pixel_samples = 0;
  EXPECT_THROW((void)renderer_->render(view), SimError);
  view.pixel_samples = kMaxPixelSamples + 1;
  EXPECT_THROW((void)renderer_->render(view), SimError);
}

// The finer image's camera: a point projects to k (p + 0.5) - 0.5 of its pixel coordinates p.
TEST(PixelSampling, TheFinerCameraSeesThePointsAtTheirSamplePositions) {
  PinholeCamera c = PinholeCamera::centred(333, 211, 250.0);
  c.cx = 170.25;
  c.fy = 244.0;
  for (const int k : {1, 2, 4}) {
    const PinholeCamera f = sampling_camera(c, k);
    EXPECT_EQ(f.width, k * c.width);
    EXPECT_EQ(f.height, k * c.height);
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.1, -0.05, 0.7), Eigen::Vector3d(-0.2, 0.1, 1.3)}) {
      const Eigen::Vector2d a = *c.project(p), b = *f.project(p);
      EXPECT_NEAR(b.x(), k * (a.x() + 0.5) - 0.5, 1e-9);
      EXPECT_NEAR(b.y(), k * (a.y() + 0.5) - 0.5, 1e-9);
    }
  }
  // The mean of each k x k block.
  cv::Mat samples(4, 6, CV_8UC3, cv::Scalar(0, 0, 0));
  samples.at<cv::Vec3b>(0, 0) = cv::Vec3b(200, 100, 40);
  samples.at<cv::Vec3b>(1, 1) = cv::Vec3b(200, 100, 40);
  const cv::Mat image = sensor_image(samples, PinholeCamera::centred(3, 2, 10.0), 2);
  ASSERT_EQ(image.size(), cv::Size(3, 2));
  EXPECT_EQ(image.at<cv::Vec3b>(0, 0), cv::Vec3b(100, 50, 20));
  EXPECT_EQ(image.at<cv::Vec3b>(1, 2), cv::Vec3b(0, 0, 0));
  EXPECT_THROW((void)sensor_image(samples, PinholeCamera::centred(4, 2, 10.0), 2), SimError);
}

TEST_F(RenderTest, BackgroundTextureFillsEmptyPixels) {
  SceneView view;
  view.camera = PinholeCamera::centred(160, 120, 150.0);
  view.background_texture = cv::Mat(2, 2, CV_8UC3, cv::Scalar(10, 200, 30));
  const cv::Mat image = renderer_->render(view);
  const cv::Vec3b p = image.at<cv::Vec3b>(60, 80);
  EXPECT_NEAR(p[0], 10, 1);
  EXPECT_NEAR(p[1], 200, 1);
  EXPECT_NEAR(p[2], 30, 1);
}

// The image is upright: a point above the optical axis (Y < 0 in the camera) renders in the top
// half, one to the right (X > 0) in the right half.
TEST_F(RenderTest, ImageIsTopDownAndNotMirrored) {
  SceneView view;
  view.camera = PinholeCamera::centred(160, 120, 150.0);
  view.background_colour = cv::Vec3b(0, 0, 0);
  view.lights.clear();
  Material red;
  red.unlit = true;
  red.diffuse = Eigen::Vector3f(1.0F, 0.0F, 0.0F);
  Eigen::Isometry3d X_CO = Eigen::Isometry3d::Identity();
  X_CO.translation() = Eigen::Vector3d(0.1, -0.08, 0.5);
  view.items.push_back({make_quad_model(0.02, red), X_CO});
  const cv::Mat image = renderer_->render(view);
  const Eigen::Vector2d expected = *view.camera.project(X_CO.translation());
  ASSERT_GT(expected.x(), 80);
  ASSERT_LT(expected.y(), 60);
  const cv::Vec3b p = image.at<cv::Vec3b>(static_cast<int>(expected.y()), static_cast<int>(expected.x()));
  EXPECT_EQ(p, cv::Vec3b(0, 0, 255));  // BGR red
}

}  // namespace
}  // namespace siftservo::sim

namespace siftservo::sim {
namespace {

// With shadows on, the table behind a box (as seen from the light) darkens; elsewhere nothing
// changes much.
TEST(Shadows, BoxCastsShadowOnPlane) {
  EglRenderer renderer;
  SceneView view;
  view.camera = PinholeCamera::centred(160, 120, 120.0);
  view.X_WC = pose_from_xyz_rpy(0, 0, 1.0, M_PI, 0, 0);  // looking down
  Light light;
  light.direction_W = Eigen::Vector3d(1.0, 0.0, -1.0).normalized();  // travels towards +x
  light.intensity = 0.8;
  view.lights = {light};
  view.ambient = Eigen::Vector3d::Constant(0.2);
  Material grey;
  grey.specular = Eigen::Vector3f::Zero();
  view.items.push_back({make_box_model({1.0, 1.0, 0.02}, grey), pose_from_xyz_rpy(0, 0, -0.01, 0, 0, 0)});
  view.items.push_back({make_box_model({0.1, 0.1, 0.2}, grey), pose_from_xyz_rpy(0, 0, 0.1, 0, 0, 0)});
  const cv::Mat lit = renderer.render(view);
  view.shadows = true;
  const cv::Mat shadowed = renderer.render(view);
  cv::imwrite((std::filesystem::path(SIFTSERVO_BINARY_DIR) / "shadow_test.png").string(), shadowed);
  // World point (0.15, 0, 0) lies in the shadow (down-light of the box, +x); (-0.15, 0, 0) does not.
  const auto px = [&](double x_W) {
    const Eigen::Vector3d p_C = view.X_WC.inverse() * Eigen::Vector3d(x_W, 0.0, 0.0);
    const Eigen::Vector2d uv = *view.camera.project(p_C);
    return cv::Point(static_cast<int>(uv.x()), static_cast<int>(uv.y()));
  };
  const double in_shadow_lit = lit.at<cv::Vec3b>(px(0.15))[1];
  const double in_shadow = shadowed.at<cv::Vec3b>(px(0.15))[1];
  const double outside = shadowed.at<cv::Vec3b>(px(-0.15))[1];
  EXPECT_LT(in_shadow, 0.5 * in_shadow_lit);
  EXPECT_NEAR(outside, lit.at<cv::Vec3b>(px(-0.15))[1], 2.0);
}

}  // namespace
}  // namespace siftservo::sim
