// The evaluation experiments of docs/report.md. Each writes its CSV and PNG files into the output
// folder and returns the report section (markdown) that quotes its figures.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "rig.hpp"

namespace siftservo::eval {

struct Params {
  RigOptions rig;
  double gain = 0.25;
  int iterations = 150;
  int gamma_steps = 128;  // Fig. 3: rotations -pi..pi in 2 pi / steps
  std::vector<double> table1_tilts_deg{0, 5, 10, 15, 20, 25, 30};
  int table1_rolls = 32;
  std::vector<double> distances_mm{80, 100, 130, 160, 200, 250, 300};
  std::vector<double> depth_tilts_deg{0, 10, 20, 30};
  std::vector<double> tilt_sweep_deg{0, 10, 20, 30, 40, 50, 60};
  int domain_starts = 200;
  double domain_translation_mm = 100.0;
  double domain_tilt_deg = 45.0;
  double domain_roll_deg = 180.0;
  /// Hemisphere part: starts over the view hemisphere of the face.
  int hemisphere_starts = 100;
  double hemisphere_max_tilt_deg = 70.0;  ///< optical axis from the face normal
  double hemisphere_min_distance = 0.7;   ///< times the reference distance
  double hemisphere_max_distance = 2.5;
  std::vector<double> hidden_shares{0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9};
  std::vector<int> total_occlusion_lengths{0, 5, 10, 20, 30, 40};
  int compute_frames = 30;
  /// Part 9: starts of the convergence domain run through both pipelines.
  int pipeline_domain_starts = 50;
  int matching_frames = 20;  // 10: noisy frames per pose
  std::vector<double> matching_hidden_shares{0.0, 0.5, 0.6, 0.7};
  /// Objects part: seeded starts per object.
  int object_starts = 4;
  /// Part 12: rolls -180 ... 180 deg in steps of this [deg] (a divisor of 180).
  int roll_step_deg = 15;
  /// Moving part: belt speeds [mm/s] and seeded starts per speed and feedforward setting.
  std::vector<double> moving_speeds_mm_s{0, 20, 40, 60};
  int moving_starts = 3;
  /// Clutter part: seeded trays and their object counts.
  int clutter_trays = 20;
  int clutter_min_objects = 6;
  int clutter_max_objects = 10;
  std::uint64_t seed = 1;
};

/// Reads the parameter file (eval/params.yaml); with quick, the `quick:` section overrides.
Params load_params(const std::filesystem::path& file, bool quick);

struct RunContext {
  Params params;
  std::filesystem::path out;  ///< results folder (CSV, PNG)
  int jobs = 1;
  int shard = 0;
  int shards = 1;
  bool progress = true;
  /// What the progress lines count, e.g. "gamma: rendered views" (set per part by main).
  std::string progress_label = "work items";
  /// Controllers of the domain and hemisphere parts (empty: all of them).
  std::vector<std::string> controllers;
};

std::string experiment_gamma(const RunContext& ctx);         // 1 + 2: Fig. 3 and Table I
std::string experiment_scale_depth(const RunContext& ctx);   // 3: Figs. 4 and 5
std::string experiment_trajectories(const RunContext& ctx);  // 4: Figs. 7-10 and final errors
std::string experiment_tilt(const RunContext& ctx);          // 5: tilted reference plane
/// 6 + 8: convergence domain of every controller and the ViSP baseline. With shards, runs only the
/// starts of this shard and writes domain-shard-I-of-N.csv; merge_domain() summarises all shards.
std::string experiment_domain(const RunContext& ctx);
/// 11: starts over the view hemisphere (tilt of the optical axis from the face normal, any
/// azimuth and roll, distance a multiple of the reference's), the face at least partly in view.
std::string experiment_hemisphere(const RunContext& ctx);
/// 12: the roll sweep on rendered frames (-180 ... 180 deg, the face in view), every controller.
std::string experiment_roll(const RunContext& ctx);
/// Summarises the hemisphere-shard-I-of-N.csv files in ctx.out (like merge_domain).
std::string merge_hemisphere(const RunContext& ctx, std::optional<int> split = std::nullopt);
/// Summarises the domain-shard-I-of-N.csv files in ctx.out for one split N: `split` when given
/// (an unsharded run reads only its own 0-of-1 file), otherwise the only split present. Throws
/// std::runtime_error naming the files when splits are mixed (stale files of an earlier run) or a
/// shard of the split is missing.
std::string merge_domain(const RunContext& ctx, std::optional<int> split = std::nullopt);
std::string experiment_occlusion(const RunContext& ctx);  // 7
std::string experiment_compute(const RunContext& ctx);    // 9

/// Mean time of one stage per frame [ms].
struct StageMs {
  double cpu_ms = 0.0;
  double wall_ms = 0.0;
};
/// One pipeline's episode from the paper's start: per-frame stage times and the result.
struct PipelineStages {
  int frames = 0;
  int sift_frames = 0;
  StageMs render, sift, match, track, control, loop;
  bool success = false;
  int iterations = 0;
  double final_mm = 0.0;
  double final_deg = 0.0;
};
/// The full-frame-SIFT pipeline and the fast one (servo::FeatureTracker) at one resolution.
struct PipelineComparison {
  int width = 0;
  int height = 0;
  int model_features = 0;
  PipelineStages full;
  /// The full-frame loop (every frame searched and matched) with SIFT in the predicted region,
  /// from the frame's own resolution (first octave 0), on two threads.
  PipelineStages full_fast;
  PipelineStages full_octave0;  ///< full_fast from the first octave 0 whatever the model's choice
  PipelineStages fast;
  double overhead_over_sift = 0.0;       ///< full frame: (match + moments + control) / SIFT, CPU time
  double overhead_over_fast_sift = 0.0;  ///< full_fast: (match + moments + control) / SIFT, wall time
  double full_frame_speedup = 0.0;       ///< full frame's loop over full_fast's, wall time
  int first_octave = -1;                 ///< full_fast's: the model's choice (servo::choose_first_octave)
  double doubled_octave_share = 0.0;     ///< share of the model's features from the doubled octave
  double loop_speedup = 0.0;             ///< loop time of the full-frame pipeline over the fast one's
};
/// Both pipelines at 320x240 and 640x480 (the rig of `p`, one OpenCV thread).
std::vector<PipelineComparison> compare_pipelines(const Params& p);
/// The comparisons as a JSON list, one object per resolution.
std::string pipeline_json(const std::vector<PipelineComparison>& comparisons);
/// A matched subset of n synthetic features (a planar scene at 640x480, the camera off the
/// reference pose) for timing controller steps.
struct StepFixture {
  std::vector<servo::Keypoint> reference;
  std::vector<servo::Keypoint> current;
  std::vector<servo::Match> matches;
  double z_ref = 0.3;
  double lambda = 600.0;
};
StepFixture step_fixture(int n);
/// Markdown: the point controller's step against ViSP's vpServo for the same points.
std::string visp_step_comparison();
std::string experiment_matching(const RunContext& ctx);  // 10: the geometric check, with and without
/// 13: grasp episodes on objects that differ in texture, shape, light and noise (eval/src/objects.cpp).
std::string experiment_objects(const RunContext& ctx);
/// 14: grasp episodes on a conveyor at several speeds, with and without feedforward
/// (eval/src/part_moving.cpp).
std::string experiment_moving(const RunContext& ctx);
/// 15: clearing seeded cluttered trays (eval/src/part_clutter.cpp).
std::string experiment_clutter(const RunContext& ctx);

}  // namespace siftservo::eval
