// Sequencer: the grasp state machine and its success check.
#include "siftservo/grasp/sequencer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "siftservo/sim/types.hpp"

namespace siftservo::grasp {

namespace {

constexpr double kMinCloseTime = 0.1;  // [s] fingers get this long before "settled" counts

std::string format(const char* fmt, double a, double b = 0.0) {
  char buffer[160];
  std::snprintf(buffer, sizeof buffer, fmt, a, b);
  return buffer;
}

void check_value(bool ok, const char* name, double value) {
  if (ok) return;
  std::ostringstream os;
  os << "sequencer: " << name << " is out of range (got " << value << ")";
  throw sim::SimError(os.str());
}

}  // namespace

const char* to_string(State state) {
  switch (state) {
    case State::kServo:
      return "SERVO";
    case State::kApproach:
      return "APPROACH";
    case State::kClose:
      return "CLOSE";
    case State::kLift:
      return "LIFT";
    case State::kVerify:
      return "VERIFY";
    case State::kPlace:
      return "PLACE";
    case State::kDone:
      return "DONE";
    case State::kFailed:
      return "FAILED";
    case State::kSettle:
      return "SETTLE";
    case State::kTransfer:
      return "TRANSFER";
  }
  return "?";
}

void SequencerOptions::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  check_value(non_negative(translation_tolerance), "translation_tolerance", translation_tolerance);
  check_value(non_negative(rotation_tolerance), "rotation_tolerance", rotation_tolerance);
  check_value(settle_steps >= 1, "settle_steps", settle_steps);
  check_value(std::isfinite(approach_offset), "approach_offset", approach_offset);
  check_value(non_negative(lift_height), "lift_height", lift_height);
  check_value(non_negative(hold_time), "hold_time", hold_time);
  check_value(positive(lost_timeout), "lost_timeout", lost_timeout);
  check_value(low_confidence_steps >= 1, "low_confidence_steps", low_confidence_steps);
  check_value(positive(approach_speed), "approach_speed", approach_speed);
  check_value(positive(lift_speed), "lift_speed", lift_speed);
  check_value(positive(place_speed), "place_speed", place_speed);
  check_value(non_negative(min_rise), "min_rise", min_rise);
  check_value(positive(max_slip), "max_slip", max_slip);
  check_value(positive(max_slip_angle), "max_slip_angle", max_slip_angle);
  check_value(positive(stage_timeout), "stage_timeout", stage_timeout);
  const Eigen::Matrix3d R = X_W_drop.linear();
  if (!X_W_drop.matrix().allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      R.determinant() < 0.0)
    throw sim::SimError("sequencer: X_W_drop is not a finite proper rigid transform");
}

double taught_approach_offset(const GripperDescription& gripper, double reference_distance, double object_height,
                              double tip_clearance, double palm_clearance) {
  gripper.validate();
  check_value(std::isfinite(reference_distance) && reference_distance > 0.0, "reference_distance", reference_distance);
  check_value(std::isfinite(object_height) && object_height > 0.0, "object_height", object_height);
  check_value(std::isfinite(tip_clearance) && tip_clearance >= 0.0, "tip_clearance", tip_clearance);
  check_value(std::isfinite(palm_clearance) && palm_clearance >= 0.0, "palm_clearance", palm_clearance);
  // Along palm z: the camera centre, the palm face and the finger tips.
  const double camera_z = gripper.X_PC.translation().z();
  const double face_z = gripper.palm_size.z() / 2;
  const double tips_z = face_z + gripper.finger_length;
  // Heights above the table at the reference pose, and the descents each limit allows.
  const double tips_descent = object_height + reference_distance - (tips_z - camera_z) - tip_clearance;
  const double face_descent = reference_distance - (face_z - camera_z) - palm_clearance;
  return std::max(0.0, std::min(tips_descent, face_descent));
}

