#include "siftservo/robot/kinematics.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace siftservo::robot {

namespace {

void check_q(const RobotModel& model, const Eigen::VectorXd& q) {
  if (q.size() != model.dofs())
    throw RobotError(model.label() + ": joint vector has " + std::to_string(q.size()) + " entries, the arm " +
                     std::to_string(model.dofs()) + " joints");
  if (!q.allFinite()) throw RobotError(model.label() + ": joint vector is not finite");
}

Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

/// A deterministic spread of start points over the joint ranges (a Halton sequence).
std::vector<Eigen::VectorXd> spread_seeds(const RobotModel& model, int count) {
  static constexpr int kPrimes[] = {2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37};
  const Eigen::VectorXd lo = model.lower_limits(), hi = model.upper_limits();
  const int n = model.dofs();
  std::vector<Eigen::VectorXd> out;
  for (int k = 1; k <= count; ++k) {
    Eigen::VectorXd q(n);
    for (int j = 0; j < n; ++j) {
      const int base = kPrimes[j % 12];
      double f = 1.0, r = 0.0;
      for (int i = k; i > 0; i /= base) {
        f /= base;
        r += f * (i % base);
      }
      // Keep away from the limits themselves, where the solver would stall.
      q(j) = lo(j) + (0.05 + 0.9 * r) * (hi(j) - lo(j));
    }
    out.push_back(q);
  }
  return out;
}

}  // namespace

std::vector<Eigen::Isometry3d> link_poses(const RobotModel& model, const Eigen::VectorXd& q) {
  check_q(model, q);
  std::vector<Eigen::Isometry3d> X(model.links.size(), Eigen::Isometry3d::Identity());
  Eigen::Index i = 0;
  for (std::size_t k = 0; k < model.joints.size(); ++k) {
    const Joint& j = model.joints[k];
    Eigen::Isometry3d X_PC = j.X_PJ;
    if (!j.fixed) X_PC = X_PC * Eigen::AngleAxisd(q(i++), j.axis);
    X[k + 1] = X[k] * X_PC;
  }
  return X;
}

Eigen::Isometry3d tool_pose(const RobotModel& model, const Eigen::VectorXd& q, const Eigen::Isometry3d& X_FT) {
  return link_poses(model, q).back() * X_FT;
}

Eigen::MatrixXd tool_jacobian(const RobotModel& model, const Eigen::VectorXd& q, const Eigen::Isometry3d& X_FT) {
  const auto X = link_poses(model, q);
  const Eigen::Vector3d p_tool = (X.back() * X_FT).translation();
  Eigen::MatrixXd J(6, model.dofs());
  Eigen::Index i = 0;
  for (std::size_t k = 0; k < model.joints.size(); ++k) {
    const Joint& j = model.joints[k];
    if (j.fixed) continue;
    // The joint frame coincides with the child link frame (the rotation is about its origin).
    const Eigen::Vector3d z = X[k + 1].linear() * j.axis;
    const Eigen::Vector3d p = X[k + 1].translation();
    J.block<3, 1>(0, i) = z.cross(p_tool - p);
    J.block<3, 1>(3, i) = z;
    ++i;
  }
  return J;
}

double manipulability(const Eigen::MatrixXd& J) {
  const Eigen::MatrixXd G =
      J.cols() >= J.rows() ? Eigen::MatrixXd(J * J.transpose()) : Eigen::MatrixXd(J.transpose() * J);
  return std::sqrt(std::max(0.0, G.determinant()));
}

Vector6d pose_error(const Eigen::Isometry3d& X, const Eigen::Isometry3d& X_goal) {
  Vector6d e;
  e.head<3>() = X_goal.translation() - X.translation();
  e.tail<3>() = rotation_vector(X_goal.linear() * X.linear().transpose());
  return e;
}

JointLimitResult limit_joint_velocity(const RobotModel& model, const Eigen::VectorXd& q,
                                      const Eigen::VectorXd& qdot_des, const Eigen::VectorXd& qdot_prev, double h,
                                      const Eigen::VectorXd& max_acceleration) {
  const Eigen::Index n = q.size();
  const Eigen::VectorXd lo = model.lower_limits(), hi = model.upper_limits();
  const Eigen::VectorXd vmax = model.velocity_limits();
  const Eigen::VectorXd amax = max_acceleration.size() == n ? max_acceleration : Eigen::VectorXd::Constant(n, 4.0);
  JointLimitResult r;
  Eigen::VectorXd qdot = qdot_des;
  // One common scale: velocity limits and braking before the position limits.
  double scale = 1.0;
  for (Eigen::Index j = 0; j < n; ++j) {
    const double v = std::abs(qdot(j));
    if (v <= 0.0) continue;
    scale = std::min(scale, vmax(j) / v);
    const double room = qdot(j) > 0 ? hi(j) - q(j) : q(j) - lo(j);
    const double brake = std::sqrt(2.0 * amax(j) * std::max(0.0, room));
    if (brake / v < scale) {
      scale = brake / v;
      r.blocking_joint = static_cast<int>(j);
    }
  }
  scale = std::max(0.0, scale);
  qdot *= scale;
  r.scale = scale;

  // Acceleration limits: move from the previous velocity toward the new one, one common share.
  const Eigen::VectorXd dv = qdot - qdot_prev;
  double share = 1.0;
  for (Eigen::Index j = 0; j < n; ++j)
    if (std::abs(dv(j)) > amax(j) * h) share = std::min(share, amax(j) * h / std::abs(dv(j)));
  qdot = qdot_prev + share * dv;

  // Never past a position limit within this step.
  for (Eigen::Index j = 0; j < n; ++j) {
    const double next = q(j) + qdot(j) * h;
    if (next > hi(j)) qdot(j) = std::max(0.0, (hi(j) - q(j)) / h);
    if (next < lo(j)) qdot(j) = std::min(0.0, (lo(j) - q(j)) / h);
  }
  r.qdot = qdot;
  return r;
}

