// The outputs of real runs (docs/outputs.md): summary.json (indented, full precision, tool
// version, tolerances, teaching report, frame counts), log.csv (units in the header, empty cells
// where a value does not exist, frames named by the `frame` column), output folders that never
// mix two runs, interrupted runs, and models reused only when taught from the same scene.
#include <csignal>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <vector>

#include "command.hpp"

namespace siftservo::test {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream s(line);
  for (std::string cell; std::getline(s, cell, ',');) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

TEST(Outputs, SummaryAndLogFollowTheDocumentedSchema) {
  const auto scenario = scratch_file("outputs_tea.yaml", kTeaScenario);
  const auto out = output_dir("outputs");
  auto [status, output] = siftservo("run " + scenario.string() + " --out=" + out.string() + " --every 1 --quiet");
  ASSERT_EQ(status, 0) << output;
  EXPECT_TRUE(contains(output, "== target 1 of 1: tea")) << output;

  const std::string text = read_text(out / "summary.json");
  EXPECT_TRUE(contains(text, "{\n  \"schema\": \"siftservo-summary 2\",\n")) << text;  // indented
  const auto j = nlohmann::json::parse(text);
  EXPECT_EQ(j.at("outcome"), "success");
  EXPECT_EQ(j.at("scenario_file"), scenario.string());  // as given, not a bare file name
  EXPECT_FALSE(j.at("tool").at("version").get<std::string>().empty());
  EXPECT_FALSE(j.at("tool").at("git_revision").get<std::string>().empty());
  EXPECT_DOUBLE_EQ(j.at("tolerances").at("translation_mm").get<double>(), 0.25);
  const auto& t = j.at("targets").at(0);
  EXPECT_EQ(t.at("name"), "tea");
  EXPECT_TRUE(t.at("grasped").get<bool>());
  EXPECT_GE(t.at("held_frames").get<int>(), 0);
  EXPECT_GE(t.at("lost_frames").get<int>(), 0);
  EXPECT_GT(t.at("teaching").at("after_verification").get<int>(), 8);
  EXPECT_FALSE(t.at("teaching").at("loaded").get<bool>());
  EXPECT_EQ(t.at("teaching").at("provenance").get<std::string>().size(), 16U);

  std::ifstream log(out / "log.csv");
  std::string header;
  std::getline(log, header);
  EXPECT_EQ(header,
            "time_s,target,state,step,frame,detected,matched,used,e_x_px,e_y_px,e_z_px,e_alpha_px2,e_beta_px2,"
            "e_gamma_deg,residual_mm,residual_deg,twist_x_mm,twist_y_mm,twist_z_mm,twist_alpha_deg,twist_beta_deg,"
            "twist_gamma_deg,true_task_x_mm,true_task_y_mm,true_task_z_mm,true_task_alpha_deg,true_task_beta_deg,"
            "true_task_gamma_deg,status");
  const auto names = split(header);
  int servo_rows = 0, other_rows = 0;
  std::set<std::string> frames;
  std::vector<std::string> servo_truth;  // the true task error of every servo row
  for (std::string line; std::getline(log, line);) {
    const auto cells = split(line);
    ASSERT_EQ(cells.size(), names.size()) << line;
    // With --every 1 every row has its frame, named by the frame column.
    ASSERT_FALSE(cells[4].empty()) << line;
    frames.insert(cells[4]);
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06d.png", std::stoi(cells[4]));
    EXPECT_TRUE(std::filesystem::exists(out / "frames" / name)) << name;
    EXPECT_TRUE(std::filesystem::exists(out / "annotated" / name)) << name;
    if (cells[2] == "SERVO") {
      ++servo_rows;
      EXPECT_EQ(cells[3], std::to_string(servo_rows - 1)) << line;
      EXPECT_FALSE(cells[8].empty()) << line;
      servo_truth.push_back(cells[22] + "," + cells[27]);
    } else {
      ++other_rows;
      for (int k : {3, 5, 8, 13, 14, 16})
        EXPECT_TRUE(cells[static_cast<std::size_t>(k)].empty()) << names[static_cast<std::size_t>(k)] << ": " << line;
      EXPECT_FALSE(cells[22].empty()) << line;  // the ground truth exists in every row
    }
  }
  EXPECT_EQ(servo_rows, t.at("servo_frames").get<int>());
  EXPECT_GT(other_rows, 0);
  EXPECT_EQ(static_cast<int>(frames.size()), servo_rows + other_rows);
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(out / "frames")) ++files;
  EXPECT_EQ(files, servo_rows + other_rows);
  // Plots: image and true task error, and the log-scale residual with the tolerances.
  for (const char* plot : {"tea_image_error.png", "tea_task_error.png", "tea_residual.png"})
    EXPECT_TRUE(std::filesystem::exists(out / "plots" / plot)) << plot;
  // Annotated frames: twice the 320x240 frame, and a two-line caption under it.
  const cv::Mat annotated = cv::imread((out / "annotated" / "frame_000000.png").string());
  EXPECT_EQ(annotated.cols, 640);
  EXPECT_EQ(annotated.rows, 480 + 48);

