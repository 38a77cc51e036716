#pragma once
/// @file
/// Target (moving object) position from CoSLAM's dynamic points: seed 000 §III-A.3 — discard the
/// points farther than the expected travel from the last estimate, take the geometric median of the
/// rest, smooth with a low-pass filter. Plain C++ on Eigen; the DDS binding converts
/// rt/slam/dynamic_points into update() calls and the returned TargetEstimate into
/// encircle::msg::TargetEstimate (rt/target/estimate).
///
/// Per accepted batch (all positions in world, m; z up, the target stands on the floor z = floor_z_m):
///  1. Non-finite points are dropped and counted.
///  2. Gate. TRACKING: keep points within max_target_speed_mps·(stamp − last_observed) +
///     gate_margin_m of the last estimate (the "expected distance travelled", seed 000 §III-A.3;
///     the margin covers the target's own extent: points lie on its surface, up to ≈ 0.5 m from its
///     centre for the 0.86 m × 0.2 m target). NEVER_SEEN or LOST (no trustworthy last estimate):
///     keep points within initial_gate_radius_m of the geometric median of the whole batch — robust
///     while fewer than half of the points are outliers.
///  3. At least min_points must survive (the SFU code required more than 10 "certain dynamic"
///     points), else the batch is rejected and the estimate is not changed. NEVER_SEEN or LOST,
///     at least min_points_to_acquire must (hysteresis: a target is harder to acquire than to
///     keep, so a handful of false dynamic points cannot start the robots).
///  3a. Acquisition (NEVER_SEEN only, acquire_window_s > 0): a target is acquired only once a
///     separated, consistently moving cluster has been followed for acquire_window_s, not on the
///     first batch with enough points (issue 15: false dynamic points — the AR tags' tracks while
///     they are removed, the target not yet separated from the static map — must not start the
///     robots). Per batch, the gated points (the candidate cluster) must be
///       compact:   the acquire_spread_quantile quantile of their horizontal distance to their
///                  geometric median ≤ acquire_max_spread_m (the target is ≈ 0.4 m wide);
///       separated: at least acquire_min_share of the batch's finite points (the cluster stands
///                  apart from whatever else is classified dynamic);
///     and consecutive candidate medians must follow each other (within max_target_speed_mps·Δt
///     + acquire_max_jump_m, with no gap longer than acquire_max_gap_s), else the candidate
///     starts again. Over the shortest suffix of candidate medians spanning acquire_window_s, the
///     least-squares straight-line fit (constant velocity, horizontal) must show
///       motion:      |v|·span ≥ acquire_min_travel_m (static false points do not move),
///       consistency: RMS residual about the line ≤ acquire_max_residual_m,
///       speed:       |v| ≤ max_target_speed_mps.
///     Until then the batch outcome is kNotSeparated or kAcquiring and the state stays NEVER_SEEN.
///     LOST targets are re-acquired by the point rule alone (their last estimate is known and
///     the robots are already placed around it).
///  4. Geometric median of the survivors (Weiszfeld / Vardi–Zhang, geometric_median.hpp).
///  5. Height: the height_percentile quantile of the survivors' z (linear interpolation between
///     order statistics) minus floor_z_m. Robust to a few stray high points; it reads low by
///     (1 − q)·H for points spread evenly up the target's side (q = 0.95: 5 %).
///  6. Low-pass, exponential with time constants (independent of the batch rate):
///        α = 1 − exp(−Δt/τ),  x ← x + α·(x_measured − x),  Δt = stamp − last_observed.
///     Horizontal position uses position_time_constant_s, height height_time_constant_s. The SFU code
///     weighted the previous estimate by 0.9 per frame: at 10 Hz that is τ = −0.1 s / ln 0.9 ≈ 0.95 s.
///     The first accepted batch (and the first after LOST) initialises the filter directly.
///  7. Output position = the target's centre: (filtered x, filtered y, floor_z_m + height/2).
///  8. Velocity: least-squares slope of the output positions over the last velocity_window_s
///     (valid with ≥ 3 samples spanning ≥ half the window); it lags the position filter by nothing
///     extra for a constant-velocity target (an exponential filter delays a ramp, it keeps its slope).
///  9. Covariance (3×3, m²):
///        Σ_meas = S/n + σ_min²·I, S = sample scatter of the n used points about their median
///        (the covariance of their mean: a close lower bound for the median's);
///        Σ_f ← (1 − α)²·(Σ_f + Q) + α²·Σ_meas, Q = (process_speed_sigma_mps·Δt)² on x, y
///        (the fixed-gain filter's own error propagation);
///        reported Σ = Σ_f + (max_target_speed_mps·age)² on x, y, age = time since last observed:
///        a LOST target could be anywhere within max-speed travel of its last estimate.
/// State: NEVER_SEEN → TRACKING on the first accepted batch; TRACKING → LOST when no batch has been
/// accepted for lost_timeout_s (checked on update() and tick()); LOST → TRACKING on an accepted
/// batch. A LOST estimate keeps the last position, is marked stale and its covariance keeps growing.
#include <Eigen/Core>
#include <cstddef>
#include <deque>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/target_estimator/geometric_median.hpp"

