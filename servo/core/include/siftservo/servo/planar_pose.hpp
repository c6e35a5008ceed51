// Relative pose of the camera from matched features on one plane: the reference features lie on
// the taught face (a plane known in the reference camera frame), the current features are their
// images now. Used by the staged controller's coarse, pose-based phase and for its residual
// estimate near the reference, where a pose from a couple of hundred points is well conditioned.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "siftservo/servo/basic_types.hpp"

namespace siftservo::servo {

/// The taught face in the reference camera frame: n . p = d for the points p on it (n unit,
/// pointing from the camera towards the face, d > 0 its distance).
struct FacePlane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double distance = 0.0;  ///< [m]
  /// The fronto-parallel plane at depth z (the paper's assumption for the moments, eq 9).
  static FacePlane fronto_parallel(double z) { return {Eigen::Vector3d::UnitZ(), z}; }
  /// Back-projects reference pixel (u, v) [px, relative to the principal point] onto the plane.
  [[nodiscard]] Eigen::Vector3d back_project(double u, double v, double lambda) const;
  /// The same plane in the frame of a camera at X_RV (this plane's frame R): n_V = R_VR n,
  /// d_V = d - n . t_RV.
  [[nodiscard]] FacePlane in_frame(const Eigen::Isometry3d& X_RV) const {
    return {X_RV.linear().transpose() * normal, distance - normal.dot(X_RV.translation())};
  }
};

struct PlanarPose {
  bool valid = false;
  /// The reference camera frame in the current camera frame: p_C = X_CR * p_R.
  Eigen::Isometry3d X_CR = Eigen::Isometry3d::Identity();
  double rms_px = 0.0;  ///< reprojection error over the points [px]
  int points = 0;
  std::string reason;  ///< why not valid
};

/// Pose from at least 4 correspondences of points on one plane (reference frame; points off one
/// plane, e.g. the triangulated features of a curved object, go to SQPnP directly) and their
/// current image positions (u, v relative to the principal point, focal lambda): OpenCV's IPPE
/// (both of its solutions; the one with the lower reprojection error, or the one nearer `prior`
/// when the two explain the points about equally well), SQPnP where IPPE fails, refined by
/// Levenberg-Marquardt. Never throws for degenerate input: valid is false with a reason.
PlanarPose estimate_planar_pose(std::span<const Eigen::Vector3d> points_R, std::span<const Eigen::Vector2d> image,
                                double lambda, const std::optional<Eigen::Isometry3d>& prior = std::nullopt);

/// Rotation vector theta*u of a rotation matrix (the axis times the angle, angle in [0, pi]).
Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& R);

}  // namespace siftservo::servo
