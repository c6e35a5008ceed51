// Line and scatter plots drawn with OpenCV into PNG files (no plotting dependency): axes with
// ticks, labels, a legend; used for the report's figures.
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace siftservo::plot {

struct Series {
  std::string label;
  std::vector<double> x;
  std::vector<double> y;
  bool points = false;  ///< markers instead of a line
};

struct PlotOptions {
  std::string title;
  std::string x_label;
  std::string y_label;
  int width = 720;
  int height = 420;
  bool log_y = false;  ///< logarithmic y axis (non-positive values skipped)
};

/// Draws the series and writes a PNG; returns the image.
cv::Mat plot(const std::vector<Series>& series, const PlotOptions& options, const std::filesystem::path& file);

}  // namespace siftservo::plot
