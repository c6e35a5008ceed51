// The demo video without rendering: the composed frame's layout (panel sizes, every text inside
// the frame and its room), the observer camera (the default frames every object, the orbit keeps
// them framed, a fixed eye looks at its point) and bad `observer:` values refused at file:line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <sstream>
#include <string>

#include "siftservo/demo/episode.hpp"
#include "siftservo/demo/observer.hpp"
#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"
#include "siftservo/demo/video.hpp"
#include "siftservo/grasp/gripper.hpp"

namespace siftservo::demo {
namespace {

/// One model cache for the scenario files of these tests (every guarded import costs a process).
sim::ModelCache& models() {
  static sim::ModelCache cache;
  return cache;
}

std::filesystem::path source(const std::string& relative) {
  return std::filesystem::path(SIFTSERVO_SOURCE_DIR) / relative;
}

std::string read(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

VideoFrame sample_frame(cv::Size view) {
  VideoFrame f;
  f.observer = cv::Mat(view, CV_8UC3);
  f.wrist = cv::Mat(view, CV_8UC3);
  cv::randu(f.observer, 0, 255);
  cv::randu(f.wrist, 0, 255);
  for (int k = 0; k < 300; ++k)
    f.marks.push_back(
        {cv::Point2d(k % view.width, (7 * k) % view.height), cv::Point2d(view.width / 2.0, view.height / 2.0)});
  f.labels.push_back({{10.0, 10.0}, "target: a_target_with_a_rather_long_name_for_a_label", true});
  f.labels.push_back({{view.width - 2.0, view.height - 2.0}, "occluder", false});
  VideoOverlay& o = f.overlay;
  o.target_number = 4;
  o.target_count = 4;
  o.target = "small_crackers_with_a_long_name";
  o.state = grasp::State::kServo;
  o.step = 149;
  o.phase = "coarse (reference view 12)";
  o.time = 1234.56;
  o.counts = true;
  o.detected = 12345;
  o.matched = 1234;
  o.used = 1234;
  o.residual_mm = 123.45;
  o.residual_deg = 179.99;
  o.status = "hold: features lost (3 used)";
  return f;
}

void expect_inside(const VideoLayout& layout) {
  const cv::Rect frame({}, layout.frame);
  for (const auto& [text, box] : layout.texts) {
    EXPECT_EQ(box & frame, box) << "'" << text << "' at " << box << " leaves the frame";
    // Texts of the band stay left of the reference inset; those of the inset inside it.
    if (box.y >= layout.band.y && box.x < layout.reference.x) {
      EXPECT_LE(box.br().x, layout.reference.x) << text;
    }
    if (box.x >= layout.reference.x) {
      EXPECT_EQ(box & layout.reference, box) << text;
    }
    if (box.br().y <= layout.observer.br().y && box.x < layout.wrist.x) {
      EXPECT_LE(box.br().x, layout.wrist.x) << text;
    }
  }
}

TEST(VideoLayout, TwoPanelsOf640x480AndABandAndNoTextLeavesTheFrame) {
  for (const cv::Size view : {cv::Size(640, 480), cv::Size(320, 240)}) {
    VideoLayout layout;
    const cv::Mat reference(240, 320, CV_8UC3, cv::Scalar(10, 200, 30));
    const cv::Mat image = compose_video_frame(sample_frame(view), reference, &layout);
    EXPECT_EQ(image.cols, 1280);
    EXPECT_EQ(image.rows, 480 + kVideoBandHeight);
    EXPECT_EQ(image.cols % 2, 0);
    EXPECT_EQ(image.rows % 2, 0);  // yuv420p needs even sizes
    EXPECT_EQ(layout.frame, image.size());
    EXPECT_EQ(layout.observer, cv::Rect(0, 0, 640, 480));
    EXPECT_EQ(layout.wrist, cv::Rect(640, 0, 640, 480));
    EXPECT_EQ(layout.band.y, 480);
    EXPECT_EQ(layout.reference.br(), cv::Point(1280, image.rows));
    EXPECT_GE(layout.texts.size(), 8U);  // 2 titles, 2 labels, the inset's, 5 lines in the band
    expect_inside(layout);
    // Fitting made the worst case smaller, never illegible.
    EXPECT_GE(layout.smallest_scale, 0.4);
    // The inset holds the reference image.
    EXPECT_EQ(image.at<cv::Vec3b>(layout.reference.y + layout.reference.height - 10, layout.reference.x + 40),
              cv::Vec3b(10, 200, 30));
  }
}

TEST(VideoLayout, EveryStageSaysWhatItDoesInOneLineThatFits) {
  using grasp::State;
  for (const State state : {State::kSettle, State::kServo, State::kApproach, State::kClose, State::kLift,
                            State::kVerify, State::kPlace, State::kDone, State::kFailed, State::kTransfer}) {
    VideoFrame f = sample_frame({640, 480});
    f.overlay.state = state;
    f.overlay.counts = state == State::kServo;
    f.overlay.target = "crackers";
    f.overlay.status = "Gripper opening 80.0 mm, both fingers on the object; crackers lifted 69.2 mm";
    VideoLayout layout;
    (void)compose_video_frame(f, cv::Mat(), &layout);
    EXPECT_NE(stage_explanation(state), grasp::to_string(state));
    EXPECT_FALSE(stage_explanation(state).empty()) << grasp::to_string(state);
    expect_inside(layout);
    EXPECT_EQ(layout.truncated, 0) << grasp::to_string(state);  // ordinary texts fit without being cut
  }
  // A text that cannot fit even at the smallest font is cut with "...", inside the frame.
  VideoFrame f = sample_frame({640, 480});
  f.overlay.counts = false;
  f.overlay.status = std::string(400, 'x');
  VideoLayout layout;
  (void)compose_video_frame(f, cv::Mat(), &layout);
  EXPECT_GE(layout.truncated, 1);
  expect_inside(layout);
}

/// The scenario's world as the episode starts it: settled, the gripper at the first start pose.
struct StartState {
  Scenario scenario;
  std::unique_ptr<sim::World> world;
  std::unique_ptr<grasp::Gripper> gripper;
  std::vector<Eigen::Isometry3d> cameras;
};

StartState start_state(const std::filesystem::path& file) {
  StartState s;
  s.scenario = load_scenario(file, &models());
  const auto teach_world = make_teach_world(s.scenario);
  for (const TargetSpec& t : s.scenario.targets)
    s.cameras.push_back(target_geometry(s.scenario, *teach_world, t).X_WR * t.start.pose(s.scenario.teach.z_ref));
  s.world = sim::make_world(s.scenario.scene);
  s.gripper = std::make_unique<grasp::Gripper>(*s.world, s.scenario.gripper,
                                               s.cameras.front() * s.scenario.gripper.X_PC.inverse());
  s.gripper->step(s.scenario.scene.settle_time);
  return s;
}

/// Every object's bounding box projects inside the observer's image at time t.
void expect_objects_framed(const StartState& s, const Observer& observer, double t) {
  const Eigen::Isometry3d X_CW = observer.pose(t).inverse();
  const sim::PinholeCamera& c = observer.camera();
  for (const sim::ObjectDescription& o : s.scenario.scene.world.objects) {
    std::vector<Eigen::Vector3d> corners;
    append_item_corners({{o.model, s.world->pose(o.name)}}, corners);
    ASSERT_EQ(corners.size(), 8U);
    for (const Eigen::Vector3d& p : corners) {
      const auto px = c.project(X_CW * p);
      ASSERT_TRUE(px.has_value()) << o.name;
      EXPECT_GE(px->x(), 0.0) << o.name << " t " << t;
      EXPECT_LE(px->x(), c.width - 1.0) << o.name << " t " << t;
      EXPECT_GE(px->y(), 0.0) << o.name << " t " << t;
      EXPECT_LE(px->y(), c.height - 1.0) << o.name << " t " << t;
    }
  }
  // The gripper too.
  std::vector<Eigen::Vector3d> gripper;
  append_item_corners(s.gripper->draw_items(), gripper);
  for (const Eigen::Vector3d& p : gripper) {
    const auto px = c.project(X_CW * p);
    ASSERT_TRUE(px.has_value());
    EXPECT_TRUE(px->x() >= 0.0 && px->x() <= c.width - 1.0 && px->y() >= 0.0 && px->y() <= c.height - 1.0) << *px;
  }
}

TEST(Observer, TheDefaultFramesEveryObjectAndTheGripper) {
  for (const char* file :
       {"scenarios/multi_object_demo.yaml", "scenarios/paper_experiment.yaml", "scenarios/sweeping_bar.yaml"}) {
    SCOPED_TRACE(file);
    const StartState s = start_state(source(file));
    const Observer observer = make_observer(s.scenario, *s.world, s.gripper->draw_items(), s.cameras, {640, 480});
    EXPECT_EQ(observer.camera().width, 640);
    EXPECT_EQ(observer.camera().height, 480);
    expect_objects_framed(s, observer, s.world->time());
    // Not absurdly far: the framed points fill the image (the nearest distance that frames them).
    EXPECT_LT(observer.distance(), 3.0);
    // It looks down at the scene from above the table, image up = world up.
    const Eigen::Isometry3d X_WC = observer.pose(0.0);
    EXPECT_GT(X_WC.translation().z(), s.world->table_top_height());
    EXPECT_LT(X_WC.linear().col(1).z(), 0.0);  // image y (down) points down in the world
  }
}

TEST(Observer, AnOrbitKeepsEveryObjectFramedAndAFixedEyeLooksAtItsPoint) {
  StartState s = start_state(source("scenarios/multi_object_demo.yaml"));
  s.scenario.observer.orbit_period = 40.0;
  const Observer orbit = make_observer(s.scenario, *s.world, s.gripper->draw_items(), s.cameras, {640, 480});
  for (double t = 0.0; t < 40.0; t += 2.5) expect_objects_framed(s, orbit, t);
  EXPECT_GT((orbit.pose(10.0).translation() - orbit.pose(0.0).translation()).norm(), 0.5);   // it moves
  EXPECT_LT((orbit.pose(40.0).translation() - orbit.pose(0.0).translation()).norm(), 1e-9);  // one turn per period

  ObserverSpec fixed;
  fixed.eye = Eigen::Vector3d(0.8, -0.9, 1.5);
  fixed.look_at = Eigen::Vector3d(0.1, 0.0, 0.75);
  fixed.fov = 40.0 * 3.14159265358979323846 / 180.0;
  const Observer eye(fixed, {}, 640, 480);
  const Eigen::Isometry3d X_WC = eye.pose(3.0);
  EXPECT_LT((X_WC.translation() - *fixed.eye).norm(), 1e-12);
  const auto centre = eye.camera().project(X_WC.inverse() * *fixed.look_at);
  ASSERT_TRUE(centre.has_value());
  EXPECT_NEAR(centre->x(), 319.5, 1e-6);
  EXPECT_NEAR(centre->y(), 239.5, 1e-6);
  EXPECT_NEAR(eye.camera().fx, 320.0 / std::tan(20.0 * 3.14159265358979323846 / 180.0), 1e-9);
  // Straight down still gives a proper rotation.
  const Eigen::Isometry3d down = look_at_pose({0.0, 0.0, 2.0}, {0.0, 0.0, 0.75});
  EXPECT_NEAR(down.linear().determinant(), 1.0, 1e-12);
  EXPECT_NEAR(down.linear().col(2).z(), -1.0, 1e-12);
}

TEST(Observer, BadValuesAreRefusedAtTheirLine) {
  const std::string base = read(source("scenarios/paper_experiment.yaml"));
  struct Case {
    std::string observer;
    std::string expected;
  };
  const std::vector<Case> cases{
      {"observer: {fov_deg: 200}", "observer.fov_deg: must be in [5, 150] (got 200)"},
      {"observer: {fov: 60}", "observer.fov: unknown key"},
      {"observer: {eye: [1, 2], look_at: [0, 0, 0.75]}", "observer.eye: expected a list of 3 numbers"},
      {"observer: {eye: [1, 2, .nan]}", "observer.eye[2]: must be finite"},
      {"observer: {eye: [0, 0, 1], look_at: [0, 0, 1]}", "observer.eye: must differ from observer.look_at"},
      {"observer: {eye: [1, 0, 1], azimuth_deg: 30}", "observer.azimuth_deg: not with observer.eye"},
      {"observer: {orbit_period: 2}", "observer.orbit_period: must be 0 (fixed) or at least 5 s"},
      {"observer: {elevation_deg: 95}", "observer.elevation_deg: must be in [-80, 90]"},
      {"observer: {distance: -1}", "observer.distance: must be in [0.05, 100]"},
      {"observer: {shadows: maybe}", "observer.shadows: expected true or false"},
      {"observer: [1, 2]", "observer: expected a mapping"},
  };
  const int line = static_cast<int>(std::count(base.begin(), base.end(), '\n')) + 1;
  for (const Case& c : cases) {
    const std::string text = base + c.observer + "\n";
    try {
      (void)parse_scenario(text, "scenarios/observer_test.yaml", &models());
      ADD_FAILURE() << "accepted: " << c.observer;
    } catch (const ScenarioError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("scenarios/observer_test.yaml:" + std::to_string(line) + ":"), std::string::npos) << what;
      EXPECT_NE(what.find(c.expected), std::string::npos) << what;
    }
  }
  // Valid values are read.
  const Scenario s =
      parse_scenario(base +
                         "observer: {fov_deg: 60, azimuth_deg: -60, elevation_deg: 50, orbit_period: 30, "
                         "shadows: false}\n",
                     "scenarios/observer_test.yaml", &models());
  EXPECT_NEAR(s.observer.fov, 60.0 * 3.14159265358979323846 / 180.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.observer.orbit_period, 30.0);
  EXPECT_FALSE(s.observer.shadows);
  // Without the key: the default.
  const Scenario d = parse_scenario(base, "scenarios/observer_test.yaml", &models());
  EXPECT_FALSE(d.observer.eye.has_value());
  EXPECT_DOUBLE_EQ(d.observer.orbit_period, 0.0);
}

}  // namespace
}  // namespace siftservo::demo
