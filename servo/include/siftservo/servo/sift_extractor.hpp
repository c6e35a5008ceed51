// SIFT extraction for the servo loop: wraps cv::SIFT and converts its keypoints into the paper's
// features F_i = (u_i, v_i, phi_i, sigma_i) (section II), in the conventions of types.hpp.
#pragma once

#include <opencv2/core.hpp>
#include <optional>

#include "siftservo/servo/types.hpp"

namespace siftservo::servo {

/// Parameters of the SIFT detector (OpenCV's names and defaults) plus where to look.
struct SiftOptions {
  /// Keep at most this many keypoints, the strongest by response (0 = no cap).
  int max_features = 0;
  /// Lowe's contrast threshold (OpenCV divides it by n_octave_layers internally).
  double contrast_threshold = 0.04;
  /// Edge (principal curvature ratio) threshold.
  double edge_threshold = 10.0;
  /// Gaussian sigma of the first octave's base image [px].
  double sigma = 1.6;
  /// Scale levels per octave.
  int n_octave_layers = 3;
  /// The first octave: -1 (OpenCV's, the frame doubled before the first octave, the finest
  /// keypoints) or 0 (the frame's own resolution: OpenCV runs on the half-size frame, whose
  /// doubled first octave is the frame itself; about 3x faster, without the keypoints below
  /// sigma 1.8 px). Keypoints are returned in the frame's pixels and octaves either way.
  int first_octave = -1;
  /// Only keypoints inside this rectangle (image pixels, column/row) are kept; clipped to the
  /// image.
  std::optional<cv::Rect> region_of_interest;
  /// Optional 8-bit mask of the image's size; keypoints are kept where it is non-zero.
  /// Combined (logical and) with region_of_interest. Empty = no mask.
  cv::Mat mask;
};

/// The detector settings a reference model is taught with (teaching adapts them to the object
/// and light; online extraction for that model uses the same).
struct SiftSettings {
  double contrast_threshold = 0.04;
  double edge_threshold = 10.0;
  double sigma = 1.6;
  int n_octave_layers = 3;
  /// The first octave teaching found the verified features need (SiftOptions::first_octave): 0
  /// when few of them come from the doubled octave; -1 otherwise (and for older models).
  int first_octave = -1;
};

/// `base` with the detector settings of `settings` (cap, region and mask kept).
[[nodiscard]] inline SiftOptions with_settings(SiftOptions base, const SiftSettings& settings) {
  base.contrast_threshold = settings.contrast_threshold;
  base.edge_threshold = settings.edge_threshold;
  base.sigma = settings.sigma;
  base.n_octave_layers = settings.n_octave_layers;
  return base;
}
[[nodiscard]] inline SiftSettings settings_of(const SiftOptions& options) {
  return {options.contrast_threshold, options.edge_threshold, options.sigma, options.n_octave_layers,
          options.first_octave};
}

/// Keeps the memory SIFT allocates for its pyramids in the process between frames (glibc: raises
/// the mmap and trim thresholds; elsewhere nothing). glibc otherwise maps and unmaps the large
/// pyramid buffers at every frame, and the page faults made SIFT up to 5x slower in a long-running
/// loop. Process-wide: the executables call it once at start; a library never does on its own.
void keep_sift_memory();

/// Extracts SIFT keypoints and descriptors from one image.
///
/// Output conventions (pinned by tests/servo/test_sift_extractor.cpp):
///  - u = x - cx, v = y - cy [px], with (x, y) OpenCV's keypoint position (column, row);
///  - sigma = KeyPoint::size / 2 [px];
///  - phi [rad] in (-pi, pi], from +u towards +v; measured on OpenCV 4.6: phi = +angle (degrees
///    converted to radians, then wrapped), i.e. OpenCV's angle already turns from +x to +y;
///  - keypoints sorted by response (descending), then x, y, size, angle, octave; descriptor rows
///    (CV_32F, 128 columns) reordered alike, so that the same image gives the same output bit for
///    bit whatever the thread count.
class SiftExtractor {
 public:
  explicit SiftExtractor(SiftOptions options = {});

  /// Extracts features from an 8-bit gray (CV_8UC1), BGR (CV_8UC3) or BGRA (CV_8UC4) image.
  /// An empty image gives an empty set. Throws std::invalid_argument for any other image type
  /// (the message names the type) or for a mask whose size or type does not fit.
  [[nodiscard]] KeypointSet extract(const cv::Mat& image, const Intrinsics& intrinsics) const;

  [[nodiscard]] const SiftOptions& options() const { return options_; }

 private:
  SiftOptions options_;
};

}  // namespace siftservo::servo