  // The same folder again: refused before any work, unless --force, which clears the old outputs.
  std::tie(status, output) = siftservo("run " + scenario.string() + " --out " + out.string() + " --quiet");
  EXPECT_EQ(status, 3) << output;
  EXPECT_TRUE(
      contains(output, "already holds the outputs of an earlier run (annotated, frames, log.csv, plots, summary.json)"))
      << output;
  std::tie(status, output) = siftservo("run " + scenario.string() + " --out " + out.string() + " --quiet --force");
  EXPECT_EQ(status, 0) << output;
  EXPECT_TRUE(contains(output, "--force: removed the earlier outputs")) << output;
  EXPECT_FALSE(std::filesystem::exists(out / "frames"));  // not asked for this time: gone
  // Without frames the servo saw the very same images: the same true errors, row by row.
  std::ifstream again(out / "log.csv");
  std::getline(again, header);
  std::vector<std::string> truth_again;
  for (std::string line; std::getline(again, line);) {
    const auto cells = split(line);
    if (cells.size() == names.size() && cells[2] == "SERVO") truth_again.push_back(cells[22] + "," + cells[27]);
  }
  EXPECT_EQ(truth_again, servo_truth);
  // The model taught by the first run, same scene: reused.
  EXPECT_TRUE(contains(output, "teach tea: loaded")) << output;
}

TEST(Outputs, AnInterruptedRunWritesASummarySayingSo) {
  // Tolerances of a nanometre never hold: the servo runs until the signal.
  std::string text = kTeaScenario;
  text += "  sequencer: {translation_tolerance_mm: 0.000001, rotation_tolerance_deg: 0.000001, lost_timeout: 600}\n";
  text.replace(text.find("period: 0.25"), 12, "period: 0.25, max_steps: 100000");
  const auto scenario = scratch_file("interrupted.yaml", text);
  const auto out = output_dir("interrupted");
  const auto progress = out.parent_path() / "interrupted.txt";
  const std::string line = "( " + std::string(SIFTSERVO_EXE) + " run " + scenario.string() + " --out " + out.string() +
                           " > " + progress.string() +
                           " 2>&1 & pid=$!; for i in $(seq 600); do grep -q 'SERVO  step   5' " + progress.string() +
                           " && break; sleep 0.1; done; kill -INT $pid; wait $pid; echo status=$? )";
  const auto [status, output] = shell(line);
  EXPECT_EQ(status, 0) << output;
  EXPECT_TRUE(contains(output, "status=130")) << output << read_text(progress);
  EXPECT_TRUE(contains(read_text(progress), "interrupted (stopped by SIGINT)")) << read_text(progress);
  const auto j = nlohmann::json::parse(read_text(out / "summary.json"));
  EXPECT_EQ(j.at("outcome"), "interrupted");
  EXPECT_EQ(j.at("error"), "stopped by SIGINT");
  EXPECT_FALSE(j.at("success").get<bool>());
  EXPECT_GE(j.at("targets").at(0).at("servo_frames").get<int>(), 6);
  EXPECT_FALSE(j.at("targets").at(0).at("done").get<bool>());
  EXPECT_TRUE(std::filesystem::exists(out / "log.csv"));
}

