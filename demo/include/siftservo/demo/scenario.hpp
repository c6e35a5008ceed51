// Scenarios: a sim scene file (see scenarios/README.md) plus one top-level `episode:` section
// with what the grasp demonstrator needs: the targets in order, the gripper's start, the
// controller and its gains, the control rate and latency, the sequencer tolerances, the drop zone
// and the teaching options.
//
// The `episode:` section is read here; the rest of the file goes to sim::parse_scene with the
// episode lines blanked out, so that both report errors at the file's own line numbers.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "siftservo/demo/observer.hpp"
#include "siftservo/grasp/gripper.hpp"
#include "siftservo/grasp/sequencer.hpp"
#include "siftservo/servo/controller.hpp"
#include "siftservo/servo/identification.hpp"
#include "siftservo/servo/matcher.hpp"
#include "siftservo/servo/sift_extractor.hpp"
#include "siftservo/servo/target_motion.hpp"
#include "siftservo/servo/tracker.hpp"
#include "siftservo/sim/scene_file.hpp"

namespace siftservo::demo {

/// Bad scenario input. The message reads "FILE:LINE:COLUMN: KEY: problem" (or "FILE: problem").
class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Where the servo starts, relative to a taught reference pose R. Either a task-space
/// displacement of the camera (synth::pose_from_task convention: z away from the object; the
/// rotation is about the camera centre), in metres and radians, or, with `about_object`, an
/// orbit about the target: the camera on a sphere about the face centre (the point z_ref ahead
/// of the reference camera), `tilt` off the reference optical axis towards `azimuth` (0 = the
/// reference image's +x, 90 deg = +y), at `distance` times z_ref from the face centre, looking at
/// it, rolled by `roll` about its optical axis (as the evaluation's hemisphere starts).
struct TaskDisplacement {
  double x = 0.0, y = 0.0, z = 0.0;
  double alpha = 0.0, beta = 0.0, gamma = 0.0;
  bool about_object = false;
  double tilt = 0.0, azimuth = 0.0, roll = 0.0, distance = 1.0;
  /// X_RC for a reference depth z_ref [m] (used by the orbit only).
  [[nodiscard]] Eigen::Isometry3d pose(double z_ref) const;
};

/// One object to grasp, in order.
struct TargetSpec {
  std::string name;  ///< a dynamic object of the scene
  /// Camera yaw about the world z at the pre-grasp pose [rad]; empty: chosen so that the jaws
  /// (camera x) close across the object's narrower horizontal side.
  std::optional<double> camera_yaw;
  /// Where the servo starts for this target: displacement from its taught pre-grasp pose. The
  /// first target may instead start from `Scenario::start_camera_pose`.
  TaskDisplacement start;
  /// [m] how deep the fingertips go below the object's top face; empty: half its height (at most
  /// its height less 8 mm).
  std::optional<double> grasp_depth;
};

/// Teaching (paper section II): reference image at the pre-grasp pose and verification views.
struct TeachOptions {
  double z_ref = 0.13;  ///< [m] camera to object top face at the pre-grasp pose
  int views = 8;        ///< verification views (>= 1); 8 cover tilt, shift and roll
  double view_tilt = 15.0 * 3.14159265358979323846 / 180.0;  ///< [rad] orbit about the object
  double view_shift = 0.03;                                  ///< [m] sideways shift
  double view_roll = 20.0 * 3.14159265358979323846 / 180.0;  ///< [rad] about the optical axis
  bool hide_occluders = true;                                ///< teach without the scripted occluders in the scene
  servo::IdentificationOptions identification{};
  /// The SIFT settings search of teaching (`teach.sift_adaptation`).
  servo::SiftAdaptation sift_adaptation{};
  /// Additional reference views for large-view servoing (the staged controller): rings at these
  /// tilts off the face normal [rad], `reference_view_azimuths` views each, at
  /// `reference_view_distance` times z_ref from the face centre, each identified with
  /// `reference_view_verification` verification views. Empty (the default): none.
  std::vector<double> reference_view_tilts;
  int reference_view_azimuths = 6;
  double reference_view_distance = 1.3;
  int reference_view_verification = 4;
  /// Model-based tracking for objects SIFT cannot drive: a target whose teaching verifies fewer
  /// features than this is tracked by its mesh's edges (servo::EdgeTracker) instead; 0: never.
  /// 16: online a frame matches about half the model, and the staged law needs 8.
  int edge_tracking_below = 16;
};

/// The servo loop's timing (look-then-move with a delay).
/// How the servo's twists reach the arm. Look-then-move (the paper's): each command lasts one
/// control period, then the arm stops until the next; continuous: the arm keeps the joint
/// velocities of the last command until the next one.
enum class ControlMode { kLookThenMove, kContinuous };

struct ControlTiming {
  ControlMode mode = ControlMode::kLookThenMove;
  double period = 1.0 / 3.0;  ///< [s] between two frames (the paper's 3 Hz)
  /// [s] from taking a frame to the start of the motion it commands (the paper's 300 ms). The
  /// motion lasts one period; commands queue when latency exceeds the period.
  double latency = 0.3;
  int max_steps = 300;   ///< servo steps per target before it fails as not converged
  int min_features = 4;  ///< fewer used features count as "features lost": hold still
  /// The convergence decision of the moment and point controllers sees the per-axis median of
  /// their last `residual_window` residual estimates (the matched subset, and so each estimate,
  /// changes from frame to frame under noise); 1: each step's own. The staged controller filters
  /// its pose estimate itself.
  int residual_window = 3;
  /// A moving target: its motion estimated from the servo's pose estimates
  /// (servo::TargetMotionFilter) and fed forward, the camera and the grasp moving with it. Auto:
  /// on where the scene has a conveyor.
  enum class Feedforward { kAuto, kOn, kOff };
  Feedforward feedforward = Feedforward::kAuto;
  servo::TargetMotionOptions motion{};  ///< the filter's discount and restart limits
};

/// The sequencer's options as a scenario sets them: the library's, except 3 settle steps, a 7 cm
/// lift and a 4 s lost-feature timeout for the episodes.
[[nodiscard]] grasp::SequencerOptions episode_sequencer_defaults();

/// Grasp sequencer settings taken from the scenario. The episode fills in per target what the
/// scenario cannot know (the taught approach offset, the drop pose).
struct SequencerSettings {
  grasp::SequencerOptions options = episode_sequencer_defaults();
  Eigen::Vector3d drop_xyz{0.0, 0.3, 0.95};     ///< [m] palm position at the release (first target)
  Eigen::Vector3d drop_spacing{0.1, 0.0, 0.0};  ///< [m] added per target
  double transfer_speed = 0.12;                 ///< [m/s] palm motion from the drop zone to the next start
  /// When the servo ends (`episode.sequencer.tolerance`): capture (the default: the confident
  /// estimate of the grasp frame inside the gripper's capture region, grasp::within_capture;
  /// teaching then refuses only what cannot be brought inside it) or precision (the paper's
  /// positioning precision on the camera pose, translation_tolerance and rotation_tolerance; the
  /// committed scenarios and the paper's experiments name it).
  enum class Stop { kPrecision, kCapture };
  Stop stop = Stop::kCapture;
};

/// episode.robot: what carries the gripper and its camera.
struct RobotSpec {
  std::string model = "floating";                ///< katana5, arm6, or floating (the kinematic palm)
  std::filesystem::path urdf;                    ///< an own URDF file (model then names it in messages)
  std::optional<robot::RobotModel> description;  ///< loaded at scenario load for arms
  /// Base pose X_WB; empty: the model's default place at the table (see robot_setup.hpp).
  std::optional<Eigen::Isometry3d> base;
  std::optional<Eigen::VectorXd> start_joints;  ///< [rad]; empty: inverse kinematics of the start
  std::optional<Eigen::VectorXd> home;          ///< [rad] the IK seed; empty: the model's
  std::optional<double> palm_yaw;               ///< [rad] palm about the flange axis; empty: the model's
  int line = 0;                                 ///< of episode.robot in the file (1-based; 0: absent)
  [[nodiscard]] bool is_arm() const { return model != "floating"; }
};

/// A closed range [lo, hi] drawn uniformly.
struct Range {
  double lo = 0.0, hi = 0.0;
};

/// episode.randomize: domain randomisation drawn at every reset from its seed (demo::Episode;
/// `siftservo run` draws from the scenario's seed). Unset entries are not randomised; teaching
/// always sees the scene as written.
struct Randomization {
  std::optional<Range> light_rotation_deg;  ///< every light's direction turned about the world z [deg]
  std::optional<Range> light_intensity;     ///< factor on every light's intensity
  std::optional<Range> ambient;             ///< the grey ambient term (replaces the scene's)
  std::optional<Range> noise_sigma;         ///< the camera's noise [grey levels] (replaces the scene's)
  std::optional<Range> object_xy_mm;        ///< every object moved along world x and y, each its own draw [mm]
  std::optional<Range> object_yaw_deg;      ///< every object turned about the world z through its centre [deg]
  std::optional<Range> start_xyz_mm;        ///< every target's start displaced along the task x, y, z [mm]
  std::optional<Range> start_rpy_deg;       ///< and turned about the task axes [deg]
};

struct Scenario {
  std::filesystem::path file;
  std::string name;  ///< episode.name or the file's stem
  sim::SceneDescription scene;
  std::vector<TargetSpec> targets;
  std::vector<std::string> distractors;  ///< objects that must not be lifted
  /// episode.order: the targets in the order listed (the default), or `auto`: the episode
  /// chooses the next target by what can be picked now (episode_pick.cpp; the default of
  /// `targets: all`).
  enum class Order { kListed, kAuto };
  Order order = Order::kListed;
  /// Camera pose X_WC at the start (first target); empty: the first target's displacement.
  std::optional<Eigen::Isometry3d> start_camera_pose;
  /// episode.blind_start: the start is meant to have targets out of view (the staged
  /// controller's search); otherwise a start from which a target is not in view is an error.
  bool blind_start = false;
  servo::ControllerOptions controller{};
  servo::SiftOptions sift{};
  /// `episode.sift.first_octave: model`: online SIFT starts at the first octave teaching chose
  /// for each model (servo::VisualServoOptions::first_octave_from_model); teaching keeps `sift`'s.
  bool sift_first_octave_from_model = false;
  servo::MatcherOptions matcher{};
  /// episode.tracking: the fast perception pipeline (servo::FeatureTracker); unset (the
  /// default): full-frame SIFT and matching every frame.
  std::optional<servo::TrackerOptions> tracking;
  ControlTiming control{};
  TeachOptions teach{};
  SequencerSettings sequencer{};
  grasp::GripperDescription gripper{};
  RobotSpec robot{};
  /// The demo video's outside view (top-level `observer:`); the default frames the scene.
  ObserverSpec observer{};
  /// episode.randomize; empty (the default): every reset is the scene as written.
  std::optional<Randomization> randomize;
};

/// Replaces the scenario's robot by a built-in model (katana5, arm6, floating) at the model's
/// default base (a base placed for another arm does not suit this one). Throws ScenarioError
/// when the model cannot be loaded.
void use_robot(Scenario& scenario, const std::string& model);

/// A scenario key set by its dotted path ("episode.controller.kind", "objects.0.mass",
/// "lights.0.intensity"), its value in YAML ("arm6", "[0.1, 0.2, 0.3]"): scenario_with_overrides.
struct Override {
  std::string key;
  std::string value;
};

/// The scenario text with the overrides applied (a map key is added where missing; a list entry
/// must exist). Throws ScenarioError naming the override's key when its path or value is bad.
[[nodiscard]] std::string scenario_with_overrides(const std::string& text, const std::filesystem::path& file,
                                                  const std::vector<Override>& overrides);

/// Reads a scenario with overrides (load_scenario of the changed text; messages name the file and
/// the key). No overrides: load_scenario.
[[nodiscard]] Scenario load_scenario(const std::filesystem::path& file, const std::vector<Override>& overrides,
                                     sim::ModelCache* cache = nullptr);

/// Reads and validates a scenario. Throws ScenarioError naming the file, line and key. Its meshes
/// and textures are read through `cache` when given (a command that loads the file's scene more
/// than once reads each file once).
[[nodiscard]] Scenario load_scenario(const std::filesystem::path& file, sim::ModelCache* cache = nullptr);
/// The same from text (`file` names it in messages and resolves relative paths).
[[nodiscard]] Scenario parse_scenario(const std::string& text, const std::filesystem::path& file,
                                      sim::ModelCache* cache = nullptr);

}  // namespace siftservo::demo
