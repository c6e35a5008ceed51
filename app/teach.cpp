// Teaching: pre-grasp poses, reference images, verification views and reference models.
#include "teach.hpp"
#include "outputs.hpp"

#include "siftservo/grasp/camera.hpp"
#include "siftservo/grasp/sequencer.hpp"
#include "siftservo/servo/geometry.hpp"
#include "siftservo/servo/identification.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <iomanip>
#include <limits>
#include <numbers>

namespace siftservo::app {

namespace {

/// Rotation of a camera looking straight down with its x axis at `yaw` in the world xy plane.
Eigen::Matrix3d looking_down(double yaw) { return servo::rotation_z(yaw) * servo::rotation_x(std::numbers::pi); }

/// Orbit of the camera by rotation R about the point p (in the camera's own frame).
Eigen::Isometry3d orbit(const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R;
  X.translation() = p - R * p;
  return X;
}

const sim::ObjectDescription& object_description(const Scenario& scenario, const std::string& name) {
  for (const auto& o : scenario.scene.world.objects)
    if (o.name == name) return o;
  throw ScenarioError(scenario.file.string() + ": no object named '" + name + "'");
}

}  // namespace

cv::Mat object_mask(const Scenario& scenario, const std::string& name, const TargetGeometry& geometry) {
  const sim::ObjectDescription& object = object_description(scenario, name);
  const sim::PinholeCamera& camera = scenario.scene.camera;
  std::vector<cv::Point> points;
  const Eigen::Isometry3d X_RW = geometry.X_WR.inverse();
  for (const Eigen::Vector3d& p_O : object.model->all_positions()) {
    if (const auto px = camera.project(X_RW * (geometry.X_WO * p_O)))
      points.emplace_back(static_cast<int>(std::lround(px->x())), static_cast<int>(std::lround(px->y())));
  }
  cv::Mat mask(camera.height, camera.width, CV_8UC1, cv::Scalar(0));
  if (points.size() < 3) return mask;
  std::vector<cv::Point> hull;
  cv::convexHull(points, hull);
  cv::fillConvexPoly(mask, hull, cv::Scalar(255));
  cv::erode(mask, mask, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(9, 9)));
  return mask;
}

std::unique_ptr<sim::World> make_teach_world(const Scenario& scenario) {
  sim::WorldDescription description = scenario.scene.world;
  if (scenario.teach.hide_occluders) description.occluders.clear();
  auto world = std::make_unique<sim::World>(description);
  if (scenario.scene.settle_time > 0.0) world->step(scenario.scene.settle_time);
  return world;
}

TargetGeometry target_geometry(const Scenario& scenario, const sim::World& world, const TargetSpec& target) {
  const sim::ObjectDescription& object = object_description(scenario, target.name);
  TargetGeometry g;
  g.X_WO = world.pose(target.name);

  // World-space bounds of the object's vertices: top face height and horizontal centre.
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3d& p : object.model->all_positions()) box.extend(g.X_WO * p);
  g.top_height = box.max().z();
  g.object_height = g.top_height - world.table_top_height();

  // Jaw direction: across the narrower of the two most horizontal object axes.
  const Eigen::Matrix3d R = g.X_WO.linear();
  const Eigen::Vector3d extent = object.model->bounds.sizes();
  int vertical = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(R(2, i)) > std::abs(R(2, vertical))) vertical = i;
  const int a = (vertical + 1) % 3;
  const int b = (vertical + 2) % 3;
  const int narrow = extent[a] <= extent[b] ? a : b;
  double yaw = std::atan2(R(1, narrow), R(0, narrow));
  // Keep the camera x axis pointing roughly along +x of the world (either jaw sense works).
  if (yaw > std::numbers::pi / 2) yaw -= std::numbers::pi;
  if (yaw <= -std::numbers::pi / 2) yaw += std::numbers::pi;
  if (target.camera_yaw) yaw = *target.camera_yaw;

  g.X_WR = Eigen::Isometry3d::Identity();
  g.X_WR.linear() = looking_down(yaw);
  g.X_WR.translation() = Eigen::Vector3d(box.center().x(), box.center().y(), g.top_height + scenario.teach.z_ref);
  const Eigen::Vector3d jaw = g.X_WR.linear().col(0);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Eigen::Vector3d& p : object.model->all_positions()) {
    const double s = jaw.dot(g.X_WO * p);
    lo = std::min(lo, s);
    hi = std::max(hi, s);
  }
  g.width_across = hi - lo;

  // Approach offset: by default the grasp library's top-down rule (tips 1 cm above the table or
  // the palm 1 cm above the top); with grasp_depth, the fingertips that far below the top face
  // (fingertip plane along the optical axis at palm z = palm_z / 2 + finger_length).
  const grasp::GripperDescription& d = scenario.gripper;
  if (target.grasp_depth) {
    const Eigen::Vector3d tip_P(0.0, 0.0, 0.5 * d.palm_size.z() + d.finger_length);
    const double tip_depth = (d.X_PC.inverse() * tip_P).z();
    g.approach_offset = std::max(0.0, scenario.teach.z_ref + *target.grasp_depth - tip_depth);
  } else {
    g.approach_offset = grasp::taught_approach_offset(d, scenario.teach.z_ref, g.object_height);
  }
  return g;
}

