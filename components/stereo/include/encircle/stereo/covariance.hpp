#pragma once
/// @file
/// The covariance of a stereo triangulation: seed 001 §10's quantization model σ² J Jᵀ **plus**
/// what the seed's real run lacked (§13: the fused error spiked above the measurement error
/// because "the covariance estimate for each observation only takes into account the
/// quantization error"): detection noise, calibration error and camera-pose noise, all
/// propagated to one full 3×3 covariance, in the rig frame and in world, with its derivatives
/// with respect to the target's relative position (the NBV gradient, seed 001 §10).
///
/// Model (first order; every term is a J·C·Jᵀ of independent error sources; q = (x, y, z) the
/// target in the rig frame, triangulation.hpp):
///
///   Σ(q) = J S(q) Jᵀ  +  J_c C J_cᵀ  +  G P Gᵀ
///
/// * Pixel noise S over (x_L, x_R, y) (triangulation.hpp, y = the mean row of the two images):
///   - quantization: σ_q² on each of x_L, x_R and y (σ_q² = 1/12 px² for rounding to pixel
///     centres: the variance of a uniform error on one pixel). The rows of a rectified pair are
///     rounded alike, so the mean row keeps σ_q².
///   - detection (DetectionNoise, per target kind): σ_d²(z) = σ_0² + (k · f·s/z)² per
///     coordinate (a constant part and a part proportional to the target's apparent size f·s/z,
///     px), the errors of the two images correlated by ρ: [[1, ρ, 0], [ρ, 1, 0], [0, 0, (1+ρ)/2]]
///     · σ_d² (the mean row of two detections has variance σ_d² (1 + ρ)/2).
///   - row alignment (calibration): the pair's rows disagree by σ_r px (residual vertical
///     misalignment after rectification); the mean row is off by half: σ_r²/4 on y.
/// * Calibration C = diag(σ_b², σ_f², σ_δd², σ_c², σ_c²) over (baseline b, focal f, disparity
///   offset δd, cx, cy); with q = (b/d)·(u, v, f), u = (x_L + x_R)/2 − cx, v = y − cy:
///   ∂q/∂b = q/b, ∂q/∂f = (0, 0, z/f), ∂q/∂δd = −q z/(b f), ∂q/∂cx = (−z/f, 0, 0),
///   ∂q/∂cy = (0, −z/f, 0). The disparity offset is what an error δψ of the pair's relative
///   rotation about the vertical axis does (δd ≈ f δψ, split between the columns as
///   stereoRectify splits the rotation: x_L + δd/2, x_R − δd/2, so u is unchanged); it shows in
///   no row, so it is its own parameter.
/// * Pose P: 6×6 covariance of the rig pose error (δt, δφ) in the rig frame (T_world_rig with
///   R̃ = R exp([δφ]×), c̃ = c + R δt). p_world = R q + c gives δp_rig = δt − [q]× δφ:
///   G = [I₃, −[q]×]. rig_pose_covariance_from_world() converts a pose source's world-frame
///   covariance of another body (the mocap body, the robot base) to this one.
///
/// World: p_world = R q + c, Σ_world = R Σ(q) Rᵀ (R = T_world_rig.linear()).
///
/// Every term is symmetric positive semi-definite; their sum must be positive definite, else the
/// covariance is kSingularCovariance (e.g. every σ = 0). Calibration errors are systematic: they
/// are the same for every observation of one rig, so fusing many views as if independent
/// over-trusts the result where the views are alike (see components/stereo/README.md).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>

#include "encircle/stereo/triangulation.hpp"

namespace encircle::stereo {

/// Kinds of targets (the same numeric values as encircle::msg::STEREO_*).
enum class TargetKind : std::uint8_t {
  kBall = 0,    ///< coloured ball (HSV threshold + Hough circle)
  kMarker = 1,  ///< ArUco marker (centre of its sub-pixel corners)
};
/// "ball", "marker".
const char* to_string(TargetKind k);

/// Detection noise of one kind of target, per image coordinate (px): σ_d²(z) = sigma_px² +
/// (size_fraction · f·size_m/z)², correlated by left_right_correlation between the two images.
struct DetectionNoise {
  double sigma_px = 0.0;                ///< constant part, px
  double size_fraction = 0.0;           ///< part per px of apparent size (f·size_m/z), 1
  double size_m = 0.0;                  ///< the target's size (ball diameter, marker side), m
  double left_right_correlation = 0.0;  ///< ρ in [−1, 1] of the two images' errors

