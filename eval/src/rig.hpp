// The evaluation rig: one textured object seen by a free-flying eye-in-hand camera (the paper's
// "virtual reality simulation with a camera moving freely in 6-DOF"), rendered with the EGL
// renderer, with SIFT extraction, matching against a taught reference model and one of the
// controllers. The camera integrates the commanded twist (an ideal arm); ground truth is used only
// for teaching and for the task-space error in the logs.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "siftservo/servo/controller.hpp"
#include "siftservo/servo/matcher.hpp"
#include "siftservo/servo/reference_model.hpp"
#include "siftservo/servo/sift_extractor.hpp"
#include "siftservo/servo/tracker.hpp"
#include "siftservo/servo/visual_servo.hpp"
#include "siftservo/sim/renderer.hpp"
#include "siftservo/synth/synthetic_servo.hpp"

namespace siftservo::eval {

struct RigOptions {
  std::string asset = "book";  ///< generated asset whose top face (+z) is the planar target
  int width = 320;
  int height = 240;
  double focal = 300.0;      ///< [px]
  double z_ref = 0.13;       ///< [m] reference distance to the textured face
  double tilt = 0.0;         ///< [rad] tilt of the face to the reference image plane
  double noise_sigma = 1.0;  ///< grey levels of Gaussian pixel noise per frame
  /// Samples per pixel along each axis (sim::SceneView::pixel_samples); 1, the pixel centre, is
  /// what the rig's parts of the report were measured with (scene files default to 2).
  int pixel_samples = 1;
  int verification_views = 8;
  /// Additional reference views (large-view servoing): rings at these tilts off the face normal
  /// [deg], `reference_view_azimuths` views each, at `reference_view_distance` times z_ref from
  /// the face centre, each identified with `reference_view_verification` verification views.
  /// Empty tilts: the reference view only.
  std::vector<double> reference_view_tilts_deg{30.0, 50.0, 65.0};
  int reference_view_azimuths = 6;
  double reference_view_distance = 1.3;
  int reference_view_verification = 4;
  /// SIFT's first octave for teaching and online (servo::SiftOptions::first_octave).
  int first_octave = -1;
  std::uint64_t seed = 1;
};

/// A static occluder: a dark plate just above the face, hiding the share `hidden` of its width
/// (from the -x side), or a plate in front of the camera hiding everything while `total` is set.
struct Occlusion {
  double hidden = 0.0;  ///< 0..1
  bool total = false;
};

/// A twist source: one of the library's control laws or an external baseline (ViSP), driven by
/// the rig's servo::VisualServo (a fresh law for each episode).
using TwistFunction = std::shared_ptr<servo::ControlLaw>;

/// A stateless law from a function (the external baselines).
class FunctionLaw final : public servo::ControlLaw {
 public:
  using Step =
      std::function<servo::ControlOutput(const servo::MatchSet& matches, std::span<const servo::Keypoint> current)>;
  explicit FunctionLaw(Step step) : step_(std::move(step)) {}
  servo::ControlOutput step(const servo::MatchSet& matches, std::span<const servo::Keypoint> current) override {
    return step_(matches, current);
  }
  void reset() override {}

