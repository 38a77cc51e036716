#pragma once
/// @file
/// Kalman fusion of stereo triangulations of one target (seed 001 §10: "with each iteration of
/// the algorithm, observations are fused using a Kalman filter"), in information form
/// (research/nbv_hw_anchors.md §1.4, re-derived in components/nbv_planner/README.md):
///   the target's position is observed directly (H = I) with covariance R (the stereo model's
///   full 3×3 world covariance), so with Y = P⁻¹ and y = Y·x
///     Y⁺ = Y + R⁻¹,   y⁺ = y + R⁻¹·z,   P⁺ = (Y⁺)⁻¹,  x⁺ = P⁺·y⁺
///   — identical to the gain form x⁺ = x + K(z − x), K = P(P + R)⁻¹, P⁺ = (I − K)P.
/// Moving targets: a random-walk prediction between updates, P⁻ = P + q·Δt·I (F = I), with q the
/// process noise intensity in m²/s (0: a static target, the seed's case).
/// Gating: the innovation ν = z − x with S = P + R gives d² = νᵀS⁻¹ν (Mahalanobis, χ²₃ for a
/// consistent filter); an observation with d² above the gate is refused (counted), and after
/// `reinit_after_gated` refusals in a row that agree with each other the filter restarts from
/// their fusion (the old estimate was the outlier, e.g. a first view that matched the wrong ball,
/// or the target moved). They agree when each is within the gate of the fusion of the refused
/// ones before it; one that is not starts the run again from itself. Scattered outliers no
/// longer restart it (session 5's no-pan run restarted the blue ball's filter from a single
/// 24.7 mm observation, NEES 164 after it; docs/results.md).
/// Bad input — a non-finite observation or covariance, a covariance that is not symmetric
/// positive definite (singular), a stamp before the last update — is refused with a reason and
/// never changes the estimate, so no NaN can leave the filter.
///
/// Calibration error common to every view (a Schmidt "consider" filter, extending seed 001 §10's
/// fusion). A view's error is z − x = L ε + v: v (quantization, detection, pose) independent per
/// view with covariance R_v, and L ε the calibration error — L = ∂z/∂κ · diag(σ_κ) the view's
/// sensitivity to the rig's calibration parameters κ (baseline, focal, disparity offset, cx, cy,
/// row alignment; stereo::calibration_sensitivity, rotated to world), ε ~ N(0, I₆) ONE draw for
/// the rig, the same in every view. The stated covariance is R = R_v + L Lᵀ. The information
/// filter above treats all of R as independent, so n alike views divide L Lᵀ by n although it
/// does not average out: the fused covariance falls below the bias and NEES grows with n.
/// Exact for the linear model: with the estimate's error e = x̂ − x, P = cov(e) and
/// C = cov(e, ε) (3×6), the innovation ν = z − x̂ = −e + L ε + v has
///   S  = P − C Lᵀ − L Cᵀ + R                (R = R_v + L Lᵀ)
/// and the gain minimising the error, K = E[(x − x̂) νᵀ] S⁻¹, gives
///   K  = (P − C Lᵀ) S⁻¹,   x⁺ = x̂ + K ν,   P⁺ = P − K S Kᵀ,   C⁺ = C − K (C − L)
/// (e⁺ = (I − K) e + K L ε + K v). This is the Kalman update of the state augmented with ε
/// ([x; ε], observation z = [I  L][x; ε] + v) with the gain of ε forced to zero: ε is
/// *considered*, never estimated — a Schmidt-Kalman filter. Its covariance (I) is never reduced,
/// so the fused covariance keeps the floor the calibration sets: n identical views give
/// P → L Lᵀ + R_v/n, not R/n. Initialisation from the first view: x̂ = z, P = R, C = L (its error
/// is L ε + v). With L = 0 and C = 0 this is the information filter exactly (S = P + R,
/// K = P S⁻¹), which then runs unchanged. The gate uses S. P is the
/// full marginal covariance of x̂ (calibration included): NEES is taken against it. Checked by
/// Monte Carlo in tests/nbv_planner/test_fusion.cpp (one calibration draw per trial, many alike
/// views: NEES in the χ²₃ band, where the independent fusion is far above it).
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "encircle/core/time.hpp"

namespace encircle::nbv {

/// Calibration parameters considered (stereo::kCalibrationParameters: baseline, focal, disparity
/// offset, cx, cy, row alignment).
inline constexpr int kConsiderParameters = 6;
/// An observation's sensitivity to the common calibration error ε ~ N(0, I): its error is L ε + v.
using ConsiderSensitivity = Eigen::Matrix<double, 3, kConsiderParameters>;

/// Options of one target's filter.
struct FusionOptions {
  double process_noise_m2_per_s = 0.0;  ///< q: random-walk intensity (0: static target)
  bool gate = true;                     ///< refuse observations beyond gate_chi2
  double gate_chi2 = 16.27;             ///< d² limit: χ²₃ quantile 0.999
  int reinit_after_gated = 3;  ///< agreeing refusals in a row that restart the filter (0: never)
  /// A covariance whose smallest eigenvalue is below this (m²), or whose condition number
  /// exceeds max_condition, is singular for the filter.
  double min_eigenvalue_m2 = 1e-14;
  double max_condition = 1e12;
  /// Fuse the calibration part of an observation (its sensitivity L, see the file brief) as the
  /// common error it is (consider filter). false: treat all of R as independent noise.
  bool consider_calibration = true;

