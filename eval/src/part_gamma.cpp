// Parts 1 and 2: the rotation estimate Delta f_gamma (eq 4) over a full turn (Fig. 3) and against a
// tilt of the view (Table I).
#include <cmath>
#include <sstream>

#include "harness.hpp"
#include "paper_values.hpp"
#include "siftservo/plot/plot.hpp"
#include "siftservo/servo/geometry.hpp"
#include "siftservo/servo/moments.hpp"
#include "stats.hpp"

namespace siftservo::eval {

using plot::plot;

namespace {

// The rotation estimate Delta f_gamma (eq 4) of a rendered view against the reference model.
struct GammaEstimate {
  bool ok = false;
  double delta = 0.0;
  int matched = 0;
};
GammaEstimate estimate_gamma(Rig& rig, const Eigen::Isometry3d& X_RC, std::uint64_t frame) {
  const servo::KeypointSet cur = rig.extract(rig.render(X_RC, {}, frame));
  const servo::MatchResult m = rig.match(cur);
  GammaEstimate g;
  g.matched = static_cast<int>(m.matches.size());
  if (m.matches.empty()) return g;
  const servo::Moments mo =
      servo::compute_moments(rig.model().features.keypoints, cur.keypoints, m.matches, rig.model().z_ref);
  g.ok = mo.valid[static_cast<int>(servo::Feature::kGamma)];
  g.delta = mo.delta_gamma;
  return g;
}

}  // namespace

std::string experiment_gamma(const RunContext& ctx) {
  const Params& p = ctx.params;
  std::ostringstream md;
  // Fig. 3: rotation about the optical axis over -pi..pi.
  const int n = p.gamma_steps;
  std::vector<double> gamma(static_cast<std::size_t>(n)), error(static_cast<std::size_t>(n), NAN);
  std::vector<int> matched(static_cast<std::size_t>(n), 0);
  parallel_for(n, ctx, p.rig, [&](int i, Rig& rig) {
    const double g = -kPi + 2.0 * kPi * i / n;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = servo::rotation_z(g);
    const GammaEstimate e = estimate_gamma(rig, X, static_cast<std::uint64_t>(i + 1));
    gamma[static_cast<std::size_t>(i)] = g;
    matched[static_cast<std::size_t>(i)] = e.matched;
    if (e.ok) error[static_cast<std::size_t>(i)] = servo::wrap_angle(e.delta - g) / kDeg;
  });
  auto csv = open_csv(ctx.out / "gamma_rotation.csv", "gamma_deg,error_deg,matched");
  std::vector<double> abs_error, gdeg;
  int failed = 0;
  for (int i = 0; i < n; ++i) {
    csv << gamma[static_cast<std::size_t>(i)] / kDeg << ',' << error[static_cast<std::size_t>(i)] << ','
        << matched[static_cast<std::size_t>(i)] << '\n';
    gdeg.push_back(gamma[static_cast<std::size_t>(i)] / kDeg);
    if (std::isfinite(error[static_cast<std::size_t>(i)]))
      abs_error.push_back(std::abs(error[static_cast<std::size_t>(i)]));
    else
      ++failed;
  }
  const Summary s = summarize(error);
  const Summary a = summarize(abs_error);
  plot({{"error", gdeg, error, false}},
       {"Fig. 3: error of the gamma estimate", "camera rotation gamma [deg]", "error [deg]"},
       ctx.out / "fig3_gamma_error.png");
  md << "## 1. Rotation estimate over a full turn (Fig. 3)\n\n"
     << "Camera at the reference pose rolled about its optical axis from -180 deg to 180 deg in steps of "
     << fmt("%.2f", 360.0 / n) << " deg (" << n << " views); Delta f_gamma (eq 4) of the matched features "
     << "against the roll.\n\n"
     << "| | mean abs error | std | max abs | views without estimate |\n|---|---|---|---|---|\n"
     << "| siftservo | " << fmt("%.2f", a.mean) << " deg | " << fmt("%.2f", s.stddev) << " deg | " << fmt("%.2f", a.max)
     << " deg | " << failed << " |\n"
     << "| paper | " << paper::kGammaMeanAbsErrorDeg << " deg | " << paper::kGammaStdDeg << " deg | "
     << paper::kGammaMaxAbsErrorDeg << " deg | |\n\n![Fig. 3](report/fig3_gamma_error.png)\n\n";

  // Table I: the same error against a tilt of the view.
  const int rolls = p.table1_rolls;
  const int tilts = static_cast<int>(p.table1_tilts_deg.size());
  std::vector<double> terr(static_cast<std::size_t>(tilts * rolls), NAN);
  parallel_for(tilts * rolls, ctx, p.rig, [&](int i, Rig& rig) {
    const double tilt = p.table1_tilts_deg[static_cast<std::size_t>(i / rolls)] * kDeg;
    const double g = -kPi + 2.0 * kPi * (i % rolls) / rolls;
    const GammaEstimate e =
        estimate_gamma(rig, orbit(p.rig.z_ref, p.rig.z_ref, tilt, g), static_cast<std::uint64_t>(i + 7));
    if (e.ok) terr[static_cast<std::size_t>(i)] = servo::wrap_angle(e.delta - g) / kDeg;
  });
  auto csv1 = open_csv(ctx.out / "table1_gamma_tilt.csv", "tilt_deg,mean_abs_error_deg,std_deg,max_abs_deg,views");
  md << "## 2. Rotation estimate against a tilt of the view (Table I)\n\n"
     << "The camera orbits the object centre by a tilt alpha about its x axis and is rolled over " << rolls
     << " angles in -180..180 deg at each tilt.\n\n| alpha [deg] |";
  for (double t : p.table1_tilts_deg) md << ' ' << t << " |";
  md << "\n|---|";
  for (int t = 0; t < tilts; ++t) md << "---|";
  std::string row_abs = "\n| siftservo mean abs [deg] |", row_std = "\n| siftservo std [deg] |";
  for (int t = 0; t < tilts; ++t) {
    std::vector<double> e(terr.begin() + t * rolls, terr.begin() + (t + 1) * rolls);
    std::vector<double> ab;
    for (double x : e)
      if (std::isfinite(x)) ab.push_back(std::abs(x));
    const Summary se = summarize(e);
    const Summary sa = summarize(ab);
    csv1 << p.table1_tilts_deg[static_cast<std::size_t>(t)] << ',' << sa.mean << ',' << se.stddev << ',' << sa.max
         << ',' << sa.n << '\n';
    row_abs.append(" ").append(fmt("%.2f", sa.mean)).append(" |");
    row_std.append(" ").append(fmt("%.2f", se.stddev)).append(" |");
  }
  // The paper's rows, over its tilts.
  const std::string paper_tilts =
      fmt("%g", paper::kTable1TiltsDeg.front()) + ".." + fmt("%g", paper::kTable1TiltsDeg.back());
  md << row_abs << row_std << "\n| paper mean abs [deg] (" << paper_tilts << ") |";
  for (double v : paper::kTable1MeanAbsErrorDeg) md << ' ' << fmt("%.2f", v) << " |";
  md << "\n| paper sigma [deg] (" << paper_tilts << ") |";
  for (double v : paper::kTable1SigmaDeg) md << ' ' << fmt("%.2f", v) << " |";
  md << "\n\n";
  return md.str();
}

}  // namespace siftservo::eval
