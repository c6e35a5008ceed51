// Teaching (paper section II): for each target, the pre-grasp pose (camera above the object's top
// face at z_ref, looking down, jaws across the narrower side), the reference image, verification
// views around it at poses known from the simulator, the automatic feature identification and
// the saved reference model.
//
// Teaching places the camera at the taught poses directly: it is the demonstration of the
// reference pose (the paper's teach-in). Only the servo phase of an episode must not teleport.
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include "siftservo/demo/scenario.hpp"
#include "siftservo/grasp/sequencer.hpp"
#include "siftservo/servo/reference_model.hpp"
#include "siftservo/servo/sift_extractor.hpp"
#include "siftservo/sim/renderer.hpp"
#include "siftservo/sim/world.hpp"

namespace siftservo::demo {

/// Where a target is grasped from, from its ground-truth pose at teaching time.
struct TargetGeometry {
  Eigen::Isometry3d X_WR = Eigen::Isometry3d::Identity();  ///< reference (pre-grasp) camera pose
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();  ///< object pose when taught
  double top_height = 0.0;                                 ///< [m] world z of the object's top face
  double object_height = 0.0;                              ///< [m] above the table
  double width_across = 0.0;                               ///< [m] object extent along the jaw (camera x) direction
  double length_along = 0.0;                               ///< [m] object extent along camera y (the pads' width)
  /// Where the grasp succeeds around the reference (grasp::capture_region): the grasp stop's region.
  grasp::CaptureRegion capture;
  /// [m] from the pre-grasp camera pose down the optical axis to the grasp pose (the sequencer's
  /// approach_offset): fingertips `grasp_depth` below the top face.
  double approach_offset = 0.0;
};

struct TaughtTarget {
  std::string name;
  TargetGeometry geometry;
  servo::ReferenceModel model;
  bool loaded = false;               ///< read from a saved file instead of identified now
  std::filesystem::path model_file;  ///< where the model was saved or read
  std::string provenance;            ///< hash of what it was taught from (provenance_hash)
  std::string reteach_reason;        ///< why a saved model was not reused (empty: none was found or it was reused)
  /// What teaching chose for SIFT and why (servo::describe_trials); empty for a loaded model.
  std::string sift_report;
  /// Reference camera pose in the object frame, X_OR = X_WO^-1 X_WR (ground truth for logs).
  [[nodiscard]] Eigen::Isometry3d X_OR() const { return geometry.X_WO.inverse() * geometry.X_WR; }
};

/// The world a scenario is taught in: the scene's objects settled for the scene's settle time,
/// without the occluders when the teach options hide them.
[[nodiscard]] std::unique_ptr<sim::World> make_teach_world(const Scenario& scenario);

/// Pre-grasp geometry of one target in a (settled) world.
[[nodiscard]] TargetGeometry target_geometry(const Scenario& scenario, const sim::World& world,
                                             const TargetSpec& target);

/// Poses X_RV of the verification views relative to the reference camera: orbits about the
/// object point at depth z_ref (tilt), shifts, rolls about the optical axis, closer/farther.
[[nodiscard]] std::vector<Eigen::Isometry3d> verification_poses(const TeachOptions& options);

/// 8-bit mask of the target's silhouette in its reference image (projected vertices, convex hull,
/// eroded by 4 px): where teaching takes its candidate features.
[[nodiscard]] cv::Mat object_mask(const Scenario& scenario, const std::string& name, const TargetGeometry& geometry);

/// Renders the scene from X_WC with the world's items (plus `extra` items), the scene's lights at
/// the world's time, its background and noise (seed = scene seed + frame_index).
[[nodiscard]] cv::Mat render_view(sim::Renderer& renderer, const Scenario& scenario, const sim::World& world,
                                  const Eigen::Isometry3d& X_WC, std::uint64_t frame_index,
                                  const std::vector<sim::DrawItem>& extra = {});

/// Whether a target can be seen from where its servo starts.
struct StartView {
  std::string target;
  bool in_view = true;         ///< the centre of the object's top face projects into the image
  double visible_share = 1.0;  ///< share of the object's vertices that project into the image
  std::string where;           ///< when not in view: "430 px right of the image", "behind the camera"
};

/// The start view of every target: the first from the scenario's start camera pose (or its
/// displacement), the others from their displacements, in the world the targets are taught in.
[[nodiscard]] std::vector<StartView> start_views(const Scenario& scenario);

/// What a target's model is taught from, one "key value" record a line (docs/reference-model-format.md,
/// "Provenance"): the tool version and model format, every object's mesh (vertices at the
/// scenario's scale, uvs, indices), its texture and material contents and its settled pose, the
/// table, the camera, the lights, background and noise, the pre-grasp pose and the teaching,
/// SIFT and identification options.
[[nodiscard]] std::string provenance_text(const Scenario& scenario, const sim::World& world, const TargetSpec& target,
                                          const TargetGeometry& geometry);
/// 64-bit FNV-1a of the text, 16 hex digits.
[[nodiscard]] std::string provenance_hash(const std::string& text);
/// The keys whose records differ between two provenance texts ("object tea pose", "camera").
[[nodiscard]] std::vector<std::string> provenance_changes(const std::string& saved, const std::string& now);

/// Teaches every target; models go to model_dir/NAME.model (and reference images to
/// model_dir/NAME_reference.png, its provenance to model_dir/NAME.provenance). With reuse, a
/// model already in model_dir is loaded instead of identified again when its provenance matches
/// this scenario's; otherwise (another scene, an older file without provenance) it is taught
/// again and `log` says what changed. Stage counts are printed to `log` when given.
[[nodiscard]] std::vector<TaughtTarget> teach_scenario(const Scenario& scenario, sim::Renderer& renderer,
                                                       const std::filesystem::path& model_dir, bool reuse,
                                                       std::ostream* log);

}  // namespace siftservo::demo