  /// Throws encircle::InvalidArgument naming every broken rule (scope "fusion").
  void validate() const;
};

/// What became of an observation handed to TargetFilter::update().
enum class UpdateResult : std::uint8_t {
  kInitialised,         ///< first observation: the estimate is the observation
  kFused,               ///< fused
  kGated,               ///< refused: d² above the gate (estimate unchanged)
  kReinitialised,       ///< the reinit_after_gated-th agreeing refusal: restarted from their fusion
  kNotFinite,           ///< refused: NaN or infinite position or covariance
  kSingularCovariance,  ///< refused: covariance not symmetric positive definite
  kOutOfOrder,          ///< refused: stamped before the last update
  kCalibrationExceedsCovariance,  ///< refused: R − L Lᵀ not positive definite (the calibration
                                  ///< σ's given exceed those the covariance was made with)
};
const char* to_string(UpdateResult r);
/// True for the results that changed the estimate.
inline bool accepted(UpdateResult r) {
  return r == UpdateResult::kInitialised || r == UpdateResult::kFused ||
         r == UpdateResult::kReinitialised;
}

/// Why a covariance cannot be used, or empty: finite, symmetric (relative 1e-9), positive
/// definite with eigenvalues ≥ min_eigenvalue and condition ≤ max_condition.
std::string covariance_problem(const Eigen::Matrix3d& cov, const FusionOptions& o);

/// One target's fused position. Not thread-safe.
class TargetFilter {
 public:
  /// Validates the options (throws encircle::InvalidArgument).
  explicit TargetFilter(FusionOptions options = {});

  /// Fuses an observation z (world, m) with covariance R (m²) stamped `stamp` (when the view was
  /// taken). The prediction to `stamp` runs first (moving targets).
  UpdateResult update(const Eigen::Vector3d& z, const Eigen::Matrix3d& R, Time stamp);
  /// The same with the observation's calibration sensitivity L (world, m; R includes L Lᵀ): the
  /// calibration error L ε is common to every view (consider filter, file brief). With
  /// consider_calibration false, L is ignored.
  UpdateResult update(const Eigen::Vector3d& z, const Eigen::Matrix3d& R, Time stamp,
                      const ConsiderSensitivity& L);

  bool initialised() const { return initialised_; }
  /// Fused position (world, m); zero before the first observation.
  const Eigen::Vector3d& position() const { return x_; }
  /// Fused covariance at the last update (m²).
  const Eigen::Matrix3d& covariance() const { return P_; }
  /// The covariance predicted to `t` (P + q·(t − last update)·I); = covariance() for q = 0.
  Eigen::Matrix3d predicted_covariance(Time t) const;
  /// C = cov(x̂ − x, ε): the estimate's correlation with the calibration error (zero unless
  /// observations came with a sensitivity).
  const ConsiderSensitivity& calibration_correlation() const { return C_; }
  /// Information matrix Y = P⁻¹ at the last update.
  const Eigen::Matrix3d& information() const { return Y_; }
  /// d² of the last observation handed in (NaN before the second, or for refused bad input).
  double last_mahalanobis_sq() const { return last_d2_; }
  Time last_update() const { return stamp_; }
  /// Observations that changed the estimate (initialisation, fusion, reinitialisation).
  std::uint32_t updates() const { return updates_; }
  /// Refused observations in a row that agree with each other (the run that restarts the filter
  /// when it reaches reinit_after_gated).
  int gated_in_a_row() const { return gated_in_a_row_; }
  const FusionOptions& options() const { return o_; }

 private:
  void reset_to(const Eigen::Vector3d& z, const Eigen::Matrix3d& R, const ConsiderSensitivity& L,
                Time stamp);
  /// A refused observation joins the run of agreeing refusals (or starts it again); true when the
  /// run is long enough and the filter restarted from its fusion.
  bool refused_observation(const Eigen::Vector3d& z, const Eigen::Matrix3d& R,
                           const ConsiderSensitivity& L, Time stamp);
  struct Refused {
    Eigen::Vector3d z;
    Eigen::Matrix3d R;
    ConsiderSensitivity L;
    Time stamp;
  };
  std::vector<Refused> refused_;  // the current run of agreeing refusals
  FusionOptions o_;
  bool initialised_ = false;
  Eigen::Vector3d x_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d P_ = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d Y_ = Eigen::Matrix3d::Zero();
  ConsiderSensitivity C_ = ConsiderSensitivity::Zero();
  Time stamp_{0};
  double last_d2_;
  std::uint32_t updates_ = 0;
  int gated_in_a_row_ = 0;
};

/// Normalised estimation error squared of an estimate against the truth:
/// (x − x_true)ᵀ P⁻¹ (x − x_true) — χ²₃-distributed for a consistent filter (mean 3).
/// NaN when P is not positive definite.
double nees(const Eigen::Vector3d& x, const Eigen::Matrix3d& P, const Eigen::Vector3d& x_true);

}  // namespace encircle::nbv
