#include "siftservo/servo/geometry.hpp"

#include <cmath>
#include <numbers>

namespace siftservo::servo {

void Intrinsics::validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("Intrinsics: " + what); };
  if (!(std::isfinite(fx) && fx > 0.0)) fail("fx must be finite and > 0, got " + std::to_string(fx));
  if (!(std::isfinite(fy) && fy > 0.0)) fail("fy must be finite and > 0, got " + std::to_string(fy));
  if (!std::isfinite(cx) || !std::isfinite(cy)) fail("cx, cy must be finite");
  if (width <= 0 || height <= 0)
    fail("width and height must be > 0, got " + std::to_string(width) + "x" + std::to_string(height));
  // The paper's moments use one focal length lambda for u and v.
  if (std::abs(fx - fy) > 1e-6 * fx)
    fail("square pixels required (fx == fy), got fx=" + std::to_string(fx) + " fy=" + std::to_string(fy));
}

Eigen::Matrix3d Intrinsics::matrix() const {
  Eigen::Matrix3d K;
  K << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return K;
}

double wrap_angle(double angle) {
  constexpr double kPi = std::numbers::pi;
  constexpr double kTwoPi = 2.0 * kPi;
  // Shortcuts that give std::remainder's result bit for bit (the difference of two wrapped
  // angles, the common case, takes the second): within [-pi, pi] the remainder is the angle
  // itself; within (pi, 2 pi) it is angle - 2 pi (angle + 2 pi below -pi), exact by Sterbenz.
  const double magnitude = std::abs(angle);
  if (magnitude <= kPi) return angle > -kPi ? angle : angle + kTwoPi;
  if (magnitude < kTwoPi) return angle > 0.0 ? angle - kTwoPi : angle + kTwoPi;
  double a = std::remainder(angle, kTwoPi);  // in [-pi, pi]
  if (a <= -kPi) a += kTwoPi;
  return a;
}

CircularMean circular_mean(std::span<const double> angles) {
  double s = 0.0;
  double c = 0.0;
  for (double a : angles) {
    s += std::sin(a);
    c += std::cos(a);
  }
  return {std::atan2(s, c), std::hypot(s, c)};
}

Eigen::Matrix2d rotation2d(double angle) {
  const double c = std::cos(angle);
  const double s = std::sin(angle);
  Eigen::Matrix2d r;
  r << c, -s, s, c;
  return r;
}

Eigen::Matrix3d rotation_x(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix(); }
Eigen::Matrix3d rotation_y(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }
Eigen::Matrix3d rotation_z(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

Eigen::Matrix3d skew(const Eigen::Vector3d& t) {
  Eigen::Matrix3d m;
  m << 0.0, -t.z(), t.y(), t.z(), 0.0, -t.x(), -t.y(), t.x(), 0.0;
  return m;
}

Eigen::Isometry3d integrate_twist(const Eigen::Isometry3d& X_WC, const Vector6d& twist, double dt) {
  // Exponential map of se(3): rotation by Rodrigues, translation by the left Jacobian V.
  const Eigen::Vector3d v = twist.head<3>() * dt;
  const Eigen::Vector3d w = twist.tail<3>() * dt;
  const double theta = w.norm();
  const Eigen::Matrix3d W = skew(w);
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d V = Eigen::Matrix3d::Identity();
  if (theta > 1e-12) {
    const double a = std::sin(theta) / theta;
    const double b = (1.0 - std::cos(theta)) / (theta * theta);
    const double c = (theta - std::sin(theta)) / (theta * theta * theta);
    R += a * W + b * W * W;
    V += b * W + c * W * W;
  } else {
    R += W + 0.5 * W * W;
    V += 0.5 * W;
  }
  Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
  step.linear() = R;
  step.translation() = V * v;
  return X_WC * step;
}

}  // namespace siftservo::servo
