// Stand-in used when ViSP is not installed: the baseline reports itself unavailable.
#include <stdexcept>

#include "visp_baseline.hpp"

namespace siftservo::eval {

bool visp_available() { return false; }
std::string visp_version() { return "not found"; }
TwistFunction make_visp_controller(const servo::ReferenceModel&, double, const servo::Vector6d&) {
  throw std::runtime_error("the ViSP baseline was not built: ViSP (libvisp-dev) was not found at configure time");
}
TwistFunction make_visp_pbvs_controller(const servo::ReferenceModel&, double, const servo::Vector6d&) {
  throw std::runtime_error("the ViSP baseline was not built: ViSP (libvisp-dev) was not found at configure time");
}

std::string visp_step_comparison() { return "(ViSP was not found at configure time: no vpServo comparison.)\n"; }

}  // namespace siftservo::eval