  /// σ_d² at depth z (m) for focal length f (px). Preconditions: z > 0, f > 0.
  double variance_px2(double z_m, double f_px) const {
    const double apparent = size_fraction * f_px * size_m / z_m;
    return sigma_px * sigma_px + apparent * apparent;
  }
  /// ∂σ_d²/∂z = −2 (size_fraction·f·size_m)² / z³.
  double variance_derivative_px2_per_m(double z_m, double f_px) const {
    const double a = size_fraction * f_px * size_m;
    return -2.0 * a * a / (z_m * z_m * z_m);
  }
  /// Throws InvalidArgument naming `scope`.field: finite, ≥ 0, correlation in [−1, 1].
  void validate(const std::string& scope = "detection_noise") const;
};

/// Calibration uncertainty of a rectified pair (standard deviations; 0 = exact).
struct CalibrationUncertainty {
  double baseline_sigma_m = 0.0;  ///< baseline b, m
  double focal_sigma_px = 0.0;    ///< rectified focal length f, px
  double disparity_offset_sigma_px =
      0.0;                              ///< disparity offset δd (rotation about the vertical), px
  double row_alignment_sigma_px = 0.0;  ///< residual row misalignment of the pair, px
  double principal_point_sigma_px = 0.0;  ///< cx and cy, px
  /// Throws InvalidArgument naming `scope`.field: finite and ≥ 0.
  void validate(const std::string& scope = "calibration") const;
};

/// 6×6 covariance of a pose error (δt position, δφ rotation vector), m² / rad².
using PoseCovariance = Eigen::Matrix<double, 6, 6>;

/// What the covariance model does not take from the observation: quantization, calibration and
/// the default (isotropic) pose noise of the rig.
struct CovarianceModel {
  double quantization_sigma_px = 0.28867513459481287;  ///< σ_q = √(1/12) px: rounding
  CalibrationUncertainty calibration;
  double pose_position_sigma_m = 0.0;       ///< rig position, per axis, m
  double pose_orientation_sigma_rad = 0.0;  ///< rig orientation, per axis, rad

