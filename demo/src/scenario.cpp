// Scenario reading: the `episode:` section with yaml-cpp, the rest through sim::parse_scene.
#include "siftservo/demo/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <sstream>

#include "siftservo/sim/yaml_reader.hpp"
#include "siftservo/synth/synthetic_servo.hpp"

namespace siftservo::demo {

grasp::SequencerOptions episode_sequencer_defaults() {
  grasp::SequencerOptions o;
  o.settle_steps = 3;
  o.lift_height = 0.07;
  o.lost_timeout = 4.0;
  return o;
}

namespace {

constexpr double kDegree = 3.14159265358979323846 / 180.0;

/// Typed reads out of the episode section, failing with "file:line:col: key: problem".
class Reader : public sim::YamlReader {
 public:
  using YamlReader::YamlReader;

  void raise(const std::string& message) const override { throw ScenarioError(message); }

  /// {tilt_deg, azimuth_deg, roll_deg, distance}: an orbit about the target's face centre.
  TaskDisplacement orbit(const YAML::Node& node, const std::string& key) const {
    only_keys(node, key, {"tilt_deg", "azimuth_deg", "roll_deg", "distance"});
    TaskDisplacement d;
    d.about_object = true;
    d.tilt = number_in(node, key, "tilt_deg", 0.0, 0.0, 89.0) * kDegree;
    d.azimuth = number_in(node, key, "azimuth_deg", 0.0, -360.0, 360.0) * kDegree;
    d.roll = number_in(node, key, "roll_deg", 0.0, -180.0, 180.0) * kDegree;
    d.distance = number_in(node, key, "distance", 1.0, 0.2, 10.0);
    return d;
  }

  /// {xyz_mm: [dx, dy, dz], rpy_deg: [dalpha, dbeta, dgamma]} in the task frame (about the
  /// camera centre), or {orbit: {...}} about the target.
  TaskDisplacement displacement(const YAML::Node& node, const std::string& key) const {
    if (node.IsMap() && node["orbit"]) {
      only_keys(node, key, {"orbit"});
      return orbit(node["orbit"], key + ".orbit");
    }
    only_keys(node, key, {"xyz_mm", "rpy_deg"});
    TaskDisplacement d;
    if (node["xyz_mm"]) {
      const Eigen::VectorXd v = vector(node["xyz_mm"], key + ".xyz_mm", 3) * 1e-3;
      d.x = v[0], d.y = v[1], d.z = v[2];
      if (v.cwiseAbs().maxCoeff() > 0.5) fail(node["xyz_mm"], key + ".xyz_mm", "displacements must be within 500 mm");
    }
    if (node["rpy_deg"]) {
      const Eigen::VectorXd v = vector(node["rpy_deg"], key + ".rpy_deg", 3) * kDegree;
      d.alpha = v[0], d.beta = v[1], d.gamma = v[2];
      if (v.cwiseAbs().maxCoeff() > 180.0 * kDegree)
        fail(node["rpy_deg"], key + ".rpy_deg", "angles must be within 180 deg");
    }
    return d;
  }

