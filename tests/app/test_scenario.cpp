// Scenario validation: bad files are rejected with the file, the line and the key; the command
// exits with status 2 and names the problem.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <set>
#include <sstream>
#include <string>
#include <tuple>

#include "command.hpp"
#include "siftservo/demo/outputs.hpp"
#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"

namespace siftservo::demo {
namespace {

const char* kGood = R"(seed: 3
table: {asset: table, top_height: 0.75}
objects:
  - {name: tea, asset: tea_box, scale: 0.8, mass: 0.12, shape: box, on_table: true, pose: {xyz: [0, 0, 0], rpy_deg: [-90, 0, 0]}}
camera: {fx: 300, width: 320, height: 240}
episode:
  targets: [tea]
  start:
    displacement: {xyz_mm: [-50, -60, 50], rpy_deg: [23, 0, -60]}
  controller: {kind: decoupled}
  control: {period: 0.25, latency: 0.1}
)";

std::filesystem::path scratch(const std::string& name, const std::string& text) {
  const auto dir = std::filesystem::path(SIFTSERVO_BINARY_DIR) / "test_output" / "app";
  std::filesystem::create_directories(dir);
  const auto file = dir / name;
  std::ofstream(file) << text;
  return file;
}

/// One model cache for the scenario files of these tests: they check what the YAML says, and
/// every guarded import of the same asset would cost a process.
sim::ModelCache& models() {
  static sim::ModelCache cache;
  return cache;
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

void expect_rejected(const std::string& name, const std::string& text, const std::string& needle) {
  const auto file = scratch(name, text);
  try {
    (void)load_scenario(file, &models());
    ADD_FAILURE() << name << ": accepted";
  } catch (const ScenarioError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(file.string()), std::string::npos) << message;
    EXPECT_NE(message.find(needle), std::string::npos) << message;
  }
  const auto [status, output] =
      test::siftservo("run " + file.string() + " --out " + (file.parent_path() / "bad").string());
  EXPECT_EQ(status, 2) << output;
  EXPECT_NE(output.find(file.string()), std::string::npos) << output;
  EXPECT_NE(output.find(needle), std::string::npos) << output;
}

// A target that fell off the table (its top below the table's) cannot be approached: the
// sequencer's range error names the scenario file and the target.
TEST(Scenario, AnUnreachableTargetHeightNamesTheFileAndTheTarget) {
  const auto file = scratch("fallen.yaml", replaced(replaced(kGood, "pose: {xyz: [0, 0, 0]", "pose: {xyz: [2.0, 0, 0]"),
                                                    "seed: 3\n", "seed: 3\nphysics: {settle_time: 1.0}\n"));
  const Scenario s = load_scenario(file, &models());
  const auto world = make_teach_world(s);
  try {
    (void)target_geometry(s, *world, s.targets.front());
    FAIL() << "accepted";
  } catch (const ScenarioError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(file.string() + ": target tea: sequencer: object_height is out of range"), std::string::npos)
        << what;
  }
}

TEST(Scenario, ReadsTheEpisodeSection) {
  const Scenario s = load_scenario(scratch("good.yaml", kGood), &models());
  ASSERT_EQ(s.targets.size(), 1U);
  EXPECT_EQ(s.targets[0].name, "tea");
  EXPECT_NEAR(s.targets[0].start.x, -0.050, 1e-12);
  EXPECT_NEAR(s.targets[0].start.gamma, -60.0 * 3.14159265358979323846 / 180.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.control.period, 0.25);
  EXPECT_EQ(s.scene.seed, 3U);
  EXPECT_EQ(s.scene.world.objects.size(), 1U);
}

