#include "siftservo/grasp/camera.hpp"

namespace siftservo::grasp {

servo::Intrinsics servo_intrinsics(const sim::PinholeCamera& camera) {
  servo::Intrinsics k;
  k.fx = camera.fx;
  k.fy = camera.fy;
  k.cx = camera.cx;
  k.cy = camera.cy;
  k.width = camera.width;
  k.height = camera.height;
  return k;
}

}  // namespace siftservo::grasp
