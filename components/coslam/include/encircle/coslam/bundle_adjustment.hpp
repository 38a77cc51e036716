#pragma once
/// @file
/// Sliding-window bundle adjustment (Zou & Tan's CoSLAM refines a window of key frames with
/// robust BA, research/slam_anchors.md §1.3 "Bundle adjustment": last 5 key frames, the oldest
/// cameras fixed, robust reweighting). A pure function over a snapshot: the caller copies the
/// window into a BaProblem (so the solve can run on a worker thread while tracking continues)
/// and applies the BaResult afterwards.
///
/// Parametrisation: each camera is T_camera_world as (rotation vector ω, translation t),
/// p_c = exp(ω)·p_w + t; the residual of an observation is (π(p_c) − uv)/σ (whitened by the
/// pixel noise, so a squared residual is a χ²(2) sample for an inlier). The cost function is
/// hand-written with analytic Jacobians (src/reprojection_cost.hpp, checked against numeric
/// differentiation in the tests). Solved by Ceres (Levenberg–Marquardt, Schur complement).
/// Gauge: the caller fixes cameras (and/or points); with a metric world frame (AR tags), fixing
/// two key frames' cameras fixes all 7 degrees of freedom.
#include <Eigen/Geometry>
#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "encircle/coslam/geometry.hpp"

namespace encircle::coslam {

/// A camera of the problem.
struct BaCamera {
  Eigen::Isometry3d T_camera_world = Eigen::Isometry3d::Identity();
  geometry::CameraModel camera;  ///< the ideal model its observations are in (a copy: a snapshot)
  bool fixed = false;            ///< held constant (gauge / old key frames)
};

/// A 3D point of the problem.
struct BaPoint {
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  bool fixed = false;
};

/// One observation: point `point` seen by camera `camera` at uv_px.
struct BaObservation {
  int camera = 0;
  int point = 0;
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();
};

/// A snapshot to optimise.
struct BaProblem {
  std::vector<BaCamera> cameras;
  std::vector<BaPoint> points;
  std::vector<BaObservation> observations;

  /// Throws InvalidArgument on an index out of range or a non-finite value (naming which).
  void validate() const;
};

/// Robust loss on the whitened residual.
enum class BaLoss : std::uint8_t {
  kNone = 0,
  kHuber,   ///< ceres::HuberLoss(a²)-style: quadratic inside a, linear outside
  kCauchy,  ///< ceres::CauchyLoss: down-weights large residuals more strongly
};

/// Bundle adjustment settings.
struct BaOptions {
  double pixel_sigma_px = 1.0;  ///< σ of the pixel noise: residuals are divided by it
  BaLoss loss = BaLoss::kHuber;
  /// Loss scale in σ units (the residual norm where the loss stops being quadratic).
  /// 2.0σ ≈ the SFU/original robust cut-off of 6 px at σ = 2–3 px (research notes §1.3).
  double loss_scale_sigma = 2.0;
  int max_iterations = 20;  ///< Levenberg–Marquardt iterations
  double max_solver_time_s =
      1.0;              ///< wall-clock cap per solve (lifted by CoSlamOptions::synchronous_ba)
  int num_threads = 1;  ///< Ceres threads (the BA worker competes with tracking for 2 cores)
  /// Observations with |r|²/σ² above this after the solve are reported as outliers:
  /// χ²(2) at 0.999 = 13.82.
  double outlier_chi2 = 13.8155;
  /// Points seen by fewer than this many observations are left out (held as they are).
  int min_observations_per_point = 2;

  /// Throws InvalidArgument naming the field (scope "coslam.ba").
  void validate() const;
};

/// The optimised snapshot.
struct BaResult {
  bool usable = false;  ///< Ceres reported a usable solution
  std::vector<Eigen::Isometry3d>
      T_camera_world;                         ///< one per BaProblem camera (fixed ones unchanged)
  std::vector<Eigen::Vector3d> p_world;       ///< one per BaProblem point (left-out ones unchanged)
  std::vector<std::uint8_t> point_optimised;  ///< 1 when the point was in the problem
  std::vector<std::uint8_t> outlier;          ///< per observation, by outlier_chi2 after the solve
  int num_outliers = 0;
  double initial_cost = 0.0;    ///< Ceres cost ½Σρ(|r|²) before
  double final_cost = 0.0;      ///< and after
  double initial_rms_px = 0.0;  ///< RMS reprojection error (px) over all used observations
  double final_rms_px = 0.0;
  int iterations = 0;
  double solve_ms = 0.0;    ///< wall time of the solve
  std::string termination;  ///< Ceres termination type and message
};

/// Runs the bundle adjustment. Thread-safe (touches nothing but its arguments).
/// `cancel` (optional): once it is set, the solver stops at its next iteration and the result is
/// not usable (termination "USER_FAILURE"; BaJob::cancel). Throws InvalidArgument on an invalid
/// problem or options.
BaResult solve_bundle_adjustment(const BaProblem& problem, const BaOptions& options = {},
                                 const std::atomic<bool>* cancel = nullptr);

/// The (ω, t) parameters of T_camera_world used by the solver: ω = log(R), t.
Vector6d pose_to_params(const Eigen::Isometry3d& T_camera_world);
/// Inverse of pose_to_params.
Eigen::Isometry3d params_to_pose(const Vector6d& params);

/// Right Jacobian of SO(3): exp(ω + δ) ≈ exp(ω)·exp(J_r(ω)·δ).
Eigen::Matrix3d so3_right_jacobian(const Eigen::Vector3d& w);

}  // namespace encircle::coslam
