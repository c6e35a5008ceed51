#include "siftservo/servo/identification.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core.hpp>
#include <sstream>
#include <stdexcept>

#include "siftservo/servo/geometry.hpp"
#include "siftservo/servo/matcher.hpp"

namespace siftservo::servo {
namespace {

// The view's epipolar relation to the reference camera: fundamental matrix or, for a view
// without translation, the infinite homography.
struct EpipolarGeometry {
  bool pure_rotation = false;
  Eigen::Matrix3d matrix;  // F (x_V^T F x_R = 0) or H (x_V ~ H x_R)
};

EpipolarGeometry make_geometry(const Eigen::Isometry3d& X_RV, const Intrinsics& intrinsics) {
  const Eigen::Matrix3d R = X_RV.linear().transpose();  // R_VR
  const Eigen::Vector3d t = -R * X_RV.translation();    // t_VR: P_V = R P_R + t
  const Eigen::Matrix3d K = intrinsics.matrix();
  const Eigen::Matrix3d K_inv = K.inverse();
  EpipolarGeometry geometry;
  if (t.norm() < 1e-9) {
    geometry.pure_rotation = true;
    geometry.matrix = K * R * K_inv;
  } else {
    const Eigen::Matrix3d E = skew(t) * R;
    geometry.matrix = K_inv.transpose() * E * K_inv;
  }
  return geometry;
}

double distance_to(const EpipolarGeometry& geometry, const Eigen::Vector2d& x_R, const Eigen::Vector2d& x_V) {
  const Eigen::Vector3d reference(x_R.x(), x_R.y(), 1.0);
  if (geometry.pure_rotation) {
    const Eigen::Vector3d predicted = geometry.matrix * reference;
    if (!(std::abs(predicted.z()) > 0.0)) return std::numeric_limits<double>::infinity();
    return (predicted.hnormalized() - x_V).norm();
  }
  const Eigen::Vector3d line = geometry.matrix * reference;
  const double norm = line.head<2>().norm();
  if (!(norm > 0.0)) return std::numeric_limits<double>::infinity();
  return std::abs(line.dot(Eigen::Vector3d(x_V.x(), x_V.y(), 1.0))) / norm;
}

void check_input(const KeypointSet& set, const char* what) {
  if (set.descriptors.rows != static_cast<int>(set.size()) || (set.size() > 0 && set.descriptors.type() != CV_32F)) {
    std::ostringstream message;
    message << "identify_features: " << what << " has " << set.size() << " keypoints but " << set.descriptors.rows
            << " descriptor rows of type " << cv::typeToString(set.descriptors.type());
    throw std::invalid_argument(message.str());
  }
}

// Stage (a): flags the candidates that have a too similar partner.
std::vector<bool> find_ambiguous(const cv::Mat& descriptors, const IdentificationOptions& options) {
  const int n = descriptors.rows;
  std::vector<bool> ambiguous(static_cast<std::size_t>(n), false);
  if (n < 2) return ambiguous;
  // All pairwise distances (the candidate set is a few hundred at most).
  cv::Mat distances(n, n, CV_64F);
  for (int i = 0; i < n; ++i) {
    distances.at<double>(i, i) = 0.0;
    for (int j = i + 1; j < n; ++j) {
      const double d = cv::norm(descriptors.row(i), descriptors.row(j), cv::NORM_L2);
      distances.at<double>(i, j) = d;
      distances.at<double>(j, i) = d;
    }
  }
  // Threshold from the absolute option and the median nearest-neighbour distance.
  std::vector<double> nearest(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i != j)
        nearest[static_cast<std::size_t>(i)] =
            std::min(nearest[static_cast<std::size_t>(i)], distances.at<double>(i, j));
    }
  }
  std::vector<double> sorted = nearest;
  std::sort(sorted.begin(), sorted.end());
  const std::size_t half = sorted.size() / 2;
  const double median = sorted.size() % 2 == 1 ? sorted[half] : 0.5 * (sorted[half - 1] + sorted[half]);
  const double threshold = std::max(options.ambiguity_distance, options.ambiguity_median_ratio * median);
  std::vector<double> norms(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) norms[static_cast<std::size_t>(i)] = cv::norm(descriptors.row(i), cv::NORM_L2);
  // Both members of every too-close pair go.
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const double pair_threshold =
          std::max(threshold, options.ambiguity_norm_ratio * 0.5 *
                                  (norms[static_cast<std::size_t>(i)] + norms[static_cast<std::size_t>(j)]));
      if (distances.at<double>(i, j) < pair_threshold) {
        ambiguous[static_cast<std::size_t>(i)] = true;
        ambiguous[static_cast<std::size_t>(j)] = true;
      }
    }
  }
  return ambiguous;
}

