// A synthetic planar textured object: 3D points on a plane that each carry a physical size and
// an in-plane direction, seen by a pinhole camera. The projection gives SIFT-like keypoints whose
// scale follows sigma = lambda * size / Z (the paper's K / z law, Fig. 4) and whose orientation is
// the image direction of the point's in-plane direction (so it follows the image rotation and the
// perspective distortion). No rendering: this scene tests the servo mathematics alone.
//
// Frames: the world frame is the reference camera frame R (X right, Y down, Z forward). The plane
// passes through (0, 0, z_ref) and is tilted by `tilt` about the reference camera's x axis.
#pragma once

#include <cstdint>
#include <vector>

#include "siftservo/servo/basic_types.hpp"

namespace siftservo::synth {

struct PlanarSceneOptions {
  servo::Intrinsics intrinsics{};  ///< default 320x240, lambda = 300 px
  double z_ref = 0.13;             ///< [m] reference depth of the plane centre
  double tilt = 0.0;               ///< [rad] plane tilt about the reference camera x axis
  double width = 0.16;             ///< [m] plane extent along its first axis
  double height = 0.12;            ///< [m] plane extent along its second axis
  int n_points = 100;              ///< points on the plane
  double min_size = 0.0015;        ///< [m] physical keypoint size (sigma = lambda size / Z)
  double max_size = 0.005;         ///< [m]
  double border_px = 2.0;          ///< keypoints closer than this to the image edge are not seen
  std::uint64_t seed = 1;
};

struct ScenePoint {
  Eigen::Vector3d position_R;   ///< [m] in the reference camera frame
  Eigen::Vector3d direction_R;  ///< unit in-plane direction carried as keypoint orientation
  double size = 0.0;            ///< [m]
};

/// What a camera sees of the scene: keypoints with ground-truth ids, depths and the inverse-depth
/// gradient (d(1/Z)/dx, d(1/Z)/dy over normalised coordinates) at each keypoint.
struct Observation {
  std::vector<servo::Keypoint> keypoints;
  std::vector<int> ids;  ///< index into PlanarScene::points()
  std::vector<double> depth;
  std::vector<Eigen::Vector2d> inverse_depth_gradient;
};

class PlanarScene {
 public:
  explicit PlanarScene(const PlanarSceneOptions& options);

  /// Noise-free projection into a camera at pose X_RC (camera in the reference frame).
  [[nodiscard]] Observation observe(const Eigen::Isometry3d& X_RC) const;

  [[nodiscard]] const std::vector<ScenePoint>& points() const { return points_; }
  [[nodiscard]] const PlanarSceneOptions& options() const { return options_; }
  /// Plane normal in the reference frame (pointing away from the reference camera).
  [[nodiscard]] Eigen::Vector3d normal_R() const { return normal_R_; }

 private:
  PlanarSceneOptions options_;
  std::vector<ScenePoint> points_;
  Eigen::Vector3d normal_R_;
};

}  // namespace siftservo::synth
