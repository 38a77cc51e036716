#pragma once
/// @file
/// Fixed-point number formatting for the report and the criteria table (private).
#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>

namespace encircle::metrics {

/// `v` with `decimals` digits after the point, then `unit`; "n/a" when v is NaN.
inline std::string fixed(double v, int decimals, std::string_view unit = "") {
  if (std::isnan(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  std::string out(buf);
  out += unit;
  return out;
}

}  // namespace encircle::metrics
