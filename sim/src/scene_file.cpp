// Scene file reading with yaml-cpp; every error names file:line:column and the key path.
#include "siftservo/sim/scene_file.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <set>
#include <sstream>

#include "siftservo/sim/clutter.hpp"
#include "siftservo/sim/yaml_reader.hpp"

namespace siftservo::sim {

namespace {

/// The smallest physics time step a scene may ask for [s].
constexpr double kMinTimeStep = 1e-5;

/// Reads typed values out of YAML nodes, reporting "file:line:col: key: problem".
class Reader : public YamlReader {
 public:
  /// Meshes and textures through `cache` when given (shared by several loads), else its own.
  explicit Reader(const std::filesystem::path& file, ModelCache* cache = nullptr)
      : YamlReader(file), cache_(cache != nullptr ? cache : &own_cache_) {}
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  Eigen::Vector3d colour(const YAML::Node& node, const std::string& key) const {
    if (node.IsScalar()) {
      const double v = number(node, key);
      if (v < 0.0 || v > 1.0) fail(node, key, "must be in [0, 1]");
      return Eigen::Vector3d::Constant(v);
    }
    Eigen::Vector3d c = vector(node, key, 3);
    if (c.minCoeff() < 0.0 || c.maxCoeff() > 1.0) fail(node, key, "RGB values must be in [0, 1]");
    return c;
  }

  std::filesystem::path relative_file(const YAML::Node& node, const std::string& key) const {
    std::filesystem::path p(text(node, key));
    if (p.is_relative()) p = file().parent_path() / p;
    if (!std::filesystem::exists(p)) fail(node, key, "file not found: " + p.string());
    return p;
  }

  /// A model from `asset: NAME` (generated assets) or `mesh: FILE` with load options.
  std::shared_ptr<const Model> model(const YAML::Node& map, const std::string& key) const {
    LoadOptions options;
    options.scale = number_in(map, key, "scale", 1.0, 0.0, 1e6, true);
    if (map["up_axis"]) {
      const std::string up = text(map["up_axis"], join(key, "up_axis"));
      if (up == "y")
        options.up_axis = UpAxis::kY;
      else if (up != "z")
        fail(map["up_axis"], join(key, "up_axis"), "expected y or z, got '" + up + "'");
    }
    options.recentre = boolean(map, key, "recentre", false);
    // A texture that is missing or cannot be read is an error unless the scene names the colour
    // to draw instead.
    const bool fallback = static_cast<bool>(map["texture_fallback"]);
    if (fallback)
      options.fallback_colour = colour(map["texture_fallback"], join(key, "texture_fallback")).cast<float>();
    std::filesystem::path path;
    YAML::Node where;
    if (map["asset"]) {
      where = map["asset"];
      path = default_asset_dir() / (text(where, join(key, "asset")) + ".obj");
      if (!std::filesystem::exists(path))
        fail(where, join(key, "asset"),
             "no generated asset " + path.string() + " (build the assets, or set SIFTSERVO_ASSET_DIR)");
    } else if (map["mesh"]) {
      where = map["mesh"];
      path = relative_file(where, join(key, "mesh"));
    } else {
      return nullptr;
    }
    std::shared_ptr<const Model> model;
    try {
      model = cache_->load(path, options);
    } catch (const ModelError& e) {
      fail(where, key, e.what());
    }
    if (!fallback)
      for (const Material& m : model->materials)
        if (m.texture.empty() && !m.texture_source.empty())
          fail(where, key,
               path.string() + ": material '" + m.name + "': texture " + m.texture_source +
                   " is missing or unreadable: " + m.texture_problem +
                   " (add texture_fallback: [r, g, b] to draw that colour instead)");
    return model;
  }

