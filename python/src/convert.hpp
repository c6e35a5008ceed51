// Conversions between numpy arrays and the servo library's types for the Python module
// (module.cpp, bind_control.cpp): dtype, shape and emptiness checked with TypeError or
// ValueError naming the argument.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <array>
#include <cmath>
#include <cstring>
#include <numbers>
#include <opencv2/core.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "siftservo/servo/controller.hpp"
#include "siftservo/servo/geometry.hpp"
#include "siftservo/servo/identification.hpp"
#include "siftservo/servo/matcher.hpp"
#include "siftservo/servo/moments.hpp"
#include "siftservo/servo/reference_model.hpp"
#include "siftservo/servo/sift_extractor.hpp"
#include "siftservo/servo/task_space.hpp"
#include "siftservo/servo/tracker.hpp"
#include "siftservo/servo/visual_servo.hpp"

namespace siftservo::python {

namespace py = pybind11;
namespace sv = siftservo::servo;

inline std::string shape_of(const py::array& a) {
  std::ostringstream s;
  s << '(';
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s << (i ? ", " : "") << a.shape(i);
  s << (a.ndim() == 1 ? ",)" : ")");
  return s.str();
}

inline std::string dtype_of(const py::array& a) { return py::str(a.dtype()).cast<std::string>(); }

inline py::array as_array(const py::handle& obj, const std::string& what) {
  if (!py::isinstance<py::array>(obj))
    throw py::type_error(what + " must be a numpy array, got " + py::str(py::type::of(obj)).cast<std::string>());
  return py::reinterpret_borrow<py::array>(obj);
}

// An image as a cv::Mat header over the numpy data (kept alive by `data`).
/// The largest image the module takes [px] (as sim's textures and the command line's photos).
constexpr py::ssize_t kMaxImageSide = 16384;
constexpr double kMaxImagePixels = 64.0 * 1024 * 1024;

struct ImageView {
  py::array_t<std::uint8_t, py::array::c_style> data;
  cv::Mat mat;
};

inline ImageView image_from(const py::handle& obj, const std::string& what) {
  const py::array a = as_array(obj, what);
  if (a.dtype().kind() != 'u' || a.dtype().itemsize() != 1)
    throw py::type_error(what + " must be uint8 (8-bit gray, BGR or BGRA), got " + dtype_of(a));
  const bool gray = a.ndim() == 2;
  const bool colour = a.ndim() == 3 && (a.shape(2) == 1 || a.shape(2) == 3 || a.shape(2) == 4);
  if (!gray && !colour)
    throw py::value_error(what + " must have shape (H, W), (H, W, 3) or (H, W, 4), got " + shape_of(a));
  if (a.size() == 0) throw py::value_error(what + " is empty (shape " + shape_of(a) + ")");
  // The limit of every image the project reads (textures, photos), checked before the array is
  // copied or handed to OpenCV: a 100000 x 100000 view would allocate 10 GB there.
  if (a.shape(0) > kMaxImageSide || a.shape(1) > kMaxImageSide ||
      static_cast<double>(a.shape(0)) * static_cast<double>(a.shape(1)) > kMaxImagePixels)
    throw py::value_error(what + " is " + shape_of(a) + ": at most " + std::to_string(kMaxImageSide) +
                          " px a side and 64 Mpx");
  ImageView view{py::array_t<std::uint8_t, py::array::c_style>::ensure(a), {}};
  const int channels = gray ? 1 : static_cast<int>(a.shape(2));
  view.mat =
      cv::Mat(static_cast<int>(a.shape(0)), static_cast<int>(a.shape(1)), CV_8UC(channels), view.data.mutable_data());
  return view;
}

// An (N, 4) float array [u, v, phi, sigma] as keypoints.
/// Keypoints one array may hold (SIFT on a 16384 px frame gives far fewer).
inline constexpr py::ssize_t kMaxKeypoints = 100000;

inline std::vector<sv::Keypoint> keypoints_from(const py::handle& obj, const std::string& what) {
  const py::array a = as_array(obj, what);
  if (a.dtype().kind() != 'f')
    throw py::type_error(what + " must be a float array (u, v, phi, sigma per row), got " + dtype_of(a));
  if (a.ndim() != 2 || a.shape(1) != 4)
    throw py::value_error(what + " must have shape (N, 4): u, v, phi, sigma per row, got " + shape_of(a));
  // More keypoints than any frame gives (a step on 2 million took minutes): refused first.
  if (a.shape(0) > kMaxKeypoints)
    throw py::value_error(what + " has " + std::to_string(a.shape(0)) + " rows: at most " +
                          std::to_string(kMaxKeypoints) + " keypoints");
  const auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  std::vector<sv::Keypoint> out(static_cast<std::size_t>(a.shape(0)));
  const double* p = d.data();
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = {p[4 * i], p[4 * i + 1], p[4 * i + 2], p[4 * i + 3], 0.0F, 0};
  return out;
}

inline py::array_t<double> keypoints_to(const std::vector<sv::Keypoint>& k) {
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
inline std::vector<sv::Keypoint> keypoints_of(const py::handle& obj, const std::string& what) {
  if (py::isinstance<sv::KeypointSet>(obj)) return obj.cast<const sv::KeypointSet&>().keypoints;
  return keypoints_from(obj, what);
}

inline std::vector<sv::Match> matches_from(const py::handle& obj, const std::string& what) {
  const py::array a = as_array(obj, what);
  if (a.dtype().kind() != 'i' && a.dtype().kind() != 'u')
    throw py::type_error(what + " must be an integer array (reference, current index per row), got " + dtype_of(a));
  if (a.ndim() != 2 || a.shape(1) != 2)
    throw py::value_error(what + " must have shape (M, 2): reference index, current index per row, got " + shape_of(a));
  const auto d = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(a);
  std::vector<sv::Match> out(static_cast<std::size_t>(a.shape(0)));
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].reference = static_cast<int>(d.data()[2 * i]);
    out[i].current = static_cast<int>(d.data()[2 * i + 1]);
  }
  return out;
}