  servo::Vector6d six(const YAML::Node& node, const std::string& key, double lo, double hi) const {
    const Eigen::VectorXd v = vector(node, key, 6);
    for (int i = 0; i < 6; ++i)
      if (v[i] < lo || v[i] > hi) {
        std::ostringstream os;
        os << "entries must be in [" << lo << ", " << hi << "] (got " << v[i] << " at " << i << ")";
        fail(node, key, os.str());
      }
    return v;
  }
};

void read_controller(const Reader& r, const YAML::Node& c, servo::ControllerOptions& o) {
  r.only_keys(c, "episode.controller",
              {"kind", "gains", "saturation", "aggregate_alpha_beta", "budget", "staged", "confidence"});
  if (c["kind"]) {
    const std::string kind = r.text(c["kind"], "episode.controller.kind");
    const auto parsed = servo::parse_controller(kind);
    if (!parsed)
      r.fail(c["kind"], "episode.controller.kind",
             "expected staged, jacobian, decoupled, weighted or point, got '" + kind + "'");
    o.kind = *parsed;
  }
  if (c["gains"]) o.gains = r.six(c["gains"], "episode.controller.gains", 0.0, 1.0);
  if (c["saturation"]) o.saturation = r.six(c["saturation"], "episode.controller.saturation", 0.0, 1.0);
  o.aggregate_alpha_beta = r.boolean(c, "episode.controller", "aggregate_alpha_beta", false);
  if (const YAML::Node b = c["budget"]) {
    r.only_keys(b, "episode.controller.budget", {"min_features", "max_features", "coarse_error"});
    o.budget.min_features =
        r.integer_in(b, "episode.controller.budget", "min_features", o.budget.min_features, 1, 100000);
    o.budget.max_features =
        r.integer_in(b, "episode.controller.budget", "max_features", o.budget.max_features, 0, 100000);
    o.budget.coarse_error =
        r.number_in(b, "episode.controller.budget", "coarse_error", o.budget.coarse_error, 0.0, 100.0, true);
  }
  if (const YAML::Node st = c["staged"]) {
    const std::string k = "episode.controller.staged";
    r.only_keys(st, k, {"fine", "gain", "min_matches", "search_step_deg", "search_pitch_deg", "search_max_tilt_deg"});
    servo::StagedOptions& so = o.staged;
    if (st["fine"]) {
      const std::string fine = r.text(st["fine"], k + ".fine");
      const auto parsed = servo::parse_controller(fine);
      if (!parsed || *parsed == servo::ControllerKind::kPoint || *parsed == servo::ControllerKind::kStaged)
        r.fail(st["fine"], k + ".fine", "expected jacobian, decoupled or weighted, got '" + fine + "'");
      so.fine = *parsed;
    }
    constexpr double kDeg = std::numbers::pi / 180.0;
    so.gain = r.number_in(st, k, "gain", so.gain, 0.0, 1.0, true);
    so.min_matches = r.integer_in(st, k, "min_matches", so.min_matches, 4, 100000);
    so.search.step = kDeg * r.number_in(st, k, "search_step_deg", so.search.step / kDeg, 0.0, 45.0, true);
    so.search.pitch = kDeg * r.number_in(st, k, "search_pitch_deg", so.search.pitch / kDeg, 0.0, 90.0, true);
    so.search.max_tilt = kDeg * r.number_in(st, k, "search_max_tilt_deg", so.search.max_tilt / kDeg, 0.0, 170.0, true);
  }
  if (const YAML::Node cf = c["confidence"]) {
    const std::string k = "episode.controller.confidence";
    r.only_keys(cf, k, {"pixel_sigma", "max_sigma_mm", "max_sigma_deg", "min_features"});
    constexpr double kDeg = std::numbers::pi / 180.0;
    servo::ConfidenceOptions& co = o.confidence;
    co.pixel_sigma = r.number_in(cf, k, "pixel_sigma", co.pixel_sigma, 0.0, 10.0, true);
    co.max_sigma_translation =
        1e-3 * r.number_in(cf, k, "max_sigma_mm", 1e3 * co.max_sigma_translation, 0.0, 1000.0, true);
    co.max_sigma_rotation = kDeg * r.number_in(cf, k, "max_sigma_deg", co.max_sigma_rotation / kDeg, 0.0, 90.0, true);
    co.min_features = r.integer_in(cf, k, "min_features", co.min_features, 3, 100000);
  }
}

/// episode.randomize: each key a range [lo, hi] within the key's bounds.
Randomization read_randomize(const Reader& r, const YAML::Node& node) {
  const std::string k = "episode.randomize";
  r.only_keys(node, k,
              {"light_rotation_deg", "light_intensity", "ambient", "noise_sigma", "object_xy_mm", "object_yaw_deg",
               "start_xyz_mm", "start_rpy_deg"});
  auto range = [&](const char* name, double lo, double hi) -> std::optional<Range> {
    const YAML::Node n = node[name];
    if (!n) return std::nullopt;
    const std::string key = k + "." + name;
    const Eigen::VectorXd v = r.vector(n, key, 2);
    std::ostringstream bounds;
    bounds << "expected [lo, hi] with " << lo << " <= lo <= hi <= " << hi;
    if (!(v[0] >= lo && v[0] <= v[1] && v[1] <= hi)) r.fail(n, key, bounds.str());
    return Range{v[0], v[1]};
  };
  Randomization z;
  z.light_rotation_deg = range("light_rotation_deg", -180.0, 180.0);
  z.light_intensity = range("light_intensity", 0.0, 4.0);
  z.ambient = range("ambient", 0.0, 1.0);
  z.noise_sigma = range("noise_sigma", 0.0, 50.0);
  z.object_xy_mm = range("object_xy_mm", -200.0, 200.0);
  z.object_yaw_deg = range("object_yaw_deg", -180.0, 180.0);
  z.start_xyz_mm = range("start_xyz_mm", -200.0, 200.0);
  z.start_rpy_deg = range("start_rpy_deg", -90.0, 90.0);
  return z;
}

void read_teach(const Reader& r, const YAML::Node& t, TeachOptions& o) {
  const std::string k = "episode.teach";
  r.only_keys(
      t, k,
      {"z_ref", "views", "tilt_deg", "shift_mm", "roll_deg", "hide_occluders", "min_view_share", "epipolar_threshold",
       "ambiguity_median_ratio", "ambiguity_norm_ratio", "reference_views", "sift_adaptation", "edge_tracking_below"});
  o.z_ref = r.number_in(t, k, "z_ref", o.z_ref, 0.03, 2.0);
  o.views = r.integer_in(t, k, "views", o.views, 0, 64);
  o.view_tilt = r.number_in(t, k, "tilt_deg", o.view_tilt / kDegree, 0.0, 45.0) * kDegree;
  o.view_shift = r.number_in(t, k, "shift_mm", o.view_shift * 1e3, 0.0, 200.0) * 1e-3;
  o.view_roll = r.number_in(t, k, "roll_deg", o.view_roll / kDegree, 0.0, 90.0) * kDegree;
  o.hide_occluders = r.boolean(t, k, "hide_occluders", o.hide_occluders);
  o.edge_tracking_below = r.integer_in(t, k, "edge_tracking_below", o.edge_tracking_below, 0, 100000);
  o.identification.min_view_share = r.number_in(t, k, "min_view_share", o.identification.min_view_share, 0.0, 1.0);
  o.identification.epipolar_threshold =
      r.number_in(t, k, "epipolar_threshold", o.identification.epipolar_threshold, 0.0, 100.0, true);
  o.identification.ambiguity_median_ratio =
      r.number_in(t, k, "ambiguity_median_ratio", o.identification.ambiguity_median_ratio, 0.0, 1.0);
  o.identification.ambiguity_norm_ratio =
      r.number_in(t, k, "ambiguity_norm_ratio", o.identification.ambiguity_norm_ratio, 0.0, 1.0);
  if (const YAML::Node a = t["sift_adaptation"]) {
    const std::string ka = k + ".sift_adaptation";
    r.only_keys(a, ka, {"enabled", "target_features", "step", "min_contrast_threshold", "max_octave_layers"});
    servo::SiftAdaptation& sa = o.sift_adaptation;
    sa.enabled = r.boolean(a, ka, "enabled", sa.enabled);
    sa.target_features = r.integer_in(a, ka, "target_features", sa.target_features, 1, 100000);
    sa.step = r.number_in(a, ka, "step", sa.step, 0.1, 0.95);
    sa.min_contrast_threshold = r.number_in(a, ka, "min_contrast_threshold", sa.min_contrast_threshold, 0.001, 0.5);
    sa.max_octave_layers = r.integer_in(a, ka, "max_octave_layers", sa.max_octave_layers, 0, 8);
  }
  if (const YAML::Node v = t["reference_views"]) {
    const std::string kv = k + ".reference_views";
    r.only_keys(v, kv, {"tilts_deg", "azimuths", "distance", "verification_views"});
    if (const YAML::Node tilts = v["tilts_deg"]) {
      if (!tilts.IsSequence() || tilts.size() == 0 || tilts.size() > 8)
        r.fail(tilts, kv + ".tilts_deg", "expected a list of 1 to 8 tilts in (0, 80) deg");
      for (std::size_t i = 0; i < tilts.size(); ++i) {
        const double deg = r.number(tilts[i], kv + ".tilts_deg");
        if (!(deg > 0.0 && deg < 80.0)) r.fail(tilts[i], kv + ".tilts_deg", "each tilt must be in (0, 80) deg");
        o.reference_view_tilts.push_back(deg * kDegree);
      }
    } else {
      r.fail(v, kv, "needs tilts_deg (e.g. [30, 50, 65])");
    }
    o.reference_view_azimuths = r.integer_in(v, kv, "azimuths", o.reference_view_azimuths, 1, 24);
    o.reference_view_distance = r.number_in(v, kv, "distance", o.reference_view_distance, 0.3, 5.0);
    o.reference_view_verification = r.integer_in(v, kv, "verification_views", o.reference_view_verification, 1, 16);
  }
}

void read_sequencer(const Reader& r, const YAML::Node& s, SequencerSettings& settings) {
  const std::string k = "episode.sequencer";
  r.only_keys(
      s, k,
      {"translation_tolerance_mm", "rotation_tolerance_deg", "settle_steps", "lift_height", "hold_time", "lost_timeout",
       "stage_timeout", "drop", "transfer_speed", "max_slip", "low_confidence_steps", "tolerance"});
  if (const YAML::Node t = s["tolerance"]) {
    const std::string v = r.text(t, k + ".tolerance");
    if (v == "precision")
      settings.stop = SequencerSettings::Stop::kPrecision;
    else if (v == "capture")
      settings.stop = SequencerSettings::Stop::kCapture;
    else
      r.fail(t, k + ".tolerance", "expected precision or capture, got '" + v + "'");
  }
  grasp::SequencerOptions& o = settings.options;
  o.translation_tolerance =
      r.number_in(s, k, "translation_tolerance_mm", o.translation_tolerance * 1e3, 0.0, 1000.0, true) * 1e-3;
  o.rotation_tolerance =
      r.number_in(s, k, "rotation_tolerance_deg", o.rotation_tolerance / kDegree, 0.0, 90.0, true) * kDegree;
  o.settle_steps = r.integer_in(s, k, "settle_steps", o.settle_steps, 1, 1000);
  o.lift_height = r.number_in(s, k, "lift_height", o.lift_height, 0.05, 1.0);
  o.hold_time = r.number_in(s, k, "hold_time", o.hold_time, 2.0, 60.0);
  o.lost_timeout = r.number_in(s, k, "lost_timeout", o.lost_timeout, 0.0, 600.0, true);
  o.stage_timeout = r.number_in(s, k, "stage_timeout", o.stage_timeout, 0.0, 600.0, true);
  o.low_confidence_steps = r.integer_in(s, k, "low_confidence_steps", o.low_confidence_steps, 1, 100000);
  settings.transfer_speed = r.number_in(s, k, "transfer_speed", settings.transfer_speed, 0.0, 1.0, true);
  o.max_slip = r.number_in(s, k, "max_slip", o.max_slip, 0.0, 0.05, true);
  if (const YAML::Node d = s["drop"]) {
    r.only_keys(d, k + ".drop", {"xyz", "spacing"});
    if (d["xyz"]) settings.drop_xyz = r.vector(d["xyz"], k + ".drop.xyz", 3);
    if (d["spacing"]) settings.drop_spacing = r.vector(d["spacing"], k + ".drop.spacing", 3);
  }
}

void read_gripper(const Reader& r, const YAML::Node& g, grasp::GripperDescription& o) {
  const std::string k = "episode.gripper";
  r.only_keys(g, k,
              {"finger_length", "max_opening", "finger_force", "finger_speed", "finger_friction", "max_linear_speed",
               "max_angular_speed", "max_linear_accel", "max_angular_accel"});
  o.finger_length = r.number_in(g, k, "finger_length", o.finger_length, 0.0, 0.5, true);
  o.max_opening = r.number_in(g, k, "max_opening", o.max_opening, 0.0, 0.5, true);
  o.finger_force = r.number_in(g, k, "finger_force", o.finger_force, 0.0, 1000.0, true);
  o.finger_speed = r.number_in(g, k, "finger_speed", o.finger_speed, 0.0, 2.0, true);
  o.finger_friction = r.number_in(g, k, "finger_friction", o.finger_friction, 0.0, 10.0);
  o.max_linear_speed = r.number_in(g, k, "max_linear_speed", o.max_linear_speed, 0.0, 2.0, true);
  o.max_angular_speed = r.number_in(g, k, "max_angular_speed", o.max_angular_speed, 0.0, 20.0, true);
  o.max_linear_accel = r.number_in(g, k, "max_linear_accel", o.max_linear_accel, 0.0, 50.0, true);
  o.max_angular_accel = r.number_in(g, k, "max_angular_accel", o.max_angular_accel, 0.0, 200.0, true);
}

void read_robot(const Reader& r, const YAML::Node& n, Scenario& s) {
  const std::string k = "episode.robot";
  RobotSpec& spec = s.robot;
  spec.line = n.Mark().line + 1;
  if (n.IsScalar()) {
    spec.model = r.text(n, k);
  } else {
    r.only_keys(n, k, {"model", "urdf", "base", "start_joints_deg", "home_deg", "palm_yaw_deg"});
    if (!n["model"]) r.fail(n, k, "missing key 'model' (katana5, arm6 or floating)");
    spec.model = r.text(n["model"], k + ".model");
    if (n["urdf"]) {
      spec.urdf = r.text(n["urdf"], k + ".urdf");
      if (spec.urdf.is_relative()) spec.urdf = s.file.parent_path() / spec.urdf;
    }
    if (n["base"]) {
      spec.base = r.pose(n["base"], k + ".base");
      // An arm stands at the table: a base farther than 100 m from the origin is a typo, and its
      // distances would overflow the reach check's arithmetic.
      if (spec.base->translation().cwiseAbs().maxCoeff() > 100.0)
        r.fail(n["base"], k + ".base.xyz", "must be within 100 m of the world origin");
    }
    if (n["palm_yaw_deg"]) spec.palm_yaw = r.number_in(n, k, "palm_yaw_deg", 0.0, -360.0, 360.0) * kDegree;
  }
  const YAML::Node model_node = n.IsScalar() ? n : n["model"];
  if (spec.model == "floating") {
    if (n.IsMap() && n.size() > 1) r.fail(n, k, "a floating palm takes no other keys");
    return;
  }
  try {
    if (!spec.urdf.empty()) {
      spec.description = robot::load_urdf(spec.urdf);
    } else {
      spec.description = robot::load_urdf(robot::builtin_robot_file(spec.model));
    }
  } catch (const robot::RobotError& ex) {
    r.fail(spec.urdf.empty() ? model_node : n["urdf"], spec.urdf.empty() ? k + ".model" : k + ".urdf", ex.what());
  }
  const int dofs = spec.description->dofs();
  auto joints = [&](const char* key) -> std::optional<Eigen::VectorXd> {
    if (!n.IsMap() || !n[key]) return std::nullopt;
    const Eigen::VectorXd v = r.vector(n[key], k + "." + key, dofs) * kDegree;
    const Eigen::VectorXd lo = spec.description->lower_limits(), hi = spec.description->upper_limits();
    const auto names = spec.description->joint_names();
    for (int j = 0; j < dofs; ++j)
      if (v(j) < lo(j) - 1e-9 || v(j) > hi(j) + 1e-9) {
        std::ostringstream os;
        os.setf(std::ios::fixed);
        os.precision(1);
        os << "joint " << names[static_cast<std::size_t>(j)] << " = " << v(j) / kDegree
           << " deg is outside its limits [" << lo(j) / kDegree << ", " << hi(j) / kDegree << "] deg";
        r.fail(n[key], k + "." + key, os.str());
      }
    return v;
  };
  spec.start_joints = joints("start_joints_deg");
  spec.home = joints("home_deg");
}

void read_episode(const Reader& r, const YAML::Node& e, Scenario& s) {
  r.only_keys(e, "episode",
              {"name", "targets", "distractors", "order", "start", "blind_start", "controller", "control", "sift",
               "matcher", "tracking", "teach", "sequencer", "gripper", "robot", "randomize"});
  if (e["name"]) s.name = r.name(e["name"], "episode.name");
  s.blind_start = r.boolean(e, "episode", "blind_start", false);

  // Default start displacement for every target (the first may start from a camera pose).
  TaskDisplacement default_start;
  default_start.x = 0.02, default_start.y = -0.015, default_start.z = 0.03;
  default_start.alpha = 5.0 * kDegree, default_start.gamma = 10.0 * kDegree;
  if (const YAML::Node st = e["start"]) {
    r.only_keys(st, "episode.start", {"displacement", "orbit", "camera_pose"});
    if ((st["displacement"] ? 1 : 0) + (st["orbit"] ? 1 : 0) + (st["camera_pose"] ? 1 : 0) > 1)
      r.fail(st, "episode.start", "give one of displacement, orbit or camera_pose");
    if (st["displacement"]) default_start = r.displacement(st["displacement"], "episode.start.displacement");
    if (st["orbit"]) default_start = r.orbit(st["orbit"], "episode.start.orbit");
    if (st["camera_pose"]) s.start_camera_pose = r.pose(st["camera_pose"], "episode.start.camera_pose");
  }

  std::set<std::string> objects;
  for (const auto& o : s.scene.world.objects) objects.insert(o.name);
  const YAML::Node targets = e["targets"];
  // `targets: all`: every object of the scene but the distractors, in scene order.
  const bool all = targets && targets.IsScalar() && targets.Scalar() == "all";
  if (!all && (!targets || !targets.IsSequence() || targets.size() == 0))
    r.fail(targets ? targets : e, "episode.targets", "expected a non-empty list of object names, or all");
  std::set<std::string> seen;
  for (std::size_t i = 0; !all && i < targets.size(); ++i) {
    const YAML::Node t = targets[i];
    const std::string key = "episode.targets[" + std::to_string(i) + "]";
    TargetSpec spec;
    spec.start = default_start;
    // (No assignment between YAML::Node variables: it would overwrite the referenced node.)
    if (t.IsMap()) {
      r.only_keys(t, key, {"name", "camera_yaw_deg", "start", "grasp_depth"});
      if (!t["name"]) r.fail(t, key, "missing key 'name'");
      if (t["camera_yaw_deg"]) spec.camera_yaw = r.number_in(t, key, "camera_yaw_deg", 0.0, -360.0, 360.0) * kDegree;
      if (t["start"]) spec.start = r.displacement(t["start"], key + ".start");
      if (t["grasp_depth"]) spec.grasp_depth = r.number_in(t, key, "grasp_depth", 0.0, 0.0, 0.3, true);
    }
    const YAML::Node name_node = t.IsMap() ? t["name"] : t;
    spec.name = r.text(name_node, key);
    if (objects.count(spec.name) == 0U) r.fail(name_node, key, "no object named '" + spec.name + "' in the scene");
    if (!seen.insert(spec.name).second) r.fail(name_node, key, "target '" + spec.name + "' listed twice");
    s.targets.push_back(spec);
  }
  if (const YAML::Node d = e["distractors"]) {
    if (!d.IsSequence()) r.fail(d, "episode.distractors", "expected a list of object names");
    for (std::size_t i = 0; i < d.size(); ++i) {
      const std::string key = "episode.distractors[" + std::to_string(i) + "]";
      const std::string name = r.text(d[i], key);
      if (objects.count(name) == 0U) r.fail(d[i], key, "no object named '" + name + "' in the scene");
      if (seen.count(name) != 0U) r.fail(d[i], key, "'" + name + "' is also a target");
      s.distractors.push_back(name);
    }
  }
  if (all) {
    for (const auto& o : s.scene.world.objects)
      if (std::find(s.distractors.begin(), s.distractors.end(), o.name) == s.distractors.end()) {
        TargetSpec spec;
        spec.name = o.name;
        spec.start = default_start;
        s.targets.push_back(spec);
      }
    if (s.targets.empty()) r.fail(targets, "episode.targets", "all: the scene has no object that is not a distractor");
    s.order = Scenario::Order::kAuto;
  }
  if (const YAML::Node o = e["order"]) {
    const std::string order = r.text(o, "episode.order");
    if (order == "listed")
      s.order = Scenario::Order::kListed;
    else if (order == "auto")
      s.order = Scenario::Order::kAuto;
    else
      r.fail(o, "episode.order", "expected listed or auto, got '" + order + "'");
  }

  if (e["controller"]) read_controller(r, e["controller"], s.controller);
  if (const YAML::Node c = e["control"]) {
    const std::string k = "episode.control";
    r.only_keys(
        c, k,
        {"mode", "period", "latency", "max_steps", "min_features", "residual_window", "feedforward", "motion_theta"});
    if (c["feedforward"]) {
      const std::string f = r.text(c["feedforward"], k + ".feedforward");
      if (f == "auto")
        s.control.feedforward = ControlTiming::Feedforward::kAuto;
      else if (f == "true" || f == "on")
        s.control.feedforward = ControlTiming::Feedforward::kOn;
      else if (f == "false" || f == "off")
        s.control.feedforward = ControlTiming::Feedforward::kOff;
      else
        r.fail(c["feedforward"], k + ".feedforward", "expected auto, true or false, got '" + f + "'");
    }
    s.control.motion.theta = r.number_in(c, k, "motion_theta", s.control.motion.theta, 0.05, 0.95);
    if (c["mode"]) {
      const std::string mode = r.text(c["mode"], k + ".mode");
      if (mode == "look_then_move") {
        s.control.mode = ControlMode::kLookThenMove;
      } else if (mode == "continuous") {
        s.control.mode = ControlMode::kContinuous;
      } else {
        r.fail(c["mode"], k + ".mode", "expected look_then_move or continuous, got '" + mode + "'");
      }
    }
    s.control.period = r.number_in(c, k, "period", s.control.period, 0.0, 10.0, true);
    s.control.latency = r.number_in(c, k, "latency", s.control.latency, 0.0, 10.0);
    s.control.max_steps = r.integer_in(c, k, "max_steps", s.control.max_steps, 1, 100000);
    s.control.min_features = r.integer_in(c, k, "min_features", s.control.min_features, 1, 1000);
    s.control.residual_window = r.integer_in(c, k, "residual_window", s.control.residual_window, 1, 50);
    if (s.control.period < s.scene.world.time_step)
      r.fail(c["period"], k + ".period", "must be at least one physics time step");
  }
  if (const YAML::Node c = e["sift"]) {
    const std::string k = "episode.sift";
    r.only_keys(c, k, {"max_features", "contrast_threshold", "edge_threshold", "first_octave"});
    s.sift.max_features = r.integer_in(c, k, "max_features", s.sift.max_features, 0, 100000);
    if (const YAML::Node f = c["first_octave"]) {
      const std::string v = r.text(f, k + ".first_octave");
      if (v == "model")
        s.sift_first_octave_from_model = true;
      else if (v == "-1" || v == "0")
        s.sift.first_octave = std::stoi(v);
      else
        r.fail(f, k + ".first_octave", "expected -1, 0 or model, got '" + v + "'");
    }
    s.sift.contrast_threshold = r.number_in(c, k, "contrast_threshold", s.sift.contrast_threshold, 0.0, 1.0, true);
    s.sift.edge_threshold = r.number_in(c, k, "edge_threshold", s.sift.edge_threshold, 0.0, 1000.0, true);
  }
  if (const YAML::Node c = e["matcher"]) {
    const std::string k = "episode.matcher";
    r.only_keys(c, k, {"ratio", "orientation_tolerance_deg", "geometric_model", "geometric_tolerance_px"});
    s.matcher.ratio = r.number_in(c, k, "ratio", s.matcher.ratio, 0.0, 1.0, true);
    s.matcher.orientation_tolerance =
        r.number_in(c, k, "orientation_tolerance_deg", s.matcher.orientation_tolerance / kDegree, 0.0, 180.0, true) *
        kDegree;
    if (c["geometric_model"]) {
      const std::string model = r.text(c["geometric_model"], k + ".geometric_model");
      const auto parsed = servo::parse_geometric_model(model);
      if (!parsed)
        r.fail(c["geometric_model"], k + ".geometric_model",
               "expected homography, fundamental or none, got '" + model + "'");
      s.matcher.geometric_model = *parsed;
    }
    s.matcher.geometric_tolerance =
        r.number_in(c, k, "geometric_tolerance_px", s.matcher.geometric_tolerance, 0.0, 1000.0, true);
  }
  if (const YAML::Node t = e["tracking"]) {
    const std::string k = "episode.tracking";
    r.only_keys(t, k, {"enabled", "sift_period", "full_frame_period", "max_features", "crop_margin_px"});
    if (r.boolean(t, k, "enabled", true)) {
      servo::TrackerOptions o;
      o.sift_period = r.integer_in(t, k, "sift_period", o.sift_period, 1, 1000);
      o.full_frame_period = r.integer_in(t, k, "full_frame_period", o.full_frame_period, 0, 1000);
      o.max_features = r.integer_in(t, k, "max_features", o.max_features, 0, 100000);
      o.crop_margin = r.number_in(t, k, "crop_margin_px", o.crop_margin, 0.0, 10000.0, false);
      s.tracking = o;
    }
  }
  if (e["teach"]) read_teach(r, e["teach"], s.teach);
  if (e["sequencer"]) read_sequencer(r, e["sequencer"], s.sequencer);
  if (e["gripper"]) read_gripper(r, e["gripper"], s.gripper);
  if (e["robot"]) read_robot(r, e["robot"], s);
  if (const YAML::Node rz = e["randomize"]) s.randomize = read_randomize(r, rz);
  try {
    s.gripper.validate();
  } catch (const std::exception& ex) {
    r.fail(e["gripper"] ? e["gripper"] : e, "episode.gripper", ex.what());
  }
}

}  // namespace

void use_robot(Scenario& scenario, const std::string& model) {
  RobotSpec& r = scenario.robot;
  if (model == r.model && r.urdf.empty()) return;
  r.model = model;
  r.urdf.clear();
  r.description.reset();
  r.start_joints.reset();
  r.home.reset();
  r.palm_yaw.reset();
  r.base.reset();  // a base placed for another arm does not suit this one
  if (model == "floating") return;
  try {
    r.description = robot::load_urdf(robot::builtin_robot_file(model));
  } catch (const robot::RobotError& e) {
    throw ScenarioError(scenario.file.string() + ": --robot " + model + ": " + e.what());
  }
}

Eigen::Isometry3d TaskDisplacement::pose(double z_ref) const {
  if (!about_object) return synth::pose_from_task(x, y, z, alpha, beta, gamma);
  // Tilting about the in-plane axis k turns the reference camera's offset from the face centre,
  // (0, 0, -z_ref), towards +x for azimuth 0.
  const Eigen::Vector3d k(std::sin(azimuth), -std::cos(azimuth), 0.0);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(tilt, k).toRotationMatrix();
  const Eigen::Vector3d centre(0.0, 0.0, z_ref);
  Eigen::Isometry3d X_RC = Eigen::Isometry3d::Identity();
  X_RC.linear() = R * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X_RC.translation() = centre + R * Eigen::Vector3d(0.0, 0.0, -distance * z_ref);
  return X_RC;
}

Scenario load_scenario(const std::filesystem::path& file, sim::ModelCache* cache) {
  return parse_scenario(Reader(file).read_file("scenario"), file, cache);
}

Scenario load_scenario(const std::filesystem::path& file, const std::vector<Override>& overrides,
                       sim::ModelCache* cache) {
  if (overrides.empty()) return load_scenario(file, cache);
  const std::string text = Reader(file).read_file("scenario");
  return parse_scenario(scenario_with_overrides(text, file, overrides), file, cache);
}

std::string scenario_with_overrides(const std::string& text, const std::filesystem::path& file,
                                    const std::vector<Override>& overrides) {
  const Reader r(file);
  return r.guarded([&] {
    YAML::Node root = r.parse_mapping(text, "scenario");
    for (const Override& o : overrides) {
      const std::string where = file.string() + ": override " + o.key + ": ";
      if (o.key.empty() || o.key.front() == '.' || o.key.back() == '.' || o.key.find("..") != std::string::npos)
        throw ScenarioError(where + "expected a dotted key path such as episode.controller.kind");
      YAML::Node value;
      try {
        value = YAML::Load(o.value);
      } catch (const YAML::Exception& e) {
        throw ScenarioError(where + "the value is not YAML (" + e.msg + ")");
      }
      // Walk the path; maps gain missing keys, lists must hold the index. (No assignment
      // between YAML::Node variables: it would overwrite the referenced node, hence the
      // reset() to re-seat the handle.)
      std::vector<std::string> parts;
      for (std::size_t at = 0;;) {
        const std::size_t dot = o.key.find('.', at);
        parts.push_back(o.key.substr(at, dot == std::string::npos ? std::string::npos : dot - at));
        if (dot == std::string::npos) break;
        at = dot + 1;
      }
      YAML::Node node;
      node.reset(root);
      std::string walked;
      for (std::size_t i = 0; i < parts.size(); ++i) {
        const std::string& part = parts[i];
        walked += (walked.empty() ? "" : ".") + part;
        const bool last = i + 1 == parts.size();
        if (node.IsSequence()) {
          std::size_t index = 0;
          const bool numeric =
              !part.empty() && part.size() <= 6 && part.find_first_not_of("0123456789") == std::string::npos;
          if (numeric) index = static_cast<std::size_t>(std::stoul(part));
          if (!numeric || index >= node.size())
            throw ScenarioError(where + walked + ": the list has " + std::to_string(node.size()) +
                                " entries (an index 0.." + std::to_string(node.size() == 0 ? 0 : node.size() - 1) +
                                " expected)");
          if (last) {
            node[index] = value;
          } else {
            YAML::Node child = node[index];
            node.reset(child);
          }
        } else if (node.IsMap() || node.IsNull()) {
          if (last) {
            node[part] = value;
          } else {
            if (!node[part]) node[part] = YAML::Node(YAML::NodeType::Map);
            YAML::Node child = node[part];
            node.reset(child);
          }
        } else {
          throw ScenarioError(where + walked.substr(0, walked.size() - part.size() - 1) +
                              " is a value, not a mapping or a list");
        }
      }
    }
    YAML::Emitter out;
    out << root;
    return std::string(out.c_str()) + "\n";
  });
}

namespace {
Scenario parse_scenario_with(const Reader& r, const std::string& text, const std::filesystem::path& file,
                             sim::ModelCache* cache);
}  // namespace

Scenario parse_scenario(const std::string& text, const std::filesystem::path& file, sim::ModelCache* cache) {
  const Reader r(file);
  return r.guarded([&] { return parse_scenario_with(r, text, file, cache); });
}

namespace {
Scenario parse_scenario_with(const Reader& r, const std::string& text, const std::filesystem::path& file,
                             sim::ModelCache* cache) {
  const YAML::Node root = r.parse_mapping(text, "scenario");
  const YAML::Node episode = root["episode"];
  if (!episode) throw ScenarioError(file.string() + ": missing the top-level 'episode:' section (targets, start, ...)");

  Scenario s;
  s.file = file;
  s.name = file.stem().string();
  try {
    s.scene = sim::parse_scene(text, file, {"episode", "observer"}, cache);
  } catch (const sim::SimError& e) {
    throw ScenarioError(e.what());
  }
  read_episode(r, episode, s);
  if (const YAML::Node observer = root["observer"]) s.observer = read_observer(r, observer);
  return s;
}
}  // namespace

}  // namespace siftservo::demo
