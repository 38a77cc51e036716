#pragma once
/// @file
/// MetricsRecorder: the object the runtime binds to topics. Feed it one Snapshot per ground-truth
/// sample (with the latest estimates received) and, when the run has a SLAM, its stamped outputs
/// (add_slam_pose, add_dynamic_points, add_static_map: judged against the truth at their stamps,
/// slam.hpp); at the end of the run it writes metrics.csv and summary.json into the run directory.
///
/// Threading: not thread-safe; call from one thread (the component's executor).
#include <cstddef>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "encircle/metrics/instant.hpp"
#include "encircle/metrics/slam.hpp"
#include "encircle/metrics/summary.hpp"
#include "encircle/metrics/table.hpp"

namespace encircle::metrics {

/// Records a run's metrics and writes its outputs.
class MetricsRecorder {
 public:
  /// Validates both options (throws InvalidArgument naming the field).
  explicit MetricsRecorder(MetricsOptions metrics = {}, SummaryOptions summary = {},
                           SlamEvalOptions slam = {});

  /// Computes and stores the metrics of one instant. A stamp not after the previous one is a
  /// duplicate or late sample: it is dropped (counted in dropped_samples()) and false returned.
  /// Throws InvalidArgument on a malformed snapshot, or when the robot set differs from the first
  /// sample's.
  bool add(const Snapshot& snapshot);

  /// The SLAM's base pose of `robot` at `stamp` (rt/<r>/pose header stamp).
  void add_slam_pose(const std::string& robot, Time stamp, const geometry::Pose2D& base_estimate) {
    slam_.add_pose(robot, stamp, base_estimate);
  }
  /// A rt/slam/dynamic_points sample (its header stamp: the frame set's).
  void add_dynamic_points(Time stamp, std::vector<Eigen::Vector3d> points_in_world) {
    slam_.add_dynamic_points(stamp, std::move(points_in_world));
  }
  /// A rt/slam/map_points sample (the static map).
  void add_static_map(Time stamp, std::vector<Eigen::Vector3d> points_in_world) {
    slam_.add_static_map(stamp, std::move(points_in_world));
  }
  const SlamEvaluator& slam() const { return slam_; }
  /// `robot`'s orbit controller said its state at `stamp` (rt/<r>/orbit/state), from `host`: the
  /// robot is in the team. Heard once and then silent for longer than
  /// SummaryOptions::dropout_timeout_s at a later snapshot, it has dropped out (a DropoutEvent
  /// from its last stamp; heard again, it rejoined). A robot never heard from never drops out.
  /// A dropout within 2 × dropout_timeout_s of the last snapshot is the run's own shutdown (hosts
  /// stop one after another at the end of a wall-clock run) and is not reported.
  void add_orbit_state(const std::string& robot, const std::string& host, Time stamp);
  /// The dropouts seen so far (the shutdown rule applied at summary time only).
  const std::vector<DropoutEvent>& dropouts() const { return dropouts_; }

  /// The most recent metrics; throws std::logic_error before the first add().
  const InstantMetrics& last() const;
  const std::vector<InstantMetrics>& samples() const { return samples_; }
  std::size_t dropped_samples() const { return dropped_; }
  const MetricsOptions& metrics_options() const { return metrics_; }

  /// The time series so far.
  MetricsTable table() const;
  /// Summary of the run so far; `realtime_factor` is simulated time / wall time of the run.
  Summary summary(double realtime_factor) const;
  /// Writes run_dir/metrics.csv and run_dir/summary.json (run_dir must exist) and returns the
  /// summary. Throws std::runtime_error naming the file when it cannot be written.
  Summary write(const std::string& run_dir, double realtime_factor) const;

 private:
  MetricsOptions metrics_;
  SummaryOptions summary_options_;
  SlamEvaluator slam_;
  /// The dropouts to report and the team's summary (Summary::team) from the stored snapshots.
  void summarize_team(Summary& s) const;

  struct Heard {
    std::string host;
    Time last;
    bool out = false;
  };
  std::vector<InstantMetrics> samples_;
  std::vector<Snapshot> snapshots_;  ///< kept to judge the remaining team after a dropout
  std::map<std::string, Heard> heard_;
  std::vector<DropoutEvent> dropouts_;
  std::vector<std::string> robots_;
  std::size_t dropped_ = 0;
};

}  // namespace encircle::metrics
