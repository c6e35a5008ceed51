// The simulator half of the Python module: siftservo.Scenario (load with overrides, readable
// fields), siftservo.Episode (reset / step / servo_step / grasp over demo::Episode, with the
// scenario taught or its saved model reused when the episode is made) and the recorder behind
// Episode(record=DIR). The GIL is released while the episode renders, runs the physics and
// teaches; observations are copied into numpy arrays after.
#include <pybind11/functional.h>

#include <cstdlib>
#include <iostream>
#include <memory>
#include <numbers>
#include <opencv2/imgcodecs.hpp>

#include "convert.hpp"
#include "siftservo/demo/episode.hpp"
#include "siftservo/demo/outputs.hpp"
#include "siftservo/demo/recording.hpp"
#include "siftservo/demo/robot_setup.hpp"
#include "siftservo/demo/scenario.hpp"
#include "siftservo/demo/teach.hpp"
#include "siftservo/grasp/camera.hpp"
#include "siftservo/sim/data_dirs.hpp"
#include "siftservo/sim/renderer.hpp"

namespace py = pybind11;
namespace sv = siftservo::servo;
namespace dm = siftservo::demo;

namespace siftservo::python {

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

/// A BGR cv::Mat as an (H, W, 3) uint8 array (a copy).
py::array_t<std::uint8_t> image_to(const cv::Mat& m) {
  const cv::Mat c = m.isContinuous() ? m : m.clone();
  py::array_t<std::uint8_t> out({c.rows, c.cols, c.channels()});
  std::memcpy(out.mutable_data(), c.data, static_cast<std::size_t>(c.rows) * c.cols * c.channels());
  return out;
}

py::array_t<double> vector_to(const Eigen::VectorXd& v) {
  py::array_t<double> out(v.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) out.mutable_at(i) = v[i];
  return out;
}

/// X_RC (4, 4), the camera in the target's reference camera frame, from the task error.
py::object reference_pose_to(const sv::TaskError& e) {
  const Eigen::Isometry3d X = sv::pose_from_task(1e-3 * e.x_mm, 1e-3 * e.y_mm, 1e-3 * e.z_mm, e.alpha_deg / kDeg,
                                                 e.beta_deg / kDeg, e.gamma_deg / kDeg);
  return py::cast(Eigen::Matrix4d(X.matrix()));
}

std::vector<dm::Override> overrides_from(const py::object& overrides) {
  std::vector<dm::Override> out;
  if (overrides.is_none()) return out;
  if (!py::isinstance<py::dict>(overrides))
    throw py::type_error("overrides must be a dict of dotted key paths to values, e.g. {'episode.robot': 'arm6'}");
  const py::object dumps = py::module_::import("json").attr("dumps");
  for (const auto& [key, value] : overrides.cast<py::dict>()) {
    if (!py::isinstance<py::str>(key)) throw py::type_error("overrides: every key must be a str (a dotted key path)");
    // A str is YAML text as it would stand in the file; anything else is written as JSON (YAML).
    const std::string text = py::isinstance<py::str>(value)
                                 ? value.cast<std::string>()
                                 : dumps(py::reinterpret_borrow<py::object>(value)).cast<std::string>();
    out.push_back({key.cast<std::string>(), text});
  }
  return out;
}

dm::Scenario load(const std::filesystem::path& file, const py::object& overrides) {
  const std::vector<dm::Override> o = overrides_from(overrides);
  try {
    return dm::load_scenario(file, o);
  } catch (const dm::ScenarioError& e) {
    throw py::value_error(e.what());
  }
}

py::dict outcome_to(const dm::TargetOutcome& t) {
  py::dict d;
  d["name"] = t.name;
  d["converged"] = t.converged;
  d["iterations"] = t.iterations;
  d["grasped"] = t.grasped;
  d["lift_height_m"] = t.lift_height_m;
  d["final_task_error"] = task_error_to(t.final_task_error);
  d["min_features_used"] = t.min_features_used;
  d["reference_features"] = t.reference_features;
  d["failure"] = t.failure;
  return d;
}

py::dict drawn_to(const std::vector<std::pair<std::string, double>>& drawn) {
  py::dict d;
  for (const auto& [key, value] : drawn) d[py::str(key)] = value;
  return d;
}

/// The default folder of taught models: $SIFTSERVO_MODEL_CACHE, else $XDG_CACHE_HOME/siftservo/models
/// (~/.cache/siftservo/models), one folder per scenario name.
std::filesystem::path default_model_dir(const dm::Scenario& s) {
  std::filesystem::path base;
  if (const char* env = std::getenv("SIFTSERVO_MODEL_CACHE"); env != nullptr && *env != '\0') {
    base = env;
  } else if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg != nullptr && *xdg != '\0') {
    base = std::filesystem::path(xdg) / "siftservo" / "models";
  } else if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0') {
    base = std::filesystem::path(home) / ".cache" / "siftservo" / "models";
  } else {
    base = std::filesystem::temp_directory_path() / "siftservo-models";
  }
  return base / s.name;
}