  CollisionShape shape(const YAML::Node& map, const std::string& key, CollisionShape::Kind fallback) const {
    CollisionShape s;
    s.kind = fallback;
    if (map["shape"]) {
      const std::string kind = text(map["shape"], join(key, "shape"));
      if (kind == "hull")
        s.kind = CollisionShape::Kind::kConvexHull;
      else if (kind == "fine_hull")
        s.kind = CollisionShape::Kind::kFineHull;
      else if (kind == "box")
        s.kind = CollisionShape::Kind::kBox;
      else if (kind == "cylinder")
        s.kind = CollisionShape::Kind::kCylinder;
      else
        fail(map["shape"], join(key, "shape"), "expected hull, fine_hull, box or cylinder, got '" + kind + "'");
    }
    if (map["shape_size"]) {
      const Eigen::Vector3d size = vector(map["shape_size"], join(key, "shape_size"), 3);
      if (size.minCoeff() <= 0.0) fail(map["shape_size"], join(key, "shape_size"), "sizes must be > 0");
      s.size = size;
    }
    return s;
  }

  /// A texture file through the cache (empty when unreadable).
  cv::Mat texture(const std::filesystem::path& path) const { return cache_->texture(path); }

  /// A list of at most `limit` entries (an error at the list's line otherwise).
  void at_most(const YAML::Node& list, const std::string& key, std::size_t limit, const std::string& what) const {
    if (list.size() > limit)
      fail(list, key, std::to_string(list.size()) + " " + what + ": too many (at most " + std::to_string(limit) + ")");
  }

  /// `conveyor:` (scenarios/README.md): the belt box on the table, its velocity (constant or
  /// keyframed, mm/s), its friction and its end.
  ConveyorDescription conveyor(const YAML::Node& c) const {
    const std::string key = "conveyor";
    if (!c.IsMap()) fail(c, key, "expected a mapping");
    only_keys(c, key, {"name", "centre", "size", "yaw_deg", "velocity_mm_s", "keyframes", "friction", "end", "colour"});
    ConveyorDescription d;
    if (c["name"]) d.name = name(c["name"], key + ".name");
    if (c["centre"]) d.centre_xy = vector(c["centre"], key + ".centre", 2);
    if (c["size"]) {
      d.size = vector(c["size"], key + ".size", 3);
      if (d.size.minCoeff() <= 0.0) fail(c["size"], key + ".size", "sizes must be > 0");
      if (d.size.maxCoeff() > 100.0) fail(c["size"], key + ".size", "sizes must be at most 100 m");
    }
    d.yaw = number_in(c, key, "yaw_deg", 0.0, -360.0, 360.0) * kDegree;
    d.friction = number_in(c, key, "friction", d.friction, 0.0, 10.0);
    if (c["end"]) {
      const std::string end = text(c["end"], key + ".end");
      if (end != "open" && end != "stop") fail(c["end"], key + ".end", "expected open or stop, got '" + end + "'");
      d.stop = end == "stop";
    }
    auto velocity = [&](const YAML::Node& node, const std::string& k) {
      Eigen::Vector3d v = vector(node, k, 3) * 1e-3;
      if (v.z() != 0.0) fail(node, k, "the belt moves horizontally: z must be 0");
      if (v.norm() > 2.0) fail(node, k, "at most 2000 mm/s");
      return v;
    };
    if (c["velocity_mm_s"] && c["keyframes"])
      fail(c["keyframes"], key + ".keyframes", "give velocity_mm_s or keyframes, not both");
    if (const YAML::Node v = c["velocity_mm_s"]) d.velocity.push_back({0.0, velocity(v, key + ".velocity_mm_s")});
    if (const YAML::Node k = c["keyframes"]) {
      if (!k.IsSequence() || k.size() == 0) fail(k, key + ".keyframes", "expected a non-empty list");
      at_most(k, key + ".keyframes", kMaxKeyframes, "keyframes");
      for (std::size_t j = 0; j < k.size(); ++j) {
        const std::string kk = key + ".keyframes[" + std::to_string(j) + "]";
        BeltKeyframe f;
        f.t = keyframe_time(k[j], kk);
        only_keys(k[j], kk, {"t", "velocity_mm_s"});
        if (!k[j]["velocity_mm_s"]) fail(k[j], kk, "missing key 'velocity_mm_s'");
        f.velocity_W = velocity(k[j]["velocity_mm_s"], kk + ".velocity_mm_s");
        if (!d.velocity.empty() && !(f.t > d.velocity.back().t))
          fail(k[j]["t"], kk + ".t", "keyframe times must increase strictly");
        d.velocity.push_back(f);
      }
    }
    if (d.velocity.empty()) fail(c, key, "needs velocity_mm_s: [x, y, 0] or keyframes");
    if (c["colour"]) {
      Material m;
      m.diffuse = colour(c["colour"], key + ".colour").cast<float>();
      d.model = make_box_model(d.size, m);
    }
    return d;
  }