// A signal at the very start (while the scenario loads or the targets are taught) ends the run
// with exit 130 and a summary saying so, as one during the servo does.
TEST(Outputs, ASignalWhileLoadingOrTeachingWritesASummarySayingSo) {
  // The demo scenario loads long enough (five objects, their meshes imported in guarded children)
  // that 1 s in, the signal comes while it loads or teaches: the moment that ended the process
  // by the signal before.
  const auto scenario = source("scenarios/multi_object_demo.yaml");
  for (const char* signal : {"INT", "TERM"}) {
    const auto out = output_dir(std::string("interrupted_early_") + signal);
    const std::string line = "( " + std::string(SIFTSERVO_EXE) + " run " + scenario.string() + " --out " +
                             out.string() + " > /dev/null 2>&1 & pid=$!; sleep 1; kill -" + signal +
                             " $pid; wait $pid; echo status=$? )";
    const auto [status, output] = shell(line);
    EXPECT_EQ(status, 0) << output;
    EXPECT_TRUE(contains(output, "status=130")) << signal << ": " << output;
    const auto j = nlohmann::json::parse(read_text(out / "summary.json"));
    EXPECT_EQ(j.at("outcome"), "interrupted");
    EXPECT_EQ(j.at("error"), std::string("stopped by SIG") + signal);
    EXPECT_FALSE(j.at("success").get<bool>());
  }
}

TEST(Outputs, AModelOfAnotherSceneIsNeverReusedSilently) {
  const auto a = scratch_file("provenance_a.yaml", kTeaScenario);
  std::string moved = kTeaScenario;
  moved.replace(moved.find("xyz: [0, 0, 0]"), 14, "xyz: [0.04, 0.02, 0]");
  const auto b = scratch_file("provenance_b.yaml", moved);
  const auto out = output_dir("provenance");
  auto [status, output] = siftservo("teach " + a.string() + " --out " + out.string());
  ASSERT_EQ(status, 0) << output;
  EXPECT_TRUE(std::filesystem::exists(out / "models" / "tea.provenance"));
  // The other scene: taught again, saying what changed.
  std::tie(status, output) = siftservo("run " + b.string() + " --out " + out.string() + " --quiet");
  EXPECT_EQ(status, 0) << output;
  EXPECT_TRUE(contains(output, "teach tea: not reusing " + (out / "models" / "tea.model").string())) << output;
  EXPECT_TRUE(contains(output, "changed: object tea pose, reference_pose")) << output;
  auto j = nlohmann::json::parse(read_text(out / "summary.json"));
  EXPECT_FALSE(j.at("targets").at(0).at("teaching").at("loaded").get<bool>());
  EXPECT_TRUE(j.at("targets").at(0).at("teaching").at("retaught_because").is_string());
  // A model without provenance (an older file): taught again with a message.
  std::filesystem::remove(out / "models" / "tea.provenance");
  std::tie(status, output) = siftservo("run " + b.string() + " --out " + out.string() + " --quiet --force");
  EXPECT_EQ(status, 0) << output;
  EXPECT_TRUE(contains(output, "the model has no provenance")) << output;
  // The same scene once more: reused.
  std::tie(status, output) = siftservo("run " + b.string() + " --out " + out.string() + " --quiet --force");
  EXPECT_EQ(status, 0) << output;
  EXPECT_TRUE(contains(output, "teach tea: loaded")) << output;
  j = nlohmann::json::parse(read_text(out / "summary.json"));
  EXPECT_TRUE(j.at("targets").at(0).at("teaching").at("loaded").get<bool>());
}

