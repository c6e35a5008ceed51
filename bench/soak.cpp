// The soak run: many episodes in one process through the demonstrator library, with the
// process's resident memory, open file descriptors and renderers measured as it goes.
//
//   siftservo_soak [--scenario FILE] [--episodes N] [--models DIR] [--renderer-per-episode]
//
// Each episode is a new demo::Episode (reset with seed k, the built-in servo_step loop, grasp);
// with --renderer-per-episode each also gets its own EGL renderer (a context made and released
// per episode), else one renderer serves them all. Prints a JSON object: the measurements at
// episode 20 and at the last, and `rss_growth_20_to_last` (the bar: within 0.10).
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "siftservo/demo/episode.hpp"
#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"
#include "siftservo/sim/renderer.hpp"

namespace {

namespace fs = std::filesystem;
using namespace siftservo;

/// A "Key:   N kB" line of /proc/self/status, in MiB.
double status_mib(const std::string& key) {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind(key + ":", 0) == 0) return std::stod(line.substr(key.size() + 1)) / 1024.0;
  return -1.0;
}

int open_fds() {
  int n = 0;
  std::error_code ec;
  for (auto it = fs::directory_iterator("/proc/self/fd", ec); !ec && it != fs::directory_iterator(); it.increment(ec))
    ++n;
  return n - 1;  // the iterator's own
}

struct Sample {
  int episode = 0;
  double rss_mib = 0.0, peak_mib = 0.0;
  int fds = 0;
  int renderers = 0;
  double wall_s = 0.0;
};

}  // namespace

int main(int argc, char** argv) {
  fs::path scenario_file = fs::path(SIFTSERVO_SOURCE_DIR) / "scenarios" / "paper_experiment.yaml";
  int episodes = 200;
  fs::path models = fs::temp_directory_path() / "siftservo-soak-models";
  bool renderer_per_episode = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "siftservo_soak: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--scenario") {
      scenario_file = value();
    } else if (a == "--episodes") {
      episodes = std::stoi(value());
    } else if (a == "--models") {
      models = value();
    } else if (a == "--renderer-per-episode") {
      renderer_per_episode = true;
    } else {
      std::fprintf(stderr,
                   "usage: siftservo_soak [--scenario FILE] [--episodes N] [--models DIR] [--renderer-per-episode]\n");
      return 2;
    }
  }
  if (episodes < 20) {
    std::fprintf(stderr, "siftservo_soak: --episodes must be at least 20\n");
    return 2;
  }
  try {
    const demo::Scenario scenario = demo::load_scenario(scenario_file);
    std::vector<demo::TaughtTarget> taught;
    {
      sim::EglRenderer teacher;
      taught = demo::teach_scenario(scenario, teacher, models, true, nullptr);
    }
    const auto start = std::chrono::steady_clock::now();
    std::unique_ptr<sim::EglRenderer> shared;
    if (!renderer_per_episode) shared = std::make_unique<sim::EglRenderer>();
    int renderers = renderer_per_episode ? 0 : 1;
    int grasped = 0;
    std::vector<Sample> samples;
    for (int k = 1; k <= episodes; ++k) {
      std::unique_ptr<sim::EglRenderer> own;
      if (renderer_per_episode) {
        own = std::make_unique<sim::EglRenderer>();
        ++renderers;
      }
      demo::Episode episode(scenario, taught, renderer_per_episode ? *own : *shared);
      (void)episode.reset(static_cast<std::uint64_t>(k));
      while (!episode.done())
        if (episode.servo_step().info.converged) (void)episode.grasp();
      grasped += episode.result().success ? 1 : 0;
      if (k == 1 || k == 20 || k % 20 == 0 || k == episodes) {
        Sample s;
        s.episode = k;
        s.rss_mib = status_mib("VmRSS");
        s.peak_mib = status_mib("VmHWM");
        s.fds = open_fds();
        s.renderers = renderers;
        s.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        samples.push_back(s);
        std::fprintf(stderr, "episode %d: rss %.1f MiB, %d fds, %.0f s\n", k, s.rss_mib, s.fds, s.wall_s);
      }
    }
    const Sample* at20 = nullptr;
    for (const Sample& s : samples)
      if (s.episode == 20) at20 = &s;
    const Sample& last = samples.back();
    std::printf(
        "{\n  \"scenario\": \"%s\",\n  \"episodes\": %d,\n  \"grasped\": %d,\n  \"renderer_per_episode\": %s,\n",
        scenario_file.string().c_str(), episodes, grasped, renderer_per_episode ? "true" : "false");
    std::printf("  \"samples\": [\n");
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const Sample& s = samples[i];
      std::printf(
          "    {\"episode\": %d, \"rss_mib\": %.1f, \"peak_rss_mib\": %.1f, \"open_fds\": %d, "
          "\"renderers_made\": %d, \"wall_s\": %.1f}%s\n",
          s.episode, s.rss_mib, s.peak_mib, s.fds, s.renderers, s.wall_s, i + 1 < samples.size() ? "," : "");
    }
    std::printf("  ],\n  \"rss_growth_20_to_last\": %.4f,\n  \"fd_growth_20_to_last\": %d\n}\n",
                last.rss_mib / at20->rss_mib - 1.0, last.fds - at20->fds);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "siftservo_soak: %s\n", e.what());
    return 2;
  }
}
