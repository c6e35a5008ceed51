// Part 9: compute. The full-frame and the fast perception pipelines side by side (stage times per
// frame, compare_pipelines and pipeline_json, also used by bench/pipeline_bench.cpp), the same
// starts of the convergence domain through both, and the ViSP step comparison; step_fixture for the
// controller-step benchmarks.
#include <algorithm>
#include <opencv2/core/utility.hpp>
#include <sstream>
#include <tuple>

#include "harness.hpp"
#include "siftservo/servo/identification.hpp"
#include "siftservo/synth/planar_scene.hpp"
#include "visp_baseline.hpp"

namespace siftservo::eval {

namespace {

servo::TrackerOptions full_frame_pipeline() {
  servo::TrackerOptions o;
  o.sift_period = 1;        // SIFT every frame ...
  o.full_frame_period = 1;  // ... on the whole frame
  o.max_features = 0;       // every match
  return o;
}

PipelineStages stages_of(const EpisodeResult& r) {
  PipelineStages s;
  const double n = std::max(1, r.times.frames);
  s.frames = r.times.frames;
  s.sift_frames = r.times.sift_frames;
  s.render = {r.times.render.cpu_ms / n, r.times.render.wall_ms / n};
  s.sift = {r.times.sift.cpu_ms / n, r.times.sift.wall_ms / n};
  s.match = {r.times.match.cpu_ms / n, r.times.match.wall_ms / n};
  s.track = {r.times.track.cpu_ms / n, r.times.track.wall_ms / n};
  s.control = {r.times.control.cpu_ms / n, r.times.control.wall_ms / n};
  s.loop = {s.sift.cpu_ms + s.match.cpu_ms + s.track.cpu_ms + s.control.cpu_ms,
            s.sift.wall_ms + s.match.wall_ms + s.track.wall_ms + s.control.wall_ms};
  s.success = r.success;
  s.iterations = r.iterations;
  s.final_mm = r.final_error.max_translation_mm();
  s.final_deg = r.final_error.max_rotation_deg();
  return s;
}

}  // namespace

StepFixture step_fixture(int n) {
  synth::PlanarSceneOptions o;
  o.intrinsics = servo::Intrinsics{600.0, 600.0, 320.0, 240.0, 640, 480};
  o.z_ref = 0.3;
  o.width = 0.3;
  o.height = 0.22;
  o.n_points = n;
  o.seed = 7;
  const synth::PlanarScene scene(o);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0.01, -0.008, -0.02);
  X.linear() =
      (Eigen::AngleAxisd(10 * kDeg, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(4 * kDeg, Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(-3 * kDeg, Eigen::Vector3d::UnitY()))
          .toRotationMatrix();
  const synth::Observation ref = scene.observe(Eigen::Isometry3d::Identity());
  const synth::Observation cur = scene.observe(X);
  StepFixture f;
  f.reference = ref.keypoints;
  f.current = cur.keypoints;
  for (std::size_t i = 0; i < ref.ids.size(); ++i)
    for (std::size_t j = 0; j < cur.ids.size(); ++j)
      if (ref.ids[i] == cur.ids[j]) f.matches.push_back({static_cast<int>(i), static_cast<int>(j), 0.0F});
  return f;
}

std::vector<PipelineComparison> compare_pipelines(const Params& p) {
  std::vector<PipelineComparison> out;
  cv::setNumThreads(1);
  for (const auto& [w, h, f] : {std::tuple{320, 240, 300.0}, std::tuple{640, 480, 600.0}}) {
    RigOptions ro = p.rig;
    ro.width = w;
    ro.height = h;
    ro.focal = f;
    sim::EglRenderer renderer;
    Rig rig(ro, renderer);
    PipelineComparison c;
    c.width = w;
    c.height = h;
    c.model_features = static_cast<int>(rig.model().features.size());
    for (const bool fast : {false, true}) {
      EpisodeOptions eo;  // the paper's start
      eo.max_iterations = p.iterations;
      eo.keep_log = false;
      eo.tracker = fast ? servo::TrackerOptions{} : full_frame_pipeline();
      const EpisodeResult r = rig.run(eo, make_controller(rig, p, "staged"));
      (fast ? c.fast : c.full) = stages_of(r);
    }
    {
      // The full-frame loop with SIFT at the servo's speed: every frame searched and matched, but
      // in the predicted region of the object (a crop with a margin), from the first octave the
      // model's features need, on both cores.
      EpisodeOptions eo;
      eo.max_iterations = p.iterations;
      eo.keep_log = false;
      servo::TrackerOptions t = full_frame_pipeline();
      t.full_frame_period = 0;  // the whole frame only without a prediction
      eo.tracker = t;
      // Teaching's choice for this model (servo::choose_first_octave of its verified features).
      c.first_octave = servo::choose_first_octave(rig.model().features, 0.25, 40, &c.doubled_octave_share);
      cv::setNumThreads(2);
      eo.first_octave = c.first_octave;
      c.full_fast = stages_of(rig.run(eo, make_controller(rig, p, "staged")));
      // The same from the frame's own resolution whatever the model says (what skipping the
      // doubled octave costs this model).
      eo.first_octave = 0;
      c.full_octave0 = stages_of(rig.run(eo, make_controller(rig, p, "staged")));
      cv::setNumThreads(1);
    }
    c.overhead_over_sift = (c.full.match.cpu_ms + c.full.control.cpu_ms) / c.full.sift.cpu_ms;
    c.overhead_over_fast_sift = (c.full_fast.match.wall_ms + c.full_fast.control.wall_ms) / c.full_fast.sift.wall_ms;
    c.full_frame_speedup = c.full.loop.wall_ms / c.full_fast.loop.wall_ms;
    c.loop_speedup = c.full.loop.cpu_ms / c.fast.loop.cpu_ms;
    out.push_back(c);
  }
  return out;
}

std::string pipeline_json(const std::vector<PipelineComparison>& comparisons) {
  std::ostringstream j;
  const auto stage = [&j](const char* name, const StageMs& s, bool comma) {
    j << "\"" << name << "\": {\"cpu_ms\": " << fmt("%.3f", s.cpu_ms) << ", \"wall_ms\": " << fmt("%.3f", s.wall_ms)
      << "}" << (comma ? ", " : "");
  };
  const auto pipeline = [&](const char* name, const PipelineStages& s, bool comma) {
    j << "    \"" << name << "\": {\"frames\": " << s.frames << ", \"sift_frames\": " << s.sift_frames << ", ";
    stage("render", s.render, true);
    stage("sift", s.sift, true);
    stage("match", s.match, true);
    stage("track", s.track, true);
    stage("moments_and_control", s.control, true);
    stage("loop", s.loop, true);
    j << "\"loop_rate_hz\": " << fmt("%.2f", 1000.0 / s.loop.cpu_ms)
      << ", \"success\": " << (s.success ? "true" : "false") << ", \"iterations\": " << s.iterations
      << ", \"final_error_mm\": " << fmt("%.4f", s.final_mm) << ", \"final_error_deg\": " << fmt("%.4f", s.final_deg)
      << "}" << (comma ? "," : "") << "\n";
  };
  j << "[\n";
  for (std::size_t k = 0; k < comparisons.size(); ++k) {
    const PipelineComparison& c = comparisons[k];
    j << "  {\n    \"resolution\": \"" << c.width << "x" << c.height
      << "\",\n    \"model_features\": " << c.model_features << ",\n";
    pipeline("full_frame", c.full, true);
    pipeline("full_frame_fast_sift", c.full_fast, true);
    pipeline("full_frame_first_octave_0", c.full_octave0, true);
    pipeline("fast", c.fast, true);
    j << "    \"first_octave\": " << c.first_octave
      << ", \"doubled_octave_share\": " << fmt("%.3f", c.doubled_octave_share) << ",\n";
    j << "    \"full_frame_speedup_over_default_sift\": " << fmt("%.3f", c.full_frame_speedup)
      << ",\n    \"overhead_over_fast_sift\": " << fmt("%.4f", c.overhead_over_fast_sift)
      << ",\n    \"first_octave_0_speedup_over_default_sift\": "
      << fmt("%.3f", c.full.loop.wall_ms / c.full_octave0.loop.wall_ms) << ",\n";
    j << "    \"overhead_over_sift\": " << fmt("%.4f", c.overhead_over_sift)
      << ",\n    \"loop_speedup\": " << fmt("%.3f", c.loop_speedup) << "\n  }"
      << (k + 1 < comparisons.size() ? "," : "") << "\n";
  }
  j << "]\n";
  return j.str();
}

std::string experiment_compute(const RunContext& ctx) {
  const Params& p = ctx.params;
  std::ostringstream md;
  const std::vector<PipelineComparison> comparisons = compare_pipelines(p);
  md << "## 9. Compute\n\nThe paper's start, the staged controller, one thread for OpenCV; mean CPU time per frame and "
        "stage on this machine (render is the simulator's and not part of the loop; 'moments + control' is the "
        "controller's step, which forms the moments once). Full frame: SIFT on the whole frame every frame, "
        "matching around the predicted positions. Fast: servo::FeatureTracker (SIFT in the predicted region every "
     << servo::TrackerOptions{}.sift_period << "th frame, at most " << servo::TrackerOptions{}.max_features
     << " of the matched features tracked by Lucas-Kanade between). Printed as JSON by "
        "`build/bench/siftservo_pipeline_bench --json`.\n\n"
     << "| resolution | pipeline | SIFT frames | render [ms] | SIFT [ms] | match [ms] | track [ms] | moments + control "
        "[ms] "
        "| loop [ms] | loop rate [Hz] | final error mm / deg |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const PipelineComparison& c : comparisons) {
    for (const bool fast : {false, true}) {
      const PipelineStages& s = fast ? c.fast : c.full;
      md << "| " << c.width << "x" << c.height << " | " << (fast ? "fast" : "full frame") << " | " << s.sift_frames
         << " of " << s.frames << " | " << fmt("%.2f", s.render.cpu_ms) << " | " << fmt("%.2f", s.sift.cpu_ms) << " | "
         << fmt("%.3f", s.match.cpu_ms) << " | " << fmt("%.3f", s.track.cpu_ms) << " | "
         << fmt("%.3f", s.control.cpu_ms) << " | " << fmt("%.2f", s.loop.cpu_ms) << " | "
         << fmt("%.1f", 1000.0 / s.loop.cpu_ms) << " | "
         << (s.success ? fmt("%.3f", s.final_mm) + " / " + fmt("%.3f", s.final_deg) : std::string("fail")) << " |\n";
    }
  }
  md << "\nThe full-frame loop with faster SIFT (wall time, two OpenCV threads; `full_frame_fast_sift` and "
        "`full_frame_first_octave_0` in the benchmark's JSON): every frame searched and matched, but SIFT on the "
        "predicted region of the object with a "
     << servo::TrackerOptions{}.crop_margin
     << " px margin (the whole frame without a prediction), from the first octave the model's verified features "
        "need (servo::choose_first_octave: 0 where at most a quarter come from OpenCV's doubled octave), and the "
        "same from octave 0 whatever the model says.\n\n"
     << "| resolution | SIFT | model's features from the doubled octave | SIFT [ms] | loop [ms] | speedup over "
        "default SIFT | overhead / SIFT | iterations | final error mm / deg |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const PipelineComparison& c : comparisons) {
    const auto row = [&](const char* name, const PipelineStages& s, int octave) {
      md << "| " << c.width << "x" << c.height << " | " << name << " (first octave " << octave << ") | "
         << fmt("%.0f", 100.0 * c.doubled_octave_share) << " % | " << fmt("%.2f", s.sift.wall_ms) << " | "
         << fmt("%.2f", s.loop.wall_ms) << " | " << fmt("%.2f", c.full.loop.wall_ms / s.loop.wall_ms) << " | "
         << fmt("%.3f", (s.match.wall_ms + s.control.wall_ms) / s.sift.wall_ms) << " | " << s.iterations << " | "
         << (s.success ? fmt("%.3f", s.final_mm) + " / " + fmt("%.3f", s.final_deg) : std::string("fail")) << " |\n";
    };
    row("crop, the model's octave, 2 threads", c.full_fast, c.first_octave);
    row("crop, 2 threads", c.full_octave0, 0);
  }
  md << "\n| resolution | servo overhead / SIFT (full frame: match + moments + control over SIFT) | loop speedup (fast "
        "over full "
        "frame) |\n|---|---|---|\n";
  for (const PipelineComparison& c : comparisons)
    md << "| " << c.width << "x" << c.height << " | " << fmt("%.3f", c.overhead_over_sift) << " | "
       << fmt("%.2f", c.loop_speedup) << " |\n";

