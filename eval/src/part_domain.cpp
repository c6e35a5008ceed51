// Parts 6 and 8: the convergence domain of every controller and of the ViSP baselines, from seeded
// random starts; the runs go into domain-shard-I-of-N.csv, summarised by merge_domain.
#include <algorithm>
#include <set>
#include <sstream>

#include "harness.hpp"

namespace siftservo::eval {

std::string experiment_domain(const RunContext& ctx) {
  const Params& p = ctx.params;
  const std::vector<std::string> names = sweep_controllers(ctx);
  // This shard's starts, every controller on each.
  std::vector<int> starts;
  for (int i = 0; i < p.domain_starts; ++i)
    if (i % ctx.shards == ctx.shard) starts.push_back(i);
  const int nc = static_cast<int>(names.size());
  std::vector<SweepRow> rows(starts.size() * static_cast<std::size_t>(nc));
  parallel_for(static_cast<int>(rows.size()), ctx, p.rig, [&](int k, Rig& rig) {
    const int start = starts[static_cast<std::size_t>(k / nc)];
    const std::string& controller = names[static_cast<std::size_t>(k % nc)];
    EpisodeOptions eo;
    domain_start(p, start, eo.start);
    eo.max_iterations = p.iterations;
    eo.keep_log = false;
    rows[static_cast<std::size_t>(k)] =
        sweep_row(start, controller, eo.start, rig.run(eo, make_controller(rig, p, controller)));
  });
  auto csv = open_csv(ctx.out / shard_file_name(ctx, "domain"), sweep_csv_header());
  for (const SweepRow& row : rows) write_sweep_row(csv, row);
  csv.close();
  return ctx.shards > 1 ? std::string() : merge_domain(ctx, 1);
}

std::string merge_domain(const RunContext& ctx, std::optional<int> split) {
  const std::vector<SweepRow> rows = read_sweep_rows(ctx, "domain", split);
  std::set<int> start_ids;
  for (const SweepRow& r : rows) start_ids.insert(r.start);
  std::ostringstream md;
  md << "## 6. Convergence domain, and 8. the ViSP baseline\n\n"
     << start_ids.size() << " seeded random starts (translation up to +-" << ctx.params.domain_translation_mm
     << " mm per axis, dz >= -60 mm; tilts up to +-" << ctx.params.domain_tilt_deg
     << " deg about x and y; roll up to +-" << ctx.params.domain_roll_deg
     << " deg), the same starts for every controller; success: final task error within "
     << "1 mm and 0.5 deg. Iterations: to 1 mm / 0.5 deg, over the successful runs. Path: camera path length over the "
        "straight line, successful runs. In view / blind: successes over the starts with verified matches in the first "
        "frame, and over those without (the face out of view: acquiring it is part of the task). `staged` is the "
        "default controller: search, position-based coarse phase, the moment controller fine.\n\n"
     << sweep_table(rows);
  md << "\n";
  return md.str();
}

}  // namespace siftservo::eval
