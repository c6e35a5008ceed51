// Rendering: an abstract Renderer (so that code above can test with a fake) and the EGL one.
//
// The renderer draws what a SceneView lists, from the pinhole camera at X_WC, into an 8-bit BGR
// image with rows top-down. The pinhole model is mapped exactly into the GL projection: a point
// p_C renders at pixel (fx X/Z + cx, fy Y/Z + cy), pixel centres at integers (tested to < 0.1 px).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "siftservo/sim/mesh.hpp"
#include "siftservo/sim/types.hpp"

namespace siftservo::sim {

/// Directional light.
struct Light {
  Eigen::Vector3d direction_W{0.0, 0.0, -1.0};  ///< direction the light travels, world frame
  Eigen::Vector3d colour{1.0, 1.0, 1.0};        ///< RGB in [0, 1]
  double intensity = 0.8;                       ///< scales colour (diffuse and specular)
};

/// One drawn model at a pose.
struct DrawItem {
  std::shared_ptr<const Model> model;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();  ///< model frame O in world
};

/// Everything one frame needs.
struct SceneView {
  PinholeCamera camera;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();  ///< camera in world (OpenCV frame)
  std::vector<DrawItem> items;
  std::vector<Light> lights{Light{}};         ///< at most 8 are used
  Eigen::Vector3d ambient{0.35, 0.35, 0.35};  ///< RGB ambient term, multiplies the albedo
  cv::Vec3b background_colour{40, 40, 40};    ///< BGR, used where nothing is drawn
  cv::Mat background_texture;                 ///< 8-bit BGR, stretched over the whole image; empty for none
  bool shadows = false;                       ///< shadows cast by the first light (a shadow map)
  double noise_sigma = 0.0;                   ///< Gaussian pixel noise, standard deviation in grey levels
  std::uint64_t noise_seed = 0;               ///< same seed, same noise
  /// Samples per pixel along each axis (1 to kMaxPixelSamples): each pixel is the mean of k x k
  /// samples on a regular grid over its area, as a sensor integrates the light over a pixel.
  /// 1 samples the pixel centre only: textures then alias, and features found in the image move
  /// with the sub-pixel phase of the view (docs/sim.md, "Pixel sampling").
  int pixel_samples = 1;
};

/// The largest SceneView::pixel_samples.
inline constexpr int kMaxPixelSamples = 4;

/// Error when no rendering context can be made (no EGL device, no surfaceless platform, ...).
class RenderContextError : public SimError {
 public:
  using SimError::SimError;
};

/// Draws scene views. Implementations are not thread-safe; use one per thread.
class Renderer {
 public:
  virtual ~Renderer() = default;
  /// Renders one frame: CV_8UC3 BGR, camera.height rows x camera.width columns, top row first.
  [[nodiscard]] virtual cv::Mat render(const SceneView& view) = 0;
  /// What draws (e.g. "EGL device, llvmpipe (LLVM 15.0.6, 256 bits), 4.5 (Core Profile)").
  [[nodiscard]] virtual std::string description() const = 0;
};

/// Headless OpenGL renderer: EGL device platform first, Mesa surfaceless second; OpenGL 3.3+
/// core profile, one FBO per image size, Phong shading with textures, optional shadow map for
/// the first light, glReadPixels readback.
/// Models are uploaded on first use and cached per Model::id while the model lives.
class EglRenderer final : public Renderer {
 public:
  /// Throws RenderContextError naming what failed on each platform tried.
  EglRenderer();
  ~EglRenderer() override;
  EglRenderer(const EglRenderer&) = delete;
  EglRenderer& operator=(const EglRenderer&) = delete;

  [[nodiscard]] cv::Mat render(const SceneView& view) override;
  [[nodiscard]] std::string description() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A renderer for tests above sim: calls a function, or returns a uniform background image.
class FakeRenderer final : public Renderer {
 public:
  using Function = std::function<cv::Mat(const SceneView&)>;
  FakeRenderer() = default;
  explicit FakeRenderer(Function function) : function_(std::move(function)) {}
  [[nodiscard]] cv::Mat render(const SceneView& view) override;
  [[nodiscard]] std::string description() const override { return "fake renderer"; }
  [[nodiscard]] int frames_rendered() const { return frames_; }

 private:
  Function function_;
  int frames_ = 0;
};

/// Adds zero-mean Gaussian noise (sigma in grey levels) to an 8-bit image, deterministically.
void add_gaussian_noise(cv::Mat& image, double sigma, std::uint64_t seed);

/// SceneView::pixel_samples, checked: throws SimError outside [1, kMaxPixelSamples].
[[nodiscard]] int checked_pixel_samples(const SceneView& view);

/// The camera of the k-times finer image that k x k pixel sampling renders: the same view, its
/// pixel (x, y) the sample at ((x + 0.5) / k - 0.5, (y + 0.5) / k - 0.5) of `camera`'s pixels.
[[nodiscard]] PinholeCamera sampling_camera(const PinholeCamera& camera, int k);

/// The image of `camera` from the k-times finer image of sampling_camera(camera, k): each pixel
/// the mean of its k x k samples (rounded to 8 bits).
[[nodiscard]] cv::Mat sensor_image(const cv::Mat& samples, const PinholeCamera& camera, int k);

/// The OpenGL clip-from-camera matrix for a pinhole camera, acting on OpenCV camera coordinates
/// (x right, y down, z forward); it includes the flip to GL's clip frame and the half-pixel shift
/// between pixel-centre (OpenCV) and pixel-corner (GL window) coordinates. Exposed for tests.
[[nodiscard]] Eigen::Matrix4d gl_projection_from_pinhole(const PinholeCamera& camera);

}  // namespace siftservo::sim
