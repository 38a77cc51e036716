#include "encircle/world_sim/holonomic_body.hpp"

#include <algorithm>
#include <cmath>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"

namespace encircle::world_sim {

void HolonomicLimits::validate() const {
  OptionChecker c("world_sim.holonomic");
  c.gt("max_speed_mps", max_speed_mps, 0.0).finite("max_speed_mps", max_speed_mps);
  c.gt("max_yaw_rate_rad_s", max_yaw_rate_rad_s, 0.0)
      .finite("max_yaw_rate_rad_s", max_yaw_rate_rad_s);
  c.finite("min_lift_m", min_lift_m).finite("max_lift_m", max_lift_m);
  c.require(min_lift_m <= 0.0 && max_lift_m >= 0.0, "min_lift_m", "the lift limits must contain 0");
  c.require(min_lift_m < max_lift_m, "max_lift_m", "must be > min_lift_m");
  c.throw_if_any();
}

HolonomicBody::HolonomicBody(HolonomicLimits limits, double x_m, double y_m, double yaw_rad,
                             double lift_m)
    : limits_(limits), x_(x_m), y_(y_m), yaw_(wrap_angle(yaw_rad)), lift_(lift_m) {
  limits_.validate();
}

PoseCommandStatus HolonomicBody::command(double x_m, double y_m, double lift_m, double yaw_rad) {
  if (!std::isfinite(x_m) || !std::isfinite(y_m) || !std::isfinite(lift_m) ||
      !std::isfinite(yaw_rad)) {
    return PoseCommandStatus::kRefusedNonFinite;
  }
  if (lift_m < limits_.min_lift_m || lift_m > limits_.max_lift_m)
    return PoseCommandStatus::kRefusedBeyondLimits;
  has_goal_ = true;
  gx_ = x_m;
  gy_ = y_m;
  gz_ = lift_m;
  gyaw_ = wrap_angle(yaw_rad);
  return PoseCommandStatus::kAccepted;
}

void HolonomicBody::step(double dt_s) {
  vx_ = vy_ = vz_ = wz_ = 0.0;
  if (!has_goal_ || !(dt_s > 0.0)) return;
  const double dx = gx_ - x_, dy = gy_ - y_, dz = gz_ - lift_;
  const double dyaw = angle_diff(gyaw_, yaw_);
  const double dist = std::sqrt(dx * dx + dy * dy + dz * dz);
  // Time the slower of translation and rotation needs; both cover their share in it.
  const double t_needed =
      std::max(dist / limits_.max_speed_mps, std::abs(dyaw) / limits_.max_yaw_rate_rad_s);
  if (t_needed <= dt_s) {
    vx_ = dx / dt_s, vy_ = dy / dt_s, vz_ = dz / dt_s, wz_ = dyaw / dt_s;
    x_ = gx_, y_ = gy_, lift_ = gz_, yaw_ = gyaw_;
    return;
  }
  const double f = dt_s / t_needed;
  x_ += f * dx;
  y_ += f * dy;
  lift_ += f * dz;
  yaw_ = wrap_angle(yaw_ + f * dyaw);
  vx_ = f * dx / dt_s, vy_ = f * dy / dt_s, vz_ = f * dz / dt_s, wz_ = f * dyaw / dt_s;
}

}  // namespace encircle::world_sim
