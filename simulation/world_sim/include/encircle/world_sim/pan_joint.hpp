#pragma once
/// @file
/// The simulated pan joint of seed 001 §12 (the stereo rig on a 360° servo gearbox driven by a
/// Pololu Micro Maestro): a position-controlled joint that moves toward its commanded angle
/// under a rate and an acceleration limit, the way the Maestro's speed and acceleration settings
/// shape a servo's motion (trapezoidal profile: accelerate, cruise, brake so as to stop on the
/// target). Commands beyond the angle limits or not finite are refused, as the real adapter
/// (components/pan_servo) refuses them; a servo holds its last target, so commands never go stale.
#include <cstdint>

namespace encircle::world_sim {

/// Limits of the pan joint. Defaults: the HS-5485HB on its gearbox as the pan_servo adapter
/// configures it (±180°, 90°/s), 180°/s².
struct PanJointLimits {
  double min_angle_rad = -3.14159265358979;    ///< commands below are refused
  double max_angle_rad = 3.14159265358979;     ///< commands above are refused
  double max_rate_rad_s = 1.5707963267949;     ///< speed limit (a command may ask for less)
  double max_accel_rad_s2 = 3.14159265358979;  ///< acceleration limit

  /// Throws encircle::InvalidArgument naming every broken rule (scope "world_sim.pan").
  void validate() const;
};

enum class PanCommandStatus : std::uint8_t { kAccepted, kRefusedNonFinite, kRefusedBeyondLimits };

/// One joint. Not thread-safe.
class PanJoint {
 public:
  /// Validates the limits (throws encircle::InvalidArgument); starts at rest at `angle_rad`.
  explicit PanJoint(PanJointLimits limits, double angle_rad = 0.0);

  /// New target angle (rad, CCW positive, 0 = the mount's direction) and speed limit (rad/s;
  /// 0 or above the joint's limit: the joint's limit). Refused commands leave the target as it
  /// was.
  PanCommandStatus command(double angle_rad, double max_speed_rad_s = 0.0);
  /// Advances dt_s (semi-implicit: the new rate, then angle += rate·dt): the rate moves by at most
  /// max_accel·dt toward the fastest rate from which the joint can still brake to rest on the
  /// target, capped by the speed limit; the joint lands on the target at rest.
  void step(double dt_s);

  double angle_rad() const { return angle_; }
  double rate_rad_s() const { return rate_; }
  double target_rad() const { return target_; }
  bool moving() const { return rate_ != 0.0 || angle_ != target_; }
  const PanJointLimits& limits() const { return limits_; }

 private:
  PanJointLimits limits_;
  double angle_;
  double rate_ = 0.0;
  double target_;
  double speed_limit_;
};

}  // namespace encircle::world_sim
