// Basic types of the simulator: errors, poses, the pinhole camera.
//
// Conventions (pinned by tests):
//  - SI units: metres, radians, seconds. World frame W: Z up, the table top is a plane z = const.
//  - Poses are named with both frames: X_WC is the camera C expressed in the world W, so a point
//    p_C in camera coordinates is p_W = X_WC * p_C.
//  - Camera frame C (OpenCV): X right in the image, Y down in the image, Z along the optical axis.
//  - Image pixel (col, row) = (x, y): pixel centres at integer coordinates, (0, 0) the centre of
//    the top-left pixel, rows top-down.
//  - Roll-pitch-yaw: R = Rz(yaw) * Ry(pitch) * Rx(roll), rotations about the fixed parent axes
//    X, then Y, then Z.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <stdexcept>
#include <string>

namespace siftservo::sim {

/// The one error type of the sim library for bad input (files, scenes, arguments). Its message
/// names the file (when there is one), the key or element, and the problem.
class SimError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Pose from a translation [m] and roll-pitch-yaw angles [rad], R = Rz(yaw) Ry(pitch) Rx(roll).
[[nodiscard]] Eigen::Isometry3d pose_from_xyz_rpy(double x, double y, double z, double roll, double pitch, double yaw);
/// Inverse of pose_from_xyz_rpy for the rotation: returns (roll, pitch, yaw) [rad],
/// pitch in [-pi/2, pi/2].
[[nodiscard]] Eigen::Vector3d rpy_from_rotation(const Eigen::Matrix3d& R);

/// Interpolates between two poses: linear in translation, slerp in rotation; s in [0, 1].
[[nodiscard]] Eigen::Isometry3d interpolate_pose(const Eigen::Isometry3d& X_a, const Eigen::Isometry3d& X_b, double s);

/// Pinhole camera in pixels, with the clip range used by the renderer.
/// A point p_C = (X, Y, Z), Z > 0, projects to x = fx X/Z + cx, y = fy Y/Z + cy (pixel centres
/// at integers, see the header notes).
struct PinholeCamera {
  double fx = 300.0;   ///< focal length along x [px]
  double fy = 300.0;   ///< focal length along y [px]
  double cx = 159.5;   ///< principal point x [px], column
  double cy = 119.5;   ///< principal point y [px], row
  int width = 320;     ///< image width [px]
  int height = 240;    ///< image height [px]
  double near = 0.01;  ///< near clip distance along Z [m]
  double far = 10.0;   ///< far clip distance along Z [m]

  /// Throws SimError naming the offending value (non-finite, fx <= 0, near >= far, ...).
  void validate() const;
  /// Pinhole projection of a point in camera coordinates; nullopt when Z <= 0.
  [[nodiscard]] std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_C) const;
  /// Camera with the principal point at the image centre and the given horizontal focal length.
  [[nodiscard]] static PinholeCamera centred(int width, int height, double f);
};

}  // namespace siftservo::sim