inline py::array_t<int> matches_to(const std::vector<sv::Match>& m) {
  py::array_t<int> out({static_cast<py::ssize_t>(m.size()), py::ssize_t{2}});
  auto a = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < m.size(); ++i) {
    a(static_cast<py::ssize_t>(i), 0) = m[i].reference;
    a(static_cast<py::ssize_t>(i), 1) = m[i].current;
  }
  return out;
}

inline cv::Mat descriptors_from(const py::handle& obj, std::size_t rows, const std::string& what) {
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

inline py::array_t<float> descriptors_to(const cv::Mat& d) {
  const cv::Mat f = d.empty() ? cv::Mat(0, 128, CV_32F) : d;
  py::array_t<float> out({static_cast<py::ssize_t>(f.rows), static_cast<py::ssize_t>(f.cols)});
  for (int r = 0; r < f.rows; ++r)
    std::memcpy(out.mutable_data(r, 0), f.ptr<float>(r), static_cast<std::size_t>(f.cols) * sizeof(float));
  return out;
}

inline Eigen::Isometry3d pose_from(const py::handle& obj, const std::string& what) {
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

inline Eigen::Matrix4d pose_to(const Eigen::Isometry3d& X) { return X.matrix(); }

/// A task-space displacement as a (6,) array: (x, y, z) [mm], (alpha, beta, gamma) [deg].
inline py::array_t<double> task_error_to(const sv::TaskError& e) {
  return py::array_t<double>(
      6, std::array<double, 6>{e.x_mm, e.y_mm, e.z_mm, e.alpha_deg, e.beta_deg, e.gamma_deg}.data());
}

inline sv::Vector6d vector6_from(const py::handle& obj, const std::string& what) {
  const py::array a = py::array::ensure(obj);
  if (!a) throw py::type_error(what + " must hold 6 numbers (x, y, z, alpha, beta, gamma)");
  if (a.dtype().kind() != 'f' && a.dtype().kind() != 'i')
    throw py::type_error(what + " must hold 6 numbers, got dtype " + dtype_of(a));
  if (a.size() != 6)
    throw py::value_error(what + " must hold 6 numbers (x, y, z, alpha, beta, gamma), got shape " + shape_of(a));
  const auto d = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  sv::Vector6d v;
  for (int i = 0; i < 6; ++i) v(i) = d.data()[i];
  return v;
}

inline sv::ControllerKind kind_from(const std::string& name) {
  const auto kind = sv::parse_controller(name);
  if (!kind) throw py::value_error("unknown controller '" + name + "' (jacobian, decoupled, weighted, point, staged)");
  return *kind;
}

inline sv::GeometricModel geometric_from(const std::string& name) {
  const auto model = sv::parse_geometric_model(name);
  if (!model) throw py::value_error("unknown geometric model '" + name + "' (none, homography, fundamental)");
  return *model;
}

// Which perception a pipeline step used: "perception" ("edges" for a model tracked by its edges,
// "sift" otherwise) and, for edges, the track's result.
inline void add_perception(py::dict& info, const sv::ServoOutput& out) {
  info["perception"] = out.edge_track ? "edges" : "sift";
  if (out.edge_track) {
    info["edges_ok"] = out.edge_track->ok;
    info["edges_inliers"] = out.edge_track->inliers;
    info["edges_samples"] = out.edge_track->samples;
    info["edges_reason"] = out.edge_track->reason;
  }
}

inline py::dict side_dict(const sv::SideFeatures& s) {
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
inline sv::ControllerOptions controller_options(const std::string& kind, const py::object& gains,
                                                const py::object& saturation, int image_width, int image_height) {
  sv::ControllerOptions options;
  options.kind = kind_from(kind);
  if (!gains.is_none()) options.gains = vector6_from(gains, "gains");
  if (!saturation.is_none()) options.saturation = vector6_from(saturation, "saturation");
  options.staged.image_width = image_width;
  options.staged.image_height = image_height;
  return options;
}

inline py::tuple step_result(const sv::ControlOutput& out) {
  return py::make_tuple(py::array_t<double>(6, out.twist.value.data()), out.diagnostics);
}

}  // namespace siftservo::python
