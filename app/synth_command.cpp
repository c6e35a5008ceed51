// `siftservo synth`: the servo loop on the synthetic planar scene.
#include "json_writer.hpp"

#include "siftservo/synth/synthetic_servo.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace siftservo::app {

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

const char* kHelp =
    "usage: siftservo synth --controller {staged,jacobian,decoupled,weighted,point} [options]\n"
    "  --noise PX          Gaussian pixel noise on u, v (orientation noise PX/sigma rad, scale noise PX px)\n"
    "  --dropout P         probability that a matched feature is lost in a step (0..1)\n"
    "  --start dx,dy,dz,da,db,dg   start displacement in mm and deg (task frame, dz > 0 = farther);\n"
    "                      default the paper's -50,-60,50,23,0,-60\n"
    "  --tilt DEG          tilt of the object plane to the reference image plane (default 0)\n"
    "  --gain G            gain of every axis (default 0.25)\n"
    "  --point-jacobian {current,desired,mean}   interaction matrix of the point controller (mean)\n"
"  --jacobian-model {exact,paper}   matrix inverted by the jacobian controller (exact)\n"
    "  --iterations N      iterations to run (default 400)\n"
    "  --seed S            noise and dropout seed (default 1); --scene-seed S: the scene's points\n"
    "  --json              print one JSON object instead of the table\n"
    "  --log FILE          write one CSV row per iteration\n"
    "  --quiet             no progress lines;  --table-only: only the final table row\n"
    "  --tilt-sweep DEGS   the tilted-plane experiment: every controller at each tilt in the\n"
    "                      comma-separated list; prints iterations to 1 mm / 0.5 deg or 'no'\n";

double parse_number(const std::string& flag, const std::string& text) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(v))
    throw std::invalid_argument(flag + ": expected a finite number, got '" + text + "'");
  return v;
}

std::vector<double> parse_list(const std::string& flag, const std::string& text, std::size_t count) {
  std::vector<double> values;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) values.push_back(parse_number(flag, item));
  if (values.size() != count)
    throw std::invalid_argument(flag + ": expected " + std::to_string(count) + " comma-separated numbers, got '" +
                                text + "'");
  return values;
}

