// Part 3: the mean SIFT scale against distance (Fig. 4) and the depth estimate of eq 9 (Fig. 5).
#include <cmath>
#include <sstream>

#include "harness.hpp"
#include "siftservo/plot/plot.hpp"
#include "siftservo/servo/moments.hpp"

namespace siftservo::eval {

using plot::plot;
using plot::Series;

std::string experiment_scale_depth(const RunContext& ctx) {
  const Params& p = ctx.params;
  std::ostringstream md;
  const int nd = static_cast<int>(p.distances_mm.size());
  const int nt = static_cast<int>(p.depth_tilts_deg.size());
  std::vector<double> ratio(static_cast<std::size_t>(nd * nt), NAN), zest(static_cast<std::size_t>(nd * nt), NAN);
  std::vector<int> matched(static_cast<std::size_t>(nd * nt), 0);
  parallel_for(nd * nt, ctx, p.rig, [&](int i, Rig& rig) {
    const double d = p.distances_mm[static_cast<std::size_t>(i % nd)] / 1000.0;
    const double tilt = p.depth_tilts_deg[static_cast<std::size_t>(i / nd)] * kDeg;
    const servo::KeypointSet cur =
        rig.extract(rig.render(orbit(p.rig.z_ref, d, tilt, 0.0), {}, static_cast<std::uint64_t>(i + 3)));
    const servo::MatchResult m = rig.match(cur);
    matched[static_cast<std::size_t>(i)] = static_cast<int>(m.matches.size());
    if (m.matches.empty()) return;
    const servo::Moments mo =
        servo::compute_moments(rig.model().features.keypoints, cur.keypoints, m.matches, p.rig.z_ref);
    ratio[static_cast<std::size_t>(i)] = mo.current.f_z_sigma / mo.reference.f_z_sigma;
    zest[static_cast<std::size_t>(i)] = mo.depth_estimate;
  });
  auto csv = open_csv(ctx.out / "scale_depth.csv",
                      "tilt_deg,distance_mm,matched,sigma_ratio,k_over_z,depth_estimate_mm,depth_error_mm");
  std::vector<Series> fig4, fig5;
  Series law{"K/z law", {}, {}, false};
  for (int t = 0; t < nt; ++t) {
    Series s4{"tilt " + fmt("%.0f", p.depth_tilts_deg[static_cast<std::size_t>(t)]) + " deg", {}, {}, true};
    Series s5{s4.label, {}, {}, false};
    for (int k = 0; k < nd; ++k) {
      const auto i = static_cast<std::size_t>(t * nd + k);
      const double d = p.distances_mm[static_cast<std::size_t>(k)];
      const double err = 1000.0 * zest[i] - d;
      csv << p.depth_tilts_deg[static_cast<std::size_t>(t)] << ',' << d << ',' << matched[i] << ',' << ratio[i] << ','
          << 1000.0 * p.rig.z_ref / d << ',' << 1000.0 * zest[i] << ',' << err << '\n';
      s4.x.push_back(d);
      s4.y.push_back(ratio[i]);
      s5.x.push_back(d);
      s5.y.push_back(err);
      if (t == 0) {
        law.x.push_back(d);
        law.y.push_back(1000.0 * p.rig.z_ref / d);
      }
    }
    fig4.push_back(s4);
    fig5.push_back(s5);
  }
  fig4.insert(fig4.begin(), law);
  plot(fig4, {"Fig. 4: mean SIFT scale against distance", "distance [mm]", "sigma / sigma_ref"},
       ctx.out / "fig4_scale.png");
  plot(fig5, {"Fig. 5: error of the depth estimate (eq 9)", "distance [mm]", "error [mm]"},
       ctx.out / "fig5_depth_error.png");
  md << "## 3. Scale against distance (Fig. 4) and the depth estimate (Fig. 5)\n\n"
     << "Reference at " << 1000.0 * p.rig.z_ref << " mm. The mean scale ratio of the matched features follows "
     << "K/z; eq 9 recovers the distance. Depth error [mm] by distance and tilt:\n\n| distance [mm] |";
  for (double d : p.distances_mm) md << ' ' << d << " |";
  md << "\n|---|";
  for (int k = 0; k < nd; ++k) md << "---|";
  for (int t = 0; t < nt; ++t) {
    md << "\n| tilt " << p.depth_tilts_deg[static_cast<std::size_t>(t)] << " deg |";
    for (int k = 0; k < nd; ++k) {
      const auto i = static_cast<std::size_t>(t * nd + k);
      md << ' '
         << (std::isfinite(zest[i]) ? fmt("%.1f", 1000.0 * zest[i] - p.distances_mm[static_cast<std::size_t>(k)])
                                    : std::string("-"))
         << " |";
    }
  }
  md << "\n\n![Fig. 4](report/fig4_scale.png)\n![Fig. 5](report/fig5_depth_error.png)\n\n";
  return md.str();
}

}  // namespace siftservo::eval
