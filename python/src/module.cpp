// The Python module siftservo (its compiled part, siftservo._siftservo): the servo library with
// numpy arrays for images, keypoints, matches, twists and matrices. The docstrings are the C++
// header comments. Errors keep their C++ messages: std::invalid_argument becomes ValueError,
// ModelFileError siftservo.ModelFileError (a RuntimeError); inputs the C++ API would take as a
// cv::Mat or an Eigen type are checked here first (dtype, shape, emptiness) with TypeError or
// ValueError naming the argument.
#include "siftservo/servo/controller.hpp"
#include "siftservo/servo/geometry.hpp"
#include "siftservo/servo/identification.hpp"
#include "siftservo/servo/matcher.hpp"
#include "siftservo/servo/tracker.hpp"
#include "siftservo/servo/moments.hpp"
#include "siftservo/servo/reference_model.hpp"
#include "siftservo/servo/sift_extractor.hpp"
#include "siftservo/servo/task_space.hpp"

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <opencv2/core.hpp>

#include <cmath>
#include <cstring>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace py = pybind11;
namespace sv = siftservo::servo;

namespace {

std::string shape_of(const py::array& a) {
  std::ostringstream s;
  s << '(';
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s << (i ? ", " : "") << a.shape(i);
  s << (a.ndim() == 1 ? ",)" : ")");
  return s.str();
}

std::string dtype_of(const py::array& a) { return py::str(a.dtype()).cast<std::string>(); }

py::array as_array(const py::handle& obj, const std::string& what) {
  if (!py::isinstance<py::array>(obj))
    throw py::type_error(what + " must be a numpy array, got " + py::str(py::type::of(obj)).cast<std::string>());
  return py::reinterpret_borrow<py::array>(obj);
}

// An image as a cv::Mat header over the numpy data (kept alive by `data`).
struct ImageView {
  py::array_t<std::uint8_t, py::array::c_style> data;
  cv::Mat mat;
};

ImageView image_from(const py::handle& obj, const std::string& what) {
  const py::array a = as_array(obj, what);
  if (a.dtype().kind() != 'u' || a.dtype().itemsize() != 1)
    throw py::type_error(what + " must be uint8 (8-bit gray, BGR or BGRA), got " + dtype_of(a));
  const bool gray = a.ndim() == 2;
  const bool colour = a.ndim() == 3 && (a.shape(2) == 1 || a.shape(2) == 3 || a.shape(2) == 4);
  if (!gray && !colour)
    throw py::value_error(what + " must have shape (H, W), (H, W, 3) or (H, W, 4), got " + shape_of(a));
  if (a.size() == 0) throw py::value_error(what + " is empty (shape " + shape_of(a) + ")");
  ImageView view{py::array_t<std::uint8_t, py::array::c_style>::ensure(a), {}};
  const int channels = gray ? 1 : static_cast<int>(a.shape(2));
  view.mat = cv::Mat(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)), CV_8UC(channels),
                     view.data.mutable_data());
  return view;
}

// An (N, 4) float array [u, v, phi, sigma] as keypoints.
std::vector<sv::Keypoint> keypoints_from(const py::handle& obj, const std::string& what) {
  const py::array a = as_array(obj, what);
  if (a.dtype().kind() != 'f')
    throw py::type_error(what + " must be a float array (u, v, phi, sigma per row), got " + dtype_of(a));
  if (a.ndim() != 2 || a.shape(1) != 4)
    throw py::value_error(what + " must have shape (N, 4): u, v, phi, sigma per row, got " + shape_of(a));
  const auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  std::vector<sv::Keypoint> out(static_cast<std::size_t>(a.shape(0)));
  const double* p = d.data();
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = {p[4 * i], p[4 * i + 1], p[4 * i + 2], p[4 * i + 3], 0.0F, 0};
  return out;
}

py::array_t<double> keypoints_to(const std::vector<sv::Keypoint>& k) {
  py::array_t<double> out({static_cast<py::ssize_t>(k.size()), py::ssize_t{4}});
  auto m = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < k.size(); ++i) {
    const auto r = static_cast<py::ssize_t>(i);
    m(r, 0) = k[i].u;
    m(r, 1) = k[i].v;
    m(r, 2) = k[i].phi;
    m(r, 3) = k[i].sigma;
  }
  return out;
}