  /// A tray (scenarios/README.md): `{name, centre, size, yaw_deg, wall_height, wall_thickness,
  /// colour, friction}`, sizes in m.
  TrayDescription tray(const YAML::Node& t, const std::string& key, const std::string& default_name) const {
    if (!t.IsMap()) fail(t, key, "expected a mapping");
    only_keys(t, key, {"name", "centre", "size", "yaw_deg", "wall_height", "wall_thickness", "colour", "friction"});
    TrayDescription d;
    d.name = t["name"] ? name(t["name"], key + ".name") : default_name;
    if (t["centre"]) d.centre_xy = vector(t["centre"], key + ".centre", 2);
    if (t["size"]) {
      d.inner_size = vector(t["size"], key + ".size", 2);
      if (d.inner_size.minCoeff() <= 0.0 || d.inner_size.maxCoeff() > 10.0)
        fail(t["size"], key + ".size", "sizes must be in (0, 10] m");
    }
    d.yaw = number_in(t, key, "yaw_deg", 0.0, -360.0, 360.0) * kDegree;
    d.wall_height = number_in(t, key, "wall_height", d.wall_height, 0.0, 1.0, true);
    d.wall_thickness = number_in(t, key, "wall_thickness", d.wall_thickness, 0.0, 0.2, true);
    d.friction = number_in(t, key, "friction", d.friction, 0.0, 10.0);
    if (t["colour"]) d.colour = colour(t["colour"], key + ".colour").cast<float>();
    return d;
  }

  /// The physical part of an object entry (name, model, shape, mass, friction, restitution).
  ObjectDescription object(const YAML::Node& o, const std::string& key) const {
    ObjectDescription d;
    if (!o["name"]) fail(o, key, "missing key 'name'");
    d.name = name(o["name"], key + ".name");
    d.model = model(o, key);
    if (!d.model) fail(o, key, "needs 'asset: NAME' or 'mesh: FILE'");
    d.shape = shape(o, key, CollisionShape::Kind::kConvexHull);
    d.mass = number_in(o, key, "mass", 0.3, 0.0, 1000.0, true);
    d.friction = number_in(o, key, "friction", 0.6, 0.0, 10.0);
    d.restitution = number_in(o, key, "restitution", 0.0, 0.0, 1.0);
    return d;
  }

