// The eye-in-hand camera as the servo library sees it. grasp is the one library below the
// composition root that knows both sim and servo, so the conversion between their camera types
// lives here, for the episode loop and the evaluation rig alike.
#pragma once

#include "siftservo/servo/types.hpp"
#include "siftservo/sim/types.hpp"

namespace siftservo::grasp {

/// Intrinsics of a simulated pinhole camera for the servo library (same focal lengths, principal
/// point and size).
[[nodiscard]] servo::Intrinsics servo_intrinsics(const sim::PinholeCamera& camera);

}  // namespace siftservo::grasp
