// Visual servo controllers over a matched subset of SIFT features (section IV of the paper) and the
// classical point-feature baseline. Each step maps the current frame's matched keypoints to a camera
// twist in the camera frame, plus diagnostics.
//
//  - kJacobian  : exact inverse-Jacobian controller (eq 13) over (f_x, f_y, f_z_d, f_alpha, f_beta,
//                 f_gamma), the interaction matrix evaluated online with one depth for all features
//                 recovered from their scales (eq 9).
//  - kDecoupled : one feature per degree of freedom (f_x, f_y, f_z_sigma, f_alpha, f_beta, f_gamma),
//                 constant gains, per-axis saturation. The gains are normalised by the nominal
//                 diagonal of the interaction matrix at the reference pose (the paper's K_x..K_gamma),
//                 evaluated on the reference side of the current subset at z_ref, so a gain of 0.2
//                 removes about 20 % of each error per step whatever subset is matched.
//  - kWeighted  : kDecoupled with the dynamically weighted centroid (eq 15-18) for x and y.
//  - kPoint     : classical IBVS on the matched points (pseudo-inverse of the stacked 2n x 6
//                 interaction matrix), the depth of each point from its scale, the matrix at the
//                 current, the desired or the mean of both.
//  - kStaged    : large-view servoing from anywhere above the object, in three phases:
//                 search (no verified matches yet: the optical axis sweeps an outward spiral),
//                 coarse (object-centred position-based servoing from the planar pose of the
//                 verified matches: the object's centre moves on a straight image line, so it
//                 stays in view) and fine (the paper's moment controller, StagedOptions::fine,
//                 below a few mm and degrees). It moves only on matches the geometric check has
//                 verified; its residual estimate is the planar pose, robust over a short window.
//
// Each law is its own class behind ControlLaw: MomentLaw (kJacobian, kDecoupled, kWeighted) and
// PointLaw (kPoint) share SubsetLaw's path over one matched subset; StagedLaw (kStaged) has its
// own options, views, face plane and depths. Controller picks one by ControllerOptions::kind.
#pragma once

#include <array>
#include <deque>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "siftservo/servo/basic_types.hpp"
#include "siftservo/servo/confidence.hpp"
#include "siftservo/servo/moments.hpp"
#include "siftservo/servo/planar_pose.hpp"

