#include "siftservo/servo/edge_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <tuple>
#include <utility>

namespace siftservo::servo {

namespace {

Eigen::Vector2d project(const Eigen::Vector3d& p, const Intrinsics& k) {
  return {k.fx * p.x() / p.z() + k.cx, k.fy * p.y() / p.z() + k.cy};
}

// Bilinear sample of a CV_32F image; 0 outside.
float sample(const cv::Mat& image, double x, double y) {
  if (!(x >= 0.0 && y >= 0.0 && x < image.cols && y < image.rows)) return 0.0F;  // also NaN
  const int x0 = static_cast<int>(std::floor(x));
  const int y0 = static_cast<int>(std::floor(y));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= image.cols || y0 + 1 >= image.rows) return 0.0F;
  const auto ax = static_cast<float>(x - x0);
  const auto ay = static_cast<float>(y - y0);
  const float* r0 = image.ptr<float>(y0);
  const float* r1 = image.ptr<float>(y0 + 1);
  return (1.0F - ay) * ((1.0F - ax) * r0[x0] + ax * r0[x0 + 1]) + ay * ((1.0F - ax) * r1[x0] + ax * r1[x0 + 1]);
}

// X exp(xi): a perturbation in the frame R (the object's: camera motion leaves its uncertainty as
// it is).
Eigen::Isometry3d exp_right(const Eigen::Isometry3d& X, const Vector6d& xi) {
  Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d w = xi.tail<3>();
  if (w.norm() > 0.0) D.linear() = Eigen::AngleAxisd(w.norm(), w / w.norm()).toRotationMatrix();
  D.translation() = xi.head<3>();
  return X * D;
}

// log of a ( translation, rotation vector ) pair, to first order.
Vector6d log_pose(const Eigen::Isometry3d& D) {
  Vector6d out;
  out.head<3>() = D.translation();
  const Eigen::AngleAxisd aa(D.linear());
  out.tail<3>() = aa.angle() * aa.axis();
  return out;
}

// Tukey's biweight for residual r at scale c.
double tukey(double r, double c) {
  if (std::abs(r) >= c) return 0.0;
  const double q = 1.0 - (r / c) * (r / c);
  return q * q;
}

// d(n . pixel(X exp(xi) P)) / d xi: p = X exp(xi) P moves by R (dv + dw x P).
Eigen::Matrix<double, 1, 6> jacobian_row(const Eigen::Isometry3d& X, const Eigen::Vector3d& P, const Eigen::Vector2d& n,
                                         const Intrinsics& k) {
  const Eigen::Vector3d p = X * P;
  Eigen::Matrix<double, 2, 3> Jp;
  Jp << k.fx / p.z(), 0.0, -k.fx * p.x() / (p.z() * p.z()), 0.0, k.fy / p.z(), -k.fy * p.y() / (p.z() * p.z());
  Eigen::Matrix<double, 3, 6> Jx;
  Jx.leftCols<3>().setIdentity();
  Jx.rightCols<3>() << 0.0, P.z(), -P.y(), -P.z(), 0.0, P.x(), P.y(), -P.x(), 0.0;
  return n.transpose() * Jp * X.linear() * Jx;
}

}  // namespace

Matrix6d EdgeTracker::information_at(const Eigen::Isometry3d& X_CR) const {
  Matrix6d information = Matrix6d::Zero();
  for (const Sample& s : contour(X_CR)) {
    const Eigen::Matrix<double, 1, 6> row = jacobian_row(X_CR, s.P_R, s.normal, intrinsics_);
    information += row.transpose() * row;
  }
  return information / (options_.pixel_sigma * options_.pixel_sigma);
}

std::vector<Keypoint> EdgeModel::keypoints_at(const Eigen::Isometry3d& X_CR, const Intrinsics& intrinsics) const {
  std::vector<Keypoint> out;
  out.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d p = X_CR * points[i];
    const Eigen::Vector3d q = X_CR * (points[i] + 0.005 * directions[i]);
    Keypoint kp;
    if (!(p.z() > 0.0) || !(q.z() > 0.0)) {
      kp.u = kp.v = std::numeric_limits<double>::quiet_NaN();
    } else {
      kp.u = intrinsics.fx * p.x() / p.z();
      kp.v = intrinsics.fy * p.y() / p.z();
      kp.phi = std::atan2(intrinsics.fy * q.y() / q.z() - kp.v, intrinsics.fx * q.x() / q.z() - kp.u);
      kp.sigma = sigma * points[i].z() / p.z();
    }
    kp.response = 1.0F;
    out.push_back(kp);
  }
  return out;
}

