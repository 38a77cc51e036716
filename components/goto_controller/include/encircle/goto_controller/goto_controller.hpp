#pragma once
/// @file
/// Go-to-goal controller of a unicycle base (seed 001 §5): the potential field
/// φ(x, y) = (x − c_x)² + (y − c_y)², whose normalised descent direction gives the desired planar
/// velocity u = k·(c − x)/|c − x|, turned into a forward speed and a turn rate the base can drive.
///
/// The unicycle inversion. Seed 001 §5 inverts ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω into
/// v = √(ẋ² + ẏ²), θ = atan2(ẏ, ẋ) and (its ω formula is garbled in the text) the derivative of
/// that heading, ω = θ̇ = (ẋ ÿ − ẏ ẍ)/(ẋ² + ẏ²). That inversion is exact only for a robot already
/// heading along the field; it holds no term that turns a robot facing elsewhere. Along this
/// field the path to a fixed goal is a straight line, and the field's heading is the bearing β to
/// the goal, whose derivative for a robot driving at v with heading θ is
///   β̇ = (v/r)·sin(β − θ)          (r = |c − x|; d/dt of atan2(c_y − y, c_x − x))
/// — the seed's (ẋÿ − ẏẍ)/(ẋ² + ẏ²) evaluated on the field. The law used here is that feed-forward
/// plus a heading-error feedback:
///   e = wrap(β − θ),  v = k_v · max(0, cos e),  ω = (v/r)·sin e + k_θ·e,
/// where v is the projection of u onto the heading (the velocity the unicycle can realise) and
/// k_v = k·min(1, r/slow_radius) brakes linearly near the goal. Then ė = β̇ − ω = −k_θ·e: the
/// heading error decays exponentially at rate k_θ (while ω is not saturated), and a robot facing
/// away (|e| ≥ π/2) turns in place before it drives. Why not the bare inversion: it needs the
/// robot to start aligned and never corrects a disturbance; the heading-error term is the
/// smallest addition that makes the inversion a stabilising controller.
///
/// Two laws:
///  - kPotentialField: the law above (drives and turns at the same time);
///  - kRotateTranslateRotate: turn in place until |e| ≤ align_tolerance, then drive the same
///    law (its small heading corrections included), then turn in place to the goal yaw — seed 001
///    §12's first attempt at realising a next-best view with the Create ("rotate the Create to
///    face the next desired position, move directly towards that position, and then rotate back").
/// Both turn in place to the goal's yaw, when it has one, once within stop_radius of the goal.
///
/// Driving in reverse (reverse_when_behind). A unicycle driving backwards at v < 0 with heading θ
/// moves like one driving forwards at −v with heading θ + π (ω is the same), so the law above
/// runs on the reversed heading: e_r = wrap(β − θ − π), v = −k_v · max(0, cos e_r),
/// ω = (−v/r)·sin e_r + k_θ·e_r (the same derivation: ė_r = −k_θ e_r). The direction is chosen
/// once per approach, when it starts (a new goal, or a reached one pushed beyond resume_radius):
/// reverse when the goal lies behind (|e| > π/2), so the base turns at most a quarter turn
/// instead of up to a half. It never flips during an approach (no chatter at |e| ≈ π/2). A goal
/// may instead name the heading it prefers to drive with (GotoGoal::drive_heading_rad): then the
/// direction is the one whose driving heading (β, or β + π in reverse) lies within π/2 of it.
/// Why: a rig on a pan joint keeps looking at targets while the base drives; the pan angle is
/// look − heading, so a base that keeps its heading within π/2 of the look keeps the pan within
/// ±π/2 of its centre, never at its ±π limit where the joint would have to unwind a full turn.
/// Arrival is latched (hysteresis): the position counts as reached until the robot is pushed
/// beyond resume_radius or the goal moves, so the final rotation or a base that coasts a few mm
/// does not restart the approach.
#include <cstdint>
#include <optional>
#include <string>

