// Task space (the paper's Fig. 1): coordinates of the current camera relative to the reference
// camera in the task frame T, whose x axis is the camera's x, whose z axis points away from the
// object (the manipulator's vertical) and y = z cross x (= -camera y). So dz > 0 is farther from
// the object. Orientation: R_T = Rz(gamma) Ry(beta) Rx(alpha), all about T's axes at the camera.
#pragma once

#include <Eigen/Geometry>

namespace siftservo::servo {

/// Task-space displacement of the camera from the reference: mm and degrees.
struct TaskError {
  double x_mm = 0.0, y_mm = 0.0, z_mm = 0.0;
  double alpha_deg = 0.0, beta_deg = 0.0, gamma_deg = 0.0;
  [[nodiscard]] double max_translation_mm() const;
  [[nodiscard]] double max_rotation_deg() const;
};

/// X_RC (camera in the reference camera frame) from a task-space displacement (m, rad).
[[nodiscard]] Eigen::Isometry3d pose_from_task(double dx, double dy, double dz, double alpha, double beta,
                                               double gamma);
/// The task-space displacement of X_RC.
[[nodiscard]] TaskError task_error(const Eigen::Isometry3d& X_RC);
/// The camera's displacement from the reference in the convention of the controllers' residual
/// estimate (Diagnostics::axis_error): the camera's position in the reference frame in camera
/// axes (m), then the rotation vector of R_RC (rad); from a task-space error (mm, deg).
[[nodiscard]] Eigen::Matrix<double, 6, 1> camera_displacement(const TaskError& error);

}  // namespace siftservo::servo
