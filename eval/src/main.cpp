// siftservo-eval: regenerates the measurements of docs/report.md on rendered frames.
//
//   siftservo-eval [--quick] [--jobs N] [--only LIST] [--params FILE] [--out DIR] [--report FILE]
//   siftservo-eval --shard I/N [--jobs N] ...     one shard of the convergence-domain sweep
//   siftservo-eval merge [--out DIR] [--report FILE]   summarise the shards and write the report
// Paths are relative to the current folder (default --out eval-report, --report DIR/report.md).
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

#include "experiments.hpp"
#include "siftservo/cli/cli.hpp"
#include "siftservo/servo/controller.hpp"
#include "siftservo/servo/sift_extractor.hpp"
#include "siftservo/sim/renderer.hpp"
#include "visp_baseline.hpp"

using namespace siftservo::eval;

namespace {

const std::vector<std::string> kOrder{"gamma",     "scale_depth", "trajectories", "tilt",       "domain",
                                      "occlusion", "compute",     "matching",     "hemisphere", "roll",
                                      "objects",   "moving",      "clutter"};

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

/// The folder `out` as a link from the folder of `report` ("report" for docs/report beside
/// docs/report.md, "." when they are the same folder).
std::string link_to(const std::filesystem::path& out, const std::filesystem::path& report) {
  const auto from = std::filesystem::absolute(report).lexically_normal().parent_path();
  const auto to = std::filesystem::absolute(out).lexically_normal();
  std::string rel = to.lexically_relative(from).generic_string();
  if (rel.empty()) rel = ".";
  while (rel.size() > 1 && rel.back() == '/') rel.pop_back();
  return rel;
}

/// The sections link their figures as "report/NAME.png" (their place in the source tree, beside
/// docs/report.md); the links are rewritten to where the figures are from the report's folder.
std::string relinked(std::string section, const std::string& link) {
  if (link == "report") return section;
  const std::string from = "](report/", to = "](" + link + "/";
  for (std::size_t at = section.find(from); at != std::string::npos; at = section.find(from, at + to.size()))
    section.replace(at, from.size(), to);
  return section;
}

void write_report(const RunContext& ctx, const std::filesystem::path& report, const std::string& command) {
  const std::string link = link_to(ctx.out, report);
  const std::string where = " --out " + ctx.out.generic_string() + " --report " + report.generic_string();
  std::string names;
  for (const std::string& name : kOrder) names += (names.empty() ? "" : ", ") + name;
  std::ostringstream md;
  md << "# siftservo evaluation report\n\n"
     << "Measurements of the method of Hoffmann et al. (2006) as implemented here, on frames rendered by the "
        "simulator (EGL, textured `"
     << ctx.params.rig.asset << "` asset on the table, " << ctx.params.rig.width << "x" << ctx.params.rig.height
     << ", lambda = " << ctx.params.rig.focal << " px, " << ctx.params.rig.noise_sigma
     << " grey levels of pixel noise, " << ctx.params.rig.pixel_samples << " x " << ctx.params.rig.pixel_samples
     << " samples per pixel; the scenario-based parts 13-15 render as their scene files say, 2 x 2 by default), "
        "with real SIFT, the automatic feature identification of section II "
        "("
     << ctx.params.rig.verification_views
     << " verification views) and a free-flying camera that integrates "
        "the commanded twist (the paper's 6-DOF virtual-reality setting; no arm dynamics).\n\n"
     << "- Machine: " << machine_description() << "\n"
     << "- Seed: " << ctx.params.seed << " (noise of frame k and the random starts derive from it)\n"
     << "- Parameters: `eval/params.yaml`"
     << "\n"
     << "- Regenerate everything: `" << command
     << "` (or the domain and hemisphere sweeps in shards, then `merge`: see README.md); one part: "
        "`build/eval/siftservo-eval --only NAME"
     << where
     << "` "
        "(names: "
     << names
     << "); each section below names its "
        "part. CSV files of every figure are beside the PNGs in `"
     << link << "/`.\n\n";
  // Findings: written by hand from the figures (docs/report/findings.md), kept with the data.
  if (std::filesystem::exists(ctx.out / "findings.md")) md << read_file(ctx.out / "findings.md") << "\n";
  for (const std::string& name : kOrder) {
    const auto f = ctx.out / ("section-" + name + ".md");
    if (std::filesystem::exists(f))
      md << "<!-- part: " << name << " -->\n" << relinked(read_file(f), link);
    else
      md << "<!-- part: " << name << " -->\n_Part `" << name << "` has not been run for this report._\n\n";
  }
  std::ofstream out(report);
  if (!out)
    throw siftservo::cli::UsageError(siftservo::cli::kOutputError, report.string() + ": cannot write the report");
  out << md.str();
  std::fprintf(stderr, "report written to %s\n", report.string().c_str());
}

}  // namespace

