#pragma once
/// @file
/// Ground-robot kinematics of the simulated iRobot Create 1 (seed 000 §IV-A): a unicycle whose
/// commands (v, ω) are saturated by the speed, wheel-speed and turn-rate limits of a differential
/// drive and rate-limited by acceleration limits, integrated exactly over a step (an arc, not Euler).
#include "encircle/geometry/pose.hpp"

namespace encircle::world_sim {

/// Limits of a differential-drive base. Defaults: iRobot Create 1 (Open Interface: ±500 mm/s per
/// wheel, wheel base 258 mm ≈ 0.26 m); the turn-rate and acceleration limits are our assumptions
/// (the Create ramps its wheels; 0.5 m/s² reaches the seed's 0.3 m/s in 0.6 s).
struct UnicycleLimits {
  double max_speed_mps = 0.5;            ///< |v| ≤ this
  double max_wheel_speed_mps = 0.5;      ///< |v| + |ω|·b/2 ≤ this (each wheel's speed)
  double wheel_base_m = 0.26;            ///< b: distance between the wheels
  double max_omega_rad_s = 2.0;          ///< |ω| ≤ this (the wheels alone allow 0.5/0.13 ≈ 3.8)
  double max_linear_accel_mps2 = 0.5;    ///< |dv/dt| ≤ this
  double max_angular_accel_rad_s2 = 2.0; ///< |dω/dt| ≤ this

  /// Throws encircle::InvalidArgument naming every broken rule (scope "world_sim.limits").
  void validate() const;
};

/// Saturates a command to the speed, turn-rate and wheel-speed limits. When the wheel-speed limit
/// binds, v and ω are scaled by the same factor, so the commanded curvature ω/v is kept (the arc
/// the controller asked for is driven, only slower). Inputs must be finite.
geometry::Twist2D saturate_twist(const geometry::Twist2D& command, const UnicycleLimits& limits);

/// One acceleration-limited step from `current` towards `target` (both within the saturation
/// limits) over dt_s: the velocity moves along the straight segment current → target, by the
/// largest fraction for which |Δv| ≤ a_max·dt and |Δω| ≤ α_max·dt. The set allowed by
/// saturate_twist() is convex, so every intermediate velocity also satisfies the wheel limits.
geometry::Twist2D accelerate_towards(const geometry::Twist2D& current,
                                     const geometry::Twist2D& target, const UnicycleLimits& limits,
                                     double dt_s);

/// Exact unicycle motion for dt_s at constant (v, ω): an arc of radius v/ω (a straight line for
/// ω = 0). x' = x + v/ω·(sin(θ+ωdt) − sin θ), y' = y − v/ω·(cos(θ+ωdt) − cos θ), θ' = θ + ωdt.
geometry::Pose2D integrate_unicycle(const geometry::Pose2D& pose, const geometry::Twist2D& twist,
                                    double dt_s);

}  // namespace encircle::world_sim