/// The Python episode: its renderer, the demonstrator's Episode and an optional recorder.
class PyEpisode {
 public:
  PyEpisode(dm::Scenario scenario, const std::string& robot, const std::string& controller,
            const std::optional<std::filesystem::path>& model_dir, bool reteach, bool verbose,
            const std::optional<std::filesystem::path>& record, bool observer_image, const std::string& action) {
    if (action != "twist" && action != "joints")
      throw py::value_error("action: expected 'twist' (a camera twist) or 'joints' (an arm's joint velocities), got '" +
                            action + "'");
    joint_actions_ = action == "joints";
    if (!robot.empty()) {
      try {
        dm::use_robot(scenario, robot);
      } catch (const dm::ScenarioError& e) {
        throw py::value_error(e.what());
      }
    }
    dm::EpisodeOptions options;
    if (!controller.empty()) {
      const auto kind = sv::parse_controller(controller);
      if (!kind)
        throw py::value_error("controller: expected staged, jacobian, decoupled, weighted or point, got '" +
                              controller + "'");
      options.controller = *kind;
    }
    // Refused as the command line refuses them: a pose the arm cannot reach, a target out of view
    // at the start for a law that cannot search.
    if (const dm::StartCheck check = dm::check_start(scenario, options.controller.value_or(scenario.controller.kind));
        !check.error.empty())
      throw py::value_error(check.error);
    observer_image_ = observer_image;
    intrinsics_ = grasp::servo_intrinsics(scenario.scene.camera);
    if (joint_actions_) {
      if (!scenario.robot.is_arm() || !scenario.robot.description)
        throw py::value_error("action='joints' needs an arm: " + scenario.file.string() +
                              " has episode.robot: floating (pass robot='arm6' or 'katana5')");
      joints_ = scenario.robot.description->dofs();
    }
    const std::filesystem::path dir = model_dir.value_or(default_model_dir(scenario));
    std::vector<dm::TaughtTarget> taught;
    {
      py::gil_scoped_release release;
      renderer_ = std::make_unique<sim::EglRenderer>();
      taught = dm::teach_scenario(scenario, *renderer_, dir, !reteach, verbose ? &std::cout : nullptr);
    }
    for (const auto& t : taught) {
      models_.push_back(t.model_file);
      z_ref_.push_back(t.model.z_ref);
    }
    if (record) {
      recorder_ = std::make_unique<dm::Recorder>(*record);
      dm::Recorder* r = recorder_.get();
      options.step_sink = [r](const dm::StepSample& s) { r->add(s); };
    }
    episode_ = std::make_unique<dm::Episode>(std::move(scenario), std::move(taught), *renderer_, std::move(options));
  }

  ~PyEpisode() {
    try {
      end_recording();
    } catch (...) {  // NOLINT(bugprone-empty-catch): a destructor does not throw; close() reports
    }
  }
  PyEpisode(const PyEpisode&) = delete;
  PyEpisode& operator=(const PyEpisode&) = delete;

