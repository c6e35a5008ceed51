// The control half of the Python module: step diagnostics, the controllers, the pipeline
// (VisualServo), the moments, the interaction matrices and the task-space helpers.
#include "convert.hpp"

namespace siftservo::python {

void bind_control(py::module_& m) {
  py::class_<sv::Diagnostics>(m, "Diagnostics", "What one controller step used and found.")
      .def_readonly("matched", &sv::Diagnostics::matched, "matches handed in")
      .def_readonly("used", &sv::Diagnostics::used, "features used after the budget and validity checks")
      .def_readonly("invalid", &sv::Diagnostics::invalid, "matches dropped for NaN/inf values or bad indices")
      .def_property_readonly(
          "feature_error", [](const sv::Diagnostics& d) { return Eigen::VectorXd(d.feature_error); },
          "error of the feature driving each axis")
      .def_property_readonly(
          "axis_error", [](const sv::Diagnostics& d) { return Eigen::VectorXd(d.axis_error); },
          "linearised estimate of the camera's displacement from the reference pose per axis (m and\n"
          "rad, camera frame); zero on axes without a valid feature")
      .def_readonly("axis_controlled", &sv::Diagnostics::axis_controlled,
                    "axis had a valid feature (and is not masked)")
      .def_readonly("reason", &sv::Diagnostics::reason, "why an axis is not controlled")
      .def_readonly("condition_number", &sv::Diagnostics::condition_number)
      .def_readonly("depth_estimate", &sv::Diagnostics::depth_estimate, "[m] eq 9")
      .def_readonly("normalised_error", &sv::Diagnostics::normalised_error)
      .def_readonly("point_error_rms", &sv::Diagnostics::point_error_rms, "[px] rms of (u - u^, v - v^)")
      .def_property_readonly("status", &sv::Diagnostics::status_text,
                             "'ok', 'hold: ...' when the twist is zero, 'search: ...'")
      .def_property_readonly("holds", &sv::Diagnostics::holds, "the twist is zero: hold_reason and message say why")
      .def_property_readonly(
          "hold_reason", [](const sv::Diagnostics& d) { return std::string(sv::to_string(d.hold_reason)); },
          "why it holds ('no matches', 'too few verified matches', ...); 'none' when it does not")
      .def_readonly("message", &sv::Diagnostics::message, "the hold's or the search's message (empty when ok)")
      .def_property_readonly(
          "phase", [](const sv::Diagnostics& d) { return std::string(sv::to_string(d.phase)); },
          "staged: 'search', 'coarse', 'fine' or 'hold'; else empty")
      .def_readonly("pose_valid", &sv::Diagnostics::pose_valid)
      .def_readonly("pose_rms_px", &sv::Diagnostics::pose_rms_px)
      .def_property_readonly(
          "confident", [](const sv::Diagnostics& d) { return d.confidence.high; },
          "the used features can support the residual estimate (do not stop on a low one)")
      .def_property_readonly("confidence_reason", [](const sv::Diagnostics& d) { return d.confidence.reason; })
      .def_property_readonly(
          "confidence_sigma", [](const sv::Diagnostics& d) { return Eigen::VectorXd(d.confidence.sigma); },
          "standard deviation of the displacement estimate per axis (m, rad)")
      .def("__repr__", [](const sv::Diagnostics& d) {
        return "Diagnostics(status='" + d.status_text() + "', phase='" + sv::to_string(d.phase) +
               "', used=" + std::to_string(d.used) + ")";
      });

  py::class_<sv::Controller>(
      m, "Controller",
      "Visual servo controller over a matched subset of SIFT features. Each step maps the current frame's\n"
      "matched keypoints to a camera twist in the camera frame, plus diagnostics. Kinds: 'jacobian' (exact\n"
      "inverse Jacobian, eq 13), 'decoupled' (one feature per degree of freedom), 'weighted' (decoupled with\n"
      "the weighted centroid, eq 15-18), 'point' (classical IBVS) and 'staged' (the default: search, coarse\n"
      "pose-based servoing, then the moment controller near the reference).")
      .def(py::init([](const sv::ReferenceModel& model, const std::string& kind, const py::object& gains,
                       const py::object& saturation) {
             return sv::make_controller(
                 model, controller_options(kind, gains, saturation, model.intrinsics.width, model.intrinsics.height));
           }),
           py::arg("model"), py::arg("kind") = "staged", py::arg("gains") = py::none(),
           py::arg("saturation") = py::none(),
           "A controller for a taught model (its face plane and depths), as `siftservo servo` builds it.\n"
           "gains: 6 per-axis gains (share of each error removed per step; default 0.25); saturation: 6\n"
           "per-axis limits of the twist (m and rad per step; default 0.01 m, 0.08 rad; <= 0 disables).")
      .def(py::init([](const py::object& reference, double z_ref, double focal, const std::string& kind,
                       const py::object& gains, const py::object& saturation, int image_width, int image_height) {
             if (!(z_ref > 0.0) || !std::isfinite(z_ref)) throw py::value_error("z_ref must be finite and > 0");
             if (!(focal > 0.0) || !std::isfinite(focal)) throw py::value_error("focal must be finite and > 0");
             return std::make_unique<sv::Controller>(
                 controller_options(kind, gains, saturation, image_width, image_height),
                 keypoints_from(reference, "reference"), z_ref, focal);
           }),
           py::arg("reference"), py::arg("z_ref"), py::arg("focal"), py::arg("kind") = "staged",
           py::arg("gains") = py::none(), py::arg("saturation") = py::none(), py::arg("image_width") = 0,
           py::arg("image_height") = 0,
           "A controller for reference keypoints ((N, 4) float array; your own tracker's features), the\n"
           "reference depth z_ref [m] and the focal length [px]; image size for the staged controller\n"
           "(0: 320 x 240).")
      .def(
          "step",
          [](sv::Controller& c, const sv::MatchResult& matched, const py::object& current) {
            return step_result(c.step(sv::MatchSet{matched.matches, matched.report.geometry_applied},
                                      keypoints_of(current, "current")));
          },
          py::arg("matched"), py::arg("current"),
          "One control step for a Matcher's result and the current frame's features (KeypointSet or (N, 4)\n"
          "array). Returns (twist, diagnostics): twist a (6,) array (T_x, T_y, T_z, omega_x, omega_y,\n"
          "omega_z). Never raises for degenerate input: too few matches give zero twist on the axes that\n"
          "cannot be controlled.")
      .def(
          "step",
          [](sv::Controller& c, const py::object& matches, const py::object& current, bool verified) {
            const std::vector<sv::Match> m = matches_from(matches, "matches");
            return step_result(c.step(sv::MatchSet{m, verified}, keypoints_of(current, "current")));
          },
          py::arg("matches"), py::arg("current"), py::arg("verified") = true,
          "The same with matches as an (M, 2) integer array (reference index, current index per row);\n"
          "verified: the matches passed a geometric check (the staged controller never moves otherwise).")
      .def("reset", &sv::Controller::reset, "Forgets the state of earlier steps (staged phases, windows).")
      .def_property_readonly(
          "kind", [](const sv::Controller& c) { return std::string(sv::controller_name(c.options().kind)); });

  py::class_<sv::VisualServo>(
      m, "VisualServo",
      "The whole pipeline for a taught model, as the demonstrator and `siftservo servo` run it: SIFT with the\n"
      "model's settings (or the fast pipeline: SIFT every few frames, tracked features between), matching with\n"
      "the model's geometric check, the view selector over the model's additional views, and the control law\n"
      "with the model's face plane and depths. step(image) per frame.")
      .def(py::init([](const sv::ReferenceModel& model, const std::string& kind, const py::object& gains,
                       const py::object& saturation, bool tracking) {
             sv::VisualServoOptions o;
             o.controller =
                 controller_options(kind, gains, saturation, model.intrinsics.width, model.intrinsics.height);
             if (tracking) o.tracking = sv::TrackerOptions{};
             return std::make_unique<sv::VisualServo>(std::make_shared<const sv::ReferenceModel>(model), o);
           }),
           py::arg("model"), py::arg("kind") = "staged", py::arg("gains") = py::none(),
           py::arg("saturation") = py::none(), py::arg("tracking") = false,
           "kind, gains, saturation as for Controller; tracking: the fast pipeline (FeatureTracker's defaults).")
      .def(
          "step",
          [](sv::VisualServo& self, const py::object& image) {
            const ImageView view = image_from(image, "image");
            const sv::ServoOutput out = self.step(view.mat);
            py::dict info;
            info["detected"] = out.current.size();
            info["matched"] = out.matched.matches.size();
            info["verified"] = out.driving.result.report.geometry_applied;
            info["view"] = out.driving.view;
            info["sift_frame"] = out.sift_frame;
            add_perception(info, out);
            py::tuple twist_diagnostics = step_result(out.control);
            return py::make_tuple(twist_diagnostics[0], twist_diagnostics[1], info);
          },
          py::arg("image"),
          "One frame (uint8 gray, BGR or BGRA, the model's camera size) -> (twist, diagnostics, info): twist a (6,)\n"
          "array (camera frame, m and rad per control period); info: detected, matched, verified, view, sift_frame,\n"
          "perception ('sift' or 'edges'; for edges also edges_ok, edges_inliers, edges_samples, edges_reason).")
      .def("reset", &sv::VisualServo::reset, "Forgets the law's state, the tracked features and the active view.");

  py::class_<sv::Moments>(m, "Moments", "The paper's moments of one matched subset, with the error of each feature.")
      .def_readonly("n", &sv::Moments::n, "features in the subset (after dropping invalid ones)")
      .def_readonly("invalid", &sv::Moments::invalid, "pairs dropped for NaN/inf/non-positive scale")
      .def_readonly("delta_gamma", &sv::Moments::delta_gamma, "[rad] eq 4: circular mean of phi^_i - phi_i")
      .def_readonly("depth_estimate", &sv::Moments::depth_estimate,
                    "[m] eq 9: z = z^ mean(sigma^_i / sigma_i); 0 if unknown")
      .def_property_readonly(
          "current", [](const sv::Moments& mo) { return side_dict(mo.current); },
          "current side (derotated): f_x, f_y, f_z_sigma, f_z_d, f_alpha, f_beta, f_gamma")
      .def_property_readonly(
          "reference", [](const sv::Moments& mo) { return side_dict(mo.reference); }, "reference side")
      .def_property_readonly(
          "error",
          [](const sv::Moments& mo) {
            py::dict d;
            for (int i = 0; i < sv::kFeatureCount; ++i)
              d[sv::feature_name(static_cast<sv::Feature>(i))] = mo.error[static_cast<std::size_t>(i)];
            return d;
          },
          "e = f - f^ for each feature (e_gamma = -delta_gamma), by name")
      .def_property_readonly(
          "valid",
          [](const sv::Moments& mo) {
            py::dict d;
            for (int i = 0; i < sv::kFeatureCount; ++i)
              d[sv::feature_name(static_cast<sv::Feature>(i))] = bool(mo.valid[static_cast<std::size_t>(i)]);
            return d;
          },
          "whether each feature could be formed, by name")
      .def_property_readonly(
          "reason",
          [](const sv::Moments& mo) {
            py::dict d;
            for (int i = 0; i < sv::kFeatureCount; ++i)
              if (!mo.valid[static_cast<std::size_t>(i)])
                d[sv::feature_name(static_cast<sv::Feature>(i))] = mo.reason[static_cast<std::size_t>(i)];
            return d;
          },
          "why a feature could not be formed, by name");

  m.def(
      "moments",
      [](const py::object& reference, const py::object& current, const py::object& matches, double z_ref) {
        const auto ref = keypoints_of(reference, "reference");
        const auto cur = keypoints_of(current, "current");
        if (matches.is_none()) {
          if (ref.size() != cur.size())
            throw py::value_error("reference and current have " + std::to_string(ref.size()) + " and " +
                                  std::to_string(cur.size()) + " rows; without matches they must be aligned");
          return sv::compute_moments_aligned(ref, cur, z_ref);
        }
        return sv::compute_moments(ref, cur, matches_from(matches, "matches"), z_ref);
      },
      py::arg("reference"), py::arg("current"), py::arg("matches") = py::none(), py::arg("z_ref") = 0.0,
      "The moments of the subset named by `matches` ((M, 2) integer array: reference index, current index;\n"
      "None: reference[i] corresponds to current[i]). reference, current: KeypointSet or (N, 4) arrays.\n"
      "z_ref: reference depth [m] for eq 9 (<= 0: depth_estimate stays 0). Matches that index out of range or\n"
      "carry non-finite values are dropped and counted.");

  m.def(
      "interaction_rows",
      [](const sv::Moments& mo, double depth, double focal) {
        const auto rows =
            sv::interaction_rows(mo, sv::DepthModel::uniform(static_cast<std::size_t>(mo.n), depth), focal);
        Eigen::Matrix<double, sv::kFeatureCount, 6, Eigen::RowMajor> L;
        for (int i = 0; i < sv::kFeatureCount; ++i) L.row(i) = rows[static_cast<std::size_t>(i)];
        return L;
      },
      py::arg("moments"), py::arg("depth"), py::arg("focal"),
      "Interaction matrix (9 x 6) of every feature error of `moments` (rows in the order of Moments.error),\n"
      "one depth [m] for all features: d e / dt = L twist. Rows of features that are not valid are zero.");

  m.def("point_interaction", &sv::point_interaction, py::arg("u"), py::arg("v"), py::arg("z"), py::arg("focal"),
        "Classical 2x6 interaction matrix of an image point (u, v) [px, relative to the principal point] at\n"
        "depth z [m]: d(u, v)/dt = L twist.");

  m.def(
      "pose_from_task",
      [](double dx, double dy, double dz, double alpha, double beta, double gamma) {
        return pose_to(sv::pose_from_task(dx, dy, dz, alpha, beta, gamma));
      },
      py::arg("dx"), py::arg("dy"), py::arg("dz"), py::arg("alpha"), py::arg("beta"), py::arg("gamma"),
      "X_RC (4x4, the camera in the reference camera frame) from a task-space displacement (m, rad): the\n"
      "paper's Fig. 1 frame, x the camera's x, z away from the object (dz > 0 is farther), R = Rz Ry Rx.");
  m.def(
      "task_error", [](const py::object& X_RC) { return task_error_to(sv::task_error(pose_from(X_RC, "X_RC"))); },
      py::arg("X_RC"), "The task-space displacement of X_RC (4x4): (x, y, z) [mm], (alpha, beta, gamma) [deg].");
  m.def(
      "integrate_twist",
      [](const py::object& X_WC, const py::object& twist, double dt) {
        const sv::Vector6d v = vector6_from(twist, "twist");
        if (!v.allFinite()) throw py::value_error("twist must be finite");
        if (!std::isfinite(dt)) throw py::value_error("dt must be finite");
        const Eigen::Matrix4d X = pose_to(sv::integrate_twist(pose_from(X_WC, "X_WC"), v, dt));
        // A twist so large that its exponential overflows gives no pose.
        if (!X.allFinite()) throw py::value_error("twist * dt is too large: the pose it gives is not finite");
        return X;
      },
      py::arg("X_WC"), py::arg("twist"), py::arg("dt") = 1.0,
      "Applies a camera twist (6, camera frame) for one step of length dt: X_WC exp(twist dt) (4x4).");
}

}  // namespace siftservo::python
