// How the parts build their controllers: the library's controllers at the parameters' gain, and
// the ViSP baselines.
#include <algorithm>

#include "harness.hpp"
#include "visp_baseline.hpp"

namespace siftservo::eval {

servo::ControllerOptions controller_options(const Params& p, const std::string& name) {
  servo::ControllerOptions o;
  o.kind = servo::parse_controller(name).value_or(servo::ControllerKind::kPoint);
  o.gains.setConstant(p.gain);
  return o;
}

TwistFunction make_controller(const Rig& rig, const Params& p, const std::string& name) {
  if (name == "visp") return make_visp_controller(rig.model(), p.gain, servo::ControllerOptions{}.saturation);
  if (name == "visp_pbvs") return make_visp_pbvs_controller(rig.model(), p.gain, servo::ControllerOptions{}.saturation);
  return rig.controller(controller_options(p, name));
}

std::vector<std::string> sweep_controllers(const RunContext& ctx) {
  std::vector<std::string> all{"staged", "jacobian", "decoupled", "weighted", "point"};
  if (visp_available()) {
    all.push_back("visp");
    all.push_back("visp_pbvs");
  }
  if (ctx.controllers.empty()) return all;
  std::vector<std::string> chosen;
  for (const auto& n : all)
    if (std::find(ctx.controllers.begin(), ctx.controllers.end(), n) != ctx.controllers.end()) chosen.push_back(n);
  return chosen;
}

}  // namespace siftservo::eval
