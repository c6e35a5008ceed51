// What the control laws of controller.cpp and staged_law.cpp share. Private to servo_core.
#pragma once

#include <array>

#include "siftservo/servo/controller.hpp"

namespace siftservo::servo::detail {

// The feature that drives each axis (x, y, z, alpha, beta, gamma) for a controller.
inline std::array<Feature, 6> axis_features(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::kJacobian:
      return {Feature::kX, Feature::kY, Feature::kZDistance, Feature::kAlpha, Feature::kBeta, Feature::kGamma};
    case ControllerKind::kWeighted:
      return {Feature::kXWeighted, Feature::kYWeighted, Feature::kZSigma,
              Feature::kAlpha,     Feature::kBeta,      Feature::kGamma};
    case ControllerKind::kDecoupled:
    case ControllerKind::kPoint:
    case ControllerKind::kStaged:
      break;
  }
  return {Feature::kX, Feature::kY, Feature::kZSigma, Feature::kAlpha, Feature::kBeta, Feature::kGamma};
}

/// The checks every law makes of its options, the reference depth and the focal length; throws
/// std::invalid_argument naming the value.
void validate_common(const ControllerOptions& options, double z_ref, double lambda);

/// The moments a law of `options.kind` reads: point IBVS none of the pair features, the
/// decoupled laws the reference side's interaction rows, the exact-Jacobian law the current
/// side's, the staged law (diagnostics only) the pair features.
[[nodiscard]] MomentOptions moment_options_for(const ControllerOptions& options);

/// A 5-DOF arm's aggregated alpha/beta axis into `options`, unless it is not finite or zero.
inline void set_aggregate_axis(ControllerOptions& options, const Eigen::Vector2d& axis) {
  if (axis.allFinite() && axis.norm() > 1e-9) options.aggregate_axis = axis.normalized();
}

/// The end of every law's step: a non-finite twist held, the 5-DOF aggregation, the per-axis
/// saturation and the mask.
void finish_twist(const ControllerOptions& options, ControlOutput& out);

}  // namespace siftservo::servo::detail
