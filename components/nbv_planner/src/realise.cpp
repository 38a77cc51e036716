#include "encircle/nbv/realise.hpp"

#include <cmath>

#include "encircle/core/angles.hpp"

namespace encircle::nbv {

std::optional<double> pan_for_look(double look_yaw_rad, double base_yaw_rad, double mount_yaw_rad,
                                   double current_pan_rad, double min_pan_rad, double max_pan_rad) {
  const double base = wrap_angle(look_yaw_rad - base_yaw_rad - mount_yaw_rad);
  std::optional<double> best;
  for (int k = -2; k <= 2; ++k) {
    const double candidate = base + 2.0 * kPi * k;
    if (candidate < min_pan_rad || candidate > max_pan_rad) continue;
    if (!best || std::abs(candidate - current_pan_rad) < std::abs(*best - current_pan_rad))
      best = candidate;
  }
  return best;
}

BodyGoal holonomic_goal(double rig_x_m, double rig_y_m, double rig_z_m, double look_yaw_rad,
                        double mount_yaw_rad, double mount_height_m) {
  return {rig_x_m, rig_y_m, rig_z_m - mount_height_m, wrap_angle(look_yaw_rad - mount_yaw_rad)};
}

}  // namespace encircle::nbv
