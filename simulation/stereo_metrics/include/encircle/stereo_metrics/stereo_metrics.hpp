#pragma once
/// @file
/// What a stereo next-best-view run is judged by (issue 11, seed 001 §11-13) from ground truth:
/// per NBV iteration the fused error of each target and its NEES, the single-view errors of the
/// views that were fused, whether the true targets were inside both images, and how close the
/// rig came. Plain C++ (no DDS); the stereo_metrics component feeds it and writes the files.
///
/// Summary (summary.json, the keys issue 11 names):
///  - nbv_iterations: fused iterations;
///  - target_error_final_m: the worst target's fused error at the last iteration;
///  - iterations_to_sub_mm: the first iteration after which every target stays under 1 mm
///    (null if never);
///  - fused_over_mean_measurement_max: over iterations ≥ 2, the worst target's fused error
///    divided by the mean single-view error of its views fused so far (seed 001 Fig. 12's spike
///    is this ratio above 1);
///  - fused_nees_mean: (x̂ − x)ᵀ P⁻¹ (x̂ − x) of the fused estimates, mean over targets and
///    iterations (χ²₃: 3 for a consistent filter; its 95 % band over N samples is
///    chi2_band_95(N));
///  - single_view_error_at_3m_m: mean single-view error of targets 2.5–3.5 m from the rig (every
///    triangulation, fused or not; null if none);
///  - targets_in_view_fraction: fraction of ground-truth samples with every true target inside
///    both images;
///  - min_distance_to_target_m: the smallest rig-to-target distance over the samples.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "encircle/geometry/stereo_pair.hpp"

namespace encircle::stereo_metrics {

/// The rectified pair, for the in-view test (pixels relative to the image, OpenCV convention):
/// the project's one rectified-pair geometry; in_both_images(q) with q in the rig frame (x right
/// along the baseline, y down, z forward; origin at the baseline's middle).
using RigGeometry = geometry::RectifiedStereo;

/// One row of the per-iteration table (stereo_metrics.csv).
struct IterationRow {
  int iteration = 0;
  std::string target_id;
  double fused_error_m = 0.0;
  double measurement_error_m = 0.0;       ///< of the view fused at this iteration (NaN: none)
  double mean_measurement_error_m = 0.0;  ///< of the views fused so far
  double nees = 0.0;
  double fused_sigma_m = 0.0;  ///< √tr P
  double distance_m = 0.0;     ///< rig to the true target at the view (NaN: unknown)
};

/// The summary (see the file brief); optional = null in JSON.
struct StereoSummary {
  int nbv_iterations = 0;
  std::optional<double> target_error_final_m;
  std::optional<int> iterations_to_sub_mm;
  std::optional<double> fused_over_mean_measurement_max;
  std::optional<double> fused_nees_mean;
  int fused_nees_samples = 0;
  std::optional<double> single_view_error_at_3m_m;
  int single_views_at_3m = 0;
  std::optional<double> targets_in_view_fraction;
  std::optional<double> min_distance_to_target_m;
  int truth_samples = 0;
  int unknown_targets = 0;  ///< estimates of ids without a truth (not judged)
  /// Which of issue 11's goals the run must meet (summary.json "goals"): "realistic" (single
  /// view < 1 cm at 3 m, fused ≤ mean single view, NEES in its band, targets in view ≥ 99 %,
  /// final < 3 mm) or "quantization" (seed 001 §11: every target under 1 mm within 20
  /// iterations, targets in view ≥ 99 %).
  std::string goals = "realistic";
};

/// One of issue 11's goals, measured.
struct StereoGoal {
  std::string name, value, goal;
  std::optional<bool> pass;  ///< nullopt: not measured
  bool required = false;     ///< part of the run's goal set (StereoSummary::goals)
};
/// Every goal with its figure; `required` marks those of the summary's goal set.
std::vector<StereoGoal> stereo_goals(const StereoSummary& s);
/// True when every required goal is met (a goal not measured is not met).
bool stereo_goals_pass(const std::vector<StereoGoal>& goals);
/// A plain-text table of the goals (name, measured, goal, met / not met / not measured; required
/// ones marked *), as `encircle report` prints it.
std::string format_stereo_goals(const std::vector<StereoGoal>& goals, const std::string& goal_set);
/// summary.json back into a StereoSummary. Throws io::FileError (unreadable) or InvalidArgument
/// naming the file and the key (not a stereo summary, a key of the wrong type, an unknown goal
/// set).
StereoSummary read_stereo_summary(const std::filesystem::path& summary_json);

/// The 95 % two-sided band of the mean of n χ²₃ samples (normal approximation of χ²_{3n}/n:
/// 3 ± 1.96·√(6/n)). n ≥ 1.
std::pair<double, double> chi2_band_95(int n);

/// Accumulates one run. Not thread-safe.
class StereoRunMetrics {
 public:
  /// `truth`: target id → true world position (m). Throws InvalidArgument when empty or not
  /// finite, or for a bad rig.
  StereoRunMetrics(std::map<std::string, Eigen::Vector3d> truth, RigGeometry rig);

