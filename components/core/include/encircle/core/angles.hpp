#pragma once
/// @file
/// Angle arithmetic on the circle: wrapping, signed differences, weighted blends that are correct
/// across the ±π seam (seed 000 eq. 1 blends two angles).
#include <cmath>
#include <numbers>

namespace encircle {

inline constexpr double kPi = std::numbers::pi;

/// Wraps an angle to (-π, π].
inline double wrap_angle(double a_rad) {
  double r = std::remainder(a_rad, 2.0 * kPi);  // in [-π, π]
  return r <= -kPi ? r + 2.0 * kPi : r;
}

/// Signed shortest rotation from `from_rad` to `to_rad`, in (-π, π].
inline double angle_diff(double to_rad, double from_rad) { return wrap_angle(to_rad - from_rad); }

/// w·a + (1 − w)·b on the circle: walks from b towards a along the shortest arc by fraction w.
/// Equals the linear blend when a and b are within π of each other and no seam is crossed.
inline double blend_angles(double a_rad, double b_rad, double w) {
  return wrap_angle(b_rad + w * angle_diff(a_rad, b_rad));
}

inline constexpr double deg_to_rad(double d) { return d * kPi / 180.0; }
inline constexpr double rad_to_deg(double r) { return r * 180.0 / kPi; }

}  // namespace encircle