TEST(Scenario, AnOrbitStartCirclesTheFaceCentre) {
  const auto file =
      scratch("orbit_start.yaml", replaced(kGood, "displacement: {xyz_mm: [-50, -60, 50], rpy_deg: [23, 0, -60]}",
                                           "orbit: {tilt_deg: 30, azimuth_deg: 0, roll_deg: 10, distance: 1.5}"));
  const Scenario s = load_scenario(file, &models());
  const TaskDisplacement& d = s.targets[0].start;
  ASSERT_TRUE(d.about_object);
  const double z_ref = 0.13;
  const Eigen::Isometry3d X_RC = d.pose(z_ref);
  const Eigen::Vector3d centre(0.0, 0.0, z_ref);
  // Looking at the face centre from 1.5 z_ref, 30 deg off the reference axis, towards +x.
  EXPECT_NEAR((X_RC * Eigen::Vector3d(0.0, 0.0, 1.5 * z_ref) - centre).norm(), 0.0, 1e-12);
  EXPECT_NEAR((X_RC.translation() - centre).norm(), 1.5 * z_ref, 1e-12);
  EXPECT_NEAR(std::acos(X_RC.linear().col(2).dot(Eigen::Vector3d::UnitZ())), 30.0 * 3.14159265358979323846 / 180.0,
              1e-12);
  EXPECT_GT(X_RC.translation().x(), 0.0);
  expect_rejected(
      "orbit_bad.yaml",
      replaced(kGood, "displacement: {xyz_mm: [-50, -60, 50], rpy_deg: [23, 0, -60]}", "orbit: {tilt_deg: 95}"),
      "episode.start.orbit.tilt_deg: must be in [0, 89]");
}

TEST(Scenario, SyntaxErrorNamesFileAndLine) {
  expect_rejected("syntax.yaml", replaced(kGood, "targets: [tea]", "targets: [tea"), "syntax error");
}

TEST(Scenario, UnknownEpisodeKeyIsRejected) {
  expect_rejected("unknown_key.yaml", replaced(kGood, "  targets: [tea]", "  targets: [tea]\n  speeed: 3"),
                  "episode.speeed: unknown key");
}

TEST(Scenario, UnknownSceneKeyKeepsItsLine) {
  const auto text = replaced(kGood, "seed: 3", "seed: 3\nlightz: []");
  expect_rejected("unknown_scene_key.yaml", text, ":2:1: lightz: unknown key");
}

TEST(Scenario, MissingMeshIsRejected) {
  expect_rejected("missing_mesh.yaml", replaced(kGood, "asset: tea_box", "mesh: no_such_mesh.obj"), "file not found");
}

TEST(Scenario, NegativeMassIsRejected) {
  expect_rejected("negative_mass.yaml", replaced(kGood, "mass: 0.12", "mass: -0.12"), "mass");
}

TEST(Scenario, NanPoseIsRejected) {
  expect_rejected("nan_pose.yaml", replaced(kGood, "xyz: [0, 0, 0]", "xyz: [.nan, 0, 0]"), "must be finite");
}

TEST(Scenario, NanDisplacementIsRejected) {
  expect_rejected("nan_start.yaml", replaced(kGood, "xyz_mm: [-50, -60, 50]", "xyz_mm: [-50, .nan, 50]"),
                  "episode.start.displacement.xyz_mm[1]: must be finite");
}

TEST(Scenario, UnknownTargetIsRejected) {
  expect_rejected("unknown_target.yaml", replaced(kGood, "targets: [tea]", "targets: [coffee]"),
                  "no object named 'coffee'");
}

TEST(Scenario, TrackingIsReadAndValidated) {
  // Absent: full-frame SIFT every frame, as before.
  EXPECT_FALSE(load_scenario(scratch("tracking_default.yaml", kGood)).tracking.has_value());
  const std::string at = "  control: {period: 0.25, latency: 0.1}";
  const Scenario s = load_scenario(
      scratch("tracking.yaml",
              replaced(kGood, at, at + "\n  tracking: {sift_period: 4, max_features: 0, crop_margin_px: 20}")));
  ASSERT_TRUE(s.tracking.has_value());
  EXPECT_EQ(s.tracking->sift_period, 4);
  EXPECT_EQ(s.tracking->max_features, 0);
  EXPECT_EQ(s.tracking->crop_margin, 20.0);
  EXPECT_EQ(s.tracking->full_frame_period, servo::TrackerOptions{}.full_frame_period);
  EXPECT_FALSE(load_scenario(scratch("tracking_off.yaml", replaced(kGood, at, at + "\n  tracking: {enabled: false}")))
                   .tracking.has_value());
  expect_rejected("tracking_period.yaml", replaced(kGood, at, at + "\n  tracking: {sift_period: 0}"),
                  "episode.tracking.sift_period: must be in [1, 1000] (got 0)");
  expect_rejected("tracking_key.yaml", replaced(kGood, at, at + "\n  tracking: {period: 3}"), "episode.tracking");
}

