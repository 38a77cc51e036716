#include "encircle/orbit_controller/keep_off.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"

namespace encircle::orbit_controller {

KeepOffShift keep_off_desired_distance(const Eigen::Vector2d& own_m,
                                       const Eigen::Vector2d& target_m,
                                       const std::vector<Eigen::Vector2d>& obstacles_m,
                                       double desired_m, double clearance_m, double ahead_rad,
                                       double behind_rad, int direction, double max_inside_m) {
  if (!own_m.allFinite() || !target_m.allFinite() || !std::isfinite(desired_m) ||
      !(clearance_m >= 0.0) || !(ahead_rad >= 0.0) || !(behind_rad >= 0.0) ||
      (direction != 1 && direction != -1) || !(max_inside_m >= 0.0)) {
    throw InvalidArgument(
        fmt::format("keep_off_desired_distance: own ({}, {}), target ({}, {}), desired_m = {}, "
                    "clearance_m = {}, ahead_rad = {}, "
                    "behind_rad = {}, direction = {}, max_inside_m = {}: positions and desired_m "
                    "must be finite, clearance, angles and max_inside_m >= 0, direction +1 or -1",
                    own_m.x(), own_m.y(), target_m.x(), target_m.y(), desired_m, clearance_m,
                    ahead_rad, behind_rad, direction, max_inside_m));
  }
  KeepOffShift out{desired_m, -1};
  const Eigen::Vector2d self = own_m - target_m;
  const double phi_self = std::atan2(self.y(), self.x());
  for (std::size_t i = 0; i < obstacles_m.size(); ++i) {
    const Eigen::Vector2d& o = obstacles_m[i];
    if (!o.allFinite()) {
      throw InvalidArgument(fmt::format(
          "keep_off_desired_distance: obstacle {} at ({}, {}) is not finite", i, o.x(), o.y()));
    }
    const Eigen::Vector2d rel = o - target_m;
    const double r_o = rel.norm();
    const double ahead = direction * angle_diff(std::atan2(rel.y(), rel.x()), phi_self);
    if (ahead < -behind_rad || ahead > ahead_rad) continue;
    if (!(std::abs(r_o - desired_m) < clearance_m)) continue;
    // Inside only from inside: a robot never crosses the obstacle's radius next to it, so the
    // side does not flip mid-pass as the target (and with it r_o) moves.
    const double outside_m = r_o + clearance_m, inside_m = r_o - clearance_m;
    const bool inside = self.norm() < r_o && desired_m - inside_m < outside_m - desired_m &&
                        desired_m - inside_m <= max_inside_m;
    const double pass_m = inside ? inside_m : outside_m;
    if (std::abs(pass_m - desired_m) > std::abs(out.desired_distance_m - desired_m))
      out = {pass_m, static_cast<int>(i)};
  }
  return out;
}

double pass_radius_m(const Eigen::Vector2d& own_m, const Eigen::Vector2d& target_m,
                     const Eigen::Vector2d& obstacle_m, double half_width_rad, int direction,
                     bool outward) {
  if (!own_m.allFinite() || !target_m.allFinite() || !obstacle_m.allFinite() ||
      !(half_width_rad > 0.0 && half_width_rad < 0.5 * kPi) ||
      (direction != 1 && direction != -1)) {
    throw InvalidArgument(fmt::format(
        "pass_radius_m: own ({}, {}), target ({}, {}), obstacle ({}, {}), "
        "half_width_rad = {}, direction = {}: positions must be finite, half_width_rad in "
        "(0, pi/2), direction +1 or -1",
        own_m.x(), own_m.y(), target_m.x(), target_m.y(), obstacle_m.x(), obstacle_m.y(),
        half_width_rad, direction));
  }
  const Eigen::Vector2d self = own_m - target_m, rel = obstacle_m - target_m;
  const double ahead = std::max(
      0.0, direction * angle_diff(std::atan2(rel.y(), rel.x()), std::atan2(self.y(), self.x())));
  return self.norm() * std::exp((outward ? 1.0 : -1.0) * std::tan(half_width_rad) * ahead);
}

PathLimit path_speed_limit(const geometry::Pose2D& own,
                           const std::vector<Eigen::Vector2d>& others_m, double stop_m,
                           double slow_m, double max_speed_mps) {
  if (!std::isfinite(own.x_m) || !std::isfinite(own.y_m) || !std::isfinite(own.yaw_rad) ||
      !(stop_m > 0.0) || !std::isfinite(stop_m) || !(slow_m >= 0.0) || !std::isfinite(slow_m) ||
      !(max_speed_mps >= 0.0) || !std::isfinite(max_speed_mps)) {
    throw InvalidArgument(
        fmt::format("path_speed_limit: own ({}, {}, {}), stop_m = {}, slow_m = {}, max_speed_mps = "
                    "{}: the pose must be finite, "
                    "stop_m > 0, slow_m and max_speed_mps >= 0 and finite",
                    own.x_m, own.y_m, own.yaw_rad, stop_m, slow_m, max_speed_mps));
  }
  PathLimit out;
  const double c = std::cos(own.yaw_rad), s = std::sin(own.yaw_rad);
  for (std::size_t i = 0; i < others_m.size(); ++i) {
    const Eigen::Vector2d& o = others_m[i];
    if (!o.allFinite()) {
      throw InvalidArgument(
          fmt::format("path_speed_limit: robot {} at ({}, {}) is not finite", i, o.x(), o.y()));
    }
    const double dx = o.x() - own.x_m, dy = o.y() - own.y_m;
    const double x = c * dx + s * dy;   // forward
    const double y = -s * dx + c * dy;  // left
    if (!(x > 0.0) || !(std::abs(y) < stop_m)) continue;
    const double gap = std::max(0.0, x - std::sqrt(stop_m * stop_m - y * y));
    const double limit = slow_m > 0.0 ? max_speed_mps * std::clamp(gap / slow_m, 0.0, 1.0)
                                      : (gap > 0.0 ? max_speed_mps : 0.0);
    if (limit < out.speed_limit_mps || (limit == out.speed_limit_mps && gap < out.gap_m)) {
      out = {limit, static_cast<int>(i), gap};
    }
  }
  return out;
}

}  // namespace encircle::orbit_controller
