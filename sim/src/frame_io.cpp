#include "siftservo/sim/frame_io.hpp"

#include <array>
#include <csignal>
#include <cstdio>
#include <iomanip>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "siftservo/plot/plot.hpp"

namespace siftservo::sim {

FrameDumper::FrameDumper(std::filesystem::path folder, int every, std::string prefix)
    : folder_(std::move(folder)), every_(every), prefix_(std::move(prefix)) {
  if (every_ < 1) throw SimError("FrameDumper: every must be >= 1 (got " + std::to_string(every_) + ")");
  std::error_code ec;
  std::filesystem::create_directories(folder_, ec);
  if (ec) throw SimError(folder_.string() + ": cannot create frame folder: " + ec.message());
}

std::filesystem::path FrameDumper::offer(const cv::Mat& image, long long index) {
  if (index % every_ != 0) return {};
  std::ostringstream name;
  name << prefix_ << std::setw(6) << std::setfill('0') << index << ".png";
  const auto path = folder_ / name.str();
  try {
    plot::write_image(image, path, "frame");
  } catch (const std::runtime_error& e) {
    throw WriteError(e.what());
  }
  ++written_;
  return path;
}

cv::Mat annotate(const cv::Mat& image, const std::vector<Annotation>& annotations, const std::string& caption) {
  cv::Mat out;
  if (image.channels() == 1)
    cv::cvtColor(image, out, cv::COLOR_GRAY2BGR);
  else
    out = image.clone();
  // Sub-pixel drawing: 4 fractional bits.
  constexpr int kShift = 4;
  const auto fixed = [](const cv::Point2d& p) {
    return cv::Point(static_cast<int>(std::lround(p.x * (1 << kShift))),
                     static_cast<int>(std::lround(p.y * (1 << kShift))));
  };
  for (const Annotation& a : annotations) {
    if (a.line_to) cv::line(out, fixed(a.point), fixed(*a.line_to), a.colour, 1, cv::LINE_AA, kShift);
    cv::circle(out, fixed(a.point), static_cast<int>(std::lround(a.radius * (1 << kShift))), a.colour, 1, cv::LINE_AA,
               kShift);
    if (!a.label.empty())
      cv::putText(out, a.label, cv::Point(static_cast<int>(a.point.x + a.radius + 2), static_cast<int>(a.point.y)),
                  cv::FONT_HERSHEY_PLAIN, 0.8, a.colour, 1, cv::LINE_AA);
  }
  if (!caption.empty()) {
    cv::putText(out, caption, {5, 15}, cv::FONT_HERSHEY_PLAIN, 1.0, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
    cv::putText(out, caption, {5, 15}, cv::FONT_HERSHEY_PLAIN, 1.0, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  return out;
}

std::string ffmpeg_codec() {
  std::FILE* p = popen("ffmpeg -hide_banner -loglevel error -encoders 2>/dev/null", "r");
  if (p == nullptr) return {};
  std::string text;
  std::array<char, 4096> buffer{};
  while (std::fgets(buffer.data(), static_cast<int>(buffer.size()), p) != nullptr) text += buffer.data();
  const int status = pclose(p);
  if (status != 0 || text.empty()) return {};
  if (text.find(" libx264 ") != std::string::npos) return "libx264";
  if (text.find(" mpeg4 ") != std::string::npos) return "mpeg4";
  return {};
}

Mp4Writer::Mp4Writer(std::filesystem::path file, double fps, bool fast)
    : file_(std::move(file)), fps_(fps), fast_(fast) {
  if (!(fps_ > 0.0 && fps_ <= 1000.0)) throw SimError("Mp4Writer: fps must be in (0, 1000]");
  codec_ = ffmpeg_codec();
  if (file_.string().find('\'') != std::string::npos)
    throw SimError(file_.string() + ": video file names must not contain a single quote");
  if (codec_.empty()) throw SimError(file_.string() + ": cannot make a video: ffmpeg with libx264 or mpeg4 not found");
}

Mp4Writer::~Mp4Writer() {
  try {
    close();
  } catch (...) {
  }
}

void Mp4Writer::write(const cv::Mat& image) {
  if (image.empty() || image.type() != CV_8UC3) throw SimError(file_.string() + ": frames must be 8-bit BGR");
  if (pipe_ == nullptr) {
    size_ = image.size();
    std::ostringstream cmd;
    cmd << "ffmpeg -y -hide_banner -loglevel error -f rawvideo -pix_fmt bgr24 -s " << size_.width << 'x' << size_.height
        << " -r " << fps_ << " -i - -vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' -c:v " << codec_
        << (codec_ == "libx264" ? (fast_ ? " -preset superfast -crf 23" : " -preset veryfast -crf 20") : " -q:v 3")
        << " -pix_fmt yuv420p -movflags +faststart '" << file_.string() << "'";
    pipe_ = popen(cmd.str().c_str(), "w");
    if (pipe_ == nullptr) throw WriteError(file_.string() + ": cannot write the video: cannot start ffmpeg");
  }
  if (image.size() != size_) throw SimError(file_.string() + ": frame size changed within the video");
  const cv::Mat continuous = image.isContinuous() ? image : image.clone();
  const std::size_t bytes = continuous.total() * continuous.elemSize();
  // A dying ffmpeg must give an error here, not kill the process with SIGPIPE.
  void (*previous)(int) = std::signal(SIGPIPE, SIG_IGN);
  const std::size_t written = std::fwrite(continuous.data, 1, bytes, pipe_);
  std::signal(SIGPIPE, previous);
  if (written != bytes)
    throw WriteError(file_.string() + ": cannot write the video: ffmpeg pipe broken (see ffmpeg's message above)");
  ++frames_;
}

void Mp4Writer::close() {
  if (pipe_ == nullptr) return;
  const int status = pclose(pipe_);
  pipe_ = nullptr;
  if (status != 0)
    throw WriteError(file_.string() + ": cannot write the video: ffmpeg failed (status " + std::to_string(status) +
                     ")");
}

}  // namespace siftservo::sim
