// The evaluation experiments of docs/report.md (experiments.hpp), over the harness (harness.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <ios>
#include <map>
#include <numbers>
#include <opencv2/core/utility.hpp>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "harness.hpp"
#include "paper_values.hpp"
#include "siftservo/plot/plot.hpp"
#include "siftservo/servo/geometry.hpp"
#include "siftservo/servo/moments.hpp"
#include "siftservo/synth/planar_scene.hpp"
#include "siftservo/synth/synthetic_servo.hpp"
#include "stats.hpp"
#include "visp_baseline.hpp"

namespace siftservo::eval {

// ---- gamma -----------------------------------------------------------------------------------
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

// ---- scale_depth -----------------------------------------------------------------------------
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

// ---- trajectories ----------------------------------------------------------------------------
namespace {

// A row of the paper's final errors in the table of part 4 (its columns; no beta, no min matched).
std::string paper_row(const std::string& label, const paper::FinalError& e) {
  std::ostringstream row;
  row << "| " << label << " |";
  if (e.iterations > 0) row << ' ' << e.iterations;
  row << " | | " << e.x_mm << " | " << e.y_mm << " | " << e.z_mm << " | " << e.alpha_deg << " | - | " << e.gamma_deg
      << " | |\n";
  return row.str();
}

}  // namespace

std::string experiment_trajectories(const RunContext& ctx) {
  const Params& p = ctx.params;
  std::ostringstream md;
  const std::vector<std::string> names{"staged", "jacobian", "decoupled", "weighted", "point"};
  std::vector<EpisodeResult> results(names.size());
  parallel_for(static_cast<int>(names.size()), ctx, p.rig, [&](int i, Rig& rig) {
    EpisodeOptions eo;
    eo.max_iterations = p.iterations;
    results[static_cast<std::size_t>(i)] = rig.run(eo, make_controller(rig, p, names[static_cast<std::size_t>(i)]));
  });
  const paper::StartPose& start = paper::kStart;
  md << "## 4. Servoing from the paper's start (Figs. 7 to 10)\n\n"
     << "Start dx = " << start.dx_mm << " mm, dy = " << start.dy_mm << " mm, dz = " << std::showpos << start.dz_mm
     << std::noshowpos << " mm (farther), dalpha = " << start.dalpha_deg << " deg, dgamma = " << start.dgamma_deg
     << " deg; reference " << paper::kReferenceDistanceMm << " mm; gain " << p.gain << " per step; rendered 320x240 "
     << "frames with " << p.rig.noise_sigma
     << " grey levels of noise.\n\n| controller | iterations | to 1 mm / 0.5 deg | x [mm] | y [mm] | z [mm] | alpha "
        "[deg] | beta [deg] | gamma [deg] | min matched |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (std::size_t c = 0; c < names.size(); ++c) {
    const EpisodeResult& r = results[c];
    const auto& e = r.final_error;
    md << "| " << names[c] << " | " << r.iterations << " | " << r.iterations_to_tolerance << " | "
       << fmt("%.2f", e.x_mm) << " | " << fmt("%.2f", e.y_mm) << " | " << fmt("%.2f", e.z_mm) << " | "
       << fmt("%.2f", e.alpha_deg) << " | " << fmt("%.2f", e.beta_deg) << " | " << fmt("%.2f", e.gamma_deg) << " | "
       << r.min_matched << " |\n";
    auto csv =
        open_csv(ctx.out / ("trajectory_" + names[c] + ".csv"),
                 "iteration,matched,x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg,e_x,e_y,e_z,e_alpha,e_beta,e_gamma");
    std::vector<std::array<double, 6>> image, task;
    for (const IterationLog& it : r.log) {
      csv << it.iteration << ',' << it.matched << ',' << it.task.x_mm << ',' << it.task.y_mm << ',' << it.task.z_mm
          << ',' << it.task.alpha_deg << ',' << it.task.beta_deg << ',' << it.task.gamma_deg;
      for (int k = 0; k < 6; ++k) csv << ',' << it.feature_error(k);
      csv << '\n';
      image.push_back({it.feature_error(0), it.feature_error(1), it.feature_error(2), it.feature_error(3),
                       it.feature_error(4), it.feature_error(5)});
      task.push_back(
          {it.task.x_mm, it.task.y_mm, it.task.z_mm, it.task.alpha_deg, it.task.beta_deg, it.task.gamma_deg});
    }
    plot::plot_image_error(image, names[c] == "jacobian" || names[c] == "staged",
                           "Image-space error, " + names[c] + " controller",
                           ctx.out / ("image_error_" + names[c] + ".png"));
    plot::plot_task_error(task, "Task-space error, " + names[c] + " controller",
                          ctx.out / ("task_error_" + names[c] + ".png"));
  }
  md << paper_row("paper, exact Jacobian (KATANA, " + std::to_string(paper::kJacobianFinalError.iterations) + " it.)",
                  paper::kJacobianFinalError)
     << paper_row("paper, decoupled (KATANA)", paper::kDecoupledFinalError) << "\n"
     << "Image-space error: the feature errors e = f - f^ that drive each axis (f_z is f_z_d for the exact "
        "Jacobian controller, f_z_sigma for the others; e_gamma = -Delta f_gamma).\n\n"
     << "![Fig. 7](report/image_error_jacobian.png)\n![Fig. 8](report/task_error_jacobian.png)\n"
     << "![Fig. 9](report/image_error_decoupled.png)\n![Fig. 10](report/task_error_decoupled.png)\n\n"
     << "The default, staged controller (position-based from the planar pose, the exact-Jacobian moment controller "
        "below 3 mm / 2 deg):\n\n![staged, image](report/image_error_staged.png)\n"
        "![staged, task](report/task_error_staged.png)\n\n";
  return md.str();
}

