#include "rig.hpp"

#include <cmath>
#include <numbers>

#include "siftservo/grasp/camera.hpp"
#include "siftservo/servo/geometry.hpp"
#include "siftservo/servo/identification.hpp"
#include "siftservo/servo/visual_servo.hpp"
#include "siftservo/sim/mesh.hpp"
#include "siftservo/sim/scene_file.hpp"

namespace siftservo::eval {

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
}  // namespace

Rig::Rig(const RigOptions& options, sim::Renderer& renderer) : options_(options), renderer_(renderer) {
  {
    servo::SiftOptions sift;
    sift.first_octave = options_.first_octave;
    extractor_ = servo::SiftExtractor(sift);
  }
  // Scene: the object on a textured table, one key light and a fill light.
  const auto object = sim::load_model(sim::default_asset_dir() / (options_.asset + ".obj"));
  const auto table = sim::load_model(sim::default_asset_dir() / "table.obj");
  const Eigen::Vector3d size = object->bounds.sizes();
  face_size_ = Eigen::Vector2d(size.x(), size.y());
  const Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  X_W_face_ = Eigen::Isometry3d::Identity();
  X_W_face_.translation() =
      Eigen::Vector3d(object->bounds.center().x(), object->bounds.center().y(), object->bounds.max().z());
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  X_WT.translation().z() = object->bounds.min().z() - 0.5 * table->bounds.sizes().z() - 1e-4;
  base_.camera = sim::PinholeCamera::centred(options_.width, options_.height, options_.focal);
  base_.items = {{object, X_WO}, {table, X_WT}};
  base_.lights = {sim::Light{Eigen::Vector3d(0.2, 0.3, -1.0).normalized(), {1.0, 1.0, 1.0}, 0.75},
                  sim::Light{Eigen::Vector3d(-0.4, -0.1, -0.7).normalized(), {1.0, 1.0, 1.0}, 0.2}};
  base_.noise_sigma = options_.noise_sigma;
  base_.pixel_samples = options_.pixel_samples;
  sim::Material dark;
  dark.diffuse = Eigen::Vector3f(0.12F, 0.12F, 0.14F);
  dark.specular = Eigen::Vector3f(0.0F, 0.0F, 0.0F);
  plate_ = sim::make_box_model(Eigen::Vector3d(1.0, 1.0, 0.002), dark);

  intrinsics_ = grasp::servo_intrinsics(base_.camera);

  // Reference camera: z_ref above the face centre looking down its normal, the face tilted by
  // `tilt` about the camera x axis (the camera orbits the face centre).
  Eigen::Isometry3d X_FR = Eigen::Isometry3d::Identity();
  X_FR.linear() = servo::rotation_x(options_.tilt) * servo::rotation_x(std::numbers::pi);
  X_FR.translation() = servo::rotation_x(options_.tilt) * Eigen::Vector3d(0.0, 0.0, options_.z_ref);
  X_WR_ = X_W_face_ * X_FR;

  // Teach (section II): reference view plus verification views around it with known poses.
  const cv::Mat reference = render(Eigen::Isometry3d::Identity(), {}, 0);
  std::vector<servo::VerificationImage> views;
  for (int k = 0; k < options_.verification_views; ++k) {
    const double a = 2.0 * std::numbers::pi * k / options_.verification_views;
    const Eigen::Isometry3d X_RV =
        synth::pose_from_task(0.03 * std::cos(a), 0.03 * std::sin(a), 0.02 * std::sin(2 * a),
                              -12.0 * kDeg * std::sin(a), 12.0 * kDeg * std::cos(a), 20.0 * kDeg * std::sin(3 * a));
    views.push_back({render(X_RV, {}, static_cast<std::uint64_t>(k + 1)), X_RV});
  }
  model_ = servo::identify_features(reference, intrinsics_, options_.z_ref, views, extractor_);
  // The face (its outward normal +z of the face frame) in the reference camera frame.
  const Eigen::Vector3d n_R = X_FR.linear().transpose() * Eigen::Vector3d(0.0, 0.0, -1.0);
  model_.plane = servo::FacePlane{n_R, n_R.dot(X_FR.inverse().translation())};

  // Additional reference views around the face, each identified with verification views around it.
  servo::ReferenceViewTeaching rings;
  for (double t : options_.reference_view_tilts_deg) rings.tilts.push_back(t * kDeg);
  rings.azimuths = options_.reference_view_azimuths;
  rings.distance = options_.reference_view_distance;
  for (int k = 0; k < options_.reference_view_verification; ++k) {
    const double a = 2.0 * std::numbers::pi * k / options_.reference_view_verification;
    rings.verification.push_back(synth::pose_from_task(0.02 * std::cos(a), 0.02 * std::sin(a), 0.015 * std::sin(2 * a),
                                                       -8.0 * kDeg * std::sin(a), 8.0 * kDeg * std::cos(a),
                                                       15.0 * kDeg * std::sin(3 * a)));
  }
  (void)servo::teach_reference_views(
      model_,
      [&](const Eigen::Isometry3d& X_RV, const std::optional<Eigen::Isometry3d>& X_VW, std::uint64_t frame) {
        return render(X_VW ? X_RV * *X_VW : X_RV, {}, frame);
      },
      rings, extractor_, {}, 500);
}

