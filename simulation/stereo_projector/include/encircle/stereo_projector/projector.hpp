#pragma once
/// @file
/// Seed 001 §11's observation model: "the targets' positions are projected onto the image
/// planes of the two cameras and rounded to the nearest pixel" — the quantization-only noise
/// that the seed's covariance σ²JJᵀ (σ² = 1/12 px²) describes exactly. Optionally Gaussian
/// detection noise (σ per image coordinate, left/right independent, drawn before rounding), for
/// runs that want a detector-like error without rendering. Pixels are absolute rectified pixels
/// (OpenCV convention: (0, 0) the centre of the top-left pixel); the rig frame is that of
/// stereo/triangulation.hpp. The two rows of a rectified pair are the same row: one draw and one
/// rounding serve both images (a rectified projection puts a point on one row).
#include <Eigen/Geometry>
#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "encircle/stereo/covariance.hpp"

namespace encircle::stereo_projector {

/// A true target.
struct TrueTarget {
  std::string id;  ///< "ball/red", "aruco/3", "target/0"
  stereo::TargetKind kind = stereo::TargetKind::kBall;
  Eigen::Vector3d p_world_m = Eigen::Vector3d::Zero();
};

/// The rectified pair the targets are projected into (plain scalars: the rectified intrinsics of
/// the rig).
struct ProjectorOptions {
  double f_px = 700.0;
  double cx_px = 319.5;
  double cy_px = 239.5;
  double baseline_m = 0.20;
  int width_px = 640;
  int height_px = 480;
  bool round_to_pixel = true;       ///< seed 001 §11: quantization
  double detection_sigma_px = 0.0;  ///< Gaussian noise per coordinate before rounding (0 = none)
  double min_depth_m = 0.1;         ///< nearer targets are not seen
  double max_depth_m = 50.0;        ///< farther targets are not seen
  double min_disparity_px = 0.5;    ///< after rounding: smaller disparities are not seen
  /// Throws InvalidArgument naming every broken rule ("stereo_projector.f_px = 0: must be > 0").
  void validate(const std::string& scope = "stereo_projector") const;
  /// The σ_q the observations carry: √(1/12) px when rounding, else 0.
  double quantization_sigma_px() const;
};

/// One projected target.
struct ProjectedTarget {
  std::string id;
  stereo::TargetKind kind = stereo::TargetKind::kBall;
  Eigen::Vector2d left_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d right_px = Eigen::Vector2d::Zero();
};

/// What one projection of all targets gave.
struct Projection {
  std::vector<ProjectedTarget> seen;  ///< in both images, in front, within the depth range
  std::vector<std::string> not_seen;  ///< the others, by id
};

/// Projects every target from the rig at T_world_rig. `rng` draws the detection noise (unused
/// when detection_sigma_px is 0). Non-finite targets are not seen.
Projection project_targets(std::span<const TrueTarget> targets,
                           const Eigen::Isometry3d& T_world_rig, const ProjectorOptions& options,
                           std::mt19937_64& rng);

}  // namespace encircle::stereo_projector
