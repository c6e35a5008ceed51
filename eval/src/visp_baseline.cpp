#include "visp_baseline.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <sstream>

#include "experiments.hpp"
#include "siftservo/servo/tracker.hpp"
#include "visp_law.hpp"

namespace siftservo::eval {

bool visp_available() { return true; }
std::string visp_version() { return SIFTSERVO_VISP_VERSION; }

TwistFunction make_visp_controller(const servo::ReferenceModel& model, double gain, const servo::Vector6d& saturation) {
  auto reference = std::make_shared<std::vector<servo::Keypoint>>(model.features.keypoints);
  const double lambda = model.intrinsics.lambda();
  const double z_ref = model.z_ref;
  return std::make_shared<FunctionLaw>([reference, lambda, z_ref, gain, saturation](
                                           const servo::MatchSet& matched, std::span<const servo::Keypoint> current) {
    const std::span<const servo::Match> matches = matched.matches;
    servo::ControlOutput out;
    out.diagnostics.matched = static_cast<int>(matches.size());
    if (matches.size() < 3) {
      out.diagnostics.hold(servo::HoldReason::kTooFewPoints, "fewer than 3 points");
      return out;
    }
    std::vector<VispPoint> points;
    double sum_sq = 0.0;
    for (const servo::Match& m : matches) {
      const servo::Keypoint& c = current[static_cast<std::size_t>(m.current)];
      const servo::Keypoint& r = (*reference)[static_cast<std::size_t>(m.reference)];
      points.push_back({c.u / lambda, c.v / lambda, z_ref * r.sigma / c.sigma, r.u / lambda, r.v / lambda, z_ref});
      sum_sq += (c.u - r.u) * (c.u - r.u) + (c.v - r.v) * (c.v - r.v);
    }
    double v[6];
    visp_control_law(points, gain, v);
    for (int k = 0; k < 6; ++k) {
      double value = v[k];
      if (saturation(k) > 0.0) value = std::clamp(value, -saturation(k), saturation(k));
      out.twist.value(k) = value;
    }
    out.diagnostics.used = static_cast<int>(matches.size());
    out.diagnostics.point_error_rms = std::sqrt(sum_sq / static_cast<double>(matches.size()));
    return out;
  });
}

TwistFunction make_visp_pbvs_controller(const servo::ReferenceModel& model, double gain,
                                        const servo::Vector6d& saturation) {
  auto reference = std::make_shared<std::vector<servo::Keypoint>>(model.features.keypoints);
  const double lambda = model.intrinsics.lambda();
  const double z_ref = model.z_ref;
  const servo::FacePlane plane = model.face_plane();
  return std::make_shared<FunctionLaw>([reference, lambda, z_ref, plane, gain, saturation](
                                           const servo::MatchSet& matched, std::span<const servo::Keypoint> current) {
    servo::ControlOutput out;
    const std::span<const servo::Match> matches = matched.matches;
    out.diagnostics.matched = static_cast<int>(matches.size());
    if (!matched.verified || matches.size() < 8) {
      out.diagnostics.hold(servo::HoldReason::kTooFewVerified, "fewer than 8 verified matches");
      return out;
    }
    std::vector<VispPoint> points;
    for (const servo::Match& m : matches) {
      const servo::Keypoint& c = current[static_cast<std::size_t>(m.current)];
      const servo::Keypoint& r = (*reference)[static_cast<std::size_t>(m.reference)];
      points.push_back({c.u / lambda, c.v / lambda, z_ref, r.u / lambda, r.v / lambda, z_ref});
    }
    const double normal[3] = {plane.normal.x(), plane.normal.y(), plane.normal.z()};
    double v[6];
    if (!visp_pbvs_control_law(points, normal, plane.distance, gain, v)) {
      out.diagnostics.hold(servo::HoldReason::kPoseFailed, "homography decomposition failed");
      return out;
    }
    for (int k = 0; k < 6; ++k) {
      double value = v[k];
      if (saturation(k) > 0.0) value = std::clamp(value, -saturation(k), saturation(k));
      out.twist.value(k) = value;
    }
    out.diagnostics.used = static_cast<int>(matches.size());
    return out;
  });
}

std::string visp_step_comparison() {
  std::ostringstream md;
  md << "The point controller's step (classical IBVS over n matched points: stacked interaction matrix at the mean "
        "of current and desired, least squares) against ViSP " SIFTSERVO_VISP_VERSION
        "'s vpServo for the same points "
        "(vpFeaturePoint each, MEAN interaction matrix, pseudo-inverse; the task built each step, as a changing "
        "matched "
        "subset needs). Synthetic planar scene at 640x480, CPU time per step, minimum of 5 repeats.\n\n"
        "| n | ours [us] | vpServo [us] | ours / vpServo |\n|---|---|---|---|\n";
  for (const int n : {100, 250, 500, 1000, 2000}) {
    const StepFixture f = step_fixture(n);
    servo::ControllerOptions o;
    o.kind = servo::ControllerKind::kPoint;
    servo::Controller controller(o, f.reference, f.z_ref, f.lambda);
    std::vector<VispPoint> points;
    for (const servo::Match& m : f.matches) {
      const servo::Keypoint& r = f.reference[static_cast<std::size_t>(m.reference)];
      const servo::Keypoint& c = f.current[static_cast<std::size_t>(m.current)];
      points.push_back(
          {c.u / f.lambda, c.v / f.lambda, f.z_ref * r.sigma / c.sigma, r.u / f.lambda, r.v / f.lambda, f.z_ref});
    }
    const int reps = n >= 1000 ? 20 : 100;
    const auto best_of = [&](const std::function<void()>& step) {
      double best = INFINITY;
      for (int r = 0; r < 5; ++r) {
        servo::StageTime t;
        {
          const servo::StageClock clock(t);
          for (int k = 0; k < reps; ++k) step();
        }
        best = std::min(best, 1e3 * t.cpu_ms / reps);
      }
      return best;
    };
    double twist[6];
    const double ours = best_of([&] { (void)controller.step(servo::verified(f.matches), f.current); });
    const double visp = best_of([&] { visp_control_law(points, 0.25, twist); });
    char line[160];
    std::snprintf(line, sizeof line, "| %zu | %.1f | %.1f | %.2f |\n", f.matches.size(), ours, visp, ours / visp);
    md << line;
  }
  return md.str();
}

}  // namespace siftservo::eval
