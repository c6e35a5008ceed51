// Part 15 of the evaluation: clearing cluttered trays. Seeded trays of 6-10 objects (the
// generated boxes and prints, an identical pair of tea boxes in every tray, a sparse print too
// weak to servo, in every other tray) are dropped into a tray with the physics; the demonstrator clears each with the
// default staged controller on the 6-DOF arm, choosing the next target by what can be picked now
// (episode.order auto), and drops what it grasps into a bin.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <opencv2/core/utility.hpp>
#include <sstream>

#include "experiments.hpp"
#include "siftservo/demo/episode.hpp"
#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"
#include "siftservo/sim/renderer.hpp"
#include "stats.hpp"

namespace siftservo::eval {
namespace {

struct Item {
  const char* line;  // the clutter item, flow style
  double area;       // [m^2] its footprint, for the tray's size
};

// The identical pair is in every tray, the weak print in every other one; the others are drawn.
const Item kPair{"{name: tea, asset: tea_box, scale: 0.8, mass: 0.12, shape: box, rpy_deg: [-90, 0, 0], count: 2}",
                 2 * 0.12 * 0.06};
const Item kWeak{"{name: sparse, asset: sparse_box, scale: 0.8, mass: 0.10, shape: box, rpy_deg: [-90, 0, 0]}",
                 0.12 * 0.06};
const Item kOthers[] = {
    {"{name: cereal, asset: cereal_box, scale: 0.45, mass: 0.15, shape: box, rpy_deg: [-90, 0, 0]}", 0.086 * 0.12},
    {"{name: crackers, asset: cracker_box, scale: 0.5, mass: 0.12, shape: box, rpy_deg: [-90, 0, 0]}", 0.08 * 0.105},
    {"{name: book, asset: book, scale: 0.6, mass: 0.12, shape: box}", 0.09 * 0.13},
    {"{name: photo, asset: photo_box, scale: 0.8, mass: 0.10, shape: box, rpy_deg: [-90, 0, 0]}", 0.12 * 0.06},
    {"{name: word, asset: word_box, scale: 0.8, mass: 0.10, shape: box, rpy_deg: [-90, 0, 0]}", 0.12 * 0.06},
    {"{name: small_crackers, asset: cracker_box, scale: 0.42, mass: 0.10, shape: box, rpy_deg: [-90, 0, 0]}",
     0.067 * 0.088},
    {"{name: cereal_2, asset: cereal_box, scale: 0.4, mass: 0.12, shape: box, rpy_deg: [-90, 0, 0]}", 0.076 * 0.108},
};

std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30U)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27U)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31U);
}

/// Tray t: its object count and items drawn from its seed, the tray sized to hold them loosely.
std::string tray_yaml(std::uint64_t seed, int objects, bool weak) {
  std::vector<const Item*> items{&kPair};
  if (weak) items.push_back(&kWeak);
  std::vector<const Item*> pool;
  for (const Item& i : kOthers) pool.push_back(&i);
  std::uint64_t s = seed;
  auto count = [&] {
    int n = 0;
    for (const Item* i : items) n += i == &kPair ? 2 : 1;
    return n;
  };
  while (count() < objects && !pool.empty()) {
    s = mix(s);
    const std::size_t k = s % pool.size();
    items.push_back(pool[k]);
    pool.erase(pool.begin() + static_cast<std::ptrdiff_t>(k));
  }
  double area = 0.0;
  for (const Item* i : items) area += i->area;
  // Loosely: the footprints cover about 80 % of the region, so that they touch and overlap.
  const double x = std::sqrt(area / 0.8 * 4.0 / 3.0), y = x * 0.75;
  std::ostringstream yml;
  yml.precision(6);
  yml << "seed: " << seed << "\n"
      << "physics: {time_step: 0.004166666666666667, settle_time: 0.5}\n"
      << "table: {asset: table, top_height: 0.75}\n"
      << "trays:\n  - {name: bin, centre: [-0.36, -0.22], size: [0.30, 0.26], wall_height: 0.06, colour: [0.35, 0.4, "
         "0.45]}\n"
      << "clutter:\n  centre: [0.10, -0.04]\n  size: [" << x << ", " << y << "]\n  tray: {wall_height: 0.035}\n"
      << "  tilt_deg: 8\n  items:\n";
  for (const Item* i : items) yml << "    - " << i->line << "\n";
  yml << "camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}\n"
      << "lights:\n  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}\n  - {direction: [-0.5, -0.2, -0.6], "
         "intensity: 0.2}\nambient: 0.35\nnoise: {sigma: 1.0}\n"
      << "episode:\n  robot: {model: arm6, base: {xyz: [0.0, 0.34, 0.75], rpy_deg: [0, 0, 90]}}\n  targets: all\n"
      << "  start:\n    displacement: {xyz_mm: [-20, 15, 30], rpy_deg: [4, 0, -15]}\n"
      << "  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}\n"
      << "  tracking: {enabled: true}\n"
      << "  sequencer: {tolerance: precision, lift_height: 0.10, drop: {xyz: [-0.36, -0.22, 1.0], spacing: [0.0, 0.0, "
         "0.0]}}\n";
  return yml.str();
}

