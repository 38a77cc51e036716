#pragma once
/// @file
/// Keeping off a robot that has dropped out of the team (issue 13; not in seed 000, whose robots
/// never drop out): a robot whose controller went silent or stopped may still be physically
/// where it was last seen, on the orbit the others drive. Two pure functions, each tested alone:
///  - keep_off_desired_distance: the orbit passes such an obstacle on the outside — d̂_T (seed 000
///    eq. 3) is raised while the obstacle is ahead on the orbit, and eqs. 1-2 with the FOV clamp
///    (§III-B.2) steer out to it without losing the target from view;
///  - path_speed_limit: a safety net under it — the forward speed is limited so that the robot
///    stops before any robot in its straight path.
/// Positions in the world frame (m), angles in rad.
#include <Eigen/Core>
#include <limits>
#include <vector>

#include "encircle/geometry/pose.hpp"

namespace encircle::orbit_controller {

/// Result of keep_off_desired_distance().
struct KeepOffShift {
  double desired_distance_m = 0.0;  ///< d̂_T to use (> the one given: outside; <: inside)
  int obstacle = -1;                ///< index of the obstacle that set it; −1: none
};

/// d̂_T shifted to pass obstacles. For each obstacle o, with φ the polar angle about the target
/// and r_o = |o − target|: Δ = direction·wrap(φ_o − φ_self) is how far ahead on the orbit it is
/// (direction +1: counter-clockwise orbit, camera on the left; −1: clockwise). If
/// −behind_rad ≤ Δ ≤ ahead_rad and |r_o − desired_m| < clearance_m (the orbit at d̂_T would pass
/// closer than the clearance), the orbit passes it outside at r_o + clearance_m — or inside at
/// r_o − clearance_m when the robot is inside it (|own − target| < r_o: it never crosses the
/// obstacle's radius next to it, so the side does not flip mid-pass), that is the smaller change
/// and it stays within max_inside_m of d̂_T (an obstacle outside the orbit: the target moved away
/// from a parked robot; inside, the target's image grows, hence the bound). The largest change
/// wins. Throws InvalidArgument on a
/// non-finite position, direction not ±1, or a negative clearance / angle / max_inside_m.
KeepOffShift keep_off_desired_distance(const Eigen::Vector2d& own_m,
                                       const Eigen::Vector2d& target_m,
                                       const std::vector<Eigen::Vector2d>& obstacles_m,
                                       double desired_m, double clearance_m, double ahead_rad,
                                       double behind_rad, int direction, double max_inside_m = 0.0);

/// How far from the target a pass reaches by the time it is level with an obstacle: driving at
/// the FOV clamp's bound, half_width_rad off the orbit's tangent, outward (or inward), the radius
/// changes as dr/dφ = ±r·tan(half_width) — a log spiral, r(φ) = r_self·exp(±tan(half_width)·Δφ),
/// with Δφ = direction·wrap(φ_o − φ_self) the obstacle's angle ahead on the orbit (as in
/// keep_off_desired_distance; 0 when it is behind). Backing up (OrbitOptions::backup_speed_mps)
/// uses it: a robot blocked by an obstacle backs up until this radius clears the obstacle's.
/// E.g. r_self = 1.92 m, 26.9° behind an obstacle on the orbit, half width 16.5°, outward:
/// 2.21 m, only 0.29 m outside it. Throws InvalidArgument on a non-finite position, direction not
/// ±1, or half_width_rad outside (0, π/2).
double pass_radius_m(const Eigen::Vector2d& own_m, const Eigen::Vector2d& target_m,
                     const Eigen::Vector2d& obstacle_m, double half_width_rad, int direction,
                     bool outward);

/// Result of path_speed_limit().
struct PathLimit {
  double speed_limit_mps = std::numeric_limits<double>::infinity();  ///< +inf: nothing in the way
  int obstacle = -1;                                                 ///< index of the limiting one
  double gap_m = std::numeric_limits<double>::infinity();  ///< path length to that one's stop disc
};

/// The forward speed limit from robots in the straight path ahead. An obstacle at (x, y) in the
/// robot frame (x forward) is in the way when x > 0 and |y| < stop_m; the path then reaches its
/// disc of radius stop_m after gap = x − √(stop_m² − y²) (0 when already inside), and the limit
/// is max_speed_mps·clamp(gap / slow_m, 0, 1) (slow_m = 0: a step at gap 0). Obstacles behind or
/// beside the path do not limit: a robot only drives forward, away from them. Throws
/// InvalidArgument on a non-finite pose or position, stop_m ≤ 0, or slow_m / max_speed_mps < 0.
PathLimit path_speed_limit(const geometry::Pose2D& own,
                           const std::vector<Eigen::Vector2d>& others_m, double stop_m,
                           double slow_m, double max_speed_mps);

}  // namespace encircle::orbit_controller
