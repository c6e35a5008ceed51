// Checked writes: a plot that cannot be written is an error naming the file and the reason.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <string>

#include "siftservo/demo/outputs.hpp"
#include "siftservo/plot/plot.hpp"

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

// The frames of `run --every` and `servo --every`: a failed write is an OutputError (exit 3)
// naming the file and the reason, not a silent success or bad input.
TEST(Writes, AFrameThatCannotBeWrittenIsAnOutputError) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const auto dir = scratch("frames");
  demo::FrameOutput frames(dir, 1);
  const cv::Mat frame(24, 32, CV_8UC3, cv::Scalar(10, 20, 30));
  demo::FrameInfo info;
  info.index = 0;
  EXPECT_NO_THROW(frames.offer(frame, info));
  EXPECT_TRUE(std::filesystem::exists(dir / "frames" / "frame_000000.png"));
  std::filesystem::create_symlink("/dev/full", dir / "annotated" / "frame_000001.png");
  info.index = 1;
  try {
    frames.offer(frame, info);
    ADD_FAILURE() << "no error";
  } catch (const demo::OutputError& e) {
    EXPECT_EQ(std::string(e.what()),
              (dir / "annotated" / "frame_000001.png").string() + ": cannot write the frame: No space left on device");
  }
}

}  // namespace
}  // namespace siftservo
