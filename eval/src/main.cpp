// siftservo-eval: regenerates the measurements of docs/report.md on rendered frames.
//
//   siftservo-eval [--quick] [--jobs N] [--only LIST] [--params FILE] [--out DIR] [--report FILE]
//   siftservo-eval --shard I/N [--jobs N] ...     one shard of the convergence-domain sweep
//   siftservo-eval merge [--out DIR] [--report FILE]   summarise the shards and write the report
#include "experiments.hpp"
#include "siftservo/servo/controller.hpp"
#include "visp_baseline.hpp"

#include "siftservo/sim/renderer.hpp"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

using namespace siftservo::eval;

namespace {

const char* kHelp =
    "usage: siftservo-eval [--quick] [--jobs N] [--only LIST] [--params FILE] [--out DIR] [--report FILE]\n"
    "       siftservo-eval --shard I/N [--jobs N] [--quick] [--only domain,hemisphere] [--out DIR]\n"
    "       siftservo-eval merge [--out DIR] [--report FILE]\n"
    "experiments (--only, comma-separated): gamma, scale_depth, trajectories, tilt, domain, occlusion, compute,\n"
    "  matching, hemisphere, roll, objects\n"
    "--controllers LIST: the controllers of the domain and hemisphere parts (default: all)\n"
    "defaults: --params eval/params.yaml, --out docs/report, --report docs/report.md, --jobs 1\n";

const std::vector<std::string> kOrder{"gamma",  "scale_depth", "trajectories", "tilt",
                                      "domain", "occlusion",   "compute",      "matching", "hemisphere", "roll", "objects"};

std::string read_file(const std::filesystem::path& f) {
  std::ifstream in(f);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string machine_description() {
  std::string cpu = "unknown CPU";
  std::ifstream info("/proc/cpuinfo");
  for (std::string line; std::getline(info, line);)
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  std::string renderer = "no renderer";
  try {
    siftservo::sim::EglRenderer r;
    renderer = r.description();
  } catch (const std::exception& e) {
    renderer = e.what();
  }
  return cpu + ", " + std::to_string(std::thread::hardware_concurrency()) + " hardware threads; renderer: " + renderer;
}

void write_report(const RunContext& ctx, const std::filesystem::path& report, const std::string& command) {
  std::string names;
  for (const std::string& name : kOrder) names += (names.empty() ? "" : ", ") + name;
  std::ostringstream md;
  md << "# siftservo evaluation report\n\n"
     << "Measurements of the method of Hoffmann et al. (2006) as implemented here, on frames rendered by the "
        "simulator (EGL, textured `" << ctx.params.rig.asset << "` asset on the table, " << ctx.params.rig.width << "x"
     << ctx.params.rig.height << ", lambda = " << ctx.params.rig.focal << " px, " << ctx.params.rig.noise_sigma
     << " grey levels of pixel noise), with real SIFT, the automatic feature identification of section II "
        "(" << ctx.params.rig.verification_views << " verification views) and a free-flying camera that integrates "
        "the commanded twist (the paper's 6-DOF virtual-reality setting; no arm dynamics).\n\n"
     << "- Machine: " << machine_description() << "\n"
     << "- Seed: " << ctx.params.seed << " (noise of frame k and the random starts derive from it)\n"
     << "- Parameters: `eval/params.yaml`" << "\n"
     << "- Regenerate everything: `" << command << "` (or the domain and hemisphere sweeps in shards, then `merge`: see README.md); one part: `build/eval/siftservo-eval --only NAME` "
        "(names: " << names << "); each section below names its "
        "part. CSV files of every figure are beside the PNGs in `docs/report/`.\n\n";
  // Findings: written by hand from the figures (docs/report/findings.md), kept with the data.
  if (std::filesystem::exists(ctx.out / "findings.md")) md << read_file(ctx.out / "findings.md") << "\n";
  for (const std::string& name : kOrder) {
    const auto f = ctx.out / ("section-" + name + ".md");
    if (std::filesystem::exists(f)) md << "<!-- part: " << name << " -->\n" << read_file(f);
    else md << "<!-- part: " << name << " -->\n_Part `" << name << "` has not been run for this report._\n\n";
  }
  std::ofstream out(report);
  if (!out) throw std::runtime_error("cannot write " + report.string());
  out << md.str();
  std::fprintf(stderr, "report written to %s\n", report.string().c_str());
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::filesystem::path params_file = std::filesystem::path(SIFTSERVO_SOURCE_DIR) / "eval/params.yaml";
    RunContext ctx;
    ctx.out = std::filesystem::path(SIFTSERVO_SOURCE_DIR) / "docs/report";
    std::filesystem::path report = std::filesystem::path(SIFTSERVO_SOURCE_DIR) / "docs/report.md";
    bool quick = false, merge = false, sharded = false;
    std::vector<std::string> only;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto next = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + ": missing value");
        return argv[++i];
      };
      if (a == "--help" || a == "-h") {
        std::cout << kHelp;
        return 0;
      } else if (a == "merge") {
        merge = true;
      } else if (a == "--quick") {
        quick = true;
      } else if (a == "--jobs") {
        ctx.jobs = std::stoi(next());
      } else if (a == "--shard") {
        const std::string s = next();
        const auto slash = s.find('/');
        if (slash == std::string::npos) throw std::invalid_argument("--shard: expected I/N, got '" + s + "'");
        ctx.shard = std::stoi(s.substr(0, slash));
        ctx.shards = std::stoi(s.substr(slash + 1));
        if (ctx.shards < 1 || ctx.shard < 0 || ctx.shard >= ctx.shards)
          throw std::invalid_argument("--shard: expected 0 <= I < N, got '" + s + "'");
        sharded = true;
      } else if (a == "--only") {
        std::stringstream ss(next());
        for (std::string item; std::getline(ss, item, ',');) only.push_back(item);
        for (const auto& o : only)
          if (std::find(kOrder.begin(), kOrder.end(), o) == kOrder.end())
            throw std::invalid_argument("--only: unknown experiment '" + o + "'");
      } else if (a == "--controllers") {
        std::stringstream ss(next());
        for (std::string item; std::getline(ss, item, ',');) {
          if (item != "visp" && item != "visp_pbvs" && !siftservo::servo::parse_controller(item))
            throw std::invalid_argument("--controllers: unknown controller '" + item +
                                        "' (staged, jacobian, decoupled, weighted, point, visp, visp_pbvs)");
          ctx.controllers.push_back(item);
        }
      } else if (a == "--params") {
        params_file = next();
      } else if (a == "--out") {
        ctx.out = next();
      } else if (a == "--report") {
        report = next();
      } else {
        throw std::invalid_argument("unknown argument '" + a + "' (see --help)");
      }
    }
    ctx.params = load_params(params_file, quick);
    std::filesystem::create_directories(ctx.out);
    // The sweeps that run in shards: the domain (part 6) and the hemisphere (part 11).
    auto wanted = [&only](const std::string& name) {
      return only.empty() || std::find(only.begin(), only.end(), name) != only.end();
    };
    if (merge) {
      ctx.shards = 1;
      bool any_hemisphere = false;
      for (const auto& entry : std::filesystem::directory_iterator(ctx.out))
        any_hemisphere = any_hemisphere || entry.path().filename().string().rfind("hemisphere-shard-", 0) == 0;
      if (wanted("domain"))
        std::ofstream(ctx.out / "section-domain.md")
            << "<!-- regenerate: build/eval/siftservo-eval --only domain, or --shard I/N per shard and merge (README.md) -->\n"
            << merge_domain(ctx);
      if (wanted("hemisphere") && any_hemisphere)
        std::ofstream(ctx.out / "section-hemisphere.md")
            << "<!-- regenerate: build/eval/siftservo-eval --only hemisphere, or --shard I/N per shard and merge (README.md) -->\n"
            << merge_hemisphere(ctx);
      write_report(ctx, report, "build/eval/siftservo-eval --jobs 2");
      return 0;
    }
    if (sharded) {
      if (wanted("domain")) {
        std::fprintf(stderr, "domain shard %d/%d\n", ctx.shard, ctx.shards);
        experiment_domain(ctx);
      }
      if (wanted("hemisphere")) {
        std::fprintf(stderr, "hemisphere shard %d/%d\n", ctx.shard, ctx.shards);
        experiment_hemisphere(ctx);
      }
      return 0;
    }
    const std::map<std::string, std::string (*)(const RunContext&)> experiments{
        {"gamma", experiment_gamma},   {"scale_depth", experiment_scale_depth}, {"trajectories", experiment_trajectories},
        {"tilt", experiment_tilt},     {"domain", experiment_domain},           {"hemisphere", experiment_hemisphere}, {"roll", experiment_roll},
        {"objects", experiment_objects},           {"occlusion", experiment_occlusion},
        {"compute", experiment_compute},   {"matching", experiment_matching}};
    for (const std::string& name : kOrder) {
      if (!only.empty() && std::find(only.begin(), only.end(), name) == only.end()) continue;
      const auto t0 = std::chrono::steady_clock::now();
      std::fprintf(stderr, "== %s\n", name.c_str());
      const std::string section = experiments.at(name)(ctx);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::ofstream(ctx.out / ("section-" + name + ".md"))
          << "<!-- regenerate: build/eval/siftservo-eval --only " << name << (quick ? " --quick" : "") << " (" << s
          << " s here) -->\n"
          << section;
      std::fprintf(stderr, "   %s done in %.1f s\n", name.c_str(), s);
    }
    write_report(ctx, report, "build/eval/siftservo-eval --jobs 2" + std::string(quick ? " --quick" : ""));
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "siftservo-eval: " << e.what() << "\n";
    return 2;
  }
}
