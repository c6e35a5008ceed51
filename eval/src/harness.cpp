#include "harness.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <mutex>
#include <opencv2/core/utility.hpp>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "siftservo/servo/geometry.hpp"
#include "stats.hpp"
#include "visp_baseline.hpp"

namespace siftservo::eval {

// ---- Jobs ------------------------------------------------------------------------------------

void parallel_for(int n, const RunContext& ctx, const RigOptions& rig_options,
                  const std::function<void(int, Rig&)>& fn) {
  std::atomic<int> next{0};
  std::atomic<int> done{0};
  std::mutex print;
  const auto start = std::chrono::steady_clock::now();
  auto worker = [&]() {
    cv::setNumThreads(1);
    sim::EglRenderer renderer;
    Rig rig(rig_options, renderer);
    for (int i = next++; i < n; i = next++) {
      fn(i, rig);
      const int d = ++done;
      if (ctx.progress && (d % 10 == 0 || d == n)) {
        std::lock_guard<std::mutex> lock(print);
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::fprintf(stderr, "  %s: %d of %d done (%d %%), %.0f s so far, about %.0f s left\n",
                     ctx.progress_label.c_str(), d, n, 100 * d / n, s, s / d * (n - d));
      }
    }
  };
  const int jobs = std::max(1, std::min(ctx.jobs, n));
  if (jobs == 1) {
    worker();
    return;
  }
  std::vector<std::thread> threads;
  for (int j = 0; j < jobs; ++j) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
}

// ---- Parameters ------------------------------------------------------------------------------

Params load_params(const std::filesystem::path& file, bool quick) {
  Params p;
  YAML::Node root;
  try {
    root = YAML::LoadFile(file.string());
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(file.string() + ": " + e.what());
  }
  auto apply = [&](const YAML::Node& n) {
    auto get = [&](const char* key, auto& value) {
      if (n[key]) value = n[key].as<std::remove_reference_t<decltype(value)>>();
    };
    if (n["rig"]) {
      const YAML::Node r = n["rig"];
      if (r["asset"]) p.rig.asset = r["asset"].as<std::string>();
      if (r["width"]) p.rig.width = r["width"].as<int>();
      if (r["height"]) p.rig.height = r["height"].as<int>();
      if (r["focal"]) p.rig.focal = r["focal"].as<double>();
      if (r["z_ref_mm"]) p.rig.z_ref = r["z_ref_mm"].as<double>() / 1000.0;
      if (r["noise_sigma"]) p.rig.noise_sigma = r["noise_sigma"].as<double>();
      if (r["pixel_samples"]) p.rig.pixel_samples = r["pixel_samples"].as<int>();
      if (r["verification_views"]) p.rig.verification_views = r["verification_views"].as<int>();
    }
    get("gain", p.gain);
    get("iterations", p.iterations);
    get("gamma_steps", p.gamma_steps);
    get("table1_tilts_deg", p.table1_tilts_deg);
    get("table1_rolls", p.table1_rolls);
    get("distances_mm", p.distances_mm);
    get("depth_tilts_deg", p.depth_tilts_deg);
    get("tilt_sweep_deg", p.tilt_sweep_deg);
    get("domain_starts", p.domain_starts);
    get("domain_translation_mm", p.domain_translation_mm);
    get("domain_tilt_deg", p.domain_tilt_deg);
    get("domain_roll_deg", p.domain_roll_deg);
    get("hemisphere_starts", p.hemisphere_starts);
    get("hemisphere_max_tilt_deg", p.hemisphere_max_tilt_deg);
    get("hemisphere_min_distance", p.hemisphere_min_distance);
    get("hemisphere_max_distance", p.hemisphere_max_distance);
    get("hidden_shares", p.hidden_shares);
    get("total_occlusion_lengths", p.total_occlusion_lengths);
    get("compute_frames", p.compute_frames);
    get("pipeline_domain_starts", p.pipeline_domain_starts);
    get("matching_frames", p.matching_frames);
    get("matching_hidden_shares", p.matching_hidden_shares);
    get("object_starts", p.object_starts);
    get("roll_step_deg", p.roll_step_deg);
    get("moving_speeds_mm_s", p.moving_speeds_mm_s);
    get("moving_starts", p.moving_starts);
    get("clutter_trays", p.clutter_trays);
    get("clutter_min_objects", p.clutter_min_objects);
    get("clutter_max_objects", p.clutter_max_objects);
    get("seed", p.seed);
  };
  try {
    apply(root);
    if (quick && root["quick"]) apply(root["quick"]);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(file.string() + ": " + e.what());
  }
  if (p.roll_step_deg < 1 || p.roll_step_deg > 180 || 180 % p.roll_step_deg != 0)
    throw std::runtime_error(file.string() + ": roll_step_deg: expected a divisor of 180 (1 ... 180), got " +
                             std::to_string(p.roll_step_deg));
  if (p.rig.pixel_samples < 1 || p.rig.pixel_samples > siftservo::sim::kMaxPixelSamples)
    throw std::runtime_error(file.string() + ": rig.pixel_samples: expected 1 ... " +
                             std::to_string(siftservo::sim::kMaxPixelSamples) + ", got " +
                             std::to_string(p.rig.pixel_samples));
  p.rig.seed = p.seed;
  return p;
}

// ---- Text, CSV and Markdown ------------------------------------------------------------------

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::ofstream open_csv(const std::filesystem::path& file, const std::string& header) {
  std::filesystem::create_directories(file.parent_path());
  std::ofstream out(file);
  if (!out) throw std::runtime_error("cannot write " + file.string());
  out << header << "\n";
  out.precision(kCsvPrecision);
  return out;
}

std::string csv_number(double v) {
  std::ostringstream s;
  s.precision(kCsvPrecision);
  s << v;
  return s.str();
}

std::string header_cells(const std::vector<std::string>& names) {
  std::string cells;
  for (const auto& n : names) cells += " " + n + " |";
  return cells;
}

std::string separators(std::size_t n) {
  std::string cells;
  for (std::size_t k = 0; k < n; ++k) cells += "---|";
  return cells;
}

std::string error_cell(const EpisodeResult& r) {
  return r.success
             ? fmt("%.2f", r.final_error.max_translation_mm()) + " / " + fmt("%.2f", r.final_error.max_rotation_deg())
             : std::string("fail");
}

// ---- Start poses shared by several parts -----------------------------------------------------

Eigen::Isometry3d orbit(double z_ref, double d, double tilt, double roll) {
  Eigen::Isometry3d X_RF = Eigen::Isometry3d::Identity();  // face centre in the reference camera
  X_RF.translation() = Eigen::Vector3d(0, 0, z_ref);
  Eigen::Isometry3d X_FC = Eigen::Isometry3d::Identity();
  X_FC.linear() = servo::rotation_x(tilt) * servo::rotation_z(roll);
  X_FC.translation() = servo::rotation_x(tilt) * Eigen::Vector3d(0, 0, -d);
  return X_RF * X_FC;
}

void domain_start(const Params& p, int i, double out[6]) {
  std::mt19937_64 rng(p.seed * 7919ULL + static_cast<std::uint64_t>(i));
  auto u = [&rng](double lo, double hi) {
    return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0));
  };
  const double t = p.domain_translation_mm / 1000.0;
  out[0] = u(-t, t);
  out[1] = u(-t, t);
  out[2] = u(std::max(-t, -0.06), t);
  out[3] = u(-p.domain_tilt_deg, p.domain_tilt_deg) * kDeg;
  out[4] = u(-p.domain_tilt_deg, p.domain_tilt_deg) * kDeg;
  out[5] = u(-p.domain_roll_deg, p.domain_roll_deg) * kDeg;
}