  /// `clutter:` (scenarios/README.md): the region, the items with their counts, the drop.
  ClutterDescription clutter(const YAML::Node& c, std::uint64_t seed) const {
    const std::string key = "clutter";
    if (!c.IsMap()) fail(c, key, "expected a mapping");
    only_keys(c, key, {"centre", "size", "items", "drop_height", "tilt_deg", "settle_time", "seed", "tray"});
    ClutterDescription d;
    d.seed = c["seed"] ? static_cast<std::uint64_t>(number_in(c, key, "seed", 0, 0, 1e15)) : seed;
    if (c["centre"]) d.centre_xy = vector(c["centre"], key + ".centre", 2);
    if (c["size"]) {
      d.size = vector(c["size"], key + ".size", 2);
      if (d.size.minCoeff() <= 0.0 || d.size.maxCoeff() > 10.0)
        fail(c["size"], key + ".size", "sizes must be in (0, 10] m");
    }
    d.drop_height = number_in(c, key, "drop_height", d.drop_height, 0.0, 1.0);
    d.max_tilt = number_in(c, key, "tilt_deg", 0.0, 0.0, 90.0) * kDegree;
    d.settle_time = number_in(c, key, "settle_time", d.settle_time, 0.0, 10.0, true);
    const YAML::Node items = c["items"];
    if (!items || !items.IsSequence() || items.size() == 0) fail(c, key + ".items", "expected a non-empty list");
    at_most(items, key + ".items", kMaxClutterObjects, "items");
    std::size_t total = 0;
    for (std::size_t i = 0; i < items.size(); ++i) {
      const YAML::Node o = items[i];
      const std::string k = key + ".items[" + std::to_string(i) + "]";
      only_keys(o, k,
                {"name", "asset", "mesh", "scale", "up_axis", "recentre", "texture_fallback", "shape", "shape_size",
                 "mass", "friction", "restitution", "rpy_deg", "count"});
      ClutterItem item;
      item.object = object(o, k);
      if (o["rpy_deg"]) {
        const Eigen::Vector3d rpy = vector(o["rpy_deg"], k + ".rpy_deg", 3) * kDegree;
        item.R_rest = pose_from_xyz_rpy(0.0, 0.0, 0.0, rpy.x(), rpy.y(), rpy.z()).linear();
      }
      const double count = number_in(o, k, "count", 1, 1, static_cast<double>(kMaxClutterObjects));
      if (count != std::floor(count)) fail(o["count"], k + ".count", "must be a whole number");
      item.count = static_cast<int>(count);
      total += static_cast<std::size_t>(item.count);
      d.items.push_back(std::move(item));
    }
    if (total > kMaxClutterObjects)
      fail(items, key + ".items",
           std::to_string(total) + " objects: too many (at most " + std::to_string(kMaxClutterObjects) + ")");
    if (const YAML::Node t = c["tray"]) {
      const bool plain = t.IsScalar();
      if (!plain || boolean(c, key, "tray", false)) {
        TrayDescription tray = plain ? TrayDescription{} : this->tray(t, key + ".tray", "tray");
        if (plain || !t["centre"]) tray.centre_xy = d.centre_xy;
        // The walls 2 cm around the region: a drop that settles against them is inside.
        if (plain || !t["size"]) tray.inner_size = d.size + Eigen::Vector2d::Constant(0.04);
        d.tray = tray;
      }
    }
    return d;
  }

  /// A keyframe time: finite and in [0, kMaxSimulatedTime] s.
  double keyframe_time(const YAML::Node& keyframe, const std::string& key) const {
    if (!keyframe.IsMap()) fail(keyframe, key, "expected a mapping {t: ..., xyz: ..., rpy_deg: ...}");
    if (!keyframe["t"]) fail(keyframe, key, "missing key 't'");
    return number_in(keyframe, key, "t", 0.0, 0.0, kMaxSimulatedTime);
  }

 private:
  // Each mesh and texture file is read once per scene (or per cache), however many objects use it.
  ModelCache own_cache_;
  ModelCache* cache_;
};

/// Lowest z of a model's vertices after rotation R.
double lowest_z(const Model& model, const Eigen::Matrix3d& R) {
  double z = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& p : model.all_positions()) z = std::min(z, (R * p).z());
  return z;
}

}  // namespace

SceneDescription load_scene_file(const std::filesystem::path& file) {
  return parse_scene(Reader(file).read_file("scene"), file);
}

SceneDescription load_scene_file(const std::filesystem::path& file, const std::set<std::string>& ignored,
                                 ModelCache* cache) {
  return parse_scene(Reader(file).read_file("scene"), file, ignored, cache);
}

namespace {
SceneDescription parse_scene_with(const Reader& r, const std::string& text, const std::filesystem::path& file,
                                  const std::set<std::string>& ignored);
}  // namespace

SceneDescription parse_scene(const std::string& text, const std::filesystem::path& file,
                             const std::set<std::string>& ignored, ModelCache* cache) {
  const Reader r(file, cache);
  return r.guarded([&] { return parse_scene_with(r, text, file, ignored); });
}

