#pragma once
/// @file
/// Next best view for a mobile stereo rig (seed 001 §10; research/nbv_hw_anchors.md §1.4):
/// gradient descent on the trace of the fused covariance of every target in view.
///
/// Objective. For targets i with fused estimates (x̂_i, P_i) in world and a rig pose T = (R, c)
/// (optical frame of the rig, z forward, x right, y down; R rig → world), the next view fuses a
/// triangulation with covariance Σ(q_i) at the relative position q_i = Rᵀ(x̂_i − c), whose world
/// covariance is R Σ(q_i) Rᵀ, so the A-optimal potential is
///   U(T) = Σ_i tr[(P_i⁻¹ + R Σ(q_i)⁻¹ Rᵀ)⁻¹]     (the trace of the fused covariances).
/// Σ(q) and ∂Σ/∂q_k come from the stereo core's covariance model (a CovarianceModel here).
///
/// Stage 1 — relative coordinates (the camera's relative position). In the rig frame the prior
/// is P_i^c = Rᵀ P_i R, the fused covariance P⁺ = (P_i^c⁻¹ + Σ⁻¹)⁻¹, and with
/// dP⁺ = P⁺ Σ⁻¹ dΣ Σ⁻¹ P⁺ the gradient with respect to the relative position is
///   g_i,k = ∂U_i/∂q_k = tr(Σ⁻¹ P⁺ P⁺ Σ⁻¹ ∂Σ/∂q_k).
/// A relative motion ξ = (t, φ) of the rig — translation t in its own frame, rotation φ about the
/// world vertical (−y of a level rig; positive = counter-clockwise seen from above) — moves every
/// target to q_i(ξ) = Rot_φᵀ(q_i − t) and turns the prior to Rot_φᵀ P_i^c Rot_φ, so
///   ∂U/∂t = −Σ_i g_i,
///   ∂U/∂φ = Σ_i [ g_i · (−a × q_i) + tr(M_i ([a]×Σ_i − Σ_i[a]×)) ],   a = (0, −1, 0),
///           M_i = Σ_i⁻¹ P⁺_i P⁺_i Σ_i⁻¹
/// (the second term: turning the rig turns the new view's ellipsoid with it, relative to P_i).
/// With the calibration error common to all views (fusion.hpp's consider filter), the fused
/// covariance the next view gives is the Schmidt update, not the information sum: with the
/// target's C_i = cov(x̂_i − x_i, ε) (rig frame: Rᵀ C_i) and the view's sensitivity L(q_i),
///   B = P^c − C Lᵀ,  S = B − L Cᵀ + Σ,  P⁺ = P^c − B S⁻¹ Bᵀ      (Σ includes L Lᵀ)
/// — what TargetFilter will compute when the view is taken; with C = 0 and L = 0 it is the sum
/// above exactly (and that form is then used). A view along the same ray as the earlier ones
/// repeats their calibration error (C ≈ L), so it lowers P⁺ less than the information sum
/// claims; one from the side does not repeat it: the objective now sees what moving sideways
/// buys. Its gradient g_i (stage 1) and the yaw term are taken by central differences
/// (h = 1e-4 m, 1e-4 rad) for such targets, since L(q) has no derivative in the stereo model.
/// Stage 2 — the world frame. The step ξ = −∇U (yaw scaled by yaw_length_m so a radian weighs
/// like that many metres), restricted to the base's degrees of freedom (ground bases: no vertical
/// translation) and to the tangent of the active constraints (projected gradient: at min range
/// the step slides around the target instead of into it), scaled to step_m, is composed onto the
/// world pose — c' = c + R t (Euler), yaw' = yaw + φ (exact rotation) — then projected onto the
/// world constraints: inside the room (wall margin), outside obstacles, min/max range to every
/// target, camera height limits, and the field of view: the yaw is pulled toward the one that
/// centres the targets until every target projects into both images with the margin. The step is
/// halved (backtracking) until the projected pose is feasible and lowers U; when none does within
/// line_search_steps (or before the step gets shorter than min_step_m), and slide_when_blocked is
/// set, the same search runs across the line of sight to the targets' centroid, both ways; when
/// that finds nothing either, the view is kept and the step reports converged.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "encircle/nbv/fusion.hpp"

