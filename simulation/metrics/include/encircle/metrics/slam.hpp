#pragma once
/// @file
/// The SLAM judged against ground truth (design.md "SLAM pose error and scale drift against
/// ground truth, dynamic-point precision and recall"; seed 000 §IV-C): what CoSLAM (or the
/// reference source standing in for it) publishes — base poses on rt/<r>/pose, dynamic points on
/// rt/slam/dynamic_points, the static map on rt/slam/map_points — is compared with the simulation's
/// truth *at each sample's own stamp* (the capture time), interpolated from the ground-truth
/// samples, so the SLAM's processing latency does not count as pose error.
///
/// Definitions (also written into summary.json as "slam_rule"; see
/// simulation/metrics/README-slam.md):
/// - pose error: |estimated − true base position| in the floor plane, and the yaw error, of every
///   rt/<r>/pose sample; ATE = RMS of the pose errors of a robot from its first pose on (no
///   re-alignment: the world frame is the one the tags fixed, the one the controllers live with);
///   overall ATE = RMS over every robot's pose errors pooled.
/// - scale ratio: estimated / true distance between the first two robots (snapshot order), from
///   two poses whose stamps are within pair_tolerance_s; scale error = |ratio − 1|.
/// - target region: within target_margin_m of the solid upright cylinder that circumscribes the
///   target prism (radius r, 0 ≤ z ≤ H, at the true target position at the stamp); the cylinder is
///   at most r·(1 − cos(π/faces)) (1.5 cm by default) outside the prism's faces.
/// - dynamic precision (3D): Σ reported dynamic points in the target region / Σ reported, over the
///   dynamic-point samples taken while the target moves (truth speed > moving_speed_mps).
/// - recall and target left static (3D, needs rt/slam/map_points): the target surface band is the
///   target region above floor_margin_m (floor points next to the target's base are not target).
///   For every dynamic-point sample while the target moves, D = its dynamic points in the band
///   around the target at the sample's stamp, S = points of the latest static map (stamp t_m ≤
///   the sample's) in the band around the target at t_m — static map points the target stood on
///   when the map was taken, i.e. target points wrongly left static. A map counts only if the
///   target had been moving for moving_grace_s when it was taken (a target point cannot be seen
///   moving before it moved a few mm; without the grace a map taken as the target starts would
///   count the whole parked target as left static until the next map, a second later); samples
///   without such a map do not enter the recall. recall = ΣD / Σ(D + S), target_static_share =
///   ΣS / Σ(D + S) = 1 − recall. Limits versus the pixel labels of the offline evaluation
///   (coslam_eval, encircle slam): uncertain points are not published (the labels count them in
///   the denominator), a target point left static stays where it was triangulated and is counted
///   only while the target still covers that place, the map arrives at 1 Hz (its S is repeated for
///   every sample until the next map), and background points inside the band (rare: the target
///   is 0.4 m wide) count as target.
/// Pure C++: no DDS.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "encircle/core/time.hpp"
#include "encircle/geometry/pose.hpp"
#include "encircle/geometry/target.hpp"
#include "encircle/metrics/instant.hpp"
#include "encircle/metrics/summary.hpp"

namespace encircle::metrics {

/// How the SLAM is judged (m, s).
struct SlamEvalOptions {
  double target_margin_m = 0.1;      ///< a point this close to the target cylinder is on the target
  double floor_margin_m = 0.05;      ///< recall / left static: points below this height are floor
  double moving_speed_mps = 0.01;    ///< the target moves above this true speed
  double moving_grace_s = 0.5;       ///< a static map counts once the target moved this long
  double truth_history_s = 5.0;      ///< ground truth kept for matching stamps (≥ SLAM latency)
  double max_truth_gap_s = 0.25;     ///< truth samples bracketing a stamp at most this far apart
  double pair_tolerance_s = 0.05;    ///< two robots' poses this close in time give a scale sample
  double min_pair_distance_m = 0.2;  ///< scale samples need the robots at least this far apart
  double plot_hold_s = 0.5;          ///< a metrics.csv row shows the latest record this recent
  /// Throws InvalidArgument naming every broken field (scope "metrics.slam").
  void validate() const;
};

/// Distance from a point to the solid upright cylinder circumscribing the target prism at `target`
/// (radius model.radius_m, 0 ≤ z ≤ model.height_m), m; 0 inside.
double distance_to_target_m(const Eigen::Vector3d& p_in_world, const geometry::Pose2D& target,
                            const geometry::TargetModel& model);

/// Ground truth at one instant.
struct TruthState {
  Time stamp;
  std::vector<std::pair<std::string, geometry::Pose2D>> robots;  ///< base poses, snapshot order
  geometry::Pose2D target;
  double target_speed_mps = kNaN;  ///< over the truth interval containing the stamp
  /// The robot's base pose, or nullptr.
  const geometry::Pose2D* robot(const std::string& name) const;
};

/// Ground truth over a sliding window of time, interpolated at any stamp inside it.
class TruthHistory {
 public:
  /// Keeps `keep` of history; bracketing samples more than `max_gap` apart do not interpolate.
  TruthHistory(Duration keep, Duration max_gap);
  /// Adds the truth of a snapshot; a stamp not after the last one is ignored (returns false).
  bool add(const Snapshot& snapshot);
  /// Truth at t: linear between the bracketing samples (yaw along the shorter arc); nullopt when
  /// t is outside the kept span or the bracketing samples are more than max_gap apart.
  std::optional<TruthState> at(Time t) const;
  bool empty() const { return samples_.empty(); }
  Time oldest() const;  ///< of the kept span; throws std::logic_error when empty
  Time latest() const;  ///< throws std::logic_error when empty

