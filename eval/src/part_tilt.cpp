// Part 5: servoing from the paper's start with the object face tilted to the reference image plane.
#include <sstream>

#include "harness.hpp"
#include "paper_values.hpp"

namespace siftservo::eval {

std::string experiment_tilt(const RunContext& ctx) {
  const Params& p = ctx.params;
  std::ostringstream md;
  const std::vector<std::string> names{"jacobian", "decoupled", "weighted", "point"};
  const int nt = static_cast<int>(p.tilt_sweep_deg.size());
  const int nc = static_cast<int>(names.size());
  std::vector<EpisodeResult> results(static_cast<std::size_t>(nt * nc));
  std::vector<int> model_size(static_cast<std::size_t>(nt), 0);
  // One rig per tilt (the reference model is taught at the tilted reference).
  for (int t = 0; t < nt; ++t) {
    RigOptions ro = p.rig;
    ro.tilt = p.tilt_sweep_deg[static_cast<std::size_t>(t)] * kDeg;
    parallel_for(nc, ctx, ro, [&](int c, Rig& rig) {
      EpisodeOptions eo;
      eo.max_iterations = p.iterations;
      eo.keep_log = false;
      results[static_cast<std::size_t>(t * nc + c)] =
          rig.run(eo, make_controller(rig, p, names[static_cast<std::size_t>(c)]));
      model_size[static_cast<std::size_t>(t)] = static_cast<int>(rig.model().features.size());
    });
  }
  auto csv = open_csv(ctx.out / "tilt.csv",
                      "tilt_deg,controller,model_features,success,iterations,x_mm,y_mm,z_mm,alpha_deg,beta_deg,"
                      "gamma_deg,failure");
  md << "## 5. Tilted reference plane\n\nThe object face tilted to the reference image plane; start as in part 4. "
        "Entries: iterations to 1 mm / 0.5 deg, or 'no' (final error above it).\n\n| tilt [deg] | model features |"
     << header_cells(names) << "\n|---|---|" << separators(names.size());
  for (int t = 0; t < nt; ++t) {
    md << "\n| " << p.tilt_sweep_deg[static_cast<std::size_t>(t)] << " | " << model_size[static_cast<std::size_t>(t)]
       << " |";
    for (int c = 0; c < nc; ++c) {
      const EpisodeResult& r = results[static_cast<std::size_t>(t * nc + c)];
      const auto& e = r.final_error;
      csv << p.tilt_sweep_deg[static_cast<std::size_t>(t)] << ',' << names[static_cast<std::size_t>(c)] << ','
          << model_size[static_cast<std::size_t>(t)] << ',' << r.success << ',' << r.iterations << ',' << e.x_mm << ','
          << e.y_mm << ',' << e.z_mm << ',' << e.alpha_deg << ',' << e.beta_deg << ',' << e.gamma_deg << ",\""
          << r.failure << "\"\n";
      md << ' ' << (r.success ? std::to_string(r.iterations_to_tolerance) : std::string("no")) << " |";
    }
  }
  md << "\n\nThe paper reports the exact-Jacobian controller failing beyond " << paper::kJacobianMaxTiltDeg
     << " deg and the decoupled one converging for tilted planes.\n\n";
  return md.str();
}

}  // namespace siftservo::eval
