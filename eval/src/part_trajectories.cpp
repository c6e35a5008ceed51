// Part 4: servoing from the paper's start with each controller (Figs. 7 to 10), the image- and
// task-space errors per iteration, and the final errors next to the paper's.
#include <array>
#include <ios>
#include <sstream>

#include "harness.hpp"
#include "paper_values.hpp"
#include "siftservo/plot/plot.hpp"

namespace siftservo::eval {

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

}  // namespace siftservo::eval
