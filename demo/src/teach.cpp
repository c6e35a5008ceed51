// Teaching: pre-grasp poses, reference images, verification views and reference models.
#include "siftservo/demo/teach.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <limits>
#include <map>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "siftservo/cli/version.hpp"
#include "siftservo/demo/outputs.hpp"
#include "siftservo/grasp/camera.hpp"
#include "siftservo/grasp/sequencer.hpp"
#include "siftservo/plot/plot.hpp"
#include "siftservo/servo/geometry.hpp"
#include "siftservo/servo/identification.hpp"

namespace siftservo::demo {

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

/// 64-bit FNV-1a over bytes.
struct Fnv {
  std::uint64_t h = 1469598103934665603ULL;
  void bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    bytes(v.data(), v.size() * sizeof(T));
  }
  void mat(const cv::Mat& m) {
    if (m.empty()) return;
    const cv::Mat c = m.isContinuous() ? m : m.clone();
    bytes(c.data, c.total() * c.elemSize());
    const int dims[3] = {c.rows, c.cols, c.type()};
    bytes(dims, sizeof dims);
  }
  [[nodiscard]] std::string hex() const {
    char buffer[17];
    std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(h));
    return buffer;
  }
};

std::string exact(double v) {
  char buffer[64];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, r.ptr);
}

std::string pose_text(const Eigen::Isometry3d& X) {
  std::ostringstream os;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) os << (r + c > 0 ? " " : "") << exact(X.matrix()(r, c));
  return os.str();
}

/// Mesh (geometry at its scale) and appearance (materials, textures) of a model, hashed apart.
std::pair<std::string, std::string> model_hashes(const sim::Model* model) {
  Fnv mesh, look;
  if (model == nullptr) return {"none", "none"};
  for (const auto& m : model->meshes) {
    mesh.vec(m.positions);
    mesh.vec(m.uvs);
    mesh.vec(m.indices);
    mesh.bytes(&m.material, sizeof m.material);
  }
  for (const auto& m : model->materials) {
    look.bytes(m.diffuse.data(), 3 * sizeof(float));
    look.bytes(m.specular.data(), 3 * sizeof(float));
    look.bytes(&m.shininess, sizeof m.shininess);
    look.bytes(&m.unlit, sizeof m.unlit);
    look.mat(m.texture);
  }
  return {mesh.hex(), look.hex()};
}

}  // namespace

std::vector<StartView> start_views(const Scenario& scenario) {
  const auto world = make_teach_world(scenario);
  const sim::PinholeCamera& camera = scenario.scene.camera;
  std::vector<StartView> out;
  for (std::size_t i = 0; i < scenario.targets.size(); ++i) {
    const TargetSpec& spec = scenario.targets[i];
    const TargetGeometry g = target_geometry(scenario, *world, spec);
    const Eigen::Isometry3d X_WC = i == 0 && scenario.start_camera_pose
                                       ? *scenario.start_camera_pose
                                       : g.X_WR * spec.start.pose(scenario.teach.z_ref);
    const Eigen::Isometry3d X_CW = X_WC.inverse();
    StartView v;
    v.target = spec.name;
    const auto positions = object_description(scenario, spec.name).model->all_positions();
    int inside = 0;
    for (const Eigen::Vector3d& p_O : positions) {
      const auto px = camera.project(X_CW * (g.X_WO * p_O));
      if (px && px->x() >= -0.5 && px->x() <= camera.width - 0.5 && px->y() >= -0.5 && px->y() <= camera.height - 0.5)
        ++inside;
    }
    v.visible_share = positions.empty() ? 0.0 : static_cast<double>(inside) / static_cast<double>(positions.size());
    // The centre of the top face: below the pre-grasp camera by z_ref.
    const Eigen::Vector3d centre_W = g.X_WR.translation() - Eigen::Vector3d(0.0, 0.0, scenario.teach.z_ref);
    const Eigen::Vector3d centre_C = X_CW * centre_W;
    const auto px = camera.project(centre_C);
    if (!px) {
      v.in_view = false;
      v.where = "behind the camera";
    } else {
      std::vector<std::string> parts;
      auto off = [&](double d, const char* side) {
        parts.push_back(std::to_string(static_cast<long long>(std::lround(d))) + " px " + side);
      };
      if (px->x() > camera.width - 0.5) off(px->x() - (camera.width - 0.5), "right of");
      if (px->x() < -0.5) off(-0.5 - px->x(), "left of");
      if (px->y() > camera.height - 0.5) off(px->y() - (camera.height - 0.5), "below");
      if (px->y() < -0.5) off(-0.5 - px->y(), "above");
      if (!parts.empty()) {
        v.in_view = false;
        for (std::size_t k = 0; k < parts.size(); ++k) v.where += (k == 0 ? "" : " and ") + parts[k];
        v.where += " the image";
      }
    }
    out.push_back(v);
  }
  return out;
}