cv::Mat Rig::render(const Eigen::Isometry3d& X_RC, const Occlusion& occlusion, std::uint64_t frame) {
  sim::SceneView view = base_;
  view.X_WC = X_WR_ * X_RC;
  view.noise_seed = options_.seed * 1000003ULL + frame;
  if (occlusion.hidden > 0.0) {
    // A plate 5 mm above the face covering the share `hidden` of its width from the -x edge.
    const double w = std::min(occlusion.hidden, 1.0) * face_size_.x();
    Eigen::Isometry3d X = X_W_face_;
    X.translation() += Eigen::Vector3d(-0.5 * face_size_.x() + w - 0.5, 0.0, 0.005);
    view.items.push_back({plate_, X});
  }
  if (occlusion.total) {
    // A plate 3 cm in front of the camera.
    Eigen::Isometry3d X_CP = Eigen::Isometry3d::Identity();
    X_CP.translation().z() = 0.03;
    view.items.push_back({plate_, view.X_WC * X_CP});
  }
  return renderer_.render(view);
}

servo::KeypointSet Rig::extract(const cv::Mat& image) const { return extractor_.extract(image, intrinsics_); }

servo::MatchResult Rig::match(const servo::KeypointSet& current) const {
  return matcher_.match(model_.features, current);
}

servo::MatchResult Rig::match(const servo::KeypointSet& current, const servo::MatcherOptions& options) const {
  return servo::Matcher(options).match(model_.features, current);
}

TwistFunction Rig::controller(const servo::ControllerOptions& options) const {
  return servo::make_controller(model_, options);
}

servo::VisualServo Rig::pipeline(const TwistFunction& law, const std::optional<servo::MatcherOptions>& matcher,
                                 const std::optional<servo::TrackerOptions>& tracker,
                                 std::optional<int> first_octave) const {
  servo::VisualServoOptions vo;
  vo.sift = extractor_.options();
  if (first_octave) vo.sift.first_octave = *first_octave;
  vo.matcher = matcher.value_or(matcher_.options());
  vo.tracking = tracker;
  // The rig outlives its pipelines: they refer to the rig's model, no copy.
  return servo::VisualServo(servo::borrowed(model_), vo, law);
}

