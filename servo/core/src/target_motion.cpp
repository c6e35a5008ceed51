// The target's motion: a critically damped alpha-beta filter (target_motion.hpp).
#include "siftservo/servo/target_motion.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace siftservo::servo {

void TargetMotionOptions::validate() const {
  auto fail = [](const char* name, double v) {
    throw std::invalid_argument(std::string("target motion: ") + name + " is out of range (got " + std::to_string(v) +
                                ")");
  };
  if (!(theta > 0.0 && theta < 1.0)) fail("theta", theta);
  if (!(std::isfinite(reset_jump) && reset_jump > 0.0)) fail("reset_jump", reset_jump);
  if (!(std::isfinite(max_gap) && max_gap > 0.0)) fail("max_gap", max_gap);
  if (!(std::isfinite(max_speed) && max_speed > 0.0)) fail("max_speed", max_speed);
  if (!(std::isfinite(min_speed) && min_speed >= 0.0 && min_speed < max_speed)) fail("min_speed", min_speed);
}

TargetMotionFilter::TargetMotionFilter(const TargetMotionOptions& options) : options_(options) { options_.validate(); }

Eigen::Vector2d TargetMotionFilter::gains(double theta) { return {1.0 - theta * theta, (1.0 - theta) * (1.0 - theta)}; }

void TargetMotionFilter::reset() {
  position_.setZero();
  velocity_.setZero();
  time_ = 0.0;
  count_ = 0;
}

bool TargetMotionFilter::update(double t, const Eigen::Vector3d& z) {
  if (!std::isfinite(t) || !z.allFinite()) return false;
  if (count_ > 0 && !(t > time_)) return false;
  if (count_ > 0 && t - time_ > options_.max_gap) {
    reset();
    ++restarts_;
  }
  auto clamp_speed = [&] {
    const double speed = velocity_.norm();
    if (speed > options_.max_speed) velocity_ *= options_.max_speed / speed;
  };
  if (count_ == 0) {
    position_ = z;
    velocity_.setZero();
  } else {
    const double dt = t - time_;
    const Eigen::Vector3d predicted = position_ + velocity_ * dt;
    const Eigen::Vector3d r = z - predicted;
    if (r.norm() > options_.reset_jump) {
      // Not a motion the filter can follow: start again from this measurement.
      reset();
      ++restarts_;
      position_ = z;
      time_ = t;
      count_ = 1;
      return true;
    }
    if (count_ == 1) {
      // The second frame starts the velocity (two-point start).
      velocity_ = (z - position_) / dt;
      position_ = z;
    } else {
      const Eigen::Vector2d gh = gains(options_.theta);
      position_ = predicted + gh(0) * r;
      velocity_ += gh(1) / dt * r;
    }
    clamp_speed();
  }
  time_ = t;
  ++count_;
  return true;
}

Eigen::Vector3d reference_position(const Eigen::Matrix3d& R_WC, const Eigen::Vector3d& p_WC,
                                   const Eigen::Vector3d& displacement_C) {
  // d is the camera's position in the reference frame, in the camera's axes: p_WC - p_WR = R_WC d.
  return p_WC - R_WC * displacement_C;
}

}  // namespace siftservo::servo
