#include "siftservo/servo/planar_pose.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

namespace siftservo::servo {

Eigen::Vector3d FacePlane::back_project(double u, double v, double lambda) const {
  const Eigen::Vector3d ray(u / lambda, v / lambda, 1.0);
  const double along = normal.dot(ray);
  return ray * (distance / along);
}

Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

namespace {

Eigen::Isometry3d to_isometry(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat Rcv;
  cv::Rodrigues(rvec, Rcv);
  Eigen::Matrix3d R;
  cv::cv2eigen(Rcv, R);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R;
  X.translation() = Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  return X;
}

double rms_error(std::span<const Eigen::Vector3d> p, std::span<const Eigen::Vector2d> uv, const Eigen::Isometry3d& X,
                 double lambda) {
  double sum = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector3d q = X * p[i];
    if (!(q.z() > 0.0)) return std::numeric_limits<double>::infinity();
    sum += (lambda * q.head<2>() / q.z() - uv[i]).squaredNorm();
  }
  return std::sqrt(sum / static_cast<double>(p.size()));
}

// A distance between two poses that weighs 1 rad like 0.1 m (for picking the solution near a prior).
double pose_distance(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  const Eigen::Isometry3d d = a.inverse() * b;
  return d.translation().norm() + 0.1 * Eigen::AngleAxisd(d.linear()).angle();
}

// Levenberg-Marquardt on the reprojection error sum_i |lambda q_xy / q_z - uv_i|^2, q = X p_i,
// over a left perturbation X <- exp(delta) X, delta = (omega, v): the 2 x 6 Jacobian of a point
// is J_pi [-[q]x, I] (its closed form below); the normal equations are 6 x 6, so each iteration is O(n) (OpenCV's
// solvePnPRefineLM forms the 2n x 15 Jacobian of projectPoints, intrinsics and distortion
// included, every iteration: most of the pose's time at 900 points).
Eigen::Isometry3d refine_pose(std::span<const Eigen::Vector3d> p, std::span<const Eigen::Vector2d> uv, double lambda,
                              Eigen::Isometry3d X) {
  const auto cost_of = [&](const Eigen::Isometry3d& T) {
    double c = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Eigen::Vector3d q = T * p[i];
      if (!(q.z() > 0.0)) return std::numeric_limits<double>::infinity();
      c += (lambda * q.head<2>() / q.z() - uv[i]).squaredNorm();
    }
    return c;
  };
  double cost = cost_of(X);
  if (!std::isfinite(cost)) return X;
  double mu = 1e-3;
  for (int iteration = 0; iteration < 30; ++iteration) {
    // The 2 x 6 rows of a point, closed form: lambda times the point's interaction matrix in
    // normalised coordinates, rotation columns first (d(q)/d(omega) = -[q]x, d(q)/dv = I).
    double h[6][6] = {};
    double gr[6] = {};
    for (std::size_t i = 0; i < p.size(); ++i) {
      const Eigen::Vector3d q = X * p[i];
      const double iz = 1.0 / q.z();
      const double x = q.x() * iz;
      const double y = q.y() * iz;
      const double f = lambda * iz;
      const double r0 = lambda * x - uv[i].x();
      const double r1 = lambda * y - uv[i].y();
      const double j0[6] = {-lambda * x * y, lambda * (1.0 + x * x), -lambda * y, f, 0.0, -f * x};
      const double j1[6] = {-lambda * (1.0 + y * y), lambda * x * y, lambda * x, 0.0, f, -f * y};
      for (int a = 0; a < 6; ++a) {
        gr[a] += j0[a] * r0 + j1[a] * r1;
        for (int b = a; b < 6; ++b) h[a][b] += j0[a] * j0[b] + j1[a] * j1[b];
      }
    }
    Eigen::Matrix<double, 6, 6> H;
    Eigen::Matrix<double, 6, 1> g;
    for (int a = 0; a < 6; ++a) {
      g(a) = gr[a];
      for (int b = a; b < 6; ++b) H(a, b) = H(b, a) = h[a][b];
    }
    bool improved = false;
    while (mu < 1e12) {
      Eigen::Matrix<double, 6, 6> A = H;
      A.diagonal() += mu * H.diagonal().cwiseMax(1e-12);
      const Eigen::Matrix<double, 6, 1> delta = -A.ldlt().solve(g);
      if (!delta.allFinite()) break;
      Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
      const double angle = delta.head<3>().norm();
      if (angle > 0.0) step.linear() = Eigen::AngleAxisd(angle, delta.head<3>() / angle).toRotationMatrix();
      step.translation() = delta.tail<3>();
      const Eigen::Isometry3d candidate = step * X;
      const double c = cost_of(candidate);
      if (c < cost) {
        // Converged: the cost fell by less than 1e-12 of itself, or the step is below 1e-12 (m
        // and rad), far below what the pixels resolve.
        const bool converged = cost - c <= 1e-12 * cost || delta.norm() < 1e-12;
        X = candidate;
        cost = c;
        mu = std::max(mu * 0.1, 1e-12);
        improved = !converged;
        break;
      }
      mu *= 10.0;
    }
    if (!improved) break;
  }
  return X;
}

}  // namespace

