// `siftservo synth`: the servo loop on the synthetic planar scene.
#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "siftservo/cli/cli.hpp"
#include "siftservo/cli/version.hpp"
#include "siftservo/synth/synthetic_servo.hpp"

namespace siftservo::app {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

double parse_number(const std::string& flag, const std::string& text) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size() || !std::isfinite(v))
    throw cli::UsageError(cli::kBadInput, flag + ": expected a finite number, got '" + text + "'");
  return v;
}

std::vector<double> parse_list(const std::string& flag, const std::string& text, std::size_t count) {
  std::vector<double> values;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) values.push_back(parse_number(flag, item));
  if (count > 0 && values.size() != count)
    throw cli::UsageError(
        cli::kBadInput, flag + ": expected " + std::to_string(count) + " comma-separated numbers, got '" + text + "'");
  if (values.empty()) throw cli::UsageError(cli::kBadInput, flag + ": expected comma-separated numbers");
  return values;
}

nlohmann::ordered_json task_json(const synth::TaskError& e) {
  return {{"x_mm", e.x_mm},           {"y_mm", e.y_mm},         {"z_mm", e.z_mm},
          {"alpha_deg", e.alpha_deg}, {"beta_deg", e.beta_deg}, {"gamma_deg", e.gamma_deg}};
}

}  // namespace

