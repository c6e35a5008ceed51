// The target's motion from the pipeline's pose estimates, for servoing on a moving object
// (Chaumette and Hutchinson, "Visual servo control, Part I", 2006: the error's own motion,
// estimated and fed forward). Each servo frame gives one estimate of where the reference pose is
// in the world: the camera's pose from the kinematics and the estimated camera displacement from
// the reference (Diagnostics::axis_error),
//     p_WR = p_WC - R_WC * d,   d = axis_error.head<3>() (the camera in R, in camera axes).
// A fading-memory alpha-beta filter (the critically damped g-h filter) tracks p_WR and its
// velocity. With the discount theta in (0, 1):
//     g = 1 - theta^2,  h = (1 - theta)^2,
//     predict  x- = x + v dt;   innovate  r = z - x-;   x = x- + g r;   v = v + (h / dt) r.
// Its properties, pinned by tests/servo/test_target_motion.cpp:
//  - a constant velocity is tracked without lag or bias once two frames were seen (the first two
//    frames start position and velocity);
//  - after a step in velocity, the velocity error decays as a critically damped second-order
//    system: below 5 % of the step after 4 / (1 - theta) frames (theta 0.6: 10 frames), without
//    overshoot;
//  - white measurement noise sigma gives the steady-state standard deviations
//        position  sigma * sqrt((2g^2 + 2h - 3gh) / (g (4 - 2g - h)))
//        velocity  sigma / dt * sqrt(2h^2 / (g (4 - 2g - h)))
//    (theta 0.6 at 3 Hz: 0.71 sigma and 0.53 sigma per second, e.g. 0.16 mm/s for 0.3 mm noise).
// Only the translation is tracked: a belt carries its objects in the plane without turning them
// (a slow turn is left to the feedback).
#pragma once

#include <Eigen/Core>

namespace siftservo::servo {

struct TargetMotionOptions {
  /// The filter's discount in (0, 1): larger is smoother and slower (see above).
  double theta = 0.6;
  /// [m] an innovation larger than this restarts the filter (another view, a jump of the
  /// estimate: not a motion).
  double reset_jump = 0.03;
  /// [s] no measurement for longer than this restarts the filter.
  double max_gap = 2.0;
  /// [m/s] the estimate is clamped to this speed.
  double max_speed = 0.5;
  /// [m/s] below this speed the target counts as still and nothing is fed forward: the
  /// estimate's noise (0.16 mm/s at 0.3 mm, above) would otherwise push the camera along the
  /// direction its pose estimate resolves worst (a shift across the face with a tilt).
  double min_speed = 0.002;

  /// Throws std::invalid_argument naming the value out of range.
  void validate() const;
};

/// The critically damped alpha-beta filter of one point's position and velocity.
class TargetMotionFilter {
 public:
  explicit TargetMotionFilter(const TargetMotionOptions& options = {});

  /// Forgets every measurement.
  void reset();
  /// One measurement of the position [m] at time t [s]; a non-finite one, or one at a time not
  /// after the last, is ignored (returns false).
  bool update(double t, const Eigen::Vector3d& position);

  /// Two or more measurements since the last restart: velocity() is an estimate.
  [[nodiscard]] bool has_velocity() const { return count_ >= 2; }
  [[nodiscard]] int measurements() const { return count_; }
  /// [m/s]; zero until has_velocity().
  [[nodiscard]] Eigen::Vector3d velocity() const { return has_velocity() ? velocity_ : Eigen::Vector3d::Zero(); }
  /// What to feed forward: velocity(), or zero below min_speed (a still target).
  [[nodiscard]] Eigen::Vector3d feedforward() const {
    const Eigen::Vector3d v = velocity();
    return v.norm() >= options_.min_speed ? v : Eigen::Vector3d::Zero();
  }
  /// The filtered position, predicted to time t (constant velocity).
  [[nodiscard]] Eigen::Vector3d position_at(double t) const { return position_ + velocity() * (t - time_); }
  /// How many restarts a jump or a gap caused.
  [[nodiscard]] int restarts() const { return restarts_; }
  [[nodiscard]] const TargetMotionOptions& options() const { return options_; }

  /// The filter's gains for a discount: g (position) and h (velocity, times dt).
  [[nodiscard]] static Eigen::Vector2d gains(double theta);

 private:
  TargetMotionOptions options_;
  Eigen::Vector3d position_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_ = Eigen::Vector3d::Zero();
  double time_ = 0.0;
  int count_ = 0;
  int restarts_ = 0;
};

/// The reference pose's position in the world from one servo frame: the camera pose X_WC (from
/// the kinematics) and the estimated camera displacement d from the reference (camera axes).
[[nodiscard]] Eigen::Vector3d reference_position(const Eigen::Matrix3d& R_WC, const Eigen::Vector3d& p_WC,
                                                 const Eigen::Vector3d& displacement_C);

}  // namespace siftservo::servo
