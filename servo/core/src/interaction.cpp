// Interaction matrices of the moments (section IV), derived as the exact time derivatives of the
// features computed in moments.cpp. Every row is checked against finite differences of the
// feature functions in tests/servo/test_interaction.cpp.
#include <cmath>

#include "pair_sums.hpp"
#include "siftservo/servo/geometry.hpp"
#include "siftservo/servo/moments.hpp"

namespace siftservo::servo {

DepthModel DepthModel::uniform(std::size_t n, double z) {
  DepthModel d;
  d.depth.assign(n, z);
  return d;
}

Eigen::Matrix<double, 2, 6> point_interaction(double u, double v, double z, double lambda) {
  // The classical point Jacobian (Hutchinson et al. 1996) in pixels, for the camera twist.
  Eigen::Matrix<double, 2, 6> L;
  L << -lambda / z, 0.0, u / z, u * v / lambda, -(lambda * lambda + u * u) / lambda, v,  //
      0.0, -lambda / z, v / z, (lambda * lambda + v * v) / lambda, -u * v / lambda, -u;
  return L;
}

RowVector6d orientation_interaction(double x, double y, double phi, double rho, double a, double b) {
  // The image motion field of a surface with inverse depth rho(x, y) is
  //   xdot = rho (-T_x + x T_z) + x y w_x - (1 + x^2) w_y + y w_z
  //   ydot = rho (-T_y + y T_z) + (1 + y^2) w_x - x y w_y - x w_z.
  // A keypoint direction t = (cos phi, sin phi) is carried by its gradient G = d(xdot, ydot)/d(x, y);
  // phidot = t_perp^T G t = c s (G22 - G11) + c^2 G21 - s^2 G12.
  RowVector6d g11;
  RowVector6d g12;
  RowVector6d g21;
  RowVector6d g22;
  g11 << -a, 0.0, a * x + rho, y, -2.0 * x, 0.0;
  g12 << -b, 0.0, b * x, x, 0.0, 1.0;
  g21 << 0.0, -a, a * y, 0.0, -y, -1.0;
  g22 << 0.0, -b, b * y + rho, 2.0 * y, -x, 0.0;
  const double c = std::cos(phi);
  const double s = std::sin(phi);
  return c * s * (g22 - g11) + c * c * g21 - s * s * g12;
}

std::array<RowVector6d, kFeatureCount> interaction_rows(const Moments& m, const DepthModel& depth, double lambda) {
  std::array<RowVector6d, kFeatureCount> rows;
  for (auto& r : rows) r.setZero();
  const std::size_t n = static_cast<std::size_t>(m.n);
  if (n == 0 || depth.depth.size() != n || !(lambda > 0.0)) return rows;
  const bool have_gradient = depth.inverse_depth_gradient.size() == n;
  const auto& cp = m.current_points;
  const auto& rp = m.reference_points;
  const double inv_n = 1.0 / static_cast<double>(n);

  // Per-feature rows: image point (2x6), orientation and scale.
  std::vector<Eigen::Matrix<double, 2, 6>> Lp(n);
  std::vector<RowVector6d> Lphi(n);
  std::vector<RowVector6d> Lsigma(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double z = depth.depth[i];
    const double rho = 1.0 / z;
    const double x = cp[i].u / lambda;
    const double y = cp[i].v / lambda;
    const Eigen::Vector2d grad = have_gradient ? depth.inverse_depth_gradient[i] : Eigen::Vector2d::Zero();
    Lp[i] = point_interaction(cp[i].u, cp[i].v, z, lambda);
    Lphi[i] = orientation_interaction(x, y, cp[i].phi, rho, grad.x(), grad.y());
    // sigma = K / Z  =>  sigmadot = sigma (T_z / Z + y w_x - x w_y)   (Zdot = -T_z - w_x Y + w_y X)
    Lsigma[i] << 0.0, 0.0, cp[i].sigma * rho, cp[i].sigma * y, -cp[i].sigma * x, 0.0;
  }

  // Delta f_gamma = circmean(phi^_i - phi_i): d/dt = -sum cos(d_i - Delta) phidot_i / R.
  RowVector6d Ldelta = RowVector6d::Zero();
  {
    double s = 0.0;
    double c = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double d = wrap_angle(rp[i].phi - cp[i].phi);
      s += std::sin(d);
      c += std::cos(d);
    }
    const double resultant = std::hypot(s, c);
    if (resultant > 0.0) {
      for (std::size_t i = 0; i < n; ++i) {
        const double d = wrap_angle(rp[i].phi - cp[i].phi);
        Ldelta -= std::cos(d - m.delta_gamma) * Lphi[i] / resultant;
      }
    }
  }
  rows[static_cast<std::size_t>(Feature::kGamma)] = -Ldelta;