namespace {
SceneDescription parse_scene_with(const Reader& r, const std::string& text, const std::filesystem::path& file,
                                  const std::set<std::string>& ignored) {
  const YAML::Node root = r.parse_mapping(text, "scene");
  std::set<std::string> allowed{"seed",   "physics", "table",   "objects",    "occluders", "conveyor", "trays",
                                "camera", "lights",  "ambient", "background", "noise",     "shadows",  "clutter"};
  allowed.insert(ignored.begin(), ignored.end());
  r.only_keys(root, "", allowed);
  SceneDescription s;
  s.file = file;
  if (root["seed"]) s.seed = static_cast<std::uint64_t>(r.number_in(root, "", "seed", 0, 0, 1e15));

  // physics
  if (const YAML::Node p = root["physics"]) {
    r.only_keys(p, "physics", {"time_step", "gravity", "settle_time"});
    // At least 10 us: every simulated second costs 1 / time_step physics steps (settling, the
    // servo's periods, the grasp's stage timeouts), so 1e-9 would run for days.
    s.world.time_step = r.number_in(p, "physics", "time_step", 1.0 / 240.0, kMinTimeStep, 0.1);
    if (p["gravity"]) s.world.gravity = r.vector(p["gravity"], "physics.gravity", 3);
    s.settle_time = r.number_in(p, "physics", "settle_time", 0.0, 0.0, 600.0);
    // Settling is done before any frame: its physics steps are bounded as a product.
    if (s.settle_time / s.world.time_step > kMaxSettleSteps) {
      std::ostringstream os;
      os << s.settle_time << " s at a time step of " << s.world.time_step << " s is "
         << std::llround(s.settle_time / s.world.time_step) << " physics steps (at most " << kMaxSettleSteps
         << "): a shorter settle_time or a longer time_step";
      r.fail(p["settle_time"], "physics.settle_time", os.str());
    }
  }

  // table
  if (const YAML::Node t = root["table"]) {
    r.only_keys(t, "table",
                {"size", "top_height", "centre", "friction", "asset", "mesh", "scale", "up_axis", "recentre",
                 "texture_fallback"});
    if (t["size"]) {
      s.world.table.size = r.vector(t["size"], "table.size", 3);
      if (s.world.table.size.minCoeff() <= 0.0) r.fail(t["size"], "table.size", "sizes must be > 0");
    }
    s.world.table.top_height = r.number_in(t, "table", "top_height", 0.75, -100.0, 100.0);
    if (t["centre"]) s.world.table.centre_xy = r.vector(t["centre"], "table.centre", 2);
    s.world.table.friction = r.number_in(t, "table", "friction", 0.7, 0.0, 10.0);
    s.world.table.model = r.model(t, "table");
  }

  if (const YAML::Node c = root["conveyor"]) s.world.conveyor = r.conveyor(c);

  // objects
  if (const YAML::Node objects = root["objects"]) {
    if (!objects.IsSequence()) r.fail(objects, "objects", "expected a list");
    r.at_most(objects, "objects", kMaxSceneObjects, "objects");
    for (std::size_t i = 0; i < objects.size(); ++i) {
      const YAML::Node o = objects[i];
      const std::string key = "objects[" + std::to_string(i) + "]";
      r.only_keys(o, key,
                  {"name", "asset", "mesh", "scale", "up_axis", "recentre", "texture_fallback", "shape", "shape_size",
                   "mass", "friction", "restitution", "pose", "on_table", "on_conveyor"});
      ObjectDescription d = r.object(o, key);
      if (o["pose"]) d.X_WO = r.pose(o["pose"], key + ".pose");
      if (r.boolean(o, key, "on_table", false)) {
        // Rest the lowest vertex on the table top, 1 mm above it.
        d.X_WO.translation().z() = s.world.table.top_height - lowest_z(*d.model, d.X_WO.linear()) + 0.001;
      }
      if (r.boolean(o, key, "on_conveyor", false)) {
        // The same on the belt's top.
        if (!s.world.conveyor) r.fail(o["on_conveyor"], key + ".on_conveyor", "the scene has no conveyor");
        if (o["on_table"] && r.boolean(o, key, "on_table", false))
          r.fail(o["on_conveyor"], key + ".on_conveyor", "on_table and on_conveyor exclude each other");
        const double top = s.world.table.top_height + s.world.conveyor->size.z();
        d.X_WO.translation().z() = top - lowest_z(*d.model, d.X_WO.linear()) + 0.001;
      }
      s.world.objects.push_back(std::move(d));
    }
  }

  if (const YAML::Node trays = root["trays"]) {
    if (!trays.IsSequence()) r.fail(trays, "trays", "expected a list");
    r.at_most(trays, "trays", 8, "trays");
    for (std::size_t i = 0; i < trays.size(); ++i)
      s.world.trays.push_back(r.tray(trays[i], "trays[" + std::to_string(i) + "]", "tray_" + std::to_string(i + 1)));
  }

  // clutter: dropped with the physics into the world so far (table, objects, trays)
  if (const YAML::Node c = root["clutter"]) {
    const ClutterDescription clutter = r.clutter(c, s.seed);
    if (s.world.objects.size() +
            [&] {
              std::size_t n = 0;
              for (const auto& item : clutter.items) n += static_cast<std::size_t>(item.count);
              return n;
            }() >
        kMaxSceneObjects)
      r.fail(c, "clutter", "the scene's objects and the clutter's are more than " + std::to_string(kMaxSceneObjects));
    try {
      s.world.objects = drop_clutter(s.world, clutter, &s.clutter);
    } catch (const SimError& e) {
      r.fail(c, "clutter", e.what());
    }
    if (clutter.tray) s.world.trays.push_back(*clutter.tray);
  }

  // occluders
  if (const YAML::Node occluders = root["occluders"]) {
    if (!occluders.IsSequence()) r.fail(occluders, "occluders", "expected a list");
    r.at_most(occluders, "occluders", kMaxSceneOccluders, "occluders");
    for (std::size_t i = 0; i < occluders.size(); ++i) {
      const YAML::Node o = occluders[i];
      const std::string key = "occluders[" + std::to_string(i) + "]";
      r.only_keys(o, key,
                  {"name", "asset", "mesh", "scale", "up_axis", "recentre", "texture_fallback", "box", "colour",
                   "colliding", "shape", "shape_size", "keyframes", "trigger"});
      OccluderDescription d;
      if (!o["name"]) r.fail(o, key, "missing key 'name'");
      d.name = r.name(o["name"], key + ".name");
      d.model = r.model(o, key);
      if (o["box"]) {
        const Eigen::Vector3d size = r.vector(o["box"], key + ".box", 3);
        if (size.minCoeff() <= 0.0) r.fail(o["box"], key + ".box", "sizes must be > 0");
        Material m;
        if (o["colour"]) m.diffuse = r.colour(o["colour"], key + ".colour").cast<float>();
        d.model = make_box_model(size, m);
      }
      if (!d.model) r.fail(o, key, "needs 'box: [x, y, z]', 'asset: NAME' or 'mesh: FILE'");
      d.shape = r.shape(o, key, CollisionShape::Kind::kBox);
      d.colliding = r.boolean(o, key, "colliding", false);
      if (o["trigger"]) {
        d.trigger = r.text(o["trigger"], key + ".trigger");
        if (d.trigger.empty()) r.fail(o["trigger"], key + ".trigger", "must not be empty");
      }
      const YAML::Node k = o["keyframes"];
      if (!k || !k.IsSequence() || k.size() == 0) r.fail(o, key + ".keyframes", "expected a non-empty list");
      r.at_most(k, key + ".keyframes", kMaxKeyframes, "keyframes");
      for (std::size_t j = 0; j < k.size(); ++j) {
        const std::string kk = key + ".keyframes[" + std::to_string(j) + "]";
        Keyframe f;
        f.t = r.keyframe_time(k[j], kk);
        f.X_WO = r.pose(k[j], kk, {"t"});
        if (!d.keyframes.empty() && !(f.t > d.keyframes.back().t))
          r.fail(k[j]["t"], kk + ".t", "keyframe times must increase strictly");
        d.keyframes.push_back(f);
      }
      s.world.occluders.push_back(std::move(d));
    }
  }

  // camera
  if (const YAML::Node c = root["camera"]) {
    r.only_keys(c, "camera", {"fx", "fy", "cx", "cy", "width", "height", "near", "far", "mount", "pixel_samples"});
    PinholeCamera& cam = s.camera;
    for (const char* key : {"width", "height"}) {
      const double v = r.number_in(c, "camera", key, 1, 1, 16384);
      if (v != std::floor(v)) r.fail(c[key], std::string("camera.") + key, "must be a whole number of pixels");
    }
    cam.width = static_cast<int>(r.number_in(c, "camera", "width", cam.width, 1, 16384));
    cam.height = static_cast<int>(r.number_in(c, "camera", "height", cam.height, 1, 16384));
    // Every frame is rendered, read back and searched at this size: 16 Mpx at most (a 16384 x
    // 16384 camera took 3.9 GB to render one frame).
    if (static_cast<long long>(cam.width) * cam.height > kMaxCameraPixels)
      r.fail(c, "camera",
             std::to_string(cam.width) + " x " + std::to_string(cam.height) +
                 " px: too many pixels (at most 16 Mpx, e.g. 4096 x 4096)");
    // Samples per pixel: every frame renders width x height x k^2 samples.
    const auto pixels = static_cast<long long>(cam.width) * cam.height;
    if (c["pixel_samples"]) {
      const double k = r.number_in(c, "camera", "pixel_samples", 2, 1, kMaxPixelSamples);
      if (k != std::floor(k)) r.fail(c["pixel_samples"], "camera.pixel_samples", "must be a whole number");
      s.pixel_samples = static_cast<int>(k);
      if (pixels * s.pixel_samples * s.pixel_samples > kMaxCameraPixels)
        r.fail(c["pixel_samples"], "camera.pixel_samples",
               std::to_string(s.pixel_samples) + " x " + std::to_string(s.pixel_samples) + " samples of a " +
                   std::to_string(cam.width) + " x " + std::to_string(cam.height) +
                   " px camera are too many (at most 16 M samples a frame)");
    } else if (pixels * 4 > kMaxCameraPixels) {
      s.pixel_samples = 1;
    }
    cam.fx = r.number_in(c, "camera", "fx", cam.fx, 0.0, 1e6, true);
    cam.fy = r.number_in(c, "camera", "fy", cam.fx, 0.0, 1e6, true);
    cam.cx = r.number_in(c, "camera", "cx", 0.5 * (cam.width - 1), -1e5, 1e5);
    cam.cy = r.number_in(c, "camera", "cy", 0.5 * (cam.height - 1), -1e5, 1e5);
    cam.near = r.number_in(c, "camera", "near", cam.near, 0.0, 1e5, true);
    cam.far = r.number_in(c, "camera", "far", cam.far, 0.0, 1e6, true);
    if (cam.far <= cam.near) r.fail(c["far"] ? c["far"] : c, "camera.far", "must be larger than camera.near");
    if (const YAML::Node m = c["mount"]) {
      s.X_BC = r.pose(m, "camera.mount", {"body"});
      if (m["body"]) s.camera_body = r.text(m["body"], "camera.mount.body");
      std::set<std::string> bodies{"world"};
      for (const auto& o : s.world.objects) bodies.insert(o.name);
      for (const auto& o : s.world.occluders) bodies.insert(o.name);
      if (bodies.count(s.camera_body) == 0U)
        r.fail(m["body"], "camera.mount.body", "no body named '" + s.camera_body + "'");
    }
  }

  // lights
  if (const YAML::Node lights = root["lights"]) {
    if (!lights.IsSequence()) r.fail(lights, "lights", "expected a list");
    r.at_most(lights, "lights", kMaxSceneLights, "lights");
    for (std::size_t i = 0; i < lights.size(); ++i) {
      const YAML::Node l = lights[i];
      const std::string key = "lights[" + std::to_string(i) + "]";
      r.only_keys(l, key, {"direction", "colour", "intensity", "keyframes"});
      SceneLight sl;
      if (l["direction"]) {
        sl.light.direction_W = r.vector(l["direction"], key + ".direction", 3);
        if (sl.light.direction_W.norm() < 1e-9) r.fail(l["direction"], key + ".direction", "must not be zero");
        sl.light.direction_W.normalize();
      }
      if (l["colour"]) sl.light.colour = r.colour(l["colour"], key + ".colour");
      sl.light.intensity = r.number_in(l, key, "intensity", 0.8, 0.0, 100.0);
      if (const YAML::Node k = l["keyframes"]) {
        if (!k.IsSequence()) r.fail(k, key + ".keyframes", "expected a list");
        r.at_most(k, key + ".keyframes", kMaxKeyframes, "keyframes");
        for (std::size_t j = 0; j < k.size(); ++j) {
          const std::string kk = key + ".keyframes[" + std::to_string(j) + "]";
          r.only_keys(k[j], kk, {"t", "intensity", "direction"});
          LightKeyframe f;
          f.t = r.keyframe_time(k[j], kk);
          f.intensity = r.number_in(k[j], kk, "intensity", sl.light.intensity, 0.0, 100.0);
          f.direction_W = sl.light.direction_W;
          if (k[j]["direction"]) {
            f.direction_W = r.vector(k[j]["direction"], kk + ".direction", 3);
            if (f.direction_W.norm() < 1e-9) r.fail(k[j]["direction"], kk + ".direction", "must not be zero");
            f.direction_W.normalize();
          }
          if (!sl.keyframes.empty() && !(f.t > sl.keyframes.back().t))
            r.fail(k[j]["t"], kk + ".t", "keyframe times must increase strictly");
          sl.keyframes.push_back(f);
        }
      }
      s.lights.push_back(std::move(sl));
    }
  } else {
    s.lights.push_back(SceneLight{});
  }

  s.shadows = r.boolean(root, "", "shadows", false);
  if (root["ambient"]) s.ambient = r.colour(root["ambient"], "ambient");
  if (const YAML::Node b = root["background"]) {
    r.only_keys(b, "background", {"colour", "texture"});
    if (b["colour"]) {
      const Eigen::Vector3d c = r.colour(b["colour"], "background.colour") * 255.0;
      s.background_colour =
          cv::Vec3b(static_cast<unsigned char>(std::lround(c.z())), static_cast<unsigned char>(std::lround(c.y())),
                    static_cast<unsigned char>(std::lround(c.x())));
    }
    if (b["texture"]) {
      const auto path = r.relative_file(b["texture"], "background.texture");
      s.background_texture = r.texture(path);
      if (s.background_texture.empty())
        r.fail(b["texture"], "background.texture", "cannot read image " + path.string());
    }
  }
  if (const YAML::Node n = root["noise"]) {
    r.only_keys(n, "noise", {"sigma"});
    s.noise_sigma = r.number_in(n, "noise", "sigma", 0.0, 0.0, 255.0);
  }

  // Final checks shared with the World (names, poses) — report them against the file.
  try {
    s.camera.validate();
    World check(s.world);
  } catch (const SimError& e) {
    throw SimError(file.string() + ": " + e.what());
  }
  return s;
}
}  // namespace

