// Automatic identification of robust SIFT features (paper section II): reject ambiguous
// candidates, verify the rest in views at known poses by keypoint orientation and the epipolar
// constraint, keep those that pass in enough views.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "siftservo/servo/reference_model.hpp"
#include "siftservo/servo/sift_extractor.hpp"
#include "siftservo/servo/types.hpp"

namespace siftservo::servo {

/// Features of one verification view and where it was taken.
struct VerificationView {
  KeypointSet keypoints;
  /// Pose of the view camera in the reference camera frame: p_R = X_RV * p_V [m].
  Eigen::Isometry3d X_RV = Eigen::Isometry3d::Identity();
};

/// The same, as an image still to be processed by a SiftExtractor.
struct VerificationImage {
  cv::Mat image;
  Eigen::Isometry3d X_RV = Eigen::Isometry3d::Identity();
};

struct IdentificationOptions {
  // Stage (a): ambiguity. Candidates i, j (both) are rejected when their descriptor distance
  // d_ij < max(ambiguity_distance, ambiguity_norm_ratio * (|d_i| + |d_j|) / 2,
  //            ambiguity_median_ratio * median_k(nn_k)),
  // nn_k being each candidate's distance to its nearest other candidate. The norm form is the
  // absolute criterion: a pair closer than a quarter of a descriptor's length cannot be told
  // apart by the online ratio test once viewpoint and noise move a match by as much (true matches
  // lie 50-150 apart on OpenCV's 512-norm scale; unrelated features 250-450). It holds on
  // repetitive texture, where every feature has a twin and the median form collapses to zero.
  // Both forms are independent of the descriptor scale (OpenCV's SIFT rows have norm ~512, unit
  // vectors norm 1).
  double ambiguity_distance = 0.0;      ///< absolute L2 threshold (0 = off)
  double ambiguity_norm_ratio = 0.25;   ///< share of the pair's mean descriptor norm (0 = off)
  double ambiguity_median_ratio = 0.5;  ///< share of the median nn distance (0 = off)

  // Stage (b): verification in each view.
  double match_ratio = 0.8;                                        ///< Lowe ratio for matching candidates into a view
  double orientation_tolerance = 20.0 * std::numbers::pi / 180.0;  ///< [rad]
  double epipolar_threshold = 2.0;                                 ///< largest distance to the epipolar line [px]

  // Stage (c): a candidate is kept when it passed in at least this share of the views.
  double min_view_share = 0.75;

