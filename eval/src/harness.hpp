// The harness of the evaluation parts (part_*.cpp): the worker pool that runs a part's renders and
// episodes, the controllers the parts build, the CSV and Markdown helpers, the start poses shared by
// several parts, and the rows of the sharded sweeps (domain, hemisphere) with their shard files.
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "experiments.hpp"
#include "rig.hpp"

namespace siftservo::eval {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kDeg = kPi / 180.0;

// ---- Jobs ------------------------------------------------------------------------------------

/// Runs fn(index, rig) for index in [0, n) over ctx.jobs threads; each thread owns a renderer and a
/// rig (renderers are not thread-safe). Results must be stored by index: the order of work is free.
/// Prints progress lines (ctx.progress_label) to stderr when ctx.progress is set.
void parallel_for(int n, const RunContext& ctx, const RigOptions& rig_options,
                  const std::function<void(int, Rig&)>& fn);

// ---- Controllers (controllers.cpp) -----------------------------------------------------------

/// The library's controller `name` (servo::parse_controller; unknown: point) with every gain p.gain.
servo::ControllerOptions controller_options(const Params& p, const std::string& name);
/// The twist source `name`: one of the library's controllers, or the ViSP baselines "visp" and
/// "visp_pbvs".
TwistFunction make_controller(const Rig& rig, const Params& p, const std::string& name);
/// The controllers of the domain, hemisphere and roll parts, in table order (the ViSP baselines
/// where built), restricted to ctx.controllers when that is not empty.
std::vector<std::string> sweep_controllers(const RunContext& ctx);

// ---- Text, CSV and Markdown ------------------------------------------------------------------

/// One number through printf's format f (e.g. "%.2f").
std::string fmt(const char* f, double v);
/// Significant digits of the numbers in the CSV files (open_csv, csv_number).
inline constexpr int kCsvPrecision = 9;
/// Creates the file's folder and the file, writes the header line; numbers at kCsvPrecision digits.
/// Throws std::runtime_error when the file cannot be written.
std::ofstream open_csv(const std::filesystem::path& file, const std::string& header);
/// A number as a stream from open_csv writes it.
std::string csv_number(double v);
/// Markdown table pieces: " a | b |" for the column names, "---|" for each of n columns.
std::string header_cells(const std::vector<std::string>& names);
std::string separators(std::size_t n);
/// A servo run's table entry: final max error "mm / deg", or "fail".
std::string error_cell(const EpisodeResult& r);

// ---- Start poses shared by several parts -----------------------------------------------------

/// Camera on the reference view sphere: orbit about the face centre by `tilt` about the reference
/// camera x axis (the face tilts by `tilt` to the image plane), at distance d, rolled by `roll`.
Eigen::Isometry3d orbit(double z_ref, double d, double tilt, double roll);
/// Seeded random start `i` of the convergence domain (m, rad, as EpisodeOptions::start):
/// translation within +-T per axis (dz >= -60 mm so the camera stays in front of the object), tilt
/// within +-A about x and y, roll within +-R.
void domain_start(const Params& p, int i, double out[6]);

// ---- The rows of the sweeps (domain, hemisphere) ---------------------------------------------

// clang-format off
/// The columns of a sweep row, in file order. Files of older runs end after "failure".
inline constexpr std::array<const char*, 23> kSweepColumns{
    "start", "controller",
    "dx_mm", "dy_mm", "dz_mm", "da_deg", "db_deg", "dg_deg",  // the start displacement
    "success", "iterations", "iterations_to_tolerance",
    "x_mm", "y_mm", "z_mm", "alpha_deg", "beta_deg", "gamma_deg",  // the final task error
    "path_mm", "straight_mm", "min_matched", "failure",
    "failure_class", "start_matched"};  // not in files of older runs
// clang-format on
/// The columns that every sweep file has (through "failure").
inline constexpr std::size_t kSweepColumnsRequired = 21;

/// One row of a sweep's shard file (domain-shard-I-of-N.csv, hemisphere-shard-I-of-N.csv): the
/// columns of kSweepColumns, then the part's own cells (the hemisphere's start). The parts write
/// their runs with write_sweep_row; the summaries (merge_domain, merge_hemisphere) are made from the
/// rows that parse_sweep_row reads back from the files.
struct SweepRow {
  int start = 0;  ///< the start's number
  std::string controller;
  // The start displacement (zero for the hemisphere, whose start is in `extra`).
  double dx_mm = 0.0, dy_mm = 0.0, dz_mm = 0.0;
  double da_deg = 0.0, db_deg = 0.0, dg_deg = 0.0;
  bool success = false;
  int iterations = 0;
  int iterations_to_tolerance = -1;
  // The final task error.
  double x_mm = 0.0, y_mm = 0.0, z_mm = 0.0;
  double alpha_deg = 0.0, beta_deg = 0.0, gamma_deg = 0.0;
  double path_mm = 0.0;
  double straight_mm = 0.0;
  int min_matched = 0;
  std::string failure;             ///< written quoted
  std::string failure_class;       ///< EpisodeResult::failure_class; empty in files of older runs
  int start_matched = -1;          ///< -1: not recorded (files of older runs)
  std::vector<std::string> extra;  ///< the cells after kSweepColumns, as written

  [[nodiscard]] double max_mm() const;   ///< largest absolute final translation error
  [[nodiscard]] double max_deg() const;  ///< largest absolute final rotation error
};

/// The header line of a sweep file (kSweepColumns).
std::string sweep_csv_header();
/// The row of one run: `pose` is the start displacement in m and rad (as EpisodeOptions::start).
SweepRow sweep_row(int start, const std::string& controller, const double pose[6], const EpisodeResult& r);
/// Writes the row and its newline, numbers at the stream's precision, the extra cells as they are.
void write_sweep_row(std::ostream& csv, const SweepRow& row);
/// Reads a line write_sweep_row wrote (or one of an older run, without failure_class and
/// start_matched); nullopt for a line with fewer than kSweepColumnsRequired cells. Throws
/// std::invalid_argument on a cell that is not a number where a number belongs.
std::optional<SweepRow> parse_sweep_row(const std::string& line);

/// `prefix`-shard-I-of-N.csv for this run's shard.
std::string shard_file_name(const RunContext& ctx, const std::string& prefix);
/// Every row of one split's `prefix`-shard-I-of-N.csv files in ctx.out: `split` when given, otherwise
/// the only split present. Throws std::runtime_error naming the files when splits are mixed or a
/// shard is missing.
std::vector<SweepRow> read_sweep_rows(const RunContext& ctx, const std::string& prefix, std::optional<int> split);
/// The summary table of a sweep: success, iterations, final error, path, the share of blind starts
/// and the failures by class, per controller.
std::string sweep_table(const std::vector<SweepRow>& rows);

}  // namespace siftservo::eval
