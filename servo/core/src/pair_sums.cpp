#include "pair_sums.hpp"

#include <algorithm>
#include <cmath>

namespace siftservo::servo::detail {

namespace {
constexpr int kLanes = 8;
}  // namespace

__attribute__((target_clones("avx512f", "avx2", "default"))) PairSums pair_sums(const double* x, const double* y,
                                                                                const double* ru, const double* rv,
                                                                                std::size_t n,
                                                                                PairGradients* gradients) {
  PairSums s;
  if (n < 2) {
    if (gradients != nullptr) gradients->assign(6 * n, 0.0);
    return s;
  }
  s.pairs = 0.5 * static_cast<double>(n) * static_cast<double>(n - 1);
  // sum_{i<j} (rv_i + rv_j) = (n - 1) sum_i rv_i.
  double su = 0.0;
  double sv = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    su += ru[i];
    sv += rv[i];
  }
  s.ca = -static_cast<double>(n - 1) * sv;
  s.cb = -static_cast<double>(n - 1) * su;

  if (gradients == nullptr) {
    // Eight lanes per sum (kLanes), j assigned to lane (j - i - 1) mod 8 and the lanes added in
    // order: the result does not depend on the vector width the compiler picks.
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const double xi = x[i];
      const double yi = y[i];
      double length[kLanes] = {};  // sum_j l_ij
      double tu[kLanes] = {};      // sum_j ru_j l_ij
      double tv[kLanes] = {};      // sum_j rv_j l_ij
      const auto add = [&](std::size_t j, int lane) {
        const double dx = x[j] - xi;
        const double dy = y[j] - yi;
        const double l = std::sqrt(dx * dx + dy * dy);
        length[lane] += l;
        tu[lane] += ru[j] * l;
        tv[lane] += rv[j] * l;
      };
      std::size_t j = i + 1;
      for (; j + kLanes <= n; j += kLanes) {
#pragma omp simd
        for (int lane = 0; lane < kLanes; ++lane) add(j + static_cast<std::size_t>(lane), lane);
      }
      for (int lane = 0; j < n; ++j, ++lane) add(j, lane);
      double sl = 0.0;
      double su_l = 0.0;
      double sv_l = 0.0;
      for (int lane = 0; lane < kLanes; ++lane) {
        sl += length[lane];
        su_l += tu[lane];
        sv_l += tv[lane];
      }
      s.length += sl;
      s.ca_length -= rv[i] * sl + sv_l;
      s.cb_length -= ru[i] * sl + su_l;
    }
    return s;
  }

  // Structure of arrays for the per-point sums (vectorisable over j), interleaved at the end.
  // The same eight lanes as above, so that the sums the features use are the same bit for bit
  // with and without the per-point sums.
  std::vector<double> acc(6 * n, 0.0);
  double* ex = acc.data();
  double* ey = ex + n;
  double* fux = ey + n;
  double* fuy = fux + n;
  double* fvx = fuy + n;
  double* fvy = fvx + n;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double xi = x[i];
    const double yi = y[i];
    const double rui = ru[i];
    const double rvi = rv[i];
    double length[kLanes] = {};
    double tu[kLanes] = {};
    double tv[kLanes] = {};
    double sex[kLanes] = {};  // sum_j e_ij
    double sey[kLanes] = {};
    double sux[kLanes] = {};  // sum_j ru_j e_ij
    double suy[kLanes] = {};
    double svx[kLanes] = {};  // sum_j rv_j e_ij
    double svy[kLanes] = {};
    // The pointers by value: stores through them cannot change them (the loop vectorises).
    const auto add = [&, x, y, ru, rv, ex, ey, fux, fuy, fvx, fvy](std::size_t j, int lane) {
      const double dx = x[j] - xi;
      const double dy = y[j] - yi;
      const double l = std::sqrt(dx * dx + dy * dy);
      // Branch-free (vectorisable): 1 / l, 0 for coincident points.
      const double q = 1.0 / (l > 0.0 ? l : 1.0);
      const double inv = l > 0.0 ? q : 0.0;
      const double cx = dx * inv;
      const double cy = dy * inv;
      length[lane] += l;
      tu[lane] += ru[j] * l;
      tv[lane] += rv[j] * l;
      sex[lane] += cx;
      sey[lane] += cy;
      sux[lane] += ru[j] * cx;
      suy[lane] += ru[j] * cy;
      svx[lane] += rv[j] * cx;
      svy[lane] += rv[j] * cy;
      // Point j is the second of the pair: + e_ij, + ru_i e_ij, + rv_i e_ij.
      ex[j] += cx;
      ey[j] += cy;
      fux[j] += rui * cx;
      fuy[j] += rui * cy;
      fvx[j] += rvi * cx;
      fvy[j] += rvi * cy;
    };
    std::size_t j = i + 1;
    for (; j + kLanes <= n; j += kLanes) {
#pragma omp simd
      for (int lane = 0; lane < kLanes; ++lane) add(j + static_cast<std::size_t>(lane), lane);
    }
    for (int lane = 0; j < n; ++j, ++lane) add(j, lane);
    double r[9] = {};
    for (int lane = 0; lane < kLanes; ++lane) {
      r[0] += length[lane];
      r[1] += tu[lane];
      r[2] += tv[lane];
      r[3] += sex[lane];
      r[4] += sey[lane];
      r[5] += sux[lane];
      r[6] += suy[lane];
      r[7] += svx[lane];
      r[8] += svy[lane];
    }
    s.length += r[0];
    s.ca_length -= rvi * r[0] + r[2];
    s.cb_length -= rui * r[0] + r[1];
    // Point i is the first: - e_ij, - ru_j e_ij, - rv_j e_ij.
    ex[i] -= r[3];
    ey[i] -= r[4];
    fux[i] -= r[5];
    fuy[i] -= r[6];
    fvx[i] -= r[7];
    fvy[i] -= r[8];
  }
  gradients->resize(6 * n);
  for (std::size_t k = 0; k < n; ++k) {
    double* g = gradients->data() + 6 * k;
    g[0] = ex[k];
    g[1] = ey[k];
    g[2] = fux[k];
    g[3] = fuy[k];
    g[4] = fvx[k];
    g[5] = fvy[k];
  }
  return s;
}

PairSums pair_sums(std::span<const Keypoint> points, std::span<const Keypoint> weights, PairGradients* gradients) {
  const std::size_t n = std::min(points.size(), weights.size());
  std::vector<double> soa(4 * n);
  for (std::size_t i = 0; i < n; ++i) {
    soa[i] = points[i].u;
    soa[n + i] = points[i].v;
    soa[2 * n + i] = weights[i].u;
    soa[3 * n + i] = weights[i].v;
  }
  return pair_sums(soa.data(), soa.data() + n, soa.data() + 2 * n, soa.data() + 3 * n, n, gradients);
}

}  // namespace siftservo::servo::detail