  /// The isotropic pose covariance of pose_position_sigma_m and pose_orientation_sigma_rad.
  PoseCovariance pose_covariance() const;
  /// Throws InvalidArgument naming `scope`.field (every broken rule).
  void validate(const std::string& scope = "covariance") const;
};

/// diag(σ_p² I₃, σ_φ² I₃).
PoseCovariance isotropic_pose_covariance(double position_sigma_m, double orientation_sigma_rad);

/// The rig's pose covariance in the rig frame (the P of the file brief) from a pose source's
/// covariance of a body B rigidly carrying the rig: `world_body` over (δc, δθ) in world
/// (c̃_B = c_B + δc, R̃_WB = exp([δθ]×) R_WB: position and rotation errors in world axes, the
/// reading of a ROS PoseWithCovariance used here), `T_world_rig` the rig's pose and
/// `body_origin_world_m` where B's origin is. With R = R_world_rig and a = Rᵀ(c_rig − c_B):
/// δφ = Rᵀ δθ, δt = Rᵀ δc − [a]× Rᵀ δθ (rotations about B's origin move the rig too).
PoseCovariance rig_pose_covariance_from_world(const PoseCovariance& world_body,
                                              const Eigen::Isometry3d& T_world_rig,
                                              const Eigen::Vector3d& body_origin_world_m);

/// The terms of Σ(q) (rig frame, m²), each symmetric PSD, and their sum.
struct CovarianceTerms {
  Eigen::Matrix3d quantization = Eigen::Matrix3d::Zero();  ///< J (σ_q² I) Jᵀ: seed 001's model
  Eigen::Matrix3d detection = Eigen::Matrix3d::Zero();     ///< J S_detection Jᵀ
  Eigen::Matrix3d calibration = Eigen::Matrix3d::Zero();   ///< row alignment + J_c C J_cᵀ
  Eigen::Matrix3d pose = Eigen::Matrix3d::Zero();          ///< G P Gᵀ
  Eigen::Matrix3d total = Eigen::Matrix3d::Zero();         ///< the sum
};

/// Σ(q) with its terms at the relative position q. Errors: kBadIntrinsics, kNonFinite (q, a
/// parameter or P), kBehindCamera, kSingularCovariance (of the total).
StereoResult<CovarianceTerms> relative_covariance(const Eigen::Vector3d& q_rig_m, double f_px,
                                                  double baseline_m, const CovarianceModel& model,
                                                  const DetectionNoise& detection,
                                                  const PoseCovariance& pose_rig);

/// The calibration parameters of a view's systematic error, in the order of
/// CalibrationSensitivity's columns: baseline, focal, disparity offset, cx, cy, row alignment.
inline constexpr int kCalibrationParameters = 6;
/// L = ∂q/∂κ · diag(σ_κ) (rig frame, m per unit of ε): a view's calibration error is L·ε with
/// ε ~ N(0, I₆) — and ε is the SAME for every view of one rig (the calibration does not change
/// between views), so fusion must not treat it as independent noise (components/nbv_planner,
/// fusion.hpp: the consider filter).
using CalibrationSensitivity = Eigen::Matrix<double, 3, kCalibrationParameters>;

/// L at the relative position q: the columns ∂q/∂b σ_b, ∂q/∂f σ_f, ∂q/∂δd σ_δd, ∂q/∂cx σ_c,
/// ∂q/∂cy σ_c (file brief) and the row alignment J_{·,y} σ_r/2 (the mean row moves by half the
/// rows' disagreement). L Lᵀ = CovarianceTerms::calibration exactly. Errors: kBadIntrinsics,
/// kNonFinite, kBehindCamera.
StereoResult<CalibrationSensitivity> calibration_sensitivity(const Eigen::Vector3d& q_rig_m,
                                                             double f_px, double baseline_m,
                                                             const CalibrationUncertainty& c);

/// Σ(q) and ∂Σ/∂q_k (k = x, y, z of the rig frame) at a fixed pose covariance in the rig frame.
struct CovarianceDerivatives {
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  std::array<Eigen::Matrix3d, 3> d_covariance_dq{Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero(),
                                                 Eigen::Matrix3d::Zero()};
};
/// Σ(q) and its derivatives (the NBV gradient, seed 001 §10). Same errors as relative_covariance.
StereoResult<CovarianceDerivatives> relative_covariance_derivatives(const Eigen::Vector3d& q_rig_m,
                                                                    double f_px, double baseline_m,
                                                                    const CovarianceModel& model,
                                                                    const DetectionNoise& detection,
                                                                    const PoseCovariance& pose_rig);

/// kNone when `covariance` is finite, symmetric (within 1e-9 relative) and positive definite with
/// smallest / largest eigenvalue ≥ kMinEigenRatio; else kNonFinite or kSingularCovariance.
StereoError check_covariance(const Eigen::Matrix3d& covariance);
/// Smallest accepted ratio of the smallest to the largest eigenvalue of a covariance.
inline constexpr double kMinEigenRatio = 1e-12;

/// One triangulated target: position and covariance in the rig frame and in world.
struct TriangulatedTarget {
  Eigen::Vector3d p_rig_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance_rig_m2 = Eigen::Matrix3d::Zero();
  Eigen::Vector3d p_world_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance_world_m2 = Eigen::Matrix3d::Zero();
  CovarianceTerms terms;  ///< rig frame
};

/// Seed 001 §9 end to end: triangulate the pixels, the covariance at the triangulated position,
/// both transformed to world with the rig pose (r_global = R r_relative + r_cameras). Errors:
/// those of triangulate() and relative_covariance(), kNonFinite for a non-finite pose.
StereoResult<TriangulatedTarget> triangulate_in_world(
    const StereoPixels& px, double f_px, double baseline_m, const CovarianceModel& model,
    const DetectionNoise& detection, const PoseCovariance& pose_rig,
    const Eigen::Isometry3d& T_world_rig, double min_disparity_px = 0.0);

}  // namespace encircle::stereo
