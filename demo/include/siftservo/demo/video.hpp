// The demo video (docs/outputs.md, "episode.mp4"): one frame per 1/fps simulated seconds, the
// observer view and the wrist view side by side (640x480 each), a band under them with what
// happens (target k of N, stage and what it does, simulated time, features detected / matched /
// used, the residual in mm and deg, a one-line legend of the marks) and the target's reference
// image as an inset. Every text is fitted to its room with cv::getTextSize (smaller, or cut with
// "..." as a last resort), so nothing runs off the frame.
#pragma once

#include <filesystem>
#include <limits>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "siftservo/grasp/sequencer.hpp"
#include "siftservo/sim/frame_io.hpp"

namespace siftservo::demo {

/// One matched feature on the wrist panel: where it is now and where it is in the reference
/// image (wrist panel pixels).
struct VideoMark {
  cv::Point2d current;
  cv::Point2d reference;
};

/// A label on the observer panel (the target, an occluder), at a pixel of the observer image.
struct VideoLabel {
  cv::Point2d at;
  std::string text;
  bool target = false;  ///< drawn in the target's colour
};

/// What the band under the panels says.
struct VideoOverlay {
  int target_number = 0;  ///< 1-based
  int target_count = 0;
  std::string target;
  grasp::State state = grasp::State::kSettle;
  int step = -1;        ///< servo step (SERVO)
  std::string phase;    ///< staged controller's phase, empty otherwise
  double time = 0.0;    ///< [s] simulated
  bool counts = false;  ///< the feature counts and residual below exist (SERVO)
  int detected = 0, matched = 0, used = 0;
  double residual_mm = std::numeric_limits<double>::quiet_NaN();
  double residual_deg = std::numeric_limits<double>::quiet_NaN();
  std::string status;   ///< controller status in the servo; the gripper and object outside it
  std::string failure;  ///< FAILED: why
};

/// One video frame as the episode renders it: the two views and what to draw on them.
struct VideoFrame {
  long long index = 0;  ///< 0, 1, ...: frame index at time index / fps
  std::size_t target_index = 0;
  cv::Mat observer;  ///< 8-bit BGR
  cv::Mat wrist;     ///< 8-bit BGR
  std::vector<VideoMark> marks;
  std::vector<VideoLabel> labels;
  VideoOverlay overlay;
};

/// Where everything went in a composed frame (for tests).
struct VideoLayout {
  cv::Size frame;
  cv::Rect observer, wrist, band, reference;
  std::vector<std::pair<std::string, cv::Rect>> texts;  ///< every text drawn and its box
  double smallest_scale = 0.0;                          ///< smallest font scale any text needed
  int truncated = 0;                                    ///< texts that had to be cut with "..."
};

/// Panel size of the video (each of the two views).
inline constexpr int kVideoPanelWidth = 640;
inline constexpr int kVideoPanelHeight = 480;
/// Height of the band under the panels.
inline constexpr int kVideoBandHeight = 150;

/// One sentence on what a stage does, for a viewer who has never seen the project.
[[nodiscard]] std::string stage_explanation(grasp::State state);

/// Composes the frame: 1280 x 630 (two 640x480 panels and the band). Views of another size are
/// scaled to the panel; `reference` (may be empty) goes into the inset.
[[nodiscard]] cv::Mat compose_video_frame(const VideoFrame& frame, const cv::Mat& reference,
                                          VideoLayout* layout = nullptr);

/// Writes the composed frames into an H.264 mp4 (yuv420p) through sim::Mp4Writer.
class VideoOutput {
 public:
  /// `references`: the reference image of each target, in target order (empty Mats allowed).
  /// `fast`: the encoder's faster setting (sim::Mp4Writer).
  VideoOutput(const std::filesystem::path& file, double fps, std::vector<cv::Mat> references, bool fast = false);
  void offer(const VideoFrame& frame);
  void close();
  [[nodiscard]] int frames() const { return writer_->frames(); }
  [[nodiscard]] const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
  std::unique_ptr<sim::Mp4Writer> writer_;
  std::vector<cv::Mat> references_;
};

}  // namespace siftservo::demo
