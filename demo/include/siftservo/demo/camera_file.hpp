// The files of `siftservo teach --image` (camera_file.cpp): a camera's intrinsics (YAML, JSON or
// XML: fx, fy, cx, cy, or OpenCV's camera_matrix) and the verification views' poses ("FILE x y z
// rx ry rz" lines). Errors are cli::UsageError (bad input) "--camera: FILE: problem",
// "POSES:LINE: problem".
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "siftservo/servo/geometry.hpp"
#include "siftservo/servo/identification.hpp"

namespace siftservo::demo {

/// Intrinsics for an image of width x height px from a camera file: a regular file of at most
/// 1 MiB nested at most 32 levels (checked before OpenCV parses it), no key given twice, plain
/// finite numbers, square pixels, the principal point inside the image, a stated size that is
/// the image's, a camera_matrix declared 3x3 before it is read.
[[nodiscard]] servo::Intrinsics read_camera_file(const std::string& file, int width, int height);

/// The verification views of a poses file: at most 256, each "FILE x y z rx ry rz" (the view
/// camera's pose in the reference camera frame, metres and a rotation vector in radians; '#'
/// comments), FILE relative to `dir`, every image of `size`.
[[nodiscard]] std::vector<servo::VerificationImage> read_view_poses(const std::string& dir, const std::string& poses,
                                                                    const cv::Size& size);

}  // namespace siftservo::demo
