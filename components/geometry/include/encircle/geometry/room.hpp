#pragma once
/// @file
/// The room the robots drive in: an axis-aligned box of walls on the floor z = 0 (world frame).
#include <algorithm>

namespace encircle::geometry {

/// The room: an axis-aligned box of walls (the renderer draws them as textured planes) on the
/// floor z = 0. Defaults: 10 m × 8 m around the seed 000 §IV-B rectangle (0,0)–(3,1), 2.5 m walls.
struct Room {
  double x_min_m = -3.5;
  double x_max_m = 6.5;
  double y_min_m = -3.5;
  double y_max_m = 4.5;
  double wall_height_m = 2.5;

  /// Signed distance from a floor point to the nearest wall, m: positive inside, negative outside.
  double distance_to_walls_m(double x_m, double y_m) const {
    return std::min(std::min(x_m - x_min_m, x_max_m - x_m), std::min(y_m - y_min_m, y_max_m - y_m));
  }
  /// True when the floor point is inside the room (on a wall counts as inside).
  bool contains(double x_m, double y_m) const { return distance_to_walls_m(x_m, y_m) >= 0.0; }
};

}  // namespace encircle::geometry
