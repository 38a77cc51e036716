#pragma once
/// @file
/// Scale drift and its correction. Seed 000 §IV-C: "since scale is not corrected again once
/// the system is running, it will degrade over time" and the robots' orbit radius grows. The
/// map's local scale drifts by a factor k (estimated lengths = k × true lengths); two signals
/// the real system has measure k without the tags:
///
///  * camera height: every camera rides at a known height above a flat floor (CameraMount,
///    0.45 m); the distance from a camera centre to the floor plane fitted (RANSAC) through the
///    static points below it is k × that height. Many floor points: a precise signal.
///  * target height: the target stands 0.86 m tall (seed 000 §IV-B); the vertical extent of its
///    dynamic points, between robust quantiles, is k × coverage × 0.86, where coverage (< 1) is
///    how much of the height features reach. Fewer, noisier points; biased by the coverage.
///
/// The correction rescales the whole map and every pose about the centroid of the tracking
/// cameras by a bounded fraction of the measured log error per update (a low-gain loop: noise in
/// one measurement does not shake the map), which keeps the local geometry consistent.
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace encircle::coslam {

/// Which signal corrects the scale.
enum class ScaleSignal : std::uint8_t {
  kNone = 0,          ///< as the paper: scale set once by the tags
  kCameraHeight = 1,  ///< known camera height above the floor plane
  kTargetHeight = 2,  ///< known target height vs its dynamic points' vertical extent
};

/// Short name ("none", "camera_height", "target_height").
const char* to_string(ScaleSignal s);

/// Scale-correction settings.
struct ScaleCorrectionOptions {
  ScaleSignal signal = ScaleSignal::kNone;
  double camera_height_m = 0.45;  ///< optical centre above the floor (geometry::CameraMount)
  double target_height_m = 0.86;  ///< seed 000 §IV-B
  double target_coverage = 0.9;   ///< expected (q_hi − q_lo) / height of the target's points
  double target_quantile = 0.05;  ///< q_lo = this quantile of z, q_hi = 1 − this
  int min_target_points = 15;
  double floor_inlier_m = 0.02;     ///< plane RANSAC inlier distance
  double floor_max_range_m = 4.0;   ///< floor points within this horizontal distance of the camera
  double max_floor_tilt_rad = 0.2;  ///< fitted floor normal within this angle of world z
  int min_floor_points = 30;
  int interval_frames = 15;  ///< measure and correct every N frame sets
  double gain = 0.2;         ///< fraction of the measured log error corrected per update
  double max_step = 0.01;    ///< at most 1 % per update
  double deadband = 0.003;   ///< errors below 0.3 % are left alone
  /// Throws InvalidArgument naming the field (scope "coslam.scale").
  void validate() const;
};

/// One measurement of the drift k = estimated / true length.
struct ScaleMeasurement {
  bool ok = false;
  double ratio = 1.0;  ///< k
  int num_points = 0;  ///< inliers (floor) or points used (target)
  std::string failure;
};

/// A correction applied to the map.
struct ScaleCorrection {
  double measured_ratio = 1.0;  ///< k measured (median over cameras for the floor)
  double factor = 1.0;          ///< lengths multiplied by this (≈ 1/k^gain)
  Eigen::Vector3d pivot_world = Eigen::Vector3d::Zero();
  ScaleSignal signal = ScaleSignal::kNone;
};

/// k from one camera's centre and the static points around it (world frame): floor candidates
/// lie at least half the camera height below the centre and within floor_max_range_m; a plane
/// is fitted by RANSAC (deterministic sampling) and refined on its inliers.
ScaleMeasurement measure_scale_from_floor(const Eigen::Vector3d& camera_centre_world,
                                          std::span<const Eigen::Vector3d> static_points_world,
                                          const ScaleCorrectionOptions& options);

/// k from the target's dynamic points (world frame) of one frame set.
ScaleMeasurement measure_scale_from_target(std::span<const Eigen::Vector3d> dynamic_points_world,
                                           const ScaleCorrectionOptions& options);

/// The bounded low-gain factor for a measured k: exp(−gain·ln k) clipped to 1 ± max_step,
/// 1 inside the deadband.
double scale_correction_factor(double measured_ratio, const ScaleCorrectionOptions& options);

/// What one scale update is decided on: the map as it stands at a frame set.
struct ScaleInputs {
  /// The centre of each tracking camera (world), in camera order ...
  std::vector<Eigen::Vector3d> camera_centres_world;
  /// ... and, in the same order, the static map points each one tracks (camera_height signal).
  std::vector<std::vector<Eigen::Vector3d>> static_points_world;
  /// The target's dynamic points re-triangulated at this frame set (target_height signal).
  std::vector<Eigen::Vector3d> target_points_world;
};

/// One update: k is the median of the cameras' floor measurements (camera_height; the upper
/// median of an even count) or the target's measurement (target_height); the factor is
/// scale_correction_factor(k); the pivot is the mean of the camera centres (the cameras, which
/// carry the orbit, move least). nullopt when the signal is none, no camera tracks, nothing was
/// measured, or the factor is 1 (the deadband).
std::optional<ScaleCorrection> plan_scale_correction(const ScaleInputs& inputs,
                                                     const ScaleCorrectionOptions& options);

}  // namespace encircle::coslam