  // The same starts of the convergence domain (part 6) through both pipelines.
  const int n = std::min(p.pipeline_domain_starts, p.domain_starts);
  if (n > 0) {
    std::vector<EpisodeResult> runs(static_cast<std::size_t>(2 * n));
    parallel_for(2 * n, ctx, p.rig, [&](int k, Rig& rig) {
      EpisodeOptions eo;
      domain_start(p, k / 2, eo.start);
      eo.max_iterations = p.iterations;
      eo.keep_log = false;
      eo.tracker = k % 2 == 1 ? servo::TrackerOptions{} : full_frame_pipeline();
      runs[static_cast<std::size_t>(k)] = rig.run(eo, make_controller(rig, p, "staged"));
    });
    int full_ok = 0;
    int fast_ok = 0;
    int both = 0;
    double full_frames = 0.0;
    double fast_frames = 0.0;
    for (int i = 0; i < n; ++i) {
      const EpisodeResult& a = runs[static_cast<std::size_t>(2 * i)];
      const EpisodeResult& b = runs[static_cast<std::size_t>(2 * i + 1)];
      full_ok += a.success ? 1 : 0;
      fast_ok += b.success ? 1 : 0;
      both += a.success && b.success ? 1 : 0;
      full_frames += a.iterations;
      fast_frames += b.iterations;
    }
    md << "\nThe first " << n << " starts of the convergence domain (part 6), " << p.rig.width << "x" << p.rig.height
       << ", the staged controller, the same starts through both pipelines:\n\n| pipeline | successes | mean "
          "iterations |\n"
          "|---|---|---|\n| full frame | "
       << full_ok << " of " << n << " | " << fmt("%.1f", full_frames / n) << " |\n| fast | " << fast_ok << " of " << n
       << " | " << fmt("%.1f", fast_frames / n) << " |\n\n(" << both << " starts succeed with both.)\n";
  }
  md << "\n" << visp_step_comparison() << "\n";
  return md.str();
}

}  // namespace siftservo::eval