/// The failure's class: its first words.
std::string failure_class(const std::string& failure) {
  for (const char* prefix : {"teaching", "not reachable", "not attempted", "servo did not converge", "SERVO", "VERIFY",
                             "CLOSE", "APPROACH", "LIFT", "PLACE", "arm"})
    if (failure.rfind(prefix, 0) == 0) return prefix;
  return failure.substr(0, std::min<std::size_t>(failure.size(), 30));
}

std::string number(double v, const char* format = "%.2f") { return table_number(v, format); }

}  // namespace

std::string experiment_clutter(const RunContext& ctx) {
  const Params& p = ctx.params;
  cv::setNumThreads(1);
  sim::EglRenderer renderer;
  const std::filesystem::path models =
      std::filesystem::temp_directory_path() / ("siftservo-clutter-" + std::to_string(::getpid()));
  std::filesystem::create_directories(ctx.out / "clutter-scenarios");
  std::ofstream csv(ctx.out / "clutter.csv");
  if (!csv) throw std::runtime_error("cannot write " + (ctx.out / "clutter.csv").string());
  csv.precision(9);
  csv << "tray,objects,target,rank,attempted,converged,grasped,final_mm,final_deg,false_convergence,"
         "neighbour_moved_mm,neighbour,visible_share,under,jaw_contacts,failure\n";
  int objects = 0, cleared = 0, attempts = 0, grasped = 0, false_conv = 0, disturbing = 0, trays_cleared = 0;
  double sim_time = 0.0, wall = 0.0;
  std::map<std::string, int> classes;
  std::ostringstream rows;
  const auto begin = std::chrono::steady_clock::now();
  const int trays = std::max(1, p.clutter_trays);
  for (int t = 0; t < trays; ++t) {
    const std::uint64_t seed = mix(p.seed * 15485863ULL + static_cast<std::uint64_t>(t));
    const int span = std::max(0, p.clutter_max_objects - p.clutter_min_objects);
    const int n = p.clutter_min_objects + static_cast<int>(mix(seed) % static_cast<std::uint64_t>(span + 1));
    // The weak print in every other tray: at least one object too weak to servo, without capping
    // every tray's share.
    const std::string yaml = tray_yaml(seed % 1000000ULL, n, t % 2 == 0);
    char name[64];
    std::snprintf(name, sizeof name, "tray-%02d.yaml", t + 1);
    const std::filesystem::path file = ctx.out / "clutter-scenarios" / name;
    std::ofstream(file) << "# siftservo-eval part 15 (clutter): tray " << t + 1 << " of " << n << " objects\n" << yaml;
    const auto t0 = std::chrono::steady_clock::now();
    int tray_grasped = 0, tray_attempts = 0, tray_disturbing = 0, tray_objects = 0, tray_cleared = 0;
    std::string tray_failures;
    try {
      std::filesystem::remove_all(models);
      const demo::Scenario scenario = demo::parse_scenario(yaml, file);
      std::ostringstream teach_log;
      const auto taught = demo::teach_scenario(scenario, renderer, models, true, &teach_log);
      const demo::EpisodeResult e = demo::run_episode(scenario, taught, renderer, demo::EpisodeOptions{});
      sim_time += e.sim_time;
      // A failed attempt is tried once more: a target may have two outcomes.
      std::map<std::string, bool> held;
      for (const demo::TargetOutcome& o : e.targets) held[o.name] = held[o.name] || o.grasped;
      tray_objects = static_cast<int>(held.size());
      for (const auto& [object, g] : held) tray_cleared += g ? 1 : 0;
      for (const demo::TargetOutcome& o : e.targets) {
        const bool attempted = o.iterations > 0;
        const double mm = o.final_task_error.max_translation_mm(), deg = o.final_task_error.max_rotation_deg();
        const bool false_convergence = o.converged && (mm > 2.0 || deg > 1.0);
        const double moved = o.disturbance ? o.disturbance->max_mm : 0.0;
        tray_attempts += attempted ? 1 : 0;
        tray_grasped += o.grasped ? 1 : 0;
        false_conv += false_convergence ? 1 : 0;
        if (attempted && moved > 10.0) ++tray_disturbing;
        if (!o.failure.empty()) {
          ++classes[failure_class(o.failure)];
          tray_failures += (tray_failures.empty() ? "" : "; ") + o.name + ": " + failure_class(o.failure);
        }
        std::string failure = o.failure;
        for (char& ch : failure)
          if (ch == '"' || ch == '\n') ch = '\'';
        auto names = [](const std::vector<std::string>& v) {
          std::string s;
          for (const auto& x : v) s += (s.empty() ? "" : " ") + x;
          return s;
        };
        csv << t + 1 << ',' << n << ',' << o.name << ',' << (o.pick ? o.pick->rank : 0) << ',' << attempted << ','
            << o.converged << ',' << o.grasped << ',' << mm << ',' << deg << ',' << false_convergence << ',' << moved
            << ',' << (o.disturbance ? o.disturbance->object : "") << ',' << (o.pick ? o.pick->visible_share : NAN)
            << ',' << (o.pick ? names(o.pick->under) : "") << ',' << (o.pick ? names(o.pick->jaw_contacts) : "")
            << ",\"" << failure << "\"\n";
      }
    } catch (const std::exception& error) {
      tray_objects = n;
      ++classes["error"];
      tray_failures = error.what();
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    wall += seconds;
    objects += tray_objects;
    cleared += tray_cleared;
    attempts += tray_attempts;
    grasped += tray_grasped;
    disturbing += tray_disturbing;
    trays_cleared += tray_cleared == tray_objects ? 1 : 0;
    rows << "| " << t + 1 << " | " << tray_objects << " | " << tray_cleared << " | " << tray_grasped << " / "
         << tray_attempts << " | " << tray_disturbing << " | " << number(seconds, "%.0f") << " | "
         << (tray_failures.empty() ? "-" : tray_failures) << " |\n";
    if (ctx.progress) {
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
      std::fprintf(stderr, "  clutter: tray %d of %d (%d objects, %d cleared), %.0f s left\n", t + 1, trays,
                   tray_objects, tray_cleared, elapsed / (t + 1) * (trays - t - 1));
    }
  }
  std::filesystem::remove_all(models);

  auto share = [](int a, int b) { return b > 0 ? number(100.0 * a / b, "%.0f") + " %" : std::string("-"); };
  std::ostringstream failures;
  for (const auto& [reason, count] : classes) failures << (failures.tellp() > 0 ? "; " : "") << count << "x " << reason;
  std::ostringstream md;
  md << "## 15. Clutter: clearing a tray\n\n"
     << trays << " seeded trays of " << p.clutter_min_objects << "-" << p.clutter_max_objects
     << " objects dropped one after another into a tray with the physics (random yaw, tilt up to 8 deg; an identical "
        "pair of tea boxes in every tray, the sparse print (too weak to servo) in every other one, the other boxes and "
        "prints drawn). The demonstrator "
        "clears each tray with the default staged controller on the 6-DOF arm (1 grey level of noise, 3 Hz "
        "look-then-move, the precision stop (named: the grasp stop is the default, but a false convergence here is "
        "2 mm or 1 deg off), and at the step limit, within four times its tolerances, the grasp stop "
        "(the "
        "grasp frame inside the gripper's capture region), the tracking pipeline: SIFT in the predicted region of the "
        "target): the "
        "next target is the one with nothing resting on it and the jaws' "
        "descent free (pre-shaped to its width and 2 cm a side, shallower where the taught depth would touch a "
        "neighbour), the most of its face in view; what it grasps goes into a bin. A refused object (teaching) "
        "counts as not cleared. An attempt is a target whose servo ran; a failed attempt is tried once more after the "
        "others. A false convergence is a convergence with "
        "the true error above 2 mm or 1 deg. A disturbing attempt moved another object more than 10 mm.\n\n"
     << "| objects | cleared | grasped per attempt | false convergences | disturbing attempts | trays cleared | "
        "simulated s per object | wall s per object |\n|---|---|---|---|---|---|---|---|\n"
     << "| " << objects << " | " << cleared << " (" << share(cleared, objects) << ") | " << grasped << " / " << attempts
     << " (" << share(grasped, attempts) << ") | " << false_conv << " | " << disturbing << " ("
     << share(disturbing, attempts) << ") | " << trays_cleared << " / " << trays << " | "
     << number(objects > 0 ? sim_time / objects : NAN, "%.1f") << " | "
     << number(objects > 0 ? wall / objects : NAN, "%.1f") << " |\n\n"
     << "Failures by class: " << (failures.str().empty() ? "none" : failures.str()) << ".\n\n"
     << "| tray | objects | cleared | grasped / attempts | disturbing | wall s | failures "
        "|\n|---|---|---|---|---|---|---|\n"
     << rows.str()
     << "\nThe trays' scenarios are kept in `clutter-scenarios/` (`siftservo run FILE` replays one; its summary.json "
        "lists the settled poses under `clutter`), every target in `clutter.csv`.\n\n"
        "![clutter](report/clutter_tray.jpg)\n\n`scenarios/clutter_tray.yaml` at 75 s (`siftservo run "
        "scenarios/clutter_tray.yaml --out OUT --video --fast-video`, OUT/episode.mp4): the fourth target, the book, "
        "in its fine phase; its label says why it was chosen; three objects are in the bin.\n\n";
  return md.str();
}

}  // namespace siftservo::eval
