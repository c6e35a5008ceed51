// Determinism: the same scenario run twice gives identical summary.json (but wall_time_s) and
// identical log.csv.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

std::string read(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Runs `siftservo run SCENARIO ARGS` twice into separate folders and compares the outputs.
void expect_same_twice(const std::string& name, const std::string& scenario_file, const std::string& args) {
  const auto base = std::filesystem::path(SIFTSERVO_BINARY_DIR) / "test_output" / "determinism" / name;
  const auto scenario = std::filesystem::path(SIFTSERVO_SOURCE_DIR) / "scenarios" / scenario_file;
  std::filesystem::create_directories(base);
  for (const char* run : {"a", "b"}) {
    std::filesystem::remove_all(base / run);
    const std::string command = std::string(SIFTSERVO_EXE) + " run " + scenario.string() + " --out " +
                                (base / run).string() + " --quiet " + args + " > " +
                                (base / (std::string(run) + ".txt")).string();
    const int status = std::system(command.c_str());
    ASSERT_TRUE(WIFEXITED(status)) << command;
    ASSERT_NE(WEXITSTATUS(status), 2) << command;
  }
  // The wall-clock time is the one value that differs: "wall_time_s": N, taken out by hand
  // (std::regex gives GCC's sanitizer build a false maybe-uninitialized error).
  const auto without_wall_time = [](std::string text) {
    const std::string key = "\"wall_time_s\": ";
    for (std::size_t at = text.find(key); at != std::string::npos; at = text.find(key, at)) {
      const std::size_t comma = text.find(',', at);
      if (comma == std::string::npos) break;
      text.erase(at, comma + 1 - at);
    }
    return text;
  };
  const std::string a = without_wall_time(read(base / "a" / "summary.json"));
  const std::string b = without_wall_time(read(base / "b" / "summary.json"));
  EXPECT_NE(read(base / "a" / "summary.json").find("\"wall_time_s\": "), std::string::npos);
  EXPECT_EQ(a.find("\"wall_time_s\": "), std::string::npos);
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a, b);
  const std::string log_a = read(base / "a" / "log.csv");
  EXPECT_GT(log_a.size(), 1000U);
  EXPECT_EQ(log_a, read(base / "b" / "log.csv"));
  EXPECT_EQ(read(base / "a" / "models" / "tea.model"), read(base / "b" / "models" / "tea.model"));
}

TEST(Determinism, SameScenarioTwiceGivesTheSameOutputs) { expect_same_twice("floating", "paper_experiment.yaml", ""); }

// The arm's own multibody world steps in lockstep: still bit for bit.
TEST(Determinism, SameScenarioOnTheArmsTwiceGivesTheSameOutputs) {
  expect_same_twice("katana5", "paper_experiment_katana.yaml", "");
  expect_same_twice("arm6", "paper_experiment.yaml", "--robot arm6");
}

// The fast pipeline (tracked features between SIFT frames): still bit for bit.
TEST(Determinism, TheFastPipelineTwiceGivesTheSameOutputs) {
  expect_same_twice("tracking_sweeping_bar", "sweeping_bar.yaml", "--tracking");
}

}  // namespace