  py::tuple reset(const std::optional<std::int64_t>& seed) {
    if (seed && *seed < 0) throw py::value_error("seed must not be negative, got " + std::to_string(*seed));
    end_recording();
    dm::Observation obs;
    {
      py::gil_scoped_release release;
      obs = episode_->reset(seed ? std::optional<std::uint64_t>(static_cast<std::uint64_t>(*seed)) : std::nullopt);
    }
    if (recorder_) {
      recorder_->begin(episode_->scenario(), episode_->seed(), episode_->randomized());
      recording_ = true;
    }
    py::dict info;
    info["seed"] = episode_->seed();
    info["randomized"] = drawn_to(episode_->randomized());
    info["target"] = episode_->scenario().targets.empty() ? std::string() : current_target();
    info["task_error"] = task_error_to(current_task());
    info["X_RC"] = reference_pose_to(current_task());
    return py::make_tuple(observation(obs), info);
  }

  py::tuple step(const py::object& action) {
    if (joint_actions_) {
      const py::array a = py::array::ensure(action);
      if (!a || (a.dtype().kind() != 'f' && a.dtype().kind() != 'i'))
        throw py::type_error("action must hold the arm's joint velocities (numbers, rad/s)");
      if (a.ndim() != 1 || a.size() != joints_)
        throw py::value_error("action must hold " + std::to_string(joints_) + " joint velocities (rad/s), got shape " +
                              shape_of(a));
      const auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
      Eigen::VectorXd qdot(joints_);
      for (int i = 0; i < joints_; ++i) qdot[i] = d.data()[i];
      if (!qdot.allFinite()) throw py::value_error("action must be finite (joint velocities in rad/s), got NaN or inf");
      dm::Transition t;
      {
        py::gil_scoped_release release;
        t = guarded([&] { return episode_->step_joints(qdot); });
      }
      return transition(t);
    }
    const sv::Vector6d twist = vector6_from(action, "action");
    if (!twist.allFinite())
      throw py::value_error("action must be finite (a camera twist in m/s and rad/s), got NaN or inf");
    dm::Transition t;
    {
      py::gil_scoped_release release;
      t = guarded([&] { return episode_->step(twist); });
    }
    return transition(t);
  }

  py::tuple servo_step() {
    dm::Transition t;
    {
      py::gil_scoped_release release;
      t = guarded([&] { return episode_->servo_step(); });
    }
    return transition(t);
  }

  py::dict grasp() {
    dm::TargetOutcome out;
    {
      py::gil_scoped_release release;
      out = guarded([&] { return episode_->grasp(); });
    }
    if (episode_->done()) end_recording();
    return outcome_to(out);
  }

  py::array_t<std::uint8_t> render(const std::string& camera, const py::object& size) {
    if (camera == "wrist") return image_to(guarded([&] { return episode_->observe(); }).image);
    if (camera != "observer") throw py::value_error("camera must be 'wrist' or 'observer', got '" + camera + "'");
    cv::Size s{dm::kVideoPanelWidth, dm::kVideoPanelHeight};
    if (!size.is_none()) {
      const auto wh = size.cast<std::pair<int, int>>();
      if (wh.first < 16 || wh.second < 16 || wh.first > 4096 || wh.second > 4096)
        throw py::value_error("size must be (width, height) within 16..4096 px");
      s = cv::Size(wh.first, wh.second);
    }
    cv::Mat image;
    {
      py::gil_scoped_release release;
      image = guarded([&] { return episode_->render_observer(s); });
    }
    return image_to(image);
  }

  py::dict result() const {
    const dm::EpisodeResult& r = episode_->result();
    py::dict d;
    d["success"] = r.success;
    d["controller"] = r.controller;
    d["robot"] = r.robot;
    py::list targets;
    for (const auto& t : r.targets) targets.append(outcome_to(t));
    d["targets"] = targets;
    d["steps"] = r.log.size();
    d["randomized"] = drawn_to(r.randomized);
    return d;
  }

  void close() { end_recording(); }