  /// Structure: each verified feature's depth is triangulated along its reference ray from the
  /// views it passed in; the model is planar when the rms distance of those points from their
  /// best-fitting plane is at most this share of z_ref (the depth noise of 30 mm baselines at
  /// z_ref is about 0.5 % of it).
  double planar_tolerance = 0.015;
};

/// Runs stages (a)-(c) on the candidates `reference` (features of the reference image) and the
/// verification views (same camera `intrinsics`). Returns the verified features in candidate
/// order with their stats and the report. Deterministic. Without views, stage (c) keeps every
/// candidate that survived stage (a). Throws std::invalid_argument on inconsistent input
/// (descriptor rows vs keypoints, non-positive z_ref, options out of range).
///
/// Epipolar geometry: P_V = R P_R + t with R = R_RV^T, t = -R_RV^T t_RV; E = [t]x R;
/// F = K^-T E K^-1 on pixel coordinates (u + cx, v + cy); the distance is that of the view point to
/// the line F x_R. For a view with (almost) no translation (|t| < 1e-9 m) the constraint becomes
/// the homography K R K^-1 and the distance is that to the predicted point.
[[nodiscard]] ReferenceModel identify_features(const KeypointSet& reference, const Intrinsics& intrinsics, double z_ref,
                                               const std::vector<VerificationView>& views,
                                               const IdentificationOptions& options = {});

/// The same, extracting the features of the reference and view images with `extractor`.
[[nodiscard]] ReferenceModel identify_features(const cv::Mat& reference_image, const Intrinsics& intrinsics,
                                               double z_ref, const std::vector<VerificationImage>& views,
                                               const SiftExtractor& extractor,
                                               const IdentificationOptions& options = {});

/// Teaching adapts SIFT to the object and light: a dim or low-contrast print gives few
/// keypoints at the default contrast threshold. The threshold is lowered step by step (and the
/// octave layers raised once at the lowest threshold) until identification keeps
/// `target_features` verified features; the first setting that reaches it is kept (the
/// strongest features), else the one that kept the most.
struct SiftAdaptation {
  bool enabled = true;
  int target_features = 150;
  double step = 0.7;  ///< factor of the threshold from one try to the next
  double min_contrast_threshold = 0.005;
  int max_octave_layers = 5;  ///< tried last, at the lowest threshold (0: never)
};

/// The first octave the verified features need (SiftSettings::first_octave): 0 when at most
/// `max_share` of them come from OpenCV's doubled octave (Keypoint::octave -1) and at least
/// `min_remaining` do not, so that online SIFT can skip it; -1 otherwise. `share` (optional)
/// receives the share from the doubled octave.
[[nodiscard]] int choose_first_octave(const KeypointSet& verified, double max_share = 0.25, int min_remaining = 40,
                                      double* share = nullptr);

/// One setting tried by identify_features_adaptive.
struct SiftTrial {
  SiftSettings settings;
  int candidates = 0;
  int verified = 0;
};

/// identify_features over images with the settings search of SiftAdaptation, starting from
/// `sift` (its settings first; `reference_mask` limits the reference image's candidates, empty:
/// none). The model's `sift` holds the chosen settings (with choose_first_octave of the verified
/// features); `trials` (optional) receives every try
/// in order, the chosen one last-but-not-necessarily: see describe_trials.
[[nodiscard]] ReferenceModel identify_features_adaptive(const cv::Mat& reference_image, const cv::Mat& reference_mask,
                                                        const Intrinsics& intrinsics, double z_ref,
                                                        const std::vector<VerificationImage>& views,
                                                        const SiftOptions& sift, const IdentificationOptions& options,
                                                        const SiftAdaptation& adaptation,
                                                        std::vector<SiftTrial>* trials = nullptr);

/// One line on the search: "SIFT contrast 0.04: 23 verified, 0.028: 61 verified (target 60):
/// chose contrast 0.028, 3 layers".
[[nodiscard]] std::string describe_trials(const std::vector<SiftTrial>& trials, const SiftSettings& chosen,
                                          int target_features);

/// An additional reference view (large-view servoing): identifies the features of `image`, taken
/// from pose X_RV relative to the reference camera of `model`, with verification images around it
/// (their poses relative to the view's camera), and keeps those on the taught face: the feature's
/// ray meets the face plane (model.face_plane()) in front of the view, and that point lies where
/// the reference view saw the object's verified features (the bounding box of model.features,
/// grown by `margin` of its size on each side). Throws std::invalid_argument like identify_features.
[[nodiscard]] ReferenceView identify_reference_view(const cv::Mat& image, const Eigen::Isometry3d& X_RV,
                                                    const std::vector<VerificationImage>& views,
                                                    const ReferenceModel& model, const SiftExtractor& extractor,
                                                    const IdentificationOptions& options = {}, double margin = 0.05);

/// Camera poses of the additional reference views around the reference pose: for every tilt (the
/// view's position off the face normal through the face centre `centre_R`, a point of the
/// reference camera frame on its optical axis) `azimuths` views evenly around it, at `distance`
/// times the reference distance from the centre, each looking at the centre with the reference
/// camera's x axis as nearly kept as possible.
[[nodiscard]] std::vector<Eigen::Isometry3d> reference_view_poses(const FacePlane& plane,
                                                                  const std::vector<double>& tilts, int azimuths,
                                                                  double distance);

/// Renders the additional view at X_RV (in the reference camera frame), or, with X_VW, its
/// verification view at X_RV X_VW, with noise seed `frame`.
using ViewRenderer = std::function<cv::Mat(const Eigen::Isometry3d& X_RV, const std::optional<Eigen::Isometry3d>& X_VW,
                                           std::uint64_t frame)>;

/// Where the additional reference views are and how each is verified (teaching's one path for
/// them, used by the demonstrator and the evaluation rig).
struct ReferenceViewTeaching {
  std::vector<double> tilts;  ///< [rad] rings off the face normal (reference_view_poses); empty: none
  int azimuths = 6;           ///< views per ring
  double distance = 1.3;      ///< times the reference distance from the face centre
  /// The verification views of each additional view, as poses X_VW relative to it.
  std::vector<Eigen::Isometry3d> verification;
  int min_features = 8;  ///< a view with fewer verified features is left out
};

/// Adds the additional reference views to `model` (its features and face plane already taught):
/// for each pose of reference_view_poses, the verification views around it are rendered first
/// (seeds first_frame + 1, + 2, ...), then the view itself, and the view is identified
/// (identify_reference_view). Returns the next unused frame seed.
std::uint64_t teach_reference_views(ReferenceModel& model, const ViewRenderer& render,
                                    const ReferenceViewTeaching& teaching, const SiftExtractor& extractor,
                                    const IdentificationOptions& options, std::uint64_t first_frame);

/// Distance [px] of view pixel x_V from the epipolar line of reference pixel x_R, for the view at
/// pose X_RV (see identify_features for the conventions). Exposed for tests and diagnostics.
[[nodiscard]] double epipolar_distance(const Eigen::Vector2d& x_R, const Eigen::Vector2d& x_V,
                                       const Eigen::Isometry3d& X_RV, const Intrinsics& intrinsics);

}  // namespace siftservo::servo