TEST(Scenario, SiftFirstOctaveIsReadAndValidated) {
  const Scenario plain = load_scenario(scratch("octave_default.yaml", kGood));
  EXPECT_EQ(plain.sift.first_octave, -1);  // absent: OpenCV's, as before
  EXPECT_FALSE(plain.sift_first_octave_from_model);
  const std::string at = "  control: {period: 0.25, latency: 0.1}";
  const Scenario zero =
      load_scenario(scratch("octave_zero.yaml", replaced(kGood, at, at + "\n  sift: {first_octave: 0}")));
  EXPECT_EQ(zero.sift.first_octave, 0);
  const Scenario model =
      load_scenario(scratch("octave_model.yaml", replaced(kGood, at, at + "\n  sift: {first_octave: model}")));
  EXPECT_TRUE(model.sift_first_octave_from_model);
  EXPECT_EQ(model.sift.first_octave, -1);
  expect_rejected("octave_bad.yaml", replaced(kGood, at, at + "\n  sift: {first_octave: 2}"),
                  "episode.sift.first_octave: expected -1, 0 or model, got '2'");
}

TEST(Scenario, TheStopIsTheGraspStopByDefaultOrThePrecisionStop) {
  EXPECT_EQ(load_scenario(scratch("stop_default.yaml", kGood)).sequencer.stop, SequencerSettings::Stop::kCapture);
  const std::string at = "  control: {period: 0.25, latency: 0.1}";
  EXPECT_EQ(
      load_scenario(scratch("stop_precision.yaml", replaced(kGood, at, at + "\n  sequencer: {tolerance: precision}")))
          .sequencer.stop,
      SequencerSettings::Stop::kPrecision);
  expect_rejected("stop_bad.yaml", replaced(kGood, at, at + "\n  sequencer: {tolerance: loose}"),
                  "episode.sequencer.tolerance: expected precision or capture, got 'loose'");
}

TEST(Scenario, RobotIsReadAndValidatedAtItsLine) {
  // Absent: the floating palm, look-then-move.
  const Scenario plain = load_scenario(scratch("robot_default.yaml", kGood), &models());
  EXPECT_FALSE(plain.robot.is_arm());
  EXPECT_EQ(plain.control.mode, ControlMode::kLookThenMove);
  const Scenario s = load_scenario(
      scratch("robot.yaml", replaced(kGood, "  control: {period: 0.25, latency: 0.1}",
                                     "  control: {mode: continuous, period: 0.25, latency: 0.1}\n"
                                     "  robot: {model: arm6, base: {xyz: [0, -0.3, 0.75], rpy_deg: [0, 0, -90]},\n"
                                     "          start_joints_deg: [0, -109, 109, -90, -90, 0], palm_yaw_deg: 90}")),
      &models());
  ASSERT_TRUE(s.robot.is_arm());
  ASSERT_TRUE(s.robot.description);
  EXPECT_EQ(s.robot.description->dofs(), 6);
  EXPECT_EQ(s.control.mode, ControlMode::kContinuous);
  ASSERT_TRUE(s.robot.start_joints);
  EXPECT_NEAR((*s.robot.start_joints)(1), -109.0 * std::numbers::pi / 180, 1e-12);
  ASSERT_TRUE(s.robot.base);
  EXPECT_NEAR(s.robot.base->translation().y(), -0.3, 1e-12);
  EXPECT_NEAR(*s.robot.palm_yaw, std::numbers::pi / 2, 1e-12);
  EXPECT_EQ(s.robot.line, 12);

  const std::string at = "  control: {period: 0.25, latency: 0.1}";
  expect_rejected("robot_unknown.yaml", replaced(kGood, at, at + "\n  robot: puma"),
                  ":12:10: episode.robot.model: unknown robot model 'puma' (known: katana5, arm6, floating)");
  expect_rejected("robot_nan.yaml", replaced(kGood, at, at + "\n  robot: {model: arm6, base: {xyz: [0, .nan, 0.75]}}"),
                  "must be finite");
  expect_rejected("robot_joints.yaml",
                  replaced(kGood, at, at + "\n  robot: {model: katana5, start_joints_deg: [0, 0, 0]}"),
                  "episode.robot.start_joints_deg: expected a list of 5 numbers");
  expect_rejected("robot_limit.yaml",
                  replaced(kGood, at, at + "\n  robot: {model: katana5, start_joints_deg: [0, 150, 0, 0, 0]}"),
                  "joint shoulder = 150.0 deg is outside its limits [-30.0, 110.0] deg");
  expect_rejected("robot_mode.yaml", replaced(kGood, "control: {period", "control: {mode: jerky, period"),
                  "episode.control.mode: expected look_then_move or continuous, got 'jerky'");
  // Out of reach: refused by `run` before any work, at the robot's line.
  const auto far =
      scratch("robot_far.yaml", replaced(kGood, at, at + "\n  robot: {model: katana5, base: {xyz: [-0.9, 0, 0.75]}}"));
  const auto [status, output] =
      test::siftservo("run " + far.string() + " --out " + (far.parent_path() / "far").string());
  EXPECT_EQ(status, 2) << output;
  EXPECT_NE(output.find(far.string() + ":12: episode.robot: katana5 cannot reach target tea: start out of reach by "),
            std::string::npos)
      << output;
}