namespace encircle::nbv {

/// Covariance of a triangulation of a point at q (rig frame, m) and its derivatives ∂Σ/∂q_k.
struct ViewCovariance {
  Eigen::Matrix3d sigma = Eigen::Matrix3d::Zero();  ///< m², rig frame
  std::array<Eigen::Matrix3d, 3> d_sigma_dq{};  ///< ∂Σ/∂q_x, ∂Σ/∂q_y, ∂Σ/∂q_z (m)
  /// The view's sensitivity to the rig's common calibration error (rig frame; Σ includes L Lᵀ).
  /// Zero: no calibration uncertainty in the model.
  ConsiderSensitivity calibration = ConsiderSensitivity::Zero();
};

/// A target as the planner sees it: the fused estimate (world).
struct PlannedTarget {
  std::string id;
  Eigen::Vector3d x_world = Eigen::Vector3d::Zero();
  Eigen::Matrix3d P_world = Eigen::Matrix3d::Identity();
  std::uint8_t kind = 0;  ///< what the rig model needs to know of it (stereo::TargetKind)
  /// The estimate's correlation with the calibration error, cov(x̂ − x, ε) (world; the filter's
  /// calibration_correlation()). Zero: none (then a view's calibration part is new information).
  ConsiderSensitivity calibration_correlation_world = ConsiderSensitivity::Zero();
};

/// What the planner asks of the stereo rig: the covariance model of a target at a relative
/// position (nullopt: not triangulable there — behind the rig, no disparity) and whether a point
/// is seen by both cameras with the configured margin.
struct RigModel {
  std::function<std::optional<ViewCovariance>(const PlannedTarget& target,
                                              const Eigen::Vector3d& q_rig)>
      covariance;
  std::function<bool(const Eigen::Vector3d& q_rig)> in_view;
};

/// A circular obstacle on the floor (a post, another robot): the rig's body keeps out of it.
struct Obstacle {
  double x_m = 0.0;
  double y_m = 0.0;
  double radius_m = 0.0;
};

/// Which motions the base can make between views.
enum class Mobility : std::uint8_t {
  kHolonomic3D,  ///< free translation (height within limits) and yaw (the seed's simulation)
  kPlanar,  ///< translation on the floor and yaw (Create + pan servo, or rotate-translate-rotate)
};

/// Options of the planner; units in the names.
struct NbvOptions {
  Mobility mobility = Mobility::kPlanar;
  double step_m = 0.25;           ///< translation of a full step (m)
  double max_yaw_step_rad = 0.5;  ///< |φ| of a full step
  double yaw_length_m = 1.0;      ///< a radian of yaw weighs like this many metres in the step
  int line_search_steps = 8;      ///< halvings tried before the view is kept
  double min_range_m = 0.6;       ///< rig centre to every target, at least
  double max_range_m = 5.0;       ///< and at most
  double min_height_m = 0.2;      ///< kHolonomic3D: rig height limits
  double max_height_m = 2.0;
  double body_radius_m = 0.2;   ///< the base's footprint around the rig centre
  double wall_margin_m = 0.05;  ///< clearance to walls and obstacles beyond the footprint
  Eigen::Vector2d room_min_m{-5.0, -5.0};  ///< the room's walls (axis-aligned)
  Eigen::Vector2d room_max_m{5.0, 5.0};
  std::vector<Obstacle> obstacles;
  /// A step shorter than this (translation, plus yaw × yaw_length_m) is no step: the line search
  /// stops halving there. A base cannot realise a step below its goal tolerance, and a view from
  /// (nearly) the same pose re-measures the same pixels — their errors are not independent. 0: the
  /// search halves line_search_steps times whatever the length.
  double min_step_m = 0.0;
  /// When the descent along −∇U finds no feasible decrease of at least min_step_m, try sliding
  /// across the line of sight to the targets (both ways, the lower U wins): the field of view of
  /// a group of targets bounds the range like a min range does, and at a symmetric pose the
  /// gradient has no sideways part although the view from the side is better (a saddle).
  bool slide_when_blocked = false;