int main(int argc, char** argv) {
  siftservo::servo::keep_sift_memory();
  namespace cli = siftservo::cli;
  try {
    std::filesystem::path params_file = std::filesystem::path(SIFTSERVO_SOURCE_DIR) / "eval/params.yaml";
    RunContext ctx;
    std::string out = "eval-report", report_arg, shard_text, only_text, controllers_text;
    bool quick = false;
    std::vector<std::string> only;
    std::string names;
    for (const std::string& name : kOrder) names += (names.empty() ? "" : ", ") + name;
    CLI::App app(
        "siftservo-eval: the measurements of the report (docs/report.md) on rendered frames. Paths are "
        "relative to the current folder; regenerate the committed report from the source tree with "
        "'build/eval/siftservo-eval --out docs/report --report docs/report.md'.",
        "siftservo-eval");
    cli::configure(app, "siftservo-eval", cli::exit_status_text(false, false));
    app.add_flag("--quick", quick, "every part at small sizes (a few minutes)");
    app.add_option("--jobs", ctx.jobs, "worker threads (one renderer each)")
        ->check(CLI::Range(1, 1024))
        ->type_name("N");
    app.add_option("--only", only_text, "some parts, comma-separated: " + names + " (the report keeps the others)")
        ->type_name("LIST");
    app.add_option("--controllers", controllers_text,
                   "the controllers of the domain and hemisphere parts: staged, jacobian, decoupled, weighted, point, "
                   "visp, visp_pbvs (default: all)")
        ->type_name("LIST");
    app.add_option("--params", params_file, "the parameters")->type_name("FILE");
    app.add_option("--out", out, "results folder (CSV, PNG, section-*.md, shard files)")->type_name("DIR");
    app.add_option("--report", report_arg, "the report written (default: DIR/report.md); its links point into DIR")
        ->type_name("FILE");
    app.add_option("--shard", shard_text, "run one shard I of N (0 <= I < N) of the domain and hemisphere sweeps")
        ->type_name("I/N");
    CLI::App* merge_command =
        app.add_subcommand("merge", "summarise the shard files in --out and write the report")->fallthrough();
    if (const auto status = cli::parse(app, argc, argv)) return *status;
    const bool merge = merge_command->parsed();
    ctx.out = out;
    const std::filesystem::path report = report_arg.empty() ? ctx.out / "report.md" : std::filesystem::path(report_arg);
    bool sharded = false;
    if (!shard_text.empty()) {
      const auto slash = shard_text.find('/');
      try {
        if (slash == std::string::npos) throw std::invalid_argument(shard_text);
        ctx.shard = std::stoi(shard_text.substr(0, slash));
        ctx.shards = std::stoi(shard_text.substr(slash + 1));
      } catch (const std::exception&) {
        throw cli::UsageError(cli::kBadInput, "--shard: expected I/N, got '" + shard_text + "'");
      }
      if (ctx.shards < 1 || ctx.shard < 0 || ctx.shard >= ctx.shards)
        throw cli::UsageError(cli::kBadInput, "--shard: expected 0 <= I < N, got '" + shard_text + "'");
      sharded = true;
    }
    if (!only_text.empty()) {
      std::stringstream ss(only_text);
      for (std::string item; std::getline(ss, item, ',');) {
        if (std::find(kOrder.begin(), kOrder.end(), item) == kOrder.end()) {
          const auto guess = cli::closest(item, kOrder);
          throw cli::UsageError(cli::kBadInput, "--only: unknown part '" + item + "'" +
                                                    (guess ? "; did you mean '" + *guess + "'?" : "") +
                                                    " (parts: " + names + ")");
        }
        only.push_back(item);
      }
    }
    if (!controllers_text.empty()) {
      std::stringstream ss(controllers_text);
      for (std::string item; std::getline(ss, item, ',');) {
        if (item != "visp" && item != "visp_pbvs" && !siftservo::servo::parse_controller(item))
          throw cli::UsageError(cli::kBadInput,
                                "--controllers: unknown controller '" + item +
                                    "' (staged, jacobian, decoupled, weighted, point, visp, visp_pbvs)");
        ctx.controllers.push_back(item);
      }
    }
    // Every path before any work.
    cli::check_input_file(params_file, "--params");
    cli::check_output_folder(ctx.out, "--out");
    cli::check_output_file(report, "--report");
    ctx.params = load_params(params_file, quick);
    const std::string where = " --out " + ctx.out.generic_string() + " --report " + report.generic_string();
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
            << "<!-- regenerate: build/eval/siftservo-eval --only domain" << where
            << ", or --shard I/N per shard and merge (README.md) -->\n"
            << merge_domain(ctx);
      if (wanted("hemisphere") && any_hemisphere)
        std::ofstream(ctx.out / "section-hemisphere.md")
            << "<!-- regenerate: build/eval/siftservo-eval --only hemisphere" << where
            << ", or --shard I/N per shard and merge (README.md) -->\n"
            << merge_hemisphere(ctx);
      write_report(ctx, report, "build/eval/siftservo-eval --jobs 2" + where);
      return 0;
    }
    if (sharded) {
      if (wanted("domain")) {
        std::fprintf(stderr, "domain shard %d of 0..%d\n", ctx.shard, ctx.shards - 1);
        ctx.progress_label = "domain shard " + std::to_string(ctx.shard) + ": servo runs";
        experiment_domain(ctx);
      }
      if (wanted("hemisphere")) {
        std::fprintf(stderr, "hemisphere shard %d of 0..%d\n", ctx.shard, ctx.shards - 1);
        ctx.progress_label = "hemisphere shard " + std::to_string(ctx.shard) + ": servo runs";
        experiment_hemisphere(ctx);
      }
      return 0;
    }
    const std::map<std::string, std::string (*)(const RunContext&)> experiments{
        {"gamma", experiment_gamma},
        {"scale_depth", experiment_scale_depth},
        {"trajectories", experiment_trajectories},
        {"tilt", experiment_tilt},
        {"domain", experiment_domain},
        {"hemisphere", experiment_hemisphere},
        {"roll", experiment_roll},
        {"objects", experiment_objects},
        {"moving", experiment_moving},
        {"clutter", experiment_clutter},
        {"occlusion", experiment_occlusion},
        {"compute", experiment_compute},
        {"matching", experiment_matching}};
    for (const std::string& name : kOrder) {
      if (!only.empty() && std::find(only.begin(), only.end(), name) == only.end()) continue;
      const auto t0 = std::chrono::steady_clock::now();
      std::fprintf(stderr, "== part %s\n", name.c_str());
      ctx.progress_label = name + ": " +
                           (name == "gamma" || name == "scale_depth"                     ? "rendered views"
                            : name == "objects" || name == "moving" || name == "clutter" ? "grasp episodes"
                                                                                         : "servo runs");
      const std::string section = experiments.at(name)(ctx);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::ofstream(ctx.out / ("section-" + name + ".md"))
          << "<!-- regenerate: build/eval/siftservo-eval --only " << name << (quick ? " --quick" : "") << where << " ("
          << s << " s here) -->\n"
          << section;
      std::fprintf(stderr, "   %s done in %.1f s\n", name.c_str(), s);
    }
    write_report(ctx, report, "build/eval/siftservo-eval --jobs 2" + std::string(quick ? " --quick" : "") + where);
    return 0;
  } catch (const siftservo::cli::UsageError& e) {
    return siftservo::cli::report("siftservo-eval", e);
  } catch (const std::exception& e) {
    std::cerr << "siftservo-eval: " << e.what() << "\n";
    return 2;
  }
}
