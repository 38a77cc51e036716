#pragma once
/// @file
/// A stand-in for CoSLAM's outputs (seed 000 §III-A), generated from ground truth: noisy robot
/// poses in the world frame (rt/<r>/pose) and 3D dynamic points on the target's visible surface
/// (rt/slam/dynamic_points), with the failure modes the controllers must live with: point noise,
/// outliers, dropped frames, latency, and CoSLAM's slow scale drift (seed 000 §III-A.1: "since scale
/// is not corrected again once the system is running, it will degrade over time"; §IV-C: the
/// robots' orbit radius grows). Deterministic for a seed.
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/world_sim/world.hpp"

namespace encircle::world_sim {

/// Reference-source options (m, rad, s; probabilities in [0, 1]).
struct ReferenceOptions {
  /// Acquire a frame every this long of simulation time (0: at every sample() call). Frames are
  /// due on a fixed schedule, so a 1/30 s period called every 10 ms gives 30 frames per second.
  double frame_period_s = 1.0 / 30.0;
  double latency_s = 0.1;  ///< outputs are released when now ≥ stamp + latency (stamp = acquisition)

  double pose_position_sigma_m = 0.01;            ///< per axis (x, y), white
  double pose_yaw_sigma_rad = deg_to_rad(0.5);    ///< white

  int num_points = 60;                 ///< points per frame (inliers + outliers) when the target is seen
  int min_views = 2;                   ///< a surface point is reported only if this many cameras see it
  double point_sigma_m = 0.02;         ///< per axis, white
  double outlier_fraction = 0.05;      ///< each point is an outlier with this probability
  double outlier_min_distance_m = 0.5; ///< outliers are uniform in the room, at least this far from the target axis
  double dropout_probability = 0.0;    ///< a frame has no points with this probability
  double fov_margin_px = 0.0;          ///< a point must project this far inside the image border
  int max_attempts_per_point = 20;     ///< rejection-sampling budget for one surface point

  /// Scale drift: every reported position p becomes o + s(t)·(p − o), s(t) = 1 + rate·(t − t0).
  double scale_drift_per_s = 0.0;
  Eigen::Vector3d scale_drift_origin{0.0, 0.0, 0.0};  ///< o, world (e.g. the initialization centre)
  double scale_drift_start_s = 0.0;                   ///< t0, simulation seconds (s = 1 before it)

  /// Throws encircle::InvalidArgument naming every broken rule (scope "world_sim.reference").
  void validate() const;
};

/// A robot pose as CoSLAM would report it: world frame, noisy, scaled by s(t).
struct ReferencePose {
  std::string robot;
  Time stamp;                          ///< acquisition time
  geometry::Pose2D pose;               ///< base, noisy, scaled about the drift origin
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();  ///< camera from the noisy base, scaled
};

/// One reported dynamic point, with its truth for metrics (precision, recall, error).
struct DynamicPoint {
  std::uint64_t id = 0;               ///< unique over the run, increasing
  Eigen::Vector3d p_in_world{0.0, 0.0, 0.0};       ///< as reported: noisy, scaled
  Eigen::Vector3d p_true_in_world{0.0, 0.0, 0.0};  ///< truth (target surface, or where the outlier is)
  int num_views = 0;                  ///< cameras that see the true point (outliers: min_views)
  bool is_outlier = false;            ///< truth: not on the target (never publish this)
};

/// Why a frame's point batch is empty or not.
enum class BatchStatus {
  kOk,           ///< points generated
  kTooFewViews,  ///< no surface point seen by min_views cameras (CoSLAM cannot triangulate)
  kDropout,      ///< a random dropped frame
};

/// The dynamic points of one frame (possibly empty).
struct DynamicPointBatch {
  Time stamp;                  ///< acquisition time
  BatchStatus status = BatchStatus::kOk;
  double scale = 1.0;          ///< s(stamp) applied to this frame
  int num_cameras_seeing_target = 0;  ///< cameras that see some of the target (facing faces in FOV)
  std::vector<DynamicPoint> points;
  double point_sigma_m = 0.0;  ///< noise σ used, for the covariance field
};

/// What sample() releases: frames whose stamp + latency has passed, oldest first.
struct ReferenceOutput {
  std::vector<ReferencePose> poses;               ///< every robot of each released frame
  std::vector<DynamicPointBatch> point_batches;   ///< one per released frame
};

/// Counters since construction.
struct ReferenceDiagnostics {
  std::uint64_t frames_acquired = 0;
  std::uint64_t frames_too_few_views = 0;
  std::uint64_t frames_dropped = 0;
  std::uint64_t points_emitted = 0;        ///< at acquisition
  std::uint64_t outliers_emitted = 0;
  std::uint64_t point_attempts_failed = 0; ///< surface points given up after max_attempts_per_point
  std::uint64_t truth_not_newer = 0;       ///< sample() calls whose truth was not newer than the last frame
  std::size_t pending_frames = 0;          ///< acquired, waiting for their latency
};

/// Generates CoSLAM-like outputs from ground truth. Not thread-safe.
class ReferenceSource {
 public:
  /// Throws encircle::InvalidArgument on bad options.
  ReferenceSource(ReferenceOptions options, std::uint64_t seed);

  /// Acquires a frame from `truth` (at truth.stamp) when one is due, then releases every frame
  /// with stamp + latency ≤ now. Call it with a non-decreasing truth.stamp; truth that is not newer
  /// than the last acquired frame is not acquired again (counted).
  ReferenceOutput sample(const GroundTruth& truth, Time now);

  /// Scale factor s(t) at simulation time t.
  double scale_at(Time t) const;
  const ReferenceDiagnostics& diagnostics() const { return diagnostics_; }
  const ReferenceOptions& options() const { return options_; }

 private:
  struct Frame {
    std::vector<ReferencePose> poses;
    DynamicPointBatch batch;
  };
  Frame acquire(const GroundTruth& truth);
  Eigen::Vector3d apply_scale(const Eigen::Vector3d& p, double s) const;

  ReferenceOptions options_;
  std::mt19937_64 rng_;
  std::deque<Frame> pending_;
  std::optional<Time> last_acquired_;
  std::optional<Time> next_due_;
  Duration latency_;
  std::uint64_t next_point_id_ = 1;
  ReferenceDiagnostics diagnostics_;
};

}  // namespace encircle::world_sim
