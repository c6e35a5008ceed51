// Access to the Bullet dynamics world behind sim::World, for libraries that add their own
// bodies and constraints (the grasp library's gripper). Include only from code that links
// Bullet itself; sim's public headers stay free of Bullet.
#pragma once

#include <btBulletDynamicsCommon.h>

#include <string>

#include "siftservo/sim/world.hpp"

namespace siftservo::sim {

/// The Bullet dynamics world of `world`. Bodies added to it must be removed before the World
/// is destroyed; step through World::step / step_n so that time and occluders stay in sync.
btDiscreteDynamicsWorld& bullet_world(World& world);

/// Pose conversions between Eigen (double) and Bullet (btScalar); from_bullet re-orthonormalises.
btTransform to_bullet(const Eigen::Isometry3d& X);
Eigen::Isometry3d from_bullet(const btTransform& T);
/// Throws SimError "WHERE: ..." unless X is finite with a proper rotation (checked before Bullet).
void check_pose(const Eigen::Isometry3d& X, const std::string& where);

}  // namespace siftservo::sim
