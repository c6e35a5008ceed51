// Checked writes: a plot that cannot be written is an error naming the file and the reason.
#include "siftservo/plot/plot.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <stdexcept>
#include <string>

namespace siftservo {
namespace {

std::filesystem::path scratch(const std::string& name) {
  const auto dir = std::filesystem::path(SIFTSERVO_BINARY_DIR) / "test_output" / "writes" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// Plots one line into `file` and returns the error message (empty when it was written).
std::string plot_into(const std::filesystem::path& file) {
  plot::Series line{"line", {0, 1, 2}, {1, 2, 3}, false};
  plot::PlotOptions options;
  options.title = "title";
  try {
    (void)plot::plot({line}, options, file);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return {};
}

TEST(Writes, APlotIsWrittenAndReadsBack) {
  const auto file = scratch("ok") / "sub" / "plot.png";
  EXPECT_EQ(plot_into(file), "");
  const cv::Mat back = cv::imread(file.string());
  EXPECT_EQ(back.cols, 720);
  EXPECT_EQ(back.rows, 420);
}

TEST(Writes, APlotThatCannotBeWrittenNamesTheFileAndTheReason) {
  // A folder where the file should be.
  const auto folder = scratch("folder") / "plot.png";
  std::filesystem::create_directories(folder);
  const std::string message = plot_into(folder);
  EXPECT_NE(message.find(folder.string() + ": cannot write the plot: "), std::string::npos) << message;
  // A full disk: the file opens, the write fails (imwrite used to report success here).
  if (std::filesystem::exists("/dev/full")) {
    const std::string full = plot_into("/dev/full");
    EXPECT_NE(full.find("/dev/full: cannot write the plot: No space left on device"), std::string::npos) << full;
  }
}

}  // namespace
}  // namespace siftservo