PlanarPose estimate_planar_pose(std::span<const Eigen::Vector3d> points_R, std::span<const Eigen::Vector2d> image,
                                double lambda, const std::optional<Eigen::Isometry3d>& prior) {
  PlanarPose out;
  out.points = static_cast<int>(points_R.size());
  if (points_R.size() != image.size()) {
    out.reason = "point counts differ";
    return out;
  }
  if (points_R.size() < 4) {
    out.reason = "fewer than 4 points";
    return out;
  }
  if (!(lambda > 0.0) || !std::isfinite(lambda)) {
    out.reason = "focal length not finite and > 0";
    return out;
  }
  for (std::size_t i = 0; i < points_R.size(); ++i) {
    if (!points_R[i].allFinite() || !image[i].allFinite()) {
      out.reason = "non-finite point";
      return out;
    }
  }
  // The points in a frame of their own plane (origin at their centroid, z along the normal of
  // the best-fitting plane): IPPE is given z = 0 points, which it handles best (on an oblique
  // plane in general position OpenCV 4.6's IPPE returned a pose 18 px off in a test here).
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : points_R) centroid += p;
  centroid /= static_cast<double>(points_R.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : points_R) scatter += (p - centroid) * (p - centroid).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  Eigen::Matrix3d R_PR;  // rows: the plane's axes in the reference frame
  R_PR.row(0) = eig.eigenvectors().col(2).transpose();
  R_PR.row(1) = eig.eigenvectors().col(1).transpose();
  R_PR.row(2) = R_PR.row(0).cross(R_PR.row(1));
  if (!(eig.eigenvalues()(1) > 1e-12 * std::max(1.0, eig.eigenvalues()(2)))) {
    out.reason = "the points are collinear";
    return out;
  }
  Eigen::Isometry3d X_PR = Eigen::Isometry3d::Identity();
  X_PR.linear() = R_PR;
  X_PR.translation() = -R_PR * centroid;
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  obj.reserve(points_R.size());
  img.reserve(points_R.size());
  for (std::size_t i = 0; i < points_R.size(); ++i) {
    const Eigen::Vector3d q = X_PR * points_R[i];
    obj.emplace_back(q.x(), q.y(), eig.eigenvalues()(0) < 1e-12 * eig.eigenvalues()(2) ? 0.0 : q.z());
    img.emplace_back(image[i].x(), image[i].y());
  }
  const cv::Matx33d K(lambda, 0.0, 0.0, 0.0, lambda, 0.0, 0.0, 0.0, 1.0);
  try {
    std::vector<Eigen::Isometry3d> candidates;
    // The finite solutions of one OpenCV method.
    auto solve = [&](cv::SolvePnPMethod method) {
      std::vector<cv::Mat> rvecs;
      std::vector<cv::Mat> tvecs;
      cv::solvePnPGeneric(obj, img, K, cv::noArray(), rvecs, tvecs, false, method);
      for (std::size_t k = 0; k < rvecs.size(); ++k) {
        cv::Mat r;
        cv::Mat t;
        rvecs[k].convertTo(r, CV_64F);
        tvecs[k].convertTo(t, CV_64F);
        if (cv::checkRange(r) && cv::checkRange(t)) candidates.push_back(to_isometry(r, t));
      }
    };
    // Points off one plane (per-feature depths of a curved object): SQPnP, the general solver;
    // on a plane IPPE, with SQPnP where it fails (OpenCV 4.6's IPPE returns NaN on some
    // near-degenerate sets).
    const bool flat = eig.eigenvalues()(0) < 1e-6 * eig.eigenvalues()(2);
    if (flat) solve(cv::SOLVEPNP_IPPE);
    if (candidates.empty()) solve(cv::SOLVEPNP_SQPNP);
    if (candidates.empty()) {
      out.reason = "no finite pose (IPPE and SQPnP failed)";
      return out;
    }
    for (auto& X : candidates) X = X * X_PR;  // X_CP -> X_CR
    std::vector<double> err(candidates.size());
    std::size_t best = 0;
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      err[k] = rms_error(points_R, image, candidates[k], lambda);
      if (err[k] < err[best]) best = k;
    }
    if (prior && candidates.size() > 1) {
      // The planar ambiguity: two poses that explain the points about equally well. The one
      // nearer the last pose wins then (the camera moves little between frames).
      for (std::size_t k = 0; k < candidates.size(); ++k)
        if (k != best && err[k] < 1.5 * err[best] + 0.05 &&
            pose_distance(candidates[k], *prior) < pose_distance(candidates[best], *prior))
          best = k;
    }
    // Levenberg-Marquardt refinement of the chosen solution.
    Eigen::Isometry3d X = candidates[best];
    const Eigen::Isometry3d refined = refine_pose(points_R, image, lambda, X);
    if (rms_error(points_R, image, refined, lambda) <= err[best]) X = refined;
    out.X_CR = X;
    out.rms_px = rms_error(points_R, image, X, lambda);
    if (!std::isfinite(out.rms_px)) {
      out.reason = "points behind the camera";
      return out;
    }
    out.valid = true;
  } catch (const cv::Exception& e) {
    out.reason = std::string("pose estimation failed: ") + e.what();
  }
  return out;
}

}  // namespace siftservo::servo
