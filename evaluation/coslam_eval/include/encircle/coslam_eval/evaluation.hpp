#pragma once
/// @file
/// Evaluation of the CoSLAM back-end against ground truth on a scripted, rendered sequence
/// (no DDS): world_sim moves the robots and the target, sim_camera renders every robot's view
/// (with per-pixel labels), CoSlam processes the frame sets, and the results are compared:
///  * per-robot absolute trajectory error of the camera centres in the world frame fixed by
///    the tags (no re-alignment: the SLAM's world frame is the one the controllers use);
///  * scale error over time: estimated / true distance between two robots' cameras, and
///    estimated / true distance each robot travelled over a sliding window;
///  * dynamic-point precision (reported dynamic points whose pixels the renderer labels
///    "target" in every view) and recall (map points observed on the target that are reported
///    dynamic), and the share of target-surface points left static — while the target moves.
///
/// The sequence (seed 000 §IV-B): robots side by side, cameras aimed at the target's start
/// area with the ArUco tags; everything still while CoSLAM initialises; the target starts
/// driving its path; once it has been seen moving the robots orbit it (seed 000: "once
/// detected, the controller was engaged"; eqs. 1–2 on ground truth, constant speed — the SLAM
/// is evaluated, not the controller); the tags are removed once the robots have moved.
/// Why this order (measured, see the README): in the default room the walls are 6–7 m away, so
/// a camera's translation is carried by near structure — the tags, the floor, the target. A
/// target that is in the map as static and starts moving while the cameras move drags their
/// poses; cameras that stand still while it starts are held (PoseOptions::stationary_median_px)
/// and classify it cleanly; tags removed before the robots moved leave only far structure plus
/// a few false near matches, and the translation drifts.
/// Library encircle::coslam_eval (depends on the simulation; the core does not).
#include <Eigen/Geometry>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "encircle/coslam/coslam.hpp"

namespace encircle::coslam {

/// The scripted sequence.
struct SequenceOptions {
  int num_robots = 2;
  double duration_s = 20.0;
  double fps = 30.0;
  double tags_removed_s = 6.0;    ///< the markers are taken away at this time (after init)
  double robots_start_s = 4.0;    ///< robots start orbiting (the target has been seen moving)
  double target_start_s = 2.0;    ///< target starts driving its path
  double robot_speed_mps = 0.15;  ///< orbit speed
  double heading_gain = 1.5;      ///< ω = gain · (θ_D − θ), rad/s per rad
  double spacing_gain = 2.0;      ///< Table I speed rule: v·(1 ± gain·(d − d̂_N)), per m
  double look_at_x_m = 0.5;       ///< cameras aimed here at the start (tags and target in view)
  double look_at_y_m = 0.3;
  double spacing_m = 0.99;      ///< between neighbours (seed 000 eq. 4: d̂_N for 30°)
  double standoff_m = 2.0;      ///< from the look-at point
  double noise_sigma_dn = 1.5;  ///< sensor noise of the renderer
  /// The SLAM is told tag coordinates scaled by (1 + this) about their centroid: an initial
  /// scale error (a mis-measured tag layout) for exercising the scale correction.
  double tag_scale_error = 0.0;
  std::uint64_t seed = 1;
  /// Throws InvalidArgument naming the field (scope "coslam.sequence").
  void validate() const;
};

/// Ground-truth comparison of one frame set.
struct FrameEvaluation {
  double t_s = 0.0;
  bool initialized = false;
  std::vector<double> position_error_m;  ///< per robot (NaN before init or when not tracking)
  std::vector<double> rotation_error_rad;
  std::vector<Eigen::Isometry3d> T_world_camera_true;  ///< per robot, ground truth
  double baseline_ratio = 0.0;  ///< |c0 − c1| estimated / true (0 when unavailable)
  int dynamic_reported = 0;
  int dynamic_on_target = 0;  ///< reported dynamic points labelled target in all views
  int dynamic_near_target =
      0;                   ///< reported dynamic points within 0.1 m of the true target prism (3D)
  int target_points = 0;   ///< observed map points labelled target in all views
  int target_dynamic = 0;  ///< … of which reported dynamic
  int target_static = 0;   ///< … of which static
  int target_uncertain = 0;
  std::vector<std::uint64_t> target_point_ids;  ///< observed map points labelled target (sorted)
  bool target_moving = false;
  Eigen::Vector2d target_xy_m = Eigen::Vector2d::Zero();  ///< the true target's axis (x, y), world
  double processing_ms = 0.0;
  StageTimes times;
  ClassCounts counts;
  double scale = 1.0;
};

/// Summary over a run.
struct EvaluationReport {
  bool initialized = false;
  double init_time_s = 0.0;
  std::string init_failure;        ///< last failure before initialisation
  std::vector<double> ate_rmse_m;  ///< per robot, frames after init
  std::vector<double> max_position_error_m;
  std::vector<double> mean_rotation_error_deg;
  std::vector<double> final_position_error_m;
  std::vector<int> lost_frames;           ///< per robot, frames not tracking after init
  double final_baseline_ratio = 0.0;      ///< at the end of the run
  double max_baseline_ratio_error = 0.0;  ///< max |ratio − 1| after init
  double travel_ratio = 0.0;  ///< Σ estimated / Σ true path length of the cameras after init
  // Two measures of the classification, named apart (docs/results.md, "Dynamic points"): the
  // *_labels figures judge each reported point by the rendered pixel label under its projection
  // in every view (the CoSLAM evaluation's measure); dynamic_precision is the run summary's 3-D
  // measure (metrics/slam.cpp), the share of reported points within 0.1 m of the true target.
  double dynamic_precision_labels = 0.0;  ///< while the target moves: reported points on the target
  double dynamic_precision = 0.0;         ///< 3-D: share within 0.1 m of the true target prism
  double dynamic_recall_labels = 0.0;     ///< target points reported dynamic (pixel labels)
  double target_static_share_labels = 0.0;  ///< target points left static (pixel labels)
  double dynamic_points_per_frame = 0.0;    ///< mean reported while the target moves
  double median_ms = 0.0;                   ///< processing time per frame set (tracking included)
  double p99_ms = 0.0;
  StageTimes median_stage;  ///< per-stage medians
  int frames = 0;
  std::vector<FrameEvaluation> per_frame;

