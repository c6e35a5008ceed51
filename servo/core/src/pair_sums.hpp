// One pass over the point pairs of a matched subset: the sums the pair features need (eq 7, 10,
// 11) and, optionally, per-point sums of the pairs' unit vectors from which every pair feature's
// interaction row follows in O(n) for any depth model. Private to servo_core.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include "siftservo/servo/basic_types.hpp"

namespace siftservo::servo::detail {

/// Sums over the pairs i < j of the points (x_i, y_i), with l_ij = |p_j - p_i| and the reference
/// weights of eq 10, 11: ca_ij = -(rv_i + rv_j), cb_ij = -(ru_i + ru_j).
struct PairSums {
  double length = 0.0;     ///< sum l_ij
  double ca_length = 0.0;  ///< sum ca_ij l_ij
  double cb_length = 0.0;  ///< sum cb_ij l_ij
  double ca = 0.0;         ///< sum ca_ij (closed form)
  double cb = 0.0;         ///< sum cb_ij
  double pairs = 0.0;      ///< n (n - 1) / 2
};

/// Per-point sums of the pairs' unit vectors e_ij = (p_j - p_i) / l_ij (pairs with l_ij = 0 left
/// out), six numbers per point k, stored as [k * 6 + c]:
///   E_k  (c = 0, 1) = sum_{i<k} e_ik - sum_{j>k} e_kj
///   Fu_k (c = 2, 3) = sum_{i<k} ru_i e_ik - sum_{j>k} ru_j e_kj
///   Fv_k (c = 4, 5) = sum_{i<k} rv_i e_ik - sum_{j>k} rv_j e_kj
/// With the point Jacobians L_k (2 x 6):
///   sum_{i<j} dl_ij/dt            = sum_k E_k^T L_k
///   sum_{i<j} ca_ij dl_ij/dt      = -sum_k (rv_k E_k + Fv_k)^T L_k   (cb: ru, Fu)
using PairGradients = std::vector<double>;

/// The sums above over n points (x, y) with reference weights (ru, rv); fills `gradients` (6 n
/// numbers) when it is not null. Deterministic: one fixed order of summation for a build.
PairSums pair_sums(const double* x, const double* y, const double* ru, const double* rv, std::size_t n,
                   PairGradients* gradients);

/// The same over keypoints: the points' (u, v), the weights' (u, v) (the reference side of the
/// same subset), aligned by index.
PairSums pair_sums(std::span<const Keypoint> points, std::span<const Keypoint> weights, PairGradients* gradients);

}  // namespace siftservo::servo::detail
