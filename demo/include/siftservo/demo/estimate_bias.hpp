// How well the servo's estimates of the remaining displacement hold near the reference pose,
// where the fine phase ends: frames rendered at random poses around a target's reference, each
// estimated from its own matches (one step of a fresh pipeline) and compared with the truth.
//
// A systematic error here is where the servo settles beside the truth: the moment law converges
// to where the moments match, the stop trusts the estimate. It measured the aliasing of
// centre-sampled rendering (docs/design.md, "The fine phase's bias").
#pragma once
#include <Eigen/Core>
#include <cstdint>

#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"
#include "siftservo/sim/renderer.hpp"

namespace siftservo::demo {

struct EstimateErrors {
  int poses = 0;  ///< frames that gave an estimate
  /// Estimate minus truth per axis (camera frame: x, y, z in m, then the rotation vector in rad):
  /// the mean over the poses (the bias) and the root mean square.
  Eigen::Matrix<double, 6, 1> mean = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> rms = Eigen::Matrix<double, 6, 1>::Zero();
};

struct EstimateBias {
  EstimateErrors pose;     ///< the staged law's planar pose of the verified matches
  EstimateErrors moments;  ///< the exact-Jacobian moment law's linearised estimate L^+ e
};

/// `poses` frames of the target's scene (the world it was taught in) from reference poses
/// displaced by up to `shift` [m] along and `angle` [rad] about each task axis, uniformly at
/// random from `seed`. Deterministic.
[[nodiscard]] EstimateBias measure_estimate_bias(const Scenario& scenario, sim::Renderer& renderer,
                                                 const TaughtTarget& target, int poses, std::uint64_t seed,
                                                 double shift = 0.5e-3, double angle = 0.3 * 3.14159265358979 / 180.0);

}  // namespace siftservo::demo
