#include "siftservo/servo/confidence.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <vector>

#include "siftservo/servo/moments.hpp"

namespace siftservo::servo {

double hull_area(std::span<const Keypoint> points) {
  if (points.size() < 3) return 0.0;
  std::vector<Eigen::Vector2d> p;
  p.reserve(points.size());
  for (const Keypoint& k : points) p.emplace_back(k.u, k.v);
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  // Andrew's monotone chain.
  const auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Eigen::Vector2d> hull(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p[i]) <= 0.0) --k;
    hull[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], p[i - 1]) <= 0.0) --k;
    hull[k++] = p[i - 1];
  }
  double area = 0.0;
  for (std::size_t i = 0; i + 1 < k; ++i) area += hull[i].x() * hull[i + 1].y() - hull[i + 1].x() * hull[i].y();
  return 0.5 * std::abs(area);
}

double homography_residual(std::span<const Keypoint> reference, std::span<const Keypoint> current) {
  const std::size_t n = std::min(reference.size(), current.size());
  if (n < 5) return std::numeric_limits<double>::quiet_NaN();
  // Hartley normalisation of both sides, then the 9x9 normal matrix of the DLT.
  const auto normaliser = [n](std::span<const Keypoint> p) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (std::size_t i = 0; i < n; ++i) mean += Eigen::Vector2d(p[i].u, p[i].v);
    mean /= static_cast<double>(n);
    double spread = 0.0;
    for (std::size_t i = 0; i < n; ++i) spread += (Eigen::Vector2d(p[i].u, p[i].v) - mean).norm();
    spread /= static_cast<double>(n);
    const double s = spread > 0.0 ? std::sqrt(2.0) / spread : 1.0;
    Eigen::Matrix3d T;
    T << s, 0, -s * mean.x(), 0, s, -s * mean.y(), 0, 0, 1;
    return T;
  };
  const Eigen::Matrix3d Tr = normaliser(reference);
  const Eigen::Matrix3d Tc = normaliser(current);
  Eigen::Matrix<double, 9, 9> M = Eigen::Matrix<double, 9, 9>::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d x = Tr * Eigen::Vector3d(reference[i].u, reference[i].v, 1.0);
    const Eigen::Vector3d y = Tc * Eigen::Vector3d(current[i].u, current[i].v, 1.0);
    Eigen::Matrix<double, 2, 9> a;
    a << 0, 0, 0, -y.z() * x.transpose(), y.y() * x.transpose(),  //
        y.z() * x.transpose(), 0, 0, 0, -y.x() * x.transpose();
    M.noalias() += a.transpose().lazyProduct(a);  // coefficient-wise: 9 x 9 from depth 2 is no GEMM
  }
  if (!M.allFinite()) return std::numeric_limits<double>::quiet_NaN();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 9, 9>> eig(M);
  const Eigen::Matrix<double, 9, 1> h = eig.eigenvectors().col(0);
  Eigen::Matrix3d Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  const Eigen::Matrix3d H = Tc.inverse() * Hn * Tr;
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d p = H * Eigen::Vector3d(reference[i].u, reference[i].v, 1.0);
    if (!(std::abs(p.z()) > 1e-12)) return std::numeric_limits<double>::quiet_NaN();
    sum += (p.head<2>() / p.z() - Eigen::Vector2d(current[i].u, current[i].v)).squaredNorm();
  }
  return std::sqrt(sum / static_cast<double>(n - 4));
}