std::vector<Eigen::Isometry3d> verification_poses(const TeachOptions& o) {
  const Eigen::Vector3d p(0.0, 0.0, o.z_ref);
  auto shifted = [](double x, double y, double z) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = Eigen::Vector3d(x, y, z);
    return X;
  };
  // A cycle of view kinds; when more views are asked than kinds, later rounds use half and
  // one-and-a-half the amplitudes.
  std::vector<Eigen::Isometry3d> out;
  for (int round = 0; static_cast<int>(out.size()) < o.views; ++round) {
    const double s = round == 0 ? 1.0 : (round % 2 == 1 ? 0.5 : 1.5);
    const double t = o.view_tilt * s, d = o.view_shift * s, r = o.view_roll * s;
    const std::vector<Eigen::Isometry3d> kinds = {
        orbit(p, servo::rotation_x(t)),  orbit(p, servo::rotation_x(-t)), orbit(p, servo::rotation_y(t)),
        orbit(p, servo::rotation_y(-t)), shifted(d, 0.0, 0.0),            shifted(0.0, -d, 0.0),
        orbit(p, servo::rotation_z(r)),  orbit(p, servo::rotation_z(-r)), shifted(-0.7 * d, 0.7 * d, -d),
        shifted(0.7 * d, 0.7 * d, d)};
    for (const auto& X : kinds) {
      if (static_cast<int>(out.size()) >= o.views) break;
      out.push_back(X);
    }
  }
  return out;
}

cv::Mat render_view(sim::Renderer& renderer, const Scenario& scenario, const sim::World& world,
                    const Eigen::Isometry3d& X_WC, std::uint64_t frame_index, const std::vector<sim::DrawItem>& extra) {
  sim::SceneView view = sim::make_scene_view(scenario.scene, world, frame_index);
  view.X_WC = X_WC;
  view.items.insert(view.items.end(), extra.begin(), extra.end());
  return renderer.render(view);
}

