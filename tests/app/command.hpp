// Helpers of the command tests: run the real `siftservo` binary, read its outputs.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <utility>

namespace siftservo::test {

inline std::filesystem::path output_dir(const std::string& name) {
  const auto dir = std::filesystem::path(SIFTSERVO_BINARY_DIR) / "test_output" / "cli" / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir.parent_path());
  return dir;
}

inline std::filesystem::path source(const std::string& relative) {
  return std::filesystem::path(SIFTSERVO_SOURCE_DIR) / relative;
}

/// Writes `text` to test_output/cli/NAME and returns the path.
inline std::filesystem::path scratch_file(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::path(SIFTSERVO_BINARY_DIR) / "test_output" / "cli";
  std::filesystem::create_directories(dir);
  const auto file = dir / name;
  std::ofstream(file) << text;
  return file;
}

/// Runs a shell command line, returns (exit status, stdout + stderr).
inline std::pair<int, std::string> shell(const std::string& line) {
  const std::string command = line + " 2>&1";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  std::string out;
  std::array<char, 512> buffer{};
  while (fgets(buffer.data(), buffer.size(), pipe.get()) != nullptr) out += buffer.data();
  const int status = pclose(pipe.release());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

/// Runs `siftservo ARGS`.
inline std::pair<int, std::string> siftservo(const std::string& args) {
  return shell(std::string(SIFTSERVO_EXE) + " " + args);
}

inline std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline bool contains(const std::string& text, const std::string& needle) {
  return text.find(needle) != std::string::npos;
}

/// A one-target scenario (the tea box from the paper's start) that servos in a few seconds.
inline const char* kTeaScenario = R"(seed: 3
table: {asset: table, top_height: 0.75}
objects:
  - {name: tea, asset: tea_box, scale: 0.8, mass: 0.12, shape: box, on_table: true, pose: {xyz: [0, 0, 0], rpy_deg: [-90, 0, 0]}}
camera: {fx: 300, width: 320, height: 240}
episode:
  targets: [tea]
  start:
    displacement: {xyz_mm: [-20, -15, 30], rpy_deg: [5, 0, -10]}
  controller: {kind: decoupled}
  control: {period: 0.25, latency: 0.1}
)";

}  // namespace siftservo::test
