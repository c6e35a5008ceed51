// Part 11: starts over the view hemisphere of the face, every controller; the runs go into
// hemisphere-shard-I-of-N.csv, summarised by merge_hemisphere.
#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <sstream>

#include "harness.hpp"
#include "siftservo/servo/geometry.hpp"

namespace siftservo::eval {

namespace {

struct HemisphereStart {
  double tilt = 0.0, azimuth = 0.0, roll = 0.0, distance = 0.0;  // rad, rad, rad, times z_ref
  Eigen::Vector2d aim = Eigen::Vector2d::Zero();                 // share of the face size
};

HemisphereStart hemisphere_start(const Params& p, int i) {
  std::mt19937_64 rng(p.seed * 104729ULL + 17ULL + static_cast<std::uint64_t>(i));
  auto u = [&rng](double lo, double hi) {
    return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0));
  };
  HemisphereStart h;
  // Uniform over the spherical cap (equal area), any azimuth and roll.
  h.tilt = std::acos(u(std::cos(p.hemisphere_max_tilt_deg * kDeg), 1.0));
  h.azimuth = u(-std::numbers::pi, std::numbers::pi);
  h.roll = u(-std::numbers::pi, std::numbers::pi);
  h.distance = u(p.hemisphere_min_distance, p.hemisphere_max_distance);
  h.aim = Eigen::Vector2d(u(-0.25, 0.25), u(-0.25, 0.25));
  return h;
}

// The start camera relative to the reference camera: at `distance` z_ref from the face centre,
// its position `tilt` off the face normal towards `azimuth`, looking at a point of the face
// (aim, as a share of its size) and turned by `roll` about its optical axis.
Eigen::Isometry3d hemisphere_pose(const Rig& rig, const HemisphereStart& h) {
  const double d = h.distance * rig.model().z_ref;
  const Eigen::Vector3d p(d * std::sin(h.tilt) * std::cos(h.azimuth), d * std::sin(h.tilt) * std::sin(h.azimuth),
                          d * std::cos(h.tilt));
  const Eigen::Vector3d aim(h.aim.x() * rig.face_size().x(), h.aim.y() * rig.face_size().y(), 0.0);
  const Eigen::Vector3d z = (aim - p).normalized();
  // x: the face's x axis made perpendicular to z (the reference camera's x is the face's x).
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(z) * z;
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitY().dot(z) * z;
  x.normalize();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  Eigen::Isometry3d X_FC = Eigen::Isometry3d::Identity();
  X_FC.linear() = R * servo::rotation_z(h.roll);
  X_FC.translation() = p;
  return rig.X_RF() * X_FC;
}

}  // namespace

std::string experiment_hemisphere(const RunContext& ctx) {
  const Params& p = ctx.params;
  const std::vector<std::string> names = sweep_controllers(ctx);
  const int nc = static_cast<int>(names.size());
  // This shard's starts, every controller on each.
  std::vector<int> ids;
  for (int i = 0; i < p.hemisphere_starts; ++i)
    if (i % ctx.shards == ctx.shard) ids.push_back(i);
  const int n = static_cast<int>(ids.size());
  std::vector<EpisodeResult> results(static_cast<std::size_t>(n * nc));
  std::vector<HemisphereStart> starts(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    starts[static_cast<std::size_t>(i)] = hemisphere_start(p, ids[static_cast<std::size_t>(i)]);
  parallel_for(n * nc, ctx, p.rig, [&](int k, Rig& rig) {
    EpisodeOptions eo;
    eo.start_pose = hemisphere_pose(rig, starts[static_cast<std::size_t>(k / nc)]);
    eo.max_iterations = p.iterations;
    eo.keep_log = false;
    results[static_cast<std::size_t>(k)] =
        rig.run(eo, make_controller(rig, p, names[static_cast<std::size_t>(k % nc)]));
  });
  auto csv = open_csv(ctx.out / shard_file_name(ctx, "hemisphere"),
                      sweep_csv_header() + ",tilt_deg,azimuth_deg,roll_deg,distance");
  const double no_displacement[6] = {0, 0, 0, 0, 0, 0};  // the start is in the extra cells
  for (int k = 0; k < n * nc; ++k) {
    const HemisphereStart& h = starts[static_cast<std::size_t>(k / nc)];
    SweepRow row = sweep_row(ids[static_cast<std::size_t>(k / nc)], names[static_cast<std::size_t>(k % nc)],
                             no_displacement, results[static_cast<std::size_t>(k)]);
    row.extra = {csv_number(h.tilt / kDeg), csv_number(h.azimuth / kDeg), csv_number(h.roll / kDeg),
                 csv_number(h.distance)};
    // The sweep's columns at the stream's default precision (6 digits, as these files have always
    // had them), the start's cells at the file's (kCsvPrecision).
    std::ostringstream line;
    write_sweep_row(line, row);
    csv << line.str();
  }
  csv.close();
  return ctx.shards > 1 ? std::string() : merge_hemisphere(ctx, 1);
}

std::string merge_hemisphere(const RunContext& ctx, std::optional<int> split) {
  const Params& p = ctx.params;
  const std::vector<SweepRow> rows = read_sweep_rows(ctx, "hemisphere", split);
  std::map<int, double> tilt;  // start -> tilt [deg], the first cell after the sweep's columns
  for (const SweepRow& r : rows)
    if (!r.extra.empty()) tilt[r.start] = std::stod(r.extra.front());
  std::vector<std::string> names;
  for (const char* c : {"staged", "jacobian", "decoupled", "weighted", "point", "visp", "visp_pbvs"})
    for (const SweepRow& r : rows)
      if (r.controller == c) {
        names.push_back(c);
        break;
      }
  std::ostringstream md;
  md << "## 11. The view hemisphere\n\n"
     << tilt.size() << " seeded starts spread over the view hemisphere of the face: the "
     << "camera at " << p.hemisphere_min_distance << " to " << p.hemisphere_max_distance
     << " times the reference distance "
     << "from the face centre, its position up to " << p.hemisphere_max_tilt_deg
     << " deg off the face normal (uniform over "
     << "the cap's area) at any azimuth, looking at a point of the face's central half, any roll. Success: final task "
     << "error within 1 mm and 0.5 deg. Columns as in part 6 (blind: no verified match of the taught view in the first "
     << "frame; the staged controller also has 18 additional reference views, rings at 30, 50 and 65 deg).\n\n"
     << sweep_table(rows) << "\nSuccess by the start's tilt off the face normal:\n\n| controller |";
  const std::vector<double> bands{0.0, 20.0, 40.0, 55.0, 70.0001};
  for (std::size_t b = 0; b + 1 < bands.size(); ++b)
    md << " " << fmt("%.0f", bands[b]) << "-" << fmt("%.0f", bands[b + 1]) << " deg |";
  md << "\n|---|" << separators(bands.size() - 1);
  for (const std::string& name : names) {
    md << "\n| " << name << " |";
    for (std::size_t b = 0; b + 1 < bands.size(); ++b) {
      int all = 0, ok = 0;
      for (const SweepRow& r : rows) {
        if (r.controller != name || !tilt.contains(r.start)) continue;
        const double t = tilt[r.start];
        if (t < bands[b] || t >= bands[b + 1]) continue;
        ++all;
        ok += r.success ? 1 : 0;
      }
      md << " " << ok << " / " << all << " |";
    }
  }
  md << "\n\n";
  return md.str();
}

}  // namespace siftservo::eval
