// A moving target (a conveyor): the target's motion estimated from the servo's pose estimates and
// fed forward as the gripper's carrier velocity, which every command (the servo's twists, a hold,
// the approach and the close) is relative to, until the object is lifted off the belt.
#include <algorithm>
#include <cmath>
#include <vector>

#include "episode_impl.hpp"
#include "siftservo/robot/arm.hpp"
#include "siftservo/robot/kinematics.hpp"

namespace siftservo::demo {

void Episode::Impl::track_target(const Perception& p, StepRecord& row) {
  TargetRun& t = *run_;
  const servo::Diagnostics& d = p.out.control.diagnostics;
  // This frame's own estimate of the camera's displacement from the reference: the staged law's
  // planar pose (its axis_error is a median over frames), the other laws' axis_error.
  const servo::Vector6d e = d.pose_displacement.allFinite() ? d.pose_displacement : d.axis_error;
  if (p.ok && !p.searching && e.allFinite()) {
    const Observation& o = observe();
    (void)t.motion->update(o.time, servo::reference_position(o.X_WC.linear(), o.X_WC.translation(), e.head<3>()));
  }
  // Lost features keep the last estimate: the gripper holds still relative to the target.
  if (t.motion->has_velocity()) {
    gripper_->set_carrier_velocity(t.motion->feedforward());
    row.target_velocity = t.motion->velocity();
    // A 5-DOF arm cannot make one twist direction: the part of the target's motion along it is
    // what the arm cannot follow (reported; the feedback takes what it can).
    if (const robot::Arm* arm = gripper_->arm(); arm != nullptr && arm->model().dofs() < 6) {
      const robot::Vector6d u = robot::uncontrollable_twist(arm->jacobian_world());
      t.unfollowable = std::max(t.unfollowable, std::abs(u.head<3>().dot(t.motion->feedforward())));
    }
  }
}

void Episode::Impl::note_tracking_error(const synth::TaskError& task) {
  // The tracking error proper: after the first 10 steps (the approach from the start), at frames
  // with the target in view (features used) where the belt carries it at more than half its speed
  // (not held at a stop).
  TargetRun& t = *run_;
  const double belt = world_->conveyor_velocity().norm();
  if (t.step < 10 || belt <= 0.0 || world_->linear_velocity(taught_[t.index].name).norm() < 0.5 * belt) return;
  t.moving_mm.push_back(task.max_translation_mm());
  t.moving_deg.push_back(task.max_rotation_deg());
}

void Episode::Impl::release_carrier(grasp::State state) {
  if (gripper_->carrier_velocity().isZero(0.0)) return;
  // Carried along until the object is off the belt, from the kinematics alone: the palm risen
  // kOffTheBelt since the lift began (the grasped object with it). The place and a failure are
  // motions of their own.
  constexpr double kOffTheBelt = 0.015;  // [m]
  if (state == grasp::State::kLift || state == grasp::State::kVerify) {
    if (!lift_start_z_) lift_start_z_ = gripper_->palm_pose().translation().z();
    if (gripper_->palm_pose().translation().z() - *lift_start_z_ < kOffTheBelt) return;
  } else if (state != grasp::State::kPlace && state != grasp::State::kFailed && state != grasp::State::kDone) {
    return;
  }
  gripper_->set_carrier_velocity(Eigen::Vector3d::Zero());
  lift_start_z_.reset();
}

Eigen::Isometry3d Episode::Impl::moved_start(std::size_t i) const {
  const TaughtTarget& taught = taught_[i];
  const Eigen::Isometry3d X_WO_then =
      draw_.moved ? Eigen::Isometry3d(draw_.placements[i] * taught.geometry.X_WO) : taught.geometry.X_WO;
  return world_->pose(taught.name) * X_WO_then.inverse() * start_camera_pose(i);
}

void Episode::Impl::record_motion(TargetOutcome& out) const {
  const TargetRun& t = *run_;
  TargetOutcome::Motion m;
  m.feedforward = feedforward_;
  if (t.motion && t.motion->has_velocity()) m.estimated_velocity = t.motion->velocity();
  if (t.motion) m.filter_restarts = t.motion->restarts();
  if (gripper_->arm() != nullptr && gripper_->arm()->model().dofs() < 6) m.unfollowable_mm_s = 1e3 * t.unfollowable;
  m.belt_velocity = world_->conveyor_velocity();
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  m.moving_frames = static_cast<int>(t.moving_mm.size());
  if (!t.moving_mm.empty()) {
    m.moving_translation_mm = median(t.moving_mm);
    m.moving_rotation_deg = median(t.moving_deg);
  }
  // The steady state: the last settle_steps servo frames of this target (ground truth).
  const int window = std::max(1, t.so.settle_steps);
  int seen = 0;
  for (auto it = result_.log.rbegin(); it != result_.log.rend() && seen < window; ++it) {
    if (it->target != out.name || it->state != grasp::State::kServo) continue;
    ++seen;
    m.steady_translation_mm = std::max(m.steady_translation_mm, it->task.max_translation_mm());
    m.steady_rotation_deg = std::max(m.steady_rotation_deg, it->task.max_rotation_deg());
  }
  out.motion = m;
}

}  // namespace siftservo::demo