// ---- The rows of the sweeps (domain, hemisphere) ---------------------------------------------

double SweepRow::max_mm() const { return std::max({std::abs(x_mm), std::abs(y_mm), std::abs(z_mm)}); }

double SweepRow::max_deg() const { return std::max({std::abs(alpha_deg), std::abs(beta_deg), std::abs(gamma_deg)}); }

std::string sweep_csv_header() {
  std::string header;
  for (const char* column : kSweepColumns) {
    if (!header.empty()) header += ',';
    header += column;
  }
  return header;
}

SweepRow sweep_row(int start, const std::string& controller, const double pose[6], const EpisodeResult& r) {
  const auto& e = r.final_error;
  SweepRow row;
  row.start = start;
  row.controller = controller;
  row.dx_mm = 1000.0 * pose[0];
  row.dy_mm = 1000.0 * pose[1];
  row.dz_mm = 1000.0 * pose[2];
  row.da_deg = pose[3] / kDeg;
  row.db_deg = pose[4] / kDeg;
  row.dg_deg = pose[5] / kDeg;
  row.success = r.success;
  row.iterations = r.iterations;
  row.iterations_to_tolerance = r.iterations_to_tolerance;
  row.x_mm = e.x_mm;
  row.y_mm = e.y_mm;
  row.z_mm = e.z_mm;
  row.alpha_deg = e.alpha_deg;
  row.beta_deg = e.beta_deg;
  row.gamma_deg = e.gamma_deg;
  row.path_mm = r.path_length_mm;
  row.straight_mm = r.straight_line_mm;
  row.min_matched = r.min_matched;
  row.failure = r.failure;
  row.failure_class = r.failure_class;
  row.start_matched = r.start_matched;
  return row;
}

