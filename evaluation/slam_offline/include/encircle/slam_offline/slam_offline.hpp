#pragma once
/// @file
/// CoSLAM on a recording (`encircle slam RECORDING --out DIR`): the original CoSLAM's use on
/// pre-recorded videos (seed 000 §III-A; Zou & Tan ran it offline on synchronised sequences).
/// Reads an MCAP recording (components/bag, docs/bag-format.md), runs coslam::CoSlam on its frame
/// sets and writes per frame set the camera poses, the dynamic points and, at the end, the static
/// map; when the recording holds the simulation's ground truth it also judges the run against it,
/// with the same definitions as the metrics component's summary.json (metrics/slam.hpp) plus the
/// pixel-label figures of the CoSLAM evaluation (encircle/coslam_eval/evaluation.hpp).
///
/// Inputs (topic names as the simulation and the recorder write them):
/// - rt/slam/frame_set (encircle::msg::FrameSet, JPEG frames) — or, when the recording has none,
///   every camera's rt/<r>/camera/image/compressed, grouped into sets by nearest capture stamps
///   (within sync_tolerance_s of the first camera's);
/// - rt/<r>/camera/camera_info (the first sample per camera; missing: the default 640×480,
///   f = 643 px pinhole, with a warning);
/// - optional rt/sim/ground_truth (robot base and camera poses, target pose) and
///   rt/sim/<r>/frame_truth (per-pixel labels PNG).
/// Outputs in out_dir: poses.csv, dynamic_points.csv, map_points.csv, summary.json, and with
/// ground truth evaluation.csv (evaluation/slam_offline/README.md describes every column).
/// A damaged recording (cut, interrupted, corrupt chunk) is processed as far as it is readable
/// and the damage is reported (OfflineSlamResult::damage, summary.json "damage").
#include <cstdint>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "encircle/coslam/coslam.hpp"
#include "encircle/metrics/slam.hpp"