EpisodeResult Rig::run(const EpisodeOptions& o, const TwistFunction& control) {
  EpisodeResult r;
  Eigen::Isometry3d X_RC =
      o.start_pose ? *o.start_pose
                   : synth::pose_from_task(o.start[0], o.start[1], o.start[2], o.start[3], o.start[4], o.start[5]);
  bool seen = false;  // verified matches at some point
  r.straight_line_mm = 1000.0 * X_RC.translation().norm();
  r.min_matched = static_cast<int>(model_.features.size());
  int lost = 0;
  int still = 0;
  servo::VisualServo pipeline = this->pipeline(control, o.matcher, o.tracker, o.first_octave);
  for (int k = 0; k < o.max_iterations; ++k) {
    Occlusion occ;
    occ.hidden = o.hidden;
    occ.total = o.total_occlusion_from >= 0 && k >= o.total_occlusion_from &&
                k < o.total_occlusion_from + o.total_occlusion_length;
    // Look (render, then the pipeline: SIFT, match, or the fast pipeline), then control.
    cv::Mat image;
    {
      const servo::StageClock clock(r.times.render);
      image = render(X_RC, occ, static_cast<std::uint64_t>(k + 100));
    }
    const servo::ServoOutput step = pipeline.step(image);
    r.times.sift += step.times.sift;
    r.times.match += step.times.match;
    r.times.track += step.times.track;
    r.times.control += step.times.control;
    r.times.sift_frames += step.sift_frame ? 1 : 0;
    ++r.times.frames;
    const servo::KeypointSet& current = step.current;
    const servo::MatchResult& matched = step.matched;
    const servo::ControlOutput& out = step.control;
    IterationLog it;
    it.iteration = k;
    it.task = synth::task_error(X_RC);
    it.feature_error = out.diagnostics.feature_error;
    it.point_error_rms = out.diagnostics.point_error_rms;
    it.detected = static_cast<int>(current.size());
    it.matched = static_cast<int>(matched.matches.size());
    it.used = out.diagnostics.used;
    r.min_matched = std::min(r.min_matched, it.matched);
    const int verified = matched.report.geometry_applied ? it.matched : 0;
    if (k == 0) r.start_matched = verified;
    seen = seen || verified > 0;
    if (r.iterations_to_tolerance < 0 && it.task.max_translation_mm() <= o.tolerance_mm &&
        it.task.max_rotation_deg() <= o.tolerance_deg)
      r.iterations_to_tolerance = k;
    if (o.keep_log) r.log.push_back(it);
    r.iterations = k + 1;

    // Lost features, or too few for the controller (it holds still and says so): wait with the
    // camera still, fail after the timeout. A hold is never taken for convergence.
    // A search (the staged controller turning the camera to find the object) is not a hold.
    const bool searching = out.diagnostics.phase == servo::Phase::kSearch;
    const bool holding = (out.diagnostics.used == 0 && !searching) || out.diagnostics.holds();
    lost = holding ? lost + 1 : 0;
    if (lost > o.lost_timeout) {
      r.failure =
          "features lost (or too few to control) for more than " + std::to_string(o.lost_timeout) + " iterations";
      r.failure_class = !seen ? "not found" : it.matched == 0 ? "lost from view" : "too few features";
      break;
    }
    // Move: the ideal arm integrates the twist for one control period.
    const Eigen::Vector3d before = X_RC.translation();
    X_RC = servo::integrate_twist(X_RC, out.twist.value, 1.0);
    r.path_length_mm += 1000.0 * (X_RC.translation() - before).norm();
    // Converged when the commanded motion stays below 0.02 mm and 0.02 deg per step for 5 steps.
    const bool small =
        !holding && out.twist.value.head<3>().norm() < 2e-5 && out.twist.value.tail<3>().norm() < 0.02 * kDeg;
    still = small ? still + 1 : 0;
    if (still >= 5) break;
    if (X_RC.translation().norm() > 1.0) {
      r.failure = "camera diverged (more than 1 m from the reference)";
      r.failure_class = "diverged";
      break;
    }
  }
  r.final_error = synth::task_error(X_RC);
  r.success = r.failure.empty() && r.final_error.max_translation_mm() <= o.tolerance_mm &&
              r.final_error.max_rotation_deg() <= o.tolerance_deg;
  if (r.failure.empty() && !r.success) {
    r.failure = "final task error above tolerance";
    r.failure_class = still >= 5 ? "stall" : "timeout";
  }
  return r;
}

}  // namespace siftservo::eval
