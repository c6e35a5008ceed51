// The grasp sequencer: SERVO -> APPROACH -> CLOSE -> LIFT -> VERIFY -> PLACE -> DONE (or FAILED
// with a reason), and the success check (the object lifted with the palm and held).
//
// The episode loop drives it like this (one target):
//   sequencer.reset(world.time());
//   while (sequencer.state() == State::kServo) {
//     render -> servo -> gripper.command_camera_twist(twist);
//     gripper.step(control_period);
//     sequencer.on_servo_step(residual, features_ok, world.time());
//   }
//   while (!sequencer.finished()) {
//     sequencer.update(gripper, world, target, world.time());
//     gripper.step(world.time_step());
//   }
// The sequencer never reads ground truth to steer: APPROACH moves by the taught offset along the
// optical axis from wherever the servo converged. Ground truth (object poses) is read only for
// the success check.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>

#include "siftservo/grasp/gripper.hpp"
#include "siftservo/servo/confidence.hpp"
#include "siftservo/sim/world.hpp"

namespace siftservo::grasp {

/// The grasp sequence's states, and the episode's own states around it (kSettle before the first
/// target, kTransfer between targets), which the sequencer never enters: one state type for the
/// episode's log and video.
enum class State { kServo, kApproach, kClose, kLift, kVerify, kPlace, kDone, kFailed, kSettle, kTransfer };

/// "SERVO", "APPROACH", ..., "SETTLE", "TRANSFER"
[[nodiscard]] const char* to_string(State state);

/// The servo's residual after one step, as the controller estimates it from the feature errors
/// (servo::Diagnostics::axis_error): the largest translation [m] and rotation [rad] over the axes.
struct ServoResidual {
  double translation = 0.0;
  double rotation = 0.0;
  /// The features can support the estimate (servo::Diagnostics::confidence); a low-confidence
  /// estimate within tolerance is not convergence. `doubt`: why not (for the failure reason).
  bool confident = true;
  std::string doubt;
  /// The grasp stop (within_capture) decided this step: it replaces the tolerances (and the
  /// confidence, which it includes). Empty: the precision stop on translation and rotation.
  std::optional<bool> within = std::nullopt;
};

struct SequencerOptions {
  /// A servo step counts as converged when both parts of the residual are within these. Kept
  /// apart because the feature noise differs: 1 mm of translation and 1 mrad (0.06 deg) of
  /// rotation are very different things to measure and to grasp with.
  double translation_tolerance = 2.5e-4;  ///< [m]
  double rotation_tolerance = 1.75e-3;    ///< [rad] (0.1 deg)
  int settle_steps = 5;                   ///< K consecutive in-tolerance servo steps end SERVO
  /// [m] along the camera optical axis: the taught offset from the pre-grasp (reference) camera
  /// pose down to the grasp pose.
  double approach_offset = 0.10;
  double lift_height = 0.06;  ///< [m] palm rise in world z
  double hold_time = 2.0;     ///< [s] the object must stay in the gripper this long
  /// Palm pose at which the object is released (the drop zone); after the release the palm
  /// moves up by lift_height.
  Eigen::Isometry3d X_W_drop = Eigen::Isometry3d::Identity();
  double lost_timeout = 3.0;  ///< [s] features lost this long in SERVO -> FAILED
  /// Consecutive servo steps within tolerance but with a low-confidence estimate before SERVO
  /// fails with "low confidence: ..." (it never converges on such an estimate).
  int low_confidence_steps = 10;

  double approach_speed = 0.05;  ///< [m/s]
  double lift_speed = 0.05;      ///< [m/s]
  double place_speed = 0.12;     ///< [m/s]
  double min_rise = 0.05;        ///< [m] object rise required by the success check
  double max_slip = 0.01;        ///< [m] allowed change of the palm-object relative position
  double max_slip_angle = 0.15;  ///< [rad] allowed change of the palm-object relative rotation
  double stage_timeout = 15.0;   ///< [s] a motion or finger stage taking longer -> FAILED