void write_sweep_row(std::ostream& csv, const SweepRow& row) {
  csv << row.start << ',' << row.controller << ',' << row.dx_mm << ',' << row.dy_mm << ',' << row.dz_mm << ','
      << row.da_deg << ',' << row.db_deg << ',' << row.dg_deg << ',' << row.success << ',' << row.iterations << ','
      << row.iterations_to_tolerance << ',' << row.x_mm << ',' << row.y_mm << ',' << row.z_mm << ',' << row.alpha_deg
      << ',' << row.beta_deg << ',' << row.gamma_deg << ',' << row.path_mm << ',' << row.straight_mm << ','
      << row.min_matched << ",\"" << row.failure << "\"," << row.failure_class << ',' << row.start_matched;
  for (const std::string& cell : row.extra) csv << ',' << cell;
  csv << "\n";
}

std::optional<SweepRow> parse_sweep_row(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string c;
  while (std::getline(ss, c, ',')) cells.push_back(c);
  if (cells.size() < kSweepColumnsRequired) return std::nullopt;
  // The cells in the order of kSweepColumns.
  std::size_t k = 0;
  const auto text = [&cells, &k]() -> const std::string& { return cells[k++]; };
  const auto integer = [&text]() { return std::stoi(text()); };
  const auto number = [&text]() { return std::stod(text()); };
  SweepRow r;
  r.start = integer();
  r.controller = text();
  r.dx_mm = number();
  r.dy_mm = number();
  r.dz_mm = number();
  r.da_deg = number();
  r.db_deg = number();
  r.dg_deg = number();
  r.success = text() == "1";
  r.iterations = integer();
  r.iterations_to_tolerance = integer();
  r.x_mm = number();
  r.y_mm = number();
  r.z_mm = number();
  r.alpha_deg = number();
  r.beta_deg = number();
  r.gamma_deg = number();
  r.path_mm = number();
  r.straight_mm = number();
  r.min_matched = integer();
  r.failure = text();
  if (r.failure.size() >= 2 && r.failure.front() == '"' && r.failure.back() == '"')
    r.failure = r.failure.substr(1, r.failure.size() - 2);
  if (cells.size() >= kSweepColumns.size()) {
    r.failure_class = text();
    r.start_matched = integer();
    r.extra.assign(cells.begin() + static_cast<std::ptrdiff_t>(k), cells.end());
  }
  return r;
}

std::string shard_file_name(const RunContext& ctx, const std::string& prefix) {
  return prefix + "-shard-" + std::to_string(ctx.shard) + "-of-" + std::to_string(ctx.shards) + ".csv";
}

