#include "siftservo/servo/planar_pose.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <limits>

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
    // Levenberg-Marquardt refinement of the chosen solution (in the plane's frame).
    const Eigen::Isometry3d X0 = candidates[best] * X_PR.inverse();
    cv::Mat R0;
    cv::eigen2cv(Eigen::Matrix3d(X0.linear()), R0);
    cv::Mat rvec;
    cv::Rodrigues(R0, rvec);
    cv::Mat tvec = (cv::Mat_<double>(3, 1) << X0.translation().x(), X0.translation().y(), X0.translation().z());
    cv::solvePnPRefineLM(obj, img, K, cv::noArray(), rvec, tvec);
    Eigen::Isometry3d X = candidates[best];
    if (cv::checkRange(rvec) && cv::checkRange(tvec)) {
      const Eigen::Isometry3d refined = to_isometry(rvec, tvec) * X_PR;
      if (rms_error(points_R, image, refined, lambda) <= err[best]) X = refined;
    }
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