void EdgeModel::validate() const {
  const int n = static_cast<int>(vertices.size());
  for (const Eigen::Vector3d& v : vertices)
    if (!v.allFinite()) throw std::invalid_argument("edge model: a vertex is not finite");
  for (const auto& t : triangles)
    for (int i : t)
      if (i < 0 || i >= n) throw std::invalid_argument("edge model: a triangle's vertex index is out of range");
  if (points.size() != directions.size())
    throw std::invalid_argument("edge model: the virtual points and their directions differ in number");
  for (std::size_t i = 0; i < points.size(); ++i)
    if (!points[i].allFinite() || !(points[i].z() > 0.0) || !(std::abs(directions[i].norm() - 1.0) < 1e-6))
      throw std::invalid_argument(
          "edge model: a virtual point is behind the camera or its direction not a unit vector");
  if (!(sigma > 0.0) || !std::isfinite(sigma)) throw std::invalid_argument("edge model: sigma must be positive");
}

EdgeModel make_edge_model(std::vector<Eigen::Vector3d> vertices, std::vector<std::array<int, 3>> triangles,
                          const FacePlane& plane, const Intrinsics& intrinsics, int grid) {
  if (vertices.empty() || triangles.empty()) throw std::invalid_argument("edge model: the mesh is empty");
  if (grid < 2) throw std::invalid_argument("edge model: the grid needs 2 or more points a side");
  double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300;
  for (const Eigen::Vector3d& p : vertices) {
    if (!(p.z() > 0.0)) throw std::invalid_argument("edge model: the mesh is not in front of the reference camera");
    const double u = intrinsics.fx * p.x() / p.z(), v = intrinsics.fy * p.y() / p.z();
    u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
  }
  // The middle 80 % of the mesh's image, within the image.
  const double hw = 0.5 * intrinsics.width, hh = 0.5 * intrinsics.height;
  const double cu = 0.5 * (u0 + u1), cv = 0.5 * (v0 + v1);
  const double su = std::min(0.4 * (u1 - u0), 0.9 * hw), sv = std::min(0.4 * (v1 - v0), 0.9 * hh);
  EdgeModel m;
  m.vertices = std::move(vertices);
  m.triangles = std::move(triangles);
  for (int i = 0; i < grid; ++i)
    for (int j = 0; j < grid; ++j) {
      const double u = cu + su * (2.0 * j / (grid - 1) - 1.0);
      const double v = cv + sv * (2.0 * i / (grid - 1) - 1.0);
      const Eigen::Vector3d p = plane.back_project(u, v, intrinsics.lambda());
      const Eigen::Vector3d q = plane.back_project(u + 1.0, v, intrinsics.lambda());
      if (!p.allFinite() || !q.allFinite() || !(p.z() > 0.0))
        throw std::invalid_argument("edge model: the face plane is not in front of the reference camera");
      m.points.push_back(p);
      m.directions.push_back((q - p).normalized());
    }
  m.validate();
  return m;
}

EdgeTracker::EdgeTracker(EdgeModel model, Intrinsics intrinsics, EdgeTrackerOptions options)
    : model_(std::move(model)), intrinsics_(intrinsics), options_(options) {
  model_.validate();
  intrinsics_.validate();
  if (model_.empty()) throw std::invalid_argument("EdgeTracker: the model has no triangles");
  // Weld coincident vertices (meshes split them at texture seams), so that edges know both faces.
  std::map<std::tuple<long long, long long, long long>, int> index;
  std::vector<int> welded_of(model_.vertices.size());
  for (std::size_t i = 0; i < model_.vertices.size(); ++i) {
    const Eigen::Vector3d& v = model_.vertices[i];
    const auto key = std::make_tuple(std::llround(v.x() * 1e5), std::llround(v.y() * 1e5), std::llround(v.z() * 1e5));
    const auto [it, added] = index.emplace(key, static_cast<int>(welded_.size()));
    if (added) welded_.push_back(v);
    welded_of[i] = it->second;
  }
  std::map<std::pair<int, int>, std::vector<std::pair<int, int>>> adjacent;  // edge -> (face, third vertex)
  for (const auto& t : model_.triangles) {
    const std::array<int, 3> f{welded_of[static_cast<std::size_t>(t[0])], welded_of[static_cast<std::size_t>(t[1])],
                               welded_of[static_cast<std::size_t>(t[2])]};
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) continue;
    const Eigen::Vector3d n = (welded_[f[1]] - welded_[f[0]]).cross(welded_[f[2]] - welded_[f[0]]);
    if (!(n.norm() > 1e-12)) continue;
    const int face = static_cast<int>(faces_.size());
    faces_.push_back(f);
    for (int k = 0; k < 3; ++k) {
      const int a = f[k], b = f[(k + 1) % 3], c = f[(k + 2) % 3];
      adjacent[{std::min(a, b), std::max(a, b)}].emplace_back(face, c);
    }
  }
  const auto normal = [&](int face) {
    const auto& f = faces_[static_cast<std::size_t>(face)];
    return (welded_[f[1]] - welded_[f[0]]).cross(welded_[f[2]] - welded_[f[0]]).normalized();
  };
  const double cos_crease = std::cos(options_.crease_angle);
  for (const auto& [key, faces] : adjacent) {
    Edge e;
    e.a = key.first;
    e.b = key.second;
    if (faces.size() == 2) {
      e.c1 = faces[0].second;
      e.c2 = faces[1].second;
      // Unsigned: a mesh's winding need not be consistent.
      e.always = std::abs(normal(faces[0].first).dot(normal(faces[1].first))) < cos_crease;
    } else {
      e.always = true;  // an open border, or more than two faces
    }
    edges_.push_back(e);
  }
}