std::string provenance_text(const Scenario& scenario, const sim::World& world, const TargetSpec& target,
                            const TargetGeometry& geometry) {
  std::ostringstream os;
  os << "tool_version " << tool_version() << "\n";
  os << "model_format 3\n";
  os << "target " << target.name << "\n";
  for (const auto& o : scenario.scene.world.objects) {
    const auto [mesh, look] = model_hashes(o.model.get());
    os << "object " << o.name << " mesh " << mesh << "\n";
    os << "object " << o.name << " texture " << look << "\n";
    os << "object " << o.name << " pose " << pose_text(world.pose(o.name)) << "\n";
  }
  const auto& table = scenario.scene.world.table;
  const auto [table_mesh, table_look] = model_hashes(table.model.get());
  os << "table " << exact(table.top_height) << ' ' << exact(table.size.x()) << ' ' << exact(table.size.y()) << ' '
     << exact(table.centre_xy.x()) << ' ' << exact(table.centre_xy.y()) << ' ' << table_mesh << ' ' << table_look
     << "\n";
  const auto& c = scenario.scene.camera;
  os << "camera " << exact(c.fx) << ' ' << exact(c.fy) << ' ' << exact(c.cx) << ' ' << exact(c.cy) << ' ' << c.width
     << ' ' << c.height << ' ' << exact(c.near) << ' ' << exact(c.far);
  // Written only where it is not 1, so that models taught with centre sampling keep their provenance.
  if (scenario.scene.pixel_samples != 1) os << " pixel_samples " << scenario.scene.pixel_samples;
  os << "\n";
  Fnv look;
  for (const auto& l : scenario.scene.lights) {
    look.bytes(l.light.direction_W.data(), 3 * sizeof(double));
    look.bytes(l.light.colour.data(), 3 * sizeof(double));
    look.bytes(&l.light.intensity, sizeof(double));
    for (const auto& k : l.keyframes) {
      look.bytes(&k.t, sizeof k.t);
      look.bytes(&k.intensity, sizeof k.intensity);
      look.bytes(k.direction_W.data(), 3 * sizeof(double));
    }
  }
  look.bytes(scenario.scene.ambient.data(), 3 * sizeof(double));
  look.bytes(&scenario.scene.background_colour, sizeof scenario.scene.background_colour);
  look.mat(scenario.scene.background_texture);
  look.bytes(&scenario.scene.shadows, sizeof(bool));
  look.bytes(&scenario.scene.noise_sigma, sizeof(double));
  os << "lights_background_noise " << look.hex() << " seed " << scenario.scene.seed << "\n";
  os << "reference_pose " << pose_text(geometry.X_WR) << "\n";
  const TeachOptions& t = scenario.teach;
  os << "teach " << exact(t.z_ref) << ' ' << t.views << ' ' << exact(t.view_tilt) << ' ' << exact(t.view_shift) << ' '
     << exact(t.view_roll) << ' ' << t.hide_occluders << "\n";
  os << "reference_views";
  for (double v : t.reference_view_tilts) os << ' ' << exact(v);
  os << " azimuths " << t.reference_view_azimuths << " distance " << exact(t.reference_view_distance)
     << " verification " << t.reference_view_verification << "\n";
  const auto& id = t.identification;
  os << "identification " << exact(id.ambiguity_distance) << ' ' << exact(id.ambiguity_median_ratio) << ' '
     << exact(id.ambiguity_norm_ratio) << ' ' << exact(id.match_ratio) << ' ' << exact(id.orientation_tolerance) << ' '
     << exact(id.epipolar_threshold) << ' ' << exact(id.min_view_share) << "\n";
  const auto& sa = t.sift_adaptation;
  os << "sift_adaptation " << sa.enabled << ' ' << sa.target_features << ' ' << exact(sa.step) << ' '
     << exact(sa.min_contrast_threshold) << ' ' << sa.max_octave_layers << "\n";
  const auto& so = scenario.sift;
  os << "sift " << so.max_features << ' ' << exact(so.contrast_threshold) << ' ' << exact(so.edge_threshold) << ' '
     << exact(so.sigma) << ' ' << so.n_octave_layers << "\n";
  return os.str();
}