// The current side of a step or of moments: a KeypointSet or an (N, 4) array.
std::vector<sv::Keypoint> keypoints_of(const py::handle& obj, const std::string& what) {
  if (py::isinstance<sv::KeypointSet>(obj)) return obj.cast<const sv::KeypointSet&>().keypoints;
  return keypoints_from(obj, what);
}

std::vector<sv::Match> matches_from(const py::handle& obj, const std::string& what) {
  const py::array a = as_array(obj, what);
  if (a.dtype().kind() != 'i' && a.dtype().kind() != 'u')
    throw py::type_error(what + " must be an integer array (reference, current index per row), got " + dtype_of(a));
  if (a.ndim() != 2 || a.shape(1) != 2)
    throw py::value_error(what + " must have shape (M, 2): reference index, current index per row, got " +
                          shape_of(a));
  const auto d = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(a);
  std::vector<sv::Match> out(static_cast<std::size_t>(a.shape(0)));
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].reference = static_cast<int>(d.data()[2 * i]);
    out[i].current = static_cast<int>(d.data()[2 * i + 1]);
  }
  return out;
}

py::array_t<int> matches_to(const std::vector<sv::Match>& m) {
  py::array_t<int> out({static_cast<py::ssize_t>(m.size()), py::ssize_t{2}});
  auto a = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < m.size(); ++i) {
    a(static_cast<py::ssize_t>(i), 0) = m[i].reference;
    a(static_cast<py::ssize_t>(i), 1) = m[i].current;
  }
  return out;
}

cv::Mat descriptors_from(const py::handle& obj, std::size_t rows, const std::string& what) {
  const py::array a = as_array(obj, what);
  if (a.dtype().kind() != 'f') throw py::type_error(what + " must be a float32 array, got " + dtype_of(a));
  if (a.ndim() != 2 || static_cast<std::size_t>(a.shape(0)) != rows)
    throw py::value_error(what + " must have shape (N, D) with one row per keypoint (N = " + std::to_string(rows) +
                          "), got " + shape_of(a));
  const auto f = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(a);
  cv::Mat out(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)), CV_32F);
  if (out.total() > 0) std::memcpy(out.data, f.data(), out.total() * sizeof(float));
  return out;
}

py::array_t<float> descriptors_to(const cv::Mat& d) {
  const cv::Mat f = d.empty() ? cv::Mat(0, 128, CV_32F) : d;
  py::array_t<float> out({static_cast<py::ssize_t>(f.rows), static_cast<py::ssize_t>(f.cols)});
  for (int r = 0; r < f.rows; ++r)
    std::memcpy(out.mutable_data(r, 0), f.ptr<float>(r), static_cast<std::size_t>(f.cols) * sizeof(float));
  return out;
}

Eigen::Isometry3d pose_from(const py::handle& obj, const std::string& what) {
  const py::array a = as_array(obj, what);
  if (a.dtype().kind() != 'f' && a.dtype().kind() != 'i')
    throw py::type_error(what + " must be a float array (a 4x4 homogeneous transform), got " + dtype_of(a));
  if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    throw py::value_error(what + " must have shape (4, 4), got " + shape_of(a));
  const auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = d.at(r, c);
  if (!M.allFinite()) throw py::value_error(what + " has non-finite entries");
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0.0 ||
      (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-12)
    throw py::value_error(what + " is not a rigid transform (a rotation, a translation and the row 0 0 0 1)");
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R;
  X.translation() = M.topRightCorner<3, 1>();
  return X;
}

Eigen::Matrix4d pose_to(const Eigen::Isometry3d& X) { return X.matrix(); }

sv::Vector6d vector6_from(const py::handle& obj, const std::string& what) {
  const py::array a = py::array::ensure(obj);
  if (!a) throw py::type_error(what + " must hold 6 numbers (x, y, z, alpha, beta, gamma)");
  if (a.dtype().kind() != 'f' && a.dtype().kind() != 'i')
    throw py::type_error(what + " must hold 6 numbers, got dtype " + dtype_of(a));
  if (a.size() != 6) throw py::value_error(what + " must hold 6 numbers (x, y, z, alpha, beta, gamma), got shape " + shape_of(a));
  const auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  sv::Vector6d v;
  for (int i = 0; i < 6; ++i) v(i) = d.data()[i];
  return v;
}