TEST(Scenario, MatcherGeometricCheckIsReadAndValidated) {
  const Scenario s = load_scenario(
      scratch("matcher.yaml",
              replaced(kGood, "  control:",
                       "  matcher: {geometric_model: fundamental, geometric_tolerance_px: 1.5}\n  control:")),
      &models());
  EXPECT_EQ(s.matcher.geometric_model, servo::GeometricModel::kFundamental);
  EXPECT_DOUBLE_EQ(s.matcher.geometric_tolerance, 1.5);
  EXPECT_EQ(load_scenario(scratch("matcher_default.yaml", kGood), &models()).matcher.geometric_model,
            servo::GeometricModel::kHomography);
  expect_rejected("bad_model.yaml", replaced(kGood, "  control:", "  matcher: {geometric_model: affine}\n  control:"),
                  "episode.matcher.geometric_model: expected homography, fundamental or none, got 'affine'");
  expect_rejected("bad_tolerance.yaml",
                  replaced(kGood, "  control:", "  matcher: {geometric_tolerance_px: 0}\n  control:"),
                  "episode.matcher.geometric_tolerance_px: must be in (0, 1000]");
}

TEST(Scenario, SequencerTolerancesAreReadInTheirUnits) {
  const Scenario s = load_scenario(
      scratch("tolerances.yaml",
              replaced(kGood, "  control:",
                       "  sequencer: {translation_tolerance_mm: 0.4, rotation_tolerance_deg: 0.2}\n  control:")),
      &models());
  EXPECT_DOUBLE_EQ(s.sequencer.options.translation_tolerance, 0.4e-3);
  EXPECT_NEAR(s.sequencer.options.rotation_tolerance, 0.2 * 3.14159265358979323846 / 180.0, 1e-15);
  expect_rejected("negative_tolerance.yaml",
                  replaced(kGood, "  control:", "  sequencer: {rotation_tolerance_deg: -1}\n  control:"),
                  "episode.sequencer.rotation_tolerance_deg: must be in (0, 90]");
  // The single mixed-unit tolerance of earlier versions is gone.
  expect_rejected("old_tolerance.yaml",
                  replaced(kGood, "  control:", "  sequencer: {error_tolerance: 0.02}\n  control:"),
                  "episode.sequencer.error_tolerance: unknown key");
}

TEST(Scenario, VerificationViewsAreDistinct) {
  TeachOptions o;
  const auto poses = verification_poses(o);
  ASSERT_EQ(poses.size(), 8U);
  for (std::size_t i = 0; i < poses.size(); ++i)
    for (std::size_t j = i + 1; j < poses.size(); ++j)
      EXPECT_GT((poses[i].matrix() - poses[j].matrix()).norm(), 1e-3) << i << " " << j;
  // Orbits keep the object point (0, 0, z_ref) on the optical axis.
  const Eigen::Vector3d p(0, 0, o.z_ref);
  const Eigen::Vector3d seen = poses[0].inverse() * p;
  EXPECT_NEAR(seen.x(), 0.0, 1e-12);
  EXPECT_NEAR(seen.y(), 0.0, 1e-12);
}

}  // namespace
}  // namespace siftservo::demo