  // Derotated points p'_i = R(Delta) p_i: d/dt = R (L_p + J p_i Ldelta), J p = (-v, u).
  const Eigen::Matrix2d R = rotation2d(m.delta_gamma);
  std::vector<Eigen::Matrix<double, 2, 6>> Lq(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d jp(-cp[i].v, cp[i].u);
    Lq[i] = R * (Lp[i] + jp * Ldelta);
  }

  // Centroid (eq 6) and mean scale (eq 8).
  for (std::size_t i = 0; i < n; ++i) {
    rows[static_cast<std::size_t>(Feature::kX)] += Lq[i].row(0) * inv_n;
    rows[static_cast<std::size_t>(Feature::kY)] += Lq[i].row(1) * inv_n;
    rows[static_cast<std::size_t>(Feature::kZSigma)] += Lsigma[i] * inv_n;
  }

  // Weighted centroid (eq 15-18): e = sum wt_i (c_i - c^_i), wt = w / W, w_i = 1/n - c_i cbar / Q.
  auto weighted_row = [&](int axis, const std::vector<double>& weights) {
    RowVector6d row = RowVector6d::Zero();
    if (weights.empty()) return row;
    std::vector<double> c(n);
    double cbar = 0.0;
    double Q = 0.0;
    RowVector6d cbar_dot = RowVector6d::Zero();
    RowVector6d Q_dot = RowVector6d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      c[i] = m.derotated[i](axis);
      cbar += c[i] * inv_n;
      Q += c[i] * c[i];
      cbar_dot += Lq[i].row(axis) * inv_n;
      Q_dot += 2.0 * c[i] * Lq[i].row(axis);
    }
    if (Q <= 0.0) {  // constant weights 1/n
      for (std::size_t i = 0; i < n; ++i) row += Lq[i].row(axis) * inv_n;
      return row;
    }
    std::vector<double> w(n);
    std::vector<RowVector6d> w_dot(n);
    double W = 0.0;
    RowVector6d W_dot = RowVector6d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      w[i] = inv_n - c[i] * cbar / Q;
      w_dot[i] = -(Lq[i].row(axis) * cbar + c[i] * cbar_dot) / Q + c[i] * cbar * Q_dot / (Q * Q);
      W += w[i];
      W_dot += w_dot[i];
    }
    for (std::size_t i = 0; i < n; ++i) {
      const double ref = axis == 0 ? rp[i].u : rp[i].v;
      const double wt = w[i] / W;
      const RowVector6d wt_dot = (w_dot[i] - wt * W_dot) / W;
      row += wt_dot * (c[i] - ref) + wt * Lq[i].row(axis);
    }
    return row;
  };
  rows[static_cast<std::size_t>(Feature::kXWeighted)] = weighted_row(0, m.weights_x);
  rows[static_cast<std::size_t>(Feature::kYWeighted)] = weighted_row(1, m.weights_y);

  // Pair lengths l_ij (rotation invariant, so the original points serve): f_z_d (eq 7),
  // f_alpha and f_beta (eq 10, 11) with constant reference weights c_ij. With e_ij the pair's
  // unit vector, dl_ij/dt = e_ij^T (L_j - L_i); the sums over the pairs are regrouped per point
  // (pair_sums.hpp), so that they cost O(n) once the pass over the pairs is done.
  if (n >= 2) {
    detail::PairGradients local;
    const detail::PairGradients* g = &m.current_pair_gradients;
    if (g->size() != 6 * n) {
      detail::pair_sums(cp, rp, &local);
      g = &local;
    }
    const double pairs = 0.5 * static_cast<double>(n) * static_cast<double>(n - 1);
    RowVector6d Lzd = RowVector6d::Zero();
    RowVector6d La = RowVector6d::Zero();
    RowVector6d Lb = RowVector6d::Zero();
    double su = 0.0;
    double sv = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const double* gk = g->data() + 6 * k;
      const Eigen::Vector2d E(gk[0], gk[1]);
      const Eigen::Vector2d Fu(gk[2], gk[3]);
      const Eigen::Vector2d Fv(gk[4], gk[5]);
      Lzd += E.transpose() * Lp[k];
      La -= (rp[k].v * E + Fv).transpose() * Lp[k];
      Lb -= (rp[k].u * E + Fu).transpose() * Lp[k];
      su += rp[k].u;
      sv += rp[k].v;
    }
    const double ca_sum = -static_cast<double>(n - 1) * sv;
    const double cb_sum = -static_cast<double>(n - 1) * su;
    Lzd /= pairs;
    rows[static_cast<std::size_t>(Feature::kZDistance)] = Lzd;
    if (m.valid[static_cast<std::size_t>(Feature::kAlpha)]) {
      rows[static_cast<std::size_t>(Feature::kAlpha)] = La / pairs - (ca_sum / pairs) * Lzd;
      rows[static_cast<std::size_t>(Feature::kBeta)] = Lb / pairs - (cb_sum / pairs) * Lzd;
    }
  }

  for (int f = 0; f < kFeatureCount; ++f)
    if (!m.valid[static_cast<std::size_t>(f)]) rows[static_cast<std::size_t>(f)].setZero();
  return rows;
}

