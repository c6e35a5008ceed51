#include "siftservo/servo/tracker.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <sstream>
#include <stdexcept>

#include "siftservo/servo/geometry.hpp"

namespace siftservo::servo {
namespace {

double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

// A gray copy the tracker owns (its pyramid may refer to it after the caller's image is gone).
cv::Mat to_gray(const cv::Mat& image) {
  if (image.type() == CV_8UC1) return image.clone();
  cv::Mat gray;
  if (image.type() == CV_8UC3)
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else if (image.type() == CV_8UC4)
    cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  else
    throw std::invalid_argument("FeatureTracker: image type " + cv::typeToString(image.type()) +
                                " (expected CV_8UC1, CV_8UC3 or CV_8UC4)");
  return gray;
}

Eigen::Vector2d apply(const Eigen::Matrix3d& H, double u, double v) {
  const Eigen::Vector3d q = H * Eigen::Vector3d(u, v, 1.0);
  return q.head<2>() / q.z();
}

double wall_ms() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

StageClock::StageClock(StageTime& time) : time_(time), cpu_(thread_cpu_ms()), wall_(wall_ms()) {}
StageClock::~StageClock() {
  time_.cpu_ms += thread_cpu_ms() - cpu_;
  time_.wall_ms += wall_ms() - wall_;
}

FeatureTracker::FeatureTracker(SiftOptions sift, MatcherOptions matcher, TrackerOptions options)
    : sift_options_(std::move(sift)), options_(options), matcher_(matcher) {
  const TrackerOptions& o = options_;
  if (o.sift_period < 1 || o.full_frame_period < 0 || !(o.crop_margin >= 0.0) || !std::isfinite(o.crop_margin) ||
      !(o.max_crop_share > 0.0 && o.max_crop_share <= 1.0) ||
      !(o.min_tracked_share >= 0.0 && o.min_tracked_share <= 1.0) || o.window < 3 || o.levels < 0 ||
      o.max_features < 0 || !(o.max_forward_backward_px > 0.0) || !(o.step_tolerance_px > 0.0)) {
    std::ostringstream m;
    m << "FeatureTracker: invalid options: sift_period " << o.sift_period << " (>= 1), full_frame_period "
      << o.full_frame_period << " (>= 0), crop_margin " << o.crop_margin << " (>= 0), max_crop_share "
      << o.max_crop_share << " (in (0, 1]), min_tracked_share " << o.min_tracked_share << " (in [0, 1]), window "
      << o.window << " (>= 3), levels " << o.levels << " (>= 0), max_features " << o.max_features
      << " (>= 0), max_forward_backward_px " << o.max_forward_backward_px << " (> 0), step_tolerance_px "
      << o.step_tolerance_px << " (> 0)";
    throw std::invalid_argument(m.str());
  }
}

std::vector<cv::Mat> FeatureTracker::pyramid(const cv::Mat& gray) const {
  std::vector<cv::Mat> levels;
  cv::buildOpticalFlowPyramid(gray, levels, cv::Size(options_.window, options_.window), options_.levels, true);
  return levels;
}

void FeatureTracker::reset() {
  previous_.release();
  previous_pyramid_.clear();
  matches_.clear();
  tracked_.clear();
  homography_.reset();
  frames_since_sift_ = 0;
  sift_frames_ = 0;
  last_sift_matches_ = 0;
  expected_matches_ = 0;
}

TrackedFrame FeatureTracker::process(const cv::Mat& image, const Intrinsics& intrinsics, const KeypointSet& reference) {
  if (image.cols != intrinsics.width || image.rows != intrinsics.height) {
    std::ostringstream m;
    m << "FeatureTracker: image " << image.cols << "x" << image.rows << " does not fit the intrinsics' "
      << intrinsics.width << "x" << intrinsics.height;
    throw std::invalid_argument(m.str());
  }
  const cv::Mat gray = to_gray(image);
  const bool due = frames_since_sift_ + 1 >= options_.sift_period;
  const bool thinned = static_cast<double>(matches_.size()) < options_.min_tracked_share * last_sift_matches_;
  if (!previous_.empty() && !matches_.empty() && !due && !thinned) {
    TrackedFrame out;
    if (track_frame(gray, intrinsics, reference, out)) {
      ++frames_since_sift_;
      return out;
    }
    // Lost track: SIFT now, with the time already spent counted.
    TrackedFrame sift = sift_frame(gray, intrinsics, reference, false);
    sift.track_time = out.track_time;
    sift.match_time += out.match_time;
    return sift;
  }
  const bool whole = !homography_ || (options_.full_frame_period > 0 && sift_frames_ % options_.full_frame_period == 0);
  return sift_frame(gray, intrinsics, reference, whole);
}

TrackedFrame FeatureTracker::sift_frame(const cv::Mat& gray, const Intrinsics& intrinsics, const KeypointSet& reference,
                                        bool whole_frame) {
  TrackedFrame out;
  out.sift = true;
  const cv::Rect frame(0, 0, gray.cols, gray.rows);
  cv::Rect crop = frame;
  if (!whole_frame && homography_) {
    // The predicted region of the reference features, plus the margin.
    double x0 = INFINITY;
    double y0 = INFINITY;
    double x1 = -INFINITY;
    double y1 = -INFINITY;
    for (const Keypoint& r : reference.keypoints) {
      const Eigen::Vector2d p = apply(*homography_, r.u, r.v);
      if (!p.allFinite()) continue;
      x0 = std::min(x0, p.x() + intrinsics.cx);
      y0 = std::min(y0, p.y() + intrinsics.cy);
      x1 = std::max(x1, p.x() + intrinsics.cx);
      y1 = std::max(y1, p.y() + intrinsics.cy);
    }
    if (x1 >= x0 && y1 >= y0) {
      const double m = options_.crop_margin;
      const auto clampi = [](double x, int lo, int hi) {
        return static_cast<int>(std::clamp(x, static_cast<double>(lo), static_cast<double>(hi)));
      };
      const int cx0 = clampi(std::floor(x0 - m), 0, gray.cols);
      const int cy0 = clampi(std::floor(y0 - m), 0, gray.rows);
      const int cx1 = clampi(std::ceil(x1 + m), 0, gray.cols);
      const int cy1 = clampi(std::ceil(y1 + m), 0, gray.rows);
      const cv::Rect predicted(cx0, cy0, cx1 - cx0, cy1 - cy0);
      if (predicted.area() > 0 &&
          static_cast<double>(predicted.area()) <= options_.max_crop_share * static_cast<double>(frame.area()))
        crop = predicted;
    }
  }
  const auto extract = [&](const cv::Rect& region) {
    SiftOptions o = sift_options_;
    if (!o.mask.empty()) o.mask = o.mask(region).clone();
    if (o.region_of_interest) o.region_of_interest = *o.region_of_interest - region.tl();
    Intrinsics shifted = intrinsics;
    shifted.cx -= region.x;
    shifted.cy -= region.y;
    shifted.width = region.width;
    shifted.height = region.height;
    StageClock watch(out.sift_time);
    return SiftExtractor(o).extract(gray(region), shifted);
  };
  const auto match = [&](const KeypointSet& current) {
    StageClock watch(out.match_time);
    if (!homography_) return matcher_.match(reference, current);
    MatchPrior prior;
    prior.homography = *homography_;
    prior.expected_matches = expected_matches_;
    return matcher_.match(reference, current, prior);
  };
  out.current = extract(crop);
  out.matched = match(out.current);
  const int floor = matcher_.min_verified();
  if (crop != frame && out.matched.report.after_geometry < floor) {
    // Nothing (enough) where it was predicted: the whole frame.
    crop = frame;
    out.current = extract(crop);
    homography_.reset();
    out.matched = match(out.current);
  }
  out.crop = crop;
  std::ostringstream source;
  if (crop == frame)
    source << "sift (full frame)";
  else
    source << "sift (crop " << crop.width << "x" << crop.height << ")";
  out.source = source.str();

  // The matched features (the model's first max_features of them) become the tracked set; the
  // next SIFT frame expects as many matches as this one verified before the cap.
  expected_matches_ = out.matched.report.after_geometry;
  if (options_.max_features > 0 && static_cast<int>(out.matched.matches.size()) > options_.max_features)
    out.matched.matches.resize(static_cast<std::size_t>(options_.max_features));  // sorted by reference index
  ++sift_frames_;
  frames_since_sift_ = 0;
  previous_ = gray;
  if (options_.sift_period > 1) {
    const StageClock watch(out.track_time);
    previous_pyramid_ = pyramid(previous_);
  }
  tracked_.clear();
  matches_.clear();
  for (const Match& m : out.matched.matches) {
    matches_.push_back(Match{m.reference, static_cast<int>(tracked_.size()), m.distance});
    tracked_.push_back(out.current.keypoints[static_cast<std::size_t>(m.current)]);
  }
  last_sift_matches_ = static_cast<int>(matches_.size());
  if (out.matched.homography)
    homography_ = out.matched.homography;
  else
    homography_.reset();
  return out;
}

bool FeatureTracker::track_frame(const cv::Mat& gray, const Intrinsics& intrinsics, const KeypointSet& reference,
                                 TrackedFrame& out) {
  out.sift = false;
  out.source = "tracked";
  out.crop = cv::Rect();
  std::vector<cv::Point2f> before;
  std::vector<cv::Point2f> after;
  std::vector<cv::Point2f> back;
  std::vector<unsigned char> status;
  std::vector<unsigned char> status_back;
  std::vector<float> error;
  std::vector<Keypoint> next;
  std::vector<Match> matches;
  std::vector<cv::Mat> current_pyramid;
  cv::Mat H_step;
  {
    StageClock watch(out.track_time);
    before.reserve(tracked_.size());
    for (const Keypoint& k : tracked_)
      before.emplace_back(static_cast<float>(k.u + intrinsics.cx), static_cast<float>(k.v + intrinsics.cy));
    const cv::Size window(options_.window, options_.window);
    const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
    current_pyramid = pyramid(gray);
    if (previous_pyramid_.empty()) previous_pyramid_ = pyramid(previous_);
    cv::calcOpticalFlowPyrLK(previous_pyramid_, current_pyramid, before, after, status, error, window, options_.levels,
                             criteria);
    if (options_.forward_backward)
      cv::calcOpticalFlowPyrLK(current_pyramid, previous_pyramid_, after, back, status_back, error, window,
                               options_.levels, criteria);
    std::vector<std::size_t> kept;
    std::vector<cv::Point2f> from;
    std::vector<cv::Point2f> to;
    const double fb2 = options_.max_forward_backward_px * options_.max_forward_backward_px;
    for (std::size_t k = 0; k < before.size(); ++k) {
      if (status[k] == 0) continue;
      if (options_.forward_backward) {
        if (status_back[k] == 0) continue;
        const double dx = back[k].x - before[k].x;
        const double dy = back[k].y - before[k].y;
        if (!(dx * dx + dy * dy <= fb2)) continue;
      }
      if (!(after[k].x >= 0.0F && after[k].y >= 0.0F && after[k].x <= static_cast<float>(gray.cols - 1) &&
            after[k].y <= static_cast<float>(gray.rows - 1)))
        continue;
      kept.push_back(k);
      from.push_back(before[k]);
      to.push_back(after[k]);
    }
    if (static_cast<int>(kept.size()) < matcher_.min_verified()) return false;
    std::vector<unsigned char> inlier;
    try {
      H_step = cv::findHomography(from, to, cv::RANSAC, options_.step_tolerance_px, inlier, 2000, 0.995);
    } catch (const cv::Exception&) {
      return false;
    }
    if (H_step.rows != 3 || H_step.cols != 3) return false;
    cv::Matx33d M;
    H_step.convertTo(cv::Mat(3, 3, CV_64F, M.val), CV_64F);
    // Orientation and scale carried by the local affine map of the frame-to-frame homography.
    for (std::size_t t = 0; t < kept.size(); ++t) {
      if (inlier[t] == 0) continue;
      const Keypoint& k = tracked_[kept[t]];
      const double x = from[t].x;
      const double y = from[t].y;
      const double w = M(2, 0) * x + M(2, 1) * y + M(2, 2);
      const double nx = M(0, 0) * x + M(0, 1) * y + M(0, 2);
      const double ny = M(1, 0) * x + M(1, 1) * y + M(1, 2);
      if (!(std::abs(w) > 1e-12)) continue;
      const double a11 = (M(0, 0) * w - nx * M(2, 0)) / (w * w);
      const double a12 = (M(0, 1) * w - nx * M(2, 1)) / (w * w);
      const double a21 = (M(1, 0) * w - ny * M(2, 0)) / (w * w);
      const double a22 = (M(1, 1) * w - ny * M(2, 1)) / (w * w);
      const double c = std::cos(k.phi);
      const double s = std::sin(k.phi);
      Keypoint moved = k;
      moved.u = static_cast<double>(to[t].x) - intrinsics.cx;
      moved.v = static_cast<double>(to[t].y) - intrinsics.cy;
      moved.phi = wrap_angle(std::atan2(a21 * c + a22 * s, a11 * c + a12 * s));
      moved.sigma = k.sigma * std::sqrt(std::abs(a11 * a22 - a12 * a21));
      if (!std::isfinite(moved.phi) || !(moved.sigma > 0.0) || !std::isfinite(moved.sigma)) continue;
      const Match& m = matches_[kept[t]];
      matches.push_back(Match{m.reference, static_cast<int>(next.size()), m.distance});
      next.push_back(moved);
    }
  }
  // The tracked set against the reference, as the matches of a SIFT frame are checked.
  KeypointSet current;
  current.keypoints = std::move(next);
  {
    StageClock watch(out.match_time);
    out.matched = matcher_.verify(reference, current, matches);
  }
  out.matched.report.search = "tracked";
  const int floor = matcher_.min_verified();
  if (!out.matched.report.geometry_applied || out.matched.report.after_geometry < floor) return false;
  out.current = std::move(current);

  // The verified features are the tracked set now.
  previous_ = gray;
  previous_pyramid_ = std::move(current_pyramid);
  tracked_.clear();
  matches_.clear();
  for (Match& m : out.matched.matches) {
    matches_.push_back(Match{m.reference, static_cast<int>(tracked_.size()), m.distance});
    tracked_.push_back(out.current.keypoints[static_cast<std::size_t>(m.current)]);
  }
  // Keep `current` and the matches aligned with the tracked set handed out.
  out.current.keypoints = tracked_;
  out.matched.matches = matches_;
  // The check's homography is the next prediction (a fundamental-matrix model has none, and its
  // SIFT frames never set one either).
  homography_ = out.matched.homography;
  return true;
}

}  // namespace siftservo::servo
