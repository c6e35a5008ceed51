// Part 12: the roll sweep on rendered frames (-180 ... 180 deg, the face in view), every controller.
#include <algorithm>
#include <sstream>

#include "harness.hpp"
#include "stats.hpp"

namespace siftservo::eval {

std::string experiment_roll(const RunContext& ctx) {
  // The roll sweep on rendered frames: rolls -180 ... 180 deg in roll_step_deg steps with offsets that
  // keep the face in view (30 mm, 30 mm, 30 mm farther, 10 deg and -5 deg of tilt).
  const Params& p = ctx.params;
  const std::vector<std::string> names = sweep_controllers(ctx);
  const int nc = static_cast<int>(names.size());
  std::vector<int> rolls;
  const int step = p.roll_step_deg;  // a divisor of 180 (load_params)
  for (int r = -180; r <= 180; r += step) rolls.push_back(r);
  const int nr = static_cast<int>(rolls.size());
  std::vector<EpisodeResult> results(static_cast<std::size_t>(nr * nc));
  parallel_for(nr * nc, ctx, p.rig, [&](int k, Rig& rig) {
    EpisodeOptions eo;
    const double offsets[5] = {-0.03, -0.03, 0.03, 10.0 * kDeg, -5.0 * kDeg};
    std::copy(offsets, offsets + 5, eo.start);
    eo.start[5] = std::clamp(rolls[static_cast<std::size_t>(k / nc)] * kDeg, -179.9 * kDeg, 179.9 * kDeg);
    eo.max_iterations = p.iterations;
    eo.keep_log = false;
    results[static_cast<std::size_t>(k)] =
        rig.run(eo, make_controller(rig, p, names[static_cast<std::size_t>(k % nc)]));
  });
  auto csv = open_csv(ctx.out / "roll.csv",
                      "roll_deg,controller,success,iterations_to_tolerance,max_mm,max_deg,path_mm,straight_mm,failure");
  std::ostringstream md;
  md << "## 12. The roll sweep\n\nStarts 30 mm off in x and y, 30 mm farther, tilted by 10 and -5 deg (the face stays "
        "in view), rolled by -180 ... 180 deg in "
     << step
     << " deg steps (+-179.9 at the ends). Entries: iterations to 1 mm / 0.5 "
        "deg, or 'fail'; last row: the median path over the straight line.\n\n| roll [deg] |"
     << header_cells(names) << "\n|---|" << separators(names.size());
  std::vector<std::vector<double>> ratio(static_cast<std::size_t>(nc));
  std::vector<int> ok(static_cast<std::size_t>(nc), 0);
  for (int r = 0; r < nr; ++r) {
    md << "\n| " << rolls[static_cast<std::size_t>(r)] << " |";
    for (int c = 0; c < nc; ++c) {
      const EpisodeResult& e = results[static_cast<std::size_t>(r * nc + c)];
      md << ' ' << (e.success ? std::to_string(e.iterations_to_tolerance) : std::string("fail")) << " |";
      if (e.success) {
        ++ok[static_cast<std::size_t>(c)];
        if (e.straight_line_mm > 0) ratio[static_cast<std::size_t>(c)].push_back(e.path_length_mm / e.straight_line_mm);
      }
      csv << rolls[static_cast<std::size_t>(r)] << ',' << names[static_cast<std::size_t>(c)] << ',' << e.success << ','
          << e.iterations_to_tolerance << ',' << e.final_error.max_translation_mm() << ','
          << e.final_error.max_rotation_deg() << ',' << e.path_length_mm << ',' << e.straight_line_mm << ",\""
          << e.failure << "\"\n";
    }
  }
  md << "\n| converged |";
  for (int c = 0; c < nc; ++c) md << ' ' << ok[static_cast<std::size_t>(c)] << " / " << nr << " |";
  md << "\n| path / straight |";
  for (int c = 0; c < nc; ++c) md << ' ' << fmt("%.2f", percentile(ratio[static_cast<std::size_t>(c)], 50)) << " |";
  md << "\n\n";
  return md.str();
}

}  // namespace siftservo::eval