sv::ControllerKind kind_from(const std::string& name) {
  const auto kind = sv::parse_controller(name);
  if (!kind)
    throw py::value_error("unknown controller '" + name + "' (jacobian, decoupled, weighted, point, staged)");
  return *kind;
}

sv::GeometricModel geometric_from(const std::string& name) {
  const auto model = sv::parse_geometric_model(name);
  if (!model) throw py::value_error("unknown geometric model '" + name + "' (none, homography, fundamental)");
  return *model;
}

py::dict side_dict(const sv::SideFeatures& s) {
  py::dict d;
  d["f_x"] = s.f_x;
  d["f_y"] = s.f_y;
  d["f_z_sigma"] = s.f_z_sigma;
  d["f_z_d"] = s.f_z_d;
  d["f_alpha"] = s.f_alpha;
  d["f_beta"] = s.f_beta;
  d["f_gamma"] = s.f_gamma;
  return d;
}

// A controller with the reference it was made from (the controller keeps its own copy).
sv::ControllerOptions controller_options(const std::string& kind, const py::object& gains, const py::object& saturation,
                                         int image_width, int image_height) {
  sv::ControllerOptions options;
  options.kind = kind_from(kind);
  if (!gains.is_none()) options.gains = vector6_from(gains, "gains");
  if (!saturation.is_none()) options.saturation = vector6_from(saturation, "saturation");
  options.staged.image_width = image_width;
  options.staged.image_height = image_height;
  return options;
}

