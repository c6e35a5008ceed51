// Cost of the servo core per step against the number of matched features n: the moments, each
// controller's step (moments included, as the loop calls it) and the reference side's nominal
// rows. Synthetic planar scene at 640x480, the paper's start pose halfway.
// Run: <build>/bench/siftservo_servo_core_bench [--benchmark_filter=...]
#include "siftservo/servo/controller.hpp"
#include "siftservo/servo/moments.hpp"
#include "siftservo/synth/planar_scene.hpp"

#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>

using namespace siftservo;

namespace {

struct Subset {
  std::vector<servo::Keypoint> reference;
  std::vector<servo::Keypoint> current;
  std::vector<servo::Match> matches;
  double z_ref = 0.3;
  double lambda = 600.0;
};

Subset make_subset(int n) {
  synth::PlanarSceneOptions o;
  o.intrinsics = servo::Intrinsics{600.0, 600.0, 320.0, 240.0, 640, 480};
  o.z_ref = 0.3;
  o.width = 0.3;
  o.height = 0.22;
  o.n_points = n;
  o.seed = 7;
  const synth::PlanarScene scene(o);
  const double d = std::numbers::pi / 180.0;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0.01, -0.008, -0.02);
  X.linear() = (Eigen::AngleAxisd(10 * d, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(4 * d, Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(-3 * d, Eigen::Vector3d::UnitY()))
                   .toRotationMatrix();
  const synth::Observation ref = scene.observe(Eigen::Isometry3d::Identity());
  const synth::Observation cur = scene.observe(X);
  Subset s;
  s.reference = ref.keypoints;
  s.current = cur.keypoints;
  for (std::size_t i = 0; i < ref.ids.size(); ++i)
    for (std::size_t j = 0; j < cur.ids.size(); ++j)
      if (ref.ids[i] == cur.ids[j]) s.matches.push_back({static_cast<int>(i), static_cast<int>(j), 0.0F});
  return s;
}

void BM_Moments(benchmark::State& state) {
  const Subset s = make_subset(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(servo::compute_moments(s.reference, s.current, s.matches, s.z_ref));
  state.counters["n"] = static_cast<double>(s.matches.size());
}

void BM_Step(benchmark::State& state, servo::ControllerKind kind) {
  const Subset s = make_subset(static_cast<int>(state.range(0)));
  servo::ControllerOptions o;
  o.kind = kind;
  servo::Controller controller(o, s.reference, s.z_ref, s.lambda);
  for (auto _ : state) benchmark::DoNotOptimize(controller.step(s.matches, s.current));
  state.counters["n"] = static_cast<double>(s.matches.size());
}

}  // namespace

BENCHMARK(BM_Moments)->RangeMultiplier(2)->Range(125, 2000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Step, jacobian, servo::ControllerKind::kJacobian)->RangeMultiplier(2)->Range(125, 2000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Step, decoupled, servo::ControllerKind::kDecoupled)->RangeMultiplier(2)->Range(125, 2000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Step, weighted, servo::ControllerKind::kWeighted)->RangeMultiplier(2)->Range(125, 2000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Step, point, servo::ControllerKind::kPoint)->RangeMultiplier(2)->Range(125, 2000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Step, staged, servo::ControllerKind::kStaged)->RangeMultiplier(2)->Range(125, 2000)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
