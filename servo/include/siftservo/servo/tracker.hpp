// The fast perception pipeline: SIFT only where the object can be and only every few frames, the
// matched features tracked in between.
//
//  - A SIFT frame extracts SIFT in the region where the reference features are predicted (the last
//    homography from reference to current image, plus a margin), on the whole frame when there is
//    no prediction, after a loss or every `full_frame_period`-th SIFT frame, and matches the
//    reference model around the predicted positions (Matcher::match with a MatchPrior).
//  - Between SIFT frames the matched features are tracked by pyramidal Lucas-Kanade
//    (cv::calcOpticalFlowPyrLK) with a forward-backward check. Their orientation and scale follow
//    the local affine map of the frame-to-frame homography of the tracked points (phi' = angle of
//    A (cos phi, sin phi), sigma' = sigma sqrt|det A|), and the tracked set is checked against the
//    reference with the matcher's geometric model, as the matches of a SIFT frame are; so the
//    controller sees a fresh, verified feature set every frame.
//  - A new SIFT frame comes every `sift_period` frames, or sooner when fewer than
//    `min_tracked_share` of the last SIFT frame's matches are still tracked.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "siftservo/servo/matcher.hpp"
#include "siftservo/servo/sift_extractor.hpp"

namespace siftservo::servo {

struct TrackerOptions {
  /// A SIFT frame every this many frames (1: every frame, the full-frame pipeline's perception
  /// with the predicted matching).
  int sift_period = 8;
  /// Every this many SIFT frames the whole frame is searched (0: only without a prediction or
  /// after a loss).
  int full_frame_period = 0;
  /// Margin [px] around the predicted region of the reference features for the SIFT crop.
  double crop_margin = 32.0;
  /// A crop above this share of the frame is not worth it: the whole frame.
  double max_crop_share = 0.8;
  /// At most this many matched features are tracked and handed on (the reference model's first,
  /// its strongest SIFT responses, when more match); 0: all. The moments cost grows with the square of the
  /// features; a few hundred pin down the six moments as well as a thousand.
  int max_features = 300;
  /// Re-detect with SIFT when fewer than this share of the last SIFT frame's matches remain.
  double min_tracked_share = 0.6;
  /// Lucas-Kanade window [px] and pyramid levels above the base image.
  int window = 21;
  int levels = 3;
  /// Track back from the new frame and drop points whose round trip misses by more than
  /// max_forward_backward_px. Off: the frame-to-frame homography's RANSAC and the geometric
  /// check against the reference are the only filters (half the tracking time).
  bool forward_backward = false;
  double max_forward_backward_px = 0.5;
  /// RANSAC tolerance [px] of the frame-to-frame homography of the tracked points.
  double step_tolerance_px = 2.0;
};

/// CPU (this thread) and wall time of one stage [ms].
struct StageTime {
  double cpu_ms = 0.0;
  double wall_ms = 0.0;
  StageTime& operator+=(const StageTime& other) {
    cpu_ms += other.cpu_ms;
    wall_ms += other.wall_ms;
    return *this;
  }
};

/// Adds the CPU (this thread) and wall time from its construction to its destruction to a
/// StageTime.
class StageClock {
 public:
  explicit StageClock(StageTime& time);
  StageClock(const StageClock&) = delete;
  StageClock& operator=(const StageClock&) = delete;
  ~StageClock();

 private:
  StageTime& time_;
  double cpu_;
  double wall_;
};

/// What the pipeline saw in one frame.
struct TrackedFrame {
  /// The current features: SIFT keypoints (with descriptors) on a SIFT frame, the tracked
  /// features (no descriptors) on a tracking frame.
  KeypointSet current;
  /// Matches of reference features to `current`, with the matcher's report (on a tracking frame:
  /// the geometric check of the tracked set; MatchReport::search "tracked").
  MatchResult matched;
  /// "sift (full frame)", "sift (crop WxH)" or "tracked".
  std::string source;
  bool sift = false;     ///< a SIFT frame
  cv::Rect crop;         ///< the region SIFT searched (the frame on a full-frame SIFT frame)
  StageTime sift_time;   ///< SIFT extraction
  StageTime match_time;  ///< matching (and the geometric check)
  StageTime track_time;  ///< Lucas-Kanade and the orientation/scale update
};

class FeatureTracker {
 public:
  FeatureTracker(SiftOptions sift, MatcherOptions matcher, TrackerOptions options = {});

  /// One frame (8-bit gray, BGR or BGRA, the size of `intrinsics`) against the reference
  /// features. Deterministic: the same frames give the same output. Throws
  /// std::invalid_argument for invalid options or an image that does not fit the intrinsics.
  TrackedFrame process(const cv::Mat& image, const Intrinsics& intrinsics, const KeypointSet& reference);

  /// Forget the tracked features and the prediction (the next frame is a full-frame SIFT frame).
  void reset();

  [[nodiscard]] const TrackerOptions& options() const { return options_; }

 private:
  TrackedFrame sift_frame(const cv::Mat& gray, const Intrinsics& intrinsics, const KeypointSet& reference,
                          bool whole_frame);
  bool track_frame(const cv::Mat& gray, const Intrinsics& intrinsics, const KeypointSet& reference, TrackedFrame& out);
  std::vector<cv::Mat> pyramid(const cv::Mat& gray) const;

  SiftOptions sift_options_;
  TrackerOptions options_;
  Matcher matcher_;
  // State since the last SIFT frame.
  cv::Mat previous_;                           ///< last gray frame
  std::vector<cv::Mat> previous_pyramid_;      ///< its Lucas-Kanade pyramid
  std::vector<Match> matches_;                 ///< reference -> tracked index
  std::vector<Keypoint> tracked_;              ///< the tracked features (u, v, phi, sigma)
  std::optional<Eigen::Matrix3d> homography_;  ///< reference -> last frame (u, v)
  int frames_since_sift_ = 0;
  int sift_frames_ = 0;
  int last_sift_matches_ = 0;  ///< tracked features after the last SIFT frame (after the cap)
  int expected_matches_ = 0;   ///< matches the last SIFT frame verified (before the cap)
};

}  // namespace siftservo::servo
