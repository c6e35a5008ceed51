// Basic types of the servo core: camera intrinsics, SIFT keypoints, matches and twists (Eigen only;
// the keypoint descriptors, an OpenCV matrix, are in siftservo/servo/types.hpp of the servo library).
//
// Conventions (pinned by tests):
//  - Camera frame: X right, Y down in the image, Z along the optical axis (towards the scene).
//  - (u, v): pixel coordinates relative to the principal point, u = x_px - cx, v = y_px - cy.
//  - phi: keypoint orientation in radians, (-pi, pi], measured in the image from +u towards +v
//    (clockwise as displayed, since v points down). Rotating the image content by +theta in the
//    same sense adds theta to every phi.
//  - sigma: keypoint scale in pixels (OpenCV's KeyPoint::size / 2).
//  - Twist: camera velocity expressed in the camera frame, linear in m/s, angular in rad/s
//    (or per control step when the loop integrates with dt = 1).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <stdexcept>
#include <string>
#include <vector>

namespace siftservo::servo {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using RowVector6d = Eigen::Matrix<double, 1, 6>;

/// Pinhole intrinsics in pixels. The moments assume square pixels (fx == fy == lambda, the paper's
/// focal length); validate() rejects anything else.
struct Intrinsics {
  double fx = 300.0;  ///< focal length along x [px]
  double fy = 300.0;  ///< focal length along y [px]
  double cx = 160.0;  ///< principal point x [px], image column
  double cy = 120.0;  ///< principal point y [px], image row
  int width = 320;    ///< image width [px]
  int height = 240;   ///< image height [px]

  /// The paper's lambda: focal length in pixels.
  [[nodiscard]] double lambda() const { return fx; }
  /// Throws std::invalid_argument naming the offending value.
  void validate() const;
  /// 3x3 camera matrix K.
  [[nodiscard]] Eigen::Matrix3d matrix() const;
};

/// One SIFT feature F_i = (u_i, v_i, phi_i, sigma_i) of the paper, see the notes at the top of this file.
struct Keypoint {
  double u = 0.0;      ///< [px] relative to the principal point
  double v = 0.0;      ///< [px] relative to the principal point
  double phi = 0.0;    ///< [rad] orientation, (-pi, pi], from +u towards +v
  double sigma = 1.0;  ///< [px] scale
  float response = 0.0F;
  int octave = 0;
};

/// A correspondence between reference feature `reference` and current feature `current`.
struct Match {
  int reference = -1;
  int current = -1;
  float distance = 0.0F;  ///< descriptor L2 distance
};

/// Camera twist in the camera frame: (T_x, T_y, T_z, omega_alpha, omega_beta, omega_gamma).
struct Twist {
  Vector6d value = Vector6d::Zero();
  [[nodiscard]] Eigen::Vector3d linear() const { return value.head<3>(); }
  [[nodiscard]] Eigen::Vector3d angular() const { return value.tail<3>(); }
};

/// Index of each degree of freedom / visual feature (x, y, z, alpha, beta, gamma).
enum Axis : int { kX = 0, kY = 1, kZ = 2, kAlpha = 3, kBeta = 4, kGamma = 5 };
inline constexpr const char* kAxisNames[6] = {"x", "y", "z", "alpha", "beta", "gamma"};

}  // namespace siftservo::servo