namespace siftservo::servo {

enum class ControllerKind { kJacobian, kDecoupled, kWeighted, kPoint, kStaged };
enum class PointJacobian { kCurrent, kDesired, kMean };
/// Which interaction matrix the kJacobian controller inverts: the exact derivative of the features
/// (with one depth for all, from eq 9), or the approximation printed in section IV.
enum class JacobianModel { kExact, kPaper };

const char* controller_name(ControllerKind kind);

/// What one control step did (Diagnostics::status).
enum class StepStatus {
  kOk,      ///< a twist computed from valid features
  kHold,    ///< zero twist, for Diagnostics::hold_reason
  kSearch,  ///< the staged controller's search turns the camera (no residual yet)
};

/// Why a step holds still (Diagnostics::hold_reason).
enum class HoldReason {
  kNone,                 ///< the step does not hold
  kNoMatches,            ///< no matched features (or none valid)
  kTooFewPoints,         ///< point IBVS needs 3 or more points
  kSingularMatrix,       ///< the interaction matrix to invert is singular
  kNonFiniteTwist,       ///< the law produced NaN or inf (never handed to the arm)
  kImplausibleResidual,  ///< a handful of features gave a residual estimate that is not credible
  kNoReferenceView,      ///< kStaged: the matches name a reference view the law does not have
  kSearchGaveUp,         ///< kStaged: the search tilted beyond SearchOptions::max_tilt
  kTooFewVerified,       ///< kStaged: fewer verified matches than StagedOptions::min_matches
  kPoseFailed,           ///< kStaged: the planar pose of the matches could not be estimated
};

/// The staged controller's phase (Diagnostics::phase); kNone for the other controllers.
enum class Phase { kNone, kSearch, kCoarse, kFine, kHold };

/// "ok", "hold", "search".
[[nodiscard]] const char* to_string(StepStatus status);
/// "none", "no matches", "too few points", ... (one short phrase per reason).
[[nodiscard]] const char* to_string(HoldReason reason);
/// "search", "coarse", "fine", "hold"; "" for Phase::kNone (the logs' empty phase column).
[[nodiscard]] const char* to_string(Phase phase);

/// Per-axis median of a window of residual estimates (the upper of the two middle values for an
/// even count); zero for an empty window. The staged controller's and the episode's convergence
/// residual.
[[nodiscard]] Vector6d per_axis_median(const std::deque<Vector6d>& window);
/// Parses "jacobian", "decoupled", "weighted", "point", "staged"; std::nullopt otherwise.
std::optional<ControllerKind> parse_controller(const std::string& name);

/// Coarse-to-fine feature budget: few features while the error is large, more near convergence.
/// Disabled when max_features == 0. The number used is interpolated between min_features (at a
/// normalised error >= coarse_error) and max_features (at zero error); features are taken in
/// reference order (the reference model ranks its features by stability).
struct FeatureBudget {
  int min_features = 8;
  int max_features = 0;
  double coarse_error = 1.0;  ///< normalised error (see Diagnostics::normalised_error)
};

/// Acquisition: while nothing verified is in view, the optical axis sweeps an Archimedean spiral
/// about the start axis (tilt grows by `pitch` per turn, `step` of arc per control step).
struct SearchOptions {
  double step = 15.0 * std::numbers::pi / 180.0;      ///< [rad] arc per step
  double pitch = 30.0 * std::numbers::pi / 180.0;     ///< [rad] tilt added per turn
  double max_tilt = 80.0 * std::numbers::pi / 180.0;  ///< [rad] the search gives up beyond this
};

/// The staged (large-view) controller, ControllerKind::kStaged.
struct StagedOptions {
  /// The moment controller of the fine phase (kJacobian, kDecoupled or kWeighted).
  ControllerKind fine = ControllerKind::kJacobian;
  /// Verified matches needed to move (the geometric check needs 8 to run).
  int min_matches = 8;
  /// Share of the pose error removed per step in the coarse phase.
  double gain = 0.3;
  /// Coarse phase: the camera-centred law (straight camera path) drives while the object's
  /// centre is within `visibility_start` of the half image from the centre; the object-centred
  /// law (straight image path of the object's centre) takes over towards `visibility_full`.
  double visibility_start = 0.4;
  double visibility_full = 0.7;
  /// Image size [px] for the above; 0: 320 x 240.
  int image_width = 0;
  int image_height = 0;
  /// Coarse -> fine below both (m, rad); fine -> coarse above either of the second pair.
  double fine_translation = 0.003;
  double fine_rotation = 2.0 * std::numbers::pi / 180.0;
  double coarse_translation = 0.006;
  double coarse_rotation = 4.0 * std::numbers::pi / 180.0;
  /// The residual estimate is the per-axis median of the last `residual_window` pose estimates
  /// in the fine phase (the matched subset changes from frame to frame).
  int residual_window = 3;
  /// Seen, then lost for this many steps before the fine phase was ever reached: the object was
  /// glimpsed at the edge of the view; search again from here. Once the fine phase was reached a
  /// loss is an occlusion: hold and wait.
  int research_after = 6;
  SearchOptions search{};
};

struct ControllerOptions {
  /// The staged controller by default: it converges from anywhere above the object (the paper's
  /// moment controller does the fine phase); the others are the paper's laws on their own.
  ControllerKind kind = ControllerKind::kStaged;
  /// Per-axis gains (x, y, z, alpha, beta, gamma), fraction of each error removed per step for the
  /// moment controllers; the first entry is the scalar gain of kPoint.
  Vector6d gains = (Vector6d() << 0.25, 0.25, 0.25, 0.25, 0.25, 0.25).finished();
  /// Per-axis saturation of the twist (m and rad per step); <= 0 disables an axis' limit.
  Vector6d saturation = (Vector6d() << 0.01, 0.01, 0.01, 0.08, 0.08, 0.08).finished();
  /// Degrees of freedom the arm can move; masked axes get zero twist.
  std::array<bool, 6> dof_mask{true, true, true, true, true, true};
  /// 5-DOF arms (the paper's KATANA): omega_alpha and omega_beta are aggregated into one rotation
  /// about aggregate_axis, a unit axis of the camera's xy plane (the projection of the 2D command
  /// onto it).
  bool aggregate_alpha_beta = false;
  Eigen::Vector2d aggregate_axis = Eigen::Vector2d::UnitX();
  PointJacobian point_jacobian = PointJacobian::kMean;
  JacobianModel jacobian_model = JacobianModel::kExact;
  FeatureBudget budget{};
  MomentOptions moments{};
  StagedOptions staged{};
  /// How far each step's residual estimate can be trusted (Diagnostics::confidence); a
  /// residual estimate that is no estimate at all (ConfidenceOptions::implausible_share) holds.
  ConfidenceOptions confidence{};
};

/// What one step used and found.
struct Diagnostics {
  int matched = 0;                            ///< matches handed in
  int used = 0;                               ///< features used after the budget and validity checks
  int invalid = 0;                            ///< matches dropped for NaN/inf values or bad indices
  Vector6d feature_error = Vector6d::Zero();  ///< error of the feature driving each axis
  std::array<bool, 6> axis_controlled{};      ///< axis had a valid feature (and is not masked)
  std::array<std::string, 6> reason{};        ///< why an axis is not controlled
  double condition_number = 0.0;              ///< of the inverted interaction matrix (0 where none is used)
  double depth_estimate = 0.0;                ///< [m] eq 9
  /// Linearised estimate of the camera's displacement from the reference pose per axis (m and
  /// rad, camera frame): e_k / D_kk for the decoupled controllers (D: the nominal diagonal, what
  /// their one-feature-per-axis law assumes), L^+ e through the inverted matrix for the exact
  /// Jacobian and point IBVS; zero on axes without a valid feature.
  Vector6d axis_error = Vector6d::Zero();
  double normalised_error = 0.0;  ///< max over axes of |axis_error| (m and rad mixed: a scalar proxy)
  double point_error_rms = 0.0;   ///< [px] rms of (u - u^, v - v^) over the subset
  /// What the step did: kOk (a twist from valid features), kHold (zero twist: hold_reason and
  /// message say why) or kSearch (the staged law turns the camera; message: where the spiral is).
  StepStatus status = StepStatus::kOk;
  HoldReason hold_reason = HoldReason::kNone;  ///< kNone unless status is kHold
  std::string message;                         ///< why it holds, or the search's step; empty when ok
  /// kStaged: kSearch, kCoarse, kFine or kHold; kNone for the other controllers.
  Phase phase = Phase::kNone;
  /// kStaged: the planar pose of the verified matches was estimated this step.
  bool pose_valid = false;
  double pose_rms_px = 0.0;  ///< its reprojection error
  /// kStaged with pose_valid: this frame's own planar-pose displacement (as axis_error, before
  /// the residual's window); NaN otherwise. What a moving target's motion is estimated from.
  Vector6d pose_displacement = Vector6d::Constant(std::numeric_limits<double>::quiet_NaN());
  int view = 0;  ///< kStaged: the reference view that drove the step (0: the grasp view)
  /// How far axis_error can be trusted, from the used features' number and spread (reference
  /// side; for kStaged the verified matches of the reference view, low on another view).
  Confidence confidence;

