#include "encircle/orbit_controller/orbit_law.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"

namespace encircle::orbit_controller {

double desired_target_distance_m(double focal_length_px, double target_height_m, double desired_height_px) {
  if (!(focal_length_px > 0.0) || !(target_height_m > 0.0) || !(desired_height_px > 0.0) ||
      !std::isfinite(focal_length_px * target_height_m / desired_height_px)) {
    throw InvalidArgument("desired_target_distance_m: focal_length_px = " + std::to_string(focal_length_px) +
                          ", target_height_m = " + std::to_string(target_height_m) +
                          ", desired_height_px = " + std::to_string(desired_height_px) +
                          ": all must be finite and > 0");
  }
  return focal_length_px * target_height_m / desired_height_px;  // seed 000 eq. 3
}

double blend_weight(double desired_distance_m, double distance_m, double rho_min, double gain) {
  if (!(distance_m > 0.0) || !std::isfinite(distance_m) || !std::isfinite(desired_distance_m)) {
    throw InvalidArgument("blend_weight: distance_m = " + std::to_string(distance_m) +
                          " (must be finite and > 0), desired_distance_m = " + std::to_string(desired_distance_m));
  }
  return std::min(1.0, std::max(rho_min, gain * (1.0 - desired_distance_m / distance_m)));  // seed 000 eq. 2
}

double desired_yaw_rad(double theta_target_rad, double theta_orbit_rad, double rho) {
  return blend_angles(theta_target_rad, theta_orbit_rad, rho);  // seed 000 eq. 1
}

const char* to_string(FovClamp c) {
  switch (c) {
    case FovClamp::kNone: return "none";
    case FovClamp::kUpper: return "upper";
    case FovClamp::kLower: return "lower";
  }
  return "?";
}

FovClampResult clamp_to_fov(double desired_yaw_rad, double theta_orbit_rad, double half_width_rad) {
  // Signed offset of θ_D from θ_O: > 0 is left (CCW) of θ_O. Left of θ_UB ⇔ offset > half_width.
  const double offset = angle_diff(desired_yaw_rad, theta_orbit_rad);
  if (offset > half_width_rad) return {wrap_angle(theta_orbit_rad + half_width_rad), FovClamp::kUpper};
  if (offset < -half_width_rad) return {wrap_angle(theta_orbit_rad - half_width_rad), FovClamp::kLower};
  return {wrap_angle(desired_yaw_rad), FovClamp::kNone};
}

double desired_neighbour_distance_m(double desired_target_distance_m, double neighbour_angle_rad) {
  return 2.0 * desired_target_distance_m * std::sin(0.5 * neighbour_angle_rad);  // seed 000 eq. 4
}

const char* to_string(TableIRule r) {
  switch (r) {
    case TableIRule::kNoNeighbour: return "no_neighbour";
    case TableIRule::kInDeadband: return "in_deadband";
    case TableIRule::kTooCloseBehindNeighbour: return "too_close_behind_neighbour";
    case TableIRule::kTooCloseInFrontOfNeighbour: return "too_close_in_front_of_neighbour";
    case TableIRule::kTooFarBehindNeighbour: return "too_far_behind_neighbour";
    case TableIRule::kTooFarInFrontOfNeighbour: return "too_far_in_front_of_neighbour";
  }
  return "?";
}

TableISpeed table_one_speed(double neighbour_distance_m, double desired_neighbour_distance_m,
                            bool neighbour_ahead, double nominal_speed_mps, double speed_adjust_mps,
                            double deadband_m, double ramp_m) {
  const double error_m = neighbour_distance_m - desired_neighbour_distance_m;  // < 0: too close
  const double excess_m = std::abs(error_m) - deadband_m;
  if (!(excess_m > 0.0)) return {TableIRule::kInDeadband, nominal_speed_mps};
  const double fraction = ramp_m > 0.0 ? std::min(1.0, excess_m / ramp_m) : 1.0;
  const double adjust = speed_adjust_mps * fraction;
  const bool too_close = error_m < 0.0;
  // seed 000 Table I, read as in the file brief (matches the SFU code).
  if (too_close && neighbour_ahead) return {TableIRule::kTooCloseBehindNeighbour, nominal_speed_mps - adjust};
  if (too_close) return {TableIRule::kTooCloseInFrontOfNeighbour, nominal_speed_mps + adjust};
  if (neighbour_ahead) return {TableIRule::kTooFarBehindNeighbour, nominal_speed_mps + adjust};
  return {TableIRule::kTooFarInFrontOfNeighbour, nominal_speed_mps - adjust};
}

}  // namespace encircle::orbit_controller