  [[nodiscard]] bool done() const { return episode_->done(); }
  [[nodiscard]] int action_size() const { return joint_actions_ ? joints_ : 6; }
  [[nodiscard]] const dm::Scenario& scenario() const { return episode_->scenario(); }
  [[nodiscard]] const std::vector<std::filesystem::path>& models() const { return models_; }
  [[nodiscard]] Eigen::Matrix3d camera_matrix() const { return intrinsics_.matrix(); }
  [[nodiscard]] double reference_depth() const {
    const std::size_t i = std::min(episode_->target_index(), z_ref_.size() - 1);
    return z_ref_[i];
  }
  [[nodiscard]] std::optional<std::filesystem::path> recording_dir() const {
    if (!recorder_) return std::nullopt;
    return recorder_->dir();
  }

 private:
  template <class F>
  static auto guarded(F&& f) -> decltype(f()) {
    try {
      return f();
    } catch (const dm::EpisodeError& e) {
      throw std::runtime_error(e.what());
    }
  }

  std::string current_target() const {
    const auto& targets = episode_->scenario().targets;
    return targets[std::min(episode_->target_index(), targets.size() - 1)].name;
  }
  sv::TaskError current_task() const { return episode_->task_error(); }

  void end_recording() {
    if (recorder_ && recording_) {
      recorder_->end(episode_->result());
      recording_ = false;
    }
  }

  py::dict observation(const dm::Observation& o) {
    py::dict d;
    d["image"] = image_to(o.image);
    d["X_WC"] = py::cast(Eigen::Matrix4d(pose_to(o.X_WC)));
    d["joints"] = vector_to(o.joints);
    d["gripper_opening"] = o.gripper_opening;
    d["time"] = o.time;
    if (observer_image_) {
      cv::Mat image;
      {
        py::gil_scoped_release release;
        image = episode_->render_observer({dm::kVideoPanelWidth, dm::kVideoPanelHeight});
      }
      d["observer"] = image_to(image);
    }
    return d;
  }

  py::dict pipeline_to(const dm::StepInfo& i) const {
    const sv::ServoOutput& p = i.pipeline;
    const sv::Diagnostics& d = p.control.diagnostics;
    py::dict out;
    out["twist"] = vector_to(p.control.twist.value);
    out["velocity"] = vector_to(p.control.twist.value / episode_->scenario().control.period);
    out["detected"] = p.current.size();
    out["matched"] = p.matched.matches.size();
    out["used"] = d.used;
    out["residual_mm"] = 1e3 * i.residual.translation;
    out["residual_deg"] = i.residual.rotation * kDeg;
    out["confident"] = i.residual.confident;
    out["doubt"] = i.residual.doubt;
    out["features_ok"] = i.features_ok;
    out["phase"] = sv::to_string(d.phase);
    out["status"] = d.status_text();
    out["view"] = p.driving.view;
    out["sift_frame"] = p.sift_frame;
    add_perception(out, p);
    out["axis_error"] = vector_to(d.axis_error);
    // The matches, and their pixels: current (u, v) and reference (u_ref, v_ref), image pixels.
    out["matches"] = matches_to(p.matched.matches);
    py::array_t<double> points({static_cast<py::ssize_t>(p.matched.matches.size()), static_cast<py::ssize_t>(4)});
    const std::vector<sv::Keypoint>& ref = episode_reference();
    for (std::size_t k = 0; k < p.matched.matches.size(); ++k) {
      const sv::Match& m = p.matched.matches[k];
      const sv::Keypoint& c = p.current.keypoints[static_cast<std::size_t>(m.current)];
      const sv::Keypoint& r = ref[static_cast<std::size_t>(m.reference)];
      const auto row = static_cast<py::ssize_t>(k);
      points.mutable_at(row, 0) = c.u + intrinsics_.cx;
      points.mutable_at(row, 1) = c.v + intrinsics_.cy;
      points.mutable_at(row, 2) = r.u + intrinsics_.cx;
      points.mutable_at(row, 3) = r.v + intrinsics_.cy;
    }
    out["points"] = points;
    return out;
  }

  const std::vector<sv::Keypoint>& episode_reference() const { return episode_->reference_features(); }