Confidence assess_confidence(std::span<const Keypoint> used, std::span<const Keypoint> current, const FacePlane& plane,
                             double lambda, double reference_hull_area, const ConfidenceOptions& options) {
  Confidence c;
  c.pixel_sigma = options.pixel_sigma;
  if (current.size() == used.size() && used.size() >= 12) {
    // Measured noise only where the fit has enough redundancy to mean something.
    const double measured = homography_residual(used, current);
    if (std::isfinite(measured)) c.pixel_sigma = std::max(c.pixel_sigma, measured);
  }
  c.features = static_cast<int>(used.size());
  c.coverage = reference_hull_area > 0.0 ? std::min(1.0, hull_area(used) / reference_hull_area) : 0.0;
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  int valid = 0;
  for (const Keypoint& k : used) {
    if (!std::isfinite(k.u) || !std::isfinite(k.v)) continue;
    const double z = plane.back_project(k.u, k.v, lambda).z();
    if (!(z > 0.0) || !std::isfinite(z)) continue;
    const Eigen::Matrix<double, 2, 6> L = point_interaction(k.u, k.v, z, lambda);
    A.noalias() += L.transpose() * L;
    ++valid;
  }
  if (valid >= 3 && std::isfinite(A.sum())) {
    c.information = A;
    // Covariance sigma^2 A^-1 through the eigen-decomposition (A is symmetric positive
    // semi-definite); a null direction gives infinite variance on the axes it touches.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(A);
    const Eigen::Matrix<double, 6, 1> w = eig.eigenvalues();
    const double floor = 1e-12 * std::max(w.maxCoeff(), 1e-300);
    Vector6d variance = Vector6d::Zero();
    for (int j = 0; j < 6; ++j) {
      const Eigen::Matrix<double, 6, 1> e = eig.eigenvectors().col(j);
      for (int a = 0; a < 6; ++a) {
        if (w(j) > floor)
          variance(a) += e(a) * e(a) / w(j);
        else if (std::abs(e(a)) > 1e-9)
          variance(a) = std::numeric_limits<double>::infinity();
      }
    }
    c.sigma = c.pixel_sigma * variance.cwiseSqrt();
  }
  c.sigma_translation = c.sigma.head<3>().maxCoeff();
  c.sigma_rotation = c.sigma.tail<3>().maxCoeff();
  c.high = c.features >= options.min_features && c.sigma_translation <= options.max_sigma_translation &&
           c.sigma_rotation <= options.max_sigma_rotation;
  if (!c.high) {
    static constexpr std::array<const char*, 6> kAxis{"x", "y", "z", "alpha", "beta", "gamma"};
    char text[200];
    // The worst axis relative to its bound.
    int worst = 0;
    double ratio = -1.0;
    for (int a = 0; a < 6; ++a) {
      const double bound = a < 3 ? options.max_sigma_translation : options.max_sigma_rotation;
      if (c.sigma(a) / bound > ratio) {
        ratio = c.sigma(a) / bound;
        worst = a;
      }
    }
    char uncertain[80];
    if (!std::isfinite(c.sigma(worst)))
      std::snprintf(uncertain, sizeof uncertain, "%s not determined", kAxis[static_cast<std::size_t>(worst)]);
    else if (worst < 3)
      std::snprintf(uncertain, sizeof uncertain, "%s uncertain by %.2g mm", kAxis[static_cast<std::size_t>(worst)],
                    1e3 * c.sigma(worst));
    else
      std::snprintf(uncertain, sizeof uncertain, "%s uncertain by %.2g deg", kAxis[static_cast<std::size_t>(worst)],
                    c.sigma(worst) * 180.0 / std::numbers::pi);
    std::snprintf(text, sizeof text, "features cover %.0f %% of the reference face (%d feature%s; %s)",
                  100.0 * c.coverage, c.features, c.features == 1 ? "" : "s", uncertain);
    c.reason = text;
  }
  return c;
}

}  // namespace siftservo::servo

namespace siftservo::servo {

double Confidence::sigma_along(const Vector6d& g) const {
  if (!information.allFinite() || information.isZero(0.0)) return std::numeric_limits<double>::infinity();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(information);
  const Eigen::Matrix<double, 6, 1> w = eig.eigenvalues();
  const double floor = 1e-12 * std::max(w.maxCoeff(), 1e-300);
  double variance = 0.0;
  for (int j = 0; j < 6; ++j) {
    const double projection = eig.eigenvectors().col(j).dot(g);
    if (w(j) > floor)
      variance += projection * projection / w(j);
    else if (std::abs(projection) > 1e-9 * g.norm())
      return std::numeric_limits<double>::infinity();
  }
  return pixel_sigma * std::sqrt(variance);
}

}  // namespace siftservo::servo