int run_synth_command(int argc, char** argv) {
  synth::SyntheticRunOptions options;
  std::string controller_text;
  bool json = false;
  bool quiet = false;
  bool table_only = false;
  std::string log_path;
  double tilt_deg = 0.0;
  std::string start_text, sweep_text, point_jacobian = "mean", jacobian_model = "exact";
  double gain = 0.25;
  std::uint64_t seed = options.seed, scene_seed = options.scene.seed;

  CLI::App app("Servo on the synthetic planar scene (keypoints projected by a pinhole camera; no rendering).", argv[0]);
  cli::configure(app, "siftservo", cli::exit_status_text(false, false) + " 1: the servo did not converge.");
  app.add_option("--controller", controller_text,
                 "staged, jacobian, decoupled, weighted or point (required unless --tilt-sweep)")
      ->check(CLI::IsMember({"staged", "jacobian", "decoupled", "weighted", "point"}));
  app.add_option("--noise", options.noise.pixel, "Gaussian pixel noise on u, v [px] (orientation noise PX/sigma rad)")
      ->check(CLI::NonNegativeNumber)
      ->check(cli::kFinite);
  app.add_option("--dropout", options.noise.dropout, "probability that a matched feature is lost in a step, [0, 1)")
      ->check(CLI::Range(0.0, 0.999999))
      ->check(cli::kFinite);
  app.add_option("--start", start_text,
                 "start displacement dx,dy,dz,da,db,dg in mm and deg (task frame, dz > 0 = farther)")
      ->default_str("-50,-60,50,23,0,-60");
  app.add_option("--tilt", tilt_deg, "tilt of the object plane to the reference image plane [deg]")
      ->check(cli::kFinite);
  app.add_option("--gain", gain, "gain of every axis, (0, 1]")->check(CLI::Range(1e-9, 1.0))->check(cli::kFinite);
  app.add_option("--point-jacobian", point_jacobian, "interaction matrix of the point controller")
      ->check(CLI::IsMember({"current", "desired", "mean"}));
  app.add_option("--jacobian-model", jacobian_model, "matrix inverted by the jacobian controller")
      ->check(CLI::IsMember({"exact", "paper"}));
  app.add_option("--iterations", options.max_iterations, "iterations to run")->check(CLI::Range(1, 1000000));
  app.add_option("--seed", seed, "noise and dropout seed")->check(cli::kNotNegative);
  app.add_option("--scene-seed", scene_seed, "seed of the scene's points")->check(cli::kNotNegative);
  app.add_flag("--json", json, "print one JSON object instead of the table");
  app.add_option("--log", log_path, "write one CSV row per iteration to FILE")->type_name("FILE");
  app.add_flag("--quiet", quiet, "no progress lines");
  app.add_flag("--table-only", table_only, "only the final table row");
  app.add_option("--tilt-sweep", sweep_text,
                 "the tilted-plane experiment: every controller at each tilt of the comma-separated list [deg]")
      ->type_name("DEGS");
  if (const auto status = cli::parse(app, argc, argv)) return *status;
  if (table_only) quiet = true;
  if (!start_text.empty()) {
    const auto s = parse_list("--start", start_text, 6);
    for (int k = 0; k < 3; ++k) options.start[k] = s[static_cast<std::size_t>(k)] / 1000.0;
    for (int k = 3; k < 6; ++k) options.start[k] = s[static_cast<std::size_t>(k)] * kDeg;
  }
  std::vector<double> tilt_sweep;
  if (!sweep_text.empty()) tilt_sweep = parse_list("--tilt-sweep", sweep_text, 0);
  if (app.count("--gain") > 0) options.controller.gains.setConstant(gain);
  options.controller.point_jacobian = point_jacobian == "current"   ? servo::PointJacobian::kCurrent
                                      : point_jacobian == "desired" ? servo::PointJacobian::kDesired
                                                                    : servo::PointJacobian::kMean;
  options.controller.jacobian_model =
      jacobian_model == "paper" ? servo::JacobianModel::kPaper : servo::JacobianModel::kExact;
  options.seed = seed;
  options.scene.seed = scene_seed;
  if (!log_path.empty()) cli::check_output_file(log_path, "--log");
  if (!tilt_sweep.empty()) {
    // The tilted-plane experiment of section V: which controllers converge against the tilt.
    std::printf(
        "tilted plane, start %.0f,%.0f,%.0f mm %.0f,%.0f,%.0f deg, noise %.2f px, dropout %.2f, %d iterations\n",
        1000 * options.start[0], 1000 * options.start[1], 1000 * options.start[2], options.start[3] / kDeg,
        options.start[4] / kDeg, options.start[5] / kDeg, options.noise.pixel, options.noise.dropout,
        options.max_iterations);
    std::printf("%-10s", "tilt_deg");
    for (double t : tilt_sweep) std::printf(" %8.1f", t);
    std::printf("\n");
    for (int variant = 0; variant < 5; ++variant) {
      const servo::ControllerKind kind =
          variant == 0 ? servo::ControllerKind::kJacobian : static_cast<servo::ControllerKind>(variant - 1);
      const bool paper = variant == 0;
      std::printf("%-10s", paper ? "jac-paper" : servo::controller_name(kind));
      for (double t : tilt_sweep) {
        synth::SyntheticRunOptions o = options;
        o.controller.kind = kind;
        o.controller.jacobian_model = paper ? servo::JacobianModel::kPaper : servo::JacobianModel::kExact;
        o.scene.tilt = t * kDeg;
        const synth::SyntheticResult r = synth::run_synthetic_servo(o);
        if (r.converged)
          std::printf(" %8d", r.iterations_to_tolerance);
        else
          std::printf(" %8s", "no");
      }
      std::printf("\n");
    }
    std::printf(
        "(entries: iterations to 1 mm / 0.5 deg; 'no': not within 1 mm / 0.5 deg at the end;\n"
        " jac-paper: the jacobian controller inverting the matrix as printed in section IV)\n");
    return 0;
  }
  if (controller_text.empty())
    throw cli::UsageError(cli::kBadInput, "--controller is required (see 'siftservo synth --help')");
  const auto kind = servo::parse_controller(controller_text);
  options.controller.kind = *kind;
  options.scene.tilt = tilt_deg * kDeg;

  std::ostream& progress_out = json ? std::cerr : std::cout;
  auto progress = [&](const synth::SyntheticIteration& it) {
    if (quiet) return;
    char line[256];
    std::snprintf(line, sizeof line,
                  "iter %3d  features %3d  task [mm] %7.2f %7.2f %7.2f  [deg] %7.2f %7.2f %7.2f  %s\n", it.iteration,
                  it.diagnostics.used, it.task.x_mm, it.task.y_mm, it.task.z_mm, it.task.alpha_deg, it.task.beta_deg,
                  it.task.gamma_deg, it.diagnostics.status_text().c_str());
    progress_out << line;
  };
  const synth::SyntheticResult r = synth::run_synthetic_servo(options, progress);

  if (!log_path.empty()) {
    errno = 0;
    std::ofstream log(log_path);
    if (!log)
      throw cli::UsageError(cli::kOutputError,
                            log_path + ": cannot write the log file" +
                                (errno != 0 ? std::string(": ") + std::strerror(errno) : std::string()));
    // Units in the column names (docs/outputs.md, "synth --log"); numbers at full precision.
    auto num = [](double v) {
      if (!std::isfinite(v)) return std::string();
      char buffer[64];
      const auto end = std::to_chars(buffer, buffer + sizeof buffer, v).ptr;
      return std::string(buffer, end);
    };
    log << "iteration,features_used,true_task_x_mm,true_task_y_mm,true_task_z_mm,true_task_alpha_deg,"
           "true_task_beta_deg,true_task_gamma_deg,e_x_px,e_y_px,e_z_px,e_alpha_px2,e_beta_px2,e_gamma_rad,"
           "twist_x_m,twist_y_m,twist_z_m,twist_alpha_rad,twist_beta_rad,twist_gamma_rad,condition,status\n";
    for (const auto& it : r.log) {
      log << it.iteration << ',' << it.diagnostics.used << ',' << num(it.task.x_mm) << ',' << num(it.task.y_mm) << ','
          << num(it.task.z_mm) << ',' << num(it.task.alpha_deg) << ',' << num(it.task.beta_deg) << ','
          << num(it.task.gamma_deg);
      for (int k = 0; k < 6; ++k) log << ',' << num(it.diagnostics.feature_error(k));
      for (int k = 0; k < 6; ++k) log << ',' << num(it.twist.value(k));
      log << ',' << num(it.diagnostics.condition_number) << ',' << '"' << it.diagnostics.status_text() << '"' << '\n';
    }
    // The stream's state after the last byte reached the file (a full disk shows only here).
    errno = 0;
    log.flush();
    const int flush_error = errno;
    log.close();
    if (log.fail()) {
      const int error = flush_error != 0 ? flush_error : errno;
      throw cli::UsageError(cli::kOutputError,
                            log_path + ": cannot write the log file" +
                                (error != 0 ? std::string(": ") + std::strerror(error) : std::string()));
    }
  }

  if (json) {
    nlohmann::ordered_json j;
    j["tool_version"] = tool_version();
    j["git_revision"] = git_revision();
    j["controller"] = servo::controller_name(*kind);
    j["converged"] = r.converged;
    j["iterations"] = r.iterations;
    j["iterations_to_tolerance"] = r.iterations_to_tolerance;
    j["final_task_error"] = task_json(r.final_error);
    j["min_features_used"] = r.min_features_used;
    j["path_length_mm"] = r.path_length_mm;
    j["straight_line_mm"] = r.straight_line_mm;
    j["noise_px"] = options.noise.pixel;
    j["dropout"] = options.noise.dropout;
    j["tilt_deg"] = tilt_deg;
    j["failure"] = r.failure.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(r.failure);
    std::cout << j.dump(2) << "\n";
  } else {
    const auto& e = r.final_error;
    if (!table_only) {
      std::cout << "\ncontroller  noise  dropout  converged  iters  iters<1mm/0.5deg   x_mm     y_mm     z_mm  "
                   "alpha_deg beta_deg gamma_deg  min_feat  path/straight\n";
    }
    char row[320];
    std::snprintf(row, sizeof row,
                  "%-10s  %5.2f  %7.2f  %-9s  %5d  %16d  %7.4f  %7.4f  %7.4f  %8.4f %8.4f %9.4f  %8d  %13.2f\n",
                  servo::controller_name(*kind), options.noise.pixel, options.noise.dropout, r.converged ? "yes" : "no",
                  r.iterations, r.iterations_to_tolerance, e.x_mm, e.y_mm, e.z_mm, e.alpha_deg, e.beta_deg, e.gamma_deg,
                  r.min_features_used, r.straight_line_mm > 0.0 ? r.path_length_mm / r.straight_line_mm : 0.0);
    std::cout << row;
    if (!r.failure.empty() && !table_only) std::cout << "failure: " << r.failure << "\n";
  }
  return r.converged ? 0 : 1;
}

}  // namespace siftservo::app
