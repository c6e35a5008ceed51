#include "pair_sums.hpp"

#include <cmath>

namespace siftservo::servo::detail {

PairSums pair_sums(const double* x, const double* y, const double* ru, const double* rv, std::size_t n,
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
    for (std::size_t i = 0; i + 1 < n; ++i) {
      const double xi = x[i];
      const double yi = y[i];
      double length = 0.0;  // sum_j l_ij
      double tu = 0.0;      // sum_j ru_j l_ij
      double tv = 0.0;      // sum_j rv_j l_ij
#pragma omp simd reduction(+ : length, tu, tv)
      for (std::size_t j = i + 1; j < n; ++j) {
        const double dx = x[j] - xi;
        const double dy = y[j] - yi;
        const double l = std::sqrt(dx * dx + dy * dy);
        length += l;
        tu += ru[j] * l;
        tv += rv[j] * l;
      }
      s.length += length;
      s.ca_length -= rv[i] * length + tv;
      s.cb_length -= ru[i] * length + tu;
    }
    return s;
  }

  // Structure of arrays for the per-point sums (vectorisable over j), interleaved at the end.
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
    double length = 0.0;
    double tu = 0.0;
    double tv = 0.0;
    double sex = 0.0;  // sum_j e_ij
    double sey = 0.0;
    double sux = 0.0;  // sum_j ru_j e_ij
    double suy = 0.0;
    double svx = 0.0;  // sum_j rv_j e_ij
    double svy = 0.0;
#pragma omp simd reduction(+ : length, tu, tv, sex, sey, sux, suy, svx, svy)
    for (std::size_t j = i + 1; j < n; ++j) {
      const double dx = x[j] - xi;
      const double dy = y[j] - yi;
      const double l = std::sqrt(dx * dx + dy * dy);
      const double inv = l > 0.0 ? 1.0 / l : 0.0;
      const double cx = dx * inv;
      const double cy = dy * inv;
      length += l;
      tu += ru[j] * l;
      tv += rv[j] * l;
      sex += cx;
      sey += cy;
      sux += ru[j] * cx;
      suy += ru[j] * cy;
      svx += rv[j] * cx;
      svy += rv[j] * cy;
      // Point j is the second of the pair: + e_ij, + ru_i e_ij, + rv_i e_ij.
      ex[j] += cx;
      ey[j] += cy;
      fux[j] += rui * cx;
      fuy[j] += rui * cy;
      fvx[j] += rvi * cx;
      fvy[j] += rvi * cy;
    }
    s.length += length;
    s.ca_length -= rvi * length + tv;
    s.cb_length -= rui * length + tu;
    // Point i is the first: - e_ij, - ru_j e_ij, - rv_j e_ij.
    ex[i] -= sex;
    ey[i] -= sey;
    fux[i] -= sux;
    fuy[i] -= suy;
    fvx[i] -= svx;
    fvy[i] -= svy;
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

}  // namespace siftservo::servo::detail
