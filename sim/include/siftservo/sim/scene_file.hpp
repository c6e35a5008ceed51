// Scene files (YAML, see scenarios/README.md): the world, the camera and its mount, lights with
// their changes over time, background and noise. Errors name the file, the line and the key.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "siftservo/sim/clutter.hpp"
#include "siftservo/sim/data_dirs.hpp"
#include "siftservo/sim/renderer.hpp"
#include "siftservo/sim/world.hpp"

namespace siftservo::sim {

/// A light's intensity and direction at time t; between keyframes both are interpolated
/// linearly (the direction renormalised), held outside.
struct LightKeyframe {
  double t = 0.0;  ///< [s]
  double intensity = 0.8;
  Eigen::Vector3d direction_W{0.0, 0.0, -1.0};
};

struct SceneLight {
  Light light;                           ///< used when there are no keyframes
  std::vector<LightKeyframe> keyframes;  ///< illumination change over time
};

/// Limits of a scene file (scenarios/README.md), errors at the key's line when exceeded.
inline constexpr std::size_t kMaxSceneObjects = 64;
inline constexpr std::size_t kMaxSceneOccluders = 32;
inline constexpr std::size_t kMaxSceneLights = 8;          ///< what the renderer draws
inline constexpr std::size_t kMaxClutterObjects = 32;      ///< objects a clutter drops
inline constexpr std::size_t kMaxKeyframes = 1000;         ///< per occluder or light
inline constexpr double kMaxSimulatedTime = 3600.0;        ///< [s] keyframe times, `render --time`
inline constexpr long long kMaxCameraPixels = 16LL << 20;  ///< width x height of the scene's camera
/// Physics steps of settling (physics.settle_time / time_step), and of `render --time`.
inline constexpr double kMaxSettleSteps = 2e6;

struct SceneDescription {
  std::filesystem::path file;  ///< where it was read from (for messages)
  std::uint64_t seed = 0;      ///< noise seed (frame k uses seed + k)
  WorldDescription world;
  PinholeCamera camera;
  /// `camera.pixel_samples`: samples per pixel along each axis (SceneView::pixel_samples); 2 by
  /// default (1 where 2 x 2 samples of the camera would exceed kMaxCameraPixels); 1 renders as
  /// siftservo 0.3 did, the pixel centre only.
  int pixel_samples = 2;
  std::string camera_body = "world";                       ///< body the camera is mounted on
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();  ///< camera in that body
  std::vector<SceneLight> lights;
  Eigen::Vector3d ambient{0.35, 0.35, 0.35};
  cv::Vec3b background_colour{40, 40, 40};  ///< BGR
  cv::Mat background_texture;
  bool shadows = false;      ///< the first light casts shadows
  double noise_sigma = 0.0;  ///< grey levels
  double settle_time = 0.0;  ///< [s] simulated before the first frame is taken
  /// `clutter:`: each dropped object with its item, settled pose and draws (in drop order); the
  /// objects themselves are in world.objects (after the listed ones).
  std::vector<ClutterObject> clutter;
};

/// Reads and validates a scene file. Throws SimError "FILE:LINE:COLUMN: KEY: problem".
[[nodiscard]] SceneDescription load_scene_file(const std::filesystem::path& file);
/// The same for a file that may carry other top-level sections the scene does not use (an episode
/// scenario's `episode:`): the keys in `ignored` are parsed as YAML (so a syntax error there is
/// still reported) and otherwise skipped. Meshes and textures are read through `cache` when
/// given, so that several loads in one command read each file once (without one, each load has
/// its own cache: a file is read once per load).
[[nodiscard]] SceneDescription load_scene_file(const std::filesystem::path& file, const std::set<std::string>& ignored,
                                               ModelCache* cache = nullptr);
/// Same from text; `file` names it in messages and relative paths resolve against its folder.
[[nodiscard]] SceneDescription parse_scene(const std::string& text, const std::filesystem::path& file,
                                           const std::set<std::string>& ignored = {}, ModelCache* cache = nullptr);

// Where `asset: NAME` is looked up: default_asset_dir() in data_dirs.hpp.

/// Builds the world of a scene and mounts its camera.
[[nodiscard]] std::unique_ptr<World> make_world(const SceneDescription& scene);
/// Lights at time t [s].
[[nodiscard]] std::vector<Light> lights_at(const SceneDescription& scene, double t);
/// The view of the world now, with the scene's camera, lights, background and noise
/// (noise seed = scene seed + frame_index).
[[nodiscard]] SceneView make_scene_view(const SceneDescription& scene, const World& world,
                                        std::uint64_t frame_index = 0);

}  // namespace siftservo::sim
