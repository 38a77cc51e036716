#pragma once
/// @file
/// The summary of a run computed from its metrics table (its file form, summary.json, is in
/// files.hpp).
///
/// Definitions (also written into summary.json as "surround_rule" and "settle_rule"):
/// - surround: the first sample at which at least 2 cameras see the whole target (the robots have
///   found and encircled it; seed 000 §IV-B "once detected ... began their encirclement") and keep
///   seeing it for SummaryOptions::surround_hold_s (default 0: that first sample).
///   surround_time_s is NaN (JSON null) when that never happens.
/// - settle_time_s = surround_time_s + SummaryOptions::settle_delay_s (the first sample's time when
///   the target was never surrounded). Error statistics (mean / max of |yaw|, |ratio|, |neighbour|
///   errors, truth and estimate, and the position errors) use the samples with
///   time_s >= settle_time_s, over every robot; a NaN sample (no estimate, no neighbour) is
///   skipped.
/// - frac_time_target_seen_by_2plus: fraction of samples from surround_time_s on at which >= 2
///   cameras see the whole target (0 when never surrounded). Samples are taken at a fixed rate of
///   simulation time, so a fraction of samples is a fraction of time.
/// - minimum distances use the whole run.
/// - neighbour_error_settle_time_s: the first time after which |neighbour error| of every robot
///   stays within SummaryOptions::neighbour_band_rad until the end; NaN when the last sample is
///   outside the band.
/// NaN statistics (nothing to average) are written as JSON null and read back as NaN.
#include <cstddef>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "encircle/metrics/instant.hpp"
#include "encircle/metrics/table.hpp"

