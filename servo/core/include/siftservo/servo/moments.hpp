// Visual moments of a matched subset of SIFT features (section III of the paper) and their
// interaction matrices (section IV), computed for the current and the reference side of the
// same subset.
//
// Feature vector and the degree of freedom each one mainly controls:
//   f_x, f_y   centroid of the derotated points (eq 6)          -> T_x, T_y
//   f_z_sigma  mean SIFT scale (eq 8)                           -> T_z (decoupled controllers)
//   f_z_d      mean pairwise distance of the points (eq 7)      -> T_z (exact-Jacobian controller)
//   f_alpha    dilation of point pairs weighted by -(v^_i+v^_j) (eq 10) -> omega_alpha
//   f_beta     dilation of point pairs weighted by -(u^_i+u^_j) (eq 11) -> omega_beta
//   f_gamma    circular mean keypoint orientation (eq 3)         -> omega_gamma
//   weighted centroid (eq 15-18): weights that cancel the T_z coupling of f_x, f_y.
//
// Corrections to the printed (OCR) formulas, derived and tested in tests/servo:
//  - eq 4: Delta f_gamma = f^_gamma - f_gamma is computed as the circular mean of the per-feature
//    differences (phi^_i - phi_i). For a rigid image rotation both are equal; the difference form
//    stays defined when the orientations of the subset spread over the circle and eq 3's
//    resultant vanishes.
//  - eq 5 rotates current points by +Delta f_gamma (from +u towards +v); with Delta = f^ - f this
//    maps the current image back onto the reference orientation.
//  - eq 18: the mean is u_bar = sum(u_i)/n (the printed form omits the 1/n); the weights are
//    normalised to sum to one here so that the centroid's gain stays that of a point
//    (sum w_i = var(u)/mean(u^2) before normalisation). The constraint sum w_i u_i = 0 holds
//    either way.
//  - The printed Jacobians use the opposite sign convention (their J = -L for the velocity of
//    the camera, z pointing away from the object), approximate the rate of a pair length by
//    fronto-parallel, equal-depth terms, and print u_i v_i / z where u_i v_i / lambda is meant.
//    The rows here are the exact derivatives of the features as computed, given per-feature
//    depths and inverse-depth gradients; the controllers choose which estimates to feed them.
#pragma once

#include <array>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "siftservo/servo/basic_types.hpp"