std::string provenance_hash(const std::string& text) {
  Fnv f;
  f.bytes(text.data(), text.size());
  return f.hex();
}

std::vector<std::string> provenance_changes(const std::string& saved, const std::string& now) {
  // Records are keyed by their words up to the first value: "object tea pose", "camera".
  auto records = [](const std::string& text) {
    std::map<std::string, std::string> out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
      std::istringstream words(line);
      std::string w, key;
      words >> w;
      key = w;
      if (w == "object") {
        std::string name, what;
        words >> name >> what;
        key += " " + name + " " + what;
      }
      out[key] = line;
    }
    return out;
  };
  const auto a = records(saved), b = records(now);
  std::vector<std::string> changed;
  for (const auto& [key, line] : b) {
    const auto it = a.find(key);
    if (it == a.end() || it->second != line) changed.push_back(key);
  }
  for (const auto& [key, line] : a)
    if (b.count(key) == 0U) changed.push_back(key + " (gone)");
  return changed;
}

namespace {

// Replaces a target's SIFT model by its edge model (teach.edge_tracking_below).
void use_edge_model(const Scenario& scenario, TaughtTarget& target, const servo::Intrinsics& intrinsics) {
  // The object's mesh in the reference camera frame.
  const sim::ObjectDescription& object = object_description(scenario, target.name);
  const Eigen::Isometry3d X_RO = target.geometry.X_WR.inverse() * target.geometry.X_WO;
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int, 3>> triangles;
  for (const sim::SubMesh& mesh : object.model->meshes) {
    const int base = static_cast<int>(vertices.size());
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
      vertices.push_back(X_RO *
                         Eigen::Vector3d(mesh.positions[3 * v], mesh.positions[3 * v + 1], mesh.positions[3 * v + 2]));
    for (std::size_t i = 0; i + 2 < mesh.indices.size(); i += 3)
      triangles.push_back({base + static_cast<int>(mesh.indices[i]), base + static_cast<int>(mesh.indices[i + 1]),
                           base + static_cast<int>(mesh.indices[i + 2])});
  }
  servo::ReferenceModel& m = target.model;
  servo::EdgeModel edges =
      servo::make_edge_model(std::move(vertices), std::move(triangles), m.face_plane(), intrinsics);
  // The virtual features replace the few SIFT ones (the identification report stays).
  m.features.keypoints = edges.keypoints_at(Eigen::Isometry3d::Identity(), intrinsics);
  m.features.descriptors =
      cv::Mat::zeros(static_cast<int>(m.features.keypoints.size()), 128, CV_32F);  // SIFT's descriptor length
  m.stats.assign(m.features.keypoints.size(), servo::FeatureStats{});
  for (std::size_t i = 0; i < m.stats.size(); ++i) m.stats[i].candidate_index = static_cast<int>(i);
  m.depths.clear();
  m.planar = true;
  m.plane_rms = 0.0;
  m.views.clear();
  m.edges = std::move(edges);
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
  g.object_height = g.top_height - world.support_height(target.name);  // the table's or the belt's top
  // Lying on other objects (clutter): the fingers go down beside it, not to the table.
  if (box.min().z() > world.support_height(target.name) + 0.005) g.object_height = g.top_height - box.min().z();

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
  const Eigen::Vector3d jaw = g.X_WR.linear().col(0), pad = g.X_WR.linear().col(1);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, lo_y = lo, hi_y = -lo;
  for (const Eigen::Vector3d& p : object.model->all_positions()) {
    const double s = jaw.dot(g.X_WO * p), t = pad.dot(g.X_WO * p);
    lo = std::min(lo, s);
    hi = std::max(hi, s);
    lo_y = std::min(lo_y, t);
    hi_y = std::max(hi_y, t);
  }
  g.width_across = hi - lo;
  g.length_along = hi_y - lo_y;

  // Approach offset: by default the grasp library's top-down rule (tips 1 cm above the table or
  // the palm 1 cm above the top); with grasp_depth, the fingertips that far below the top face
  // (fingertip plane along the optical axis at palm z = palm_z / 2 + finger_length).
  const grasp::GripperDescription& d = scenario.gripper;
  if (target.grasp_depth) {
    const Eigen::Vector3d tip_P(0.0, 0.0, 0.5 * d.palm_size.z() + d.finger_length);
    const double tip_depth = (d.X_PC.inverse() * tip_P).z();
    g.approach_offset = std::max(0.0, scenario.teach.z_ref + *target.grasp_depth - tip_depth);
  } else {
    try {
      g.approach_offset = grasp::taught_approach_offset(d, scenario.teach.z_ref, g.object_height);
    } catch (const sim::SimError& e) {
      throw ScenarioError(scenario.file.string() + ": target " + target.name + ": " + e.what());
    }
  }
  try {
    g.capture = grasp::capture_region(d, g.width_across, g.length_along, scenario.teach.z_ref, g.approach_offset);
  } catch (const sim::SimError& e) {
    throw ScenarioError(scenario.file.string() + ": target " + target.name + ": " + e.what());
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
    const std::vector<Eigen::Isometry3d> kinds = {orbit(p, servo::rotation_x(t)), orbit(p, servo::rotation_x(-t)),
                                                  orbit(p, servo::rotation_y(t)), orbit(p, servo::rotation_y(-t)),
                                                  shifted(d, 0.0, 0.0),           shifted(0.0, -d, 0.0),
                                                  orbit(p, servo::rotation_z(r)), orbit(p, servo::rotation_z(-r)),
                                                  shifted(-0.7 * d, 0.7 * d, -d), shifted(0.7 * d, 0.7 * d, d)};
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
    const std::filesystem::path provenance_file = model_dir / (spec.name + ".provenance");
    const std::string provenance = provenance_text(scenario, *world, spec, target.geometry);
    target.model_file = model_file;
    target.provenance = provenance_hash(provenance);
    if (reuse && std::filesystem::exists(model_file)) {
      // Reused only when taught from the same scene, teaching options and tool version.
      std::ifstream in(provenance_file);
      std::stringstream saved;
      saved << in.rdbuf();
      if (!in) {
        target.reteach_reason = "the model has no provenance (" + provenance_file.filename().string() +
                                " is missing): it may come from another scene";
      } else {
        std::string text = saved.str();
        const std::string header = "siftservo-model-provenance 1\n";
        if (text.rfind(header, 0) == 0) text = text.substr(header.size());
        if (text != provenance) {
          std::string list;
          for (const auto& c : provenance_changes(text, provenance)) list += (list.empty() ? "" : ", ") + c;
          target.reteach_reason = "it was taught from another scene or with other options (changed: " + list + ")";
        }
      }
      if (target.reteach_reason.empty()) {
        target.model = servo::ReferenceModel::load(model_file);
        // The perception teaching.edge_tracking_below chooses now (not in the provenance: a model
        // saved before edge tracking, or with another threshold, is taught again).
        const int below = scenario.teach.edge_tracking_below;
        const servo::ReferenceModel& m = target.model;
        if (!m.edges && static_cast<int>(m.features.size()) < below)
          target.reteach_reason = "it has " + std::to_string(m.features.size()) +
                                  " verified features and no edge model (edge tracking is used below " +
                                  std::to_string(below) + ")";
        else if (m.edges && m.report.after_verification >= below)
          target.reteach_reason = "it is tracked by its edges, which teach.edge_tracking_below (" +
                                  std::to_string(below) + ") no longer asks for";
      }
      if (target.reteach_reason.empty()) {
        target.loaded = true;
        if (log)
          *log << "teach " << spec.name << ": loaded " << model_file.string() << " (" << target.model.features.size()
               << " features, provenance " << target.provenance << ")\n"
               << std::flush;
        taught.push_back(std::move(target));
        continue;
      }
      if (log)
        *log << "teach " << spec.name << ": not reusing " << model_file.string() << ": " << target.reteach_reason
             << "; teaching it again\n";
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
    target.model = servo::identify_features_adaptive(
        reference, object_mask(scenario, spec.name, target.geometry), intrinsics, scenario.teach.z_ref, views,
        scenario.sift, scenario.teach.identification, scenario.teach.sift_adaptation, &trials);
    target.sift_report =
        servo::describe_trials(trials, *target.model.sift, scenario.teach.sift_adaptation.target_features);
    const servo::SiftExtractor taught_extractor(servo::with_settings(scenario.sift, *target.model.sift));
    // The pre-grasp camera looks straight down at the top face.
    target.model.plane = servo::FacePlane::fronto_parallel(scenario.teach.z_ref);
    // Additional reference views around the face (large-view servoing), each with its own
    // verification views around it.
    const TeachOptions& to = scenario.teach;
    servo::ReferenceViewTeaching rings;
    rings.tilts = to.reference_view_tilts;
    rings.azimuths = to.reference_view_azimuths;
    rings.distance = to.reference_view_distance;
    for (int k = 0; k < to.reference_view_verification; ++k) {
      const double a = 2.0 * std::numbers::pi * k / to.reference_view_verification;
      const Eigen::Vector3d axis(std::cos(a), std::sin(a), 0.0);
      Eigen::Isometry3d X_VW = Eigen::Isometry3d::Identity();  // a small orbit and roll about the view
      X_VW.linear() = Eigen::Matrix3d(Eigen::AngleAxisd(0.5 * to.view_tilt, axis)) *
                      servo::rotation_z(0.5 * to.view_roll * std::sin(2 * a));
      rings.verification.push_back(X_VW);
    }
    const auto render_at = [&](const Eigen::Isometry3d& X_RV, const std::optional<Eigen::Isometry3d>& X_VW,
                               std::uint64_t frame) {
      return render_view(renderer, scenario, *world,
                         X_VW ? target.geometry.X_WR * X_RV * *X_VW : target.geometry.X_WR * X_RV, frame);
    };
    (void)servo::teach_reference_views(target.model, render_at, rings, taught_extractor, to.identification,
                                       seed_base + 1000);
    const int verified = static_cast<int>(target.model.features.size());
    if (verified < to.edge_tracking_below) use_edge_model(scenario, target, intrinsics);
    target.model.save(model_file);
    write_text_atomically(provenance_file, [&](std::ostream& out) {
      out << "siftservo-model-provenance 1\n" << provenance;
    });
    const auto reference_file = model_dir / (spec.name + "_reference.png");
    try {
      plot::write_image(reference, reference_file, "reference image");
    } catch (const std::runtime_error& e) {
      throw OutputError(e.what());
    }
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
      if (target.model.edges)
        *log << "; tracked by its edges (" << verified << " verified SIFT features, fewer than "
             << to.edge_tracking_below << "): " << target.model.edges->triangles.size() << " triangles, "
             << target.model.features.size() << " virtual features";
      *log << "; " << (target.model.planar ? "planar" : "not planar") << " (rms " << std::fixed << std::setprecision(1)
           << 1e3 * target.model.plane_rms << " mm from one plane)";
      double doubled = 0.0;
      (void)servo::choose_first_octave(target.model.features, 0.25, 40, &doubled);
      *log << "; first octave " << (target.model.sift ? target.model.sift->first_octave : -1) << " ("
           << std::setprecision(0) << 100.0 * doubled << " % of the verified features from the doubled octave)";
      log->unsetf(std::ios::floatfield);
      *log << "; approach offset " << std::fixed << std::setprecision(1) << 1e3 * target.geometry.approach_offset
           << " mm, width across the jaws " << 1e3 * target.geometry.width_across << " mm";
      if (scenario.sequencer.stop == SequencerSettings::Stop::kCapture) {
        const grasp::CaptureRegion& c = target.geometry.capture;
        *log << "; capture region x +-" << 1e3 * c.across << " mm, y +-" << 1e3 * c.along << " mm, z +-"
             << 1e3 * c.depth << " mm, yaw +-" << c.yaw * 180.0 / std::numbers::pi << " deg, tilt +-"
             << c.tilt * 180.0 / std::numbers::pi << " deg at " << 1e3 * c.grasp_depth << " mm";
      }
      *log << " -> " << model_file.string() << "\n"
           << std::flush;  // each target's line as it is taught (a log file shows where teaching is)
      log->unsetf(std::ios::floatfield);
      *log << std::setprecision(6);
    }
    taught.push_back(std::move(target));
  }
  return taught;
}

}  // namespace siftservo::demo
