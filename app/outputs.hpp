// Episode outputs: summary.json, log.csv, frames every K steps (plain and annotated with the
// matched features), an mp4 of the annotated frames, and PNG plots of the image-space and
// task-space error over the servo iterations (like the paper's figures 7 to 10), drawn with OpenCV.
#pragma once

#include "episode.hpp"

#include "siftservo/sim/frame_io.hpp"

#include <filesystem>
#include <functional>
#include <stdexcept>
#include <memory>
#include <optional>
#include <string>

namespace siftservo::app {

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

/// summary.json: scenario, seed, controller, success, wall_time_s, sim_time_s and one object per
/// target. Numbers are printed with 6 significant digits so that reruns compare byte for byte.
void write_summary(const std::filesystem::path& file, const Scenario& scenario, const EpisodeResult& result,
                   double wall_time_s);
/// log.csv: one row per control step (no wall-clock times, so reruns are identical).
void write_log(const std::filesystem::path& file, const EpisodeResult& result);
/// DIR/plots/NAME_image_error.png and NAME_task_error.png per target. Returns the files written.
std::vector<std::filesystem::path> write_plots(const std::filesystem::path& dir, const EpisodeResult& result);

/// Frame sink for run_episode: every K-th frame to DIR/frames and DIR/annotated, every frame to
/// DIR/episode.mp4 when video is on.
class FrameOutput {
 public:
  FrameOutput(const std::filesystem::path& dir, int every, bool video, double fps);
  void offer(const cv::Mat& frame, const FrameInfo& info);
  void close();
  [[nodiscard]] int frames_written() const { return plain_ ? plain_->written() : 0; }
  [[nodiscard]] std::optional<std::filesystem::path> video_file() const { return video_file_; }

 private:
  std::optional<sim::FrameDumper> plain_;
  std::optional<sim::FrameDumper> annotated_;
  std::unique_ptr<sim::Mp4Writer> video_;
  std::optional<std::filesystem::path> video_file_;
  long long offered_ = 0;
};

}  // namespace siftservo::app