std::array<RowVector6d, kFeatureCount> paper_interaction_rows(const Moments& m, double z, double lambda) {
  std::array<RowVector6d, kFeatureCount> rows;
  for (auto& r : rows) r.setZero();
  const std::size_t n = static_cast<std::size_t>(m.n);
  if (n == 0 || !(z > 0.0) || !(lambda > 0.0)) return rows;
  const double inv_n = 1.0 / static_cast<double>(n);
  // Centroid: the averaged point Jacobians over the derotated points (printed with J = -L and
  // u_i v_i / z for u_i v_i / lambda); the derotated centroid does not depend on omega_z.
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Matrix<double, 2, 6> L = point_interaction(m.derotated[i].x(), m.derotated[i].y(), z, lambda);
    L.col(5).setZero();
    rows[static_cast<std::size_t>(Feature::kX)] += L.row(0) * inv_n;
    rows[static_cast<std::size_t>(Feature::kY)] += L.row(1) * inv_n;
    const double sigma = m.current_points[i].sigma;
    RowVector6d ls;
    ls << 0.0, 0.0, sigma / z, sigma * m.current_points[i].v / lambda, -sigma * m.current_points[i].u / lambda, 0.0;
    rows[static_cast<std::size_t>(Feature::kZSigma)] += ls * inv_n;
  }
  rows[static_cast<std::size_t>(Feature::kXWeighted)] = rows[static_cast<std::size_t>(Feature::kX)];
  rows[static_cast<std::size_t>(Feature::kYWeighted)] = rows[static_cast<std::size_t>(Feature::kY)];
  rows[static_cast<std::size_t>(Feature::kGamma)](5) = -1.0;
  if (n >= 2) {
    const double pairs = 0.5 * static_cast<double>(n) * static_cast<double>(n - 1);
    RowVector6d Lzd = RowVector6d::Zero();
    RowVector6d La = RowVector6d::Zero();
    RowVector6d Lb = RowVector6d::Zero();
    double ca_sum = 0.0;
    double cb_sum = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) {
        const Eigen::Vector2d centre = 0.5 * (m.derotated[i] + m.derotated[j]);
        const double l = (m.derotated[j] - m.derotated[i]).norm();
        RowVector6d Ll;
        Ll << 0.0, 0.0, l / z, l * centre.y() / lambda, -l * centre.x() / lambda, 0.0;
        const double ca = -(m.reference_points[i].v + m.reference_points[j].v);
        const double cb = -(m.reference_points[i].u + m.reference_points[j].u);
        ca_sum += ca;
        cb_sum += cb;
        Lzd += Ll;
        La += ca * Ll;
        Lb += cb * Ll;
      }
    }
    Lzd /= pairs;
    rows[static_cast<std::size_t>(Feature::kZDistance)] = Lzd;
    rows[static_cast<std::size_t>(Feature::kAlpha)] = La / pairs - (ca_sum / pairs) * Lzd;
    rows[static_cast<std::size_t>(Feature::kBeta)] = Lb / pairs - (cb_sum / pairs) * Lzd;
  }
  for (int f = 0; f < kFeatureCount; ++f)
    if (!m.valid[static_cast<std::size_t>(f)]) rows[static_cast<std::size_t>(f)].setZero();
  return rows;
}

}  // namespace siftservo::servo
