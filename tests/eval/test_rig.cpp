// The evaluation rig's episode loop: a controller that holds for too few features is waiting (and
// fails after the timeout), while one that commands no motion with features in view has converged.
#include <gtest/gtest.h>

#include "rig.hpp"
#include "siftservo/sim/renderer.hpp"

namespace siftservo::eval {
namespace {

TwistFunction still(int used, servo::StepStatus status) {
  return std::make_shared<FunctionLaw>([used, status](const servo::MatchSet&, std::span<const servo::Keypoint>) {
    servo::ControlOutput out;
    out.diagnostics.used = used;
    if (status == servo::StepStatus::kHold)
      out.diagnostics.hold(servo::HoldReason::kTooFewPoints, "point IBVS needs 3 or more points");
    return out;  // zero twist
  });
}

TEST(Rig, HoldingIsWaitingNotConvergence) {
  sim::EglRenderer renderer;
  Rig rig(RigOptions{}, renderer);
  EpisodeOptions eo;
  eo.max_iterations = 20;
  eo.lost_timeout = 3;
  eo.keep_log = false;

  // Two features, the point controller's hold: waits 3 iterations, fails on the 4th.
  const EpisodeResult held = rig.run(eo, still(2, servo::StepStatus::kHold));
  EXPECT_FALSE(held.success);
  EXPECT_EQ(held.iterations, 4);
  EXPECT_NE(held.failure.find("too few to control"), std::string::npos) << held.failure;

  // Features in view and no motion commanded: converged after 5 still steps (far from the
  // reference, so the final error fails the tolerance).
  const EpisodeResult stopped = rig.run(eo, still(200, servo::StepStatus::kOk));
  EXPECT_EQ(stopped.iterations, 5);
  EXPECT_EQ(stopped.failure, "final task error above tolerance");
}

}  // namespace
}  // namespace siftservo::eval
