// Small geometric helpers shared by the servo library: angle wrapping, circular means,
// rotations of image points and the SE(3) pose composition used by the servo loop.
#pragma once

#include <span>

#include "siftservo/servo/basic_types.hpp"

namespace siftservo::servo {

/// Wraps an angle into (-pi, pi].
double wrap_angle(double angle);

/// Circular mean of angles (atan2 of summed sines and cosines) and the resultant length
/// R = |sum exp(i a_k)| (0 when the angles cancel; n when they all agree).
struct CircularMean {
  double mean = 0.0;
  double resultant = 0.0;
};
CircularMean circular_mean(std::span<const double> angles);

/// 2D rotation by angle (counter-clockwise in the (u, v) coordinate system, i.e. from +u to +v).
Eigen::Matrix2d rotation2d(double angle);

/// Rotation about x, y, z (right-handed, radians).
Eigen::Matrix3d rotation_x(double angle);
Eigen::Matrix3d rotation_y(double angle);
Eigen::Matrix3d rotation_z(double angle);

/// Applies a camera twist for one step of length dt: X_WC_new = X_WC * exp(twist * dt),
/// with the twist in the camera frame (the exponential map of SE(3)).
Eigen::Isometry3d integrate_twist(const Eigen::Isometry3d& X_WC, const Vector6d& twist, double dt);

/// Skew-symmetric matrix [t]x.
Eigen::Matrix3d skew(const Eigen::Vector3d& t);

}  // namespace siftservo::servo
