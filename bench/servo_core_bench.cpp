// Cost of the servo core per step against the number of matched features n: the moments, each
// controller's step (moments included, as the loop calls it). The compute part's synthetic fixture
// (eval::step_fixture: a planar scene at 640x480, the camera off the reference pose).
// Run: <build>/bench/siftservo_servo_core_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <cmath>

#include "experiments.hpp"
#include "siftservo/servo/controller.hpp"
#include "siftservo/servo/moments.hpp"
#include "siftservo/servo/sift_extractor.hpp"

using namespace siftservo;

namespace {

void BM_Moments(benchmark::State& state) {
  const eval::StepFixture s = eval::step_fixture(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(servo::compute_moments(s.reference, s.current, s.matches, s.z_ref));
  state.counters["n"] = static_cast<double>(s.matches.size());
}

void BM_Step(benchmark::State& state, servo::ControllerKind kind) {
  const eval::StepFixture s = eval::step_fixture(static_cast<int>(state.range(0)));
  servo::ControllerOptions o;
  o.kind = kind;
  servo::Controller controller(o, s.reference, s.z_ref, s.lambda);
  for (auto _ : state) benchmark::DoNotOptimize(controller.step(servo::verified(s.matches), s.current));
  state.counters["n"] = static_cast<double>(s.matches.size());
}

}  // namespace

BENCHMARK(BM_Moments)->RangeMultiplier(2)->Range(125, 2000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Step, jacobian, servo::ControllerKind::kJacobian)
    ->RangeMultiplier(2)
    ->Range(125, 2000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Step, decoupled, servo::ControllerKind::kDecoupled)
    ->RangeMultiplier(2)
    ->Range(125, 2000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Step, weighted, servo::ControllerKind::kWeighted)
    ->RangeMultiplier(2)
    ->Range(125, 2000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Step, point, servo::ControllerKind::kPoint)
    ->RangeMultiplier(2)
    ->Range(125, 2000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Step, staged, servo::ControllerKind::kStaged)
    ->RangeMultiplier(2)
    ->Range(125, 2000)
    ->Unit(benchmark::kMillisecond);
// As the project's executables do: the large buffers stay in the heap between steps.
int main(int argc, char** argv) {
  servo::keep_sift_memory();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