CaptureRegion capture_region(const GripperDescription& gripper, double width_across, double length_along,
                             double reference_distance, double approach_offset) {
  gripper.validate();
  check_value(std::isfinite(width_across) && width_across > 0.0, "width_across", width_across);
  check_value(std::isfinite(length_along) && length_along > 0.0, "length_along", length_along);
  check_value(std::isfinite(reference_distance) && reference_distance > 0.0, "reference_distance", reference_distance);
  check_value(std::isfinite(approach_offset) && approach_offset >= 0.0, "approach_offset", approach_offset);
  constexpr double kMargin = 0.005;
  CaptureRegion r;
  r.across = std::max(0.0, 0.5 * (gripper.max_opening - width_across) - kMargin);
  r.along = std::max(0.0, 0.5 * (length_along - gripper.finger_width) - kMargin);
  r.depth = 0.008;
  // The closing jaws do not square a box (friction holds it at its yaw; tests/grasp): the yaw a
  // grasp tolerates is the one whose footprint still fits between the open jaws with the margins.
  const double room = gripper.max_opening - 2.0 * kMargin;
  r.yaw = 0.0;
  for (int k = 1; k <= 200; ++k) {
    const double yaw = kMaxCaptureYaw * k / 200.0;
    if (width_across * std::cos(yaw) + length_along * std::sin(yaw) > room) break;
    r.yaw = yaw;
  }
  const Eigen::Vector3d tip_P(0.0, 0.0, 0.5 * gripper.palm_size.z() + gripper.finger_length);
  const double tip_depth = (gripper.X_PC.inverse() * tip_P).z();
  r.grasp_depth = 0.5 * (reference_distance + approach_offset + tip_depth);
  // A tilt swings the finger tips sideways by finger_length x tilt: at most half of the smaller
  // lateral room, and never beyond kMaxCaptureTilt.
  r.tilt = std::min(kMaxCaptureTilt, std::atan(0.5 * std::min(r.across, r.along) / gripper.finger_length));
  return r;
}

bool within_capture(const CaptureRegion& region, const servo::Vector6d& e, const servo::Confidence& confidence,
                    double k, std::string* why) {
  // The grasp point p = (0, 0, d) of the camera frame moves by t + w x p = (t_x + d w_y, t_y - d w_x, t_z).
  const double d = region.grasp_depth;
  struct Axis {
    const char* name;
    servo::Vector6d g;
    double bound;
    bool angle;
  };
  const Axis axes[] = {
      {"x at the grasp point", (servo::Vector6d() << 1, 0, 0, 0, d, 0).finished(), region.across, false},
      {"y at the grasp point", (servo::Vector6d() << 0, 1, 0, -d, 0, 0).finished(), region.along, false},
      {"z at the grasp point", (servo::Vector6d() << 0, 0, 1, 0, 0, 0).finished(), region.depth, false},
      {"tilt about x", (servo::Vector6d() << 0, 0, 0, 1, 0, 0).finished(), region.tilt, true},
      {"tilt about y", (servo::Vector6d() << 0, 0, 0, 0, 1, 0).finished(), region.tilt, true},
      {"yaw", (servo::Vector6d() << 0, 0, 0, 0, 0, 1).finished(), region.yaw, true},
  };
  bool inside = e.allFinite();
  double worst = -1.0;
  for (const Axis& a : axes) {
    const double value = std::abs(a.g.dot(e));
    const double sigma = confidence.sigma_along(a.g);
    const double used = (value + k * sigma) / std::max(a.bound, 1e-12);
    if (!(used <= 1.0)) inside = false;
    if (why != nullptr && (used > worst || !std::isfinite(used))) {
      worst = std::isfinite(used) ? used : 1e300;
      const double unit = a.angle ? 180.0 / 3.14159265358979323846 : 1e3;
      char text[160];
      std::snprintf(text, sizeof text, "%s %.2f +- %.2f %s of %.2f %s", a.name, unit * value, unit * k * sigma,
                    a.angle ? "deg" : "mm", unit * a.bound, a.angle ? "deg" : "mm");
      *why = text;
    }
  }
  return inside;
}

bool inside_capture(const CaptureRegion& region, const servo::Vector6d& displacement) {
  servo::Confidence exact;  // no uncertainty: every direction known to 0
  exact.pixel_sigma = 0.0;
  exact.information = Eigen::Matrix<double, 6, 6>::Identity();
  return within_capture(region, displacement, exact, 0.0);
}

Sequencer::Sequencer(const SequencerOptions& options) : options_(options) { options_.validate(); }

void Sequencer::reset(double time) {
  state_ = State::kServo;
  state_since_ = time;
  settled_ = 0;
  doubtful_ = 0;
  lost_since_.reset();
  failure_.clear();
  lift_height_m_ = 0.0;
  grasped_ = false;
  phase_ = 0;
  object_z0_ = 0.0;
  X_PO_held_ = Eigen::Isometry3d::Identity();
  verify_since_ = 0.0;
}

void Sequencer::enter(State state, double time) {
  state_ = state;
  state_since_ = time;
  phase_ = 0;
}

void Sequencer::fail(const std::string& reason, double time) {
  failure_ = std::string(to_string(state_)) + ": " + reason;
  enter(State::kFailed, time);
}

