#pragma once
/// @file
/// The orbit law of seed 000 §III-B as pure functions, one per equation, so each is tested alone.
/// Angles are world polar angles (rad, CCW from +x); distances in m.
///
/// Table I (neighbour spacing). The paper's table lists "Bearing to neighbour: Behind / Front". The
/// SFU controller code (jacobperron/orbittarget-CoSLAM, orbittarget.cpp) is unambiguous: with the
/// neighbour too close and *behind* the robot (|bearing| > 90°) it drives faster ("close-behind" →
/// MAX_VEL), too close and in front slower, too far and behind slower, too far and in front faster.
/// That is the only stable reading (robots orbiting the same way open a gap that is too small and
/// close one that is too big), and it matches the table when "Behind/Front" is read as where this
/// robot is relative to its neighbour: "too close, behind [the neighbour] → decrease" etc. The rules
/// below are named that way, e.g. kTooCloseBehindNeighbour = the neighbour is ahead of us.
#include <cstdint>

namespace encircle::orbit_controller {

/// seed 000 eq. 3: desired distance to the target d̂_T = f·H_T / h_D (f and h_D in px, H_T in m).
double desired_target_distance_m(double focal_length_px, double target_height_m, double desired_height_px);

/// seed 000 eq. 2: ρ = min(1, max(rho_min, gain·(1 − d̂_T / d_T))). The paper's form is gain = 1,
/// rho_min = 0 (the defaults here); OrbitOptions::rho_gain and rho_min say why the controller
/// uses other values. Requires d_T > 0 (throws InvalidArgument otherwise).
double blend_weight(double desired_distance_m, double distance_m, double rho_min = 0.0, double gain = 1.0);

/// seed 000 eq. 1: θ_D = ρ·θ_T + (1 − ρ)·θ_O on the circle (walks from θ_O toward θ_T along the
/// shorter arc by fraction ρ; correct across ±π, encircle::blend_angles). Result in (−π, π].
double desired_yaw_rad(double theta_target_rad, double theta_orbit_rad, double rho);

/// Which bound of the FOV clamp was applied.
enum class FovClamp : std::uint8_t {
  kNone,   ///< θ_D within [θ_LB, θ_UB]
  kUpper,  ///< θ_D was left of θ_UB: set to θ_UB
  kLower,  ///< θ_D was right of θ_LB: set to θ_LB
};
/// "none", "upper", "lower".
const char* to_string(FovClamp c);

/// Result of clamp_to_fov().
struct FovClampResult {
  double yaw_rad = 0.0;               ///< clamped θ_D, (−π, π]
  FovClamp side = FovClamp::kNone;    ///< which bound was applied
};

/// seed 000 §III-B.2: θ_UB = θ_O + half_width, θ_LB = θ_O − half_width (half_width = θ_FOV/2 minus
/// any margin); θ_D outside is set to the nearer bound. Exactly on a bound is not clamped.
FovClampResult clamp_to_fov(double desired_yaw_rad, double theta_orbit_rad, double half_width_rad);

/// seed 000 eq. 4: desired distance to the neighbour d̂_N = 2·d̂_T·sin(θ̂_N / 2) (the chord between
/// two robots θ̂_N apart on the orbit circle).
double desired_neighbour_distance_m(double desired_target_distance_m, double neighbour_angle_rad);

/// The row of seed 000 Table I applied (see the file brief for how "Behind/Front" is read).
enum class TableIRule : std::uint8_t {
  kNoNeighbour,                ///< no usable neighbour: nominal speed
  kInDeadband,                 ///< |d_N − d̂_N| within the deadband: nominal speed
  kTooCloseBehindNeighbour,    ///< too close, neighbour ahead of us → decrease (Table I row 1)
  kTooCloseInFrontOfNeighbour, ///< too close, neighbour behind us → increase (row 2)
  kTooFarBehindNeighbour,      ///< too far, neighbour ahead of us → increase (row 3)
  kTooFarInFrontOfNeighbour,   ///< too far, neighbour behind us → decrease (row 4)
};
/// "no_neighbour", "in_deadband", "too_close_behind_neighbour", ...
const char* to_string(TableIRule r);

/// Result of table_one_speed().
struct TableISpeed {
  TableIRule rule = TableIRule::kNoNeighbour;
  double speed_mps = 0.0;  ///< desired forward speed
};

/// seed 000 Table I: the desired forward speed from the neighbour distance d_N, its desired value
/// d̂_N (eq. 4) and whether the neighbour is ahead (bearing from our heading within ±90°).
/// speed = nominal ± adjust·min(1, (|d_N − d̂_N| − deadband)/ramp): nominal inside the deadband,
/// ramping linearly to the full ±adjust (the SFU code's VEL ± 0.1) over `ramp_m` beyond it, so the
/// command is continuous in d_N and does not chatter at the deadband edge (ramp_m = 0: a step).
TableISpeed table_one_speed(double neighbour_distance_m, double desired_neighbour_distance_m,
                            bool neighbour_ahead, double nominal_speed_mps, double speed_adjust_mps,
                            double deadband_m, double ramp_m);

}  // namespace encircle::orbit_controller