namespace encircle::metrics {

/// How a run is summarized.
struct SummaryOptions {
  double settle_delay_s = 10.0;  ///< s after the surround before errors are averaged
  /// s that >= 2 cameras must keep seeing the target for the surround to count (0: one sample;
  /// raise it if a brief two-camera glimpse during the approach should not start the clock).
  double surround_hold_s = 0.0;
  double neighbour_band_rad = deg_to_rad(10.0);  ///< band for neighbour_error_settle_time_s
  /// A robot whose orbit controller (rt/<r>/orbit/state) has been heard and then is silent for
  /// longer than this has dropped out (MetricsRecorder). The same as the orbit controllers'
  /// neighbour_timeout_s (0.8 s; a test keeps the two defaults equal), so summary.json's
  /// detected_s is when the robots themselves drop it (was 1 s: 41.05 s against their 40.85 s).
  double dropout_timeout_s = 0.8;
  /// Throws InvalidArgument naming every broken field.
  void validate() const;
};

/// Mean and max of |x| over the samples that have a value; NaN when none has.
struct AbsStats {
  double mean = kNaN;
  double max = kNaN;
};

/// The orbit errors (seed 000 eqs. 1–4: yaw, height ratio, neighbour angle) and the base
/// position error over the settled samples — of one robot, or of every robot pooled. The plain
/// figures are measured from ground truth; `est_` ones from the system's own estimates (what the
/// controllers act on); the discrepancies are mean |est − truth| of each error.
struct OrbitErrors {
  AbsStats yaw_rad;
  AbsStats est_yaw_rad;
  AbsStats ratio;
  AbsStats est_ratio;
  AbsStats neighbour_rad;
  AbsStats est_neighbour_rad;
  double yaw_discrepancy_rad = kNaN;        ///< mean |est − truth| yaw error
  double ratio_discrepancy = kNaN;          ///< mean |est − truth| ratio error
  double neighbour_discrepancy_rad = kNaN;  ///< mean |est − truth| neighbour error
  AbsStats position_m;                      ///< |estimated − true base position|
};

/// Summary statistics of one robot.
struct RobotSummary {
  std::string name;
  std::string neighbour;                ///< a priori neighbour, "closest" or "" (none)
  double frac_time_sees_target = kNaN;  ///< after the surround
  double min_target_distance_m = kNaN;
  double min_wall_distance_m = kNaN;
  OrbitErrors errors;  ///< this robot's samples from settle_time_s on
};

/// SLAM statistics of one robot (slam.hpp; counts stored as doubles for the JSON tables).
struct SlamRobotSummary {
  std::string name;
  double poses = 0.0;   ///< rt/<r>/pose samples matched to truth
  double ate_m = kNaN;  ///< RMS base position error, floor plane, from the first pose
  double max_position_error_m = kNaN;
  double mean_abs_yaw_error_rad = kNaN;
};

/// The SLAM against ground truth (slam.hpp); `evaluated` is false — and summary.json has none
/// of these keys — when the run had no SLAM topics (no rt/slam/dynamic_points nor
/// rt/slam/map_points sample).
struct SlamSummary {
  bool evaluated = false;
  double poses_evaluated = 0.0;
  double point_frames = 0.0;       ///< dynamic-point samples taken while the target moved
  double unmatched_samples = 0.0;  ///< SLAM samples no ground truth covered
  double ate_m = kNaN;             ///< all robots' pose errors pooled (RMS)
  /// ate_m after the one rigid motion of the floor plane (rotation and translation, the same for
  /// every robot: one world frame) that minimises it, in closed form (Horn): TUM's ATE. What is
  /// left is the trajectories' shape error; ate_m − this is the world frame's drift from the tags.
  double ate_aligned_m = kNaN;
  double alignment_offset_m = kNaN;  ///< that motion's shift of the estimates' centroid, m
  double alignment_yaw_rad = kNaN;   ///< that motion's rotation, rad
  double max_position_error_m = kNaN;
  double mean_abs_yaw_error_rad = kNaN;
  double scale_error_max = kNaN;   ///< max |ratio − 1| from settle_time_s on
  double scale_error_mean = kNaN;  ///< mean |ratio − 1| from settle_time_s on (less noise-bound)
  double scale_ratio_final = kNaN;
  double scale_samples = 0.0;
  double dynamic_precision = kNaN;  ///< 3D: reported dynamic points near the target / reported
  double dynamic_recall = kNaN;     ///< null without rt/slam/map_points
  double target_static_share = kNaN;
  double dynamic_points_per_frame = kNaN;   ///< mean reported while the target moved
  double target_margin_m = kNaN;            ///< echo of SlamEvalOptions::target_margin_m
  double floor_margin_m = kNaN;             ///< echo of SlamEvalOptions::floor_margin_m
  std::vector<SlamRobotSummary> per_robot;  ///< in Summary::robots order
};

/// The settings a run was measured with (echoed into summary.json for the report).
struct RunConfig {
  double desired_ratio = kNaN;
  double desired_target_distance_m = kNaN;  ///< d̂_T (seed 000 eq. 3)
  double desired_neighbour_angle_rad = kNaN;
  double desired_neighbour_distance_m = kNaN;  ///< d̂_N (seed 000 eq. 4)
  double horizontal_fov_rad = kNaN;
  double camera_yaw_offset_rad = kNaN;  ///< optical axis relative to the robot heading
  double focal_px = kNaN;
  double image_height_px = kNaN;
  double target_height_m = kNaN;
  double target_radius_m = kNaN;
  double settle_delay_s = kNaN;
  double surround_hold_s = kNaN;
  double neighbour_band_rad = kNaN;
  bool has_room = false;
  geometry::Room room;
  std::map<std::string, std::string> neighbour_of;
  bool closest_neighbour_fallback = true;
};

/// A robot that dropped out of the run: its orbit controller went silent (its host killed or
/// left, its link cut; issue 13). Written into summary.json only when a run has one.
struct DropoutEvent {
  std::string robot;
  std::string host;          ///< the manifest host its controller ran on
  double time_s = kNaN;      ///< its last orbit state: when it left
  double detected_s = kNaN;  ///< when it had been silent for SummaryOptions::dropout_timeout_s
  double rejoined_s = kNaN;  ///< its first orbit state after it (NaN: it never came back)
};

struct Summary;
/// summary.json.
struct Summary {
  std::vector<std::string> robots;
  std::size_t num_samples = 0;
  double start_time_s = kNaN;
  double end_time_s = kNaN;
  double duration_s = kNaN;
  bool target_path_completed = false;
  double target_path_progress = kNaN;  ///< max over the run
  double surround_time_s = kNaN;
  double settle_time_s = kNaN;
  double frac_time_target_seen_by_2plus = kNaN;
  double min_cameras_seeing_target_after_surround = kNaN;
  double min_robot_robot_distance_m = kNaN;
  double min_robot_target_distance_m = kNaN;
  double min_robot_wall_distance_m = kNaN;
  OrbitErrors errors;  ///< every robot's samples from settle_time_s on, pooled
  double neighbour_error_settle_time_s = kNaN;
  AbsStats target_position_m;     ///< |estimated − true target position| from settle_time_s on
  double realtime_factor = kNaN;  ///< simulated time / wall time, given by the caller
  SlamSummary slam;  ///< filled by summarize_slam() (MetricsRecorder does); summarize() leaves it
  RunConfig config;
  std::vector<RobotSummary> per_robot;  ///< in `robots` order
  /// Dropouts, in time order; empty in a run where every robot stayed (summary.json then has
  /// neither "dropouts" nor "team").
  std::vector<DropoutEvent> dropouts;
  /// With dropouts: the SummaryOptions::dropout_timeout_s they were detected with (NaN without).
  double dropout_timeout_s = kNaN;
  /// With dropouts: the same summary of the team that remained — each dropped robot is out
  /// (RobotSnapshot::in_team) from its time_s until it rejoined — which the success criteria judge
  /// (criteria.hpp); the fields above stay the whole team's. Null without dropouts.
  std::shared_ptr<const Summary> team;
};

/// Summarizes a metrics table. Throws InvalidArgument when the table has no rows or lacks a
/// column, or realtime_factor is negative or infinite (NaN: unknown).
Summary summarize(const MetricsTable& table, const MetricsOptions& metrics,
                  const SummaryOptions& options, double realtime_factor);

}  // namespace encircle::metrics