  /// Throws encircle::InvalidArgument naming every broken rule (scope "nbv").
  void validate() const;
};

/// The rig's optical frame at position c (world) looking horizontally along yaw (rad, CCW from
/// +x): z = (cos yaw, sin yaw, 0), x (image right) = (sin yaw, −cos yaw, 0), y = down.
Eigen::Isometry3d level_rig_pose(const Eigen::Vector3d& c_world, double yaw_rad);
/// The horizontal look direction of a rig pose (yaw of its optical axis).
double look_yaw(const Eigen::Isometry3d& T_world_rig);

/// Fused trace of one target after a view from T (tr[(P⁻¹ + RΣRᵀ)⁻¹], or the Schmidt update's
/// with a calibration sensitivity; see the file brief); nullopt when the model has no covariance
/// there.
std::optional<double> fused_trace(const PlannedTarget& t, const Eigen::Isometry3d& T_world_rig,
                                  const RigModel& model);

/// U(T) and its gradient with respect to the relative motion ξ = (t_x, t_y, t_z, φ).
struct ObjectiveGradient {
  double value_m2 = 0.0;                                    ///< U(T): Σ fused traces
  Eigen::Vector3d d_translation = Eigen::Vector3d::Zero();  ///< ∂U/∂t (m), rig frame
  double d_yaw = 0.0;                                       ///< ∂U/∂φ (m²/rad)
  std::vector<Eigen::Vector3d> d_relative;  ///< stage 1: g_i = ∂U_i/∂q_i per target
};
/// nullopt when a target has no covariance at T.
std::optional<ObjectiveGradient> objective_gradient(const std::vector<PlannedTarget>& targets,
                                                    const Eigen::Isometry3d& T_world_rig,
                                                    const RigModel& model);
/// U(T) alone; nullopt as above.
std::optional<double> objective(const std::vector<PlannedTarget>& targets,
                                const Eigen::Isometry3d& T_world_rig, const RigModel& model);

/// Why a pose breaks the constraints (empty: feasible): "target ball_red out of view", ...
std::string constraint_violation(const std::vector<PlannedTarget>& targets,
                                 const Eigen::Isometry3d& T_world_rig, const RigModel& model,
                                 const NbvOptions& o);

/// One planner step's result.
struct NbvStep {
  Eigen::Isometry3d next_view = Eigen::Isometry3d::Identity();  ///< the rig pose to go to
  double objective_before_m2 = 0.0;                             ///< U at the current pose
  double objective_after_m2 = 0.0;                              ///< U at next_view
  double step_fraction = 0.0;  ///< accepted fraction of the full step (0: kept the view)
  bool converged = false;      ///< no feasible descent: next_view = the current pose
  ObjectiveGradient gradient;  ///< at the current pose
  std::string detail;          ///< why it stopped short, when it did
};

/// The next best view from T (stage 1 and 2 above). Throws encircle::InvalidArgument for bad
/// options, an empty target list or a current pose with a target the model cannot see (the
/// caller keeps every target in view; see constraint_violation).
NbvStep next_best_view(const std::vector<PlannedTarget>& targets,
                       const Eigen::Isometry3d& T_world_rig, const RigModel& model,
                       const NbvOptions& o);

/// Stage 2's projection of a candidate pose onto the constraints (room, obstacles, ranges,
/// height, then the field of view by yaw). Returns the projected pose; check it with
/// constraint_violation.
Eigen::Isometry3d project_to_constraints(const std::vector<PlannedTarget>& targets,
                                         const Eigen::Vector3d& c_world, double yaw_rad,
                                         const RigModel& model, const NbvOptions& o);

/// Projected-gradient direction: d (world) without its components that point out of the
/// feasible set at the constraints active at c (min/max range of a target, walls, obstacles,
/// height limits), so a step slides along the boundary.
Eigen::Vector3d tangent_direction(const std::vector<PlannedTarget>& targets,
                                  const Eigen::Vector3d& c_world, const Eigen::Vector3d& d_world,
                                  const NbvOptions& o);

/// The yaw that centres the targets' bearings seen from c (the middle of their horizontal
/// angular span; the bearing itself for one target).
double centring_yaw(const std::vector<PlannedTarget>& targets, const Eigen::Vector3d& c_world);

}  // namespace encircle::nbv