TEST(Textures, AMissingTextureIsAnErrorUnlessTheSceneNamesAFallbackColour) {
  const auto dir = output_dir("texture");
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "plate.obj")
      << "mtllib plate.mtl\nv -0.05 -0.05 0\nv 0.05 -0.05 0\nv 0.05 0.05 0\nv -0.05 0.05 0\n"
         "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\nusemtl painted\n"
         "f 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n";
  std::ofstream(dir / "plate.mtl") << "newmtl painted\nKd 1 1 1\nmap_Kd gone.png\n";
  const std::string scene =
      "table: {top_height: 0.75}\nobjects:\n  - {name: plate, mesh: plate.obj, on_table: true}\n"
      "camera: {fx: 300, width: 320, height: 240}\n";
  std::ofstream(dir / "scene.yaml") << scene;
  auto [status, output] = siftservo("render " + (dir / "scene.yaml").string() + " --out " + (dir / "a.png").string());
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, "objects[0]: " + (dir / "plate.obj").string() + ": material 'painted': texture " +
                                   (dir / "gone.png").string() + " is missing or unreadable"))
      << output;
  EXPECT_FALSE(std::filesystem::exists(dir / "a.png"));
  std::string fallback = scene;
  fallback.replace(fallback.find("on_table: true}"), 15, "on_table: true, texture_fallback: [0.8, 0.2, 0.2]}");
  std::ofstream(dir / "fallback.yaml") << fallback;
  std::tie(status, output) =
      siftservo("render " + (dir / "fallback.yaml").string() + " --out " + (dir / "b.png").string());
  EXPECT_EQ(status, 0) << output;
  EXPECT_TRUE(std::filesystem::exists(dir / "b.png"));
}

// A full disk (/dev/full behind a link of the expected name): render's image and its frame dumps
// are output errors (exit 3) naming the file and the OS's reason; they used to be reported as
// written, or as bad input.
TEST(Outputs, RenderOnAFullDiskIsAnOutputError) {
  if (!std::filesystem::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const auto dir = output_dir("full_disk");
  std::filesystem::create_directories(dir / "frames");
  std::ofstream(dir / "scene.yaml") << "seed: 1\ncamera: {fx: 100, width: 64, height: 48}\n";
  std::filesystem::create_symlink("/dev/full", dir / "full.png");
  auto [status, output] =
      siftservo("render " + (dir / "scene.yaml").string() + " --out " + (dir / "full.png").string());
  EXPECT_EQ(status, 3) << output;
  EXPECT_TRUE(contains(output, (dir / "full.png").string() + ": cannot write the image: No space left on device"))
      << output;
  std::filesystem::create_symlink("/dev/full", dir / "frames" / "frame_000000.png");
  std::tie(status, output) = siftservo("render " + (dir / "scene.yaml").string() + " --out " +
                                       (dir / "ok.png").string() + " --dump " + (dir / "frames").string());
  EXPECT_EQ(status, 3) << output;
  EXPECT_TRUE(contains(
      output, (dir / "frames" / "frame_000000.png").string() + ": cannot write the frame: No space left on device"))
      << output;
  EXPECT_FALSE(std::filesystem::exists(dir / "ok.png"));
}

TEST(RenderAtStart, TheGripperCameraAtTheStartSeesTheRunsFirstFrame) {
  const auto scenario = scratch_file("at_start.yaml", kTeaScenario);
  const auto out = output_dir("at_start");
  auto [status, output] = siftservo("run " + scenario.string() + " --out " + out.string() + " --every 1000 --quiet");
  ASSERT_EQ(status, 0) << output;
  const auto frame = out.parent_path() / "at_start.png";
  std::tie(status, output) = siftservo("render " + scenario.string() + " --camera start --out " + frame.string());
  EXPECT_EQ(status, 0) << output;
  EXPECT_TRUE(contains(output, "gripper at the start pose of tea")) << output;
  EXPECT_EQ(read_text(frame), read_text(out / "frames" / "frame_000000.png"));  // the very same image
  // The gripper drawn at the start, seen from the scene's camera; a misspelled target.
  std::tie(status, output) =
      siftservo("render " + scenario.string() + " --gripper-at-start=tea --out " + frame.string());
  EXPECT_EQ(status, 0) << output;
  std::tie(status, output) =
      siftservo("render " + scenario.string() + " --gripper-at-start=tee --out " + frame.string());
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, "no target 'tee' in " + scenario.string() + "; did you mean 'tea'?")) << output;
}

