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

#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/vision/vpHomography.h>
#include <visp3/visual_features/vpFeatureThetaU.h>
#include <visp3/visual_features/vpFeatureTranslation.h>

namespace siftservo::eval {

bool visp_pbvs_control_law(const std::vector<VispPoint>& points, const double normal_d[3], double z_ref, double gain,
                           double twist[6]) {
  // The homography from the desired to the current image: x_c ~ cHcd x_cd, then its
  // decomposition with the taught plane (normal nd at distance z_ref in the desired frame).
  std::vector<double> xd, yd, xc, yc;
  for (const VispPoint& p : points) {
    xd.push_back(p.xd);
    yd.push_back(p.yd);
    xc.push_back(p.x);
    yc.push_back(p.y);
  }
  vpHomography cHcd;
  vpHomography::DLT(xd, yd, xc, yc, cHcd, true);
  vpColVector nd(3);
  for (unsigned int k = 0; k < 3; ++k) nd[k] = normal_d[k];
  vpRotationMatrix cRcd;
  vpTranslationVector ctcd;
  vpColVector n;
  vpHomography::computeDisplacement(cHcd, nd, cRcd, ctcd, n);
  for (unsigned int k = 0; k < 3; ++k) ctcd[k] *= z_ref;  // the decomposition gives t / d
  const vpHomogeneousMatrix cdMc = vpHomogeneousMatrix(ctcd, cRcd).inverse();
  for (unsigned int r = 0; r < 4; ++r)
    for (unsigned int c = 0; c < 4; ++c)
      if (!(cdMc[r][c] == cdMc[r][c])) return false;
  // Position-based servoing: s = (cd_t_c, theta u of cdRc), s* = 0.
  vpFeatureTranslation t(vpFeatureTranslation::cdMc);
  vpFeatureThetaU tu(vpFeatureThetaU::cdRc);
  t.buildFrom(cdMc);
  tu.buildFrom(cdMc);
  vpServo task;
  task.setServo(vpServo::EYEINHAND_CAMERA);
  task.setInteractionMatrixType(vpServo::CURRENT, vpServo::PSEUDO_INVERSE);
  task.setLambda(gain);
  task.addFeature(t);
  task.addFeature(tu);
  const vpColVector v = task.computeControlLaw();
  for (unsigned int k = 0; k < 6; ++k) twist[k] = v[k];
  return true;
}

}  // namespace siftservo::eval
