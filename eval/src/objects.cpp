// Part 13 of the evaluation: perception on objects and light nobody tuned for. Each object is a
// full grasp episode of the demonstrator (Bullet physics, EGL rendering, SIFT, the default
// controller, the grasp sequencer): taught once, then servoed and grasped from several seeded
// starts. Objects differ in texture (rich, sparse, repetitive, one word, photo-like 1/f prints),
// shape (boxes, a can, the third-party Collada duck and glTF BoxTextured), light (normal, dim, a
// change during the run) and camera noise.
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <opencv2/core/utility.hpp>
#include <random>
#include <sstream>

#include "experiments.hpp"
#include "siftservo/demo/episode.hpp"
#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"
#include "siftservo/grasp/sequencer.hpp"
#include "siftservo/servo/task_space.hpp"
#include "siftservo/sim/renderer.hpp"

namespace siftservo::eval {
namespace {

constexpr double kRad = 3.14159265358979323846 / 180.0;  // one degree (the capture column)

struct ObjectCase {
  std::string name;     ///< row name
  std::string texture;  ///< what kind of print
  std::string shape;
  std::string light;   ///< normal | dim | change
  double noise = 0.0;  ///< grey levels
  std::string object;  ///< the YAML of the object's mapping (without name and pose)
  std::string rpy = "[-90, 0, 0]";
};

std::string light_yaml(const std::string& light) {
  if (light == "dim") return "lights:\n  - {direction: [0.3, 0.4, -1.0], intensity: 0.25}\nambient: 0.12\n";
  if (light == "change")
    return "lights:\n  - direction: [0.3, 0.4, -1.0]\n    intensity: 0.75\n    keyframes:\n"
           "      - {t: 0, intensity: 0.75, direction: [0.3, 0.4, -1.0]}\n"
           "      - {t: 8, intensity: 0.3, direction: [-0.6, 0.1, -0.8]}\nambient: 0.3\n";
  return "lights:\n  - {direction: [0.3, 0.4, -1.0], intensity: 0.75}\nambient: 0.35\n";
}

std::string scenario_yaml(const ObjectCase& c, std::uint64_t seed, const double start[6]) {
  std::ostringstream y;
  y.precision(10);
  y << "seed: " << seed << "\n"
    << "physics: {time_step: 0.004166666666666667, settle_time: 0.5}\n"
    << "table: {asset: table, top_height: 0.75}\n"
    << "objects:\n  - {name: target, " << c.object << ", on_table: true, pose: {xyz: [0.0, 0.0, 0], rpy_deg: " << c.rpy
    << "}}\n"
    << "camera: {fx: 300, width: 320, height: 240, near: 0.01, far: 5.0}\n"
    << light_yaml(c.light) << "noise: {sigma: " << c.noise << "}\n"
    << "episode:\n  targets: [target]\n"
    << "  start:\n    displacement: {xyz_mm: [" << start[0] << ", " << start[1] << ", " << start[2] << "], rpy_deg: ["
    << start[3] << ", " << start[4] << ", " << start[5] << "]}\n"
    << "  control: {period: 0.3333333333333333, latency: 0.3, max_steps: 150}\n"
    << "  sequencer: {tolerance: capture, drop: {xyz: [0.0, 0.30, 0.95]}}\n";
  return y.str();
}

std::vector<ObjectCase> object_cases() {
  const std::string box = "mass: 0.12, shape: box";
  const std::string duck =
      "mesh: /usr/share/assimp/models/Collada/duck.dae, scale: 0.05, up_axis: y, recentre: true, "
      "mass: 0.1, shape: hull";
  const std::string cube =
      "mesh: /usr/share/assimp/models/glTF2/BoxTextured-glTF/BoxTextured.gltf, scale: 0.06, "
      "up_axis: y, recentre: true, mass: 0.1, shape: box";
  const std::string truck =
      "mesh: /usr/share/assimp/models/glTF/CesiumMilkTruck/CesiumMilkTruck.gltf, scale: 0.025, up_axis: y, "
      "recentre: true, mass: 0.15, shape: fine_hull";
  return {
      {"tea box", "rich", "box", "normal", 0.0, "asset: tea_box, scale: 0.8, " + box},
      {"cereal box", "rich", "box", "normal", 1.0, "asset: cereal_box, scale: 0.5, mass: 0.2, shape: box"},
      {"book", "rich", "flat box", "normal", 3.0, "asset: book, scale: 0.7, mass: 0.3, shape: box", "[0, 0, 0]"},
      {"soup can", "label and lid", "cylinder", "normal", 1.0, "asset: soup_can, mass: 0.3, shape: cylinder",
       "[0, 0, 0]"},
      {"photo print", "photo-like (1/f)", "box", "normal", 1.0, "asset: photo_box, " + box},
      {"photo print, dim", "photo-like (1/f)", "box", "dim", 2.0, "asset: photo_box, " + box},
      {"tea box, dim", "rich", "box", "dim", 2.0, "asset: tea_box, scale: 0.8, " + box},
      {"cereal box, light change", "rich", "box", "change", 1.0,
       "asset: cereal_box, scale: 0.5, mass: 0.2, shape: box"},
      {"sparse print", "sparse", "box", "normal", 1.0, "asset: sparse_box, " + box},
      {"tiled print", "repetitive", "box", "normal", 1.0, "asset: tiled_box, " + box},
      {"one word", "one word", "box", "normal", 1.0, "asset: word_box, " + box},
      {"word and label", "a word and a label", "box", "normal", 1.0, "asset: label_box, " + box},
      {"soup can on its side", "curved label", "cylinder (not planar)", "normal", 1.0,
       "asset: soup_can, mass: 0.3, shape: cylinder", "[90, 0, 90]"},
      {"duck (Collada)", "third-party", "non-planar mesh", "normal", 1.0, duck, "[0, 0, 0]"},
      {"BoxTextured (glTF)", "third-party logo", "box", "normal", 1.0, cube, "[0, 0, 0]"},
      {"photo print, noise 3", "photo-like (1/f)", "box", "normal", 3.0, "asset: photo_box, " + box},
      {"toy truck (glTF)", "third-party", "vehicle (not planar)", "normal", 1.0, truck, "[0, 0, 0]"},
  };
}

std::string fmt_share(int part, int whole) {
  char text[32];
  std::snprintf(text, sizeof text, "%.0f %%", whole > 0 ? 100.0 * part / whole : 0.0);
  return text;
}

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

std::string slug(const std::string& name) {
  std::string out;
  for (const char ch : name) {
    if (std::isalnum(static_cast<unsigned char>(ch)))
      out += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    else if (!out.empty() && out.back() != '_')
      out += '_';
  }
  while (!out.empty() && out.back() == '_') out.pop_back();
  return out;
}

struct Run {
  bool taught = false;
  int features = 0;    ///< verified SIFT features (the model's, or before its edge model replaced them)
  bool edges = false;  ///< tracked by its mesh's edges (teach.edge_tracking_below)
  std::size_t edge_triangles = 0;
  std::string sift;  ///< teaching's SIFT choice
  bool converged = false;
  bool grasped = false;
  bool false_convergence = false;  ///< converged with the true grasp frame outside the capture region
  bool grasp_inside = false;       ///< the true grasp frame inside the capture region at the approach
  grasp::CaptureRegion capture;    ///< the target's capture region (teaching)
  double error_mm = 0.0, error_deg = 0.0;
  int iterations = 0;
  std::string failure;
};

}  // namespace

std::string experiment_objects(const RunContext& ctx) {
  const Params& p = ctx.params;
  const std::vector<ObjectCase> cases = object_cases();
  const int starts = std::max(1, p.object_starts);
  cv::setNumThreads(1);
  sim::EglRenderer renderer;
  std::vector<std::vector<Run>> runs(cases.size());
  const auto begin = std::chrono::steady_clock::now();
  for (std::size_t c = 0; c < cases.size(); ++c) {
    std::mt19937_64 rng(p.seed * 7919ULL + c);
    std::uniform_real_distribution<double> xy(-30.0, 30.0), z(-20.0, 40.0), tilt(-12.0, 12.0), roll(-60.0, 60.0);
    // Models go to a temporary folder (they are not results; the scenarios kept reproduce them).
    const std::filesystem::path models = std::filesystem::temp_directory_path() /
                                         ("siftservo-objects-" + std::to_string(::getpid())) / std::to_string(c);
    std::filesystem::remove_all(models);
    for (int s = 0; s < starts; ++s) {
      const double start[6] = {xy(rng), xy(rng), z(rng), tilt(rng), tilt(rng), roll(rng)};
      Run r;
      try {
        // Each episode's scenario is kept: `siftservo run FILE` reproduces the row.
        const std::string yaml = scenario_yaml(cases[c], p.seed + static_cast<std::uint64_t>(s), start);
        const std::filesystem::path file =
            ctx.out / "objects-scenarios" / (slug(cases[c].name) + "-" + std::to_string(s + 1) + ".yaml");
        std::filesystem::create_directories(file.parent_path());
        std::ofstream(file) << "# siftservo-eval part 13 (objects): " << cases[c].name << ", start " << s + 1 << "\n"
                            << yaml;
        const demo::Scenario scenario = demo::parse_scenario(yaml, file);
        std::ostringstream teach_log;
        const auto taught = demo::teach_scenario(scenario, renderer, models, true, &teach_log);
        r.taught = true;
        const servo::ReferenceModel& model = taught.front().model;
        r.edges = model.edges.has_value();
        r.edge_triangles = r.edges ? model.edges->triangles.size() : 0U;
        r.features = r.edges ? model.report.after_verification : static_cast<int>(model.features.size());
        if (!taught.front().sift_report.empty()) r.sift = taught.front().sift_report;
        const demo::EpisodeResult e = demo::run_episode(scenario, taught, renderer, demo::EpisodeOptions{});
        const demo::TargetOutcome& t = e.targets.front();
        r.converged = t.converged;
        r.grasped = t.grasped;
        r.iterations = t.iterations;
        r.error_mm = t.final_task_error.max_translation_mm();
        r.error_deg = t.final_task_error.max_rotation_deg();
        // False: converged with the true grasp frame outside the capture region (the stop's own
        // region), from the true task error as the camera's displacement.
        r.grasp_inside =
            grasp::inside_capture(taught.front().geometry.capture, servo::camera_displacement(t.final_task_error));
        r.false_convergence = t.converged && !r.grasp_inside;
        r.capture = taught.front().geometry.capture;
        r.failure = t.failure;
      } catch (const std::exception& error) {
        r.failure = error.what();
      }
      runs[c].push_back(r);
      if (ctx.progress) {
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
        const int done = static_cast<int>(c) * starts + s + 1;
        const int total = static_cast<int>(cases.size()) * starts;
        std::fprintf(stderr, "  objects: episode %d of %d (%s, start %d), %.0f s left\n", done, total,
                     cases[c].name.c_str(), s + 1, elapsed / done * (total - done));
      }
    }
    // Teaching's SIFT choice is reported by the first (teaching) run.
    for (Run& r : runs[c])
      if (r.sift.empty()) r.sift = runs[c].front().sift;
  }

  std::filesystem::remove_all(std::filesystem::temp_directory_path() /
                              ("siftservo-objects-" + std::to_string(::getpid())));
  std::filesystem::create_directories(ctx.out);
  std::ofstream csv(ctx.out / "objects.csv");
  if (!csv) throw std::runtime_error("cannot write " + (ctx.out / "objects.csv").string());
  csv.precision(9);
  csv << "object,texture,shape,light,noise,start,taught_features,converged,grasped,false_convergence,iterations,"
         "final_max_mm,final_max_deg,failure\n";
  std::ostringstream md;
  md << "## 13. Objects and light nobody tuned for\n\n"
     << "Full grasp episodes (physics, rendering, SIFT, the default staged controller, the sequencer) on objects that "
        "differ in texture, shape, light and camera noise, each taught once and started from "
     << starts
     << " seeded displacements (x, y +-30 mm, z -20 ... +40 mm, tilts +-12 deg, roll +-60 deg about the camera). "
        "The servo ends with the grasp stop (`episode.sequencer.tolerance: capture`): the confident estimate of the "
        "grasp frame (the point between the pads, two standard deviations) inside the capture region that teaching "
        "computes from the gripper and the object (the column: across and along the jaws, yaw). A false convergence "
        "is an approach started with the true grasp frame outside that region. Teaching adapts SIFT "
        "(the column says what it chose); an object whose teaching keeps fewer than 16 verified features "
        "(`teach.edge_tracking_below`) is tracked by its mesh's edges instead (servo::EdgeTracker: the pose of the "
        "mesh from the image's edges, started from the taught pose and the kinematics; the perception column), "
        "and one that still cannot be servoed is refused with its reason.\n\n"
     << "| object | texture | shape | light | noise | verified features (SIFT) | capture region mm / mm / deg | "
        "perception | grasped | false conv. | final error mm / deg (median) | failures |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  int total = 0, grasped = 0, false_conv = 0, refused_runs = 0;
  std::vector<std::string> refused;
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const ObjectCase& oc = cases[c];
    int g = 0, f = 0;
    std::vector<double> mm, deg;
    std::map<std::string, int> reasons;
    for (std::size_t s = 0; s < runs[c].size(); ++s) {
      const Run& r = runs[c][s];
      g += r.grasped ? 1 : 0;
      f += r.false_convergence ? 1 : 0;
      if (r.converged) {
        mm.push_back(r.error_mm);
        deg.push_back(r.error_deg);
      }
      if (!r.failure.empty()) ++reasons[r.failure];
      std::string failure = r.failure;
      for (char& ch : failure)
        if (ch == '"' || ch == '\n') ch = '\'';
      csv << '"' << oc.name << "\",\"" << oc.texture << "\",\"" << oc.shape << "\"," << oc.light << ',' << oc.noise
          << ',' << s << ',' << r.features << ',' << r.converged << ',' << r.grasped << ',' << r.false_convergence
          << ',' << r.iterations << ',' << r.error_mm << ',' << r.error_deg << ",\"" << failure << "\"\n";
    }
    const Run& first = runs[c].front();
    const bool refused_at_teaching = first.taught && !first.failure.empty() && first.failure.rfind("teaching ", 0) == 0;
    total += static_cast<int>(runs[c].size());
    grasped += g;
    false_conv += f;
    if (refused_at_teaching) {
      refused_runs += static_cast<int>(runs[c].size());
      refused.push_back(oc.name);
    }
    std::string sift = first.sift;
    if (const auto at = sift.find("chose "); at != std::string::npos)
      sift = sift.substr(at);
    else if (const auto kept = sift.find("kept "); kept != std::string::npos)
      sift = sift.substr(kept);
    std::ostringstream failures;
    for (const auto& [reason, n] : reasons) failures << (failures.tellp() > 0 ? "; " : "") << n << "x " << reason;
    std::sort(mm.begin(), mm.end());
    std::sort(deg.begin(), deg.end());
    char error[64] = "-";
    if (!mm.empty()) std::snprintf(error, sizeof error, "%.2f / %.2f", mm[mm.size() / 2], deg[deg.size() / 2]);
    char capture[64] = "-";
    if (first.taught)
      std::snprintf(capture, sizeof capture, "+-%.0f / +-%.0f / +-%.0f", 1e3 * first.capture.across,
                    1e3 * first.capture.along, first.capture.yaw / kRad);
    md << "| " << oc.name << " | " << oc.texture << " | " << oc.shape << " | " << oc.light << " | " << oc.noise << " | "
       << first.features << " (" << sift << ") | " << capture << " | "
       << (refused_at_teaching ? "none (refused)"
           : first.edges       ? "mesh edges (" + std::to_string(first.edge_triangles) + " triangles)"
                               : std::string("SIFT"))
       << " | " << g << " / " << runs[c].size() << " | " << f << " | " << error << " | "
       << (failures.str().empty() ? "-" : failures.str()) << " |\n";
  }
  const int attempted = total - refused_runs;
  md << "\nOver all " << total << " episodes: " << grasped << " grasped (" << fmt_share(grasped, total) << "), "
     << false_conv
     << " false convergences. Objects refused at teaching: " << (refused.empty() ? std::string("none") : join(refused))
     << "; over the " << attempted << " episodes of the objects taught: " << grasped << " grasped ("
     << fmt_share(grasped, attempted) << ").\n\n";
  return md.str();
}

}  // namespace siftservo::eval