bool EdgeTracker::occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& P) const {
  // Moeller-Trumbore along origin -> P; hits within 0.5 mm of P are P's own faces.
  const Eigen::Vector3d d = P - origin;
  const double length = d.norm();
  const double t_max = 1.0 - 5e-4 / length;
  for (const auto& f : faces_) {
    const Eigen::Vector3d& v0 = welded_[f[0]];
    const Eigen::Vector3d e1 = welded_[f[1]] - v0, e2 = welded_[f[2]] - v0;
    const Eigen::Vector3d p = d.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-15) continue;
    const double inv = 1.0 / det;
    const Eigen::Vector3d s = origin - v0;
    const double u = s.dot(p) * inv;
    if (u < 0.0 || u > 1.0) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = d.dot(q) * inv;
    if (v < 0.0 || u + v > 1.0) continue;
    const double t = e2.dot(q) * inv;
    if (t > 1e-6 && t < t_max) return true;
  }
  return false;
}

std::vector<EdgeTracker::Sample> EdgeTracker::contour(const Eigen::Isometry3d& X_CR) const {
  const Eigen::Vector3d o = X_CR.inverse().translation();  // camera centre in R
  struct Candidate {
    Eigen::Vector3d a, b;
    Eigen::Vector2d pa, pb;
    double length;
  };
  std::vector<Candidate> candidates;
  double total = 0.0;
  for (const Edge& e : edges_) {
    const Eigen::Vector3d& a = welded_[static_cast<std::size_t>(e.a)];
    const Eigen::Vector3d& b = welded_[static_cast<std::size_t>(e.b)];
    if (!e.always) {
      // A silhouette edge: both faces on the same side of the plane through the eye and the edge.
      const Eigen::Vector3d m = (a - o).cross(b - o);
      const double s1 = m.dot(welded_[static_cast<std::size_t>(e.c1)] - o);
      const double s2 = m.dot(welded_[static_cast<std::size_t>(e.c2)] - o);
      if (!(s1 * s2 > 0.0)) continue;
    }
    const Eigen::Vector3d ca = X_CR * a, cb = X_CR * b;
    if (!(ca.z() > 1e-3) || !(cb.z() > 1e-3)) continue;
    Candidate c{a, b, project(ca, intrinsics_), project(cb, intrinsics_), 0.0};
    c.length = (c.pb - c.pa).norm();
    if (!(c.length > 1e-6)) continue;
    total += c.length;
    candidates.push_back(c);
  }
  const double step = std::max(options_.sample_step, total / std::max(1, options_.max_samples));
  std::vector<Sample> out;
  const double margin = 3.0;
  double carried = 0.5 * step;  // arc length to the next sample
  for (const Candidate& c : candidates) {
    const Eigen::Vector2d dir = (c.pb - c.pa) / c.length;
    for (double s = carried; s < c.length; s += step) {
      const double f = s / c.length;
      const Eigen::Vector3d P = (1.0 - f) * c.a + f * c.b;
      const Eigen::Vector3d Pc = X_CR * P;
      const Eigen::Vector2d px = project(Pc, intrinsics_);
      if (px.x() < margin || px.y() < margin || px.x() > intrinsics_.width - 1 - margin ||
          px.y() > intrinsics_.height - 1 - margin)
        continue;
      if (occluded(o, P)) continue;
      out.push_back({P, px, Eigen::Vector2d(-dir.y(), dir.x()), (c.b - c.a).normalized()});
    }
    carried = std::fmod(carried - c.length, step);
    if (carried < 0.0) carried += step;
  }
  return out;
}

