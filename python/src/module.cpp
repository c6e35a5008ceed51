// The Python module siftservo (its compiled part, siftservo._siftservo): the servo library with
// numpy arrays for images, keypoints, matches, twists and matrices. The docstrings are the C++
// header comments. Errors keep their C++ messages: std::invalid_argument becomes ValueError,
// ModelFileError siftservo.ModelFileError (a RuntimeError); inputs the C++ API would take as a
// cv::Mat or an Eigen type are checked here first (dtype, shape, emptiness) with TypeError or
// ValueError naming the argument.
#include "convert.hpp"

namespace py = pybind11;
namespace sv = siftservo::servo;
using namespace siftservo::python;

namespace siftservo::python {
/// The control half of the module (bind_control.cpp): diagnostics, controllers, the pipeline,
/// moments, interaction matrices and task-space helpers.
void bind_control(py::module_& m);
#ifdef SIFTSERVO_PYTHON_EPISODE
/// The simulator half (bind_episode.cpp): Scenario, Episode, the recordings.
void bind_episode(py::module_& m);
#endif
}  // namespace siftservo::python

PYBIND11_MODULE(_siftservo, m) {
  m.doc() =
      "Visual servoing with moments of SIFT features (Hoffmann et al. 2006): SIFT extraction, matching,\n"
      "reference models with automatic feature identification, the visual moments and the controllers.\n\n"
      "Conventions: camera frame X right, Y down, Z along the optical axis; keypoints are rows\n"
      "(u, v, phi, sigma): pixels relative to the principal point, orientation [rad] from +u towards +v,\n"
      "scale [px]; twists are (T_x, T_y, T_z, omega_x, omega_y, omega_z), the camera's velocity in the\n"
      "camera frame (m and rad per control step); poses are 4x4 homogeneous transforms.";

  py::register_exception<sv::ModelFileError>(m, "ModelFileError", PyExc_RuntimeError);

  py::class_<sv::Intrinsics>(m, "Intrinsics",
                             "Pinhole intrinsics in pixels. The moments assume square pixels (fx == fy == lambda, the\n"
                             "paper's focal length); the constructor rejects anything else with ValueError.")
      .def(py::init([](double fx, std::optional<double> fy, double cx, double cy, int width, int height) {
             sv::Intrinsics K{fx, fy.value_or(fx), cx, cy, width, height};
             K.validate();
             return K;
           }),
           py::arg("fx") = 300.0, py::arg("fy") = py::none(), py::arg("cx") = 160.0, py::arg("cy") = 120.0,
           py::arg("width") = 320, py::arg("height") = 240,
           "fx, fy: focal lengths [px] (fy defaults to fx); cx, cy: principal point [px]; width, height [px].")
      .def_readonly("fx", &sv::Intrinsics::fx)
      .def_readonly("fy", &sv::Intrinsics::fy)
      .def_readonly("cx", &sv::Intrinsics::cx)
      .def_readonly("cy", &sv::Intrinsics::cy)
      .def_readonly("width", &sv::Intrinsics::width)
      .def_readonly("height", &sv::Intrinsics::height)
      .def_property_readonly("focal", &sv::Intrinsics::lambda, "The paper's lambda: focal length in pixels.")
      .def("matrix", &sv::Intrinsics::matrix, "3x3 camera matrix K.")
      .def("__repr__", [](const sv::Intrinsics& K) {
        std::ostringstream s;
        s << "Intrinsics(fx=" << K.fx << ", fy=" << K.fy << ", cx=" << K.cx << ", cy=" << K.cy << ", width=" << K.width
          << ", height=" << K.height << ")";
        return s.str();
      });

  py::class_<sv::KeypointSet>(m, "KeypointSet",
                              "Keypoints of one image and their descriptors (float32, one 128-float row per keypoint).")
      .def(py::init([](const py::object& keypoints, const py::object& descriptors) {
             sv::KeypointSet set;
             set.keypoints = keypoints_from(keypoints, "keypoints");
             set.descriptors = descriptors.is_none()
                                   ? cv::Mat(static_cast<int>(set.keypoints.size()), 128, CV_32F, 0.0F)
                                   : descriptors_from(descriptors, set.keypoints.size(), "descriptors");
             return set;
           }),
           py::arg("keypoints"), py::arg("descriptors") = py::none(),
           "keypoints: (N, 4) float array (u, v, phi, sigma); descriptors: (N, D) float32 (default zeros, D = 128).")
      .def_property_readonly(
          "keypoints", [](const sv::KeypointSet& s) { return keypoints_to(s.keypoints); },
          "(N, 4) float64 array: u, v [px, relative to the principal point], phi [rad], sigma [px].")
      .def_property_readonly(
          "descriptors", [](const sv::KeypointSet& s) { return descriptors_to(s.descriptors); },
          "(N, 128) float32 array of SIFT descriptors.")
      .def_property_readonly(
          "responses",
          [](const sv::KeypointSet& s) {
            py::array_t<float> out(static_cast<py::ssize_t>(s.size()));
            for (std::size_t i = 0; i < s.size(); ++i)
              out.mutable_at(static_cast<py::ssize_t>(i)) = s.keypoints[i].response;
            return out;
          },
          "(N,) float32 detector responses.")
      .def("__len__", &sv::KeypointSet::size)
      .def("__repr__",
           [](const sv::KeypointSet& s) { return "KeypointSet(" + std::to_string(s.size()) + " keypoints)"; });

  py::class_<sv::SiftExtractor>(
      m, "SiftExtractor",
      "Extracts SIFT keypoints and descriptors from one image (wraps cv::SIFT).\n\n"
      "Output conventions: u = x - cx, v = y - cy [px]; sigma = KeyPoint::size / 2 [px]; phi [rad] in (-pi, pi],\n"
      "from +u towards +v; keypoints sorted by response (descending), so the same image gives the same\n"
      "output bit for bit whatever the thread count.")
      .def(py::init([](int max_features, double contrast_threshold, double edge_threshold, double sigma,
                       int n_octave_layers) {
             sv::SiftOptions o;
             o.max_features = max_features;
             o.contrast_threshold = contrast_threshold;
             o.edge_threshold = edge_threshold;
             o.sigma = sigma;
             o.n_octave_layers = n_octave_layers;
             return sv::SiftExtractor(o);
           }),
           py::arg("max_features") = 0, py::arg("contrast_threshold") = 0.04, py::arg("edge_threshold") = 10.0,
           py::arg("sigma") = 1.6, py::arg("n_octave_layers") = 3,
           "max_features: keep at most this many keypoints, the strongest by response (0 = no cap);\n"
           "contrast_threshold: Lowe's contrast threshold; edge_threshold: principal curvature ratio;\n"
           "sigma: Gaussian sigma of the first octave [px]; n_octave_layers: scale levels per octave.")
      .def(
          "extract",
          [](const sv::SiftExtractor& self, const py::object& image, const sv::Intrinsics& intrinsics,
             const py::object& mask) {
            const ImageView view = image_from(image, "image");
            if (mask.is_none()) return self.extract(view.mat, intrinsics);
            const ImageView m = image_from(mask, "mask");
            sv::SiftOptions o = self.options();
            o.mask = m.mat;
            return sv::SiftExtractor(o).extract(view.mat, intrinsics);
          },
          py::arg("image"), py::arg("intrinsics"), py::arg("mask") = py::none(),
          "Extracts features from an 8-bit gray (H, W), BGR (H, W, 3) or BGRA (H, W, 4) uint8 image;\n"
          "mask: optional uint8 (H, W), keypoints kept where it is non-zero. Raises TypeError for another\n"
          "dtype and ValueError for another shape or an empty image (the C++ API returns an empty set there).")
      .def_property_readonly("contrast_threshold",
                             [](const sv::SiftExtractor& s) { return s.options().contrast_threshold; })
      .def_property_readonly("n_octave_layers", [](const sv::SiftExtractor& s) { return s.options().n_octave_layers; })
      .def_property_readonly("max_features", [](const sv::SiftExtractor& s) { return s.options().max_features; });

  py::class_<sv::MatchReport>(m, "MatchReport", "How many matches survived each stage of one match() call.")
      .def_readonly("candidates", &sv::MatchReport::candidates, "reference features with a nearest neighbour")
      .def_readonly("after_ratio", &sv::MatchReport::after_ratio, "... that passed the ratio test")
      .def_readonly("after_uniqueness", &sv::MatchReport::after_uniqueness, "... that kept their current keypoint")
      .def_readonly("after_orientation", &sv::MatchReport::after_orientation,
                    "... consistent with the overall rotation")
      .def_readonly("after_geometry", &sv::MatchReport::after_geometry,
                    "... consistent with the geometric model (the final count)")
      .def_readonly("geometry_applied", &sv::MatchReport::geometry_applied, "the geometric check ran and found a model")
      .def_readonly("rotation", &sv::MatchReport::rotation,
                    "overall image rotation, the robust circular mean of phi_cur - phi_ref [rad]")
      .def_readonly("rotation_valid", &sv::MatchReport::rotation_valid)
      .def_readonly("search", &sv::MatchReport::search,
                    "'brute force', 'predicted, R px' (a matcher with a prior) or 'tracked' (FeatureTracker)")
      .def_readonly("descriptor_comparisons", &sv::MatchReport::descriptor_comparisons);

  py::class_<sv::MatchResult>(m, "MatchResult", "The matches of one match() call and its report.")
      .def_property_readonly(
          "matches", [](const sv::MatchResult& r) { return matches_to(r.matches); },
          "(M, 2) int32 array: reference index, current index; sorted by reference index.")
      .def_property_readonly(
          "distances",
          [](const sv::MatchResult& r) {
            py::array_t<float> out(static_cast<py::ssize_t>(r.matches.size()));
            for (std::size_t i = 0; i < r.matches.size(); ++i)
              out.mutable_at(static_cast<py::ssize_t>(i)) = r.matches[i].distance;
            return out;
          },
          "(M,) float32 descriptor L2 distances.")
      .def_readonly("report", &sv::MatchResult::report)
      .def_property_readonly(
          "verified", [](const sv::MatchResult& r) { return r.report.geometry_applied; },
          "The matches passed the geometric check (the staged controller moves only then).")
      .def("__len__", [](const sv::MatchResult& r) { return r.matches.size(); });

  py::class_<sv::Matcher>(
      m, "Matcher",
      "Matches reference descriptors against current descriptors: nearest neighbours (L2), Lowe's ratio test,\n"
      "one-to-one uniqueness, the keypoint-orientation consistency filter and a RANSAC check of the matched\n"
      "positions against one homography (planar faces) or fundamental matrix (any rigid scene).")
      .def(py::init([](double ratio, bool unique, bool orientation_filter, double orientation_tolerance,
                       const std::string& geometric_model, double geometric_tolerance, int geometric_min_matches) {
             sv::MatcherOptions o;
             o.ratio = ratio;
             o.unique = unique;
             o.orientation_filter = orientation_filter;
             o.orientation_tolerance = orientation_tolerance;
             o.geometric_model = geometric_from(geometric_model);
             o.geometric_tolerance = geometric_tolerance;
             o.geometric_min_matches = geometric_min_matches;
             return sv::Matcher(o);
           }),
           py::arg("ratio") = 0.8, py::arg("unique") = true, py::arg("orientation_filter") = true,
           py::arg("orientation_tolerance") = 20.0 * std::numbers::pi / 180.0,
           py::arg("geometric_model") = "homography", py::arg("geometric_tolerance") = 2.0,
           py::arg("geometric_min_matches") = 8,
           "ratio: kept when d1 < ratio * d2; orientation_tolerance [rad]; geometric_model: 'none', 'homography'\n"
           "or 'fundamental'; geometric_tolerance [px]; fewer matches than geometric_min_matches skip the check.")
      .def("match",
           static_cast<sv::MatchResult (sv::Matcher::*)(const sv::KeypointSet&, const sv::KeypointSet&) const>(
               &sv::Matcher::match),
           py::arg("reference"), py::arg("current"),
           "Matches KeypointSet `reference` (a model's features) against `current`. Empty sets give an empty\n"
           "result; ValueError when descriptor rows do not match the keypoint counts or the lengths differ.");

  py::class_<sv::TrackedFrame>(m, "TrackedFrame", "What FeatureTracker saw in one frame.")
      .def_readonly("current", &sv::TrackedFrame::current,
                    "KeypointSet: SIFT keypoints on a SIFT frame, the tracked features (no descriptors) otherwise")
      .def_readonly("matched", &sv::TrackedFrame::matched, "MatchResult of the reference features to `current`")
      .def_readonly("source", &sv::TrackedFrame::source, "'sift (full frame)', 'sift (crop WxH)' or 'tracked'")
      .def_readonly("sift", &sv::TrackedFrame::sift, "a SIFT frame")
      .def_property_readonly(
          "times_ms",
          [](const sv::TrackedFrame& f) {
            py::dict d;
            d["sift"] = f.sift_time.cpu_ms;
            d["match"] = f.match_time.cpu_ms;
            d["track"] = f.track_time.cpu_ms;
            return d;
          },
          "CPU time of this frame's stages [ms]: sift, match, track");

  py::class_<sv::FeatureTracker>(
      m, "FeatureTracker",
      "The fast perception pipeline: SIFT in the region where the reference features are predicted every\n"
      "`sift_period` frames, the matched features tracked by pyramidal Lucas-Kanade between (orientation and\n"
      "scale from the local homography), every frame's set checked against the reference.")
      .def(py::init([](const sv::SiftExtractor& sift, int sift_period, int max_features, int full_frame_period,
                       double crop_margin) {
             sv::TrackerOptions o;
             o.sift_period = sift_period;
             o.max_features = max_features;
             o.full_frame_period = full_frame_period;
             o.crop_margin = crop_margin;
             return std::make_unique<sv::FeatureTracker>(sift.options(), sv::MatcherOptions{}, o);
           }),
           py::arg("sift") = sv::SiftExtractor(), py::arg("sift_period") = sv::TrackerOptions{}.sift_period,
           py::arg("max_features") = sv::TrackerOptions{}.max_features,
           py::arg("full_frame_period") = sv::TrackerOptions{}.full_frame_period,
           py::arg("crop_margin") = sv::TrackerOptions{}.crop_margin,
           "sift: the extractor whose settings SIFT frames use; max_features: tracked at most (0: all);\n"
           "full_frame_period: every this many SIFT frames the whole frame (0: only after a loss); crop_margin [px].\n"
           "ValueError for invalid values.")
      .def(
          "process",
          [](sv::FeatureTracker& self, const py::object& image, const sv::Intrinsics& intrinsics,
             const sv::KeypointSet& reference) {
            const ImageView view = image_from(image, "image");
            return self.process(view.mat, intrinsics, reference);
          },
          py::arg("image"), py::arg("intrinsics"), py::arg("reference"),
          "One frame (uint8 gray, BGR or BGRA, the intrinsics' size) against the reference features\n"
          "(a ReferenceModel's `features`). ValueError for an image of another size.")
      .def("reset", &sv::FeatureTracker::reset,
           "Forget the tracked features: the next frame is a full-frame SIFT frame.");

  py::class_<sv::ReferenceModel>(
      m, "ReferenceModel",
      "The reference model of one object: the SIFT features verified at the taught reference pose, the\n"
      "reference depth z_ref, and what the automatic identification rejected. Saved to and loaded from a\n"
      "versioned text file (docs/reference-model-format.md).")
      .def_static(
          "teach",
          [](const py::object& image, const sv::Intrinsics& intrinsics, double z_ref, const py::list& views, bool adapt,
             int target_features) {
            const ImageView reference = image_from(image, "image");
            std::vector<ImageView> keep;
            std::vector<sv::VerificationImage> verification;
            for (std::size_t i = 0; i < views.size(); ++i) {
              const std::string what = "views[" + std::to_string(i) + "]";
              const py::handle item = views[i];
              if (!py::isinstance<py::tuple>(item) && !py::isinstance<py::list>(item))
                throw py::type_error(what + " must be a pair (image, X_RV 4x4 pose)");
              const py::sequence pair = py::reinterpret_borrow<py::sequence>(item);
              if (pair.size() != 2) throw py::value_error(what + " must be a pair (image, X_RV 4x4 pose)");
              keep.push_back(image_from(pair[0], what + " image"));
              verification.push_back({keep.back().mat, pose_from(pair[1], what + " pose")});
            }
            sv::SiftAdaptation adaptation;
            adaptation.enabled = adapt;
            adaptation.target_features = target_features;
            sv::ReferenceModel model =
                sv::identify_features_adaptive(reference.mat, cv::Mat(), intrinsics, z_ref, verification,
                                               sv::SiftOptions{}, sv::IdentificationOptions{}, adaptation);
            // A model without features can never servo (VisualServo refuses it): said here, with why.
            if (model.features.size() == 0)
              throw py::value_error("image: no feature was verified (" + std::to_string(model.report.candidates) +
                                    " SIFT candidates): the image has no texture to servo on");
            return model;
          },
          py::arg("image"), py::arg("intrinsics"), py::arg("z_ref"), py::arg("views") = py::list(),
          py::arg("adapt") = true, py::arg("target_features") = 150,
          "Teaches a model from the reference image (uint8, the camera where the servo should bring it),\n"
          "its intrinsics and the distance z_ref [m] to the object's face, and optional verification views:\n"
          "a list of (image, X_RV) with X_RV the 4x4 pose of the view camera in the reference camera frame.\n"
          "Candidates too similar to another are rejected; with views, features not found where the epipolar\n"
          "geometry puts them in most views are dropped and each feature's depth is triangulated. With\n"
          "adapt, SIFT's contrast threshold is lowered until target_features features are verified.")
      .def_static("load", &sv::ReferenceModel::load, py::arg("path"),
                  "Reads a model written by save() (format 3) or by earlier versions. Raises ModelFileError naming\n"
                  "the file, line and problem.")
      .def("save", &sv::ReferenceModel::save, py::arg("path"),
           "Writes the model in format version 3; the round trip through load() is bit exact. Raises\n"
           "ModelFileError when the file cannot be written.")
      .def_readonly("intrinsics", &sv::ReferenceModel::intrinsics, "camera of the reference image")
      .def_readonly("z_ref", &sv::ReferenceModel::z_ref, "reference depth of the object's face [m]")
      .def_readonly("features", &sv::ReferenceModel::features, "the verified features (KeypointSet)")
      .def_readonly("planar", &sv::ReferenceModel::planar, "the features fit one plane")
      .def_readonly("plane_rms", &sv::ReferenceModel::plane_rms, "rms distance from the best-fitting plane [m]")
      .def_property_readonly(
          "depths",
          [](const sv::ReferenceModel& r) {
            return py::array_t<double>(static_cast<py::ssize_t>(r.depths.size()), r.depths.data());
          },
          "depth of each verified feature in the reference camera [m] (NaN where unknown; empty without views)")
      .def_property_readonly(
          "face_plane",
          [](const sv::ReferenceModel& r) {
            const sv::FacePlane p = r.face_plane();
            return py::make_tuple(Eigen::Vector3d(p.normal), p.distance);
          },
          "(normal, distance): the taught face n . p = d in the reference camera frame")
      .def_property_readonly(
          "report",
          [](const sv::ReferenceModel& r) {
            py::dict d;
            d["candidates"] = r.report.candidates;
            d["after_ambiguity"] = r.report.after_ambiguity;
            d["after_verification"] = r.report.after_verification;
            d["views"] = r.report.views.size();
            return d;
          },
          "counts per identification stage: candidates, after_ambiguity, after_verification, views")
      .def_property_readonly(
          "sift",
          [](const sv::ReferenceModel& r) -> py::object {
            if (!r.sift) return py::none();
            py::dict d;
            d["contrast_threshold"] = r.sift->contrast_threshold;
            d["edge_threshold"] = r.sift->edge_threshold;
            d["sigma"] = r.sift->sigma;
            d["n_octave_layers"] = r.sift->n_octave_layers;
            return d;
          },
          "the SIFT settings of teaching (None in files before format 3)")
      .def(
          "extractor", [](const sv::ReferenceModel& r) { return sv::SiftExtractor(sv::sift_options_for(r)); },
          "A SiftExtractor with the settings the model was taught with (use it on the current frames).")
      .def(
          "matcher", [](const sv::ReferenceModel& r) { return sv::Matcher(sv::matcher_options_for(r)); },
          "A Matcher for this model: the homography check for a planar face, the fundamental matrix otherwise.")
      .def("__len__", [](const sv::ReferenceModel& r) { return r.features.size(); })
      .def("__repr__", [](const sv::ReferenceModel& r) {
        std::ostringstream s;
        s << "ReferenceModel(" << r.features.size() << " features, z_ref=" << r.z_ref << ", "
          << (r.planar ? "planar" : "not planar") << ")";
        return s.str();
      });

  bind_control(m);
#ifdef SIFTSERVO_PYTHON_EPISODE
  bind_episode(m);
#endif

  m.attr("REFERENCE_MODEL_FORMAT_VERSION") = sv::kReferenceModelFormatVersion;
}