KeypointSet subset(const KeypointSet& set, const std::vector<int>& rows) {
  KeypointSet result;
  result.descriptors =
      cv::Mat(static_cast<int>(rows.size()), set.descriptors.cols > 0 ? set.descriptors.cols : 128, CV_32F);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    result.keypoints.push_back(set.keypoints[static_cast<std::size_t>(rows[k])]);
    set.descriptors.row(rows[k]).copyTo(result.descriptors.row(static_cast<int>(k)));
  }
  return result;
}

}  // namespace

double epipolar_distance(const Eigen::Vector2d& x_R, const Eigen::Vector2d& x_V, const Eigen::Isometry3d& X_RV,
                         const Intrinsics& intrinsics) {
  return distance_to(make_geometry(X_RV, intrinsics), x_R, x_V);
}

ReferenceModel identify_features(const KeypointSet& reference, const Intrinsics& intrinsics, double z_ref,
                                 const std::vector<VerificationView>& views, const IdentificationOptions& options) {
  // Input checks, printing the offending values.
  if (!(z_ref > 0.0) || !std::isfinite(z_ref) || options.ambiguity_distance < 0.0 ||
      options.ambiguity_median_ratio < 0.0 || !(options.ambiguity_norm_ratio >= 0.0) || !(options.match_ratio > 0.0) ||
      !(options.orientation_tolerance >= 0.0) || !(options.epipolar_threshold >= 0.0) ||
      !(options.min_view_share >= 0.0 && options.min_view_share <= 1.0)) {
    std::ostringstream message;
    message << "identify_features: invalid input: z_ref=" << z_ref
            << " ambiguity_distance=" << options.ambiguity_distance
            << " ambiguity_median_ratio=" << options.ambiguity_median_ratio
            << " ambiguity_norm_ratio=" << options.ambiguity_norm_ratio << " match_ratio=" << options.match_ratio
            << " orientation_tolerance=" << options.orientation_tolerance
            << " epipolar_threshold=" << options.epipolar_threshold << " min_view_share=" << options.min_view_share;
    throw std::invalid_argument(message.str());
  }
  check_input(reference, "the reference set");
  for (const VerificationView& view : views) check_input(view.keypoints, "a verification view");

  ReferenceModel model;
  model.intrinsics = intrinsics;
  model.z_ref = z_ref;
  model.report.candidates = static_cast<int>(reference.size());

  // Stage (a): drop ambiguous candidates.
  const std::vector<bool> ambiguous = find_ambiguous(reference.descriptors, options);
  std::vector<int> kept;
  for (std::size_t i = 0; i < reference.size(); ++i) {
    if (!ambiguous[i]) kept.push_back(static_cast<int>(i));
  }
  model.report.after_ambiguity = static_cast<int>(kept.size());
  const KeypointSet candidates = subset(reference, kept);

  // Stage (b): verify in each view by orientation and the epipolar constraint.
  std::vector<FeatureStats> stats(kept.size());
  // Depth along each candidate's reference ray from the views it passed in (least squares over
  // the views' two projection equations, linear in the depth): sums of a^2 and a b.
  std::vector<double> depth_aa(kept.size(), 0.0), depth_ab(kept.size(), 0.0);
  for (std::size_t k = 0; k < kept.size(); ++k) stats[k].candidate_index = kept[k];
  MatcherOptions matcher_options;
  matcher_options.ratio = options.match_ratio;
  matcher_options.orientation_filter = false;               // applied below, so that it can be counted
  matcher_options.geometric_model = GeometricModel::kNone;  // the epipolar check below does this
  matcher_options.orientation_tolerance = options.orientation_tolerance;
  const Matcher matcher(matcher_options);
  for (const VerificationView& view : views) {
    ViewReport view_report;
    const MatchResult matched = matcher.match(candidates, view.keypoints);
    view_report.matched = static_cast<int>(matched.matches.size());
    view_report.rotation = matched.report.rotation;
    const EpipolarGeometry geometry = make_geometry(view.X_RV, intrinsics);
    for (const Match& m : matched.matches) {
      const Keypoint& r = candidates.keypoints[static_cast<std::size_t>(m.reference)];
      const Keypoint& q = view.keypoints.keypoints[static_cast<std::size_t>(m.current)];
      FeatureStats& feature = stats[static_cast<std::size_t>(m.reference)];
      ++feature.views_matched;
      if (std::abs(wrap_angle(q.phi - r.phi - view_report.rotation)) > options.orientation_tolerance) {
        ++view_report.rejected_orientation;
        continue;
      }
      const Eigen::Vector2d x_R(r.u + intrinsics.cx, r.v + intrinsics.cy);
      const Eigen::Vector2d x_V(q.u + intrinsics.cx, q.v + intrinsics.cy);
      if (!(distance_to(geometry, x_R, x_V) <= options.epipolar_threshold)) {
        ++view_report.rejected_epipolar;
        continue;
      }
      ++view_report.passed;
      ++feature.views_passed;
      {
        // P = z (x_n, y_n, 1) in R; p_V = R_VR P + t_V. Parallax-free views (no translation)
        // add nothing.
        const Eigen::Matrix3d R = view.X_RV.linear().transpose();
        const Eigen::Vector3d t = -R * view.X_RV.translation();
        if (t.norm() > 1e-6) {
          const Eigen::Vector3d ray(r.u / intrinsics.fx, r.v / intrinsics.fy, 1.0);
          const Eigen::Vector3d Rr = R * ray;
          const double xn = q.u / intrinsics.fx, yn = q.v / intrinsics.fy;
          const double a1 = xn * Rr.z() - Rr.x(), b1 = xn * t.z() - t.x();
          const double a2 = yn * Rr.z() - Rr.y(), b2 = yn * t.z() - t.y();
          depth_aa[static_cast<std::size_t>(m.reference)] += a1 * a1 + a2 * a2;
          depth_ab[static_cast<std::size_t>(m.reference)] += a1 * b1 + a2 * b2;
        }
      }
    }
    model.report.views.push_back(view_report);
  }

  // Stage (c): keep candidates that passed in enough views (all of them without views).
  const double required = options.min_view_share * static_cast<double>(views.size());
  std::vector<int> verified;
  for (std::size_t k = 0; k < kept.size(); ++k) {
    if (static_cast<double>(stats[k].views_passed) >= required - 1e-9) {
      verified.push_back(static_cast<int>(k));
      model.stats.push_back(stats[k]);
    }
  }
  model.features = subset(candidates, verified);
  model.report.after_verification = static_cast<int>(verified.size());

  // Structure: the verified features' depths and whether they fit one plane.
  std::vector<Eigen::Vector3d> points;
  for (const int k : verified) {
    const auto ku = static_cast<std::size_t>(k);
    // Parallax of at least ~1e-4 per unit depth in total: else the depth is unknown.
    const double z = depth_aa[ku] > 1e-8 ? -depth_ab[ku] / depth_aa[ku] : std::numeric_limits<double>::quiet_NaN();
    model.depths.push_back(z > 0.0 && std::isfinite(z) ? z : std::numeric_limits<double>::quiet_NaN());
    if (std::isfinite(model.depths.back())) {
      const Keypoint& r = candidates.keypoints[ku];
      points.push_back(model.depths.back() * Eigen::Vector3d(r.u / intrinsics.fx, r.v / intrinsics.fy, 1.0));
    }
  }
  if (points.size() >= 4) {
    // Least-squares plane, then again over the points within 3 robust sigmas of it (a feature
    // matched in views of little parallax has a poor depth; it must not make a flat face look
    // curved). A curved face spreads every point, not a few: its rms stays.
    const auto fit = [](const std::vector<Eigen::Vector3d>& p, Eigen::Vector3d& centroid, Eigen::Vector3d& normal) {
      centroid.setZero();
      for (const auto& q : p) centroid += q;
      centroid /= static_cast<double>(p.size());
      Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
      for (const auto& q : p) scatter += (q - centroid) * (q - centroid).transpose();
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
      normal = eig.eigenvectors().col(0);
      return std::sqrt(std::max(0.0, eig.eigenvalues()(0)) / static_cast<double>(p.size()));
    };
    Eigen::Vector3d centroid, normal;
    model.plane_rms = fit(points, centroid, normal);
    std::vector<double> distance;
    for (const auto& q : points) distance.push_back(std::abs(normal.dot(q - centroid)));
    std::vector<double> sorted = distance;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    const double robust_sigma = 1.4826 * sorted[sorted.size() / 2];
    std::vector<Eigen::Vector3d> inliers;
    for (std::size_t k = 0; k < points.size(); ++k)
      if (distance[k] <= 3.0 * robust_sigma) inliers.push_back(points[k]);
    if (inliers.size() >= 4 && inliers.size() < points.size()) model.plane_rms = fit(inliers, centroid, normal);
    model.planar = model.plane_rms <= options.planar_tolerance * z_ref;
  }
  if (views.empty()) model.depths.clear();
  return model;
}

