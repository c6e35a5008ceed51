// Model-based tracking for objects with too little texture for SIFT: the pose of the object's
// mesh from the image's edges, and virtual keypoints that hand that pose to the control laws.
//
// The tracker is the moving-edge scheme of model-based trackers (ViSP's vpMbEdgeTracker, Drummond
// and Cipolla's RAPiD lineage), on a triangle mesh instead of hand-made line models: at the
// predicted pose, the mesh's visible contour edges (silhouette edges, creases sharper than
// EdgeTrackerOptions::crease_angle, open borders; hidden ones dropped by a ray test against the
// mesh) are sampled every few pixels; each sample searches along its image normal for the
// strongest intensity gradient; a robust Gauss-Newton (Tukey weights) moves the pose to bring the
// samples onto what they found (point-to-line distances), with the prediction as a Gaussian prior
// (what the contour leaves free stays where the kinematics and the earlier frames put it). Three
// rounds of search and fit with a shrinking search range make one frame's track.
//
// The control laws servo on keypoints. EdgeModel::keypoints_at projects virtual points rigidly
// attached to the object (a grid on the taught face plane) at the tracked pose, with the
// orientation and scale a feature there would have: every law (the staged law's planar pose, the
// paper's moments, the confidence, the grasp stop) then runs on the tracked pose unchanged.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <limits>
#include <numbers>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "siftservo/servo/planar_pose.hpp"
#include "siftservo/servo/types.hpp"

namespace siftservo::servo {

/// What the edge tracker knows of an object: its mesh in the reference camera frame R (the
/// taught pose), and the virtual points whose projections drive the laws.
struct EdgeModel {
  std::vector<Eigen::Vector3d> vertices;      ///< [m] in R
  std::vector<std::array<int, 3>> triangles;  ///< vertex indices
  std::vector<Eigen::Vector3d> points;        ///< virtual points [m] in R (on the taught face plane)
  std::vector<Eigen::Vector3d> directions;    ///< unit, in R: each point's orientation direction
  double sigma = 3.0;                         ///< [px] the virtual features' scale at the reference

  [[nodiscard]] bool empty() const { return triangles.empty(); }
  /// The virtual points' keypoints seen from a camera at X_CR (R in the current camera frame):
  /// position, the orientation of the projected direction, the scale sigma z_R / z_C. At the
  /// identity they are the model's reference features.
  [[nodiscard]] std::vector<Keypoint> keypoints_at(const Eigen::Isometry3d& X_CR, const Intrinsics& intrinsics) const;
  /// Throws std::invalid_argument for indices out of range, non-finite values or mismatched sizes.
  void validate() const;
};

/// The edge model of a mesh given in the reference camera frame, its virtual points a `grid` x
/// `grid` lattice on `plane` over the middle 80 % of the mesh's image at the reference (the
/// whole face seen by `intrinsics`). Throws std::invalid_argument for an empty mesh or one not in
/// front of the camera.
[[nodiscard]] EdgeModel make_edge_model(std::vector<Eigen::Vector3d> vertices,
                                        std::vector<std::array<int, 3>> triangles, const FacePlane& plane,
                                        const Intrinsics& intrinsics, int grid = 5);

struct EdgeTrackerOptions {
  double crease_angle = 35.0 * std::numbers::pi / 180.0;  ///< [rad] sharper edges are image edges
  double sample_step = 4.0;                               ///< [px] along the projected edges
  int max_samples = 400;                                  ///< the step grows beyond this many
  double search_radius = 10.0;                            ///< [px] along the normal, first round
  double acquire_radius = 30.0;                           ///< [px] first round of an acquisition
  double min_gradient = 6.0;                              ///< [grey levels per px] an edge at least this strong
  int iterations = 6;                                     ///< Gauss-Newton iterations per round
  int min_inliers = 20;                                   ///< a track needs this many samples on edges ...
  double min_inlier_share = 0.35;                         ///< ... and this share of the visible samples
  /// [px] a sample's localisation noise (the edge's position against the mesh's): the weight of
  /// the samples against the prediction's prior, and the scale of the track's covariance. 1 px,
  /// though an edge is found to a few tenths: neighbouring samples of one edge share its errors
  /// (the mesh's facets against the true outline, the rendering's blur).
  double pixel_sigma = 1.0;
};

/// One frame's track.
struct EdgeTrack {
  bool ok = false;
  Eigen::Isometry3d X_CR = Eigen::Isometry3d::Identity();  ///< R in the current camera frame
  int samples = 0;                                         ///< visible contour samples
  int inliers = 0;                                         ///< samples the fit kept (weight above 0.5)
  double rms_px = 0.0;                                     ///< their point-to-edge rms
  /// The pose's uncertainty, as perturbations X_CR exp(xi) in R (translation [m], then the
  /// rotation vector [rad]): `information` what this frame's samples say (pixel_sigma^-2 J^T W
  /// J), `covariance` the posterior with the prior (infinite where neither constrains).
  Matrix6d information = Matrix6d::Zero();
  Matrix6d covariance = Matrix6d::Identity() * std::numeric_limits<double>::infinity();
  std::string reason;  ///< why not ok
};

class EdgeTracker {
 public:
  /// Throws std::invalid_argument for an invalid model or intrinsics.
  EdgeTracker(EdgeModel model, Intrinsics intrinsics, EdgeTrackerOptions options = {});

  /// The pose in `image` (8-bit gray, BGR or BGRA, the intrinsics' size) from the prediction,
  /// the maximum a posteriori pose with the prediction as a Gaussian prior of
  /// `prior_covariance` (perturbations in R as EdgeTrack::covariance; zero: a weak prior of 50 mm
  /// and 10 deg). `acquire`
  /// widens the first search (no earlier track to follow). Deterministic.
  [[nodiscard]] EdgeTrack track(const cv::Mat& image, const Eigen::Isometry3d& X_CR_predicted, bool acquire,
                                const Matrix6d& prior_covariance = Matrix6d::Zero()) const;

  /// The visible contour samples at a pose: points in R and their image normals (for tests and
  /// the annotated frames).
  struct Sample {
    Eigen::Vector3d P_R;
    Eigen::Vector2d pixel;                                   ///< projection, image pixels
    Eigen::Vector2d normal;                                  ///< unit, in the image
    Eigen::Vector3d direction_R = Eigen::Vector3d::UnitX();  ///< unit, its edge's direction in R
  };
  [[nodiscard]] std::vector<Sample> contour(const Eigen::Isometry3d& X_CR) const;
  /// What the whole visible contour at X_CR would say of the pose, every sample on its edge
  /// (pixel_sigma^-2 J^T J, as EdgeTrack::information): the best a track there can do.
  [[nodiscard]] Matrix6d information_at(const Eigen::Isometry3d& X_CR) const;

  [[nodiscard]] const EdgeModel& model() const { return model_; }

 private:
  struct Edge {
    int a = 0, b = 0;      ///< welded vertex indices
    int c1 = -1, c2 = -1;  ///< the adjacent faces' third vertices (-1: none)
    bool always = false;   ///< crease or border: an image edge wherever visible
  };
  [[nodiscard]] bool occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& P) const;

  EdgeModel model_;
  Intrinsics intrinsics_;
  EdgeTrackerOptions options_;
  std::vector<Eigen::Vector3d> welded_;
  std::vector<std::array<int, 3>> faces_;
  std::vector<Edge> edges_;
};

}  // namespace siftservo::servo