  /// Zero twist for this reason (status kHold); `text` is the message.
  void hold(HoldReason why, std::string text) {
    status = StepStatus::kHold;
    hold_reason = why;
    message = std::move(text);
  }
  [[nodiscard]] bool holds() const { return status == StepStatus::kHold; }
  /// The status as one line of text: "ok", "hold: <message>" or "search: <message>" (logs, CSV).
  [[nodiscard]] std::string status_text() const;
};

/// An additional reference view for the staged controller: its features and its camera pose in
/// the reference camera frame (servo::ReferenceView without the descriptors).
struct ControllerView {
  std::vector<Keypoint> keypoints;
  Eigen::Isometry3d X_RV = Eigen::Isometry3d::Identity();
};

struct ControlOutput {
  Twist twist;
  Diagnostics diagnostics;
  Moments moments;
};

/// The matches one control step uses, and whether the matcher's geometric check verified them
/// (MatchReport::geometry_applied). Unverified unless said: the staged law never moves on
/// unverified matches, so a caller has to state that its matches were checked.
struct MatchSet {
  std::span<const Match> matches;
  bool verified = false;
  /// The reference view the matches are of: 0 the reference (grasp) view, k >= 1 the law's
  /// additional view k (ControlLaw::views()).
  int view = 0;
};

/// Matches the caller vouches for (synthetic correspondences, a tracker's own checked set).
[[nodiscard]] inline MatchSet verified(std::span<const Match> matches, int view = 0) { return {matches, true, view}; }

/// One control law behind one interface: the paper's laws and the staged law (Controller), an
/// external baseline, or a user's own. servo::VisualServo drives whichever it is given.
class ControlLaw {
 public:
  virtual ~ControlLaw() = default;
  /// One control step for the matched subset of the current frame. Never throws for degenerate
  /// input: no or too few matches give zero twist (Diagnostics says why).
  virtual ControlOutput step(const MatchSet& matches, std::span<const Keypoint> current) = 0;
  /// Forgets the state of earlier steps.
  virtual void reset() = 0;
  /// Additional reference views the law can servo on (MatchSet::view up to this); 0: none, and
  /// the pipeline matches the reference view only.
  [[nodiscard]] virtual int views() const { return 0; }
  /// A 5-DOF arm's aggregated alpha/beta axis (ControllerOptions::aggregate_axis) where the law
  /// has one; others ignore it.
  virtual void set_aggregate_axis(const Eigen::Vector2d& /*axis*/) {}
};

/// The paper's laws over one matched subset of the reference features: its moments (after the
/// feature budget), the law, the saturation and mask, and the check that the residual estimate
/// is credible. MomentLaw and PointLaw are the laws.
class SubsetLaw : public ControlLaw {
 public:
  ControlOutput step(const MatchSet& matches, std::span<const Keypoint> current) final;
  void reset() override;
  void set_aggregate_axis(const Eigen::Vector2d& axis) override;
  /// The taught face in the reference camera frame, for the confidence of the residual estimate
  /// (default: fronto-parallel at z_ref).
  void set_face_plane(const FacePlane& plane) { plane_ = plane; }
  [[nodiscard]] const ControllerOptions& options() const { return options_; }

