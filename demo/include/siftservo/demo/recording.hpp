// Recordings of episodes for learning and offline analysis (docs/outputs.md, "Recordings"): per
// episode a folder with each servo step's frame (PNG), camera pose, commanded twist, matches and
// true task error, and what the reset drew. Written by `siftservo run --record DIR` and by
// siftservo.Episode(record=DIR); read back by siftservo.load_recording(DIR).
#pragma once

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include "siftservo/demo/episode.hpp"

namespace siftservo::demo {

/// One servo step as a recording sees it: the frame the step was taken on and its camera pose,
/// the log row (the commanded twist, counts, residual, true task error) and the pipeline's
/// matches on that frame. Handed to EpisodeOptions::step_sink.
struct StepSample {
  const cv::Mat& frame;
  const Eigen::Isometry3d& X_WC;
  const StepRecord& row;
  const servo::ServoOutput& pipeline;             ///< its matches index `reference` and pipeline.current
  const std::vector<servo::Keypoint>& reference;  ///< the target's reference features (the model's)
  const servo::Intrinsics& intrinsics;            ///< the servo camera's (matches are written in image pixels)
  double period = 0.0;  ///< [s] the control period (the twist per step over it is the velocity)
};

/// Writes episodes into a recording folder: DIR/episode_NNNN/ (meta.json, steps.csv,
/// matches.csv, frames/step_NNNNNN.png) and DIR/episodes.csv (one row per finished episode).
/// Throws OutputError naming the file when a write fails.
class Recorder {
 public:
  /// Creates DIR (and its parents) when missing; an existing recording's episodes are kept and
  /// new ones numbered after them.
  explicit Recorder(std::filesystem::path dir);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Starts the next episode folder: the scenario, the seed and what the reset drew.
  void begin(const Scenario& scenario, std::uint64_t seed, const std::vector<std::pair<std::string, double>>& drawn);
  /// One servo step (between begin and end).
  void add(const StepSample& sample);
  /// Ends the episode with its outcome (targets, success) in meta.json and episodes.csv.
  void end(const EpisodeResult& result);

  [[nodiscard]] const std::filesystem::path& dir() const { return dir_; }
  /// The folder of the current (or last) episode.
  [[nodiscard]] const std::filesystem::path& episode_dir() const { return episode_dir_; }
  [[nodiscard]] int episodes() const { return next_; }

 private:
  void write_meta(const EpisodeResult* result);

  std::filesystem::path dir_;
  std::filesystem::path episode_dir_;
  int next_ = 0;
  bool open_ = false;
  long long steps_ = 0;
  std::size_t targets_ = 0;
  bool success_ = false;
  std::string scenario_file_, scenario_name_;
  std::uint64_t seed_ = 0;
  std::vector<std::pair<std::string, double>> drawn_;
  std::ofstream steps_csv_, matches_csv_;
};

}  // namespace siftservo::demo
