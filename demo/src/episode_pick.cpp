// The next target of `episode.order: auto`: what can be picked now. Each target left is judged
// in the world as it is (ground truth from the simulator, as a robot would know it from its
// scene model): whether another object's weight rests on it (Bullet's contact graph), how much
// of its top face its pre-grasp camera sees (ray tests), and whether the fingers' and the
// palm's descent to the grasp would touch anything else (Bullet's contact test of their swept
// boxes). The free target with the most of its face in view goes first; its neighbours'
// displacement while it is grasped is measured. Also the transfer to the next target's start.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

#include "episode_impl.hpp"
#include "siftservo/demo/robot_setup.hpp"
#include "siftservo/servo/geometry.hpp"

namespace siftservo::demo {

namespace {

constexpr double kPreshapeMargin = 0.02;        // [m] between each pad and the object as the fingers descend
constexpr double kMinGrip = 0.012;              // [m] of the object between the pads at the shallowest grasp
constexpr double kSettleTime = 3.0;             // [s] the longest wait for disturbed objects to come to rest
constexpr double kRestSpeed = 0.005;            // [m/s] at rest below this
constexpr double kMovedDuringTransfer = 0.005;  // [m] a target that moved more is transferred to again
constexpr int kTransferRounds = 3;
constexpr double kElsewhere = 0.04;     // [m] at the pre-grasp pose: matches that put the target further off
                                        // are another object's
constexpr double kPriorRadius = 0.025;  // [m] on the face: matches further from where the pick saw them are dropped
constexpr double kToppled = 30.0;       // [deg] a taught face turned further from the top is not approached

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

std::string percent(double share) {
  char text[16];
  std::snprintf(text, sizeof text, "%.0f %%", 100.0 * share);
  return text;
}

}  // namespace

bool Episode::Impl::off_table(const std::string& name) const {
  return world_->pose(name).translation().z() < world_->table_top_height() - 0.02;
}

Episode::Impl::PickCandidate Episode::Impl::assess_pick(std::size_t i) {
  PickCandidate c;
  c.index = i;
  const std::string& name = s_.targets[i].name;
  if (off_table(name)) {
    c.problem = "off the table";
    return c;
  }
  // Its model is of the face taught on top: a target that toppled since (a neighbour removed)
  // would be approached from the side, the arm driven towards the table.
  const Eigen::Vector3d axis = (world_->pose(name) * taught_[i].X_OR()).linear().col(2);
  const double turned = std::acos(std::clamp(-axis.z(), -1.0, 1.0)) * 180.0 / std::numbers::pi;
  if (turned > kToppled) {
    char why[96];
    std::snprintf(why, sizeof why, "toppled (its taught face turned %.0f deg from the top)", turned);
    c.problem = why;
    return c;
  }
  TargetGeometry g;
  try {
    g = target_geometry(s_, *world_, s_.targets[i]);
  } catch (const std::exception& e) {
    c.problem = e.what();
    return c;
  }
  c.under = world_->resting_on(name);
  TargetOutcome scratch;
  scratch.reference_features = static_cast<int>(taught_[i].model.features.size());
  c.refused = refused_at_teaching(i, taught_[i], scratch);
  // The top face from the pre-grasp camera: a 7 x 5 grid of rays over 90 % of its extent; a ray
  // that meets the target is visible when the target is the first body on it.
  const Eigen::Vector3d eye = g.X_WR.translation();
  int meets = 0, visible = 0;
  for (int a = 0; a < 7; ++a)
    for (int b = 0; b < 5; ++b) {
      const Eigen::Vector3d p_C(0.45 * g.width_across * (a / 3.0 - 1.0), 0.45 * g.length_along * (b / 2.0 - 1.0),
                                s_.teach.z_ref);
      const Eigen::Vector3d p = g.X_WR * p_C;
      const std::vector<std::string> hits = world_->ray_hits(eye, eye + 3.0 * (p - eye));
      if (std::find(hits.begin(), hits.end(), name) == hits.end()) continue;
      ++meets;
      if (hits.front() == name) ++visible;
    }
  c.visible_share = meets > 0 ? static_cast<double>(visible) / meets : 0.0;
  // The descent to the grasp: the fingers (pre-shaped to the width across the jaws and 2 cm on
  // each side) and the palm from the pre-grasp pose down the approach, as boxes swept along it.
  // The taught depth first; where it touches something, shallower descents in 5 mm steps while
  // the fingertips still reach kMinGrip below the top face: the deepest free one is taken.
  const grasp::GripperDescription& d = gripper_description_;
  c.opening = std::min(d.max_opening, g.width_across + 2 * kPreshapeMargin);
  const double x_open = c.opening / 2 + d.finger_thickness / 2;
  const double finger_z = d.palm_size.z() / 2 + d.finger_length / 2;
  const Eigen::Vector3d finger_half(d.finger_thickness / 2, d.finger_width / 2, d.finger_length / 2);
  auto touched_at = [&](double offset, double* tips_below_top) {
    Eigen::Isometry3d X_WC = g.X_WR;
    X_WC.translation() += g.X_WR.linear().col(2) * offset;
    const Eigen::Isometry3d X_WP = palm_for_camera(d, X_WC);
    *tips_below_top = g.top_height - (X_WP * Eigen::Vector3d(0.0, 0.0, finger_z + d.finger_length / 2)).z();
    std::vector<std::string> touched;
    auto sweep_box = [&](const Eigen::Vector3d& centre_P, const Eigen::Vector3d& half) {
      Eigen::Isometry3d X = X_WP;
      X.translation() = X_WP * Eigen::Vector3d(centre_P.x(), centre_P.y(), centre_P.z() - offset / 2);
      for (const std::string& n : world_->box_overlaps(X, half + Eigen::Vector3d(0.0, 0.0, offset / 2), {name}))
        if (std::find(touched.begin(), touched.end(), n) == touched.end()) touched.push_back(n);
    };
    sweep_box({x_open, 0.0, finger_z}, finger_half);
    sweep_box({-x_open, 0.0, finger_z}, finger_half);
    sweep_box(Eigen::Vector3d::Zero(), d.palm_size / 2);
    std::sort(touched.begin(), touched.end());
    return touched;
  };
  double below = 0.0;
  c.approach_offset = g.approach_offset;
  c.jaw_contacts = touched_at(g.approach_offset, &below);
  const double min_grip = std::min(kMinGrip, below);
  for (double offset = g.approach_offset - 0.005; !c.jaw_contacts.empty() && offset > 0.0; offset -= 0.005) {
    const std::vector<std::string> touched = touched_at(offset, &below);
    if (below < min_grip) break;
    if (touched.empty()) {
      c.jaw_contacts.clear();
      c.approach_offset = offset;
      c.shallower_mm = 1e3 * (g.approach_offset - offset);
    }
  }
  return c;
}

bool Episode::Impl::choose_next() {
  std::vector<PickCandidate> candidates;
  for (std::size_t k = next_; k < order_.size(); ++k) candidates.push_back(assess_pick(order_[k]));
  // Free first (nothing on it, nothing in the jaws' way), then nothing on it, then anything that
  // can be attempted, then what teaching refused (reported when its turn comes); within a class
  // the most visible, then the earliest listed.
  auto rank = [](const PickCandidate& c) {
    if (!c.problem.empty()) return 4;
    if (c.refused) return 3;
    if (!c.under.empty()) return 2;
    return c.jaw_contacts.empty() ? 0 : 1;
  };
  std::size_t best = 0;
  for (std::size_t k = 1; k < candidates.size(); ++k) {
    const PickCandidate &a = candidates[k], &b = candidates[best];
    // With the jaws' way blocked everywhere: the fewest bodies in the way.
    const bool fewer = rank(a) == 1 && a.jaw_contacts.size() != b.jaw_contacts.size();
    if (rank(a) < rank(b) || (rank(a) == rank(b) &&
                              (fewer ? a.jaw_contacts.size() < b.jaw_contacts.size()
                                     : a.visible_share > b.visible_share + 1e-9 ||
                                           (std::abs(a.visible_share - b.visible_share) <= 1e-9 && a.index < b.index))))
      best = k;
  }
  const PickCandidate& chosen = candidates[best];
  auto why_not = [](const PickCandidate& c) {
    if (!c.problem.empty()) return c.problem;
    if (c.refused) return std::string("refused at teaching");
    if (!c.under.empty()) return joined(c.under) + " on it";
    if (!c.jaw_contacts.empty()) return "the jaws would touch " + joined(c.jaw_contacts);
    return std::string("less of its face in view");
  };
  if (rank(chosen) == 4) {
    // Nothing left can be attempted: each is reported with its reason.
    for (const PickCandidate& c : candidates) {
      TargetOutcome out;
      out.name = s_.targets[c.index].name;
      out.final_task_error = task_error(c.index);
      out.failure = "not reachable: " + c.problem;
      record_outcome(std::move(out));
    }
    next_ = order_.size();
    return false;
  }
  std::ostringstream why;
  why << s_.targets[chosen.index].name << ": top face " << percent(chosen.visible_share) << " in view, "
      << (chosen.under.empty() ? "nothing on it" : joined(chosen.under) + " on it (nothing else is free of weight)")
      << ", "
      << (chosen.jaw_contacts.empty()
              ? "the jaws' way free"
              : "the jaws would touch " + joined(chosen.jaw_contacts) + " (no free grasp left)");
  if (chosen.shallower_mm > 0.0) {
    char text[64];
    std::snprintf(text, sizeof text, " (%.0f mm shallower than taught)", chosen.shallower_mm);
    why << text;
  }
  std::string deferred;
  for (std::size_t k = 0; k < candidates.size(); ++k)
    if (k != best)
      deferred +=
          (deferred.empty() ? "" : "; ") + s_.targets[candidates[k].index].name + " (" + why_not(candidates[k]) + ")";
  if (!deferred.empty()) why << "; later: " << deferred;
  TargetOutcome::Pick pick;
  pick.rank = static_cast<int>(next_) + 1;
  pick.visible_share = chosen.visible_share;
  pick.opening = chosen.opening;
  pick.approach_offset = chosen.approach_offset;
  pick.under = chosen.under;
  pick.jaw_contacts = chosen.jaw_contacts;
  pick.reason = why.str();
  pick_ = pick;
  // The chosen target takes this position; the others keep their order.
  const auto at = std::find(order_.begin() + static_cast<std::ptrdiff_t>(next_), order_.end(), chosen.index);
  std::rotate(order_.begin() + static_cast<std::ptrdiff_t>(next_), at, at + 1);
  return true;
}

void Episode::Impl::start_disturbance(std::size_t i) {
  neighbours_at_start_.clear();
  for (const std::string& name : world_->object_names()) {
    if (name == s_.targets[i].name || std::find(cleared_.begin(), cleared_.end(), name) != cleared_.end()) continue;
    if (off_table(name)) continue;  // off the table already
    neighbours_at_start_.emplace_back(name, world_->pose(name).translation());
  }
}

void Episode::Impl::end_disturbance(TargetOutcome& out) {
  TargetOutcome::Disturbance d;
  for (const auto& [name, p] : neighbours_at_start_) {
    // One that fell off the table counts as moved by as far as it was from the table's edge height.
    Eigen::Vector3d now = world_->pose(name).translation();
    now.z() = std::max(now.z(), world_->table_top_height() - 0.1);
    const double mm = 1e3 * (now - p).norm();
    if (mm > d.max_mm) d.max_mm = mm, d.object = name;
    if (mm > 10.0) ++d.over_10mm;
  }
  neighbours_at_start_.clear();
  out.disturbance = d;
}

void Episode::Impl::apply_region_prior(TargetRun& t, const Eigen::Isometry3d& X_WC) {
  if (!t.X_WR_prior || !t.pipeline) return;
  const servo::ReferenceModel& model = taught_[t.index].model;
  // The face plane n . p = d (reference frame) seen from the camera: p_C = (R + t n^T / d) p_R.
  const Eigen::Isometry3d X_CR = X_WC.inverse() * *t.X_WR_prior;
  const servo::FacePlane& plane = model.plane;
  if (!(plane.distance > 0.0)) return;
  const Eigen::Matrix3d H = X_CR.linear() + X_CR.translation() * plane.normal.transpose() / plane.distance;
  const Eigen::Matrix3d K = Eigen::Vector3d(model.intrinsics.fx, model.intrinsics.fy, 1.0).asDiagonal();
  const Eigen::Matrix3d H_px = K * H * K.inverse();
  const double depth = (X_CR * (plane.distance * plane.normal)).z();
  if (!(depth > 0.0) || !H_px.allFinite()) {
    t.pipeline->set_region_prior(std::nullopt);
    return;
  }
  t.pipeline->set_region_prior(H_px, std::max(12.0, model.intrinsics.fx * kPriorRadius / depth));
}

std::string Episode::Impl::elsewhere(const TargetRun& t, const servo::Diagnostics& d,
                                     const Eigen::Isometry3d& X_WC) const {
  // Only near the reference: a coarse view's planar pose can take the mirrored tilt (IPPE's other
  // solution) until the camera comes closer.
  if (!t.X_WR_prior || d.phase != servo::Phase::kFine || !d.pose_valid || !d.pose_displacement.allFinite()) return {};
  // The displacement d = (R^T t, theta u) of the camera from the reference (X_RC = (R, t)).
  const Eigen::Vector3d w = d.pose_displacement.tail<3>();
  Eigen::Isometry3d X_RC = Eigen::Isometry3d::Identity();
  if (w.norm() > 0.0) X_RC.linear() = Eigen::AngleAxisd(w.norm(), w / w.norm()).toRotationMatrix();
  X_RC.translation() = X_RC.linear() * Eigen::Vector3d(d.pose_displacement.head<3>());
  // A margin of a quarter of the camera's distance from the pre-grasp pose.
  const double off = ((X_WC * X_RC.inverse()).translation() - t.X_WR_prior->translation()).norm();
  const double far = (X_WC.translation() - t.X_WR_prior->translation()).norm();
  if (off <= kElsewhere + 0.25 * far) return {};
  char why[200];
  std::snprintf(why, sizeof why, "the matched features put %s %.0f mm from where the pick saw it (another object's)",
                s_.targets[t.index].name.c_str(), 1e3 * off);
  return why;
}

void Episode::Impl::settle_clutter() {
  const long long limit = std::llround(kSettleTime / dt_);
  for (long long k = 0; k < limit && arm_fault_.empty(); ++k) {
    bool moving = false;
    for (std::size_t n = next_; n < order_.size() && !moving; ++n) {
      const std::string& name = s_.targets[order_[n]].name;
      moving = world_->linear_velocity(name).norm() > kRestSpeed && !off_table(name);
    }
    if (!moving) return;
    step_once();
  }
}

void Episode::Impl::transfer(std::size_t i) {
  pending_.clear();
  active_until_ = -1;
  gripper_->open();
  if (feedforward_) gripper_->set_carrier_velocity(Eigen::Vector3d::Zero());
  const std::string& name = s_.targets[i].name;
  const long long limit = std::llround(60.0 / dt_);
  video_.target = i;
  video_.object_z0 = world_->pose(name).translation().z();
  set_video_state(grasp::State::kTransfer);
  // Chosen in the world as it is now (episode.order auto), the start follows the object where
  // the earlier picks left it; an object that moves meanwhile (it slid off a neighbour just
  // removed) is followed to where it rests, a few rounds at most.
  const int rounds = s_.order == Scenario::Order::kAuto && !moving_scene_ ? kTransferRounds : 1;
  for (int round = 0; round < rounds && arm_fault_.empty(); ++round) {
    const Eigen::Isometry3d X_WO = world_->pose(name);
    if (round > 0 && off_table(name)) return;  // it fell off
    // On a conveyor the start follows where the belt has taken the object (an initial condition
    // of the experiment, as the first target's start is).
    const Eigen::Isometry3d start =
        moving_scene_ ? moved_start(i)
        : s_.order == Scenario::Order::kAuto
            ? Eigen::Isometry3d(X_WO * taught_[i].X_OR() * s_.targets[i].start.pose(s_.teach.z_ref))
            : start_camera_pose(i);
    const Eigen::Isometry3d goal = palm_for_camera(gripper_description_, start);
    std::vector<Eigen::Isometry3d> legs{goal};
    if (s_.order == Scenario::Order::kAuto) {
      // The palm turns the way that does not cross yaw 180 deg (the yaws of top-down grasps and
      // drops lie within half a turn of 0): a turn the short way across it, repeated, would add
      // up on the wrist to its limit. Through the middle yaw when the short way would cross.
      auto yaw = [](const Eigen::Isometry3d& X) { return std::atan2(X.linear()(1, 0), X.linear()(0, 0)); };
      const Eigen::Isometry3d from = gripper_->palm_pose();
      const double a = yaw(from), b = yaw(goal);
      if (std::abs(b - a) > std::numbers::pi) {
        Eigen::Isometry3d middle = goal;
        middle.linear() = servo::rotation_z(0.5 * (a + b) - b) * goal.linear();
        middle.translation() = 0.5 * (from.translation() + goal.translation());
        legs.insert(legs.begin(), middle);
      }
    }
    for (const Eigen::Isometry3d& leg : legs) {
      gripper_->command_palm_motion(leg, s_.sequencer.transfer_speed);
      for (long long k = 0;
           k < limit && !(gripper_->motion_done() && gripper_->fingers_settled()) && arm_fault_.empty(); ++k) {
        if (step_count_ % period_steps_ == 0) log_state(grasp::State::kTransfer, i);
        step_once();
      }
    }
    const Eigen::Isometry3d now = world_->pose(name);
    if ((now.translation() - X_WO.translation()).norm() <= kMovedDuringTransfer &&
        Eigen::AngleAxisd(now.linear() * X_WO.linear().transpose()).angle() <= 0.035)
      break;
  }
}

}  // namespace siftservo::demo