  /// A triangulation of `id` (world) in the targets message `seq`, seen from T_world_rig.
  void add_measurement(std::uint32_t seq, const std::string& id, const Eigen::Vector3d& p_world,
                       const Eigen::Isometry3d& T_world_rig);
  /// A fused iteration: the estimates after fusing the targets message `observation_seq`.
  struct Fused {
    std::string id;
    Eigen::Vector3d x_world = Eigen::Vector3d::Zero();
    Eigen::Matrix3d P_world = Eigen::Matrix3d::Identity();
  };
  void add_iteration(int iteration, std::uint32_t observation_seq, const std::vector<Fused>& fused);
  /// A ground-truth pose of the rig (every target's visibility and distance).
  void add_truth_pose(const Eigen::Isometry3d& T_world_rig);

  StereoSummary summary() const;
  const std::vector<IterationRow>& rows() const { return rows_; }
  const std::map<std::string, Eigen::Vector3d>& truth() const { return truth_; }
  const RigGeometry& rig() const { return rig_; }
  /// The rig's true positions (world), every ground-truth pose (at most 200000 kept).
  const std::vector<Eigen::Vector3d>& rig_path() const { return path_; }
  /// Every single-view triangulation of a known target: (rig-to-target distance, error), m
  /// (at most 200000 kept).
  const std::vector<std::pair<double, double>>& single_views() const { return single_views_; }
  /// The last fused estimate of every target.
  const std::map<std::string, Fused>& final_fused() const { return final_fused_; }
  /// Writes dir/summary.json, dir/stereo_metrics.csv and dir/report.html. Throws io::FileError
  /// naming the path.
  void write(const std::filesystem::path& dir) const;
  /// The goal set written to summary.json ("realistic" or "quantization"; InvalidArgument else).
  void set_goals(const std::string& goal_set);

 private:
  std::map<std::string, Eigen::Vector3d> truth_;
  RigGeometry rig_;
  // seq -> id -> (error, distance)
  std::map<std::uint32_t, std::map<std::string, std::pair<double, double>>> measurements_;
  double error_3m_sum_ = 0.0;
  int error_3m_n_ = 0;
  std::map<std::string, std::pair<double, int>> fused_measurement_sum_;  // id -> (sum, n)
  std::vector<IterationRow> rows_;
  std::map<int, double> worst_by_iteration_;
  std::set<int> iterations_;  // every iteration reported, estimates or not
  double ratio_max_ = -1.0;
  double nees_sum_ = 0.0;
  int nees_n_ = 0;
  int truth_samples_ = 0;
  int truth_all_in_view_ = 0;
  double min_distance_ = -1.0;
  int unknown_ = 0;
  int last_iteration_ = 0;
  std::string goals_ = "realistic";
  std::vector<Eigen::Vector3d> path_;
  std::vector<std::pair<double, double>> single_views_;
  std::map<std::string, Fused> final_fused_;
};

/// The run's HTML report (self-contained: inline SVG, no scripts), like the orbit's: the summary
/// against issue 11's goals, the worst fused error per iteration and each target's (seed 001
/// Fig. 12a-b), fused vs mean single-view error (Fig. 12, the spike is fused above the mean),
/// the rig's path top-down with the true targets and the final 3σ covariance ellipses (scaled
/// up to be seen), and the single-view error against distance, measured and from the model
/// (Fig. 9). `run_name` is shown in the header.
std::string render_stereo_report_html(const StereoRunMetrics& metrics, const std::string& run_name);

}  // namespace encircle::stereo_metrics