py::tuple step_result(const sv::ControlOutput& out) {
  return py::make_tuple(py::array_t<double>(6, out.twist.value.data()), out.diagnostics);
}

}  // namespace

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
             set.descriptors = descriptors.is_none() ? cv::Mat(static_cast<int>(set.keypoints.size()), 128, CV_32F, 0.0F)
                                                     : descriptors_from(descriptors, set.keypoints.size(), "descriptors");
             return set;
           }),
           py::arg("keypoints"), py::arg("descriptors") = py::none(),
           "keypoints: (N, 4) float array (u, v, phi, sigma); descriptors: (N, D) float32 (default zeros, D = 128).")
      .def_property_readonly("keypoints", [](const sv::KeypointSet& s) { return keypoints_to(s.keypoints); },
                             "(N, 4) float64 array: u, v [px, relative to the principal point], phi [rad], sigma [px].")
      .def_property_readonly("descriptors", [](const sv::KeypointSet& s) { return descriptors_to(s.descriptors); },
                             "(N, 128) float32 array of SIFT descriptors.")
      .def_property_readonly("responses", [](const sv::KeypointSet& s) {
        py::array_t<float> out(static_cast<py::ssize_t>(s.size()));
        for (std::size_t i = 0; i < s.size(); ++i) out.mutable_at(static_cast<py::ssize_t>(i)) = s.keypoints[i].response;
        return out;
      }, "(N,) float32 detector responses.")
      .def("__len__", &sv::KeypointSet::size)
      .def("__repr__", [](const sv::KeypointSet& s) { return "KeypointSet(" + std::to_string(s.size()) + " keypoints)"; });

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
      .def_property_readonly("contrast_threshold", [](const sv::SiftExtractor& s) { return s.options().contrast_threshold; })
      .def_property_readonly("n_octave_layers", [](const sv::SiftExtractor& s) { return s.options().n_octave_layers; })
      .def_property_readonly("max_features", [](const sv::SiftExtractor& s) { return s.options().max_features; });

  py::class_<sv::MatchReport>(m, "MatchReport", "How many matches survived each stage of one match() call.")
      .def_readonly("candidates", &sv::MatchReport::candidates, "reference features with a nearest neighbour")
      .def_readonly("after_ratio", &sv::MatchReport::after_ratio, "... that passed the ratio test")
      .def_readonly("after_uniqueness", &sv::MatchReport::after_uniqueness, "... that kept their current keypoint")
      .def_readonly("after_orientation", &sv::MatchReport::after_orientation, "... consistent with the overall rotation")
      .def_readonly("after_geometry", &sv::MatchReport::after_geometry,
                    "... consistent with the geometric model (the final count)")
      .def_readonly("geometry_applied", &sv::MatchReport::geometry_applied,
                    "the geometric check ran and found a model")
      .def_readonly("rotation", &sv::MatchReport::rotation,
                    "overall image rotation, the robust circular mean of phi_cur - phi_ref [rad]")
      .def_readonly("rotation_valid", &sv::MatchReport::rotation_valid)
      .def_readonly("search", &sv::MatchReport::search,
                    "'brute force', 'predicted, R px' (a matcher with a prior) or 'tracked' (FeatureTracker)")
      .def_readonly("descriptor_comparisons", &sv::MatchReport::descriptor_comparisons);

  py::class_<sv::MatchResult>(m, "MatchResult", "The matches of one match() call and its report.")
      .def_property_readonly("matches", [](const sv::MatchResult& r) { return matches_to(r.matches); },
                             "(M, 2) int32 array: reference index, current index; sorted by reference index.")
      .def_property_readonly("distances", [](const sv::MatchResult& r) {
        py::array_t<float> out(static_cast<py::ssize_t>(r.matches.size()));
        for (std::size_t i = 0; i < r.matches.size(); ++i) out.mutable_at(static_cast<py::ssize_t>(i)) = r.matches[i].distance;
        return out;
      }, "(M,) float32 descriptor L2 distances.")
      .def_readonly("report", &sv::MatchResult::report)
      .def_property_readonly("verified", [](const sv::MatchResult& r) { return r.report.geometry_applied; },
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
      .def_property_readonly("times_ms", [](const sv::TrackedFrame& f) {
        py::dict d;
        d["sift"] = f.sift_time.cpu_ms;
        d["match"] = f.match_time.cpu_ms;
        d["track"] = f.track_time.cpu_ms;
        return d;
      }, "CPU time of this frame's stages [ms]: sift, match, track");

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
      .def("reset", &sv::FeatureTracker::reset, "Forget the tracked features: the next frame is a full-frame SIFT frame.");

  py::class_<sv::ReferenceModel>(
      m, "ReferenceModel",
      "The reference model of one object: the SIFT features verified at the taught reference pose, the\n"
      "reference depth z_ref, and what the automatic identification rejected. Saved to and loaded from a\n"
      "versioned text file (docs/reference-model-format.md).")
      .def_static(
          "teach",
          [](const py::object& image, const sv::Intrinsics& intrinsics, double z_ref, const py::list& views,
             bool adapt, int target_features) {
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
            return sv::identify_features_adaptive(reference.mat, cv::Mat(), intrinsics, z_ref, verification,
                                                  sv::SiftOptions{}, sv::IdentificationOptions{}, adaptation);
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
      .def_property_readonly("depths", [](const sv::ReferenceModel& r) {
        return py::array_t<double>(static_cast<py::ssize_t>(r.depths.size()), r.depths.data());
      }, "depth of each verified feature in the reference camera [m] (NaN where unknown; empty without views)")
      .def_property_readonly("face_plane", [](const sv::ReferenceModel& r) {
        const sv::FacePlane p = r.face_plane();
        return py::make_tuple(Eigen::Vector3d(p.normal), p.distance);
      }, "(normal, distance): the taught face n . p = d in the reference camera frame")
      .def_property_readonly("report", [](const sv::ReferenceModel& r) {
        py::dict d;
        d["candidates"] = r.report.candidates;
        d["after_ambiguity"] = r.report.after_ambiguity;
        d["after_verification"] = r.report.after_verification;
        d["views"] = r.report.views.size();
        return d;
      }, "counts per identification stage: candidates, after_ambiguity, after_verification, views")
      .def_property_readonly("sift", [](const sv::ReferenceModel& r) -> py::object {
        if (!r.sift) return py::none();
        py::dict d;
        d["contrast_threshold"] = r.sift->contrast_threshold;
        d["edge_threshold"] = r.sift->edge_threshold;
        d["sigma"] = r.sift->sigma;
        d["n_octave_layers"] = r.sift->n_octave_layers;
        return d;
      }, "the SIFT settings of teaching (None in files before format 3)")
      .def("extractor", [](const sv::ReferenceModel& r) {
        return sv::SiftExtractor(r.sift ? sv::with_settings({}, *r.sift) : sv::SiftOptions{});
      }, "A SiftExtractor with the settings the model was taught with (use it on the current frames).")
      .def("matcher", [](const sv::ReferenceModel& r) {
        sv::MatcherOptions o;
        if (!r.planar) o.geometric_model = sv::GeometricModel::kFundamental;
        return sv::Matcher(o);
      }, "A Matcher for this model: the homography check for a planar face, the fundamental matrix otherwise.")
      .def("__len__", [](const sv::ReferenceModel& r) { return r.features.size(); })
      .def("__repr__", [](const sv::ReferenceModel& r) {
        std::ostringstream s;
        s << "ReferenceModel(" << r.features.size() << " features, z_ref=" << r.z_ref << ", "
          << (r.planar ? "planar" : "not planar") << ")";
        return s.str();
      });

  py::class_<sv::Diagnostics>(m, "Diagnostics", "What one controller step used and found.")
      .def_readonly("matched", &sv::Diagnostics::matched, "matches handed in")
      .def_readonly("used", &sv::Diagnostics::used, "features used after the budget and validity checks")
      .def_readonly("invalid", &sv::Diagnostics::invalid, "matches dropped for NaN/inf values or bad indices")
      .def_property_readonly("feature_error", [](const sv::Diagnostics& d) { return Eigen::VectorXd(d.feature_error); },
                             "error of the feature driving each axis")
      .def_property_readonly("axis_error", [](const sv::Diagnostics& d) { return Eigen::VectorXd(d.axis_error); },
                             "linearised estimate of the camera's displacement from the reference pose per axis (m and\n"
                             "rad, camera frame); zero on axes without a valid feature")
      .def_readonly("axis_controlled", &sv::Diagnostics::axis_controlled, "axis had a valid feature (and is not masked)")
      .def_readonly("reason", &sv::Diagnostics::reason, "why an axis is not controlled")
      .def_readonly("condition_number", &sv::Diagnostics::condition_number)
      .def_readonly("depth_estimate", &sv::Diagnostics::depth_estimate, "[m] eq 9")
      .def_readonly("normalised_error", &sv::Diagnostics::normalised_error)
      .def_readonly("point_error_rms", &sv::Diagnostics::point_error_rms, "[px] rms of (u - u^, v - v^)")
      .def_readonly("status", &sv::Diagnostics::status, "'ok', 'hold: ...' when the twist is zero, 'search: ...'")
      .def_readonly("phase", &sv::Diagnostics::phase, "staged: 'search', 'coarse', 'fine' or 'hold'; else empty")
      .def_readonly("pose_valid", &sv::Diagnostics::pose_valid)
      .def_readonly("pose_rms_px", &sv::Diagnostics::pose_rms_px)
      .def_property_readonly("confident", [](const sv::Diagnostics& d) { return d.confidence.high; },
                             "the used features can support the residual estimate (do not stop on a low one)")
      .def_property_readonly("confidence_reason", [](const sv::Diagnostics& d) { return d.confidence.reason; })
      .def_property_readonly("confidence_sigma", [](const sv::Diagnostics& d) { return Eigen::VectorXd(d.confidence.sigma); },
                             "standard deviation of the displacement estimate per axis (m, rad)")
      .def("__repr__", [](const sv::Diagnostics& d) {
        return "Diagnostics(status='" + d.status + "', phase='" + d.phase + "', used=" + std::to_string(d.used) + ")";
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
             auto c = std::make_unique<sv::Controller>(
                 controller_options(kind, gains, saturation, model.intrinsics.width, model.intrinsics.height),
                 model.features.keypoints, model.z_ref, model.intrinsics.lambda());
             c->set_face_plane(model.face_plane());
             if (!model.planar) c->set_depths(model.depths);
             return c;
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
            return step_result(c.step(matched.matches, keypoints_of(current, "current"), matched.report.geometry_applied));
          },
          py::arg("matched"), py::arg("current"),
          "One control step for a Matcher's result and the current frame's features (KeypointSet or (N, 4)\n"
          "array). Returns (twist, diagnostics): twist a (6,) array (T_x, T_y, T_z, omega_x, omega_y,\n"
          "omega_z). Never raises for degenerate input: too few matches give zero twist on the axes that\n"
          "cannot be controlled.")
      .def(
          "step",
          [](sv::Controller& c, const py::object& matches, const py::object& current, bool verified) {
            return step_result(c.step(matches_from(matches, "matches"), keypoints_of(current, "current"), verified));
          },
          py::arg("matches"), py::arg("current"), py::arg("verified") = true,
          "The same with matches as an (M, 2) integer array (reference index, current index per row);\n"
          "verified: the matches passed a geometric check (the staged controller never moves otherwise).")
      .def("reset", &sv::Controller::reset, "Forgets the state of earlier steps (staged phases, windows).")
      .def_property_readonly("kind", [](const sv::Controller& c) { return std::string(sv::controller_name(c.options().kind)); });

  py::class_<sv::Moments>(m, "Moments", "The paper's moments of one matched subset, with the error of each feature.")
      .def_readonly("n", &sv::Moments::n, "features in the subset (after dropping invalid ones)")
      .def_readonly("invalid", &sv::Moments::invalid, "pairs dropped for NaN/inf/non-positive scale")
      .def_readonly("delta_gamma", &sv::Moments::delta_gamma, "[rad] eq 4: circular mean of phi^_i - phi_i")
      .def_readonly("depth_estimate", &sv::Moments::depth_estimate, "[m] eq 9: z = z^ mean(sigma^_i / sigma_i); 0 if unknown")
      .def_property_readonly("current", [](const sv::Moments& mo) { return side_dict(mo.current); },
                             "current side (derotated): f_x, f_y, f_z_sigma, f_z_d, f_alpha, f_beta, f_gamma")
      .def_property_readonly("reference", [](const sv::Moments& mo) { return side_dict(mo.reference); }, "reference side")
      .def_property_readonly("error", [](const sv::Moments& mo) {
        py::dict d;
        for (int i = 0; i < sv::kFeatureCount; ++i) d[sv::feature_name(static_cast<sv::Feature>(i))] = mo.error[static_cast<std::size_t>(i)];
        return d;
      }, "e = f - f^ for each feature (e_gamma = -delta_gamma), by name")
      .def_property_readonly("valid", [](const sv::Moments& mo) {
        py::dict d;
        for (int i = 0; i < sv::kFeatureCount; ++i) d[sv::feature_name(static_cast<sv::Feature>(i))] = bool(mo.valid[static_cast<std::size_t>(i)]);
        return d;
      }, "whether each feature could be formed, by name")
      .def_property_readonly("reason", [](const sv::Moments& mo) {
        py::dict d;
        for (int i = 0; i < sv::kFeatureCount; ++i)
          if (!mo.valid[static_cast<std::size_t>(i)]) d[sv::feature_name(static_cast<sv::Feature>(i))] = mo.reason[static_cast<std::size_t>(i)];
        return d;
      }, "why a feature could not be formed, by name");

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
        const auto rows = sv::interaction_rows(mo, sv::DepthModel::uniform(static_cast<std::size_t>(mo.n), depth), focal);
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
      "task_error",
      [](const py::object& X_RC) {
        const sv::TaskError e = sv::task_error(pose_from(X_RC, "X_RC"));
        return py::array_t<double>(6, std::array<double, 6>{e.x_mm, e.y_mm, e.z_mm, e.alpha_deg, e.beta_deg, e.gamma_deg}.data());
      },
      py::arg("X_RC"),
      "The task-space displacement of X_RC (4x4): (x, y, z) [mm], (alpha, beta, gamma) [deg].");
  m.def(
      "integrate_twist",
      [](const py::object& X_WC, const py::object& twist, double dt) {
        return pose_to(sv::integrate_twist(pose_from(X_WC, "X_WC"), vector6_from(twist, "twist"), dt));
      },
      py::arg("X_WC"), py::arg("twist"), py::arg("dt") = 1.0,
      "Applies a camera twist (6, camera frame) for one step of length dt: X_WC exp(twist dt) (4x4).");

  m.attr("REFERENCE_MODEL_FORMAT_VERSION") = sv::kReferenceModelFormatVersion;
}
