#pragma once
/// @file
/// A holonomic camera body (seed 001 §11: "moving a virtual robot" — the seed's simulation moves
/// the stereo rig freely): it takes pose commands (position on the floor, a lift above its
/// nominal height, a heading) and moves straight toward the commanded pose, translation and
/// rotation synchronised so they finish together (the pose is interpolated linearly, so a rig
/// that sees its targets at both ends keeps seeing them in between), under a speed and a
/// turn-rate limit. Commands that are not finite or ask for a lift beyond the limits are refused.
#include <cstdint>

namespace encircle::world_sim {

/// Limits of the holonomic body.
struct HolonomicLimits {
  double max_speed_mps = 0.5;       ///< translation speed limit (3-D)
  double max_yaw_rate_rad_s = 1.0;  ///< turn-rate limit
  double min_lift_m = -0.3;         ///< commanded lift (height change of the body) limits
  double max_lift_m = 1.0;

  /// Throws encircle::InvalidArgument naming every broken rule (scope "world_sim.holonomic").
  void validate() const;
};

enum class PoseCommandStatus : std::uint8_t { kAccepted, kRefusedNonFinite, kRefusedBeyondLimits };

/// One body: floor position (m), lift (m), yaw (rad). Not thread-safe.
class HolonomicBody {
 public:
  /// Validates the limits (throws encircle::InvalidArgument); at rest at the given pose.
  HolonomicBody(HolonomicLimits limits, double x_m, double y_m, double yaw_rad,
                double lift_m = 0.0);

  PoseCommandStatus command(double x_m, double y_m, double lift_m, double yaw_rad);
  /// Advances dt_s toward the commanded pose (none: stays).
  void step(double dt_s);
  /// Moves the body on the floor without touching its goal (a wall holding it back).
  void place(double x_m, double y_m) {
    x_ = x_m;
    y_ = y_m;
  }

  double x_m() const { return x_; }
  double y_m() const { return y_; }
  double yaw_rad() const { return yaw_; }
  double lift_m() const { return lift_; }
  /// Velocity of the last step in world (m/s) and yaw rate (rad/s).
  double vx_mps() const { return vx_; }
  double vy_mps() const { return vy_; }
  double vz_mps() const { return vz_; }
  double yaw_rate_rad_s() const { return wz_; }
  bool at_goal() const {
    return !has_goal_ || (x_ == gx_ && y_ == gy_ && lift_ == gz_ && yaw_ == gyaw_);
  }
  const HolonomicLimits& limits() const { return limits_; }

 private:
  HolonomicLimits limits_;
  double x_, y_, yaw_, lift_;
  bool has_goal_ = false;
  double gx_ = 0, gy_ = 0, gz_ = 0, gyaw_ = 0;
  double vx_ = 0, vy_ = 0, vz_ = 0, wz_ = 0;
};

}  // namespace encircle::world_sim