namespace encircle::slam_offline {

/// A recording that cannot be used: missing, not MCAP, without frames, or with frames the
/// configuration does not fit. what() names the recording and what is wrong.
class OfflineError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// CoSLAM settings used offline: the back-end's defaults with a synchronous bundle adjustment
/// (deterministic: the same recording gives the same output).
coslam::CoSlamOptions default_offline_slam_options();

/// What to run on which recording.
struct OfflineSlamOptions {
  std::filesystem::path recording;  ///< MCAP file
  std::filesystem::path out_dir;    ///< created if missing
  /// Camera (robot) names in frame-set order; empty: every camera of the first frame set (or,
  /// without frame sets, every rt/<r>/camera/image/compressed topic, sorted).
  std::vector<std::string> cameras;
  std::string frame_set_topic = "rt/slam/frame_set";
  std::string ground_truth_topic = "rt/sim/ground_truth";
  double sync_tolerance_s = 0.02;  ///< per-camera images: max stamp distance within a set
  /// AR tags [id, x_m, y_m, centre_height_m, yaw_deg, side_m] as the coslam component's `markers`
  /// parameter (geometry::ar_tags_from_rows; empty: the default layout). Ignored when
  /// slam.init.markers is already filled.
  std::vector<std::vector<double>> markers;
  /// Back-end settings; camera_names and calibrations are filled from the recording.
  coslam::CoSlamOptions slam = default_offline_slam_options();
  double camera_height_m = 0.45;        ///< mount: optical centre above the base (base poses)
  double camera_yaw_offset_deg = 90.0;  ///< mount: optical axis relative to the heading
  /// The static map is sampled this often after initialisation, as the coslam component
  /// publishes rt/slam/map_points (the 3D recall uses the latest sample, as online).
  double map_period_s = 1.0;
  metrics::SlamEvalOptions evaluation;  ///< thresholds of the comparison with ground truth
  std::uint64_t max_frames = 0;         ///< stop after this many frame sets (0: all)
  /// Throws InvalidArgument naming every broken field (scope "slam_offline").
  void validate() const;
};

/// Progress, reported after every frame set.
struct OfflineProgress {
  std::uint64_t frames_done = 0;
  std::uint64_t frames_total = 0;  ///< from the recording's index (0 when unknown)
  bool initialized = false;
  double last_frame_ms = 0.0;  ///< CoSLAM time of the last set
  std::size_t dynamic_points = 0;
};

/// Called after every frame set; return false to stop early.
using ProgressCallback = std::function<bool(const OfflineProgress&)>;

/// One robot's figures against ground truth (NaN without it).
struct RobotResult {
  std::string name;
  double ate_m = metrics::kNaN;  ///< base position, floor plane, RMS (as the metrics component)
  double camera_ate_m = metrics::kNaN;          ///< camera centre, 3D, RMS (as coslam_eval)
  double max_position_error_m = metrics::kNaN;  ///< base
  double poses = 0;                             ///< poses compared with truth
  std::uint64_t lost_frames = 0;  ///< frame sets after initialisation with the camera not tracking
};

/// What a run did and measured.
struct OfflineSlamResult {
  std::vector<std::string> cameras;
  std::uint64_t frames = 0;  ///< frame sets processed
  bool stopped_early = false;
  bool initialized = false;
  double init_time_s = metrics::kNaN;  ///< from the first frame set to the initialising one
  std::string init_failure;            ///< the last reason before initialisation (or never)
  double median_ms = metrics::kNaN;    ///< CoSLAM time per frame set after initialisation
  double p99_ms = metrics::kNaN;
  std::uint64_t undecodable_images = 0;
  std::vector<std::string> warnings;  ///< defaults used, undecodable images, unmatched truth
  std::vector<std::string> damage;    ///< the bag reader's reports ("offset N: what")
  bool has_ground_truth = false;
  bool has_frame_truth = false;  ///< label frames matched to processed frame sets
  // Against ground truth (NaN without it); definitions in metrics/slam.hpp and the README.
  double slam_ate_m = metrics::kNaN;         ///< base, all robots pooled
  double slam_camera_ate_m = metrics::kNaN;  ///< camera centres, 3D, pooled
  double slam_scale_error_max = metrics::kNaN;
  double slam_scale_ratio_final = metrics::kNaN;
  double dynamic_precision = metrics::kNaN;  ///< 3D
  double dynamic_recall = metrics::kNaN;     ///< 3D, from the sampled static map
  double target_static_share = metrics::kNaN;
  double dynamic_points_per_frame = metrics::kNaN;
  double dynamic_precision_labels = metrics::kNaN;  ///< with frame truth: every view on target
  double dynamic_recall_labels = metrics::kNaN;
  double target_static_share_labels = metrics::kNaN;
  std::uint64_t label_frames = 0;  ///< frame sets judged by labels (target moving)
  std::vector<RobotResult> per_robot;
  std::vector<std::filesystem::path> files;  ///< written

  /// Multi-line human-readable summary (what `encircle slam` prints).
  std::string summary_text() const;
};

/// AR tag rows from a text file (`encircle slam --markers-file`): one tag per line, six numbers
/// `id x_m y_m centre_height_m yaw_deg side_m` separated by spaces or commas, `#` starts a
/// comment, blank lines are skipped. Throws InvalidArgument naming file:line for a malformed row
/// and when the file cannot be read or holds no row.
std::vector<std::vector<double>> read_marker_rows(const std::filesystem::path& path);

/// Runs CoSLAM over the recording and writes the outputs. Throws OfflineError for a recording
/// that cannot be used (named), InvalidArgument for invalid options, std::runtime_error when an
/// output cannot be written. Damage inside a readable recording is not an error: see `damage`.
OfflineSlamResult run_slam_offline(const OfflineSlamOptions& options,
                                   const ProgressCallback& progress = {});

}  // namespace encircle::slam_offline
