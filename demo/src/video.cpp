// The demo video, see video.hpp.
#include "siftservo/demo/video.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

namespace siftservo::demo {

namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kMinScale = 0.4;
/// At most this many matches are drawn (evenly chosen), so that the object stays visible.
constexpr std::size_t kMaxMarks = 60;

const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kGrey(190, 190, 190);
const cv::Scalar kYellow(120, 230, 255);
const cv::Scalar kTarget(0, 215, 255);
const cv::Scalar kOccluder(80, 160, 255);
const cv::Scalar kMatch(0, 255, 0);
const cv::Scalar kMatchLine(140, 255, 140);

/// Draws `text` with its baseline at `origin`, no wider than `max_width`: a smaller font first
/// (down to kMinScale), then cut with "...". With `shade`, on a dark box. Records the box.
void put_text(cv::Mat& image, VideoLayout& layout, std::string text, cv::Point origin, int max_width, double scale,
              int thickness, const cv::Scalar& colour, bool shade = false) {
  if (text.empty()) return;
  int baseline = 0;
  cv::Size size = cv::getTextSize(text, kFont, scale, thickness, &baseline);
  while (size.width > max_width && scale > kMinScale) {
    scale = std::max(kMinScale, scale * 0.95);
    size = cv::getTextSize(text, kFont, scale, thickness, &baseline);
  }
  if (size.width > max_width) {
    ++layout.truncated;
    while (!text.empty() && size.width > max_width) {
      text.pop_back();
      size = cv::getTextSize(text + "...", kFont, scale, thickness, &baseline);
    }
    text += "...";
  }
  layout.smallest_scale = layout.smallest_scale == 0.0 ? scale : std::min(layout.smallest_scale, scale);
  const cv::Rect box(origin.x, origin.y - size.height, size.width, size.height + baseline);
  if (shade) {
    const cv::Rect back = cv::Rect(box.x - 4, box.y - 4, box.width + 8, box.height + 6) & cv::Rect({}, image.size());
    cv::Mat roi = image(back);
    cv::Mat dark(roi.size(), roi.type(), cv::Scalar(20, 20, 20));
    cv::addWeighted(roi, 0.35, dark, 0.65, 0.0, roi);
  }
  cv::putText(image, text, origin, kFont, scale, colour, thickness, cv::LINE_AA);
  layout.texts.emplace_back(text, box);
}

cv::Mat fit_panel(const cv::Mat& view, cv::Size size) {
  if (view.empty()) return cv::Mat(size, CV_8UC3, cv::Scalar(0, 0, 0));
  if (view.size() == size) return view;
  cv::Mat out;
  cv::resize(view, out, size, 0.0, 0.0, view.cols < size.width ? cv::INTER_LINEAR : cv::INTER_AREA);
  return out;
}

std::string fixed(double v, int digits) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, v);
  return buffer;
}

}  // namespace

std::string stage_explanation(grasp::State state) {
  switch (state) {
    case grasp::State::kSettle:
      return "The objects settle on the table; the gripper waits at its start pose.";
    case grasp::State::kServo:
      return "Visual servoing: the gripper moves until the wrist view matches the target's reference image.";
    case grasp::State::kApproach:
      return "Approach: the gripper moves straight down onto the object, fingers open.";
    case grasp::State::kClose:
      return "Close: the fingers close on the object with a limited force.";
    case grasp::State::kLift:
      return "Lift: the gripper raises the object off the table.";
    case grasp::State::kVerify:
      return "Verify: the gripper holds still; the object must stay up and not slip.";
    case grasp::State::kPlace:
      return "Place: the gripper carries the object to the drop zone and lets it go.";
    case grasp::State::kDone:
      return "Done: this object was grasped, lifted and placed.";
    case grasp::State::kFailed:
      return "Failed: this target was not grasped.";
    case grasp::State::kTransfer:
      return "Transfer: the gripper moves to its start pose above the next target.";
  }
  return grasp::to_string(state);
}