namespace encircle::target_estimator {

/// Track state, as in encircle::msg::TARGET_* (same numeric values).
enum class TargetState : unsigned char {
  kNeverSeen = 0,  ///< no batch has passed the gates yet: there is no estimate
  kTracking = 1,   ///< observed within lost_timeout_s
  kLost = 2,       ///< not re-observed within lost_timeout_s: the estimate is the last one, stale
};
/// "NEVER_SEEN", "TRACKING", "LOST".
const char* to_string(TargetState s);

/// What happened to the last update() (or kTick when the estimate comes from tick()).
enum class BatchOutcome : unsigned char {
  kTick,                  ///< produced by tick(): no batch
  kAccepted,              ///< the batch updated the estimate
  kOutOfOrder,            ///< the batch stamp is not newer than the previous batch's: ignored
  kTooFewFinitePoints,    ///< fewer than min_points finite points
  kTooFewAfterGate,       ///< fewer than min_points points passed the gate
  kNotSeparated,          ///< acquisition: the gated cluster is not compact or not separated (step 3a)
  kAcquiring,             ///< acquisition: a candidate is followed, not yet moving consistently for long enough
};
/// "tick", "accepted", "out_of_order", "too_few_finite_points", "too_few_after_gate",
/// "not_separated", "acquiring".
const char* to_string(BatchOutcome o);

/// Options of TargetEstimator; units in the names. Defaults fit the SFU setup (target ≈ 0.86 m tall,
/// moving ≤ 0.06 m/s, CoSLAM at ≈ 10 Hz).
struct TargetEstimatorOptions {
  double max_target_speed_mps = 1.0;      ///< travel gate: fastest the target is expected to move
  double gate_margin_m = 0.6;             ///< travel gate slack (target extent + point noise)
  double initial_gate_radius_m = 0.75;    ///< gate around the batch median with no trustworthy estimate
  std::size_t min_points = 11;            ///< points needed after the gate (SFU: more than 10)
  /// Points needed after the initial gate to (re)acquire a target (NEVER_SEEN / LOST); values
  /// below min_points mean min_points (the default: the SFU rule). Tried at 40 in the CoSLAM
  /// manifests against false first dynamic points (docs/results.md): not adopted, the three-robot
  /// run failed with it.
  std::size_t min_points_to_acquire = 0;
  double position_time_constant_s = 0.5;  ///< low-pass τ of the horizontal position
  double height_time_constant_s = 2.0;    ///< low-pass τ of the height
  double height_percentile = 0.95;        ///< quantile of the points' z taken as the target's top
  double floor_z_m = 0.0;                 ///< floor height in world (the target stands on it)
  double lost_timeout_s = 2.0;            ///< TRACKING → LOST after this long without an accepted batch
  /// Visible-surface bias correction (update() with viewpoints): the median is pushed this far
  /// away from the cameras. For the simulated target (8-sided prism, circumradius 0.2 m) the
  /// median of visible-surface points measured 0.13–0.15 m in front of the axis; 0 = off.
  double surface_offset_m = 0.0;
  double velocity_window_s = 1.0;         ///< window of the velocity fit
  // ---- acquisition of a never-seen target (file brief, step 3a); acquire_window_s = 0: off (SFU) ----
  double acquire_window_s = 0.0;          ///< the candidate must be followed this long, s (0: first batch acquires)
  double acquire_min_travel_m = 0.05;     ///< net fitted travel over the window, m
  double acquire_max_residual_m = 0.05;   ///< RMS of the candidate medians about the fitted line, m
  double acquire_max_spread_m = 0.4;      ///< quantile of the horizontal distance to the cluster median, m
  double acquire_spread_quantile = 0.8;   ///< which quantile acquire_max_spread_m bounds
  double acquire_min_share = 0.5;         ///< share of the batch's finite points in the cluster
  double acquire_max_jump_m = 0.15;       ///< candidate median jitter allowed between batches, m
  double acquire_max_gap_s = 0.5;         ///< longest time without a qualifying batch before starting again, s
  double min_position_sigma_m = 0.01;     ///< floor of the measurement standard deviation
  double process_speed_sigma_mps = 0.2;   ///< random-walk speed of the covariance propagation
  GeometricMedianOptions median;          ///< Weiszfeld settings

