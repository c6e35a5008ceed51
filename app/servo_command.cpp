// siftservo servo: the perception and the controller on your own frames (a folder of images, a
// video file or a camera), without the simulator. For each frame it writes the commanded twist
// and the diagnostics (servo.csv, and JSON lines on stdout with --json).
#include "siftservo/cli/cli.hpp"
#if SIFTSERVO_HAVE_GRASP
#include "siftservo/demo/camera_file.hpp"
#include "siftservo/demo/episode.hpp"
#include "siftservo/demo/outputs.hpp"
#include "siftservo/sim/frame_io.hpp"
#endif

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "siftservo/servo/controller.hpp"
#include "siftservo/servo/identification.hpp"
#include "siftservo/servo/matcher.hpp"
#include "siftservo/servo/reference_model.hpp"
#include "siftservo/servo/sift_extractor.hpp"
#include "siftservo/servo/visual_servo.hpp"

namespace siftservo::app {
#if SIFTSERVO_HAVE_GRASP
using namespace siftservo::demo;  // the demonstrator library: frame and video outputs
#endif
namespace {

namespace fs = std::filesystem;

bool is_image(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" || ext == ".tiff" ||
         ext == ".pgm" || ext == ".ppm" || ext == ".pbm";
}

/// A frame source: the sorted images of a folder, or cv::VideoCapture (a video file or a device
/// number).
class Frames {
 public:
  explicit Frames(const std::string& source) {
    if (fs::is_directory(source)) {
      for (const auto& e : fs::directory_iterator(source))
        if (e.is_regular_file() && is_image(e.path())) files_.push_back(e.path());
      std::sort(files_.begin(), files_.end());
      if (files_.empty()) throw cli::UsageError(cli::kBadInput, "--images: " + source + " holds no image files");
      return;
    }
    // A camera number: a few digits (a longer number is no device; it is tried as a file).
    const bool device = !source.empty() && source.size() <= 4 &&
                        std::all_of(source.begin(), source.end(), [](char c) { return c >= '0' && c <= '9'; });
    if (device)
      capture_.open(std::stoi(source));
    else if (fs::is_regular_file(source))
      capture_.open(source);
    if (!capture_.isOpened())
      throw cli::UsageError(cli::kBadInput,
                            "--images: cannot open '" + source +
                                "' (not a folder of images, a video file OpenCV can read, or a camera number)");
  }

  /// The next frame as 8-bit grey, and its name; false at the end.
  bool next(cv::Mat& grey, std::string& name) {
    cv::Mat frame;
    if (!files_.empty()) {
      if (index_ >= files_.size()) return false;
      const fs::path file = files_[index_++];
      name = file.filename().string();
      frame = read_user_image(file, cv::IMREAD_GRAYSCALE, "--images");
    } else {
      if (!capture_.read(frame) || frame.empty()) return false;
      name = "frame " + std::to_string(index_++);
    }
    if (frame.channels() == 3)
      cv::cvtColor(frame, grey, cv::COLOR_BGR2GRAY);
    else if (frame.channels() == 4)
      cv::cvtColor(frame, grey, cv::COLOR_BGRA2GRAY);
    else
      grey = frame;
    if (grey.depth() != CV_8U) grey.convertTo(grey, CV_8U);
    return true;
  }

 private:
  std::vector<fs::path> files_;
  std::size_t index_ = 0;
  cv::VideoCapture capture_;
};

std::string number(double v) {
  if (!std::isfinite(v)) return "";
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", v);
  return text;
}

std::string json_number(double v) { return std::isfinite(v) ? number(v) : "null"; }

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;
    out += c;
  }
  return out + "\"";
}

