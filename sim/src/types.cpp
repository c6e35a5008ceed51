#include "siftservo/sim/types.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace siftservo::sim {

Eigen::Isometry3d pose_from_xyz_rpy(double x, double y, double z, double roll, double pitch, double yaw) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

Eigen::Vector3d rpy_from_rotation(const Eigen::Matrix3d& R) {
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  double roll = 0.0;
  double yaw = 0.0;
  if (std::abs(std::cos(pitch)) > 1e-9) {
    roll = std::atan2(R(2, 1), R(2, 2));
    yaw = std::atan2(R(1, 0), R(0, 0));
  } else {
    // Gimbal lock: only roll - yaw (or roll + yaw) is defined; put it all in yaw.
    yaw = std::atan2(-R(0, 1), R(1, 1));
  }
  return {roll, pitch, yaw};
}

Eigen::Isometry3d interpolate_pose(const Eigen::Isometry3d& X_a, const Eigen::Isometry3d& X_b, double s) {
  const Eigen::Quaterniond q_a(X_a.linear());
  const Eigen::Quaterniond q_b(X_b.linear());
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q_a.slerp(s, q_b).toRotationMatrix();
  X.translation() = (1.0 - s) * X_a.translation() + s * X_b.translation();
  return X;
}

void PinholeCamera::validate() const {
  auto fail = [&](const std::string& what) {
    std::ostringstream os;
    os << "camera: " << what << " (fx=" << fx << " fy=" << fy << " cx=" << cx << " cy=" << cy << " width=" << width
       << " height=" << height << " near=" << near << " far=" << far << ")";
    throw SimError(os.str());
  };
  if (!std::isfinite(fx) || !std::isfinite(fy) || fx <= 0.0 || fy <= 0.0) fail("fx and fy must be finite and > 0");
  if (!std::isfinite(cx) || !std::isfinite(cy)) fail("cx and cy must be finite");
  if (width <= 0 || height <= 0 || width > 16384 || height > 16384) fail("width and height must be in [1, 16384]");
  if (!std::isfinite(near) || !std::isfinite(far) || near <= 0.0 || far <= near) fail("need 0 < near < far");
}

std::optional<Eigen::Vector2d> PinholeCamera::project(const Eigen::Vector3d& p_C) const {
  if (!(p_C.z() > 0.0)) return std::nullopt;
  return Eigen::Vector2d(fx * p_C.x() / p_C.z() + cx, fy * p_C.y() / p_C.z() + cy);
}

PinholeCamera PinholeCamera::centred(int width, int height, double f) {
  PinholeCamera c;
  c.fx = f;
  c.fy = f;
  c.width = width;
  c.height = height;
  c.cx = 0.5 * (width - 1);
  c.cy = 0.5 * (height - 1);
  return c;
}

}  // namespace siftservo::sim
