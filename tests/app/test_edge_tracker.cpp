// The model-based edge tracker (servo::EdgeTracker) on rendered frames of textureless meshes: a
// plain box on a table and a cylinder (curved silhouettes), from predictions
// several millimetres and degrees off; and the virtual keypoints that hand its pose to the laws.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "siftservo/servo/edge_tracker.hpp"
#include "siftservo/servo/visual_servo.hpp"
#include "siftservo/sim/mesh.hpp"
#include "siftservo/sim/renderer.hpp"

namespace siftservo {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Isometry3d pose(double x, double y, double z, double rx, double ry, double rz) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = (Eigen::AngleAxisd(rz, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(ry, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rx, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

// Camera looking down (OpenCV frame: z down the world's -z, x along the world's x).
Eigen::Isometry3d looking_down(const Eigen::Vector3d& at, double height) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  X.translation() = at + Eigen::Vector3d(0, 0, height);
  return X;
}

struct Errors {
  double mm, deg;
};
Errors difference(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  const Eigen::Isometry3d d = a.inverse() * b;
  return {1e3 * d.translation().norm(), Eigen::AngleAxisd(d.linear()).angle() / kDeg};
}

class EdgeTrackerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { renderer_ = std::make_unique<sim::EglRenderer>(); }
  static void TearDownTestSuite() { renderer_.reset(); }

  // The object O on a table, seen from X_WC; the reference camera is X_WR.
  cv::Mat render(const std::shared_ptr<const sim::Model>& object, const Eigen::Isometry3d& X_WO,
                 const Eigen::Isometry3d& X_WC) {
    sim::Material table_material;
    table_material.diffuse = Eigen::Vector3f(0.35F, 0.3F, 0.25F);
    static const auto table = sim::make_box_model(Eigen::Vector3d(1.0, 1.0, 0.02), table_material);
    sim::SceneView view;
    view.camera = camera_;
    view.X_WC = X_WC;
    view.items.push_back({table, pose(0, 0, -0.01, 0, 0, 0)});
    view.items.push_back({object, X_WO});
    sim::Light light;
    light.direction_W = Eigen::Vector3d(0.5, 0.3, -1.0).normalized();
    view.lights = {light};
    view.pixel_samples = 2;
    return renderer_->render(view);
  }

  // The object's mesh in the reference camera frame.
  static servo::EdgeModel edge_model(const sim::Model& model, const Eigen::Isometry3d& X_RO, double face_depth) {
    std::vector<Eigen::Vector3d> vertices;
    std::vector<std::array<int, 3>> triangles;
    for (const sim::SubMesh& m : model.meshes) {
      const int base = static_cast<int>(vertices.size());
      for (std::size_t i = 0; i + 2 < m.positions.size(); i += 3)
        vertices.push_back(X_RO * Eigen::Vector3d(m.positions[i], m.positions[i + 1], m.positions[i + 2]));
      for (std::size_t i = 0; i + 2 < m.indices.size(); i += 3)
        triangles.push_back({base + static_cast<int>(m.indices[i]), base + static_cast<int>(m.indices[i + 1]),
                             base + static_cast<int>(m.indices[i + 2])});
    }
    return servo::make_edge_model(std::move(vertices), std::move(triangles),
                                  servo::FacePlane::fronto_parallel(face_depth), intrinsics());
  }

  static servo::Intrinsics intrinsics() {
    servo::Intrinsics k;
    k.fx = k.fy = camera_.fx;
    k.cx = camera_.cx;
    k.cy = camera_.cy;
    k.width = camera_.width;
    k.height = camera_.height;
    return k;
  }

  static std::unique_ptr<sim::EglRenderer> renderer_;
  static inline const sim::PinholeCamera camera_ = sim::PinholeCamera::centred(320, 240, 300.0);
};
std::unique_ptr<sim::EglRenderer> EdgeTrackerTest::renderer_;

sim::Material plain(float grey) {
  sim::Material m;
  m.diffuse = Eigen::Vector3f(grey, grey, grey);
  return m;
}

// A plain box: from predictions up to 6 mm and 4 deg off (every axis), the track ends within
// 0.6 mm and 0.3 deg of the true pose; the camera is away from the reference (tilted, closer).
TEST_F(EdgeTrackerTest, APlainBoxIsTrackedFromAPredictionMillimetresOff) {
  const auto box = sim::make_box_model(Eigen::Vector3d(0.07, 0.11, 0.05), plain(0.6F));
  const Eigen::Isometry3d X_WO = pose(0, 0, 0.025, 0, 0, 0.2);
  const Eigen::Isometry3d X_WR = looking_down(Eigen::Vector3d(0, 0, 0.05), 0.25);
  const servo::EdgeTracker tracker(edge_model(*box, X_WR.inverse() * X_WO, 0.25), intrinsics());
  const Eigen::Isometry3d X_WC = X_WR * pose(0.01, -0.01, 0.02, 6 * kDeg, -4 * kDeg, 25 * kDeg);
  const cv::Mat frame = render(box, X_WO, X_WC);
  const Eigen::Isometry3d truth = X_WC.inverse() * X_WR;
  const Eigen::Isometry3d offsets[] = {pose(0.004, -0.003, 0.006, 2 * kDeg, -1.5 * kDeg, 4 * kDeg),
                                       pose(-0.005, 0.004, -0.004, -2 * kDeg, 2 * kDeg, -3 * kDeg),
                                       pose(0.002, 0.006, 0.0, 0.0, 0.0, 0.0)};
  for (const Eigen::Isometry3d& off : offsets) {
    const servo::EdgeTrack t = tracker.track(frame, off * truth, false);
    ASSERT_TRUE(t.ok) << t.reason;
    const Errors e = difference(t.X_CR, truth);
    EXPECT_LT(e.mm, 0.6) << "inliers " << t.inliers << " of " << t.samples << ", rms " << t.rms_px;
    EXPECT_LT(e.deg, 0.3);
    const Errors before = difference(off * truth, truth);
    EXPECT_LT(e.mm, 0.2 * before.mm);
  }
}

// A rounded object (a cylinder lying on its side): its outline along the side is silhouette edges
// of a smooth mesh, which move over the surface as the camera moves; the smooth edges that are not
// on the silhouette are not sampled, nor is the rim of the cap that faces away.
TEST_F(EdgeTrackerTest, ASmoothMeshIsTrackedByItsSilhouette) {
  const auto can = sim::make_cylinder_model(0.03, 0.1, plain(0.75F), 48);
  const Eigen::Isometry3d X_WO = pose(0, 0, 0.03, std::numbers::pi / 2, 0, 0.3);
  const Eigen::Isometry3d X_WR = looking_down(Eigen::Vector3d(0, 0, 0.06), 0.22);
  const servo::EdgeTracker tracker(edge_model(*can, X_WR.inverse() * X_WO, 0.22), intrinsics());
  const Eigen::Isometry3d X_WC = X_WR * pose(0.01, 0.005, 0.01, -5 * kDeg, 6 * kDeg, 10 * kDeg);
  const cv::Mat frame = render(can, X_WO, X_WC);
  const Eigen::Isometry3d truth = X_WC.inverse() * X_WR;
  // Half the side's smooth edges, at most, are on the silhouette: samples are few per edge.
  ASSERT_GT(tracker.contour(truth).size(), 60U);
  const servo::EdgeTrack t =
      tracker.track(frame, pose(0.004, -0.004, 0.003, 1 * kDeg, -1 * kDeg, 2 * kDeg) * truth, false);
  ASSERT_TRUE(t.ok) << t.reason;
  // A cylinder's turn about its own axis is free: compare the axis and the centre only.
  const Eigen::Isometry3d X_RO = X_WR.inverse() * X_WO;
  const Eigen::Vector3d axis_t = t.X_CR.linear() * (X_RO.linear() * Eigen::Vector3d::UnitZ());
  const Eigen::Vector3d axis = truth.linear() * (X_RO.linear() * Eigen::Vector3d::UnitZ());
  EXPECT_LT(std::acos(std::min(1.0, std::abs(axis_t.dot(axis)))) / kDeg, 1.0);
  const Eigen::Vector3d centre = X_RO.translation();
  EXPECT_LT(1e3 * (t.X_CR * centre - truth * centre).norm(), 1.0)
      << "inliers " << t.inliers << " of " << t.samples << ", rms " << t.rms_px;
}

// A box longer than the view (its ends out of the image): its outline says nothing of where it is
// along its length. That direction stays at the prediction, with the prior's uncertainty, while
// the others are measured: the track neither slides along the box nor claims to know.
TEST_F(EdgeTrackerTest, WhatTheContourLeavesFreeStaysAtThePredictionWithItsUncertainty) {
  const auto box = sim::make_box_model(Eigen::Vector3d(0.07, 0.3, 0.05), plain(0.6F));
  const Eigen::Isometry3d X_WO = pose(0, 0, 0.025, 0, 0, 0);
  const Eigen::Isometry3d X_WR = looking_down(Eigen::Vector3d(0, 0, 0.05), 0.2);
  const servo::EdgeTracker tracker(edge_model(*box, X_WR.inverse() * X_WO, 0.2), intrinsics());
  const cv::Mat frame = render(box, X_WO, X_WR);
  // The prediction 3 mm off across the box (x) and 4 mm along it (y, the camera's -y).
  const Eigen::Isometry3d predicted = pose(0.003, 0.004, 0.0, 0, 0, 0);
  servo::Matrix6d prior = servo::Matrix6d::Zero();
  prior.diagonal() << 4e-4, 4e-4, 2.5e-5, 1.2e-3, 1.2e-3, 0.03;
  const servo::EdgeTrack t = tracker.track(frame, predicted, false, prior);
  ASSERT_TRUE(t.ok) << t.reason;
  EXPECT_LT(std::abs(t.X_CR.translation().x()), 0.5e-3);  // measured
  EXPECT_NEAR(t.X_CR.translation().y(), 0.004, 0.3e-3);   // held
  // At the box's top face (0.2 m down the reference camera's axis): its position across the box
  // is known, along it not (the camera pose's own x trades off against the tilt about y: an orbit
  // about the face, which the prior's 2 deg of tilt leaves open).
  const servo::Confidence c = servo::edge_confidence(t, servo::ConfidenceOptions{});
  const Eigen::Vector3d face(0.0, 0.0, 0.2);
  servo::Vector6d across, along;
  across << Eigen::Vector3d::UnitX(), face.cross(Eigen::Vector3d::UnitX());
  along << Eigen::Vector3d::UnitY(), face.cross(Eigen::Vector3d::UnitY());
  EXPECT_LT(c.sigma_along(across), 0.5e-3);
  EXPECT_GT(c.sigma_along(along), 0.9 * std::sqrt(prior(1, 1)));
  EXPECT_FALSE(c.high);
  EXPECT_NE(c.reason.find("the edges leave"), std::string::npos) << c.reason;
}

// Nothing in view to track: the track says so instead of returning the prediction as a pose.
TEST_F(EdgeTrackerTest, NoObjectInTheImageIsNoTrack) {
  const auto box = sim::make_box_model(Eigen::Vector3d(0.07, 0.11, 0.05), plain(0.6F));
  const Eigen::Isometry3d X_WO = pose(0, 0, 0.025, 0, 0, 0);
  const Eigen::Isometry3d X_WR = looking_down(Eigen::Vector3d(0, 0, 0.05), 0.25);
  const servo::EdgeTracker tracker(edge_model(*box, X_WR.inverse() * X_WO, 0.25), intrinsics());
  const cv::Mat frame = render(box, pose(0.5, 0.5, 0.025, 0, 0, 0), X_WR);  // the box is elsewhere
  const servo::EdgeTrack t = tracker.track(frame, Eigen::Isometry3d::Identity(), false);
  EXPECT_FALSE(t.ok);
  EXPECT_NE(t.reason.find("contour samples on an image edge"), std::string::npos) << t.reason;
}

// The pipeline on a model tracked by its edges, in a closed loop on rendered frames: from a start
// 25 mm and 20 deg away, the staged law drives the camera to the taught pose of a plain box that
// was moved 12 mm and 5 deg after teaching (the kinematics' pose prior is off by that much; the
// track finds the box and keeps the offset).
TEST_F(EdgeTrackerTest, ThePipelineServoesOnAPlainBoxThatMovedAfterTeaching) {
  const auto box = sim::make_box_model(Eigen::Vector3d(0.07, 0.11, 0.05), plain(0.6F));
  const Eigen::Isometry3d X_WO_taught = pose(0, 0, 0.025, 0, 0, 0.2);
  const Eigen::Isometry3d X_WR = looking_down(Eigen::Vector3d(0, 0, 0.05), 0.25);
  auto model = std::make_shared<servo::ReferenceModel>();
  model->intrinsics = intrinsics();
  model->z_ref = 0.25;
  model->plane = servo::FacePlane::fronto_parallel(0.25);
  model->edges = edge_model(*box, X_WR.inverse() * X_WO_taught, 0.25);
  model->features.keypoints = model->edges->keypoints_at(Eigen::Isometry3d::Identity(), model->intrinsics);
  model->features.descriptors = cv::Mat::zeros(static_cast<int>(model->features.size()), 128, CV_32F);
  model->stats.resize(model->features.size());
  servo::VisualServo pipeline(model);
  const Eigen::Isometry3d X_WO = pose(0.012, -0.004, 0.025, 0, 0, 0.2 + 5 * kDeg);  // moved
  const Eigen::Isometry3d goal = X_WO * X_WO_taught.inverse() * X_WR;
  Eigen::Isometry3d X_WC = X_WR * pose(0.02, -0.015, 0.01, 3 * kDeg, -2 * kDeg, 20 * kDeg);
  int tracked = 0;
  for (int step = 0; step < 60; ++step) {
    pipeline.set_pose_prior(X_WC.inverse() * X_WR);
    const servo::ServoOutput out = pipeline.step(render(box, X_WO, X_WC));
    ASSERT_TRUE(out.edge_track);
    tracked += out.edge_track->ok ? 1 : 0;
    const servo::Vector6d v = out.control.twist.value;
    ASSERT_TRUE(v.allFinite());
    Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
    if (v.tail<3>().norm() > 0.0)
      D.linear() = Eigen::AngleAxisd(v.tail<3>().norm(), v.tail<3>().normalized()).toRotationMatrix();
    D.translation() = v.head<3>();
    X_WC = X_WC * D;
  }
  EXPECT_EQ(tracked, 60);
  const Errors e = difference(X_WC, goal);
  EXPECT_LT(e.mm, 1.0);
  EXPECT_LT(e.deg, 0.5);
  // Without the object in view there is no track and the law holds.
  const servo::ServoOutput lost = pipeline.step(render(box, pose(0.5, 0.5, 0.025, 0, 0, 0), X_WC));
  EXPECT_FALSE(lost.edge_track->ok);
  EXPECT_TRUE(lost.control.diagnostics.holds());
  EXPECT_EQ(lost.control.twist.value, servo::Vector6d::Zero());
}

// The virtual keypoints: at the reference they are the grid's projections with phi 0; a roll of
// the scene by +theta about the optical axis turns every phi by +theta; a camera twice as far
// halves every sigma.
TEST(EdgeModel, VirtualKeypointsTurnAndScaleAsFeaturesOnTheFaceWould) {
  servo::Intrinsics k;
  std::vector<Eigen::Vector3d> v{{-0.03, -0.02, 0.3}, {0.03, -0.02, 0.3}, {0.03, 0.02, 0.3}, {-0.03, 0.02, 0.3}};
  const servo::EdgeModel m =
      servo::make_edge_model(v, {{0, 1, 2}, {0, 2, 3}}, servo::FacePlane::fronto_parallel(0.3), k, 4);
  ASSERT_EQ(m.points.size(), 16U);
  const auto ref = m.keypoints_at(Eigen::Isometry3d::Identity(), k);
  for (std::size_t i = 0; i < ref.size(); ++i) {
    EXPECT_NEAR(ref[i].u, k.fx * m.points[i].x() / m.points[i].z(), 1e-9);
    EXPECT_NEAR(ref[i].phi, 0.0, 1e-9);
    EXPECT_NEAR(ref[i].sigma, m.sigma, 1e-12);
  }
  // The grid spans the middle 80 % of the face's image: 0.8 * 60 mm at 0.3 m and 300 px.
  EXPECT_NEAR(ref.back().u - ref.front().u, 0.8 * 0.06 * 300.0 / 0.3, 1e-6);
  Eigen::Isometry3d roll = Eigen::Isometry3d::Identity();
  roll.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (const servo::Keypoint& kp : m.keypoints_at(roll, k)) EXPECT_NEAR(kp.phi, 0.3, 1e-9);
  Eigen::Isometry3d away = Eigen::Isometry3d::Identity();
  away.translation().z() = 0.3;
  for (const servo::Keypoint& kp : m.keypoints_at(away, k)) EXPECT_NEAR(kp.sigma, 0.5 * m.sigma, 1e-12);
  // Bad models are refused.
  servo::EdgeModel bad = m;
  bad.triangles.push_back({0, 1, 9});
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

}  // namespace
}  // namespace siftservo