int run_servo(int argc, char** argv) {
  std::string model_file, images, out, controller_name = "staged";
  bool json = false;
  [[maybe_unused]] double fps = 3.0;
  int max_frames = 0;
  CLI::App app(
      "Servo on your own frames: SIFT, matching against a taught reference model and the controller, frame "
      "by frame; writes the camera twist each frame commands (the camera is not moved: recorded frames).",
      argv[0]);
  cli::configure(app, "siftservo",
                 "Outputs: DIR/servo.csv, one row per frame (twist in m and rad per control step, camera frame; "
                 "docs/outputs.md). --json: one JSON object per frame on stdout. --every K: DIR/frames, "
                 "DIR/annotated; --video: DIR/servo.mp4.\n" +
                     cli::exit_status_text(false, false));
  app.add_option("--model", model_file,
                 "reference model (siftservo teach, or your own: docs/reference-model-format.md)")
      ->required();
  app.add_option("--images", images, "a folder of images (sorted by name), a video file or a camera number")
      ->required();
  app.add_option("--out", out, "output folder")->required();
  app.add_option("--controller", controller_name, "staged, jacobian, decoupled, weighted or point")
      ->check(CLI::IsMember({"staged", "jacobian", "decoupled", "weighted", "point"}));
  app.add_flag("--json", json, "one JSON object per frame on stdout");
  app.add_option("--max-frames", max_frames, "stop after this many frames (0: all)")->check(CLI::Range(0, 100000000));
#if SIFTSERVO_HAVE_GRASP
  int every = 0;
  std::string video_file;
  app.add_option("--every", every,
                 "write every K-th frame to DIR/frames and DIR/annotated (the matched features, the phase, the "
                 "residual), named by the `frame` column of servo.csv (0: none)")
      ->check(CLI::Range(0, 1000000))
      ->type_name("K");
  app.add_option("--video", video_file, "write an mp4 of the annotated frames (default FILE: DIR/servo.mp4)")
      ->expected(0, 1)
      ->type_name("[=FILE.mp4]");
  app.add_option("--fps", fps, "frame rate of the --video file")->check(CLI::Range(0.1, 1000.0))->check(cli::kFinite);
#endif
  if (const auto status = cli::parse(app, argc, argv)) return *status;
#if SIFTSERVO_HAVE_GRASP
  const bool video = app.count("--video") > 0;
  if (video && video_file.empty()) video_file = (fs::path(out) / "servo.mp4").string();
  if (video && fs::path(video_file).extension() != ".mp4")
    throw cli::UsageError(cli::kBadInput,
                          "--video: expected a .mp4 file name, got '" + video_file + "' (write --video=FILE.mp4)");
#endif
  // A cli::UsageError goes to main(), which reports it with the command's name and status.
  cli::check_input_file(model_file, "--model");
  cli::check_output_folder(out, "--out");
  servo::ReferenceModel model;
  try {
    model = servo::ReferenceModel::load(model_file);
  } catch (const servo::ModelFileError& e) {
    throw cli::UsageError(cli::kBadInput, e.what());
  }
  if (model.features.size() < 4)
    throw cli::UsageError(cli::kBadInput, model_file + ": the model has " + std::to_string(model.features.size()) +
                                              " features; at least 4 are needed to servo");
  Frames frames(images);

  servo::VisualServoOptions pipeline_options;
  pipeline_options.controller.kind = *servo::parse_controller(controller_name);
  servo::VisualServo pipeline(std::make_shared<const servo::ReferenceModel>(std::move(model)), pipeline_options);
  const servo::ReferenceModel& taught = pipeline.model();

#if SIFTSERVO_HAVE_GRASP
  if (video) cli::check_output_file(video_file, "--video");
  std::optional<demo::FrameOutput> frame_output;
  std::optional<sim::Mp4Writer> video_writer;
  if (every > 0) frame_output.emplace(fs::path(out), every);
  if (video) video_writer.emplace(fs::path(video_file), fps);
#endif
  const fs::path csv_file = fs::path(out) / "servo.csv";
  std::ofstream csv(csv_file);
  if (!csv) throw cli::UsageError(cli::kOutputError, csv_file.string() + ": cannot write");
  csv << "frame,source,detected,matched,used,phase,status,residual_mm,residual_deg,confident,twist_x_mm,twist_y_mm,"
         "twist_z_mm,twist_alpha_deg,twist_beta_deg,twist_gamma_deg\n";
  constexpr double kDeg = 180.0 / std::numbers::pi;
  cv::Mat grey;
  std::string name;
  int index = 0, without_features = 0;
  while ((max_frames == 0 || index < max_frames) && frames.next(grey, name)) {
    if (grey.cols != taught.intrinsics.width || grey.rows != taught.intrinsics.height)
      throw cli::UsageError(cli::kBadInput,
                            "--images: " + name + " is " + std::to_string(grey.cols) + "x" + std::to_string(grey.rows) +
                                ", the model was taught at " + std::to_string(taught.intrinsics.width) + "x" +
                                std::to_string(taught.intrinsics.height) + " (the same camera and size are needed)");
    const servo::ServoOutput step = pipeline.step(grey);
    const servo::KeypointSet& current = step.current;
    const servo::MatchResult& matched = step.matched;
    const servo::ControlOutput& c = step.control;
    const servo::Diagnostics& d = c.diagnostics;
    const std::string phase = servo::to_string(d.phase);
    std::string status = d.status_text();
    if (current.size() == 0) {
      status = "hold: no features in the frame";
      ++without_features;
    }
    const double r_mm = 1e3 * d.axis_error.head<3>().cwiseAbs().maxCoeff();
    const double r_deg = kDeg * d.axis_error.tail<3>().cwiseAbs().maxCoeff();
    const bool searching = d.phase == servo::Phase::kSearch;
    const auto& v = c.twist.value;
    csv << index << ",\"" << name << "\"," << current.size() << ',' << matched.matches.size() << ',' << d.used << ','
        << phase << ",\"" << status << "\"," << (searching ? "" : number(r_mm)) << ','
        << (searching ? "" : number(r_deg)) << ',' << (d.confidence.high ? 1 : 0) << ',' << number(1e3 * v(0)) << ','
        << number(1e3 * v(1)) << ',' << number(1e3 * v(2)) << ',' << number(kDeg * v(3)) << ',' << number(kDeg * v(4))
        << ',' << number(kDeg * v(5)) << '\n';
    if (json) {
      std::cout << "{\"frame\": " << index << ", \"source\": " << json_string(name)
                << ", \"detected\": " << current.size() << ", \"matched\": " << matched.matches.size()
                << ", \"used\": " << d.used << ", \"phase\": " << json_string(phase)
                << ", \"status\": " << json_string(status)
                << ", \"residual_mm\": " << (searching ? "null" : json_number(r_mm))
                << ", \"residual_deg\": " << (searching ? "null" : json_number(r_deg))
                << ", \"confident\": " << (d.confidence.high ? "true" : "false") << ", \"twist\": ["
                << json_number(v(0)) << ", " << json_number(v(1)) << ", " << json_number(v(2)) << ", "
                << json_number(v(3)) << ", " << json_number(v(4)) << ", " << json_number(v(5)) << "]}\n";
    }
#if SIFTSERVO_HAVE_GRASP
    if (frame_output || video_writer) {
      demo::FrameInfo info;
      info.index = index;
      const auto& K = taught.intrinsics;
      for (const servo::Match& m : matched.matches) {
        const servo::Keypoint& c = current.keypoints[static_cast<std::size_t>(m.current)];
        const servo::Keypoint& r = taught.features.keypoints[static_cast<std::size_t>(m.reference)];
        info.matches.push_back({{c.u + K.cx, c.v + K.cy}, {r.u + K.cx, r.v + K.cy}});
      }
      std::ostringstream residual;
      residual.precision(3);
      residual << "residual " << r_mm << " mm " << r_deg << " deg" << (d.confidence.high ? "" : " (low confidence)");
      info.caption_lines = {
          "frame " + std::to_string(index) + "  " + name, (phase.empty() ? std::string() : phase + ": ") + status,
          std::to_string(current.size()) + " detected, " + std::to_string(matched.matches.size()) + " matched, " +
              std::to_string(d.used) + " used; " + (searching ? std::string("searching") : residual.str())};
      cv::Mat bgr;
      cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
      if (frame_output) {
        try {
          frame_output->offer(bgr, info);
        } catch (const demo::OutputError& e) {
          throw cli::UsageError(cli::kOutputError, e.what());
        }
      }
      if (video_writer) video_writer->write(demo::annotated_frame(bgr, info));
    }
#endif
    ++index;
  }
  csv.close();
#if SIFTSERVO_HAVE_GRASP
  if (video_writer) video_writer->close();
#endif
  if (!csv) throw cli::UsageError(cli::kOutputError, csv_file.string() + ": writing failed");
  if (index == 0) throw cli::UsageError(cli::kBadInput, "--images: " + images + " gave no frames");
  std::cerr << "servo: " << index << " frame" << (index == 1 ? "" : "s") << " -> " << csv_file.string();
#if SIFTSERVO_HAVE_GRASP
  if (frame_output && every > 0) std::cerr << ", " << (fs::path(out) / "annotated").string();
  if (video_writer) std::cerr << ", " << video_file;
#endif
  if (without_features > 0) std::cerr << " (" << without_features << " without any feature)";
  std::cerr << "\n";
  return cli::kOk;
}

