// Episode outputs: summary.json, log.csv, frames every K steps (plain and annotated with the
// matched features), an mp4 of the annotated frames, and PNG plots of the image-space and
// task-space error over the servo iterations (like the paper's figures 7 to 10), drawn with OpenCV.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "siftservo/demo/episode.hpp"
#include "siftservo/sim/frame_io.hpp"

namespace siftservo::demo {

/// An output file could not be written (full disk, a folder in the way, no permission): the
/// message names the path and the system's reason. The commands exit with status 3 on it.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Writes a file a user reads through a temporary name in the same folder and renames it into
/// place once everything was written and the stream closed cleanly; on any failure the temporary
/// is removed, the real name is left as it was, and OutputError is thrown.
void write_text_atomically(const std::filesystem::path& file, const std::function<void(std::ostream&)>& write);

/// What summary.json says beyond the episode's result (docs/outputs.md).
struct SummaryContext {
  std::string command;        ///< "run" or "teach"
  std::string scenario_path;  ///< as given on the command line
  /// "success", "target_failed", "interrupted" or "error".
  std::string outcome;
  std::string error;                                  ///< the error or the signal ("SIGINT"), empty otherwise
  double wall_time_s = 0.0;                           ///< the only value that differs between identical runs
  const std::vector<TaughtTarget>* taught = nullptr;  ///< the teaching report per target
};

/// summary.json (schema in docs/outputs.md): indented JSON, doubles at full (round-trip)
/// precision, NaN as null; written atomically. `result` may be a partial one (interrupted or
/// failed runs) or null (before the episode started).
void write_summary(const std::filesystem::path& file, const Scenario& scenario, const EpisodeResult* result,
                   const SummaryContext& context);
/// log.csv: one row per control step (no wall-clock times, so reruns are identical); units in
/// the header names, empty cells for values that do not exist in a row (docs/outputs.md).
void write_log(const std::filesystem::path& file, const std::vector<StepRecord>& log);

/// What a command may find in its --out folder from an earlier run or teaching (the names
/// siftservo writes there). Anything else in the folder makes it unusable.
[[nodiscard]] const std::vector<std::string>& known_output_names();

/// Makes `dir` ready for a command's outputs before any work (docs/outputs.md, "Output
/// folders"): creates it, refuses (cli::UsageError, exit 3) a folder with files siftservo did not
/// write, and one that holds an earlier run's outputs unless `force`, which removes them.
/// Reference models (models/) stay: they are checked against their provenance when reused.
/// Returns what was removed.
std::vector<std::string> prepare_output_folder(const std::filesystem::path& dir, bool force);
/// DIR/plots/NAME_image_error.png and NAME_task_error.png per target. Returns the files written.
std::vector<std::filesystem::path> write_plots(const std::filesystem::path& dir, const EpisodeResult& result,
                                               const Scenario& scenario);

/// Frame sink for run_episode: every K-th frame to DIR/frames and DIR/annotated (named by the
/// episode's frame counter, the `frame` column of log.csv). The video is video.hpp's.
class FrameOutput {
 public:
  FrameOutput(const std::filesystem::path& dir, int every);
  void offer(const cv::Mat& frame, const FrameInfo& info);
  [[nodiscard]] int frames_written() const { return plain_ ? plain_->written() : 0; }

 private:
  std::optional<sim::FrameDumper> plain_;
  std::optional<sim::FrameDumper> annotated_;
  long long offered_ = 0;
};

/// A frame with its matches drawn (twice the size below 640 px wide) and the caption lines in a
/// band under it: what DIR/annotated holds.
[[nodiscard]] cv::Mat annotated_frame(const cv::Mat& frame, const FrameInfo& info);

/// Reads an image a user gave (a photograph, a frame of a folder, a saved reference image) with
/// cv::imread after the checks textures get: a regular file of at most sim::kMaxTextureFileBytes,
/// and for PNG, JPEG and BMP the size the header declares within sim::kMaxTextureSide a side and
/// sim::kMaxTexturePixels in all (a small file that declares a huge image is refused before any
/// decoder allocates for it). Throws cli::UsageError (bad input) "WHAT: FILE: problem".
[[nodiscard]] cv::Mat read_user_image(const std::filesystem::path& file, int imread_flags, const std::string& what);

/// The reference image of every target that teaching saved (DIR/models/NAME_reference.png), in
/// target order; an empty image where there is none (or where it cannot be read).
[[nodiscard]] std::vector<cv::Mat> reference_images(const std::filesystem::path& model_dir,
                                                    const std::vector<TaughtTarget>& taught);

}  // namespace siftservo::demo