ReferenceModel identify_features(const cv::Mat& reference_image, const Intrinsics& intrinsics, double z_ref,
                                 const std::vector<VerificationImage>& views, const SiftExtractor& extractor,
                                 const IdentificationOptions& options) {
  std::vector<VerificationView> extracted;
  extracted.reserve(views.size());
  for (const VerificationImage& view : views) {
    extracted.push_back(VerificationView{extractor.extract(view.image, intrinsics), view.X_RV});
  }
  return identify_features(extractor.extract(reference_image, intrinsics), intrinsics, z_ref, extracted, options);
}

}  // namespace siftservo::servo

namespace siftservo::servo {

std::vector<Eigen::Isometry3d> reference_view_poses(const FacePlane& plane, const std::vector<double>& tilts,
                                                    int azimuths, double distance) {
  if (!(plane.distance > 0.0) || !(std::abs(plane.normal.norm() - 1.0) < 1e-6) || !(plane.normal.z() > 0.0))
    throw std::invalid_argument("reference_view_poses: the face plane must face the reference camera");
  if (azimuths < 1 || !(distance > 0.0) || !std::isfinite(distance))
    throw std::invalid_argument("reference_view_poses: azimuths must be >= 1 and distance > 0");
  const Eigen::Vector3d& n = plane.normal;
  const Eigen::Vector3d centre(0.0, 0.0, plane.distance / n.z());  // the optical axis meets the face
  const double D = distance * centre.norm();
  Eigen::Vector3d e1 = Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(n) * n;
  e1.normalize();
  const Eigen::Vector3d e2 = n.cross(e1);
  std::vector<Eigen::Isometry3d> poses;
  for (double tilt : tilts) {
    if (!std::isfinite(tilt) || tilt <= 0.0 || tilt >= std::numbers::pi / 2)
      throw std::invalid_argument("reference_view_poses: tilts must be in (0, 90) deg");
    for (int k = 0; k < azimuths; ++k) {
      const double a = 2.0 * std::numbers::pi * k / azimuths;
      const Eigen::Vector3d towards = std::cos(tilt) * n + std::sin(tilt) * (std::cos(a) * e1 + std::sin(a) * e2);
      const Eigen::Vector3d p = centre - D * towards;
      const Eigen::Vector3d z = towards;
      Eigen::Vector3d x = Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX().dot(z) * z;
      if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitY().dot(z) * z;
      x.normalize();
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.linear().col(0) = x;
      X.linear().col(1) = z.cross(x);
      X.linear().col(2) = z;
      X.translation() = p;
      poses.push_back(X);
    }
  }
  return poses;
}

std::uint64_t teach_reference_views(ReferenceModel& model, const ViewRenderer& render,
                                    const ReferenceViewTeaching& teaching, const SiftExtractor& extractor,
                                    const IdentificationOptions& options, std::uint64_t first_frame) {
  std::uint64_t frame = first_frame;
  if (teaching.tilts.empty() || model.features.keypoints.empty()) return frame;
  const auto poses = reference_view_poses(model.face_plane(), teaching.tilts, teaching.azimuths, teaching.distance);
  for (const Eigen::Isometry3d& X_RV : poses) {
    std::vector<VerificationImage> around;
    for (const Eigen::Isometry3d& X_VW : teaching.verification) around.push_back({render(X_RV, X_VW, ++frame), X_VW});
    ReferenceView view =
        identify_reference_view(render(X_RV, std::nullopt, ++frame), X_RV, around, model, extractor, options);
    if (static_cast<int>(view.features.size()) >= teaching.min_features) model.views.push_back(std::move(view));
  }
  return frame;
}

ReferenceView identify_reference_view(const cv::Mat& image, const Eigen::Isometry3d& X_RV,
                                      const std::vector<VerificationImage>& views, const ReferenceModel& model,
                                      const SiftExtractor& extractor, const IdentificationOptions& options,
                                      double margin) {
  const FacePlane plane_R = model.face_plane();
  const FacePlane plane_V = plane_R.in_frame(X_RV);
  if (!(plane_V.distance > 0.0))
    throw std::invalid_argument("identify_reference_view: the view is behind the face plane");
  const double lambda = model.intrinsics.lambda();
  const double z_view = plane_V.distance / std::max(plane_V.normal.z(), 1e-3);  // along the optical axis
  const ReferenceModel identified = identify_features(image, model.intrinsics, z_view, views, extractor, options);

  // Where the reference view saw the object.
  double u0 = std::numeric_limits<double>::infinity(), u1 = -u0, v0 = u0, v1 = -u0;
  for (const Keypoint& k : model.features.keypoints) {
    u0 = std::min(u0, k.u);
    u1 = std::max(u1, k.u);
    v0 = std::min(v0, k.v);
    v1 = std::max(v1, k.v);
  }
  const double mu = margin * (u1 - u0);
  const double mv = margin * (v1 - v0);
  ReferenceView out;
  out.X_RV = X_RV;
  std::vector<int> keep;
  for (std::size_t i = 0; i < identified.features.size(); ++i) {
    const Keypoint& k = identified.features.keypoints[i];
    const Eigen::Vector3d ray(k.u / lambda, k.v / lambda, 1.0);
    if (!(plane_V.normal.dot(ray) > 1e-6)) continue;  // the ray does not meet the face in front
    const Eigen::Vector3d P_R = X_RV * plane_V.back_project(k.u, k.v, lambda);
    if (!(P_R.z() > 0.0)) continue;
    const double u = lambda * P_R.x() / P_R.z();
    const double v = lambda * P_R.y() / P_R.z();
    if (u < u0 - mu || u > u1 + mu || v < v0 - mv || v > v1 + mv) continue;
    keep.push_back(static_cast<int>(i));
  }
  out.features.descriptors =
      cv::Mat(static_cast<int>(keep.size()),
              identified.features.descriptors.cols > 0 ? identified.features.descriptors.cols : 128, CV_32F);
  for (std::size_t j = 0; j < keep.size(); ++j) {
    out.features.keypoints.push_back(identified.features.keypoints[static_cast<std::size_t>(keep[j])]);
    identified.features.descriptors.row(keep[j]).copyTo(out.features.descriptors.row(static_cast<int>(j)));
  }
  return out;
}

int choose_first_octave(const KeypointSet& verified, double max_share, int min_remaining, double* share) {
  int doubled = 0;
  for (const Keypoint& k : verified.keypoints)
    if (static_cast<signed char>(k.octave & 255) < 0) ++doubled;
  const int n = static_cast<int>(verified.keypoints.size());
  const double s = n > 0 ? static_cast<double>(doubled) / n : 0.0;
  if (share != nullptr) *share = s;
  return n > 0 && s <= max_share && n - doubled >= min_remaining ? 0 : -1;
}

ReferenceModel identify_features_adaptive(const cv::Mat& reference_image, const cv::Mat& reference_mask,
                                          const Intrinsics& intrinsics, double z_ref,
                                          const std::vector<VerificationImage>& views, const SiftOptions& sift,
                                          const IdentificationOptions& options, const SiftAdaptation& adaptation,
                                          std::vector<SiftTrial>* trials) {
  if (adaptation.enabled && (!(adaptation.step > 0.0 && adaptation.step < 1.0) ||
                             !(adaptation.min_contrast_threshold > 0.0) || adaptation.target_features < 1))
    throw std::invalid_argument(
        "identify_features_adaptive: step must be in (0, 1), min_contrast_threshold > 0, "
        "target_features >= 1");
  const auto run = [&](const SiftSettings& settings, SiftTrial& trial) {
    SiftOptions masked = with_settings(sift, settings);
    masked.mask = reference_mask;
    const KeypointSet candidates = SiftExtractor(masked).extract(reference_image, intrinsics);
    const SiftExtractor extractor(with_settings(sift, settings));
    std::vector<VerificationView> features;
    features.reserve(views.size());
    for (const VerificationImage& v : views) features.push_back({extractor.extract(v.image, intrinsics), v.X_RV});
    ReferenceModel model = identify_features(candidates, intrinsics, z_ref, features, options);
    model.sift = settings;
    trial = {settings, model.report.candidates, model.report.after_verification};
    if (trials) trials->push_back(trial);
    return model;
  };
  SiftSettings settings = settings_of(sift);
  SiftTrial trial;
  ReferenceModel best = run(settings, trial);
  if (!adaptation.enabled) {
    if (best.sift) best.sift->first_octave = choose_first_octave(best.features);
    return best;
  }
  int best_count = trial.verified;
  while (best_count < adaptation.target_features &&
         settings.contrast_threshold * adaptation.step >= adaptation.min_contrast_threshold * (1.0 - 1e-9)) {
    settings.contrast_threshold *= adaptation.step;
    ReferenceModel model = run(settings, trial);
    if (trial.verified > best_count) {
      best_count = trial.verified;
      best = std::move(model);
    }
  }
  if (best_count < adaptation.target_features && adaptation.max_octave_layers > settings.n_octave_layers) {
    settings.n_octave_layers = adaptation.max_octave_layers;
    ReferenceModel model = run(settings, trial);
    if (trial.verified > best_count) best = std::move(model);
  }
  if (best.sift) best.sift->first_octave = choose_first_octave(best.features);
  return best;
}

std::string describe_trials(const std::vector<SiftTrial>& trials, const SiftSettings& chosen, int target_features) {
  std::ostringstream os;
  os << "SIFT";
  for (std::size_t k = 0; k < trials.size(); ++k) {
    os << (k == 0 ? " contrast " : ", ") << trials[k].settings.contrast_threshold;
    if (k > 0 && trials[k].settings.n_octave_layers != trials[k - 1].settings.n_octave_layers)
      os << " with " << trials[k].settings.n_octave_layers << " layers";
    os << ": " << trials[k].verified << " verified";
  }
  os << " (target " << target_features << "): ";
  if (trials.size() <= 1)
    os << "kept";
  else
    os << "chose";
  os << " contrast " << chosen.contrast_threshold << ", " << chosen.n_octave_layers << " layers";
  return os.str();
}

}  // namespace siftservo::servo