TEST(StartView, ATargetOutOfViewIsReportedWhenTheScenarioIsLoaded) {
  std::string text = kTeaScenario;
  text.replace(text.find("{xyz_mm: [-20, -15, 30], rpy_deg: [5, 0, -10]}"), 46,
               "{xyz_mm: [250, 0, 0], rpy_deg: [0, 0, 0]}");
  text.replace(text.find("period: 0.25"), 12, "period: 0.25, max_steps: 2");
  const auto scenario = scratch_file("out_of_view.yaml", text);
  const auto out = output_dir("out_of_view");
  // A law that cannot search (the scenario's decoupled one): refused before any work.
  auto [status, output] = siftservo("run " + scenario.string() + " --out " + out.string() + " --quiet");
  EXPECT_EQ(status, 2) << output;
  EXPECT_TRUE(contains(output, scenario.string() +
                                   ": target tea is outside the start view: 417 px left of the image (the decoupled "
                                   "controller cannot search for it: use the staged controller, or set "
                                   "'episode.blind_start: true' if the start is meant to be blind)"))
      << output;
  EXPECT_FALSE(std::filesystem::exists(out));  // before any work
  // The staged controller searches: a note, and the run goes on (two steps: status 1).
  std::tie(status, output) =
      siftservo("run " + scenario.string() + " --out " + out.string() + " --quiet --controller staged");
  EXPECT_EQ(status, 1) << output;
  EXPECT_TRUE(contains(output,
                       "target tea starts out of view (417 px left of the image; the staged controller "
                       "searches for it)"))
      << output;
  std::filesystem::remove_all(out);
  // Meant to be blind: a note, and the run goes on (two steps, not converged: status 1).
  text.replace(text.find("  targets: [tea]\n"), 16, "  targets: [tea]\n  blind_start: true\n");
  const auto blind = scratch_file("blind.yaml", text);
  std::tie(status, output) = siftservo("run " + blind.string() + " --out " + out.string() + " --quiet");
  EXPECT_EQ(status, 1) << output;
  EXPECT_TRUE(contains(output, "target tea starts out of view (417 px left of the image; blind_start)")) << output;
}

TEST(StartView, AnOrbitAboutTheObjectKeepsItInView) {
  // 40 deg off the face normal, about the face centre: the object stays in view (the same
  // rotation about the camera centre puts it out of view, see steep_tilt.yaml).
  std::string text = kTeaScenario;
  text.replace(text.find("displacement: {xyz_mm: [-20, -15, 30], rpy_deg: [5, 0, -10]}"), 60,
               "orbit: {tilt_deg: 40, azimuth_deg: 90, roll_deg: 20, distance: 1.2}");
  text.replace(text.find("period: 0.25"), 12, "period: 0.25, max_steps: 1");
  const auto scenario = scratch_file("orbit.yaml", text);
  const auto out = output_dir("orbit");
  const auto [status, output] = siftservo("run " + scenario.string() + " --out " + out.string() + " --quiet");
  EXPECT_EQ(status, 1) << output;  // one step: not converged, but started in view
  EXPECT_FALSE(contains(output, "is outside the start view")) << output;
  std::ifstream log(out / "log.csv");
  std::string header, first;
  std::getline(log, header);
  std::getline(log, first);
  const auto cells = split(first);
  ASSERT_GT(cells.size(), 27U) << first;
  EXPECT_GT(std::stoi(cells[6]), 20) << first;  // matched in the first frame
}

// A signal while the targets are taught (after the first target's teach line, before the servo)
// is acted on at the next rendered frame: exit 130 and a summary saying so.
TEST(Outputs, ASignalDuringTeachingIsActedOnAtTheNextFrame) {
  const auto scenario = source("scenarios/multi_object_demo.yaml");
  const auto out = output_dir("interrupted_teaching");
  const auto log = out.parent_path() / "interrupted_teaching.txt";
  const std::string line = "( " + std::string(SIFTSERVO_EXE) + " run " + scenario.string() + " --reteach --out " +
                           out.string() + " > " + log.string() +
                           " 2>&1 & pid=$!; for i in $(seq 600); do grep -q '^teach ' " + log.string() +
                           " && break; sleep 0.01; done; kill -INT $pid; wait $pid; echo status=$? )";
  const auto [status, output] = shell(line);
  EXPECT_EQ(status, 0) << output;
  EXPECT_TRUE(contains(output, "status=130")) << output << read_text(log);
  const auto j = nlohmann::json::parse(read_text(out / "summary.json"));
  EXPECT_EQ(j.at("outcome"), "interrupted");
  EXPECT_EQ(j.at("error"), "stopped by SIGINT");
  // Stopped before the servo of the first target.
  EXPECT_FALSE(contains(read_text(log), "SERVO  step")) << read_text(log);
}

}  // namespace
}  // namespace siftservo::test
