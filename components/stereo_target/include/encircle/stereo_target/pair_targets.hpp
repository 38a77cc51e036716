#pragma once
/// @file
/// One stereo pair's observations to targets in world (seed 001 §9): the one code path that both
/// the detector's observations and the simulated projector's go through. For each observation the
/// rectified pixels relative to the principal point (x_L − cx, x_R − cx, and the mean row of the
/// two images − cy) are triangulated, the full covariance (stereo/covariance.hpp: quantization at
/// the source's σ_q, the observation's detection σ and left/right correlation, calibration and
/// the rig's pose noise) is evaluated at the triangulated point, and both are moved to world
/// with T_world_rig. Alongside, seed 001's own model — the quantization term alone at σ² = 1/12
/// px² (§10) — is kept in world for comparison (the filter spike of §13 and its fix).
///
/// Observations that give no target are named ("<id>: <reason>", the StereoError names plus
/// "row_mismatch" when the two rows differ by more than the tolerance): never a NaN.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "encircle/stereo/covariance.hpp"

namespace encircle::stereo_target {

/// One target seen in both rectified images (absolute pixel coordinates, OpenCV convention).
struct PairObservation {
  std::string id;
  stereo::TargetKind kind = stereo::TargetKind::kBall;
  Eigen::Vector2d left_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d right_px = Eigen::Vector2d::Zero();
  double detection_sigma_px = 0.0;     ///< per image coordinate
  double detection_correlation = 0.0;  ///< of the two images' errors, [-1, 1]
  double size_px = 0.0;                ///< apparent size, left image (0 = unknown)
};

/// Options of the triangulation stage.
struct TriangulationOptions {
  /// Calibration and default pose noise; its quantization_sigma_px is replaced by the source's.
  stereo::CovarianceModel covariance;
  double min_disparity_px = 0.5;  ///< smaller disparities are rejected (non_positive_disparity)
  double row_tolerance_px = 2.0;  ///< |y_L − y_R| allowed (else row_mismatch)
  /// Throws InvalidArgument naming `scope`.field for every broken rule.
  void validate(const std::string& scope = "stereo_target") const;
};

/// One triangulated target.
struct PairTarget {
  std::string id;
  stereo::TargetKind kind = stereo::TargetKind::kBall;
  stereo::TriangulatedTarget target;  ///< rig frame and world, full covariance and its terms
  Eigen::Matrix3d quantization_world_m2 = Eigen::Matrix3d::Zero();  ///< seed 001's σ²=1/12 model
  double disparity_px = 0.0;
  const PairObservation* observation = nullptr;  ///< into the input span
};

/// What one pair gave.
struct PairTargets {
  std::vector<PairTarget> targets;
  std::vector<std::string> rejected;              ///< "<id>: <reason>"
  std::map<std::string, int> rejected_by_reason;  ///< reason -> count
};

/// Triangulates every observation of one pair. f, cx, cy (px) and baseline (m) are the pair's
/// rectified intrinsics; quantization_sigma_px the source's rounding error (√(1/12) for pixel
/// centres, 0 for sub-pixel detectors); pose_rig the rig pose's 6×6 covariance in the rig frame.
/// Bad intrinsics or pose reject every observation with that reason.
PairTargets triangulate_pair(std::span<const PairObservation> observations, double f_px,
                             double cx_px, double cy_px, double baseline_m,
                             double quantization_sigma_px, const TriangulationOptions& options,
                             const Eigen::Isometry3d& T_world_rig,
                             const stereo::PoseCovariance& pose_rig);

}  // namespace encircle::stereo_target
