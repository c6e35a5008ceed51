#include "siftservo/servo/task_space.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "siftservo/servo/geometry.hpp"
#include "siftservo/servo/planar_pose.hpp"

namespace siftservo::servo {

namespace {
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

// The task frame T expressed in the camera frame: x_T = x_C, y_T = -y_C, z_T = -z_C.
const Eigen::Matrix3d& task_from_camera() {
  static const Eigen::Matrix3d C = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  return C;
}
}  // namespace

double TaskError::max_translation_mm() const { return std::max({std::abs(x_mm), std::abs(y_mm), std::abs(z_mm)}); }
double TaskError::max_rotation_deg() const {
  return std::max({std::abs(alpha_deg), std::abs(beta_deg), std::abs(gamma_deg)});
}

Eigen::Isometry3d pose_from_task(double dx, double dy, double dz, double alpha, double beta, double gamma) {
  const Eigen::Matrix3d& C = task_from_camera();
  const Eigen::Matrix3d R_T = rotation_z(gamma) * rotation_y(beta) * rotation_x(alpha);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = C * R_T * C;  // C is its own inverse
  X.translation() = C * Eigen::Vector3d(dx, dy, dz);
  return X;
}

TaskError task_error(const Eigen::Isometry3d& X_RC) {
  const Eigen::Matrix3d& C = task_from_camera();
  const Eigen::Matrix3d R = C * X_RC.linear() * C;
  const Eigen::Vector3d t = C * X_RC.translation();
  // R = Rz(g) Ry(b) Rx(a): b = -asin(R20), a = atan2(R21, R22), g = atan2(R10, R00).
  TaskError e;
  e.x_mm = 1000.0 * t.x();
  e.y_mm = 1000.0 * t.y();
  e.z_mm = 1000.0 * t.z();
  e.beta_deg = -std::asin(std::clamp(R(2, 0), -1.0, 1.0)) * kRadToDeg;
  e.alpha_deg = std::atan2(R(2, 1), R(2, 2)) * kRadToDeg;
  e.gamma_deg = std::atan2(R(1, 0), R(0, 0)) * kRadToDeg;
  return e;
}

Eigen::Matrix<double, 6, 1> camera_displacement(const TaskError& e) {
  constexpr double kRad = std::numbers::pi / 180.0;
  const Eigen::Isometry3d X_RC = pose_from_task(e.x_mm * 1e-3, e.y_mm * 1e-3, e.z_mm * 1e-3, e.alpha_deg * kRad,
                                                e.beta_deg * kRad, e.gamma_deg * kRad);
  Eigen::Matrix<double, 6, 1> d;
  d << X_RC.linear().transpose() * X_RC.translation(), rotation_vector(X_RC.linear());
  return d;
}

}  // namespace siftservo::servo
