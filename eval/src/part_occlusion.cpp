// Part 7: servoing from the paper's start with a static plate hiding a share of the face, and with
// a total occlusion of the camera for some iterations.
#include <sstream>

#include "harness.hpp"

namespace siftservo::eval {

std::string experiment_occlusion(const RunContext& ctx) {
  const Params& p = ctx.params;
  std::ostringstream md;
  const std::vector<std::string> names{"jacobian", "decoupled", "weighted", "point"};
  const int nh = static_cast<int>(p.hidden_shares.size());
  const int nl = static_cast<int>(p.total_occlusion_lengths.size());
  const int nc = static_cast<int>(names.size());
  std::vector<EpisodeResult> partial(static_cast<std::size_t>(nh * nc)), total(static_cast<std::size_t>(nl * nc));
  std::vector<double> measured(static_cast<std::size_t>(nh), 0.0);
  parallel_for(nh * nc + nl * nc, ctx, p.rig, [&](int k, Rig& rig) {
    EpisodeOptions eo;
    eo.max_iterations = p.iterations;
    eo.keep_log = false;
    if (k < nh * nc) {
      const int h = k / nc;
      eo.hidden = p.hidden_shares[static_cast<std::size_t>(h)];
      partial[static_cast<std::size_t>(k)] =
          rig.run(eo, make_controller(rig, p, names[static_cast<std::size_t>(k % nc)]));
      if (k % nc == 0) {
        // Measured share of the reference model hidden at the reference pose.
        Occlusion occ;
        occ.hidden = eo.hidden;
        const auto seen = rig.match(rig.extract(rig.render(Eigen::Isometry3d::Identity(), occ, 99))).matches.size();
        const auto all = rig.match(rig.extract(rig.render(Eigen::Isometry3d::Identity(), {}, 99))).matches.size();
        measured[static_cast<std::size_t>(h)] =
            all > 0 ? 1.0 - static_cast<double>(seen) / static_cast<double>(all) : 0.0;
      }
    } else {
      const int j = k - nh * nc;
      eo.total_occlusion_from = 10;
      eo.total_occlusion_length = p.total_occlusion_lengths[static_cast<std::size_t>(j / nc)];
      total[static_cast<std::size_t>(j)] =
          rig.run(eo, make_controller(rig, p, names[static_cast<std::size_t>(j % nc)]));
    }
  });
  auto csv = open_csv(ctx.out / "occlusion.csv",
                      "kind,value,measured_hidden,controller,success,iterations,max_mm,max_deg,failure");
  md << "## 7. Occlusion\n\nFrom the paper's start. (a) A static plate hides a share of the object's face "
        "(measured: the share of the reference model's matches lost at the reference pose). Entries: final "
        "max error mm / deg, or 'fail'.\n\n| hidden (measured) |"
     << header_cells(names) << "\n|---|" << separators(names.size());
  for (int h = 0; h < nh; ++h) {
    md << "\n| " << fmt("%.0f", 100 * p.hidden_shares[static_cast<std::size_t>(h)]) << " % ("
       << fmt("%.0f", 100 * measured[static_cast<std::size_t>(h)]) << " %) |";
    for (int c = 0; c < nc; ++c) {
      const EpisodeResult& r = partial[static_cast<std::size_t>(h * nc + c)];
      md << ' ' << error_cell(r) << " |";
      csv << "hidden," << p.hidden_shares[static_cast<std::size_t>(h)] << ',' << measured[static_cast<std::size_t>(h)]
          << ',' << names[static_cast<std::size_t>(c)] << ',' << r.success << ',' << r.iterations << ','
          << r.final_error.max_translation_mm() << ',' << r.final_error.max_rotation_deg() << ",\"" << r.failure
          << "\"\n";
    }
  }
  md << "\n\n(b) A total occlusion (a plate in front of the camera) from iteration 10 for the given number of "
        "iterations; the loop holds still while no feature matches and fails after 30 iterations without any.\n\n| "
        "occluded iterations |"
     << header_cells(names) << "\n|---|" << separators(names.size());
  for (int l = 0; l < nl; ++l) {
    md << "\n| " << p.total_occlusion_lengths[static_cast<std::size_t>(l)] << " |";
    for (int c = 0; c < nc; ++c) {
      const EpisodeResult& r = total[static_cast<std::size_t>(l * nc + c)];
      md << ' ' << error_cell(r) << " |";
      csv << "total," << p.total_occlusion_lengths[static_cast<std::size_t>(l)] << ",1,"
          << names[static_cast<std::size_t>(c)] << ',' << r.success << ',' << r.iterations << ','
          << r.final_error.max_translation_mm() << ',' << r.final_error.max_rotation_deg() << ",\"" << r.failure
          << "\"\n";
    }
  }
  md << "\n\n";
  return md.str();
}

}  // namespace siftservo::eval