 protected:
  /// reference: the reference model's features; z_ref: reference depth [m]; lambda: focal [px].
  /// Throws std::invalid_argument for invalid options.
  SubsetLaw(ControllerOptions options, std::vector<Keypoint> reference, double z_ref, double lambda);
  /// The law on out.moments: twist, per-axis errors and reasons, condition number.
  virtual void control(ControlOutput& out) const = 0;

  ControllerOptions options_;
  std::vector<Keypoint> reference_;
  double z_ref_;
  double lambda_;

 private:
  std::vector<Match> apply_budget(std::span<const Match> matches) const;
  void assess(ControlOutput& out, std::span<const Keypoint> used, std::span<const Keypoint> current) const;

  FacePlane plane_;
  double reference_hull_area_ = 0.0;  ///< [px^2] of all reference features
  std::optional<double> last_normalised_error_;
};

/// The paper's moment controllers (ControllerOptions::kind kJacobian: the exact inverse
/// Jacobian, eq 13; kDecoupled: one feature per degree of freedom; kWeighted: with the weighted
/// centroid, eq 15-18).
class MomentLaw final : public SubsetLaw {
 public:
  /// Throws std::invalid_argument for another kind or invalid options.
  MomentLaw(ControllerOptions options, std::vector<Keypoint> reference, double z_ref, double lambda);

 private:
  void control(ControlOutput& out) const override;
};

/// Classical IBVS on the matched points (ControllerOptions::kind kPoint), the baseline.
class PointLaw final : public SubsetLaw {
 public:
  /// Throws std::invalid_argument for another kind or invalid options.
  PointLaw(ControllerOptions options, std::vector<Keypoint> reference, double z_ref, double lambda);

 private:
  void control(ControlOutput& out) const override;
};

/// The staged (large-view) law (ControllerOptions::kind kStaged, options in
/// ControllerOptions::staged): search, coarse position-based servoing from the planar pose of the
/// verified matches, then a MomentLaw near the reference. Only it has views, a face plane for its
/// pose and per-feature depths.
class StagedLaw final : public ControlLaw {
 public:
  /// Throws std::invalid_argument for invalid options.
  StagedLaw(ControllerOptions options, std::vector<Keypoint> reference, double z_ref, double lambda);
  StagedLaw(const StagedLaw&) = delete;
  StagedLaw& operator=(const StagedLaw&) = delete;
  StagedLaw(StagedLaw&&) noexcept;
  StagedLaw& operator=(StagedLaw&&) noexcept;
  ~StagedLaw() override;

  /// `matches.view`: the matches are of additional reference view `view` (1-based, see
  /// set_views), not of the reference view; it servos on their planar pose (coarse phase).
  /// Unverified matches never move it.
  ControlOutput step(const MatchSet& matches, std::span<const Keypoint> current) override;
  void reset() override;
  [[nodiscard]] int views() const override { return static_cast<int>(views_.size()); }
  void set_aggregate_axis(const Eigen::Vector2d& axis) override;

