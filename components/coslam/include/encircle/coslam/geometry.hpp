#pragma once
/// @file
/// Multi-view geometry of the CoSLAM back-end (seed 000 §III-A; Zou & Tan, TPAMI 2013 §3–4):
/// pinhole projection, reprojection error and its Mahalanobis distance under the pixel noise
/// model, multi-view triangulation (linear DLT, then Gauss–Newton on the reprojection error,
/// with the point covariance propagated from the pixel noise), robust PnP (RANSAC, then IRLS
/// with a Huber or Tukey kernel, with the pose covariance), and similarity registration
/// (Umeyama) of marker corners from the map frame to the world frame (seed 000 §III-A.1).
///
/// Conventions (components/geometry/README.md): pixel coordinates are OpenCV's ((0, 0) is the
/// centre of the top-left pixel) and ideal (undistorted: geometry::CameraModel::project_ideal
/// of the camera's ideal() model); the camera optical frame has z forward, x right, y down.
/// `T_camera_world` maps world points into the camera frame (p_c = R·p_w + t); `T_world_camera` is
/// its inverse (the camera's pose). Pixel noise is isotropic Gaussian with standard deviation σ
/// (px) per coordinate.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "encircle/geometry/camera_model.hpp"

namespace encircle::coslam {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

/// 2×3 Jacobian of CameraModel::project_ideal with respect to the point in the optical frame.
Eigen::Matrix<double, 2, 3> projection_jacobian(const geometry::CameraModel& camera,
                                                const Eigen::Vector3d& p_camera);

/// Rotation exp map (Rodrigues): the rotation by |w| rad about w / |w|.
Eigen::Matrix3d so3_exp(const Eigen::Vector3d& w_rad);
/// Rotation log map: the rotation vector (rad) of a rotation matrix, |w| ≤ π.
Eigen::Vector3d so3_log(const Eigen::Matrix3d& R);
/// Skew-symmetric matrix [v]× with [v]×·u = v × u.
Eigen::Matrix3d skew(const Eigen::Vector3d& v);
/// The nearest rigid transform: the rotation part re-orthonormalised (through a unit
/// quaternion). Composing poses whose rotations are orthonormal only to rounding, with
/// Isometry3d::inverse() (a transpose), amplifies the defect; every composed pose goes through
/// this.
Eigen::Isometry3d orthonormalized(const Eigen::Isometry3d& T);
/// Left perturbation of a rigid transform: exp(δ) · T with δ = (ω rad, v m); the translation
/// part is added directly (first-order SE(3)), exact enough for iterative updates. The result's
/// rotation is re-orthonormalised.
Eigen::Isometry3d perturb_left(const Eigen::Isometry3d& T, const Vector6d& delta);

/// How much of a camera's motion between two frames a pure rotation explains: bearings of the
/// same tracks then (b0) and now (b1), unit vectors in the optical frame. The rotation is the
/// one that explains the most tracks to gate_rad (RANSAC over two-track Kabsch fits from a
/// fixed sequence, so deterministic; refitted on its inliers). Without translation, or past
/// structure at one depth, it explains every static track; translating past structure at
/// several depths leaves it fewer. The parallax check of a camera's pose (issue 16): tracks
/// that need translation while the estimate does not translate mean a frozen pose.
struct RotationFit {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  ///< b1 ≈ R·b0
  double explained_share = 0.0;                     ///< tracks within gate_rad, of all
  double median_residual_rad = 0.0;                 ///< |b1 − R·b0| over all tracks
  std::vector<double> residual_rad;                 ///< per track
};
/// Throws InvalidArgument when the spans differ in size, hold fewer than 2 bearings or a
/// non-finite one, or gate_rad / iterations are not positive.
RotationFit fit_rotation(std::span<const Eigen::Vector3d> b0, std::span<const Eigen::Vector3d> b1,
                         double gate_rad, int iterations = 200);

/// One observation of a 3D point: the camera that saw it and where.
struct View {
  Eigen::Isometry3d T_camera_world = Eigen::Isometry3d::Identity();
  /// The ideal (undistorted) model uv_px is in. Not owned: it outlives the view (the pipeline's
  /// per-camera models, an InitCamera, a test's local); views are copied into map points, so
  /// this is a pointer, not a copy of the model.
  const geometry::CameraModel* camera = nullptr;
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();
};

/// Projection minus observation, px. nullopt when the point is not in front of the camera.
std::optional<Eigen::Vector2d> reprojection_residual(const View& view,
                                                     const Eigen::Vector3d& p_world,
                                                     double min_depth_m = 1e-9);

/// Mahalanobis distance² of a view's reprojection residual e under the pixel noise and the
/// point's uncertainty: d² = eᵀ (σ²·I + J Σ_p Jᵀ)⁻¹ e, J = ∂uv/∂p_world. For a correct point
/// and Gaussian noise d² ~ χ²(2). Infinite when the point is behind the camera.
double reprojection_chi2(const View& view, const Eigen::Vector3d& p_world,
                         const Eigen::Matrix3d& cov_world_m2, double pixel_sigma_px);

/// True when the point lies in front of the camera (depth > min_depth_m): cheirality.
bool in_front(const Eigen::Isometry3d& T_camera_world, const Eigen::Vector3d& p_world,
              double min_depth_m = 1e-9);

/// Largest angle between the viewing rays of a point from the given camera centres, rad.
double max_parallax_rad(std::span<const View> views, const Eigen::Vector3d& p_world);

/// Triangulation settings.
struct TriangulationOptions {
  double pixel_sigma_px = 1.0;  ///< σ of each pixel coordinate, for the covariance and χ²
  int max_iterations = 10;      ///< Gauss–Newton iterations after the DLT
  double min_depth_m = 1e-6;    ///< cheirality: depth must exceed this in every view
  /// Throws InvalidArgument naming the field (scope "coslam.triangulation").
  void validate() const;
};

/// Why a triangulation is unusable.
enum class TriangulationStatus : std::uint8_t {
  kOk = 0,
  kTooFewViews,   ///< fewer than two views
  kDegenerate,    ///< DLT has no finite solution or the normal matrix is singular (no parallax)
  kBehindCamera,  ///< the refined point is behind (or too close to) at least one camera
};

/// Short name of a status ("ok", "too_few_views", ...).
const char* to_string(TriangulationStatus status);

/// A triangulated point with its uncertainty and fit.
struct Triangulation {
  TriangulationStatus status = TriangulationStatus::kTooFewViews;
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  /// First-order covariance σ²·(JᵀJ)⁻¹ of the refined point, m² (J: stacked ∂uv/∂p_world).
  Eigen::Matrix3d covariance_m2 = Eigen::Matrix3d::Zero();
  double rms_px = 0.0;        ///< RMS of the 2n residual coordinates
  double max_error_px = 0.0;  ///< largest residual norm over the views
  double chi2 = 0.0;          ///< Σ|e|²/σ²: ~χ²(2n − 3) for a correct point
  double parallax_rad = 0.0;  ///< largest angle between the viewing rays
  int iterations = 0;         ///< Gauss–Newton iterations run