Resolution resolve_twist(const RobotModel& model, const Eigen::VectorXd& q, const Eigen::MatrixXd& J,
                         const Vector6d& twist, const Eigen::VectorXd& qdot_prev, double h,
                         const ResolveOptions& options) {
  check_q(model, q);
  const Eigen::Index n = q.size();
  if (J.rows() != 6 || J.cols() != n) throw RobotError(model.label() + ": Jacobian has the wrong size");
  if (qdot_prev.size() != n || !qdot_prev.allFinite())
    throw RobotError(model.label() + ": previous joint velocity is not usable");
  if (!twist.allFinite()) throw RobotError(model.label() + ": twist is not finite");
  if (!(h > 0.0) || !std::isfinite(h)) throw RobotError(model.label() + ": time step must be > 0");
  Resolution r;

  // Damped least squares through the SVD; the damping grows as the smallest singular value of J
  // falls below the threshold, so that the joint speeds stay bounded through a singularity.
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::VectorXd s = svd.singularValues();
  const Eigen::Index rank = s.size();  // min(6, n)
  r.sigma_min = s(rank - 1);
  r.manipulability = manipulability(J);
  double lambda2 = 0.0;
  if (r.sigma_min < options.singular_threshold) {
    const double x = r.sigma_min / options.singular_threshold;
    lambda2 = (1.0 - x * x) * options.max_damping * options.max_damping;
  }
  Eigen::MatrixXd J_pinv = Eigen::MatrixXd::Zero(n, 6);
  for (Eigen::Index k = 0; k < rank; ++k) {
    const double sk = s(k);
    const double g = sk / (sk * sk + lambda2);
    if (!std::isfinite(g) || sk < 1e-12) continue;
    J_pinv += g * svd.matrixV().col(k) * svd.matrixU().col(k).transpose();
  }
  Eigen::VectorXd qdot = J_pinv * twist;

  // Joint-limit avoidance in the null space: the gradient of a cost that is zero inside the
  // margins and grows quadratically within them.
  const Eigen::VectorXd lo = model.lower_limits(), hi = model.upper_limits();
  Eigen::VectorXd grad = Eigen::VectorXd::Zero(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const double m = options.limit_margin;
    if (q(j) < lo(j) + m) grad(j) = (q(j) - (lo(j) + m)) / m;
    if (q(j) > hi(j) - m) grad(j) = (q(j) - (hi(j) - m)) / m;
  }
  if (grad.squaredNorm() > 0.0) {
    const Eigen::MatrixXd P = Eigen::MatrixXd::Identity(n, n) - J_pinv * J;
    qdot += P * (-options.limit_gain * grad);
  }

  const JointLimitResult limited = limit_joint_velocity(model, q, qdot, qdot_prev, h, options.max_acceleration);
  qdot = limited.qdot;
  r.scale = limited.scale;
  r.blocking_joint = limited.blocking_joint;
  r.qdot = qdot;
  r.twist_error = (J * qdot - twist).norm();
  return r;
}