// ---- tilt ------------------------------------------------------------------------------------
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

// ---- domain ----------------------------------------------------------------------------------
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

// ---- hemisphere ------------------------------------------------------------------------------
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

// ---- roll ------------------------------------------------------------------------------------
std::string experiment_roll(const RunContext& ctx) {
  // The roll sweep on rendered frames: rolls -180 ... 180 deg in 15 deg steps with offsets that
  // keep the face in view (30 mm, 30 mm, 30 mm farther, 10 deg and -5 deg of tilt).
  const Params& p = ctx.params;
  const std::vector<std::string> names = sweep_controllers(ctx);
  const int nc = static_cast<int>(names.size());
  std::vector<int> rolls;
  for (int r = -180; r <= 180; r += 15) rolls.push_back(r);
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
        "in view), rolled by -180 ... 180 deg in 15 deg steps (+-179.9 at the ends). Entries: iterations to 1 mm / 0.5 "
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

// ---- occlusion -------------------------------------------------------------------------------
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

// ---- compute ---------------------------------------------------------------------------------
namespace {

servo::TrackerOptions full_frame_pipeline() {
  servo::TrackerOptions o;
  o.sift_period = 1;        // SIFT every frame ...
  o.full_frame_period = 1;  // ... on the whole frame
  o.max_features = 0;       // every match
  return o;
}

PipelineStages stages_of(const EpisodeResult& r) {
  PipelineStages s;
  const double n = std::max(1, r.times.frames);
  s.frames = r.times.frames;
  s.sift_frames = r.times.sift_frames;
  s.render = {r.times.render.cpu_ms / n, r.times.render.wall_ms / n};
  s.sift = {r.times.sift.cpu_ms / n, r.times.sift.wall_ms / n};
  s.match = {r.times.match.cpu_ms / n, r.times.match.wall_ms / n};
  s.track = {r.times.track.cpu_ms / n, r.times.track.wall_ms / n};
  s.control = {r.times.control.cpu_ms / n, r.times.control.wall_ms / n};
  s.loop = {s.sift.cpu_ms + s.match.cpu_ms + s.track.cpu_ms + s.control.cpu_ms,
            s.sift.wall_ms + s.match.wall_ms + s.track.wall_ms + s.control.wall_ms};
  s.success = r.success;
  s.iterations = r.iterations;
  s.final_mm = r.final_error.max_translation_mm();
  s.final_deg = r.final_error.max_rotation_deg();
  return s;
}

}  // namespace

StepFixture step_fixture(int n) {
  synth::PlanarSceneOptions o;
  o.intrinsics = servo::Intrinsics{600.0, 600.0, 320.0, 240.0, 640, 480};
  o.z_ref = 0.3;
  o.width = 0.3;
  o.height = 0.22;
  o.n_points = n;
  o.seed = 7;
  const synth::PlanarScene scene(o);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0.01, -0.008, -0.02);
  X.linear() =
      (Eigen::AngleAxisd(10 * kDeg, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(4 * kDeg, Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(-3 * kDeg, Eigen::Vector3d::UnitY()))
          .toRotationMatrix();
  const synth::Observation ref = scene.observe(Eigen::Isometry3d::Identity());
  const synth::Observation cur = scene.observe(X);
  StepFixture f;
  f.reference = ref.keypoints;
  f.current = cur.keypoints;
  for (std::size_t i = 0; i < ref.ids.size(); ++i)
    for (std::size_t j = 0; j < cur.ids.size(); ++j)
      if (ref.ids[i] == cur.ids[j]) f.matches.push_back({static_cast<int>(i), static_cast<int>(j), 0.0F});
  return f;
}

std::vector<PipelineComparison> compare_pipelines(const Params& p) {
  std::vector<PipelineComparison> out;
  cv::setNumThreads(1);
  for (const auto& [w, h, f] : {std::tuple{320, 240, 300.0}, std::tuple{640, 480, 600.0}}) {
    RigOptions ro = p.rig;
    ro.width = w;
    ro.height = h;
    ro.focal = f;
    sim::EglRenderer renderer;
    Rig rig(ro, renderer);
    PipelineComparison c;
    c.width = w;
    c.height = h;
    c.model_features = static_cast<int>(rig.model().features.size());
    for (const bool fast : {false, true}) {
      EpisodeOptions eo;  // the paper's start
      eo.max_iterations = p.iterations;
      eo.keep_log = false;
      eo.tracker = fast ? servo::TrackerOptions{} : full_frame_pipeline();
      const EpisodeResult r = rig.run(eo, make_controller(rig, p, "staged"));
      (fast ? c.fast : c.full) = stages_of(r);
    }
    c.overhead_over_sift = (c.full.match.cpu_ms + c.full.control.cpu_ms) / c.full.sift.cpu_ms;
    c.loop_speedup = c.full.loop.cpu_ms / c.fast.loop.cpu_ms;
    out.push_back(c);
  }
  return out;
}

std::string pipeline_json(const std::vector<PipelineComparison>& comparisons) {
  std::ostringstream j;
  const auto stage = [&j](const char* name, const StageMs& s, bool comma) {
    j << "\"" << name << "\": {\"cpu_ms\": " << fmt("%.3f", s.cpu_ms) << ", \"wall_ms\": " << fmt("%.3f", s.wall_ms)
      << "}" << (comma ? ", " : "");
  };
  const auto pipeline = [&](const char* name, const PipelineStages& s, bool comma) {
    j << "    \"" << name << "\": {\"frames\": " << s.frames << ", \"sift_frames\": " << s.sift_frames << ", ";
    stage("render", s.render, true);
    stage("sift", s.sift, true);
    stage("match", s.match, true);
    stage("track", s.track, true);
    stage("moments_and_control", s.control, true);
    stage("loop", s.loop, true);
    j << "\"loop_rate_hz\": " << fmt("%.2f", 1000.0 / s.loop.cpu_ms)
      << ", \"success\": " << (s.success ? "true" : "false") << ", \"iterations\": " << s.iterations
      << ", \"final_error_mm\": " << fmt("%.4f", s.final_mm) << ", \"final_error_deg\": " << fmt("%.4f", s.final_deg)
      << "}" << (comma ? "," : "") << "\n";
  };
  j << "[\n";
  for (std::size_t k = 0; k < comparisons.size(); ++k) {
    const PipelineComparison& c = comparisons[k];
    j << "  {\n    \"resolution\": \"" << c.width << "x" << c.height
      << "\",\n    \"model_features\": " << c.model_features << ",\n";
    pipeline("full_frame", c.full, true);
    pipeline("fast", c.fast, true);
    j << "    \"overhead_over_sift\": " << fmt("%.4f", c.overhead_over_sift)
      << ",\n    \"loop_speedup\": " << fmt("%.3f", c.loop_speedup) << "\n  }"
      << (k + 1 < comparisons.size() ? "," : "") << "\n";
  }
  j << "]\n";
  return j.str();
}

std::string experiment_compute(const RunContext& ctx) {
  const Params& p = ctx.params;
  std::ostringstream md;
  const std::vector<PipelineComparison> comparisons = compare_pipelines(p);
  md << "## 9. Compute\n\nThe paper's start, the staged controller, one thread for OpenCV; mean CPU time per frame and "
        "stage on this machine (render is the simulator's and not part of the loop; 'moments + control' is the "
        "controller's step, which forms the moments once). Full frame: SIFT on the whole frame every frame, "
        "matching around the predicted positions. Fast: servo::FeatureTracker (SIFT in the predicted region every "
     << servo::TrackerOptions{}.sift_period << "th frame, at most " << servo::TrackerOptions{}.max_features
     << " of the matched features tracked by Lucas-Kanade between). Printed as JSON by "
        "`build/bench/siftservo_pipeline_bench --json`.\n\n"
     << "| resolution | pipeline | SIFT frames | render [ms] | SIFT [ms] | match [ms] | track [ms] | moments + control "
        "[ms] "
        "| loop [ms] | loop rate [Hz] | final error mm / deg |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const PipelineComparison& c : comparisons) {
    for (const bool fast : {false, true}) {
      const PipelineStages& s = fast ? c.fast : c.full;
      md << "| " << c.width << "x" << c.height << " | " << (fast ? "fast" : "full frame") << " | " << s.sift_frames
         << " of " << s.frames << " | " << fmt("%.2f", s.render.cpu_ms) << " | " << fmt("%.2f", s.sift.cpu_ms) << " | "
         << fmt("%.3f", s.match.cpu_ms) << " | " << fmt("%.3f", s.track.cpu_ms) << " | "
         << fmt("%.3f", s.control.cpu_ms) << " | " << fmt("%.2f", s.loop.cpu_ms) << " | "
         << fmt("%.1f", 1000.0 / s.loop.cpu_ms) << " | "
         << (s.success ? fmt("%.3f", s.final_mm) + " / " + fmt("%.3f", s.final_deg) : std::string("fail")) << " |\n";
    }
  }
  md << "\n| resolution | servo overhead / SIFT (full frame: match + moments + control over SIFT) | loop speedup (fast "
        "over full "
        "frame) |\n|---|---|---|\n";
  for (const PipelineComparison& c : comparisons)
    md << "| " << c.width << "x" << c.height << " | " << fmt("%.3f", c.overhead_over_sift) << " | "
       << fmt("%.2f", c.loop_speedup) << " |\n";

  // The same starts of the convergence domain (part 6) through both pipelines.
  const int n = std::min(p.pipeline_domain_starts, p.domain_starts);
  if (n > 0) {
    std::vector<EpisodeResult> runs(static_cast<std::size_t>(2 * n));
    parallel_for(2 * n, ctx, p.rig, [&](int k, Rig& rig) {
      EpisodeOptions eo;
      domain_start(p, k / 2, eo.start);
      eo.max_iterations = p.iterations;
      eo.keep_log = false;
      eo.tracker = k % 2 == 1 ? servo::TrackerOptions{} : full_frame_pipeline();
      runs[static_cast<std::size_t>(k)] = rig.run(eo, make_controller(rig, p, "staged"));
    });
    int full_ok = 0;
    int fast_ok = 0;
    int both = 0;
    double full_frames = 0.0;
    double fast_frames = 0.0;
    for (int i = 0; i < n; ++i) {
      const EpisodeResult& a = runs[static_cast<std::size_t>(2 * i)];
      const EpisodeResult& b = runs[static_cast<std::size_t>(2 * i + 1)];
      full_ok += a.success ? 1 : 0;
      fast_ok += b.success ? 1 : 0;
      both += a.success && b.success ? 1 : 0;
      full_frames += a.iterations;
      fast_frames += b.iterations;
    }
    md << "\nThe first " << n << " starts of the convergence domain (part 6), " << p.rig.width << "x" << p.rig.height
       << ", the staged controller, the same starts through both pipelines:\n\n| pipeline | successes | mean "
          "iterations |\n"
          "|---|---|---|\n| full frame | "
       << full_ok << " of " << n << " | " << fmt("%.1f", full_frames / n) << " |\n| fast | " << fast_ok << " of " << n
       << " | " << fmt("%.1f", fast_frames / n) << " |\n\n(" << both << " starts succeed with both.)\n";
  }
  md << "\n" << visp_step_comparison() << "\n";
  return md.str();
}

// ---- matching --------------------------------------------------------------------------------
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
      servo::Controller controller(controller_options(p, "decoupled"), rig.model().features.keypoints,
                                   rig.model().z_ref, rig.intrinsics().lambda());
      std::vector<double> alpha, beta;
      Spread& out = spread[static_cast<std::size_t>(k)];
      for (int f = 0; f < nf; ++f) {
        const servo::KeypointSet cur = rig.extract(rig.render(X, {}, static_cast<std::uint64_t>(500 + f)));
        const servo::MatchResult m = rig.match(cur, mo);
        out.matches += static_cast<double>(m.matches.size()) / nf;
        out.removed += static_cast<double>(m.report.after_orientation - m.report.after_geometry) / nf;
        const servo::ControlOutput c = controller.step(m.matches, cur.keypoints);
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

#ifndef SIFTSERVO_HAVE_OBJECTS
namespace siftservo::eval {
std::string experiment_objects(const RunContext&) {
  throw std::runtime_error("part 'objects' needs the grasp demonstrator (app/), which this build does not have");
}
}  // namespace siftservo::eval
#endif