  bool ok() const { return status == TriangulationStatus::kOk; }
};

/// Linear triangulation (DLT on normalised image coordinates, each row pair scaled to unit
/// norm): the homogeneous least-squares point. nullopt when fewer than two views or the
/// solution is at infinity.
std::optional<Eigen::Vector3d> triangulate_dlt(std::span<const View> views);

/// DLT followed by Gauss–Newton on the pixel reprojection error, with covariance and fit.
/// Throws InvalidArgument on a non-finite observation or a view without a camera.
Triangulation triangulate(std::span<const View> views, const TriangulationOptions& options = {});

/// Robust kernel for iteratively reweighted least squares.
enum class RobustKernel : std::uint8_t {
  kNone = 0,
  kHuber,  ///< w = min(1, k / |r|)
  kTukey,  ///< w = (1 − (r/k)²)² for |r| < k, else 0
};

/// IRLS weight of a residual of norm r (in σ units) under a kernel with threshold k.
double robust_weight(RobustKernel kernel, double r_sigma, double k_sigma);

/// PnP settings.
struct PnpOptions {
  double pixel_sigma_px = 1.0;  ///< σ of the pixel noise (covariance, χ² gates, kernel scale)
  bool use_ransac = true;       ///< run solvePnPRansac when there is no prior or it fails
  int ransac_iterations = 100;  ///< cv::solvePnPRansac iterationsCount
  double ransac_threshold_px = 4.0;  ///< cv::solvePnPRansac reprojectionError
  double ransac_confidence = 0.99;
  RobustKernel kernel = RobustKernel::kTukey;
  /// Kernel threshold in σ units (Tukey 4.685 and Huber 1.345 give 95 % Gaussian efficiency).
  double kernel_threshold_sigma = 4.685;
  int max_iterations = 10;  ///< IRLS Gauss–Newton iterations
  /// Inlier gate on |e|²/σ² after refinement: χ²(2) at 0.999 = 13.82 by default.
  double inlier_chi2 = 13.8155;
  int min_inliers = 8;  ///< fewer inliers: the pose is rejected
  /// With a prior: if fewer than this fraction of the points are inliers after refining from
  /// the prior, retry from RANSAC (when use_ransac).
  double min_prior_inlier_ratio = 0.5;
  /// Throws InvalidArgument naming the field (scope "coslam.pnp").
  void validate() const;
};

/// A camera pose from 2D–3D correspondences.
struct PnpResult {
  bool ok = false;
  std::string failure;  ///< why not ok ("too few points", "too few inliers: 5 < 8", ...)
  Eigen::Isometry3d T_camera_world = Eigen::Isometry3d::Identity();
  /// Covariance of the camera pose T_world_camera, ROS order (position m, rotation rad):
  /// p' = p + δp, R' = exp(δθ)·R in world axes. First order σ²·(JᵀWJ)⁻¹ over the inliers.
  Matrix6d covariance = Matrix6d::Zero();
  std::vector<std::uint8_t> inliers;  ///< one per correspondence, 1 = inlier
  int num_inliers = 0;
  double rms_px = 0.0;  ///< over the inliers
  int iterations = 0;   ///< IRLS iterations
  bool used_ransac = false;
};

/// Robust PnP: refines from `prior` (T_camera_world) when given, else (or when the prior
/// gives too few inliers) from cv::solvePnPRansac (EPnP minimal sets); then IRLS Gauss–Newton
/// with the kernel over all points, inliers by the χ² gate, covariance over the inliers.
/// Throws InvalidArgument when the spans differ in size or hold non-finite values.
/// `weights` (optional, one per correspondence, in (0, 1]) scale each correspondence's
/// information: w = σ² / (σ² + σ_point²) for a point whose own position uncertainty projects to
/// σ_point px, so an imprecise map point counts less and gets a wider inlier gate (χ²·σ²/w).
PnpResult solve_pnp(std::span<const Eigen::Vector3d> p_world,
                    std::span<const Eigen::Vector2d> uv_px, const geometry::CameraModel& camera,
                    const PnpOptions& options = {},
                    const std::optional<Eigen::Isometry3d>& prior = std::nullopt,
                    std::span<const double> weights = {});

/// A similarity transform p_dst = s·R·p_src + t.
struct Similarity3 {
  double scale = 1.0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return scale * (R * p) + t; }
  /// The camera pose T_world_camera mapped by this similarity (centre scaled, axes rotated).
  Eigen::Isometry3d apply_to_pose(const Eigen::Isometry3d& T_src_camera) const;
  /// The covariance of a point mapped by this similarity: s²·R Σ Rᵀ.
  Eigen::Matrix3d apply_to_covariance(const Eigen::Matrix3d& cov) const {
    return scale * scale * R * cov * R.transpose();
  }
  Similarity3 inverse() const;
};

/// A similarity fitted to point pairs, with its residuals.
struct SimilarityFit {
  Similarity3 transform;
  std::vector<double> residuals;  ///< |s·R·src + t − dst| per pair, destination units
  double rms = 0.0;
  double max_residual = 0.0;
};

/// Umeyama's least-squares similarity (Eigen::umeyama) mapping src onto dst.
/// Throws InvalidArgument when sizes differ, fewer than 3 pairs, non-finite values, or the
/// source points are (nearly) collinear.
SimilarityFit fit_similarity(std::span<const Eigen::Vector3d> src,
                             std::span<const Eigen::Vector3d> dst);

/// Quantile of the χ² distribution with `dof` degrees of freedom: P(X ≤ x) = p.
/// Used to derive every classification gate from the pixel noise model. Throws InvalidArgument
/// when dof < 1 or p outside (0, 1).
double chi2_quantile(int dof, double p);

/// Regularised lower incomplete gamma P(a, x) (the χ² CDF is P(k/2, x/2)).
double regularized_gamma_p(double a, double x);

}  // namespace encircle::coslam