namespace {

// The shard files `prefix`-shard-I-of-N.csv of one split in ctx.out: `split` when given, otherwise
// the only split present. Throws naming the files when splits are mixed or a shard is missing.
std::set<std::string> shard_files(const RunContext& ctx, const std::string& prefix, std::optional<int> split) {
  std::map<int, std::map<int, std::string>> splits;  // N -> I -> file
  const std::string pattern = prefix + "-shard-%d-of-%d.%4s";
  for (const auto& entry : std::filesystem::directory_iterator(ctx.out)) {
    const std::string name = entry.path().filename().string();
    int shard = -1;
    int count = -1;
    char tail[8] = {};
    if (name.rfind(prefix + "-shard-", 0) == 0 &&
        std::sscanf(name.c_str(), pattern.c_str(), &shard, &count, tail) == 3 && std::string(tail) == "csv" &&
        count >= 1 && shard >= 0 && shard < count)
      splits[count][shard] = entry.path().string();
  }
  auto list = [&splits]() {
    std::string text;
    for (const auto& [count, shards] : splits)
      for (const auto& [shard, file] : shards) text += (text.empty() ? "" : ", ") + file;
    return text;
  };
  if (!split) {
    if (splits.empty())
      throw std::runtime_error("merge: no " + prefix + "-shard-I-of-N.csv files in " + ctx.out.string());
    if (splits.size() > 1)
      throw std::runtime_error("merge: shard files of different splits in " + ctx.out.string() + " (" + list() +
                               "): remove the stale ones");
    split = splits.begin()->first;
  }
  const auto chosen = splits.find(*split);
  for (int i = 0; i < *split; ++i)
    if (chosen == splits.end() || !chosen->second.contains(i))
      throw std::runtime_error("merge: " + ctx.out.string() + " lacks " + prefix + "-shard-" + std::to_string(i) +
                               "-of-" + std::to_string(*split) + ".csv");
  std::set<std::string> files;
  for (const auto& [shard, file] : chosen->second) files.insert(file);
  return files;
}

}  // namespace

std::vector<SweepRow> read_sweep_rows(const RunContext& ctx, const std::string& prefix, std::optional<int> split) {
  std::vector<SweepRow> rows;
  for (const auto& f : shard_files(ctx, prefix, split)) {
    std::ifstream in(f);
    std::string line;
    std::getline(in, line);  // the header
    while (std::getline(in, line))
      if (std::optional<SweepRow> r = parse_sweep_row(line)) rows.push_back(std::move(*r));
  }
  return rows;
}

std::string sweep_table(const std::vector<SweepRow>& rows) {
  std::ostringstream md;
  md << "| controller | runs | success rate | in view at the start | blind starts | iterations median | iterations p90 "
        "| "
        "final error median [mm / deg] | path / straight median | failures: lost from view / too few features / "
        "not found / stall / timeout / diverged |\n|---|---|---|---|---|---|---|---|---|---|\n";
  const std::vector<std::string> order{"staged", "jacobian", "decoupled", "weighted", "point", "visp", "visp_pbvs"};
  const std::vector<std::string> classes{"lost from view", "too few features", "not found",
                                         "stall",          "timeout",          "diverged"};
  for (const auto& name : order) {
    std::vector<double> it, mm, deg, ratio;
    int n = 0, ok = 0, blind = 0, blind_ok = 0, seen = 0, seen_ok = 0;
    std::map<std::string, int> failures;
    for (const SweepRow& r : rows) {
      if (r.controller != name) continue;
      ++n;
      if (r.start_matched == 0) {
        ++blind;
        blind_ok += r.success ? 1 : 0;
      } else if (r.start_matched > 0) {
        ++seen;
        seen_ok += r.success ? 1 : 0;
      }
      if (!r.success) {
        ++failures[r.failure_class];
        continue;
      }
      ++ok;
      it.push_back(r.iterations_to_tolerance);
      mm.push_back(r.max_mm());
      deg.push_back(r.max_deg());
      if (r.straight_mm > 0) ratio.push_back(r.path_mm / r.straight_mm);
    }
    if (n == 0) continue;
    auto share = [](int a, int b) { return b > 0 ? std::to_string(a) + " / " + std::to_string(b) : std::string("-"); };
    const std::string label =
        name == "visp" ? " (ViSP " + visp_version() + " vpServo + vpFeaturePoint)"
        : name == "visp_pbvs"
            ? " (ViSP " + visp_version() + " vpServo + vpFeatureTranslation, vpFeatureThetaU from vpHomography)"
            : std::string();
    md << "| " << name << label << " | " << n << " | " << fmt("%.1f", 100.0 * ok / n) << " % | " << share(seen_ok, seen)
       << " | " << share(blind_ok, blind) << " | " << fmt("%.0f", percentile(it, 50)) << " | "
       << fmt("%.0f", percentile(it, 90)) << " | " << fmt("%.2f", percentile(mm, 50)) << " / "
       << fmt("%.2f", percentile(deg, 50)) << " | " << fmt("%.2f", percentile(ratio, 50)) << " | ";
    for (std::size_t k = 0; k < classes.size(); ++k) md << (k ? " / " : "") << failures[classes[k]];
    md << " |\n";
  }
  return md.str();
}

}  // namespace siftservo::eval
