#pragma once
/// @file
/// Planar poses and velocities of ground robots and of the target (frames: README.md of
/// components/geometry — world x, y on the floor, z up; yaw CCW from +x). Angle arithmetic on
/// yaws (wrap_angle, angle_diff, ...) is encircle/core/angles.hpp, included here.
#include "encircle/core/angles.hpp"

namespace encircle::geometry {

/// Planar pose of a ground robot or the target in world: position (m) and heading (rad, CCW from
/// +x).
struct Pose2D {
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;
};

/// A body-frame velocity of a unicycle (the command a differential-drive base takes, the
/// planar part of a geometry_msgs/Twist): forward speed (m/s) and turn rate (rad/s, CCW positive).
struct Twist2D {
  double v_mps = 0.0;
  double omega_rad_s = 0.0;
};

}  // namespace encircle::geometry
