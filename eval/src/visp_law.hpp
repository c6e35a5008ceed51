// A narrow, C++17-clean entry to ViSP's vpServo (ViSP 3.5's headers do not compile as C++20, so
// only visp_law.cpp includes them, compiled as C++17).
#pragma once

#include <vector>

namespace siftservo::eval {

/// One point feature: current (x, y, Z) and desired (xd, yd, Zd), normalised coordinates, Z in m.
struct VispPoint {
  double x, y, z, xd, yd, zd;
};

/// vpServo EYEINHAND_CAMERA with vpFeaturePoint for each point, interaction matrix at the mean
/// of current and desired, pseudo-inverse, gain lambda. Writes the camera twist (v, omega).
void visp_control_law(const std::vector<VispPoint>& points, double gain, double twist[6]);

/// ViSP's position-based law from the homography of the matched points: vpHomography::DLT from
/// the desired to the current normalised points, computeDisplacement with the taught plane
/// (normal_d at z_ref in the desired camera frame), then vpServo EYEINHAND_CAMERA with
/// vpFeatureTranslation(cdMc) and vpFeatureThetaU(cdRc) towards zero, current interaction
/// matrix, gain lambda. Returns false (twist untouched) when the decomposition is not finite.
bool visp_pbvs_control_law(const std::vector<VispPoint>& points, const double normal_d[3], double z_ref, double gain,
                           double twist[6]);

}  // namespace siftservo::eval