namespace siftservo::demo {
namespace {

TEST(Scenario, StagedControllerIsTheDefaultAndItsKeysAreRead) {
  // No kind: the staged controller; its options read in their units.
  const Scenario s = load_scenario(
      scratch("staged.yaml",
              replaced(kGood, "  controller: {kind: decoupled}",
                       "  controller: {staged: {fine: decoupled, gain: 0.4, min_matches: 10, search_step_deg: 10, "
                       "search_pitch_deg: 20, search_max_tilt_deg: 60}}")),
      &models());
  EXPECT_EQ(s.controller.kind, servo::ControllerKind::kStaged);
  EXPECT_EQ(s.controller.staged.fine, servo::ControllerKind::kDecoupled);
  EXPECT_DOUBLE_EQ(s.controller.staged.gain, 0.4);
  EXPECT_EQ(s.controller.staged.min_matches, 10);
  EXPECT_NEAR(s.controller.staged.search.step, 10.0 * 3.14159265358979323846 / 180.0, 1e-15);
  EXPECT_NEAR(s.controller.staged.search.max_tilt, 60.0 * 3.14159265358979323846 / 180.0, 1e-15);
  // A file that names its kind keeps it.
  EXPECT_EQ(load_scenario(scratch("named.yaml", kGood), &models()).controller.kind, servo::ControllerKind::kDecoupled);
  expect_rejected("bad_fine.yaml",
                  replaced(kGood, "  controller: {kind: decoupled}", "  controller: {staged: {fine: point}}"),
                  "episode.controller.staged.fine: expected jacobian, decoupled or weighted, got 'point'");
  expect_rejected("bad_kind.yaml", replaced(kGood, "{kind: decoupled}", "{kind: stagged}"),
                  "episode.controller.kind: expected staged, jacobian, decoupled, weighted or point, got 'stagged'");
  expect_rejected("bad_staged_key.yaml", replaced(kGood, "{kind: decoupled}", "{staged: {gian: 0.3}}"),
                  "episode.controller.staged.gian: unknown key");
}

TEST(Scenario, ReferenceViewsAreReadAndValidated) {
  // Today's behaviour: none.
  EXPECT_TRUE(load_scenario(scratch("no_views.yaml", kGood), &models()).teach.reference_view_tilts.empty());
  const Scenario s = load_scenario(
      scratch("views.yaml",
              replaced(kGood, "  control:",
                       "  teach: {reference_views: {tilts_deg: [30, 55], azimuths: 4, distance: 1.5}}\n  control:")),
      &models());
  ASSERT_EQ(s.teach.reference_view_tilts.size(), 2U);
  EXPECT_NEAR(s.teach.reference_view_tilts[1], 55.0 * 3.14159265358979323846 / 180.0, 1e-15);
  EXPECT_EQ(s.teach.reference_view_azimuths, 4);
  EXPECT_DOUBLE_EQ(s.teach.reference_view_distance, 1.5);
  expect_rejected("bad_tilt.yaml",
                  replaced(kGood, "  control:", "  teach: {reference_views: {tilts_deg: [30, 95]}}\n  control:"),
                  "episode.teach.reference_views.tilts_deg: each tilt must be in (0, 80) deg");
  expect_rejected("no_tilts.yaml",
                  replaced(kGood, "  control:", "  teach: {reference_views: {azimuths: 4}}\n  control:"),
                  "episode.teach.reference_views: needs tilts_deg");
}

}  // namespace
}  // namespace siftservo::demo

