// The synthetic scene's projection model: pinhole positions, the K/z scale law, orientations
// that follow the image rotation, visibility and determinism.
#include <gtest/gtest.h>

#include <numbers>

#include "siftservo/servo/geometry.hpp"
#include "siftservo/synth/planar_scene.hpp"
#include "siftservo/synth/synthetic_servo.hpp"

namespace siftservo::synth {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(PlanarScene, ProjectsLikeAPinhole) {
  const PlanarScene scene({});
  const Observation o = scene.observe(Eigen::Isometry3d::Identity());
  ASSERT_GT(o.keypoints.size(), 50U);
  for (std::size_t i = 0; i < o.ids.size(); ++i) {
    const ScenePoint& p = scene.points()[static_cast<std::size_t>(o.ids[i])];
    EXPECT_NEAR(o.keypoints[i].u, 300.0 * p.position_R.x() / p.position_R.z(), 1e-9);
    EXPECT_NEAR(o.keypoints[i].v, 300.0 * p.position_R.y() / p.position_R.z(), 1e-9);
    EXPECT_NEAR(o.keypoints[i].sigma, 300.0 * p.size / 0.13, 1e-9);  // sigma = K / z (Fig. 4)
    EXPECT_NEAR(o.depth[i], 0.13, 1e-12);
  }
}

TEST(PlanarScene, OrientationFollowsCameraRoll) {
  const PlanarScene scene({});
  const Observation a = scene.observe(Eigen::Isometry3d::Identity());
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = servo::rotation_z(30.0 * kDeg);  // camera rolls +30 deg: image content turns -30 deg
  const Observation b = scene.observe(X);
  int compared = 0;
  for (std::size_t i = 0; i < a.ids.size(); ++i)
    for (std::size_t j = 0; j < b.ids.size(); ++j)
      if (a.ids[i] == b.ids[j]) {
        EXPECT_NEAR(servo::wrap_angle(b.keypoints[j].phi - a.keypoints[i].phi), -30.0 * kDeg, 1e-12);
        ++compared;
      }
  EXPECT_GT(compared, 30);
}

TEST(PlanarScene, VisibilityAndTilt) {
  PlanarSceneOptions o;
  o.tilt = 30.0 * kDeg;
  const PlanarScene scene(o);
  const Observation obs = scene.observe(Eigen::Isometry3d::Identity());
  for (std::size_t i = 0; i < obs.keypoints.size(); ++i) {
    EXPECT_GE(obs.keypoints[i].u + 160.0, 2.0);
    EXPECT_LE(obs.keypoints[i].u + 160.0, 318.0);
    EXPECT_GE(obs.keypoints[i].v + 120.0, 2.0);
    EXPECT_LE(obs.keypoints[i].v + 120.0, 238.0);
  }
  // Depth varies over a tilted plane; camera behind the plane sees nothing.
  double zmin = 1.0;
  double zmax = 0.0;
  for (double z : obs.depth) {
    zmin = std::min(zmin, z);
    zmax = std::max(zmax, z);
  }
  EXPECT_GT(zmax - zmin, 0.03);
  Eigen::Isometry3d behind = Eigen::Isometry3d::Identity();
  behind.translation().z() = 0.5;
  EXPECT_TRUE(scene.observe(behind).keypoints.empty());
}

TEST(PlanarScene, SameSeedSameScene) {
  const PlanarScene a({});
  const PlanarScene b({});
  ASSERT_EQ(a.points().size(), b.points().size());
  for (std::size_t i = 0; i < a.points().size(); ++i) EXPECT_EQ(a.points()[i].position_R, b.points()[i].position_R);
}

TEST(TaskFrame, RoundTripAndConventions) {
  const Eigen::Isometry3d X = pose_from_task(-0.05, -0.06, 0.05, 23 * kDeg, -7 * kDeg, -60 * kDeg);
  const TaskError e = task_error(X);
  EXPECT_NEAR(e.x_mm, -50.0, 1e-9);
  EXPECT_NEAR(e.y_mm, -60.0, 1e-9);
  EXPECT_NEAR(e.z_mm, 50.0, 1e-9);
  EXPECT_NEAR(e.alpha_deg, 23.0, 1e-9);
  EXPECT_NEAR(e.beta_deg, -7.0, 1e-9);
  EXPECT_NEAR(e.gamma_deg, -60.0, 1e-9);
  // dz > 0 moves the camera away from the object (backwards along its optical axis).
  EXPECT_NEAR(X.translation().z(), -0.05, 1e-15);
}

}  // namespace
}  // namespace siftservo::synth