cv::Mat compose_video_frame(const VideoFrame& f, const cv::Mat& reference, VideoLayout* out_layout) {
  VideoLayout local;
  VideoLayout& L = out_layout ? *out_layout : local;
  L = VideoLayout{};
  const cv::Size panel(kVideoPanelWidth, kVideoPanelHeight);
  L.frame = cv::Size(2 * panel.width, panel.height + kVideoBandHeight);
  L.observer = cv::Rect(0, 0, panel.width, panel.height);
  L.wrist = cv::Rect(panel.width, 0, panel.width, panel.height);
  L.band = cv::Rect(0, panel.height, L.frame.width, kVideoBandHeight);
  const int inset_w = kVideoBandHeight * 4 / 3;
  L.reference = cv::Rect(L.frame.width - inset_w, panel.height, inset_w, kVideoBandHeight);

  cv::Mat image(L.frame, CV_8UC3, cv::Scalar(28, 28, 28));

  // The observer view and its labels.
  {
    cv::Mat view = fit_panel(f.observer, panel).clone();
    const double sx = static_cast<double>(panel.width) / std::max(1, f.observer.cols);
    const double sy = static_cast<double>(panel.height) / std::max(1, f.observer.rows);
    for (const VideoLabel& label : f.labels) {
      const cv::Point p(static_cast<int>(std::lround((label.at.x + 0.5) * sx - 0.5)),
                        static_cast<int>(std::lround((label.at.y + 0.5) * sy - 0.5)));
      if (!cv::Rect({}, panel).contains(p)) continue;
      const cv::Scalar colour = label.target ? kTarget : kOccluder;
      // A small triangle pointing up at the point, the text under it: the gripper comes from
      // above, so a label there would hide it.
      int baseline = 0;
      const cv::Size size = cv::getTextSize(label.text, kFont, 0.5, 1, &baseline);
      const int tip_y = std::min(p.y + 14, panel.height - size.height - baseline - 24);
      const std::vector<cv::Point> triangle{{p.x, tip_y}, {p.x - 7, tip_y + 12}, {p.x + 7, tip_y + 12}};
      cv::fillConvexPoly(view, triangle, colour, cv::LINE_AA);
      const int x = std::clamp(p.x - size.width / 2, 6, std::max(6, panel.width - 6 - size.width));
      const int y = tip_y + 18 + size.height;
      VideoLayout labels;
      put_text(view, labels, label.text, {x, y}, panel.width - 12, 0.5, 1, colour, true);
      for (auto& [text, box] : labels.texts) L.texts.emplace_back(text, box + L.observer.tl());
      L.truncated += labels.truncated;
    }
    VideoLayout titles;
    put_text(view, titles, "Observer camera (outside view)", {10, 24}, panel.width - 20, 0.6, 1, kWhite, true);
    for (auto& [text, box] : titles.texts) L.texts.emplace_back(text, box + L.observer.tl());
    view.copyTo(image(L.observer));
  }

  // The wrist view with the matches, drawn thin and half transparent.
  {
    cv::Mat view = fit_panel(f.wrist, panel).clone();
    if (!f.marks.empty()) {
      cv::Mat marks = view.clone();
      const std::size_t n = f.marks.size();
      const std::size_t shown = std::min(n, kMaxMarks);
      const double sx = static_cast<double>(panel.width) / std::max(1, f.wrist.cols);
      const double sy = static_cast<double>(panel.height) / std::max(1, f.wrist.rows);
      constexpr int kShift = 4;
      auto fixed_point = [&](const cv::Point2d& p) {
        return cv::Point(static_cast<int>(std::lround(((p.x + 0.5) * sx - 0.5) * (1 << kShift))),
                         static_cast<int>(std::lround(((p.y + 0.5) * sy - 0.5) * (1 << kShift))));
      };
      for (std::size_t k = 0; k < shown; ++k) {
        const VideoMark& m = f.marks[k * n / shown];
        cv::line(marks, fixed_point(m.current), fixed_point(m.reference), kMatchLine, 1, cv::LINE_AA, kShift);
        cv::circle(marks, fixed_point(m.current), 4 << kShift, kMatch, 1, cv::LINE_AA, kShift);
      }
      cv::addWeighted(marks, 0.7, view, 0.3, 0.0, view);
    }
    VideoLayout titles;
    put_text(view, titles, "Wrist camera (what the servo sees)", {10, 24}, panel.width - 20, 0.6, 1, kWhite, true);
    for (auto& [text, box] : titles.texts) L.texts.emplace_back(text, box + L.wrist.tl());
    view.copyTo(image(L.wrist));
  }

  // The reference image inset.
  {
    cv::Mat inset = fit_panel(reference, L.reference.size()).clone();
    if (reference.empty())
      cv::putText(inset, "no reference", {10, kVideoBandHeight / 2}, kFont, 0.45, kGrey, 1, cv::LINE_AA);
    VideoLayout titles;
    put_text(inset, titles, "goal view (reference)", {6, 18}, inset.cols - 12, 0.45, 1, kWhite, true);
    for (auto& [text, box] : titles.texts) L.texts.emplace_back(text, box + L.reference.tl());
    cv::rectangle(inset, cv::Rect({}, inset.size()), kTarget, 1);
    inset.copyTo(image(L.reference));
  }

  // The band: what happens.
  const VideoOverlay& o = f.overlay;
  const int x0 = 12;
  const int width = L.reference.x - 2 * x0;
  const int top = L.band.y;
  std::string line1 = "Target " + std::to_string(o.target_number) + " of " + std::to_string(o.target_count) + ": " +
                      o.target + "   |   " + grasp::to_string(o.state);
  if (o.state == grasp::State::kServo && o.step >= 0)
    line1 += " step " + std::to_string(o.step) + (o.phase.empty() ? "" : " (" + o.phase + ")");
  line1 += "   |   t = " + fixed(o.time, 2) + " s";
  put_text(image, L, line1, {x0, top + 30}, width, 0.75, 2, kWhite);
  std::string explanation = stage_explanation(o.state);
  if (o.state == grasp::State::kFailed && !o.failure.empty()) explanation = "Failed: " + o.failure;
  put_text(image, L, explanation, {x0, top + 60}, width, 0.58, 1, kYellow);
  if (o.counts) {
    std::string counts = "Features: " + std::to_string(o.detected) + " detected, " + std::to_string(o.matched) +
                         " matched, " + std::to_string(o.used) + " used";
    if (std::isfinite(o.residual_mm) && std::isfinite(o.residual_deg))
      counts +=
          "      Residual (servo's estimate): " + fixed(o.residual_mm, 2) + " mm, " + fixed(o.residual_deg, 2) + " deg";
    else
      counts += "      Residual: none yet";
    put_text(image, L, counts, {x0, top + 88}, width, 0.58, 1, kWhite);
    put_text(image, L, "Controller: " + o.status, {x0, top + 113}, width, 0.5, 1, kGrey);
    put_text(image, L,
             "Wrist view: green circle = a feature matched to the reference model, line = to its place in the "
             "reference image",
             {x0, top + 138}, width, 0.47, 1, kMatchLine);
  } else {
    put_text(image, L, o.status, {x0, top + 88}, width, 0.58, 1, kWhite);
  }
  return image;
}

VideoOutput::VideoOutput(const std::filesystem::path& file, double fps, std::vector<cv::Mat> references, bool fast)
    : file_(file), writer_(std::make_unique<sim::Mp4Writer>(file, fps, fast)), references_(std::move(references)) {}

void VideoOutput::offer(const VideoFrame& frame) {
  const cv::Mat reference = frame.target_index < references_.size() ? references_[frame.target_index] : cv::Mat();
  writer_->write(compose_video_frame(frame, reference));
}

void VideoOutput::close() { writer_->close(); }

}  // namespace siftservo::demo
