#pragma once
/// @file
/// The NBV loop of seed 001 §10–11 without DDS: views come in (triangulated targets with their
/// world covariance and the rig pose they were taken from), each *taken* view is fused per
/// target and followed by the next best view; views that arrive while the rig is still on its way
/// to the planned one are not fused (they are counted), so every iteration is one view from the
/// pose the planner chose — the seed's "with each iteration of the algorithm, observations are
/// fused using a Kalman filter". The nbv_planner component binds it to the stereo topics and turns
/// its views into base and pan commands (realise.hpp).
///
/// Bad input never reaches a filter or a command: an observation that is not finite or whose
/// covariance is singular is refused by its filter (counted per reason, the estimate unchanged);
/// a rig pose that is not finite skips the whole view; a view from which the current estimates
/// cannot be planned (a target behind the rig) gives no next view.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/nbv/fusion.hpp"
#include "encircle/nbv/nbv.hpp"

namespace encircle::nbv {

/// Options of the loop; units in the names.
struct PlannerOptions {
  NbvOptions nbv;
  FusionOptions fusion;
  int max_iterations = 30;          ///< views fused before the loop is finished
  double arrive_position_m = 0.01;  ///< the rig is at the planned view within this distance
  double arrive_yaw_rad = 0.02;     ///< and this look-yaw difference
  double arrive_timeout_s = 20.0;   ///< a view is taken anyway this long after the plan
  int finish_after_converged = 3;   ///< views in a row without a feasible descent that finish
  /// Targets (filters) kept at once. An observation of a new id when this many are kept is
  /// refused as "too_many_targets": a stream of fresh ids from a faulty or hostile detector
  /// cannot grow the planner's memory or the cost of an NBV step (O(targets)) without bound
  /// (issue 14). The seed's scenes hold 1-5 targets.
  int max_targets = 64;

  /// Throws encircle::InvalidArgument naming every broken rule (scope "nbv_planner").
  void validate() const;
};

/// One target in a view: a triangulation in world.
struct ViewedTarget {
  std::string id;
  std::uint8_t kind = 0;
  Eigen::Vector3d p_world_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance_world_m2 = Eigen::Matrix3d::Identity();
  /// Its sensitivity to the rig's common calibration error (world; included in the covariance):
  /// fused as a considered error, not as independent noise (fusion.hpp). Zero: none.
  ConsiderSensitivity calibration_world = ConsiderSensitivity::Zero();
};

/// What became of one target at a taken view.
struct TargetOutcome {
  std::string id;
  std::uint8_t kind = 0;
  UpdateResult result = UpdateResult::kFused;
  Eigen::Vector3d fused_world_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d fused_covariance_m2 = Eigen::Matrix3d::Zero();
  double mahalanobis_sq = 0.0;  ///< of the observation (NaN for the first)
};

/// A taken view: the iteration, what became of each target, and the next view.
struct Iteration {
  int number = 0;  ///< 1 for the first view
  Time stamp{0};
  Eigen::Isometry3d T_world_rig = Eigen::Isometry3d::Identity();
  bool arrived = true;  ///< false: taken after arrive_timeout_s short of the planned view
  std::vector<TargetOutcome> targets;
  std::optional<NbvStep> step;  ///< none: nothing to plan from (detail says why)
  bool finished = false;        ///< max_iterations reached, or converged in a row
  std::string detail;
};

/// The loop. Not thread-safe: one owner hands it the views.
class Planner {
 public:
  /// Validates the options (throws encircle::InvalidArgument); the rig model is copied.
  Planner(PlannerOptions options, RigModel model);

  /// A view from T_world_rig stamped `stamp`. Returns the iteration when the view is taken (the
  /// rig is at the planned view, or none was planned yet, or arrive_timeout_s has passed);
  /// nullopt when the rig is still on its way (counted in views_in_transit()) or the view was
  /// skipped (a non-finite pose: views_skipped()) or the loop is finished.
  std::optional<Iteration> on_view(const std::vector<ViewedTarget>& targets,
                                   const Eigen::Isometry3d& T_world_rig, Time stamp);

  /// Replaces the rig model (new intrinsics from the rig's camera_info): the views planned
  /// from now on use it; the filters are kept. Throws InvalidArgument like the constructor.
  void set_model(RigModel model);

  /// Whether T is at the planned view (true when none is planned).
  bool at_planned_view(const Eigen::Isometry3d& T_world_rig) const;

  /// The next view planned (none before the first view or after the loop finished).
  const std::optional<Eigen::Isometry3d>& planned_view() const { return planned_; }
  /// The fused estimates as the planner plans with them (initialised filters only).
  std::vector<PlannedTarget> planned_targets() const;
  const std::map<std::string, TargetFilter>& filters() const { return filters_; }
  int iterations() const { return iterations_; }
  bool finished() const { return finished_; }
  std::uint64_t views_in_transit() const { return in_transit_; }
  std::uint64_t views_skipped() const { return skipped_; }
  /// Refused observations by UpdateResult name ("not_finite", "singular_covariance", "gated"),
  /// and "too_many_targets" (a new id beyond max_targets: no outcome in its iteration).
  const std::map<std::string, std::uint64_t>& refused() const { return refused_; }
  /// Filters restarted from agreeing refused observations (fusion.hpp, reinit_after_gated).
  std::uint64_t reinitialised() const { return reinitialised_; }
  const PlannerOptions& options() const { return o_; }

 private:
  PlannerOptions o_;
  RigModel model_;
  std::map<std::string, TargetFilter> filters_;
  std::map<std::string, std::uint8_t> kinds_;
  std::optional<Eigen::Isometry3d> planned_;
  Time planned_at_{0};
  int iterations_ = 0;
  int converged_in_a_row_ = 0;
  bool finished_ = false;
  std::uint64_t in_transit_ = 0;
  std::uint64_t skipped_ = 0;
  std::map<std::string, std::uint64_t> refused_;
  std::uint64_t reinitialised_ = 0;
};

}  // namespace encircle::nbv