void write_task(JsonWriter& j, const synth::TaskError& e) {
  j.begin_object();
  j.key("x_mm").value(e.x_mm).key("y_mm").value(e.y_mm).key("z_mm").value(e.z_mm);
  j.key("alpha_deg").value(e.alpha_deg).key("beta_deg").value(e.beta_deg).key("gamma_deg").value(e.gamma_deg);
  j.end_object();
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
  std::vector<double> tilt_sweep;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + ": missing value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << kHelp;
      return 0;
    } else if (a == "--controller") {
      controller_text = next();
    } else if (a == "--noise") {
      options.noise.pixel = parse_number(a, next());
      if (options.noise.pixel < 0.0) throw std::invalid_argument("--noise: must be >= 0");
    } else if (a == "--dropout") {
      options.noise.dropout = parse_number(a, next());
      if (options.noise.dropout < 0.0 || options.noise.dropout >= 1.0)
        throw std::invalid_argument("--dropout: must be in [0, 1)");
    } else if (a == "--start") {
      const auto s = parse_list(a, next(), 6);
      for (int k = 0; k < 3; ++k) options.start[k] = s[static_cast<std::size_t>(k)] / 1000.0;
      for (int k = 3; k < 6; ++k) options.start[k] = s[static_cast<std::size_t>(k)] * kDeg;
    } else if (a == "--tilt") {
      tilt_deg = parse_number(a, next());
    } else if (a == "--tilt-sweep") {
      const std::string list = next();
      const auto count = static_cast<std::size_t>(std::count(list.begin(), list.end(), ',') + 1);
      tilt_sweep = parse_list(a, list, count);
    } else if (a == "--gain") {
      const double g = parse_number(a, next());
      if (g <= 0.0 || g > 1.0) throw std::invalid_argument("--gain: must be in (0, 1]");
      options.controller.gains.setConstant(g);
    } else if (a == "--point-jacobian") {
      const std::string p = next();
      if (p == "current") options.controller.point_jacobian = servo::PointJacobian::kCurrent;
      else if (p == "desired") options.controller.point_jacobian = servo::PointJacobian::kDesired;
      else if (p == "mean") options.controller.point_jacobian = servo::PointJacobian::kMean;
      else throw std::invalid_argument("--point-jacobian: expected current, desired or mean, got '" + p + "'");
    } else if (a == "--jacobian-model") {
      const std::string p = next();
      if (p == "exact") options.controller.jacobian_model = servo::JacobianModel::kExact;
      else if (p == "paper") options.controller.jacobian_model = servo::JacobianModel::kPaper;
      else throw std::invalid_argument("--jacobian-model: expected exact or paper, got '" + p + "'");
    } else if (a == "--iterations") {
      options.max_iterations = static_cast<int>(parse_number(a, next()));
      if (options.max_iterations < 1) throw std::invalid_argument("--iterations: must be >= 1");
    } else if (a == "--seed") {
      options.seed = static_cast<std::uint64_t>(parse_number(a, next()));
    } else if (a == "--scene-seed") {
      options.scene.seed = static_cast<std::uint64_t>(parse_number(a, next()));
    } else if (a == "--json") {
      json = true;
    } else if (a == "--log") {
      log_path = next();
    } else if (a == "--quiet") {
      quiet = true;
    } else if (a == "--table-only") {
      table_only = true;
      quiet = true;
    } else {
      throw std::invalid_argument("unknown option '" + a + "' (see --help)");
    }
  }
  if (!tilt_sweep.empty()) {
    // The tilted-plane experiment of section V: which controllers converge against the tilt.
    std::printf("tilted plane, start %.0f,%.0f,%.0f mm %.0f,%.0f,%.0f deg, noise %.2f px, dropout %.2f, %d iterations\n",
                1000 * options.start[0], 1000 * options.start[1], 1000 * options.start[2], options.start[3] / kDeg,
                options.start[4] / kDeg, options.start[5] / kDeg, options.noise.pixel, options.noise.dropout,
                options.max_iterations);
    std::printf("%-10s", "tilt_deg");
    for (double t : tilt_sweep) std::printf(" %8.1f", t);
    std::printf("\n");
    for (int variant = 0; variant < 5; ++variant) {
      const servo::ControllerKind kind = variant == 0 ? servo::ControllerKind::kJacobian
                                         : static_cast<servo::ControllerKind>(variant - 1);
      const bool paper = variant == 0;
      std::printf("%-10s", paper ? "jac-paper" : servo::controller_name(kind));
      for (double t : tilt_sweep) {
        synth::SyntheticRunOptions o = options;
        o.controller.kind = kind;
        o.controller.jacobian_model = paper ? servo::JacobianModel::kPaper : servo::JacobianModel::kExact;
        o.scene.tilt = t * kDeg;
        const synth::SyntheticResult r = synth::run_synthetic_servo(o);
        if (r.converged) std::printf(" %8d", r.iterations_to_tolerance);
        else std::printf(" %8s", "no");
      }
      std::printf("\n");
    }
    std::printf("(entries: iterations to 1 mm / 0.5 deg; 'no': not within 1 mm / 0.5 deg at the end;\n"
                " jac-paper: the jacobian controller inverting the matrix as printed in section IV)\n");
    return 0;
  }
  if (controller_text.empty()) throw std::invalid_argument("--controller is required (see --help)");
  const auto kind = servo::parse_controller(controller_text);
  if (!kind)
    throw std::invalid_argument("--controller: expected staged, jacobian, decoupled, weighted or point, got '" +
                                controller_text + "'");
  options.controller.kind = *kind;
  options.scene.tilt = tilt_deg * kDeg;

  std::ostream& progress_out = json ? std::cerr : std::cout;
  auto progress = [&](const synth::SyntheticIteration& it) {
    if (quiet) return;
    char line[256];
    std::snprintf(line, sizeof line,
                  "iter %3d  features %3d  task [mm] %7.2f %7.2f %7.2f  [deg] %7.2f %7.2f %7.2f  %s\n",
                  it.iteration, it.diagnostics.used, it.task.x_mm, it.task.y_mm, it.task.z_mm, it.task.alpha_deg,
                  it.task.beta_deg, it.task.gamma_deg, it.diagnostics.status.c_str());
    progress_out << line;
  };
  const synth::SyntheticResult r = synth::run_synthetic_servo(options, progress);

  if (!log_path.empty()) {
    std::ofstream log(log_path);
    if (!log) throw std::runtime_error("cannot write log file '" + log_path + "'");
    log << "iteration,features_used,x_mm,y_mm,z_mm,alpha_deg,beta_deg,gamma_deg,e_x,e_y,e_z,e_alpha,e_beta,e_gamma,"
           "T_x,T_y,T_z,w_alpha,w_beta,w_gamma,condition,status\n";
    for (const auto& it : r.log) {
      log << it.iteration << ',' << it.diagnostics.used << ',' << it.task.x_mm << ',' << it.task.y_mm << ','
          << it.task.z_mm << ',' << it.task.alpha_deg << ',' << it.task.beta_deg << ',' << it.task.gamma_deg;
      for (int k = 0; k < 6; ++k) log << ',' << it.diagnostics.feature_error(k);
      for (int k = 0; k < 6; ++k) log << ',' << it.twist.value(k);
      log << ',' << it.diagnostics.condition_number << ',' << '"' << it.diagnostics.status << '"' << '\n';
    }
  }

  if (json) {
    JsonWriter j(std::cout);
    j.begin_object();
    j.key("controller").value(std::string(servo::controller_name(*kind)));
    j.key("converged").value(r.converged);
    j.key("iterations").value(r.iterations);
    j.key("iterations_to_tolerance").value(r.iterations_to_tolerance);
    j.key("final_task_error");
    write_task(j, r.final_error);
    j.key("min_features_used").value(r.min_features_used);
    j.key("path_length_mm").value(r.path_length_mm).key("straight_line_mm").value(r.straight_line_mm);
    j.key("noise_px").value(options.noise.pixel).key("dropout").value(options.noise.dropout);
    j.key("tilt_deg").value(tilt_deg);
    j.key("failure").text_or_null(r.failure);
    j.end_object();
    std::cout << "\n";
  } else {
    const auto& e = r.final_error;
    if (!table_only) {
      std::cout << "\ncontroller  noise  dropout  converged  iters  iters<1mm/0.5deg   x_mm     y_mm     z_mm  "
                   "alpha_deg beta_deg gamma_deg  min_feat  path/straight\n";
    }
    char row[320];
    std::snprintf(row, sizeof row, "%-10s  %5.2f  %7.2f  %-9s  %5d  %16d  %7.4f  %7.4f  %7.4f  %8.4f %8.4f %9.4f  %8d  %13.2f\n",
                  servo::controller_name(*kind), options.noise.pixel, options.noise.dropout,
                  r.converged ? "yes" : "no", r.iterations, r.iterations_to_tolerance, e.x_mm, e.y_mm, e.z_mm,
                  e.alpha_deg, e.beta_deg, e.gamma_deg, r.min_features_used,
                  r.straight_line_mm > 0.0 ? r.path_length_mm / r.straight_line_mm : 0.0);
    std::cout << row;
    if (!r.failure.empty() && !table_only) std::cout << "failure: " << r.failure << "\n";
  }
  return r.converged ? 0 : 1;
}

}  // namespace siftservo::app
