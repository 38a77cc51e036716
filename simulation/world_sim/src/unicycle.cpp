#include "encircle/world_sim/unicycle.hpp"

#include <algorithm>
#include <cmath>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"

namespace encircle::world_sim {

void UnicycleLimits::validate() const {
  OptionChecker c("world_sim.limits");
  c.gt("max_speed_mps", max_speed_mps, 0.0)
      .gt("max_wheel_speed_mps", max_wheel_speed_mps, 0.0)
      .gt("wheel_base_m", wheel_base_m, 0.0)
      .gt("max_omega_rad_s", max_omega_rad_s, 0.0)
      .gt("max_linear_accel_mps2", max_linear_accel_mps2, 0.0)
      .gt("max_angular_accel_rad_s2", max_angular_accel_rad_s2, 0.0);
  // gt() on NaN fails, but +inf passes: the limits must be real numbers.
  c.finite("max_speed_mps", max_speed_mps)
      .finite("max_wheel_speed_mps", max_wheel_speed_mps)
      .finite("wheel_base_m", wheel_base_m)
      .finite("max_omega_rad_s", max_omega_rad_s)
      .finite("max_linear_accel_mps2", max_linear_accel_mps2)
      .finite("max_angular_accel_rad_s2", max_angular_accel_rad_s2);
  c.throw_if_any();
}

geometry::Twist2D saturate_twist(const geometry::Twist2D& command, const UnicycleLimits& limits) {
  geometry::Twist2D out{
      std::clamp(command.v_mps, -limits.max_speed_mps, limits.max_speed_mps),
      std::clamp(command.omega_rad_s, -limits.max_omega_rad_s, limits.max_omega_rad_s)};
  // Differential drive: wheel speeds v ± ω·b/2, so the faster wheel runs at |v| + |ω|·b/2.
  const double wheel = std::abs(out.v_mps) + std::abs(out.omega_rad_s) * 0.5 * limits.wheel_base_m;
  if (wheel > limits.max_wheel_speed_mps) {
    const double k = limits.max_wheel_speed_mps / wheel;
    out.v_mps *= k;
    out.omega_rad_s *= k;
  }
  return out;
}

geometry::Twist2D accelerate_towards(const geometry::Twist2D& current,
                                     const geometry::Twist2D& target, const UnicycleLimits& limits,
                                     double dt_s) {
  const double dv = target.v_mps - current.v_mps;
  const double dw = target.omega_rad_s - current.omega_rad_s;
  double fraction = 1.0;
  if (std::abs(dv) > 0.0) fraction = std::min(fraction, limits.max_linear_accel_mps2 * dt_s / std::abs(dv));
  if (std::abs(dw) > 0.0) fraction = std::min(fraction, limits.max_angular_accel_rad_s2 * dt_s / std::abs(dw));
  if (fraction >= 1.0) return target;  // reachable within the step: land on it exactly
  return {current.v_mps + fraction * dv, current.omega_rad_s + fraction * dw};
}

geometry::Pose2D integrate_unicycle(const geometry::Pose2D& pose, const geometry::Twist2D& twist,
                                    double dt_s) {
  // The arc formula rewritten with sin a − sin b = 2 cos((a+b)/2) sin((a−b)/2) (and the same for
  // cos): the chord has length v·dt·sinc(dθ/2) along the mean heading θ + dθ/2. Same result, and
  // well conditioned as ω → 0 (no v/ω).
  const double half = 0.5 * twist.omega_rad_s * dt_s;
  const double sinc = std::abs(half) < 1e-4 ? 1.0 - half * half / 6.0 : std::sin(half) / half;
  const double chord_m = twist.v_mps * dt_s * sinc;
  const double mean_heading = pose.yaw_rad + half;
  return {pose.x_m + chord_m * std::cos(mean_heading), pose.y_m + chord_m * std::sin(mean_heading),
          wrap_angle(pose.yaw_rad + 2.0 * half)};
}

}  // namespace encircle::world_sim