  py::tuple transition(const dm::Transition& t) {
    py::dict info;
    info["target"] = t.info.target;
    info["target_index"] = t.info.target_index;
    info["step"] = t.info.step;
    info["state"] = grasp::to_string(t.info.state);
    info["task_error"] = task_error_to(t.info.task);
    info["X_RC"] = reference_pose_to(t.info.task);
    info["time"] = t.observation.time;
    info["converged"] = t.info.converged;
    info["outcome"] = t.info.outcome ? py::object(outcome_to(*t.info.outcome)) : py::object(py::none());
    info["fault"] = t.info.fault;
    info["status"] = t.info.record.status;
    info["pipeline"] = t.info.pipeline.current.size() > 0 || t.info.pipeline.matched.matches.size() > 0 ||
                               t.info.state == grasp::State::kServo
                           ? py::object(pipeline_to(t.info))
                           : py::object(py::none());
    py::tuple out = py::make_tuple(observation(t.observation), t.reward, t.terminated, t.truncated, info);
    if (t.terminated || t.truncated) end_recording();
    return out;
  }

  std::unique_ptr<sim::EglRenderer> renderer_;
  std::unique_ptr<dm::Episode> episode_;
  std::unique_ptr<dm::Recorder> recorder_;
  bool recording_ = false;
  bool joint_actions_ = false;
  int joints_ = 0;
  bool observer_image_ = false;
  sv::Intrinsics intrinsics_;
  std::vector<std::filesystem::path> models_;
  std::vector<double> z_ref_;
};

}  // namespace

