// Types of the servo library: the core's basic types (siftservo/servo/basic_types.hpp: intrinsics,
// keypoints, matches, twists) and the keypoints of one image with their SIFT descriptors (OpenCV).
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "siftservo/servo/basic_types.hpp"

namespace siftservo::servo {

/// Keypoints of one image and their descriptors (CV_32F, one 128-float row per keypoint).
struct KeypointSet {
  std::vector<Keypoint> keypoints;
  cv::Mat descriptors;
  [[nodiscard]] std::size_t size() const { return keypoints.size(); }
};

}  // namespace siftservo::servo
