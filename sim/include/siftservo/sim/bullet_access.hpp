// Access to the Bullet dynamics world behind sim::World, for libraries that add their own
// bodies and constraints (the grasp library's gripper). Include only from code that links
// Bullet itself; sim's public headers stay free of Bullet.
#pragma once

#include "siftservo/sim/world.hpp"

#include <btBulletDynamicsCommon.h>

namespace siftservo::sim {

/// The Bullet dynamics world of `world`. Bodies added to it must be removed before the World
/// is destroyed; step through World::step / step_n so that time and occluders stay in sync.
btDiscreteDynamicsWorld& bullet_world(World& world);

}  // namespace siftservo::sim
