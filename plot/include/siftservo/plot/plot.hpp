// Line and scatter plots drawn with OpenCV into PNG files (no plotting dependency): axes with
// ticks, labels, a legend; used for the report's figures.
#pragma once

#include <array>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace siftservo::plot {

struct Series {
  std::string label;
  std::vector<double> x;
  std::vector<double> y;
  bool points = false;  ///< markers instead of a line
};

/// A labelled line across the plot: horizontal at a y value (a tolerance) or vertical at an x
/// value (a stage change).
struct Mark {
  double value = 0.0;
  std::string label;
};

struct PlotOptions {
  std::string title;
  std::string x_label;
  std::string y_label;
  int width = 720;
  int height = 420;
  bool log_y = false;           ///< logarithmic y axis (non-positive values skipped)
  std::vector<Mark> y_marks{};  ///< dashed horizontal lines (e.g. tolerances), labelled at the left
  std::vector<Mark> x_marks{};  ///< dotted vertical lines (e.g. stage changes), labelled at the top
};
// Non-finite values in a series are gaps: the line stops and starts again after them. The legend
// is sized to its longest label and drawn on a white box.

/// Writes an image file (PNG unless the extension names another format), creating its folder;
/// every step is checked: throws std::runtime_error "FILE: cannot write the WHAT: REASON" (the OS
/// error, e.g. no space left on device).
void write_image(const cv::Mat& image, const std::filesystem::path& file, const std::string& what = "plot");

/// Draws the series and writes a PNG (none when `file` is empty, see write_image); returns the image.
cv::Mat plot(const std::vector<Series>& series, const PlotOptions& options, const std::filesystem::path& file);

/// The paper's Figs. 7 and 9: the six feature errors of a servo run over its iterations, one entry
/// per iteration in the order (e_x, e_y, e_z [px], e_alpha, e_beta [px^2], e_gamma [rad]). Drawn
/// as e_x, e_y in px, e_z in px (times 10 when it is the mean-scale feature f_z_sigma, whose
/// errors are a few px; as it is for the mean pair distance f_z_d of the exact-Jacobian
/// controller), e_alpha/10 and e_beta/10 in px^2 and e_gamma in deg, so that every curve is
/// legible on one axis.
cv::Mat plot_image_error(const std::vector<std::array<double, 6>>& feature_errors, bool z_is_pair_distance,
                         const std::string& title, const std::filesystem::path& file,
                         const std::vector<Mark>& x_marks = {});

/// The paper's Figs. 8 and 10: the task-space error per iteration (x, y, z [mm], alpha, beta,
/// gamma [deg]).
cv::Mat plot_task_error(const std::vector<std::array<double, 6>>& task_errors, const std::string& title,
                        const std::filesystem::path& file, const std::vector<Mark>& x_marks = {});

}  // namespace siftservo::plot
