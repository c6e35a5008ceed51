// The episode's check before a target's servo: what teaching gave it can drive the law and can
// support the stop's convergence decision (the precision stop's confidence, the grasp stop's
// capture region), with every feature, or the whole contour of a mesh tracked by its edges, in
// view.
#include <numbers>
#include <string>

#include "episode_impl.hpp"
#include "siftservo/demo/episode.hpp"
#include "siftservo/servo/visual_servo.hpp"

namespace siftservo::demo {

bool Episode::Impl::refused_at_teaching(std::size_t i, const TaughtTarget& taught, TargetOutcome& out) {
  // Fewer verified features than the law needs to move.
  const int needed =
      std::max(s_.control.min_features,
               controller_options_.kind == servo::ControllerKind::kStaged ? controller_options_.staged.min_matches : 0);
  if (out.reference_features < needed) {
    out.min_features_used = 0;
    out.final_task_error = task_error(i);
    const servo::IdentificationReport& report = taught.model.report;
    out.failure = "teaching " + taught.name + " failed: " + std::to_string(out.reference_features) +
                  " verified feature" + (out.reference_features == 1 ? "" : "s") + ", " + std::to_string(needed) +
                  " needed; ";
    // Most candidates rejected as ambiguous: the print repeats itself.
    if (report.candidates >= 20 && 2 * report.after_ambiguity < report.candidates)
      out.failure += "the texture repeats itself (" + std::to_string(report.candidates - report.after_ambiguity) +
                     " of " + std::to_string(report.candidates) + " candidates have a twin)";
    else
      out.failure += "the texture has too few stable features";
    return true;
  }
  // Nor can a model whose features, all of them in view, could not support a confident
  // residual: the convergence decision would never accept it. The check asks for a margin:
  // online a frame matches about half the model, which scales the uncertainty by sqrt(2).
  servo::ConfidenceOptions margin = controller_options_.confidence;
  margin.pixel_sigma *= std::numbers::sqrt2;
  const auto& all = taught.model.features.keypoints;
  servo::VisualServoOptions edges;  // a model tracked by its edges: its whole contour and the first frame's prior
  edges.controller = controller_options_;
  const servo::Confidence c = taught.model.edges
                                  ? servo::reference_edge_confidence(taught.model, edges, std::numbers::sqrt2)
                                  : servo::assess_confidence(all, {}, taught.model.face_plane(), intrinsics_.lambda(),
                                                             servo::hull_area(all), margin);
  // What the estimate rests on, for the reasons.
  const std::string what = taught.model.edges ? "the contour of its mesh (tracked by its edges)"
                                              : std::to_string(out.reference_features) + " verified features";
  if (s_.sequencer.stop == SequencerSettings::Stop::kCapture) {
    // The grasp stop refuses only what cannot be grasped: a grasp frame whose uncertainty, with
    // every feature in view, leaves no room inside the capture region.
    std::string why;
    if (grasp::within_capture(taught.geometry.capture, servo::Vector6d::Zero(), c, 2.0, &why)) return false;
    out.min_features_used = 0;
    out.final_task_error = task_error(i);
    out.failure = "teaching " + taught.name + " failed: " + what +
                  " cannot bring the grasp frame inside its capture region even all in view (" + why +
                  ", two standard deviations)";
    return true;
  }
  if (!c.high) {
    out.min_features_used = 0;
    out.final_task_error = task_error(i);
    std::string why = c.reason;
    if (taught.model.edges) {
      out.failure = "teaching " + taught.name + " failed: " + what +
                    " cannot support a confident pose even all in view (" + why +
                    "); the grasp stop (episode.sequencer.tolerance: capture) may still grasp it";
      return true;
    }
    if (const auto at = why.find("; "); at != std::string::npos) why = why.substr(at + 2, why.size() - at - 3);
    out.failure = "teaching " + taught.name + " failed: " + what +
                  " cannot support a confident pose even all in view (" + why +
                  "); the texture has too few stable features spread over the face";
    return true;
  }
  return false;
}

}  // namespace siftservo::demo