  /// Multi-line human-readable summary.
  std::string summary() const;
  /// Writes per_frame as CSV (one row per frame set). Throws std::runtime_error on I/O failure.
  void write_csv(const std::string& path) const;
};

/// One rendered frame set of the sequence with its ground truth.
struct SimulatedFrameSet {
  double t_s = 0.0;
  FrameSetInput input;  ///< what CoSlam::process takes
  std::vector<Eigen::Isometry3d> T_world_camera_true;
  std::vector<cv::Mat> labels;  ///< per camera, CV_8UC1 sim_camera::PixelLabel
  Eigen::Vector2d target_xy_m = Eigen::Vector2d::Zero();
  bool target_moving = false;
};

/// The scripted sequence without the SLAM: world, scene, renderers and the scripted robots.
/// The robots are driven from ground truth only, so frames can be rendered ahead (benchmarks).
class SequenceSimulator {
 public:
  /// Validates the options (throws InvalidArgument) and builds the world and the scene.
  explicit SequenceSimulator(const SequenceOptions& options);
  ~SequenceSimulator();
  SequenceSimulator(const SequenceSimulator&) = delete;
  SequenceSimulator& operator=(const SequenceSimulator&) = delete;

  /// Fills camera names, calibrations, tag coordinates (with tag_scale_error) and the tag
  /// dictionary into `slam`; everything else is left as given.
  void configure(CoSlamOptions& slam) const;
  /// Frame sets in the sequence (duration × fps).
  int num_frames() const;
  /// True while frames remain.
  bool has_next() const;
  /// Renders the next frame set (throws std::out_of_range after the last).
  SimulatedFrameSet next();
  double target_radius_m() const;
  double target_height_m() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Runs the sequence through a CoSlam configured from `slam` (camera names, calibrations and
/// markers are filled in from the simulation; everything else is taken as given).
/// `on_frame` (optional) sees every frame result.
EvaluationReport run_evaluation(
    const SequenceOptions& sequence, CoSlamOptions slam,
    const std::function<void(const FrameResult&, const FrameEvaluation&)>& on_frame = {});

}  // namespace encircle::coslam
