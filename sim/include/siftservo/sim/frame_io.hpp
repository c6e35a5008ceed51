// Frame output: PNG dumps of every k-th frame, annotation of frames with caller-given points
// (matched features), and mp4 videos through the ffmpeg program.
#pragma once

#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "siftservo/sim/types.hpp"

namespace siftservo::sim {

/// An output file could not be written (a full disk, no permission, a folder in the way): the
/// message is "FILE: cannot write the WHAT: REASON" with the OS's reason. Not a SimError (that is
/// bad input): the commands exit with their output-error status on it.
class WriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Writes frame_NNNNNN.png for every `every`-th frame offered (frame 0, k, 2k, ...).
class FrameDumper {
 public:
  /// Creates the folder; throws SimError when it cannot, or when every < 1.
  FrameDumper(std::filesystem::path folder, int every = 1, std::string prefix = "frame_");
  /// Offers frame `index`; writes it when index % every == 0 (encoded in memory, written and
  /// checked). Returns the path written or empty; throws WriteError when the write fails.
  std::filesystem::path offer(const cv::Mat& image, long long index);
  [[nodiscard]] int written() const { return written_; }

 private:
  std::filesystem::path folder_;
  int every_;
  std::string prefix_;
  int written_ = 0;
};

/// One mark on a frame: a point (pixel coordinates, centres at integers), optionally joined by a
/// line to a second point (e.g. its match's reference position), with a short label.
struct Annotation {
  cv::Point2d point;
  cv::Scalar colour{0, 255, 0};  ///< BGR
  double radius = 3.0;           ///< [px]
  std::optional<cv::Point2d> line_to;
  std::string label;
};

/// Returns a copy of `image` (8-bit BGR or grey) with the annotations drawn, and `caption` text in
/// the top-left corner when not empty.
[[nodiscard]] cv::Mat annotate(const cv::Mat& image, const std::vector<Annotation>& annotations,
                               const std::string& caption = {});

/// Pipes raw frames into `ffmpeg` to make an H.264 mp4 (libx264, yuv420p, plays in common
/// players) or, when this ffmpeg lacks it, MPEG-4 part 2. All frames must have the size of the
/// first; odd sizes are padded to even.
class Mp4Writer {
 public:
  /// Throws SimError when ffmpeg cannot be found or started. `fast`: x264's superfast preset at
  /// its default quality (crf 23) instead of veryfast at crf 20, about half the encoding time.
  Mp4Writer(std::filesystem::path file, double fps = 30.0, bool fast = false);
  ~Mp4Writer();
  Mp4Writer(const Mp4Writer&) = delete;
  Mp4Writer& operator=(const Mp4Writer&) = delete;
  /// Appends an 8-bit BGR frame; throws SimError on a size change or a broken pipe.
  void write(const cv::Mat& image);
  /// Finishes the file; throws SimError when ffmpeg reports failure. Called by the destructor
  /// (which swallows errors) if not called before.
  void close();
  [[nodiscard]] const std::string& codec() const { return codec_; }
  [[nodiscard]] int frames() const { return frames_; }

 private:
  std::filesystem::path file_;
  double fps_;
  bool fast_ = false;
  std::string codec_;
  std::FILE* pipe_ = nullptr;
  cv::Size size_;
  int frames_ = 0;
};

/// The video codec ffmpeg offers here: "libx264", else "mpeg4"; empty when ffmpeg is missing.
[[nodiscard]] std::string ffmpeg_codec();

}  // namespace siftservo::sim
