// The reference model of one object (paper section II): the SIFT features verified at the taught
// reference pose, the reference depth z*, and what the automatic identification rejected and why.
// Saved to and loaded from a versioned text file, see docs/reference-model-format.md.
#pragma once

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "siftservo/servo/edge_tracker.hpp"
#include "siftservo/servo/planar_pose.hpp"
#include "siftservo/servo/sift_extractor.hpp"
#include "siftservo/servo/types.hpp"

namespace siftservo::servo {

/// What one verification view did to the candidates that reached it.
struct ViewReport {
  int matched = 0;               ///< candidates matched into the view (ratio test + uniqueness)
  int rejected_orientation = 0;  ///< ... of those, inconsistent with the view's overall rotation
  int rejected_epipolar = 0;     ///< ... of the rest, too far from their epipolar line
  int passed = 0;                ///< matched - rejected_orientation - rejected_epipolar
  double rotation = 0.0;         ///< the view's overall keypoint rotation [rad]
};

/// Counts per identification stage (the paper's Fig. 2: dots -> 26 -> 16).
struct IdentificationReport {
  int candidates = 0;             ///< features extracted in the reference image
  int after_ambiguity = 0;        ///< ... not too similar to another candidate (stage a)
  int after_verification = 0;     ///< ... that passed in enough verification views (stage c)
  std::vector<ViewReport> views;  ///< one per verification view, in the given order (stage b)
};

/// Per-feature record of the verification.
struct FeatureStats {
  int candidate_index = -1;  ///< row of this feature in the candidate (reference image) set
  int views_matched = 0;     ///< verification views in which it was matched
  int views_passed = 0;      ///< ... and passed the orientation and epipolar checks
};

/// Thrown by ReferenceModel::load (and save) for any file problem; the message names the file,
/// the line (where there is one) and the problem.
class ModelFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An additional reference view for large-view servoing (the paper's section VI): the features
/// identified in an image taken from another known pose around the object.
struct ReferenceView {
  Eigen::Isometry3d X_RV = Eigen::Isometry3d::Identity();  ///< the view's camera in the reference camera frame
  KeypointSet features;                                    ///< its verified features
};

struct ReferenceModel {
  Intrinsics intrinsics;            ///< camera of the reference image
  double z_ref = 0.0;               ///< reference depth z* of the object plane [m]
  KeypointSet features;             ///< the verified features, in candidate order
  std::vector<FeatureStats> stats;  ///< one per feature
  IdentificationReport report;
  /// The taught face in the reference camera frame (format 1 files: fronto-parallel at z_ref).
  FacePlane plane;
  /// Additional reference views around the reference pose (empty: the reference view only).
  std::vector<ReferenceView> views;
  /// The SIFT settings of teaching (unset in files before format 3: the extractor's own).
  std::optional<SiftSettings> sift;
  /// Structure from the verification views (format 3; earlier files: planar, no depths): the
  /// depth of each verified feature in the reference camera [m] (triangulated along its
  /// reference ray; NaN where no view had parallax), whether the features fit one plane and
  /// the rms distance [m] from the best-fitting plane.
  std::vector<double> depths;
  bool planar = true;
  double plane_rms = 0.0;
  /// Model-based tracking (format 4): the object's mesh in the reference camera frame, for an
  /// object whose texture kept too few verified features. `features` are then its virtual
  /// keypoints at the reference (EdgeModel::keypoints_at the identity, zero descriptors): the
  /// pipeline tracks the mesh's edges instead of matching SIFT. Unset: SIFT.
  std::optional<EdgeModel> edges;

  /// `plane`, or the fronto-parallel plane at z_ref where none was set (distance 0).
  [[nodiscard]] FacePlane face_plane() const {
    return plane.distance > 0.0 ? plane : FacePlane::fronto_parallel(z_ref);
  }

  /// Writes the model in format version 3, or 4 with an edge model; the round trip through load()
  /// is bit exact.
  /// Throws ModelFileError when the file cannot be written.
  void save(const std::filesystem::path& path) const;

  /// Reads a model written by save() (format 3 or 4) or by earlier versions (format 2: no SIFT
  /// settings; format 1: no face plane, no additional views either). Throws ModelFileError naming the file, line and
  /// problem: missing file, wrong header or version, truncated or malformed lines, non-finite numbers, wrong descriptor
  /// length, inconsistent counts.
  [[nodiscard]] static ReferenceModel load(const std::filesystem::path& path);
};

/// The newest file format version ReferenceModel::save writes (4, for a model with an edge model;
/// others are written in format 3, which builds before the edge model read).
inline constexpr int kReferenceModelFormatVersion = 4;

}  // namespace siftservo::servo