namespace siftservo::demo {
namespace {

TEST(Scenario, NamesThatWouldLeaveTheOutputFolderAreRejected) {
  expect_rejected(
      "traversal.yaml",
      replaced(replaced(kGood, "{name: tea,", "{name: ../../evil,"), "targets: [tea]", "targets: [../../evil]"),
      "objects[0].name: '../../evil' is not a valid name");
  expect_rejected("slash.yaml",
                  replaced(replaced(kGood, "{name: tea,", "{name: a/b,"), "targets: [tea]", "targets: [a/b]"),
                  "is not a valid name");
}

TEST(Scenario, DuplicateAndNonScalarKeysAreRejectedWithTheirLine) {
  // A second `targets:` used to be dropped silently (the first won).
  expect_rejected("duplicate.yaml", replaced(kGood, "  targets: [tea]", "  targets: [tea]\n  targets: [tea, tea]"),
                  "episode.targets: duplicate key (first given at line 7)");
  expect_rejected("duplicate_top.yaml", replaced(kGood, "seed: 3", "seed: 3\nseed: 4"), "seed: duplicate key");
  expect_rejected("map_key.yaml", replaced(kGood, "seed: 3", "{a: 1}: 3"), "a key must be a plain name");
}

}  // namespace
}  // namespace siftservo::demo

namespace siftservo::demo {
namespace {

TEST(RenderCommand, NumericFlagsAreCheckedBeforeAnyWork) {
  const std::string scene = std::string(SIFTSERVO_SOURCE_DIR) + "/scenarios/kitchen_table.yaml";
  const std::string out = (std::filesystem::path(SIFTSERVO_BINARY_DIR) / "test_output" / "app" / "never.png").string();
  // 1e12 s used to overflow the step count and render t = 0; 2.5 frames was truncated to 2.
  auto [status, output] = test::siftservo("render " + scene + " --time 1e12 --out " + out);
  EXPECT_EQ(status, 2) << output;
  EXPECT_NE(output.find("--time: Value 1e12 not in range"), std::string::npos) << output;
  for (const char* value : {"nan", "-nan", "inf", "-1"}) {
    std::tie(status, output) = test::siftservo("render " + scene + " --time " + value + " --out " + out);
    EXPECT_EQ(status, 2) << value << ": " << output;
    EXPECT_NE(output.find("--time: "), std::string::npos) << value << ": " << output;
  }
  std::tie(status, output) = test::siftservo("render " + scene + " --frames 2.5 --out " + out);
  EXPECT_EQ(status, 2) << output;
  EXPECT_NE(output.find("--frames: Value 2.5 not in range"), std::string::npos) << output;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(RenderCommand, RendersAnEpisodeScenarioIgnoringItsEpisodeSection) {
  // A scenario can be previewed: `episode:` used to be an unknown key for render.
  const std::string file = std::string(SIFTSERVO_SOURCE_DIR) + "/scenarios/paper_experiment.yaml";
  const std::string out =
      (std::filesystem::path(SIFTSERVO_BINARY_DIR) / "test_output" / "app" / "preview.png").string();
  std::filesystem::remove(out);
  const auto [status, output] = test::siftservo("render " + file + " --out " + out);
  EXPECT_EQ(status, 0) << output;
  EXPECT_TRUE(std::filesystem::exists(out));
  // A broken episode section is still a YAML error with its line.
  const auto bad = scratch("render_bad_episode.yaml", std::string(kGood) + "  control: [\n");
  const auto [bad_status, bad_output] = test::siftservo("render " + bad.string() + " --out " + out);
  EXPECT_EQ(bad_status, 2) << bad_output;
  EXPECT_NE(bad_output.find(bad.string() + ":"), std::string::npos) << bad_output;
}

}  // namespace
}  // namespace siftservo::demo

namespace siftservo::demo {
namespace {

TEST(RunCommand, AnOutputFolderThatCannotBeUsedIsExitThreeBeforeAnyWork) {
  // A folder where log.csv must go used to fail after the whole episode; the folder is checked
  // first now: exit 3 (not 1, a failed target, nor 2, bad input), naming it, nothing written.
  const auto dir = std::filesystem::path(SIFTSERVO_BINARY_DIR) / "test_output" / "app" / "unwritable";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "log.csv" / "in_the_way");
  const auto file = scratch("unwritable.yaml", kGood);
  auto [status, output] = test::siftservo("run " + file.string() + " --out " + dir.string() + " --quiet");
  EXPECT_EQ(status, 3) << output;
  EXPECT_NE(output.find(dir.string() + " already holds the outputs of an earlier run (log.csv)"), std::string::npos)
      << output;
  EXPECT_EQ(output.find("teach tea"), std::string::npos) << output;  // no work started
  EXPECT_FALSE(std::filesystem::exists(dir / "summary.json"));
  // A file where the folder must go.
  std::filesystem::remove_all(dir);
  std::ofstream(dir) << "not a folder\n";
  std::tie(status, output) = test::siftservo("run " + file.string() + " --out " + dir.string() + " --quiet");
  EXPECT_EQ(status, 3) << output;
  EXPECT_NE(output.find(dir.string() + ": exists and is not a folder"), std::string::npos) << output;
  std::filesystem::remove(dir);
}

TEST(OutputFiles, AtomicWriteLeavesTheOldFileOnFailure) {
  const auto dir = std::filesystem::path(SIFTSERVO_BINARY_DIR) / "test_output" / "app" / "atomic";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto file = dir / "summary.json";
  write_text_atomically(file, [](std::ostream& out) { out << "old\n"; });
  EXPECT_THROW(write_text_atomically(file,
                                     [](std::ostream& out) {
                                       out << "new, half";
                                       out.setstate(std::ios::badbit);  // a failing device
                                     }),
               OutputError);
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "old");
  EXPECT_FALSE(std::filesystem::exists(dir / "summary.json.partial"));
}

}  // namespace
}  // namespace siftservo::demo

