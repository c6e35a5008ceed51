// The peer baseline: ViSP's vpServo with vpFeaturePoint on the same matched points of the same
// frames (eye-in-hand, interaction matrix at the mean of current and desired, pseudo-inverse).
// Built only when ViSP is found; otherwise visp_available() is false.
#pragma once

#include <string>

#include "rig.hpp"

namespace siftservo::eval {

bool visp_available();
std::string visp_version();
/// Twist source over the matched points: s = (x, y) normalised with Z from the scale (eq 9 per
/// point), s* at the reference with Z = z_ref. Saturated like the library's controllers.
TwistFunction make_visp_controller(const servo::ReferenceModel& model, double gain, const servo::Vector6d& saturation);
/// ViSP's position-based law (vpFeatureTranslation + vpFeatureThetaU from the homography of the
/// matched points, decomposed with the taught plane), the second peer baseline. It holds unless
/// the matcher's geometric check verified at least 8 matches. Saturated like the above.
TwistFunction make_visp_pbvs_controller(const servo::ReferenceModel& model, double gain,
                                        const servo::Vector6d& saturation);

}  // namespace siftservo::eval
