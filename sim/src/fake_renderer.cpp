#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "siftservo/sim/renderer.hpp"

namespace siftservo::sim {

cv::Mat FakeRenderer::render(const SceneView& view) {
  ++frames_;
  if (function_) return function_(view);
  return cv::Mat(view.camera.height, view.camera.width, CV_8UC3,
                 cv::Scalar(view.background_colour[0], view.background_colour[1], view.background_colour[2]));
}

void add_gaussian_noise(cv::Mat& image, double sigma, std::uint64_t seed) {
  if (sigma <= 0.0 || image.empty()) return;
  cv::RNG rng(seed == 0 ? 0x9E3779B97F4A7C15ULL : seed);
  // The float buffers of the last frame are reused (one per thread: renderers are per thread).
  thread_local cv::Mat noise;
  thread_local cv::Mat sum;
  noise.create(image.size(), CV_32FC(image.channels()));
  rng.fill(noise, cv::RNG::NORMAL, 0.0, sigma);
  image.convertTo(sum, CV_32F);
  sum += noise;
  sum.convertTo(image, image.type());  // saturating, rounding
}

int checked_pixel_samples(const SceneView& view) {
  if (view.pixel_samples < 1 || view.pixel_samples > kMaxPixelSamples)
    throw SimError("SceneView: pixel_samples " + std::to_string(view.pixel_samples) + " is outside [1, " +
                   std::to_string(kMaxPixelSamples) + "]");
  return view.pixel_samples;
}

PinholeCamera sampling_camera(const PinholeCamera& camera, int k) {
  // Pixel-centre coordinates: the pixel x spans [x - 0.5, x + 0.5]; its k samples sit at
  // x - 0.5 + (j + 0.5) / k, j = 0 .. k-1, which are the fine image's pixel centres
  // x_f = k (x + 0.5) - 0.5 + ... so c_f = k (c + 0.5) - 0.5 and f_f = k f.
  PinholeCamera fine = camera;
  fine.fx = k * camera.fx;
  fine.fy = k * camera.fy;
  fine.cx = k * (camera.cx + 0.5) - 0.5;
  fine.cy = k * (camera.cy + 0.5) - 0.5;
  fine.width = k * camera.width;
  fine.height = k * camera.height;
  return fine;
}

cv::Mat sensor_image(const cv::Mat& samples, const PinholeCamera& camera, int k) {
  if (k == 1) return samples;
  if (samples.cols != k * camera.width || samples.rows != k * camera.height)
    throw SimError("sensor_image: the samples are not " + std::to_string(k) + " x the camera's size");
  // An integer factor: OpenCV's area interpolation is the exact mean of each k x k block.
  cv::Mat image;
  cv::resize(samples, image, cv::Size(camera.width, camera.height), 0.0, 0.0, cv::INTER_AREA);
  return image;
}

Eigen::Matrix4d gl_projection_from_pinhole(const PinholeCamera& c) {
  // Window x_w (GL, pixel corners at integers) = x + 0.5 where x is the pixel-centre column;
  // rows: GL counts from the bottom, the image from the top, so y_w = height - (y + 0.5).
  // x_ndc = 2 x_w / W - 1, y_ndc = 2 y_w / H - 1; with clip w = Z these are linear in (X, Y, Z).
  const double W = c.width;
  const double H = c.height;
  const double n = c.near;
  const double f = c.far;
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = 2.0 * c.fx / W;
  P(0, 2) = 2.0 * (c.cx + 0.5) / W - 1.0;
  P(1, 1) = -2.0 * c.fy / H;
  P(1, 2) = 1.0 - 2.0 * (c.cy + 0.5) / H;
  // Depth: z_ndc = -1 at Z = near, +1 at Z = far.
  P(2, 2) = (f + n) / (f - n);
  P(2, 3) = -2.0 * f * n / (f - n);
  P(3, 2) = 1.0;
  return P;
}

}  // namespace siftservo::sim