std::vector<TaughtTarget> teach_scenario(const Scenario& scenario, sim::Renderer& renderer,
                                         const std::filesystem::path& model_dir, bool reuse, std::ostream* log) {
  std::filesystem::create_directories(model_dir);
  const auto world = make_teach_world(scenario);
  const servo::Intrinsics intrinsics = grasp::servo_intrinsics(scenario.scene.camera);
  const std::vector<Eigen::Isometry3d> view_poses = verification_poses(scenario.teach);

  std::vector<TaughtTarget> taught;
  for (std::size_t t = 0; t < scenario.targets.size(); ++t) {
    const TargetSpec& spec = scenario.targets[t];
    TaughtTarget target;
    target.name = spec.name;
    target.geometry = target_geometry(scenario, *world, spec);
    const std::filesystem::path model_file = model_dir / (spec.name + ".model");
    if (reuse && std::filesystem::exists(model_file)) {
      target.model = servo::ReferenceModel::load(model_file);
      target.loaded = true;
      if (log) *log << "teach " << spec.name << ": loaded " << model_file.string() << " ("
                    << target.model.features.size() << " features)\n";
      taught.push_back(std::move(target));
      continue;
    }

    // Reference image at the pre-grasp pose; verification views around it (frame seeds apart
    // from the episode's).
    const std::uint64_t seed_base = 1000000ULL * (t + 1);
    const cv::Mat reference = render_view(renderer, scenario, *world, target.geometry.X_WR, seed_base);
    std::vector<servo::VerificationImage> views;
    for (std::size_t v = 0; v < view_poses.size(); ++v) {
      servo::VerificationImage view;
      view.X_RV = view_poses[v];
      view.image = render_view(renderer, scenario, *world, target.geometry.X_WR * view_poses[v], seed_base + v + 1);
      views.push_back(std::move(view));
    }
    // Candidates only on the object: its silhouette in the reference image (projected vertices,
    // convex hull, eroded by 4 px) masks the table and the neighbours out; the views are searched
    // whole.
    // SIFT adapted to the object and light (servo::SiftAdaptation): the scenario's settings
    // first, a lower contrast threshold while too few features are verified.
    std::vector<servo::SiftTrial> trials;
    target.model = servo::identify_features_adaptive(reference, object_mask(scenario, spec.name, target.geometry),
                                                     intrinsics, scenario.teach.z_ref, views, scenario.sift,
                                                     scenario.teach.identification, scenario.teach.sift_adaptation,
                                                     &trials);
    target.sift_report = servo::describe_trials(trials, *target.model.sift, scenario.teach.sift_adaptation.target_features);
    const servo::SiftExtractor taught_extractor(servo::with_settings(scenario.sift, *target.model.sift));
    // The pre-grasp camera looks straight down at the top face.
    target.model.plane = servo::FacePlane::fronto_parallel(scenario.teach.z_ref);
    // Additional reference views around the face (large-view servoing), each with its own
    // verification views around it.
    const TeachOptions& to = scenario.teach;
    if (!to.reference_view_tilts.empty() && !target.model.features.keypoints.empty()) {
      const auto poses = servo::reference_view_poses(target.model.face_plane(), to.reference_view_tilts,
                                                     to.reference_view_azimuths, to.reference_view_distance);
      std::uint64_t frame = seed_base + 1000;
      for (const Eigen::Isometry3d& X_RV : poses) {
        std::vector<servo::VerificationImage> around;
        for (int k = 0; k < to.reference_view_verification; ++k) {
          const double a = 2.0 * std::numbers::pi * k / to.reference_view_verification;
          const Eigen::Vector3d axis(std::cos(a), std::sin(a), 0.0);
          Eigen::Isometry3d X_VW = Eigen::Isometry3d::Identity();  // a small orbit and roll about the view
          X_VW.linear() = Eigen::Matrix3d(Eigen::AngleAxisd(0.5 * to.view_tilt, axis)) *
                          servo::rotation_z(0.5 * to.view_roll * std::sin(2 * a));
          around.push_back({render_view(renderer, scenario, *world, target.geometry.X_WR * X_RV * X_VW, ++frame), X_VW});
        }
        servo::ReferenceView view = servo::identify_reference_view(
            render_view(renderer, scenario, *world, target.geometry.X_WR * X_RV, ++frame), X_RV, around, target.model,
            taught_extractor, to.identification);
        if (view.features.size() >= 8) target.model.views.push_back(std::move(view));
      }
    }
    target.model.save(model_file);
    const auto reference_file = model_dir / (spec.name + "_reference.png");
    if (!cv::imwrite(reference_file.string(), reference)) throw OutputError(reference_file.string() + ": cannot write the reference image");
    if (log) {
      const auto& r = target.model.report;
      *log << "teach " << spec.name << ": " << r.candidates << " candidates -> " << r.after_ambiguity
           << " unambiguous -> " << r.after_verification << " verified in " << views.size()
           << " views (passed per view:";
      for (const auto& v : r.views) *log << ' ' << v.passed;
      *log << ")";
      if (!target.model.views.empty()) {
        *log << "; " << target.model.views.size() << " additional reference views (features:";
        for (const auto& v : target.model.views) *log << ' ' << v.features.size();
        *log << ")";
      }
      *log << "; " << target.sift_report;
      *log << "; " << (target.model.planar ? "planar" : "not planar") << " (rms " << std::fixed << std::setprecision(1)
           << 1e3 * target.model.plane_rms << " mm from one plane)";
      log->unsetf(std::ios::floatfield);
      *log << "; approach offset " << std::fixed << std::setprecision(1) << 1e3 * target.geometry.approach_offset
           << " mm, width across the jaws " << 1e3 * target.geometry.width_across << " mm -> "
           << model_file.string() << "\n";
      log->unsetf(std::ios::floatfield);
      *log << std::setprecision(6);
    }
    taught.push_back(std::move(target));
  }
  return taught;
}

}  // namespace siftservo::app