IkResult solve_ik(const RobotModel& model, const Eigen::Isometry3d& X_BT_goal, const Eigen::Isometry3d& X_FT,
                  const IkOptions& options) {
  const int n = model.dofs();
  const Eigen::VectorXd lo = model.lower_limits(), hi = model.upper_limits();
  std::vector<Eigen::VectorXd> seeds;
  for (const auto& s : options.seeds)
    if (s.size() == n && s.allFinite()) seeds.push_back(s.cwiseMax(lo).cwiseMin(hi));
  if (model.home.size() == n) seeds.insert(seeds.begin() + (seeds.empty() ? 0 : 1), model.home);
  const Eigen::VectorXd preferred = seeds.empty() ? Eigen::VectorXd(0.5 * (lo + hi)) : seeds.front();
  // Above the table: link frames after the first moving link, and the tool.
  auto clear_of_table = [&](const Eigen::VectorXd& q) {
    const auto X = link_poses(model, q);
    for (std::size_t k = 2; k < X.size(); ++k)
      if (X[k].translation().z() < options.min_link_z) return false;
    return (X.back() * X_FT).translation().z() >= options.min_link_z;
  };
  for (auto& s : spread_seeds(model, 40)) seeds.push_back(std::move(s));

  IkResult best;
  best.q = preferred;
  double best_cost = std::numeric_limits<double>::infinity();
  bool best_converged = false;
  double best_distance = std::numeric_limits<double>::infinity();
  const int rows = options.position_only ? 3 : 6;
  for (const Eigen::VectorXd& seed : seeds) {
    Eigen::VectorXd q = seed;
    double lambda = 1e-3;
    const double wr = options.rotation_weight;
    auto weighted = [wr](Vector6d v) {
      v.tail<3>() *= wr;
      return v;
    };
    Vector6d e = pose_error(tool_pose(model, q, X_FT), X_BT_goal);
    double cost = weighted(e).head(rows).squaredNorm();
    for (int it = 0; it < options.max_iterations; ++it) {
      const double pe = e.head<3>().norm(), re = e.tail<3>().norm();
      if (pe < options.position_tolerance && (options.position_only || re < options.rotation_tolerance)) break;
      Eigen::MatrixXd Jw = tool_jacobian(model, q, X_FT);
      Jw.bottomRows<3>() *= wr;
      const Eigen::MatrixXd J = Jw.topRows(rows);
      const Eigen::MatrixXd A = J.transpose() * J + lambda * Eigen::MatrixXd::Identity(n, n);
      const Eigen::VectorXd dq = A.ldlt().solve(J.transpose() * weighted(e).head(rows));
      const Eigen::VectorXd q_try = (q + dq).cwiseMax(lo).cwiseMin(hi);
      const Vector6d e_try = pose_error(tool_pose(model, q_try, X_FT), X_BT_goal);
      const double cost_try = weighted(e_try).head(rows).squaredNorm();
      if (cost_try < cost) {
        q = q_try;
        e = e_try;
        cost = cost_try;
        lambda = std::max(1e-7, lambda * 0.3);
      } else {
        lambda *= 10.0;
        if (lambda > 1e6) break;
      }
    }
    const double pe = e.head<3>().norm(), re = e.tail<3>().norm();
    const bool converged = pe < options.position_tolerance &&
                           (options.position_only || re < options.rotation_tolerance) && clear_of_table(q);
    const double distance = (q - preferred).norm();
    const bool better =
        converged ? (!best_converged || distance < best_distance) : (!best_converged && cost < best_cost);
    if (better) {
      best.q = q;
      best.position_error = pe;
      best.rotation_error = re;
      best.converged = converged;
      best_converged = converged;
      best_cost = cost;
      best_distance = distance;
    }
  }
  return best;
}

std::string reach_problem(const RobotModel& model, const Eigen::Isometry3d& X_BT_goal, const Eigen::Isometry3d& X_FT,
                          const std::vector<Eigen::VectorXd>& seeds, Eigen::VectorXd* q, double max_rotation_off) {
  IkOptions o;
  o.seeds = seeds;
  const IkResult full = solve_ik(model, X_BT_goal, X_FT, o);
  if (full.converged) {
    if (q != nullptr) *q = full.q;
    return {};
  }
  char buf[160];
  IkOptions pos = o;
  pos.position_only = true;
  const IkResult at = solve_ik(model, X_BT_goal, X_FT, pos);
  if (!at.converged) {
    std::snprintf(buf, sizeof buf, "out of reach by %.0f mm", 1000.0 * at.position_error);
    return buf;
  }
  // The position can be reached: the nearest orientation there (position first).
  IkOptions near = o;
  near.rotation_weight = 0.02;
  near.rotation_tolerance = std::max(max_rotation_off, o.rotation_tolerance);
  const IkResult r = solve_ik(model, X_BT_goal, X_FT, near);
  if (r.converged && max_rotation_off > 0.0) {
    if (q != nullptr) *q = r.q;
    return {};
  }
  constexpr double kDeg = 180.0 / 3.14159265358979323846;
  if (r.position_error <= 10.0 * o.position_tolerance)
    std::snprintf(buf, sizeof buf, "orientation not reachable: %.1f deg off (%d joints)", r.rotation_error * kDeg,
                  model.dofs());
  else
    std::snprintf(buf, sizeof buf, "out of reach in this orientation: %.0f mm and %.1f deg off (%d joints)",
                  1000.0 * r.position_error, r.rotation_error * kDeg, model.dofs());
  return buf;
}

Vector6d uncontrollable_twist(const Eigen::MatrixXd& J) {
  if (J.cols() >= 6) return Vector6d::Zero();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeFullU);
  return svd.matrixU().col(5);
}

}  // namespace siftservo::robot