 private:
  Duration keep_, max_gap_;
  std::deque<TruthState> samples_;
};

/// One rt/<r>/pose sample against the truth at its stamp.
struct SlamPoseRecord {
  std::string robot;
  Time stamp;
  geometry::Pose2D estimate;
  geometry::Pose2D truth;
  double position_error_m = kNaN;  ///< floor plane
  double yaw_error_rad = kNaN;     ///< estimate − truth, wrapped to (−π, π]
};

/// Estimated / true distance between the first two robots.
struct SlamScaleRecord {
  Time stamp;  ///< the later of the two poses' stamps
  double estimated_distance_m = kNaN;
  double true_distance_m = kNaN;
  double ratio = kNaN;
};

/// One rt/slam/dynamic_points sample against the truth at its stamp (see the file comment).
struct SlamPointsRecord {
  Time stamp;
  bool target_moving = false;
  int reported = 0;              ///< dynamic points in the sample
  int near_target = 0;           ///< … in the target region (precision numerator)
  int dynamic_on_surface = 0;    ///< … in the surface band (D)
  bool have_static_map = false;  ///< a map taken while the target moved (see the file comment)
  int static_on_surface = 0;     ///< that map's points in the surface band at its stamp (S)
  std::size_t static_map_points = 0;
};

/// Collects the SLAM's outputs, matches them to ground truth by stamp and keeps the records.
/// Samples newer than the latest truth wait for it; samples whose stamp the truth no longer (or
/// never) covers are dropped and counted. Not thread-safe.
class SlamEvaluator {
 public:
  /// Validates the options (throws InvalidArgument).
  SlamEvaluator(SlamEvalOptions options, geometry::TargetModel target);

  /// Adds a ground-truth sample and evaluates every waiting sample it now covers.
  void add_truth(const Snapshot& snapshot);
  /// A base pose the SLAM estimated for `robot` at `stamp` (rt/<r>/pose). Non-finite: ignored.
  void add_pose(const std::string& robot, Time stamp, const geometry::Pose2D& base_estimate);
  /// A dynamic-point sample (rt/slam/dynamic_points); non-finite points are ignored.
  void add_dynamic_points(Time stamp, std::vector<Eigen::Vector3d> points_in_world);
  /// A static-map sample (rt/slam/map_points); non-finite points are ignored.
  void add_static_map(Time stamp, std::vector<Eigen::Vector3d> points_in_world);

  /// True once a dynamic-point or static-map sample arrived: the run has SLAM topics.
  bool active() const { return active_; }
  bool has_static_map() const { return map_received_; }
  const std::vector<SlamPoseRecord>& poses() const { return poses_; }
  const std::vector<SlamScaleRecord>& scale() const { return scale_; }
  const std::vector<SlamPointsRecord>& points() const { return points_; }
  /// Samples dropped: stamp before the kept truth, in a truth gap, of an unknown robot.
  std::size_t unmatched() const { return unmatched_; }
  /// Samples still waiting for truth.
  std::size_t pending() const { return pending_poses_.size() + pending_points_.size(); }
  const SlamEvalOptions& options() const { return options_; }
  const geometry::TargetModel& target_model() const { return target_; }

 private:
  struct PendingPose {
    std::string robot;
    Time stamp;
    geometry::Pose2D estimate;
  };
  struct PendingPoints {
    Time stamp;
    std::vector<Eigen::Vector3d> points;
  };
  struct StaticMap {
    Time stamp;
    std::vector<Eigen::Vector3d> points;
    bool evaluated = false;  ///< on_surface and usable computed (once truth covers the stamp)
    bool usable = false;     ///< the target had been moving for moving_grace_s
    int on_surface = 0;
  };
  bool in_surface_band(const Eigen::Vector3d& p, const geometry::Pose2D& target) const;
  void evaluate_pose(const PendingPose& p, const TruthState& truth);
  void evaluate_points(const PendingPoints& p, const TruthState& truth);
  void evaluate_map(StaticMap& map) const;
  void drain();

  SlamEvalOptions options_;
  geometry::TargetModel target_;
  TruthHistory truth_;
  std::vector<std::string> pair_;  ///< the first two robots of the first truth sample
  std::deque<PendingPose> pending_poses_;
  std::deque<PendingPoints> pending_points_;
  std::deque<StaticMap> maps_;
  std::vector<SlamPoseRecord> poses_;
  std::vector<SlamScaleRecord> scale_;
  std::vector<SlamPointsRecord> points_;
  std::map<std::string, std::size_t> last_pose_;    ///< robot -> index in poses_
  std::map<std::string, std::size_t> last_paired_;  ///< robot -> pose index used in a scale pair
  std::size_t unmatched_ = 0;
  bool active_ = false;
  bool map_received_ = false;
};

/// The SLAM part of summary.json from the records (see the file comment); `robots` in summary
/// order; the scale error maximum uses records with stamp ≥ settle_time_s.
SlamSummary summarize_slam(const SlamEvaluator& slam, const std::vector<std::string>& robots,
                           double settle_time_s);

/// Columns the SLAM adds to metrics.csv (when the evaluator is active): global, then per robot
/// (suffix `_<robot>`). Each row shows the latest record with a stamp ≤ the row's time and at most
/// SlamEvalOptions::plot_hold_s old (NaN otherwise).
const std::vector<std::string>& slam_global_columns();
const std::vector<std::string>& slam_robot_column_stems();

}  // namespace encircle::metrics