EdgeTrack EdgeTracker::track(const cv::Mat& image, const Eigen::Isometry3d& X_CR_predicted, bool acquire,
                             const Matrix6d& prior_covariance) const {
  EdgeTrack out;
  out.X_CR = X_CR_predicted;
  if (image.empty() || image.cols != intrinsics_.width || image.rows != intrinsics_.height) {
    out.reason = "edges: the image is not the model camera's size";
    return out;
  }
  cv::Mat gray;
  if (image.channels() == 3)
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4)
    cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  else
    gray = image;
  cv::Mat smooth, gx, gy;
  gray.convertTo(smooth, CV_32F);
  cv::GaussianBlur(smooth, smooth, cv::Size(5, 5), 1.0);
  cv::Sobel(smooth, gx, CV_32F, 1, 0, 3, 1.0 / 8.0);
  cv::Sobel(smooth, gy, CV_32F, 0, 1, 3, 1.0 / 8.0);

  // The prediction as a prior: its information in the fit's units (pixel_sigma^2 P^-1).
  // None given: a weak one (50 mm, 10 deg), which only keeps the fit from wandering along what
  // the contour leaves free.
  Matrix6d prior_information = Matrix6d::Zero();
  {
    Vector6d weak;
    weak << 400.0, 400.0, 400.0, 33.0, 33.0, 33.0;
    prior_information = weak.asDiagonal();
  }
  if (prior_covariance.allFinite() && prior_covariance.norm() > 0.0) {
    const Eigen::LDLT<Matrix6d> ldlt(prior_covariance);
    if (ldlt.info() == Eigen::Success && ldlt.isPositive()) prior_information = ldlt.solve(Matrix6d::Identity());
  }
  const double s2 = options_.pixel_sigma * options_.pixel_sigma;
  Matrix6d data_information = Matrix6d::Zero();
  const double first = acquire ? options_.acquire_radius : options_.search_radius;
  const double radii[3] = {first, std::max(3.0, first / 2.5), 3.0};
  Eigen::Isometry3d X = X_CR_predicted;
  std::vector<double> residuals;
  // The visible contour at the prediction: its visibility (the ray tests) holds for the frame;
  // each round projects the same samples at the pose so far.
  std::vector<Sample> samples = contour(X);
  out.samples = static_cast<int>(samples.size());
  for (double radius : radii) {
    if (radius != radii[0])
      for (Sample& s : samples) {
        const Eigen::Vector3d p = X * s.P_R;
        const Eigen::Vector3d q = X * (s.P_R + 1e-3 * s.direction_R);
        if (!(p.z() > 1e-3) || !(q.z() > 1e-3)) continue;
        s.pixel = project(p, intrinsics_);
        const Eigen::Vector2d d = (project(q, intrinsics_) - s.pixel).normalized();
        if (d.allFinite()) s.normal = Eigen::Vector2d(-d.y(), d.x());
      }
    // Search: each sample's nearest edge along its normal.
    struct Found {
      Eigen::Vector3d P;
      Eigen::Vector2d q, n;
    };
    std::vector<Found> found;
    const int reach = static_cast<int>(std::ceil(radius));
    std::vector<double> g(static_cast<std::size_t>(2 * reach + 1));
    for (const Sample& s : samples) {
      for (int k = -reach; k <= reach; ++k) {
        const Eigen::Vector2d p = s.pixel + k * s.normal;
        g[static_cast<std::size_t>(k + reach)] =
            std::abs(s.normal.x() * sample(gx, p.x(), p.y()) + s.normal.y() * sample(gy, p.x(), p.y()));
      }
      // The nearest local maximum of the gradient that is an edge at all (the prediction is
      // good: the camera's motion is known; a textured face's inner edges lie beyond it), the
      // stronger of two equally near.
      int best = -1;
      for (int k = 1; k + 1 < static_cast<int>(g.size()); ++k) {
        const auto i = static_cast<std::size_t>(k);
        if (g[i] < options_.min_gradient || g[i] < g[i - 1] || g[i] < g[i + 1]) continue;
        const int distance = std::abs(k - reach);
        const int best_distance = std::abs(best - reach);
        if (best < 0 || distance < best_distance ||
            (distance == best_distance && g[i] > g[static_cast<std::size_t>(best)]))
          best = k;
      }
      if (best < 0) continue;
      // Sub-pixel: the parabola through the peak and its neighbours.
      const auto i = static_cast<std::size_t>(best);
      const double den = g[i - 1] - 2.0 * g[i] + g[i + 1];
      const double offset = den < 0.0 ? 0.5 * (g[i - 1] - g[i + 1]) / den : 0.0;
      found.push_back({s.P_R, s.pixel + (best - reach + offset) * s.normal, s.normal});
    }
    if (static_cast<int>(found.size()) < 6) break;
    // Fit: robust Gauss-Newton on the point-to-edge distances.
    for (int it = 0; it < options_.iterations; ++it) {
      residuals.assign(found.size(), 0.0);
      std::vector<Eigen::Matrix<double, 1, 6>> rows(found.size());
      for (std::size_t k = 0; k < found.size(); ++k) {
        const Eigen::Vector3d p = X * found[k].P;
        const Eigen::Vector2d px = project(p, intrinsics_);
        residuals[k] = found[k].n.dot(px - found[k].q);
        rows[k] = jacobian_row(X, found[k].P, found[k].n, intrinsics_);
      }
      std::vector<double> abs_r(residuals.size());
      for (std::size_t k = 0; k < residuals.size(); ++k) abs_r[k] = std::abs(residuals[k]);
      std::nth_element(abs_r.begin(), abs_r.begin() + static_cast<long>(abs_r.size() / 2), abs_r.end());
      const double scale = std::max(0.5, 1.4826 * abs_r[abs_r.size() / 2]);
      const double c = 4.685 * scale;
      Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
      Vector6d b = Vector6d::Zero();
      for (std::size_t k = 0; k < found.size(); ++k) {
        const double w = tukey(residuals[k], c);
        A += w * rows[k].transpose() * rows[k];
        b += w * rows[k].transpose() * residuals[k];
      }
      // The prediction's prior holds what the contour does not constrain (a face cut by the
      // image border, a cylinder's turn about its axis, a box's length when its ends are out of
      // view) where the kinematics and the earlier frames put it.
      data_information = A / s2;
      const Vector6d deviation = log_pose(X_CR_predicted.inverse() * X);
      A += s2 * prior_information;
      b += s2 * prior_information * deviation;
      A.diagonal().array() += 1e-9 * (A.trace() / 6.0 + 1e-12);
      const Vector6d xi = -A.ldlt().solve(b);
      if (!xi.allFinite()) break;
      X = exp_right(X, xi);
      if (xi.head<3>().norm() < 1e-7 && xi.tail<3>().norm() < 1e-7) break;
    }
    // What the last fit kept.
    std::vector<double> abs_r(found.size());
    double sum = 0.0;
    int inliers = 0;
    for (std::size_t k = 0; k < found.size(); ++k) {
      const Eigen::Vector3d p = X * found[k].P;
      const double r = found[k].n.dot(project(p, intrinsics_) - found[k].q);
      if (std::abs(r) < 2.0) sum += r * r, ++inliers;
    }
    out.inliers = inliers;
    out.rms_px = inliers > 0 ? std::sqrt(sum / inliers) : 0.0;
  }
  out.X_CR = X;
  // The posterior: what the samples the fit kept say, and the prior.
  {
    const Matrix6d information = data_information + prior_information;
    const Eigen::LDLT<Matrix6d> ldlt(information);
    out.information = data_information;
    out.covariance = ldlt.info() == Eigen::Success && ldlt.isPositive()
                         ? Matrix6d(ldlt.solve(Matrix6d::Identity()))
                         : Matrix6d(Matrix6d::Identity() * std::numeric_limits<double>::infinity());
  }
  if (!X.matrix().allFinite()) {
    out.X_CR = X_CR_predicted;
    out.reason = "edges: the fit diverged";
    return out;
  }
  if (out.inliers < options_.min_inliers ||
      out.inliers < options_.min_inlier_share * static_cast<double>(std::max(out.samples, 1))) {
    out.reason = "edges: " + std::to_string(out.inliers) + " of " + std::to_string(out.samples) +
                 " contour samples on an image edge";
    return out;
  }
  out.ok = true;
  return out;
}

}  // namespace siftservo::servo