namespace siftservo::servo {

/// Names of the error components a controller can use. The error of each is e = f - f^ (current
/// minus reference) except e_gamma = -Delta f_gamma.
enum class Feature : int { kX = 0, kY, kXWeighted, kYWeighted, kZSigma, kZDistance, kAlpha, kBeta, kGamma, kCount };
inline constexpr int kFeatureCount = static_cast<int>(Feature::kCount);
const char* feature_name(Feature f);

struct MomentOptions {
  /// f_alpha, f_beta need three points that are not collinear: the smaller principal axis of
  /// the reference points must be at least this share of the larger one.
  double min_spread_ratio = 0.05;
  /// Below this normalised weight sum (var/mean-square) the weighted centroid falls back to
  /// the plain centroid (a single point, or all points on one column/row).
  double min_weight_sum = 0.05;
  /// Keep, from the one pass over the pairs that forms f_z_d, f_alpha and f_beta, the per-feature
  /// sums their interaction rows need (Moments::current_pair_gradients,
  /// reference_pair_gradients): interaction_rows() is then linear in the number of features.
  /// Off: the rows make a pass of their own when asked. The results are the same either way.
  bool current_pair_gradients = true;
  bool reference_pair_gradients = true;
  /// Form the pair features at all (f_z_d, f_alpha, f_beta: quadratic in the number of
  /// features); off, they are marked not valid ("not computed"). Point IBVS does not use them.
  bool pair_features = true;
};

/// The paper's moments for one side (current or reference) of a matched subset.
struct SideFeatures {
  double f_x = 0.0;        ///< [px] eq 6 (derotated on the current side)
  double f_y = 0.0;        ///< [px]
  double f_z_sigma = 0.0;  ///< [px] eq 8
  double f_z_d = 0.0;      ///< [px] eq 7
  double f_alpha = 0.0;    ///< [px^2] eq 10
  double f_beta = 0.0;     ///< [px^2] eq 11
  double f_gamma = 0.0;    ///< [rad] eq 3 (circular mean)
};

/// Moments of one matched subset, with the error of each feature and why it could not be formed.
struct Moments {
  int n = 0;                                        ///< features in the subset (after dropping invalid ones)
  int invalid = 0;                                  ///< pairs dropped for NaN/inf/non-positive scale
  SideFeatures current;                             ///< current side (u', v' derotated by delta_gamma)
  SideFeatures reference;                           ///< reference side
  double delta_gamma = 0.0;                         ///< [rad] eq 4 (corrected): circular mean of phi^_i - phi_i
  double depth_estimate = 0.0;                      ///< [m] eq 9: z = z^ mean(sigma^_i / sigma_i); 0 if unknown
  std::array<double, kFeatureCount> error{};        ///< e = f - f^ for each Feature (e_gamma = -delta)
  std::array<bool, kFeatureCount> valid{};          ///< feature could be formed
  std::array<std::string, kFeatureCount> reason{};  ///< why not, when !valid
  std::vector<Keypoint> current_points;             ///< the subset, current side (not derotated)
  std::vector<Keypoint> reference_points;           ///< the subset, reference side
  std::vector<Eigen::Vector2d> derotated;           ///< p'_i = R(delta_gamma) p_i, eq 5
  std::vector<double> weights_x;                    ///< normalised eq 18 weights over u'_i
  std::vector<double> weights_y;                    ///< the same over v'_i
  /// Sums over the pairs of each feature's unit vectors to the others (6 per feature), from
  /// which interaction_rows() forms the pair features' rows in O(n); empty when not kept
  /// (MomentOptions::current_pair_gradients). The current side's are over the points as seen.
  std::vector<double> current_pair_gradients;
  /// The same over the reference points (reference_side_moments() hands them on).
  std::vector<double> reference_pair_gradients;
};

/// Gathers the subset named by `matches` (reference index, current index) and computes its
/// moments. Matches that index out of range or carry non-finite values are dropped and counted.
/// z_ref: reference depth [m] used by eq 9 (<= 0: depth_estimate stays 0).
Moments compute_moments(std::span<const Keypoint> reference, std::span<const Keypoint> current,
                        std::span<const Match> matches, double z_ref, const MomentOptions& options = {});

/// Same, for subsets already aligned by index (reference[i] corresponds to current[i]).
Moments compute_moments_aligned(std::span<const Keypoint> reference, std::span<const Keypoint> current, double z_ref,
                                const MomentOptions& options = {});

/// The moments of the reference side of `moments` seen from the reference pose: the same as
/// compute_moments_aligned(moments.reference_points, moments.reference_points, z_ref, options),
/// built from `moments` without a second pass over the pairs (a controller's nominal
/// interaction matrix at the reference pose, every step).
Moments reference_side_moments(const Moments& moments, double z_ref, const MomentOptions& options = {});

/// Depth knowledge fed to the interaction matrices, per feature of the subset (current side):
/// depth Z_i [m] and the gradient of the inverse depth over normalised image coordinates
/// (d(1/Z)/dx, d(1/Z)/dy) [1/m], zero for a locally fronto-parallel surface.
struct DepthModel {
  std::vector<double> depth;
  std::vector<Eigen::Vector2d> inverse_depth_gradient;  ///< empty: zero for all
  /// The same depth for every feature (the paper's assumption, eq 9).
  static DepthModel uniform(std::size_t n, double z);
};

/// Interaction matrix of every feature error of `moments`: d e / dt = L * twist, with the twist of
/// the camera in the camera frame (T_x, T_y, T_z, omega_x, omega_y, omega_z); lambda = focal length
/// [px]. Rows of features that are not valid are zero.
std::array<RowVector6d, kFeatureCount> interaction_rows(const Moments& moments, const DepthModel& depth, double lambda);

/// The interaction matrix as printed in section IV (signs converted to this library's convention):
/// one depth z for all features, f_x, f_y as the mean point Jacobian of the derotated points with no
/// omega_z column, pair lengths approximated as isotropic scalings l_ij (T_z / z + y_ij w_x - x_ij w_y),
/// and f_gamma decoupled (-omega_z). Kept for comparison with the exact rows above.
std::array<RowVector6d, kFeatureCount> paper_interaction_rows(const Moments& moments, double z, double lambda);

/// Classical 2x6 interaction matrix of an image point (u, v) [px, relative to the principal point]
/// at depth z [m]: d(u, v)/dt = L * twist.
Eigen::Matrix<double, 2, 6> point_interaction(double u, double v, double z, double lambda);

/// Rate of a keypoint orientation, d phi / dt = row * twist, for a point at normalised image
/// position (x, y), inverse depth rho = 1/Z and inverse-depth gradient (a, b) over (x, y).
RowVector6d orientation_interaction(double x, double y, double phi, double rho, double a, double b);

}  // namespace siftservo::servo