  /// Throws sim::SimError naming the offending value.
  void validate() const;
};

/// The taught approach offset [m] for a top-down grasp (optical axis = palm z pointing down):
/// from the camera `reference_distance` [m] above the object's top face, down the optical axis
/// until the finger tips are `tip_clearance` above the table or the palm face is
/// `palm_clearance` above the object's top, whichever comes first. object_height [m] above the
/// table. Teaching-time geometry (ground truth is allowed there); never negative.
[[nodiscard]] double taught_approach_offset(const GripperDescription& gripper, double reference_distance,
                                            double object_height, double tip_clearance = 0.01,
                                            double palm_clearance = 0.01);

/// Where a parallel-jaw grasp still succeeds: the errors of the grasp frame (the point between the
/// pads, in the pre-grasp camera's axes: x across the jaws, y along them, z the approach) and of
/// its yaw and tilt that the open jaws capture and the closing fingers correct. From the gripper
/// and the object at teaching (capture_region); the servo's grasp stop ends when the confident
/// estimate lies inside it.
struct CaptureRegion {
  double across = 0.0;  ///< [m] |x|: half the free opening around the object, less a margin
  double along = 0.0;   ///< [m] |y|: the pads stay on the object's length, less a margin
  double depth = 0.0;   ///< [m] |z|: the clearances of the taught approach (tips over the support, palm over the top)
  double yaw = 0.0;     ///< [rad] about the approach axis: the footprint still fits between the open jaws
  double tilt = 0.0;    ///< [rad] about x and y
  /// [m] the grasp point's distance along the optical axis from the pre-grasp camera: midway
  /// between the object's top face and the finger tips after the approach.
  double grasp_depth = 0.0;
};

/// The largest yaw error [rad] of a capture region. Below it, the yaw whose footprint
/// (width cos + length sin) still fits between the open jaws: the closing jaws do not square a
/// box, they hold it at its yaw (Sequencer.AGraspToleratesTheCaptureYaw measures both).
inline constexpr double kMaxCaptureYaw = 20.0 * 3.14159265358979323846 / 180.0;
/// The largest tilt [rad] allowed; below it, the tilt whose sideways swing of the finger tips
/// (finger_length x tilt) uses half the smaller lateral room.
inline constexpr double kMaxCaptureTilt = 10.0 * 3.14159265358979323846 / 180.0;

/// The capture region of `gripper` around an object `width_across` wide between the jaws and
/// `length_along` long along them, taught at `reference_distance` above its top with the
/// approach `approach_offset` (taught_approach_offset or a grasp depth). 5 mm margins across and
/// along; the depth within the approach's 1 cm clearances less 2 mm. Throws sim::SimError for
/// non-positive sizes.
[[nodiscard]] CaptureRegion capture_region(const GripperDescription& gripper, double width_across, double length_along,
                                           double reference_distance, double approach_offset);

/// The grasp stop's decision on one residual estimate (servo::Diagnostics::axis_error: the camera's
/// displacement from the reference, camera axes, m and rad) and its confidence: the grasp point's
/// error and `k` standard deviations of it (servo::Confidence::sigma_along) within the region on
/// every axis. `why` (optional) receives the axis nearest its bound, e.g. "x at the grasp point
/// 1.20 +- 0.40 mm of 30.00 mm".
[[nodiscard]] bool within_capture(const CaptureRegion& region, const servo::Vector6d& estimate,
                                  const servo::Confidence& confidence, double k = 2.0, std::string* why = nullptr);

/// The same for a displacement known exactly (ground truth: servo::camera_displacement of the
/// true task error): the grasp frame inside the region.
[[nodiscard]] bool inside_capture(const CaptureRegion& region, const servo::Vector6d& displacement);

class Sequencer {
 public:
  explicit Sequencer(const SequencerOptions& options);

  /// Back to SERVO for a new target (clears counters, results and the failure).
  void reset(double time);

  /// One servo step: `residual` is the controller's estimate of the remaining displacement,
  /// features_ok false when all features are lost (or the controller reported a numeric fault).
  /// Counts consecutive steps with features_ok and both parts of the residual within their
  /// tolerances with a confident estimate; K of them -> APPROACH. Within tolerance without
  /// confidence does not count; low_confidence_steps of those in a row -> FAILED with the
  /// residual's doubt as the reason. Lost features (or a non-finite residual) reset the count;
  /// lost for lost_timeout seconds -> FAILED with a reason. Ignored outside SERVO.
  void on_servo_step(const ServoResidual& residual, bool features_ok, double time);

  /// Starts the approach from SERVO without the convergence decision (a grasp asked for by a
  /// caller's own law: demo::Episode::grasp). Ignored outside SERVO.
  void begin_approach(double time);

  /// Drives APPROACH -> CLOSE -> LIFT -> VERIFY -> PLACE -> DONE with the gripper; call once per
  /// physics step (or more rarely) after SERVO ended. `target`: the world object being grasped
  /// (its ground-truth pose is read for the success check only). No effect in SERVO, DONE,
  /// FAILED.
  void update(Gripper& gripper, const sim::World& world, const std::string& target, double time);

  [[nodiscard]] State state() const { return state_; }
  /// DONE or FAILED.
  [[nodiscard]] bool finished() const { return state_ == State::kDone || state_ == State::kFailed; }
  /// Why FAILED; empty otherwise.
  [[nodiscard]] std::string failure() const { return failure_; }
  /// Measured object rise [m] in world z since the start of LIFT (the highest seen while held).
  [[nodiscard]] double lift_height_m() const { return lift_height_m_; }
  /// The success check: the object rose >= min_rise with the palm and stayed in the gripper for
  /// hold_time (height and palm-object relative pose checked through VERIFY).
  [[nodiscard]] bool grasped() const { return grasped_; }
  /// Consecutive in-tolerance servo steps so far.
  [[nodiscard]] int settled_steps() const { return settled_; }
  /// Time of the last state change [s].
  [[nodiscard]] double state_since() const { return state_since_; }
  [[nodiscard]] const SequencerOptions& options() const { return options_; }

 private:
  void enter(State state, double time);
  void fail(const std::string& reason, double time);

  SequencerOptions options_;
  State state_ = State::kServo;
  double state_since_ = 0.0;
  int settled_ = 0;
  int doubtful_ = 0;  ///< consecutive within-tolerance steps without confidence
  std::optional<double> lost_since_;
  std::string failure_;
  double lift_height_m_ = 0.0;
  bool grasped_ = false;
  // Stage bookkeeping.
  int phase_ = 0;  // sub-step within a state
  double object_z0_ = 0.0;
  Eigen::Isometry3d X_PO_held_ = Eigen::Isometry3d::Identity();
  double verify_since_ = 0.0;
};

}  // namespace siftservo::grasp