namespace encircle::goto_controller {

enum class GotoLaw : std::uint8_t { kPotentialField, kRotateTranslateRotate };
const char* to_string(GotoLaw law);

/// Options; units in the names. Defaults suit the iRobot Create 1 (0.5 m/s, 2 rad/s hardware
/// limits; seed 001 §3).
struct GotoOptions {
  GotoLaw law = GotoLaw::kPotentialField;
  double speed_mps = 0.3;             ///< k of seed 001 §5: the desired speed away from the goal
  double heading_gain_per_s = 2.0;    ///< k_θ: heading-error decay rate
  double stop_radius_m = 0.01;        ///< the position is reached within this distance
  double resume_radius_m = 0.03;      ///< a reached position is driven to again beyond this
  double slow_radius_m = 0.25;        ///< the speed falls linearly to 0 inside this distance
  double max_speed_mps = 0.5;         ///< |v| limit
  double max_omega_rad_s = 1.5;       ///< |ω| limit
  double align_tolerance_rad = 0.05;  ///< kRotateTranslateRotate: drive once |e| is below this
  double yaw_tolerance_rad = 0.01;    ///< the goal yaw is reached within this
  /// Drive in reverse to a goal that lies behind when the approach starts (see above); false:
  /// always forwards (turn in place first when facing away).
  bool reverse_when_behind = false;

  /// Throws encircle::InvalidArgument naming every broken rule (scope "goto_controller").
  void validate() const;
};

/// Where to go: a point on the floor (world, m) and optionally the heading to end with (rad).
struct GotoGoal {
  double x_m = 0.0;
  double y_m = 0.0;
  std::optional<double> yaw_rad;
  /// With reverse_when_behind: the heading to drive with, nearly (forward or reverse, whichever
  /// keeps the heading within π/2 of this); none: the direction that turns least.
  std::optional<double> drive_heading_rad = std::nullopt;
};

enum class GotoState : std::uint8_t {
  kNoGoal,    ///< no goal set: stand still
  kBadInput,  ///< the pose or the goal is not finite: stand still (`detail` says which)
  kTurning,   ///< turning in place toward the goal (kRotateTranslateRotate, or facing away)
  kDriving,   ///< driving toward the goal
  kAligning,  ///< at the goal position, turning in place to the goal yaw
  kArrived,   ///< at the goal (position and, if given, yaw): stand still
};
const char* to_string(GotoState state);

/// One step's output: the command and why.
struct GotoCommand {
  double v_mps = 0.0;
  double omega_rad_s = 0.0;
  GotoState state = GotoState::kNoGoal;
  double distance_m = 0.0;         ///< robot to goal position
  bool reverse = false;            ///< this approach drives in reverse (reverse_when_behind)
  double heading_error_rad = 0.0;  ///< e (driving/turning) or goal yaw − yaw (aligning)
  std::string detail;              ///< for kBadInput: what was not finite
};

/// The controller of one base. Not thread-safe; one owner calls set_goal() and step().
class GotoController {
 public:
  /// Validates the options (throws encircle::InvalidArgument).
  explicit GotoController(GotoOptions options);

  /// Sets a new goal (a goal moved by more than stop_radius restarts the approach; a nearby
  /// one keeps the latched arrival, so re-publishing the same goal does not restart anything).
  void set_goal(const GotoGoal& goal);
  void clear_goal();
  const std::optional<GotoGoal>& goal() const { return goal_; }

  /// The command for the base at (x, y, yaw) in world.
  GotoCommand step(double x_m, double y_m, double yaw_rad);

  const GotoOptions& options() const { return o_; }

 private:
  GotoOptions o_;
  std::optional<GotoGoal> goal_;
  bool position_reached_ = false;
  std::optional<bool> reverse_;  ///< the direction of the current approach, once chosen
};

}  // namespace encircle::goto_controller
