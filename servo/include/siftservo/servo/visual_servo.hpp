// The perception-to-twist pipeline: one object, built once from a reference model, stepped with
// one image per control period (OpenCV's Tracker shape: construct, then update per frame; ViSP's
// vpServo task: the features and the law in one object).
//
//   image -> SIFT (the model's taught settings) or the fast pipeline (FeatureTracker)
//         -> matching against the model (the geometric check the model needs: homography for one
//            flat face, fundamental matrix otherwise)
//         -> the reference view or, for a law that has them, the additional view that matches best
//            (ViewSelector)
//         -> the control law (Controller with the model's face plane, depths and views, or any
//            ControlLaw) -> twist and typed diagnostics.
//
// This is the only place that wires these parts together: the command line's `servo`, the
// demonstrator's episode, the evaluation rig, the benchmarks and the Python module all hold one.
#pragma once

#include <memory>
#include <numbers>
#include <opencv2/core.hpp>
#include <optional>

#include "siftservo/servo/controller.hpp"
#include "siftservo/servo/edge_tracker.hpp"
#include "siftservo/servo/matcher.hpp"
#include "siftservo/servo/reference_model.hpp"
#include "siftservo/servo/sift_extractor.hpp"
#include "siftservo/servo/tracker.hpp"
#include "siftservo/servo/view_selection.hpp"

namespace siftservo::servo {

/// The online SIFT settings for a model: `base` with the detector settings teaching chose
/// (ReferenceModel::sift; files before format 3 have none, and `base` is used as it is).
[[nodiscard]] SiftOptions sift_options_for(const ReferenceModel& model, SiftOptions base = {});

/// The matcher settings for a model: `base`, with the homography check replaced by the
/// fundamental matrix for a model whose features do not fit one plane (a homography would reject
/// the features off its plane).
[[nodiscard]] MatcherOptions matcher_options_for(const ReferenceModel& model, MatcherOptions base = {});

/// The library's control law for a model: `options` with the image size of the model's camera,
/// the taught face plane, the per-feature depths of a model that is not one flat face, and (for
/// the staged law) the model's additional reference views.
[[nodiscard]] std::unique_ptr<Controller> make_controller(const ReferenceModel& model, ControllerOptions options);

/// A model the caller keeps alive for as long as the pipeline that refers to it (no copy, no
/// ownership): for a model held by value, like the episode's taught targets or the rig's model.
[[nodiscard]] inline std::shared_ptr<const ReferenceModel> borrowed(const ReferenceModel& model) {
  return std::shared_ptr<const ReferenceModel>(std::shared_ptr<void>(), &model);
}

struct VisualServoOptions {
  /// Online SIFT; the model's taught detector settings replace these (sift_options_for).
  SiftOptions sift{};
  /// Matching; the geometric check follows the model (matcher_options_for).
  MatcherOptions matcher{};
  /// The built-in law (make_controller); unused when a law is given to the constructor.
  ControllerOptions controller{};
  /// The fast pipeline (SIFT in the predicted region every few frames, tracked features between);
  /// unset: SIFT on the whole frame and matching every frame.
  std::optional<TrackerOptions> tracking;
  /// Online SIFT starts at the first octave teaching chose for the model
  /// (SiftSettings::first_octave: 0 skips OpenCV's doubled octave where the verified features do
  /// not come from it); false: `sift.first_octave` as given.
  bool first_octave_from_model = false;
  /// A model tracked by its edges: the object's pose is filtered as a static object (a Kalman
  /// filter on its offset from where the pose prior puts it). Standard deviations of that offset
  /// at the first frame, in the reference camera frame (its z the optical axis, down at the
  /// taught face): how far an object resting where it was taught may have slid (x, y [m]), risen
  /// or sunk (z [m]), tilted (about x and y [rad]) and turned on the table (about z [rad]); and of
  /// its change per step (how far it may move in one control period).
  double edge_prior_translation = 0.02;
  double edge_prior_height = 0.005;
  double edge_prior_tilt = 2.0 * std::numbers::pi / 180.0;
  double edge_prior_rotation = 10.0 * std::numbers::pi / 180.0;
  double edge_step_translation = 0.001;
  double edge_step_rotation = 0.5 * std::numbers::pi / 180.0;
};

/// CPU and wall time of one step's stages [ms].
struct ServoTimes {
  StageTime sift;     ///< SIFT extraction
  StageTime match;    ///< matching, the geometric check and the view selection
  StageTime track;    ///< Lucas-Kanade tracking (the fast pipeline's tracked frames)
  StageTime control;  ///< moments and the control law
};

/// What one step saw and commanded.
struct ServoOutput {
  ControlOutput control;  ///< the twist (camera frame, m and rad per control period), diagnostics, moments
  /// The frame's features: SIFT keypoints with descriptors, or the tracked features (no
  /// descriptors) on a tracked frame of the fast pipeline.
  KeypointSet current;
  MatchResult matched;     ///< the frame against the reference view's features
  ViewMatch driving;       ///< the matches that drove the law, and of which view (0: the reference view)
  bool sift_frame = true;  ///< `current` came from SIFT on this frame (false: tracked)
  /// A model with an edge model (ReferenceModel::edges): this frame's track of the mesh; `current`
  /// holds the virtual keypoints at the tracked pose (none when the track failed), and
  /// sift_frame is false. Unset for SIFT models.
  std::optional<EdgeTrack> edge_track;
  ServoTimes times;
};

/// The confidence of a residual estimate from an edge track: the track's posterior covariance
/// (near the reference, the camera's displacement is the offset of R), high when every axis'
/// standard deviation is within the options' bounds.
[[nodiscard]] Confidence edge_confidence(const EdgeTrack& track, const ConfidenceOptions& options);

/// The first frame's covariance of an edge-tracked object's offset (VisualServoOptions::edge_prior_*).
[[nodiscard]] Matrix6d initial_edge_covariance(const VisualServoOptions& options);
/// What a model tracked by its edges can resolve at the reference: its whole contour there, each
/// sample's noise `noise_factor` times EdgeTrackerOptions::pixel_sigma, with the first frame's
/// prior (VisualServoOptions::edge_prior_*). Teaching's check; low (empty) without an edge model.
[[nodiscard]] Confidence reference_edge_confidence(const ReferenceModel& model, const VisualServoOptions& options,
                                                   double noise_factor);

class VisualServo {
 public:
  /// The pipeline for `model` with the library's law (make_controller(model, options.controller)).
  /// Throws std::invalid_argument for a model without features or invalid options.
  explicit VisualServo(std::shared_ptr<const ReferenceModel> model, VisualServoOptions options = {});
  /// The same with another control law (an external baseline, a user's own).
  VisualServo(std::shared_ptr<const ReferenceModel> model, VisualServoOptions options, std::shared_ptr<ControlLaw> law);

