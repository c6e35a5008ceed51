// The demo video of real runs and the observer preview of `siftservo render`: the mp4 is H.264
// yuv420p 1280x630 with a frame every 1/15 simulated second over the whole episode, the servo
// sees the same frames with or without it, and `render --camera observer` draws an episode
// scenario's start state.
#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "command.hpp"

namespace siftservo::test {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream s(line);
  for (std::string cell; std::getline(s, cell, ',');) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

/// The true task error of every SERVO row of log.csv (what the servo's frames led to).
std::vector<std::string> servo_truth(const std::filesystem::path& log) {
  std::ifstream in(log);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> rows;
  while (std::getline(in, line)) {
    const auto cells = split(line);
    if (cells.size() > 27 && cells[2] == "SERVO") rows.push_back(cells[0] + "," + cells[22] + "," + cells[27]);
  }
  return rows;
}

TEST(Video, AnH264VideoOfEveryStateAt15FramesPerSimulatedSecond) {
  const auto scenario = scratch_file("video_tea.yaml", kTeaScenario);
  const auto plain = output_dir("video_plain");
  auto [status, output] = siftservo("run " + scenario.string() + " --out " + plain.string() + " --quiet");
  ASSERT_EQ(status, 0) << output;
  const auto out = output_dir("video");
  // The models of the first run, so that both servo on the same ones.
  std::filesystem::create_directories(out);
  std::filesystem::copy(plain / "models", out / "models", std::filesystem::copy_options::recursive);
  std::tie(status, output) =
      siftservo("run " + scenario.string() + " --out " + out.string() + " --video --fast-video --quiet");
  ASSERT_EQ(status, 0) << output;
  ASSERT_TRUE(std::filesystem::exists(out / "episode.mp4")) << output;

  // The servo saw the same frames: the same ground truth, row by row.
  EXPECT_EQ(servo_truth(out / "log.csv"), servo_truth(plain / "log.csv"));
  EXPECT_EQ(read_text(out / "log.csv"), read_text(plain / "log.csv"));

  // A frame every 1/15 s of the simulated time, from t = 0 to the end.
  const auto summary = nlohmann::json::parse(read_text(out / "summary.json"));
  const double sim_time = summary.at("sim_time_s").get<double>();
  const long long expected = static_cast<long long>(std::floor(sim_time * 15.0 + 1e-6)) + 1;
  const std::string said = "episode.mp4 (" + std::to_string(expected) + " frames at 15 per simulated second)";
  EXPECT_TRUE(contains(output, said)) << output << "\nexpected " << said;

  auto [probe_status, probe] = shell("ffprobe -version");
  if (probe_status != 0) GTEST_SKIP() << "ffprobe is not installed: the stream is not checked";
  std::tie(probe_status, probe) = shell(
      "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
      "stream=codec_name,pix_fmt,width,height,r_frame_rate,nb_read_frames -of default=nw=1 " +
      (out / "episode.mp4").string());
  ASSERT_EQ(probe_status, 0) << probe;
  EXPECT_TRUE(contains(probe, "codec_name=h264")) << probe;
  EXPECT_TRUE(contains(probe, "pix_fmt=yuv420p")) << probe;
  EXPECT_TRUE(contains(probe, "width=1280")) << probe;
  EXPECT_TRUE(contains(probe, "height=630")) << probe;
  EXPECT_TRUE(contains(probe, "r_frame_rate=15/1")) << probe;
  EXPECT_TRUE(contains(probe, "nb_read_frames=" + std::to_string(expected))) << probe;
}

TEST(Video, RenderDrawsAnEpisodeScenariosStartStateFromTheObserver) {
  const auto dir = output_dir("render_observer");
  std::filesystem::create_directories(dir);
  const auto file = dir / "observer.png";
  auto [status, output] = siftservo("render " + source("scenarios/multi_object_demo.yaml").string() +
                                    " --camera observer --out " + file.string());
  ASSERT_EQ(status, 0) << output;
  EXPECT_TRUE(contains(output, "gripper at the start pose of crackers")) << output;
  const cv::Mat image = cv::imread(file.string());
  ASSERT_EQ(image.cols, 640);
  ASSERT_EQ(image.rows, 480);
  // The occluder's colour (the red bar parked at the table's edge) and the table fill the view.
  cv::Scalar mean, deviation;
  cv::meanStdDev(image, mean, deviation);
  EXPECT_GT(deviation[0] + deviation[1] + deviation[2], 30.0);
  // The bar's red (hue about 10 deg, saturated): the table's brown is about 28 deg.
  cv::Mat hsv;
  cv::cvtColor(image, hsv, cv::COLOR_BGR2HSV);
  int red = 0;
  for (int y = 0; y < hsv.rows; ++y)
    for (int x = 0; x < hsv.cols; ++x) {
      const cv::Vec3b p = hsv.at<cv::Vec3b>(y, x);
      if ((p[0] <= 8 || p[0] >= 176) && p[1] > 150 && p[2] > 80) ++red;
    }
  EXPECT_GT(red, 200) << "the sweeping bar is not in the observer's view";

  // Any camera works too, and a plain scene file gets the default observer of its objects.
  std::tie(status, output) = siftservo("render " + source("scenarios/kitchen_table.yaml").string() +
                                       " --camera observer --out " + (dir / "kitchen.png").string());
  EXPECT_EQ(status, 0) << output;
  EXPECT_EQ(cv::imread((dir / "kitchen.png").string()).cols, 640);
  // A bad observer key: refused with its line.
  const auto bad = scratch_file("bad_observer.yaml", std::string(kTeaScenario) + "observer: {fov_deg: 0}\n");
  std::tie(status, output) =
      siftservo("render " + bad.string() + " --camera observer --out " + (dir / "bad.png").string());
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, "bad_observer.yaml:12:")) << output;
  EXPECT_TRUE(contains(output, "observer.fov_deg: must be in [5, 150]")) << output;
}

}  // namespace
}  // namespace siftservo::test