 private:
  Step step_;
};

struct EpisodeOptions {
  double start[6] = {-0.050, -0.060, 0.050, 0.40142572795869574, 0.0, -1.0471975511965976};  ///< m, rad
  int max_iterations = 150;
  int total_occlusion_from = -1;  ///< first iteration of a total occlusion (-1: none)
  int total_occlusion_length = 0;
  double hidden = 0.0;        ///< static partial occlusion share
  int lost_timeout = 30;      ///< iterations holding (no or too few features) before the episode fails
  double tolerance_mm = 1.0;  ///< success: final task error within these
  double tolerance_deg = 0.5;
  bool keep_log = true;
  /// Start pose of the camera relative to the reference camera; unset: `start` (task frame).
  std::optional<Eigen::Isometry3d> start_pose;
  /// Matching for this episode; unset: the rig's (the library's defaults).
  std::optional<servo::MatcherOptions> matcher;
  /// Perception through the fast pipeline (servo::FeatureTracker: SIFT in the predicted region
  /// every few frames, tracked features between); unset: full-frame SIFT and brute-force
  /// matching every frame.
  std::optional<servo::TrackerOptions> tracker;
  /// Online SIFT's first octave (servo::SiftOptions::first_octave); unset: the rig's (-1).
  std::optional<int> first_octave;
};

/// Time spent per stage over an episode (render is the simulator's, not the loop's).
struct EpisodeTimes {
  servo::StageTime render;
  servo::StageTime sift;
  servo::StageTime match;
  servo::StageTime track;
  servo::StageTime control;  ///< moments and the control law (the controller's step)
  int frames = 0;
  int sift_frames = 0;
};

struct IterationLog {
  int iteration = 0;
  synth::TaskError task;
  servo::Vector6d feature_error = servo::Vector6d::Zero();
  double point_error_rms = 0.0;  ///< [px]
  int detected = 0;
  int matched = 0;
  int used = 0;
};

struct EpisodeResult {
  bool success = false;
  int iterations = 0;
  int iterations_to_tolerance = -1;
  synth::TaskError final_error;
  double path_length_mm = 0.0;
  double straight_line_mm = 0.0;
  int min_matched = 0;
  int start_matched = 0;  ///< verified matches in the first frame (0: a blind start)
  std::string failure;
  /// Why it failed, one of: "lost from view" (the object left the image after it was seen),
  /// "too few features" (holding with some but too few), "not found" (never seen: a blind start
  /// whose search failed), "stall" (it stopped away from the reference), "timeout" (still moving
  /// at the last iteration), "diverged"; empty on success.
  std::string failure_class;
  std::vector<IterationLog> log;
  EpisodeTimes times;
};

class Rig {
 public:
  /// Builds the scene, renders the reference view and the verification views, and identifies the
  /// reference features (section II). Throws sim::SimError when the asset cannot be loaded.
  Rig(const RigOptions& options, sim::Renderer& renderer);

  [[nodiscard]] const RigOptions& options() const { return options_; }
  [[nodiscard]] const servo::ReferenceModel& model() const { return model_; }
  [[nodiscard]] const servo::Intrinsics& intrinsics() const { return intrinsics_; }
  /// Reference camera in world.
  [[nodiscard]] const Eigen::Isometry3d& X_WR() const { return X_WR_; }
  /// The face frame (origin at the face centre, z along its outward normal) in the reference camera.
  [[nodiscard]] Eigen::Isometry3d X_RF() const { return X_WR_.inverse() * X_W_face_; }
  /// The face's extent along its x and y axes [m].
  [[nodiscard]] const Eigen::Vector2d& face_size() const { return face_size_; }

  /// Renders the camera at X_RC (relative to the reference camera).
  cv::Mat render(const Eigen::Isometry3d& X_RC, const Occlusion& occlusion, std::uint64_t frame);
  [[nodiscard]] servo::KeypointSet extract(const cv::Mat& image) const;
  [[nodiscard]] servo::MatchResult match(const servo::KeypointSet& current) const;
  /// The same with other matching options.
  [[nodiscard]] servo::MatchResult match(const servo::KeypointSet& current, const servo::MatcherOptions& options) const;

  /// One servo episode from options.start with the given twist source.
  EpisodeResult run(const EpisodeOptions& options, const TwistFunction& controller);
  /// A twist source from one of the library's controllers.
  [[nodiscard]] TwistFunction controller(const servo::ControllerOptions& options) const;
  /// The rig's pipeline (its SIFT settings; its matching, or `matcher`; the fast pipeline when
  /// `tracker` is set) around `law`. The rig must outlive it.
  [[nodiscard]] servo::VisualServo pipeline(const TwistFunction& law,
                                            const std::optional<servo::MatcherOptions>& matcher = {},
                                            const std::optional<servo::TrackerOptions>& tracker = {},
                                            std::optional<int> first_octave = std::nullopt) const;

 private:
  RigOptions options_;
  sim::Renderer& renderer_;
  sim::SceneView base_;
  servo::Intrinsics intrinsics_;
  Eigen::Isometry3d X_WR_;
  Eigen::Isometry3d X_W_face_;  ///< the textured face's centre, z along its normal
  Eigen::Vector2d face_size_;
  std::shared_ptr<const sim::Model> plate_;
  servo::SiftExtractor extractor_;
  servo::Matcher matcher_;
  servo::ReferenceModel model_;
};

}  // namespace siftservo::eval
