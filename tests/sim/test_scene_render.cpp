// Scene files rendered end to end: determinism of physics + rendering, illumination change,
// the eye-in-hand camera following its body.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "siftservo/sim/scene_file.hpp"
#include "sim_test_support.hpp"

namespace siftservo::sim {
namespace {

const std::filesystem::path kScenarios = std::filesystem::path(SIFTSERVO_SOURCE_DIR) / "scenarios";

TEST(SceneRender, SameSceneTwiceGivesIdenticalBytes) {
  const SceneDescription s = load_scene_file(kScenarios / "kitchen_table.yaml");
  EglRenderer renderer;
  std::vector<cv::Mat> frames;
  for (int run = 0; run < 2; ++run) {
    auto world = make_world(s);
    world->step(1.5);  // the occluder is in view then
    frames.push_back(renderer.render(make_scene_view(s, *world, 3)));
  }
  cv::imwrite((test::output_dir() / "kitchen_table_t1.5.png").string(), frames[0]);
  EXPECT_EQ(cv::norm(frames[0], frames[1], cv::NORM_INF), 0.0);
}

TEST(SceneRender, LightDimsOverTime) {
  const SceneDescription s = load_scene_file(kScenarios / "kitchen_table.yaml");
  EglRenderer renderer;
  auto world = make_world(s);
  const double early = cv::mean(renderer.render(make_scene_view(s, *world)))[1];
  world->step(4.0);
  const double late = cv::mean(renderer.render(make_scene_view(s, *world)))[1];
  EXPECT_LT(late, early - 10.0);
}

TEST(SceneRender, EyeInHandCameraMovesWithItsBody) {
  const SceneDescription s = load_scene_file(kScenarios / "eye_in_hand_can.yaml");
  auto world = make_world(s);
  const Eigen::Isometry3d X0 = world->camera_pose();
  world->step(2.0);
  const Eigen::Isometry3d X1 = world->camera_pose();
  EXPECT_LT((X1.translation() - (world->pose("gripper") * s.X_BC).translation()).norm(), 1e-9);
  EXPECT_NEAR((X1.translation() - X0.translation()).y(), 0.15, 1e-3);
  EglRenderer renderer;
  const cv::Mat image = renderer.render(make_scene_view(s, *world));
  cv::imwrite((test::output_dir() / "eye_in_hand_t2.png").string(), image);
  // The can fills the image centre: well textured, not background.
  cv::Scalar mean, stddev;
  cv::meanStdDev(image(cv::Rect(110, 70, 100, 100)), mean, stddev);
  EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 60.0);
}

}  // namespace
}  // namespace siftservo::sim