void bind_episode(py::module_& m) {
  m.def(
      "asset_dir", [] { return sim::default_asset_dir(); },
      "The generated assets' folder the scenes' `asset: NAME` entries are read from ($SIFTSERVO_ASSET_DIR, else\n"
      "PREFIX/share/siftservo/assets of the installed module, else the build tree's).");
  m.def(
      "scenario_dir",
      [] {
        sim::DataDirSearch search;
        if (const char* env = std::getenv("SIFTSERVO_SCENARIO_DIR"); env != nullptr) search.environment = env;
        search.module = sim::this_module();
        search.installed = SIFTSERVO_INSTALL_SCENARIO_DIR;
        search.build = SIFTSERVO_SOURCE_SCENARIO_DIR;
        search.subfolder = "scenarios";
        search.marker = "paper_experiment.yaml";
        return sim::find_data_dir(search);
      },
      "The committed scenarios' folder: $SIFTSERVO_SCENARIO_DIR, else PREFIX/share/siftservo/scenarios of the\n"
      "installed module, else the source tree's scenarios/ (e.g. siftservo.scenario_dir() / 'paper_experiment.yaml').");
  m.def(
      "_read_image",
      [](const std::filesystem::path& file) {
        const cv::Mat image = dm::read_user_image(file, cv::IMREAD_COLOR, "recorded frame");
        return image_to(image);
      },
      py::arg("file"), "A recorded frame (PNG) as an (H, W, 3) uint8 BGR array (load_recording's reader).");

  py::class_<dm::Scenario>(m, "Scenario",
                           "A grasp scenario (scenarios/README.md): the scene, the targets in order, the start, the "
                           "controller,\nthe control timing, teaching, the sequencer, the robot. Read-only fields; "
                           "change a key with\nScenario.load(path, overrides={'episode.controller.kind': 'staged'}).")
      .def_static(
          "load", &load, py::arg("path"), py::arg("overrides") = py::none(),
          "Reads and validates a scenario file. overrides: {dotted key path: value} applied to the file first\n"
          "(a str is YAML text, other values are written as JSON); errors (ValueError) name the file and the key.")
      .def_property_readonly("file", [](const dm::Scenario& s) { return s.file; })
      .def_property_readonly("name", [](const dm::Scenario& s) { return s.name; })
      .def_property_readonly("seed", [](const dm::Scenario& s) { return s.scene.seed; })
      .def_property_readonly("targets",
                             [](const dm::Scenario& s) {
                               std::vector<std::string> names;
                               for (const auto& t : s.targets) names.push_back(t.name);
                               return names;
                             })
      .def_property_readonly("distractors", [](const dm::Scenario& s) { return s.distractors; })
      .def_property_readonly("objects",
                             [](const dm::Scenario& s) {
                               std::vector<std::string> names;
                               for (const auto& o : s.scene.world.objects) names.push_back(o.name);
                               return names;
                             })
      .def_property_readonly("controller",
                             [](const dm::Scenario& s) { return std::string(sv::controller_name(s.controller.kind)); })
      .def_property_readonly("robot", [](const dm::Scenario& s) { return s.robot.model; })
      .def_property_readonly("camera",
                             [](const dm::Scenario& s) {
                               py::dict d;
                               d["width"] = s.scene.camera.width;
                               d["height"] = s.scene.camera.height;
                               d["fx"] = s.scene.camera.fx;
                               d["fy"] = s.scene.camera.fy;
                               d["cx"] = s.scene.camera.cx;
                               d["cy"] = s.scene.camera.cy;
                               return d;
                             })
      .def_property_readonly("control",
                             [](const dm::Scenario& s) {
                               py::dict d;
                               d["mode"] =
                                   s.control.mode == dm::ControlMode::kContinuous ? "continuous" : "look_then_move";
                               d["period"] = s.control.period;
                               d["latency"] = s.control.latency;
                               d["max_steps"] = s.control.max_steps;
                               d["min_features"] = s.control.min_features;
                               return d;
                             })
      .def_property_readonly(
          "tolerance",
          [](const dm::Scenario& s) {
            return py::make_tuple(1e3 * s.sequencer.options.translation_tolerance,
                                  s.sequencer.options.rotation_tolerance * kDeg);
          },
          "The sequencer's stop (mm, deg) on the servo's residual.")
      .def_property_readonly(
          "randomized", [](const dm::Scenario& s) { return s.randomize.has_value(); },
          "Whether the scenario has an episode.randomize section.")
      .def("__repr__", [](const dm::Scenario& s) {
        return "Scenario('" + s.file.string() + "', " + std::to_string(s.targets.size()) + " target(s))";
      });

  py::class_<PyEpisode>(
      m, "Episode",
      "A grasp episode in the simulator, stepped from Python in Gymnasium's shape.\n\n"
      "Episode(scenario, robot=None, controller=None, overrides=None, model_dir=None, reteach=False,\n"
      "        verbose=False, record=None, observer_image=False, action='twist')\n"
      "  scenario: a path or a Scenario; robot: katana5, arm6 or floating instead of the scenario's;\n"
      "  controller: the built-in law of servo_step() (staged, jacobian, decoupled, weighted, point);\n"
      "  overrides: {dotted key: value} as for Scenario.load; model_dir: where taught models are kept\n"
      "  (default $SIFTSERVO_MODEL_CACHE or ~/.cache/siftservo/models/NAME; a model taught from the\n"
      "  same scene is reused, as `siftservo run` does); record: a folder that receives every\n"
      "  episode (load_recording reads it); observer_image: add the outside view to each observation;\n"
      "  action: 'twist' (a camera twist, below) or 'joints' (an arm's joint velocities [rad/s], as many\n"
      "  as its joints: the camera twist they make at the current joints, resolved back by the arm).\n"
      "  Teaching runs when the episode is made.\n\n"
      "reset(seed=None) -> (obs, info): a fresh world, the scene settled, the gripper at the first target's\n"
      "  start; the same seed gives the same world (episode.randomize drawn from it); no seed: the scenario's\n"
      "  own on the first reset, then a new one.\n"
      "step(action) -> (obs, reward, terminated, truncated, info): action = camera twist (6,) in the camera\n"
      "  frame, m/s and rad/s, held for one control period after the scenario's latency, through the\n"
      "  gripper's speed and acceleration limits (on an arm: its joint mapping, limits and faults).\n"
      "servo_step(): the same with the built-in pipeline's twist for the current frame; info['converged']\n"
      "  once the sequencer's decision holds (then call grasp()).\n"
      "grasp() -> outcome: approach, close, lift, verify and place from the current pose, then the next\n"
      "  target's start.\n\n"
      "obs: image (H, W, 3) uint8 BGR (the servo's frame, with the scenario's noise), X_WC (4, 4), joints (n,)\n"
      "  [rad] (empty without an arm), gripper_opening [m], time [s] (and observer (H, W, 3) on request).\n"
      "info: target, target_index, step, state, task_error (6,) [mm, deg] and X_RC (4, 4) (ground truth: the\n"
      "  camera in the target's reference camera frame, carried with the object), pipeline (the built-in pipeline on "
      "obs's frame: twist per period,\n"
      "  velocity, detected, matched, used, residual_mm, residual_deg, confident, doubt, phase, status,\n"
      "  matches (M, 2), points (M, 4): u, v, u_ref, v_ref in pixels), converged, outcome (a target that\n"
      "  ended without a grasp), fault, status, time.\n"
      "reward = -(|task translation| [mm] + |task rotation| [deg]); terminated: every target finished or the\n"
      "  arm stopped on a fault; truncated: the last target reached episode.control.max_steps.\n"
      "Errors: ValueError for a bad action (shape, NaN) naming the argument; RuntimeError for a step after\n"
      "  the end or after a fault, with the fault.")
      .def(py::init([](const py::object& scenario, const std::optional<std::string>& robot,
                       const std::optional<std::string>& controller, const py::object& overrides,
                       const std::optional<std::filesystem::path>& model_dir, bool reteach, bool verbose,
                       const std::optional<std::filesystem::path>& record, bool observer_image,
                       const std::string& action) {
             dm::Scenario s;
             if (py::isinstance<dm::Scenario>(scenario)) {
               if (!overrides.is_none())
                 throw py::value_error("overrides: pass them to Scenario.load (this Scenario is already read)");
               s = scenario.cast<dm::Scenario>();
             } else {
               s = load(scenario.cast<std::filesystem::path>(), overrides);
             }
             return std::make_unique<PyEpisode>(std::move(s), robot.value_or(""), controller.value_or(""), model_dir,
                                                reteach, verbose, record, observer_image, action);
           }),
           py::arg("scenario"), py::arg("robot") = py::none(), py::arg("controller") = py::none(),
           py::arg("overrides") = py::none(), py::arg("model_dir") = py::none(), py::arg("reteach") = false,
           py::arg("verbose") = false, py::arg("record") = py::none(), py::arg("observer_image") = false,
           py::arg("action") = "twist")
      .def("reset", &PyEpisode::reset, py::arg("seed") = py::none())
      .def("step", &PyEpisode::step, py::arg("action"))
      .def("servo_step", &PyEpisode::servo_step)
      .def("grasp", &PyEpisode::grasp)
      .def("render", &PyEpisode::render, py::arg("camera") = "observer", py::arg("size") = py::none(),
           "camera: 'observer' (the outside view, size (width, height)) or 'wrist' (the servo's frame now).")
      .def("result", &PyEpisode::result, "The outcomes so far: success, controller, robot, targets, steps, randomized.")
      .def("close", &PyEpisode::close, "Ends the recording of the current episode (also at the next reset).")
      .def_property_readonly("done", &PyEpisode::done)
      .def_property_readonly("action_size", &PyEpisode::action_size,
                             "6 (a camera twist) or the arm's joint count (action='joints').")
      .def_property_readonly("scenario", &PyEpisode::scenario, "The scenario as the last reset made it.")
      .def_property_readonly("models", &PyEpisode::models, "The taught models' files, in target order.")
      .def_property_readonly("camera_matrix", &PyEpisode::camera_matrix, "3x3 K of the servo camera.")
      .def_property_readonly("reference_depth", &PyEpisode::reference_depth,
                             "[m] the current target's z_ref: camera to its top face at the reference pose.")
      .def_property_readonly("recording", &PyEpisode::recording_dir);
}

}  // namespace siftservo::python