  /// Throws InvalidArgument listing every broken rule ("target_estimator.min_points = 0: ...").
  void validate() const;
};

/// One estimate of the target (world frame, m). Position etc. are NaN while NEVER_SEEN.
struct TargetEstimate {
  TargetState state = TargetState::kNeverSeen;
  bool stale = true;                   ///< true unless TRACKING (LOST or NEVER_SEEN: do not trust as current)
  Time stamp;                          ///< time the estimate refers to: the batch stamp, or tick()'s now
  Time last_observed;                  ///< stamp of the last accepted batch (0 while NEVER_SEEN)
  double age_s = 0.0;                  ///< stamp − last_observed, s
  Eigen::Vector3d position_world_m = Eigen::Vector3d::Constant(kNaN);     ///< target centre (filtered)
  Eigen::Vector3d velocity_world_mps = Eigen::Vector3d::Zero();           ///< from the output positions
  bool velocity_valid = false;         ///< false until the velocity window is filled, and when not TRACKING
  Eigen::Matrix3d position_covariance_m2 = Eigen::Matrix3d::Constant(kNaN);  ///< see file brief, step 9
  double height_m = kNaN;              ///< filtered target height above the floor
  // ---- diagnostics of the last batch ----
  BatchOutcome outcome = BatchOutcome::kTick;
  std::string reason;                  ///< human-readable outcome, with the numbers
  std::size_t num_points_received = 0; ///< points in the batch
  std::size_t num_points_nonfinite = 0;///< NaN/inf points dropped
  std::size_t num_points_gated_out = 0;///< finite points outside the gate
  std::size_t num_points_used = 0;     ///< points that went into the median
  double gate_radius_m = kNaN;         ///< radius of the gate applied
  bool initial_gate = false;           ///< the gate was the initial (batch-median) one
  Eigen::Vector3d median_world_m = Eigen::Vector3d::Constant(kNaN);  ///< unfiltered median of the used points
  double measured_height_m = kNaN;     ///< unfiltered height of this batch
  int median_iterations = 0;           ///< Weiszfeld iterations
  // ---- acquisition (step 3a), while NEVER_SEEN with acquire_window_s > 0 ----
  double cluster_spread_m = kNaN;      ///< this batch's cluster spread (acquire_spread_quantile), m
  double cluster_share = kNaN;         ///< share of the finite points in the cluster
  double acquire_span_s = 0.0;         ///< time the current candidate has been followed, s
  double acquire_travel_m = kNaN;      ///< fitted travel over the window, m
  double acquire_residual_m = kNaN;    ///< RMS residual about the fitted line, m
  double acquire_speed_mps = kNaN;     ///< fitted speed, m/s

  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
};

/// Stateful estimator of one target (seed 000 §III-A.3). Not thread-safe; one instance per target.
class TargetEstimator {
 public:
  /// Validates the options (throws InvalidArgument).
  explicit TargetEstimator(TargetEstimatorOptions options = {});

  /// Feeds one batch of dynamic points (world, m) observed at `stamp` and returns the estimate at
  /// `stamp`. A batch not newer than the previous one is ignored (outcome kOutOfOrder, the estimate
  /// is returned unchanged). A rejected batch leaves position/velocity unchanged but still advances
  /// the LOST timeout.
  const TargetEstimate& update(std::span<const Eigen::Vector3d> points_world_m, Time stamp);
  /// Same, knowing where the cameras that saw the points stand (floor plane, world): with
  /// surface_offset_m > 0 the batch median is moved that far away from the cameras' mean
  /// position, because dynamic points lie on the side of the target the cameras see (the median
  /// of visible-surface points sits between the surface and the axis; seed 000 §IV-C names this
  /// bias). No viewpoints or offset 0: update(points, stamp).
  const TargetEstimate& update(std::span<const Eigen::Vector3d> points_world_m, Time stamp,
                               std::span<const Eigen::Vector2d> viewpoints_world_m);

  /// Time passes without points: applies the LOST timeout at `now` and returns the estimate at `now`
  /// (covariance grown by the age). `now` before the last batch changes nothing but the stamp.
  const TargetEstimate& tick(Time now);

  /// The last estimate returned.
  const TargetEstimate& latest() const { return estimate_; }
  TargetState state() const { return estimate_.state; }
  const TargetEstimatorOptions& options() const { return options_; }
  /// Back to NEVER_SEEN.
  void reset();

 private:
  struct Sample {
    Time stamp;
    Eigen::Vector3d position;
  };
  void apply_timeout(Time now);
  void refresh_outputs(Time now);
  void update_velocity();
  /// Step 3a on this batch's gated points `used_` (median `centre`); true when acquired.
  bool acquisition_step(Time stamp, const Eigen::Vector3d& centre);

  TargetEstimatorOptions options_;
  TargetEstimate estimate_;
  std::optional<Time> last_batch_stamp_;
  Eigen::Vector2d filtered_xy_ = Eigen::Vector2d::Zero();
  double filtered_height_m_ = 0.0;
  Eigen::Matrix3d filter_covariance_ = Eigen::Matrix3d::Zero();
  std::deque<Sample> window_;
  std::deque<Sample> candidate_;  // acquisition: the candidate's batch medians (step 3a)
  std::vector<Eigen::Vector3d> finite_;  // scratch
  std::vector<Eigen::Vector3d> used_;    // scratch
  std::vector<double> z_;                // scratch
};

}  // namespace encircle::target_estimator