namespace siftservo::demo {
namespace {

TEST(RunCommand, ATeachingThatKeepsTooFewFeaturesEndsTheTargetWithTheReason) {
  // An epipolar tolerance of a millionth of a pixel rejects every candidate: the target ends at
  // once (it used to servo on an empty model until the lost-feature timeout). SIFT only: edge
  // tracking would take over such a target.
  const auto file =
      scratch("failed_teach.yaml",
              replaced(replaced(kGood, "  controller: {kind: decoupled}\n", ""),
                       "  control:", "  teach: {epipolar_threshold: 0.000001, edge_tracking_below: 0}\n  control:"));
  const auto dir = std::filesystem::path(SIFTSERVO_BINARY_DIR) / "test_output" / "app" / "failed_teach";
  std::filesystem::remove_all(dir);
  const auto [status, output] = test::siftservo("run " + file.string() + " --out " + dir.string() + " --quiet");
  EXPECT_EQ(status, 1) << output;
  EXPECT_NE(output.find("teaching tea failed: 0 verified features, 8 needed; the texture has too few stable features"),
            std::string::npos)
      << output;
  std::ifstream summary(dir / "summary.json");
  std::stringstream text;
  text << summary.rdbuf();
  EXPECT_NE(text.str().find("teaching tea failed"), std::string::npos) << text.str();
}

// `render` of an episode scenario reads its scene twice (the scene, then the scenario for the
// start pose): through one cache, each mesh file is imported once and both loads hold the same
// models. Without a shared cache each load imports the files again.
TEST(Scenario, OneCacheAcrossTheLoadsOfACommandImportsEachFileOnce) {
  const auto file = std::filesystem::path(SIFTSERVO_SOURCE_DIR) / "scenarios" / "paper_experiment.yaml";
  sim::ModelCache cache;
  const Scenario scenario = load_scenario(file, &cache);
  std::set<std::string> files{scenario.scene.world.table.model->source};
  for (const auto& o : scenario.scene.world.objects) files.insert(o.model->source);
  for (const auto& o : scenario.scene.world.occluders)
    if (o.model->source != "box") files.insert(o.model->source);
  ASSERT_GE(files.size(), 3U);
  EXPECT_EQ(cache.model_loads(), files.size());
  const sim::SceneDescription scene = sim::load_scene_file(file, {"episode", "observer"}, &cache);
  EXPECT_EQ(cache.model_loads(), files.size());
  ASSERT_EQ(scene.world.objects.size(), scenario.scene.world.objects.size());
  for (std::size_t i = 0; i < scene.world.objects.size(); ++i)
    EXPECT_EQ(scene.world.objects[i].model.get(), scenario.scene.world.objects[i].model.get()) << i;
  // Without one, the second load reads every file again (other models, other ids).
  const sim::SceneDescription apart = sim::load_scene_file(file, {"episode", "observer"});
  EXPECT_NE(apart.world.objects.at(0).model.get(), scene.world.objects.at(0).model.get());
  EXPECT_EQ(cache.model_loads(), files.size());
}

}  // namespace
}  // namespace siftservo::demo
