// Part 10: the matcher's geometric check (one homography, RANSAC) on and off: the matches it
// removes and the spread of the moment estimates over noisy frames of a still camera, and servoing
// with a plate hiding part of the face.
#include <cmath>
#include <sstream>

#include "harness.hpp"
#include "siftservo/synth/synthetic_servo.hpp"

namespace siftservo::eval {

std::string experiment_matching(const RunContext& ctx) {
  const Params& p = ctx.params;
  servo::MatcherOptions with;
  servo::MatcherOptions without;
  without.geometric_model = servo::GeometricModel::kNone;
  const std::vector<std::string> names{"jacobian", "decoupled"};
  const int nh = static_cast<int>(p.matching_hidden_shares.size());
  const int nc = static_cast<int>(names.size());
  const int nf = std::max(p.matching_frames, 2);

  // (a) Per pose (the reference, halfway, the paper's start) and matcher: matches, how many the
  // geometric check removes, and the frame-to-frame spread of the decoupled controller's residual
  // estimate of alpha and beta (e_alpha / K_alpha, e_beta / K_beta) over noisy frames of a still
  // camera: what the outliers do to the pair-dilation moments.
  struct Spread {
    double matches = 0.0, removed = 0.0, alpha_std = 0.0, beta_std = 0.0;
  };
  const double shares[] = {0.0, 0.5, 1.0};
  std::vector<Spread> spread(6);
  // (b) Episodes from the paper's start with a plate hiding part of the face.
  std::vector<EpisodeResult> runs(static_cast<std::size_t>(nh * nc * 2));
  parallel_for(6 + nh * nc * 2, ctx, p.rig, [&](int k, Rig& rig) {
    if (k < 6) {
      const double s = shares[k / 2];
      const servo::MatcherOptions& mo = k % 2 == 0 ? with : without;
      const EpisodeOptions eo;
      const Eigen::Isometry3d X = synth::pose_from_task(s * eo.start[0], s * eo.start[1], s * eo.start[2],
                                                        s * eo.start[3], s * eo.start[4], s * eo.start[5]);
      // The rig's pipeline with this matching and the decoupled law, frame after frame.
      servo::VisualServo pipeline = rig.pipeline(make_controller(rig, p, "decoupled"), mo);
      std::vector<double> alpha, beta;
      Spread& out = spread[static_cast<std::size_t>(k)];
      for (int f = 0; f < nf; ++f) {
        const servo::ServoOutput step = pipeline.step(rig.render(X, {}, static_cast<std::uint64_t>(500 + f)));
        const servo::MatchResult& m = step.matched;
        out.matches += static_cast<double>(m.matches.size()) / nf;
        out.removed += static_cast<double>(m.report.after_orientation - m.report.after_geometry) / nf;
        const servo::ControlOutput& c = step.control;
        alpha.push_back(c.diagnostics.axis_error(3) / kDeg);
        beta.push_back(c.diagnostics.axis_error(4) / kDeg);
      }
      auto stdev = [](const std::vector<double>& v) {
        double mean = 0.0;
        for (double x : v) mean += x / static_cast<double>(v.size());
        double sq = 0.0;
        for (double x : v) sq += (x - mean) * (x - mean);
        return std::sqrt(sq / static_cast<double>(v.size() - 1));
      };
      out.alpha_std = stdev(alpha);
      out.beta_std = stdev(beta);
    } else {
      const int j = k - 6;
      const int h = j / (nc * 2);
      const int c = (j / 2) % nc;
      EpisodeOptions eo;
      eo.max_iterations = p.iterations;
      eo.keep_log = false;
      eo.hidden = p.matching_hidden_shares[static_cast<std::size_t>(h)];
      eo.matcher = j % 2 == 0 ? with : without;
      runs[static_cast<std::size_t>(j)] = rig.run(eo, make_controller(rig, p, names[static_cast<std::size_t>(c)]));
    }
  });

  std::ostringstream md;
  auto csv = open_csv(ctx.out / "matching.csv",
                      "kind,value,geometric_check,controller,matches,removed,alpha_std_deg,"
                      "beta_std_deg,success,iterations,max_mm,max_deg,failure");
  md << "## 10. The geometric check of the matches (ablation)\n\n"
     << "The matcher's last stage keeps only matches whose positions agree with one homography (RANSAC, 2 px). "
     << "(a) A still camera at three poses on the paper's start-to-reference path, " << nf
     << " frames each (only the pixel noise changes): matches per frame, matches the check removes, and the "
        "frame-to-frame standard deviation of the decoupled controller's estimate of alpha and beta "
        "(e_alpha / K_alpha, e_beta / K_beta).\n\n"
     << "| pose | check | matches | removed by the check | std alpha estimate [deg] | std beta estimate [deg] |\n"
     << "|---|---|---|---|---|---|\n";
  const char* pose_names[] = {"reference", "halfway", "paper's start"};
  for (int k = 0; k < 6; ++k) {
    const Spread& s = spread[static_cast<std::size_t>(k)];
    const bool on = k % 2 == 0;
    md << "| " << pose_names[k / 2] << " | " << (on ? "on" : "off") << " | " << fmt("%.1f", s.matches) << " | "
       << (on ? fmt("%.2f", s.removed) : std::string("-")) << " | " << fmt("%.3f", s.alpha_std) << " | "
       << fmt("%.3f", s.beta_std) << " |\n";
    csv << "pose," << shares[k / 2] << ',' << (on ? 1 : 0) << ",decoupled," << s.matches << ',' << s.removed << ','
        << s.alpha_std << ',' << s.beta_std << ",,,,,\n";
  }
  md << "\n(b) From the paper's start with a plate hiding a share of the face (as in part 7). Entries: final max "
        "error mm / deg, or 'fail'.\n\n| hidden |";
  std::vector<std::string> columns;
  for (const auto& n : names) {
    columns.push_back(n + ", check on");
    columns.push_back(n + ", check off");
  }
  md << header_cells(columns) << "\n|---|" << separators(columns.size());
  for (int h = 0; h < nh; ++h) {
    md << "\n| " << fmt("%.0f", 100 * p.matching_hidden_shares[static_cast<std::size_t>(h)]) << " % |";
    for (int c = 0; c < nc; ++c) {
      for (int on = 0; on < 2; ++on) {
        const EpisodeResult& r = runs[static_cast<std::size_t>((h * nc + c) * 2 + on)];
        md << ' ' << error_cell(r) << " |";
        csv << "hidden," << p.matching_hidden_shares[static_cast<std::size_t>(h)] << ',' << (on == 0 ? 1 : 0) << ','
            << names[static_cast<std::size_t>(c)] << ",,,,," << r.success << ',' << r.iterations << ','
            << r.final_error.max_translation_mm() << ',' << r.final_error.max_rotation_deg() << ",\"" << r.failure
            << "\"\n";
      }
    }
  }
  md << "\n\n";
  return md.str();
}

}  // namespace siftservo::eval