  /// The additional reference views (view k of step() is views[k - 1]).
  void set_views(std::vector<ControllerView> views) { views_ = std::move(views); }
  /// The taught face in the reference camera frame, for the planar pose (default:
  /// fronto-parallel at z_ref).
  void set_face_plane(const FacePlane& plane) { plane_ = plane; }
  /// Per-feature depths in the reference camera [m] (ReferenceModel::depths, one per reference
  /// feature; NaN where unknown) for objects that are not one flat face: the pose uses them
  /// instead of the face plane, and the pose law drives to the end. Empty (the default): the
  /// face plane.
  void set_depths(std::vector<double> depths) { depths_ = std::move(depths); }
  [[nodiscard]] const ControllerOptions& options() const { return options_; }

 private:
  void step_staged(std::span<const Match> matches, std::span<const Keypoint> current, bool verified, int view,
                   ControlOutput& out);
  void search_step(ControlOutput& out);

  ControllerOptions options_;
  std::vector<Keypoint> reference_;
  double z_ref_;
  double lambda_;
  double reference_hull_area_ = 0.0;  ///< [px^2] of all reference features
  FacePlane plane_;
  std::vector<double> depths_;
  std::vector<ControllerView> views_;
  std::unique_ptr<MomentLaw> fine_;  ///< the fine phase's moment controller
  bool acquired_ = false;            ///< verified matches were seen since reset()
  bool fine_phase_ = false;
  bool reached_fine_ = false;   ///< the fine phase was reached since reset()
  bool fine_assessed_ = false;  ///< this step's moment controller assessed the confidence
  int held_steps_ = 0;          ///< consecutive steps holding after acquisition
  int search_steps_ = 0;
  double search_psi_ = 0.0;                                 ///< spiral azimuth [rad]
  double search_tilt_ = 0.0;                                ///< spiral tilt from the start axis [rad]
  Eigen::Matrix3d search_R_ = Eigen::Matrix3d::Identity();  ///< commanded orientation w.r.t. the start
  std::optional<Eigen::Isometry3d> last_pose_;
  std::deque<Vector6d> residuals_;
};

/// The law ControllerOptions::kind names (MomentLaw, PointLaw or StagedLaw), for code that picks
/// one by name (parse_controller) and for code written against 0.2's Controller. The setters a
/// law does not have are ignored for it (set_views and set_depths on the paper's laws).
class Controller final : public ControlLaw {
 public:
  /// reference: the reference model's features; z_ref: reference depth [m]; lambda: focal [px].
  /// Throws std::invalid_argument for invalid options.
  Controller(ControllerOptions options, std::vector<Keypoint> reference, double z_ref, double lambda);

  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;
  Controller(Controller&&) noexcept;
  Controller& operator=(Controller&&) noexcept;
  ~Controller() override;

  ControlOutput step(const MatchSet& matches, std::span<const Keypoint> current) override {
    return law_->step(matches, current);
  }
  /// The same with the parts of a MatchSet (`verified` has no default: say whether they were).
  [[deprecated("use step(MatchSet{matches, verified, view}, current)")]] ControlOutput step(
      std::span<const Match> matches, std::span<const Keypoint> current, bool verified, int view = 0) {
    return step(MatchSet{matches, verified, view}, current);
  }
  void reset() override { law_->reset(); }
  [[nodiscard]] int views() const override { return law_->views(); }

  /// kStaged: the additional reference views (StagedLaw::set_views).
  void set_views(std::vector<ControllerView> views);
  /// The taught face in the reference camera frame (StagedLaw's pose, the paper's laws'
  /// confidence; default: fronto-parallel at z_ref).
  void set_face_plane(const FacePlane& plane);
  /// kStaged: per-feature depths (StagedLaw::set_depths).
  void set_depths(std::vector<double> depths);
  /// The axis of a 5-DOF arm's aggregated alpha/beta rotation (ControllerOptions::aggregate_axis),
  /// for an arm whose available axis turns with its configuration; ignored unless finite and
  /// non-zero.
  void set_aggregate_axis(const Eigen::Vector2d& axis) override;
  [[nodiscard]] const ControllerOptions& options() const { return options_; }
  /// The law itself.
  [[nodiscard]] ControlLaw& law() { return *law_; }

 private:
  ControllerOptions options_;
  std::unique_ptr<ControlLaw> law_;
  StagedLaw* staged_ = nullptr;  ///< law_ when kStaged
  SubsetLaw* subset_ = nullptr;  ///< law_ otherwise
};

}  // namespace siftservo::servo
