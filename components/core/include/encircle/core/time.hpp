#pragma once
/// @file
/// The one time type of encircle: signed nanoseconds on the clock in use (wall: UNIX epoch;
/// simulation: the start of the run). Durations are std::chrono::nanoseconds.
#include <chrono>
#include <compare>
#include <cstdint>

namespace encircle {

using Duration = std::chrono::nanoseconds;

/// A point in time on the system clock (wall or simulation), nanoseconds since its epoch.
struct Time {
  std::int64_t ns = 0;

  static constexpr Time from_ns(std::int64_t v) { return Time{v}; }
  static constexpr Time from_seconds(double s) {
    return Time{static_cast<std::int64_t>(s * 1e9 + (s >= 0 ? 0.5 : -0.5))};
  }
  constexpr double seconds() const { return static_cast<double>(ns) * 1e-9; }

  constexpr auto operator<=>(const Time&) const = default;
  constexpr Time operator+(Duration d) const { return Time{ns + d.count()}; }
  constexpr Time operator-(Duration d) const { return Time{ns - d.count()}; }
  constexpr Duration operator-(Time o) const { return Duration{ns - o.ns}; }
  constexpr Time& operator+=(Duration d) { ns += d.count(); return *this; }
};

/// Seconds (double) as a Duration, rounded to the nearest nanosecond.
constexpr Duration seconds_to_duration(double s) {
  return Duration{static_cast<std::int64_t>(s * 1e9 + (s >= 0 ? 0.5 : -0.5))};
}
/// A Duration in seconds (double).
constexpr double to_seconds(Duration d) { return static_cast<double>(d.count()) * 1e-9; }

}  // namespace encircle