// --- siftservo teach --image: a reference model from photographs ----------------------------------

int run_teach_image(int argc, char** argv) {
  std::string image_file, camera_file, views_dir, poses_file, out, name;
  double z_ref = 0.0;
  CLI::App app(
      "Teach a reference model from photographs: the reference image (the camera at the pose the servo "
      "should reach) and, optionally, verification views with their poses; SIFT adapted to the image.",
      argv[0]);
  cli::configure(app, "siftservo",
                 "Outputs: DIR/NAME.model (docs/reference-model-format.md), for 'siftservo servo --model'.\n" +
                     cli::exit_status_text(true, false) + " 1: too few verified features.");
  app.add_option("--image", image_file, "the reference image")->required();
  app.add_option("--camera", camera_file,
                 "intrinsics: a YAML/JSON/XML file with fx, fy, cx, cy, or OpenCV's camera_matrix")
      ->required();
  app.add_option("--z-ref", z_ref, "distance from the camera to the object's face at the reference pose [m]")
      ->required()
      ->check(CLI::Range(0.01, 100.0));
  app.add_option("--views", views_dir, "folder of verification views (with --poses)");
  app.add_option("--poses", poses_file,
                 "one line per view: FILE x y z rx ry rz, the view camera in the reference camera frame (m, rad)");
  app.add_option("--out", out, "output folder")->required();
  app.add_option("--name", name, "model name (default: the image's file name without extension)");
  if (const auto status = cli::parse(app, argc, argv)) return *status;
  // A cli::UsageError goes to main(), which reports it with the command's name and status.
  cli::check_input_file(image_file, "--image");
  cli::check_input_file(camera_file, "--camera");
  if (views_dir.empty() != poses_file.empty()) throw cli::UsageError(cli::kBadInput, "--views and --poses go together");
  if (!poses_file.empty()) cli::check_input_file(poses_file, "--poses");
  cli::check_output_folder(out, "--out");
  // The model's name stays a file in --out (an absolute or '../' name would leave it).
  if (!app.count("--name")) name = fs::path(image_file).stem().string();
  cli::check_file_name(name, "--name");
  const cv::Mat reference = read_user_image(image_file, cv::IMREAD_GRAYSCALE, "--image");
  const servo::Intrinsics K = read_camera_file(camera_file, reference.cols, reference.rows);
  const std::vector<servo::VerificationImage> views = poses_file.empty()
                                                          ? std::vector<servo::VerificationImage>{}
                                                          : read_view_poses(views_dir, poses_file, reference.size());
  std::vector<servo::SiftTrial> trials;
  const servo::SiftAdaptation adaptation;
  servo::ReferenceModel model = servo::identify_features_adaptive(
      reference, cv::Mat(), K, z_ref, views, servo::SiftOptions{}, servo::IdentificationOptions{}, adaptation, &trials);
  const fs::path model_file = fs::path(out) / (name + ".model");
  if (model.features.size() == 0) {
    // Nothing to servo on: no model file is written (a model of 0 features would only be refused later).
    std::cout << "teach " << name << " failed: no feature was verified (" << model.report.candidates
              << " candidates; the image has no texture to match); no model written\n";
    return cli::kFailed;
  }
  try {
    model.save(model_file);
  } catch (const servo::ModelFileError& e) {
    throw cli::UsageError(cli::kOutputError, e.what());
  }
  const auto& r = model.report;
  std::cout << "teach " << name << ": " << r.candidates << " candidates -> " << r.after_ambiguity << " unambiguous -> "
            << r.after_verification << " verified in " << views.size() << " views; "
            << servo::describe_trials(trials, *model.sift, adaptation.target_features) << "; "
            << (views.empty() ? std::string("no views: structure unknown")
                              : std::string(model.planar ? "planar" : "not planar"))
            << " -> " << model_file.string() << "\n";
  if (model.features.size() < 8) {
    std::cout << "teach " << name << " failed: " << model.features.size()
              << " verified features, 8 needed; the image has too few stable features\n";
    return cli::kFailed;
  }
  return cli::kOk;
}

}  // namespace

int run_servo_command(int argc, char** argv) { return run_servo(argc, argv); }
int run_teach_image_command(int argc, char** argv) { return run_teach_image(argc, argv); }

}  // namespace siftservo::app