std::unique_ptr<World> make_world(const SceneDescription& scene) {
  auto world = std::make_unique<World>(scene.world);
  world->set_camera_mount(scene.camera_body, scene.X_BC);
  return world;
}

std::vector<Light> lights_at(const SceneDescription& scene, double t) {
  std::vector<Light> out;
  for (const SceneLight& sl : scene.lights) {
    Light light = sl.light;
    const auto& k = sl.keyframes;
    if (!k.empty()) {
      if (t <= k.front().t) {
        light.intensity = k.front().intensity;
        light.direction_W = k.front().direction_W;
      } else if (t >= k.back().t) {
        light.intensity = k.back().intensity;
        light.direction_W = k.back().direction_W;
      } else {
        std::size_t j = 1;
        while (k[j].t < t) ++j;
        const double s = (t - k[j - 1].t) / (k[j].t - k[j - 1].t);
        light.intensity = (1 - s) * k[j - 1].intensity + s * k[j].intensity;
        Eigen::Vector3d d = (1 - s) * k[j - 1].direction_W + s * k[j].direction_W;
        light.direction_W = d.norm() > 1e-9 ? d.normalized() : k[j].direction_W;
      }
    }
    out.push_back(light);
  }
  return out;
}

SceneView make_scene_view(const SceneDescription& scene, const World& world, std::uint64_t frame_index) {
  SceneView view;
  view.camera = scene.camera;
  view.X_WC = world.camera_pose();
  view.items = world.draw_items();
  view.lights = lights_at(scene, world.time());
  view.ambient = scene.ambient;
  view.background_colour = scene.background_colour;
  view.background_texture = scene.background_texture;
  view.shadows = scene.shadows;
  view.noise_sigma = scene.noise_sigma;
  view.noise_seed = scene.seed + frame_index;
  view.pixel_samples = scene.pixel_samples;
  return view;
}

}  // namespace siftservo::sim
