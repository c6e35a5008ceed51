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

inline bool finite(const Vector6d& v) { return v.allFinite(); }

}  // namespace siftservo::servo::detail