void Sequencer::on_servo_step(const ServoResidual& residual, bool features_ok, double time) {
  if (state_ != State::kServo) return;
  // Lost features (or a numeric fault): hold still and wait, up to lost_timeout.
  if (!features_ok || !std::isfinite(residual.translation) || !std::isfinite(residual.rotation)) {
    settled_ = 0;
    if (!lost_since_) lost_since_ = time;
    if (time - *lost_since_ >= options_.lost_timeout)
      fail(format("features lost for %.2f s (timeout %.2f s)", time - *lost_since_, options_.lost_timeout), time);
    return;
  }
  lost_since_.reset();
  // K consecutive steps within tolerance end the servo.
  const bool within = residual.within ? *residual.within
                                      : std::abs(residual.translation) <= options_.translation_tolerance &&
                                            std::abs(residual.rotation) <= options_.rotation_tolerance;
  if (within && !residual.confident && !residual.within) {
    settled_ = 0;
    if (++doubtful_ >= options_.low_confidence_steps)
      fail("low confidence: " +
               (residual.doubt.empty() ? std::string("the features cannot support the estimate") : residual.doubt),
           time);
    return;
  }
  doubtful_ = 0;
  settled_ = within ? settled_ + 1 : 0;
  if (settled_ >= options_.settle_steps) enter(State::kApproach, time);
}

void Sequencer::begin_approach(double time) {
  if (state_ == State::kServo) enter(State::kApproach, time);
}

void Sequencer::update(Gripper& gripper, const sim::World& world, const std::string& target, double time) {
  if (state_ == State::kServo || finished()) return;
  if (time - state_since_ > options_.stage_timeout) {
    fail(format("stage did not finish within %.1f s", options_.stage_timeout), time);
    return;
  }
  const Eigen::Isometry3d X_WP = gripper.palm_pose();
  switch (state_) {
    case State::kApproach:
      // Stop the servo motion, then move down the optical axis by the taught offset.
      if (phase_ == 0) {
        gripper.stop();
        gripper.open();
        phase_ = 1;
      } else if (phase_ == 1 && gripper.motion_done()) {
        Eigen::Isometry3d goal = X_WP;
        goal.translation() += gripper.camera_pose().linear().col(2) * options_.approach_offset;
        gripper.command_palm_motion(goal, options_.approach_speed);
        phase_ = 2;
      } else if (phase_ == 2 && gripper.motion_done()) {
        gripper.close();
        enter(State::kClose, time);
      }
      break;

    case State::kClose:
      // Fingers blocked by the object (or closed on nothing: the check below catches that).
      if (time - state_since_ >= kMinCloseTime && gripper.fingers_settled()) {
        object_z0_ = world.pose(target).translation().z();
        Eigen::Isometry3d goal = X_WP;
        goal.translation().z() += options_.lift_height;
        gripper.command_palm_motion(goal, options_.lift_speed);
        enter(State::kLift, time);
      }
      break;

    case State::kLift:
      if (gripper.motion_done()) {
        X_PO_held_ = X_WP.inverse() * world.pose(target);
        verify_since_ = time;
        enter(State::kVerify, time);
      }
      break;

    case State::kVerify: {
      // Hold: the object must keep its pose relative to the palm and its height.
      const Eigen::Isometry3d X_WO = world.pose(target);
      lift_height_m_ = X_WO.translation().z() - object_z0_;
      const Eigen::Isometry3d X_PO = X_WP.inverse() * X_WO;
      const double slip = (X_PO.translation() - X_PO_held_.translation()).norm();
      const double slip_angle = Eigen::AngleAxisd(X_PO_held_.linear().transpose() * X_PO.linear()).angle();
      if (lift_height_m_ < options_.min_rise) {
        fail(format("object rose %.4f m, less than %.3f m", lift_height_m_, options_.min_rise), time);
        return;
      }
      if (slip > options_.max_slip || slip_angle > options_.max_slip_angle) {
        fail(format("object moved in the gripper by %.4f m / %.3f rad", slip, slip_angle), time);
        return;
      }
      if (time - verify_since_ >= options_.hold_time) {
        if (!gripper.in_contact_with(target)) {
          fail("object not between both fingers at the end of the hold", time);
          return;
        }
        grasped_ = true;
        gripper.command_palm_motion(options_.X_W_drop, options_.place_speed);
        enter(State::kPlace, time);
      }
      break;
    }

    case State::kPlace:
      // Move to the drop pose, open, move up by lift_height.
      if (phase_ == 0 && gripper.motion_done()) {
        gripper.open();
        phase_ = 1;
        verify_since_ = time;
      } else if (phase_ == 1 && time - verify_since_ >= kMinCloseTime && gripper.fingers_settled()) {
        Eigen::Isometry3d goal = X_WP;
        goal.translation().z() += options_.lift_height;
        gripper.command_palm_motion(goal, options_.place_speed);
        phase_ = 2;
      } else if (phase_ == 2 && gripper.motion_done()) {
        enter(State::kDone, time);
      }
      break;

    default:
      break;
  }
}

}  // namespace siftservo::grasp
