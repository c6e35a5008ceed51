#include "visp_law.hpp"

#include <visp3/visual_features/vpFeaturePoint.h>
#include <visp3/vs/vpServo.h>

namespace siftservo::eval {

void visp_control_law(const std::vector<VispPoint>& points, double gain, double twist[6]) {
  // The features own their storage; the task (declared after them, destroyed first) points at them.
  std::vector<vpFeaturePoint> s(points.size());
  std::vector<vpFeaturePoint> s_star(points.size());
  vpServo task;
  task.setServo(vpServo::EYEINHAND_CAMERA);
  task.setInteractionMatrixType(vpServo::MEAN, vpServo::PSEUDO_INVERSE);
  task.setLambda(gain);
  for (std::size_t i = 0; i < points.size(); ++i) {
    s[i].buildFrom(points[i].x, points[i].y, points[i].z);
    s_star[i].buildFrom(points[i].xd, points[i].yd, points[i].zd);
    task.addFeature(s[i], s_star[i]);
  }
  const vpColVector v = task.computeControlLaw();
  for (unsigned int k = 0; k < 6; ++k) twist[k] = v[k];
}

}  // namespace siftservo::eval
