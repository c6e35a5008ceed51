#include "siftservo/servo/sift_extractor.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "siftservo/servo/geometry.hpp"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace siftservo::servo {

void keep_sift_memory() {
#if defined(__GLIBC__)
  // 32 MiB, glibc's largest on 64 bits: above any one pyramid image (a 640x480 frame's upsampled
  // first octave is 4.9 MB of floats), so they come from the heap and stay there.
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 512 * 1024 * 1024);
#endif
}
namespace {

// Strict weak order over keypoints that does not depend on detection order.
bool keypoint_before(const cv::KeyPoint& a, const cv::KeyPoint& b) {
  return std::tie(b.response, a.pt.x, a.pt.y, a.size, a.angle, a.octave) <
         std::tie(a.response, b.pt.x, b.pt.y, b.size, b.angle, b.octave);
}

}  // namespace

SiftExtractor::SiftExtractor(SiftOptions options) : options_(std::move(options)) {
  if (options_.max_features < 0 || options_.n_octave_layers < 1 || options_.sigma <= 0.0 ||
      !(options_.contrast_threshold >= 0.0) || !(options_.edge_threshold > 0.0) ||
      (options_.first_octave != -1 && options_.first_octave != 0)) {
    std::ostringstream message;
    message << "SiftExtractor: invalid options: max_features=" << options_.max_features
            << " n_octave_layers=" << options_.n_octave_layers << " sigma=" << options_.sigma
            << " contrast_threshold=" << options_.contrast_threshold << " edge_threshold=" << options_.edge_threshold
            << " first_octave=" << options_.first_octave << " (-1 or 0)";
    throw std::invalid_argument(message.str());
  }
}

KeypointSet SiftExtractor::extract(const cv::Mat& image, const Intrinsics& intrinsics) const {
  KeypointSet result;
  result.descriptors = cv::Mat(0, 128, CV_32F);
  if (image.empty()) return result;

  // Convert to 8-bit gray; anything else is a caller error.
  cv::Mat gray;
  switch (image.type()) {
    case CV_8UC1:
      gray = image;
      break;
    case CV_8UC3:
      cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
      break;
    case CV_8UC4:
      cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
      break;
    default:
      throw std::invalid_argument("SiftExtractor::extract: unsupported image type " + cv::typeToString(image.type()) +
                                  " (expected CV_8UC1, CV_8UC3 or CV_8UC4)");
  }

  // Build the detection mask from the region of interest and the user mask.
  cv::Mat mask;
  if (!options_.mask.empty()) {
    if (options_.mask.size() != gray.size() || options_.mask.type() != CV_8UC1) {
      std::ostringstream message;
      message << "SiftExtractor::extract: mask must be CV_8UC1 of the image size " << gray.size() << ", got "
              << cv::typeToString(options_.mask.type()) << " " << options_.mask.size();
      throw std::invalid_argument(message.str());
    }
    mask = options_.mask.clone();
  }
  if (options_.region_of_interest) {
    const cv::Rect roi = *options_.region_of_interest & cv::Rect(0, 0, gray.cols, gray.rows);
    cv::Mat roi_mask = cv::Mat::zeros(gray.size(), CV_8UC1);
    if (roi.area() > 0) roi_mask(roi).setTo(255);
    if (mask.empty()) {
      mask = roi_mask;
    } else {
      cv::bitwise_and(mask, roi_mask, mask);
    }
    if (roi.area() == 0) return result;
  }

  // Detect and describe. A fresh detector per call keeps extract() const and reentrant.
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(options_.max_features, options_.n_octave_layers,
                                            options_.contrast_threshold, options_.edge_threshold, options_.sigma);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  if (options_.first_octave == 0 && gray.cols >= 2 && gray.rows >= 2) {
    // OpenCV's detector always doubles its input before the first octave: on the half-size frame
    // that first octave is the frame's own resolution. Keypoints back in the frame's pixels (a
    // half-size pixel i covers the frame's 2i and 2i + 1), sizes and octaves alike.
    cv::Mat half, half_mask;
    cv::resize(gray, half, cv::Size(gray.cols / 2, gray.rows / 2), 0, 0, cv::INTER_AREA);
    if (!mask.empty()) cv::resize(mask, half_mask, half.size(), 0, 0, cv::INTER_NEAREST);
    sift->detectAndCompute(half, half_mask, keypoints, descriptors);
    for (cv::KeyPoint& kp : keypoints) {
      kp.pt = cv::Point2f(2.0F * kp.pt.x + 0.5F, 2.0F * kp.pt.y + 0.5F);
      kp.size *= 2.0F;
      const int octave = static_cast<signed char>(kp.octave & 255) + 1;
      kp.octave = (kp.octave & ~255) | (octave & 255);
    }
  } else {
    sift->detectAndCompute(gray, mask, keypoints, descriptors);
  }
  if (keypoints.empty()) return result;
  if (descriptors.type() != CV_32F) descriptors.convertTo(descriptors, CV_32F);

  // Sort into a detection-order independent order; ties on the response cap are cut here too.
  std::vector<int> order(keypoints.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return keypoint_before(keypoints[a], keypoints[b]); });
  if (options_.max_features > 0 && order.size() > static_cast<std::size_t>(options_.max_features)) {
    order.resize(static_cast<std::size_t>(options_.max_features));
  }

  // Convert to the paper's features and reorder the descriptor rows alike.
  result.keypoints.reserve(order.size());
  result.descriptors = cv::Mat(static_cast<int>(order.size()), descriptors.cols, CV_32F);
  for (std::size_t row = 0; row < order.size(); ++row) {
    const cv::KeyPoint& kp = keypoints[static_cast<std::size_t>(order[row])];
    Keypoint feature;
    feature.u = static_cast<double>(kp.pt.x) - intrinsics.cx;
    feature.v = static_cast<double>(kp.pt.y) - intrinsics.cy;
    // OpenCV 4.6 measures angle from +x towards +y (see header; pinned by a rotation test).
    feature.phi = wrap_angle(static_cast<double>(kp.angle) * std::numbers::pi / 180.0);
    feature.sigma = static_cast<double>(kp.size) / 2.0;
    feature.response = kp.response;
    feature.octave = kp.octave;
    result.keypoints.push_back(feature);
    descriptors.row(order[row]).copyTo(result.descriptors.row(static_cast<int>(row)));
  }
  return result;
}

}  // namespace siftservo::servo
