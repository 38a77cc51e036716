#include "encircle/world_sim/pan_joint.hpp"

#include <algorithm>
#include <cmath>

#include "encircle/core/check.hpp"

namespace encircle::world_sim {

void PanJointLimits::validate() const {
  OptionChecker c("world_sim.pan");
  c.finite("min_angle_rad", min_angle_rad).finite("max_angle_rad", max_angle_rad);
  c.require(min_angle_rad < max_angle_rad, "max_angle_rad", "must be > min_angle_rad");
  c.gt("max_rate_rad_s", max_rate_rad_s, 0.0).finite("max_rate_rad_s", max_rate_rad_s);
  c.gt("max_accel_rad_s2", max_accel_rad_s2, 0.0).finite("max_accel_rad_s2", max_accel_rad_s2);
  c.throw_if_any();
}

PanJoint::PanJoint(PanJointLimits limits, double angle_rad)
    : limits_(limits), angle_(angle_rad), target_(angle_rad), speed_limit_(limits.max_rate_rad_s) {
  limits_.validate();
  if (!(angle_rad >= limits_.min_angle_rad && angle_rad <= limits_.max_angle_rad)) {
    throw InvalidArgument("world_sim.pan: initial angle " + std::to_string(angle_rad) +
                          " rad outside [min_angle_rad, max_angle_rad]");
  }
}

PanCommandStatus PanJoint::command(double angle_rad, double max_speed_rad_s) {
  if (!std::isfinite(angle_rad) || !std::isfinite(max_speed_rad_s))
    return PanCommandStatus::kRefusedNonFinite;
  if (angle_rad < limits_.min_angle_rad || angle_rad > limits_.max_angle_rad) {
    return PanCommandStatus::kRefusedBeyondLimits;
  }
  target_ = angle_rad;
  speed_limit_ = max_speed_rad_s > 0.0 ? std::min(max_speed_rad_s, limits_.max_rate_rad_s)
                                       : limits_.max_rate_rad_s;
  return PanCommandStatus::kAccepted;
}

void PanJoint::step(double dt_s) {
  if (!(dt_s > 0.0)) return;
  const double dv_max = limits_.max_accel_rad_s2 * dt_s;  // δ: the rate change one step allows
  const double e = target_ - angle_;
  // The fastest rate this step from which the joint can still stop on the target braking by δ per
  // step (semi-implicit steps, angle += rate·dt): the remaining e − v·dt must cover the stop
  // distance dt·v·(v/δ − 1)/2, i.e. v² + δ·v − 2δ·|e|/dt ≤ 0.
  const double brake =
      0.5 * (-dv_max + std::sqrt(dv_max * dv_max + 8.0 * dv_max * std::abs(e) / dt_s));
  const double wanted = std::copysign(std::min(speed_limit_, brake), e);
  const double new_rate = rate_ + std::clamp(wanted - rate_, -dv_max, dv_max);
  if (std::abs(e) <= std::abs(new_rate) * dt_s + 1e-12 && std::abs(rate_) <= dv_max + 1e-12) {
    // The last step: on the target, at rest (the rate change stays within δ).
    angle_ = target_;
    rate_ = 0.0;
    return;
  }
  angle_ += new_rate * dt_s;
  rate_ = new_rate;
}

}  // namespace encircle::world_sim