  VisualServo(const VisualServo&) = delete;
  VisualServo& operator=(const VisualServo&) = delete;
  VisualServo(VisualServo&&) noexcept = default;
  VisualServo& operator=(VisualServo&&) noexcept = delete;
  ~VisualServo() = default;

  /// One control step on one frame (8-bit gray, BGR or BGRA, the size of the model's camera).
  /// Deterministic. Never throws for a frame without features: the law holds and says why.
  /// Throws std::invalid_argument for an image of the wrong size or type.
  ServoOutput step(const cv::Mat& image);

  /// Forgets everything earlier frames left: the law's state, the tracked features, the active view.
  void reset();
  /// Where the caller expects the object in the next frames: `homography` maps reference (u, v)
  /// to current (u, v) (both relative to the principal point), predicted from the kinematics and
  /// where the object was seen; the reference view's matches whose current keypoint lies more
  /// than `radius` px from its prediction are dropped before the law (another object's features:
  /// an identical copy or a look-alike beside the target). std::nullopt, or reset(), clears it.
  void set_region_prior(const std::optional<Eigen::Matrix3d>& homography, double radius = 0.0);
  /// Where the kinematics put the reference camera in the current camera frame (X_CR, the object
  /// where it was taught or last seen), for a model tracked by its edges: the first frame's track
  /// starts there, later ones from the last track moved by the camera's motion since. Ignored by
  /// SIFT models. std::nullopt, or reset(), clears it (the track then follows its last pose).
  void set_pose_prior(const std::optional<Eigen::Isometry3d>& X_CR);
  /// The reference view's matches the region prior dropped in the last step.
  [[nodiscard]] int dropped_by_prior() const { return dropped_by_prior_; }
  /// A 5-DOF arm's aggregated alpha/beta axis, for an arm whose available axis turns (forwarded
  /// to the law).
  void set_aggregate_axis(const Eigen::Vector2d& axis) { law_->set_aggregate_axis(axis); }

  [[nodiscard]] const ReferenceModel& model() const { return *model_; }
  /// The settings in use (after the model's adjustments).
  [[nodiscard]] const SiftOptions& sift_options() const { return extractor_.options(); }
  [[nodiscard]] const MatcherOptions& matcher_options() const { return matcher_.options(); }
  [[nodiscard]] ControlLaw& law() { return *law_; }
  [[nodiscard]] const ControlLaw& law() const { return *law_; }

 private:
  std::shared_ptr<const ReferenceModel> model_;
  SiftExtractor extractor_;
  Matcher matcher_;
  std::optional<FeatureTracker> tracker_;
  std::optional<ViewSelector> selector_;
  std::shared_ptr<ControlLaw> law_;
  std::optional<Eigen::Matrix3d> prior_;
  double prior_radius_ = 0.0;
  std::optional<EdgeTracker> edges_;
  std::optional<Eigen::Isometry3d> pose_prior_;
  std::optional<Eigen::Isometry3d> offset_;  ///< the last track relative to its frame's pose prior
  Matrix6d offset_covariance_ = Matrix6d::Zero();
  Matrix6d initial_covariance_ = Matrix6d::Zero(), step_covariance_ = Matrix6d::Zero();
  ConfidenceOptions confidence_options_;
  bool acquire_ = true;  ///< no track to follow: the next search is wide
  ServoOutput step_edges(const cv::Mat& image);
  int dropped_by_prior_ = 0;
};

}  // namespace siftservo::servo
