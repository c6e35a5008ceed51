#include "siftservo/plot/plot.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace siftservo::plot {

namespace {

const cv::Scalar kColours[] = {{180, 90, 30},  {40, 120, 230}, {60, 160, 60},   {40, 40, 200},
                               {150, 80, 150}, {20, 160, 190}, {120, 120, 120}, {0, 0, 0}};

// "Nice" tick step for a range.
double tick_step(double range, int target) {
  const double raw = range / target;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (raw <= m * p) return m * p;
  return 10.0 * p;
}

std::string format(double v) {
  char buf[32];
  if (std::abs(v) >= 1e4 || (std::abs(v) < 1e-3 && v != 0.0))
    std::snprintf(buf, sizeof buf, "%.0e", v);
  else
    std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

void write_image(const cv::Mat& image, const std::filesystem::path& file, const std::string& what) {
  auto failed = [&](const std::string& why) {
    throw std::runtime_error(file.string() + ": cannot write the " + what + ": " + why);
  };
  if (!file.parent_path().empty()) {
    std::error_code ec;
    std::filesystem::create_directories(file.parent_path(), ec);
    if (ec) failed(ec.message());
  }
  // Encoded in memory, then written and checked: imwrite reports no error of the write itself
  // (on a full disk the file came out empty while it returned true).
  std::vector<unsigned char> bytes;
  try {
    const std::string extension = file.extension().empty() ? ".png" : file.extension().string();
    if (!cv::imencode(extension, image, bytes)) failed("cannot encode the image");
  } catch (const cv::Exception& e) {
    failed(e.what());
  }
  errno = 0;
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  if (!out) failed(errno != 0 ? std::strerror(errno) : "cannot open it");
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  out.flush();
  const int error = errno;
  out.close();
  if (out.fail()) failed(error != 0 ? std::strerror(error) : errno != 0 ? std::strerror(errno) : "write failed");
}

cv::Mat plot(const std::vector<Series>& series, const PlotOptions& o, const std::filesystem::path& file) {
  cv::Mat img(o.height, o.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 84, right = 20, top = 34, bottom = 50;
  const cv::Rect area(left, top, o.width - left - right, o.height - top - bottom);
  auto ty = [&](double y) { return o.log_y ? std::log10(y) : y; };
  // Data range.
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const Series& s : series)
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) || (o.log_y && s.y[i] <= 0.0)) continue;
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, ty(s.y[i]));
      y1 = std::max(y1, ty(s.y[i]));
    }
  if (!std::isfinite(x0)) {
    x0 = 0;
    x1 = 1;
    y0 = 0;
    y1 = 1;
  }
  if (x1 - x0 < 1e-12) {
    x0 -= 0.5;
    x1 += 0.5;
  }
  if (y1 - y0 < 1e-12) {
    y0 -= 0.5;
    y1 += 0.5;
  }
  const double pad = 0.05 * (y1 - y0);
  y0 -= pad;
  y1 += pad;
  auto px = [&](double x) { return area.x + (x - x0) / (x1 - x0) * area.width; };
  auto py = [&](double y) { return area.y + area.height - (ty(y) - y0) / (y1 - y0) * area.height; };
  auto py_t = [&](double t) { return area.y + area.height - (t - y0) / (y1 - y0) * area.height; };

  // Grid, ticks and labels.
  const double sx = tick_step(x1 - x0, 8);
  for (double x = std::ceil(x0 / sx) * sx; x <= x1 + 1e-9; x += sx) {
    const int X = static_cast<int>(std::lround(px(x)));
    cv::line(img, {X, area.y}, {X, area.y + area.height}, {230, 230, 230}, 1);
    cv::putText(img, format(std::abs(x) < 1e-12 ? 0.0 : x), {X - 12, area.y + area.height + 16},
                cv::FONT_HERSHEY_SIMPLEX, 0.38, {0, 0, 0}, 1, cv::LINE_AA);
  }
  const double sy = o.log_y ? 1.0 : tick_step(y1 - y0, 6);
  for (double t = std::ceil(y0 / sy) * sy; t <= y1 + 1e-9; t += sy) {
    const int Y = static_cast<int>(std::lround(py_t(t)));
    cv::line(img, {area.x, Y}, {area.x + area.width, Y}, {230, 230, 230}, 1);
    const double label = o.log_y ? std::pow(10.0, t) : (std::abs(t) < 1e-12 ? 0.0 : t);
    cv::putText(img, format(label), {26, Y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.38, {0, 0, 0}, 1, cv::LINE_AA);
  }
  cv::rectangle(img, area, {0, 0, 0}, 1);
  if (!o.log_y && y0 < 0.0 && y1 > 0.0) {
    const int Y = static_cast<int>(std::lround(py(0.0)));
    cv::line(img, {area.x, Y}, {area.x + area.width, Y}, {120, 120, 120}, 1);
  }

  // Series.
  for (std::size_t k = 0; k < series.size(); ++k) {
    const Series& s = series[k];
    const cv::Scalar c = kColours[k % (sizeof kColours / sizeof kColours[0])];
    cv::Point prev;
    bool have_prev = false;
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) || (o.log_y && s.y[i] <= 0.0)) {
        have_prev = false;
        continue;
      }
      const cv::Point p(static_cast<int>(std::lround(px(s.x[i]))), static_cast<int>(std::lround(py(s.y[i]))));
      if (s.points)
        cv::circle(img, p, 2, c, cv::FILLED, cv::LINE_AA);
      else if (have_prev)
        cv::line(img, prev, p, c, 2, cv::LINE_AA);
      prev = p;
      have_prev = true;
    }
  }
  // Marks: tolerances (dashed, horizontal) and stage changes (dotted, vertical).
  auto dashed = [&](cv::Point a, cv::Point b, int on, int off, const cv::Scalar& c) {
    const double length = std::hypot(b.x - a.x, b.y - a.y);
    for (double t = 0.0; t < length; t += on + off) {
      const double t1 = std::min(length, t + on);
      cv::line(img,
               {static_cast<int>(a.x + (b.x - a.x) * t / length), static_cast<int>(a.y + (b.y - a.y) * t / length)},
               {static_cast<int>(a.x + (b.x - a.x) * t1 / length), static_cast<int>(a.y + (b.y - a.y) * t1 / length)},
               c, 1, cv::LINE_AA);
    }
  };
  for (const Mark& m : o.y_marks) {
    if (!std::isfinite(m.value) || (o.log_y && m.value <= 0.0)) continue;
    const double t = ty(m.value);
    if (t < y0 || t > y1) continue;
    const int Y = static_cast<int>(std::lround(py(m.value)));
    dashed({area.x, Y}, {area.x + area.width, Y}, 8, 5, {60, 60, 200});
    cv::putText(img, m.label, {area.x + 4, Y - 4}, cv::FONT_HERSHEY_SIMPLEX, 0.38, {60, 60, 200}, 1, cv::LINE_AA);
  }
  int mark_row = 0;
  for (const Mark& m : o.x_marks) {
    if (!std::isfinite(m.value) || m.value < x0 || m.value > x1) continue;
    const int X = static_cast<int>(std::lround(px(m.value)));
    dashed({X, area.y}, {X, area.y + area.height}, 3, 4, {90, 90, 90});
    cv::putText(img, m.label, {X + 3, area.y + area.height - 6 - 13 * (mark_row++ % 3)}, cv::FONT_HERSHEY_SIMPLEX, 0.36,
                {90, 90, 90}, 1, cv::LINE_AA);
  }
  // Legend: sized to the longest label, on a white box in the top right corner.
  int label_width = 0;
  for (const Series& s : series) {
    int baseline = 0;
    label_width = std::max(label_width, cv::getTextSize(s.label, cv::FONT_HERSHEY_SIMPLEX, 0.4, 1, &baseline).width);
  }
  if (!series.empty()) {
    const int box_w = label_width + 40, box_h = 16 * static_cast<int>(series.size()) + 8;
    const cv::Rect box(area.x + area.width - box_w - 6, area.y + 6, box_w, box_h);
    cv::rectangle(img, box, {255, 255, 255}, cv::FILLED);
    cv::rectangle(img, box, {200, 200, 200}, 1);
    for (std::size_t k = 0; k < series.size(); ++k) {
      const cv::Scalar c = kColours[k % (sizeof kColours / sizeof kColours[0])];
      const int ly = box.y + 16 + 16 * static_cast<int>(k);
      cv::line(img, {box.x + 6, ly - 4}, {box.x + 26, ly - 4}, c, 3);
      cv::putText(img, series[k].label, {box.x + 32, ly}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {0, 0, 0}, 1, cv::LINE_AA);
    }
  }
  cv::putText(img, o.title, {left, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.55, {0, 0, 0}, 1, cv::LINE_AA);
  cv::putText(img, o.x_label, {area.x + area.width / 2 - 40, o.height - 12}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0},
              1, cv::LINE_AA);
  // Rotated y label.
  cv::Mat label(20, area.height, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(label, o.y_label, {4, 14}, cv::FONT_HERSHEY_SIMPLEX, 0.42, {0, 0, 0}, 1, cv::LINE_AA);
  cv::Mat rotated;
  cv::rotate(label, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  cv::Mat roi = img(cv::Rect(2, area.y, 20, area.height));
  cv::Mat mask;
  cv::cvtColor(rotated, mask, cv::COLOR_BGR2GRAY);
  rotated.copyTo(roi, mask < 250);
  if (!file.empty()) write_image(img, file);
  return img;
}

namespace {

cv::Mat plot_six(const std::vector<std::array<double, 6>>& rows, const std::array<const char*, 6>& labels,
                 const std::array<double, 6>& scale, const std::string& title, const std::string& y_label,
                 const std::filesystem::path& file, const std::vector<Mark>& x_marks) {
  std::vector<Series> series(6);
  for (std::size_t k = 0; k < 6; ++k) {
    series[k].label = labels[k];
    for (std::size_t i = 0; i < rows.size(); ++i) {
      series[k].x.push_back(static_cast<double>(i));
      series[k].y.push_back(rows[i][k] * scale[k]);
    }
  }
  PlotOptions options{title, "iteration", y_label, 800, 420, false};
  options.x_marks = x_marks;
  return plot(series, options, file);
}

}  // namespace

cv::Mat plot_image_error(const std::vector<std::array<double, 6>>& feature_errors, bool z_is_pair_distance,
                         const std::string& title, const std::filesystem::path& file,
                         const std::vector<Mark>& x_marks) {
  return plot_six(feature_errors,
                  {"e_x [px]", "e_y [px]", z_is_pair_distance ? "e_z (f_z_d) [px]" : "10 e_z (f_z_sigma) [px]",
                   "e_alpha/10 [px^2]", "e_beta/10 [px^2]", "e_gamma [deg]"},
                  {1.0, 1.0, z_is_pair_distance ? 1.0 : 10.0, 0.1, 0.1, 180.0 / 3.14159265358979323846}, title,
                  "feature error", file, x_marks);
}

cv::Mat plot_task_error(const std::vector<std::array<double, 6>>& task_errors, const std::string& title,
                        const std::filesystem::path& file, const std::vector<Mark>& x_marks) {
  return plot_six(task_errors, {"x [mm]", "y [mm]", "z [mm]", "alpha [deg]", "beta [deg]", "gamma [deg]"},
                  {1.0, 1.0, 1.0, 1.0, 1.0, 1.0}, title, "error [mm, deg]", file, x_marks);
}

}  // namespace siftservo::plot
