#pragma once
/// @file
/// Orbit controller of one robot (seed 000 §III-B): keep the target in the side camera's view at
/// the distance that gives the desired image height, orbiting it counter-clockwise, and keep the
/// spacing to a neighbour. Plain C++; the DDS binding feeds step() from rt/<r>/pose,
/// rt/target/estimate and the neighbours' poses, and writes OrbitCommand::{v_mps, omega_rad_s} to
/// rt/<r>/cmd_vel.
///
/// One step (all angles world polar angles, CCW from +x):
///  - camera centre c = robot position + the mount offsets; θ_T = polar angle of target − c.
///  - θ_O = θ_T − mount.yaw_offset_rad: the heading that puts the target on the optical axis. With
///  the
///    camera 90° CCW from the heading (default) the target is on the robot's left and the robot
///    circles it counter-clockwise.
///  - d_T = distance from the camera to the target along the optical axis (the image depth Z, which
///    is what sets the image height: h = f·H_T/Z); if the target is behind the image plane
///    (Z < min_depth_m) the planar distance is used instead (flagged depth_fallback). The camera is
///    taken as level: mount.pitch_up_rad and height_m do not enter (Z is the horizontal depth).
///  - d̂_T = f·H_T/h_D with h_D = desired_ratio · image height (eq. 3); f = camera.fy_px(); H_T a
///  priori
///    or from the estimate (use_estimated_height).
///  - ρ (eq. 2, with rho_gain and lower clamp rho_min), θ_D = ρ·θ_T + (1 − ρ)·θ_O (eq. 1), then the
///  FOV clamp
///    θ_O ± (θ_FOV/2 − fov_margin_rad) (§III-B.2), θ_FOV = camera.horizontal_fov_rad().
///  - ω = yaw PID on wrap(θ_D − yaw), clamped to ±max_omega_rad_s (and the angular acceleration
///  limit).
///  - v: ORBITING: Table I with the neighbour (orbit_law.hpp), nominal without one; RECOVERING:
///    recovery_speed_mps. Scaled by max(0, cos(yaw error)) (slow_down_with_yaw_error) so a robot
///    that faces the wrong way turns before it drives. The velocity PID then moves the commanded
///    speed toward it: v ← v + Δt·PID(v_desired − v) (the PID's output is an acceleration, clamped
///    to max_accel_mps2), so Table I changes are smoothed (seed 000 §III-B.3); v ∈ [min, max].
/// Modes:
///  - ORBITING: target TRACKING and fresh.
///  - RECOVERING: target LOST (the estimator stopped seeing it; seed 000 §III-B.2 "use the target's
///    last known position"): the same law about the last known position, at recovery_speed_mps and
///    without the neighbour rule. It turns the camera onto that position (the FOV clamp keeps it
///    within the view), approaches it while farther than d̂_T, and circles it at d̂_T: the camera
///    keeps looking where the target was last seen.
///  - STOPPED (v = ω = 0, PIDs reset) when the own pose or the target estimate is missing,
///  non-finite,
///    older than its deadline or stamped in the future beyond future_tolerance_s, or the target was
///    never seen. `reason` and `detail` say which.
/// Team (issue 13; not in seed 000, whose robots never drop out): each step first judges the
/// neighbours from their own states (OrbitInputs::neighbour_states): one silent, or STOPPED after
/// it had orbited, for longer than neighbour_timeout_s is out of the team — not paired by Table I
/// (the closest-neighbour rule chooses among the others), and kept off as an obstacle at its last
/// known position (keep_off.hpp: d̂_T raised to pass it outside; a path check brakes for any robot
/// in the way; blocked too close behind it, the robot backs up first — OrbitOptions::
/// backup_speed_mps — and the robot behind backs up with it). Heard and moving again, it is
/// paired again. Said in TeamDiagnostics and `detail`.
/// Time: Δt = now − previous step's now. Δt ≤ 0 integrates nothing; a step back in time or a gap
/// longer than the PIDs' max_dt_s resets their memory.
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "encircle/core/angles.hpp"
#include "encircle/core/time.hpp"
#include "encircle/geometry/camera_model.hpp"
#include "encircle/geometry/camera_mount.hpp"
#include "encircle/geometry/pose.hpp"
#include "encircle/orbit_controller/keep_off.hpp"
#include "encircle/orbit_controller/orbit_law.hpp"
#include "encircle/orbit_controller/pid.hpp"

namespace encircle::orbit_controller {

/// A planar pose in world and the time it refers to.
struct StampedPose2D {
  geometry::Pose2D pose;
  Time stamp;
};

/// Target track state as published by the target estimator (encircle::msg::TARGET_*, same values).
enum class TargetTrack : std::uint8_t { kNeverSeen = 0, kTracking = 1, kLost = 2 };

/// The target estimate as the controller needs it.
struct TargetObservation {
  Eigen::Vector2d position_world_m = Eigen::Vector2d::Zero();  ///< target centre on the floor plane
  double height_m = std::numeric_limits<double>::quiet_NaN();  ///< estimated height (NaN: unknown)
  TargetTrack state = TargetTrack::kNeverSeen;
  Time stamp;  ///< when the estimate was produced (its header stamp), not when the target was last seen
  /// The estimator's velocity on the floor plane (m/s; zero when it has none): the search after a
  /// restarted estimator (OrbitOptions::search_timeout_s) points the camera where it predicts.
  Eigen::Vector2d velocity_world_mps = Eigen::Vector2d::Zero();
};

/// Controller mode.
enum class OrbitMode : std::uint8_t { kOrbiting, kRecovering, kStopped };
/// "ORBITING", "RECOVERING", "STOPPED".
const char* to_string(OrbitMode m);

/// What a neighbour's orbit controller last said about itself (rt/<n>/orbit/state, every step).
struct NeighbourState {
  OrbitMode mode = OrbitMode::kStopped;
  std::string reason;  ///< its OrbitReason as text ("own_pose_stale"), for the diagnostics
  Time stamp;          ///< the time of its control step
  double v_mps = 0.0;  ///< the forward speed it commanded (< 0: backing up)
};

/// Everything one step() reads.
struct OrbitInputs {
  std::optional<StampedPose2D> own;                  ///< this robot's pose (nullopt: none received yet)
  std::optional<TargetObservation> target;           ///< latest target estimate (nullopt: none received)
  std::map<std::string, StampedPose2D> neighbours;   ///< other robots by name (self is skipped by self_name)
  /// The neighbours' own states by name. A neighbour that never appears here (a robot without
  /// this controller, a test that feeds poses only) is paired on its pose alone, as in seed 000.
  std::map<std::string, NeighbourState> neighbour_states;
};

/// Options of OrbitController; units in the names. Defaults reproduce the SFU experiment (seed 000
/// §IV-B: 0.3 m/s, H_T = 0.86 m a priori, ratio 0.6, neighbours 30° apart) on the simulated camera.
struct OrbitOptions {
  // ---- geometry ----
  geometry::CameraModel camera;  ///< f = fy_px, image height, horizontal FOV
  geometry::CameraMount mount;   ///< yaw offset (+π/2: left, CCW orbit) and position
  double desired_ratio = 0.6;                     ///< h_D / image height (seed 000 §IV-B)
  double target_height_m = 0.86;                  ///< H_T a priori (seed 000 §IV-B)
  bool use_estimated_height = false;              ///< use TargetObservation::height_m when plausible
  double min_estimated_height_m = 0.2;            ///< estimated heights outside [min, max] fall back
  double max_estimated_height_m = 3.0;            ///<   to target_height_m (flagged in diagnostics)
  /// Lower clamp of ρ (eq. 2). The paper clamps at 0; the SFU code left ρ unclamped. With 0, a
  /// robot inside d̂_T drives the tangent (a circle of its current radius), nothing brings it back
  /// out, and the target's motion ratchets it inward: in the closed-loop test
  /// (PaperLowerClampRatchetsInward) the robots end up 0.7–1.0 m from the target, ratio error
  /// 0.13–0.3, target out of view. With −1 a robot inside d̂_T heads outward, bounded by the FOV
  /// clamp's lower bound θ_LB — which only a negative ρ can reach, so the paper's clamp implies it.
  double rho_min = -1.0;
  /// Gain of eq. 2: ρ = clamp(rho_gain·(1 − d̂_T/d_T)); the paper's is 1. The radial loop is
  /// ḋ ≈ −v·sin(ρ·π/2) ≈ −rho_gain·(v·π/2/d̂_T)·(d − d̂_T): with gain 1 its time constant is
  /// d̂_T/(v·π/2) ≈ 4 s, and the target's own 0.06 m/s, seen from a robot orbiting every
  /// 2π·d̂_T/v ≈ 40 s, makes the radius swing ±0.2 m (mean ratio error 0.034–0.046 in the closed-loop
  /// tests); gain 2 halves that (0.019–0.025) and still keeps the whole target in view. Gain 3
  /// starts to lose the target's edge at the clamp.
  double rho_gain = 2.0;
  /// FOV clamp at θ_O ± (θ_FOV/2 − margin), θ_FOV/2 = 26.5°: the target's half-width (≈ 6° at
  /// 1.9 m) plus yaw-tracking error must fit; 8° lost the edge of the target in 3-robot runs.
  double fov_margin_rad = deg_to_rad(10.0);
  double min_depth_m = 0.05;                      ///< d_T below this uses the planar distance
  // ---- speeds and limits ----
  double nominal_speed_mps = 0.3;                 ///< seed 000 §IV-B
  double speed_adjust_mps = 0.1;                  ///< Table I change (SFU code: VEL ± 0.1)
  double recovery_speed_mps = 0.15;               ///< speed while RECOVERING
  double min_speed_mps = 0.0;                     ///< never reverse
  double max_speed_mps = 0.5;
  double max_omega_rad_s = 1.0;
  double max_accel_mps2 = 0.5;                    ///< |dv/dt| (the velocity PID's output clamp)
  double max_angular_accel_rad_s2 = 0.0;          ///< |dω/dt| limit; 0 = none
  bool slow_down_with_yaw_error = true;           ///< v_desired ·= max(0, cos(yaw error))
  // ---- neighbours (seed 000 §III-B.3) ----
  std::string self_name;                          ///< this robot's name, skipped in OrbitInputs::neighbours
  std::string neighbour_name;                     ///< a priori neighbour; empty: the closest robot
  double neighbour_angle_rad = deg_to_rad(30.0);  ///< θ̂_N (seed 000 §IV-B: 30°)
  /// |d_N − d̂_N| within this: nominal speed (±1.5° of θ_N at 1.92 m). With the ramp the command is
  /// continuous, so a narrow deadband does not chatter; 0.1 m / 0.3 m let θ_N wander 9–12° (3 robots).
  double neighbour_deadband_m = 0.05;
  double neighbour_ramp_m = 0.15;                 ///< full ±speed_adjust this far beyond the deadband
  double neighbour_switch_hysteresis_m = 0.1;     ///< closest mode: switch only to a robot closer by this
  // ---- dropout: team membership and keep-off (not in seed 000, whose robots never drop out) ----
  /// A neighbour whose state (OrbitInputs::neighbour_states) has not been heard for longer than
  /// this (its host gone, its link cut), or that has said STOPPED for longer than this after it
  /// had been orbiting, is dropped from the team: Table I's closest-neighbour rule (seed 000
  /// §III-B.3) pairs among the others only (an a priori neighbour that is dropped falls back to
  /// the closest), and its last known position becomes an obstacle. Fresh and moving again: it is
  /// back in the team and paired again. 0.8 s (was 1 s until session 8): 16 control steps of
  /// silence, 1.6× the `state` QoS deadline (500 ms), so one late or lost sample never drops a
  /// robot, and a killed host is noticed within a second of its last state (issue 13; 1 s gave
  /// 1.00–1.05 s). At 20 % random loss 16 consecutive losses have probability 0.2^16 ≈ 7·10⁻¹².
  double neighbour_timeout_s = 0.8;
  /// Obstacles (dropped robots, and robots whose pose is older than neighbour_deadline_s while
  /// they say STOPPED or were never heard from: they may still be physically there) are passed on
  /// the outside: while one lies within obstacle_lookahead_rad ahead on the orbit (angle about the
  /// target, in the direction of travel) or obstacle_behind_rad behind, and within
  /// obstacle_clearance_m of the orbit circle, d̂_T is raised to its distance from the target plus
  /// this clearance (centre to centre). Outside, because inside the target's image would outgrow
  /// the frame (ratio 0.6·1.92/1.2 ≈ 0.96 at 0.7 m in). 0.65 m (was 0.7 m until session 8): the
  /// closest pass of the parked r3 in sim-three-robots-dropout.yaml is 0.67 m; 0.6 m broke the
  /// pass there (the team split up: max neighbour error 31°).
  double obstacle_clearance_m = 0.65;
  /// An obstacle outside the orbit (the target drove away from a parked robot) is passed inside
  /// instead, at its distance minus the clearance, when the robot is inside it, that is the
  /// smaller change of d̂_T and within this of d̂_T: 0.5 m keeps the ratio ≤ 0.6·1.92/1.42 ≈ 0.81,
  /// the whole target in the frame. 0: always outside.
  double obstacle_max_inside_m = 0.5;
  /// 100° ≈ 3.4 m of orbit ≈ 11 s at 0.3 m/s: the FOV clamp limits the radial speed to
  /// v·sin(16.5°) ≈ 0.085 m/s, so the robot needs ≈ 8 s to move out by obstacle_clearance_m.
  double obstacle_lookahead_rad = deg_to_rad(70.0);
  double obstacle_behind_rad = deg_to_rad(10.0);   ///< keep the shifted orbit until this far past it
  /// Safety, against every robot's last known position (obstacles and live neighbours): the
  /// forward speed is limited so that the robot stops with its path obstacle_stop_m (centre to
  /// centre) from a robot in its way, ramping down over obstacle_slow_m before that. It never
  /// binds in the paper's orbits (robots ≥ 0.88 m apart: path gap ≥ 0.28 m > obstacle_slow_m).
  double obstacle_stop_m = 0.6;
  double obstacle_slow_m = 0.25;
  /// Backing up (issue 13): a pass outside at the FOV clamp is a log spiral out,
  /// r(φ) = r·exp(tan(θ_FOV/2 − margin)·Δφ) (keep_off.hpp pass_radius_m): from 0.9 m behind a
  /// robot parked on the orbit it gets only 0.29 m outside it. A robot braked by an obstacle
  /// (path gap ≤ obstacle_slow_m) whose spiral would not clear it by obstacle_clearance_m turns on
  /// the spot and drives backwards at this speed, the camera still on the target (eq. 1 mirrored
  /// about θ_O, so the raised d̂_T still moves it outward: backwards that is clockwise along the
  /// orbit and out), until the spiral clears it by obstacle_clearance_m + backup_margin_m; then
  /// it turns on the spot again and passes. The robot behind it, paired with it by Table I and
  /// hearing its negative speed (rt/<r>/orbit/state) — or, with an obstacle about, a speed below
  /// half Table I's slowest — applies Table I about that speed: it backs up with it. Backwards, a path
  /// check behind brakes for any robot there, as the forward one does ahead.
  double backup_speed_mps = 0.2;
  double backup_margin_m = 0.1;
  /// Pace while keeping off a dropped robot (issue 13): a pass outside is long at the FOV clamp
  /// (the spiral above), and the robot comes back in at v·sin(16.5°) less the target's own speed
  /// (0.085 − 0.06 m/s at 0.3 m/s when the target drives away from it). With an obstacle about, a
  /// robot whose d̂_T is shifted for it, or that is outside d̂_T by more than pass_return_m, takes
  /// pass_speed_mps as Table I's nominal speed (the radius changes with the angle travelled, so
  /// the same excursion takes less time); the robot behind its neighbour takes the neighbour's
  /// heard speed clamped to [nominal_speed_mps, pass_speed_mps], so it never runs up on a
  /// neighbour that is still braking. Not while backing up (or pacing a blocked neighbour). The
  /// paper's runs have no obstacle and never use it. sim-three-robots-dropout.yaml, remaining team:
  /// mean ratio error 0.062 → 0.043 (docs/results.md "Pace while passing").
  /// pass_speed_mps + speed_adjust_mps ≤ max_speed_mps.
  double pass_speed_mps = 0.4;
  double pass_return_m = 0.05;
  // ---- search after a restarted estimator (issue 13; not in seed 000) ----
  /// The base station (its target estimator) killed and restarted: meanwhile the stale estimate
  /// stops every robot (target_deadline_s) and the target drives on; the new estimator says
  /// NEVER_SEEN until a camera sees it again — after a 10 s outage it had left the parked cameras'
  /// view in 2 of 5 runs and nothing moved again. A robot that had tracked the target, receiving
  /// fresh NEVER_SEEN estimates, searches instead of standing still: it turns in place (v = 0: it
  /// cannot drive into anything) until the camera's optical axis points at the target's last
  /// tracked position moved on at its last estimated velocity for the time from then to the
  /// search's start (RECOVERING, reason target_search); after search_point_s without the target it
  /// sweeps, turning in place at search_sweep_rad_s (counter-clockwise), so the camera looks all
  /// round (the velocity is wrong when the target turned a corner meanwhile). Bounded: only within
  /// this long of the last tracked estimate; later it stays STOPPED (target_never_seen). 0: never
  /// search (seed 000's behaviour).
  double search_timeout_s = 30.0;
  double search_point_s = 3.0;
  double search_sweep_rad_s = 0.5;  ///< clamped to max_omega_rad_s
  // ---- freshness ----
  double pose_deadline_s = 0.5;                   ///< own pose older than this: STOP
  /// Target estimate older than this: STOP. 0.25 s (was 1.0 s): the base station killed, every
  /// robot commands its stop 0.27–0.32 s later and is at rest by 0.55 s (issue 13: "within
  /// 0.5 s"; docs/results.md); 5 estimates at 20 Hz. The paper's runs are byte-identical with it.
  double target_deadline_s = 0.25;
  double neighbour_deadline_s = 1.0;              ///< neighbour pose older than this: not used
  double future_tolerance_s = 0.2;                ///< stamps ahead of now by more than this are rejected
  // ---- PIDs (tuned in tests/orbit_controller/test_orbit_closed_loop.cpp) ----
  /// Yaw: ω = PID(wrap(θ_D − yaw)). Plant: yaw integrates ω. PI part: s² + kp·s + ki, kp = 2, ki = 1
  /// → ω_n = 1 rad/s, ζ = 1 (critically damped, no overshoot that would swing the target out of
  /// view). The integral removes the steady lag behind θ_D, which turns at ≈ v/d̂_T ≈ 0.16 rad/s while
  /// orbiting (P only would lag 0.08 rad and settle the orbit ≈ 3 % wide); kd = 0.1 s, filtered,
  /// damps the 20 Hz sampling. The yaw loop is ≈ 4× faster than the radial loop, so the closed-loop
  /// metrics hardly change between (1.5, 0.5) and (3, 2.25): the tracking error stays < 1°.
  /// output_limit is replaced by max_omega_rad_s. (SFU: (1, 3, 2) in a per-update difference form
  /// whose "I" term is really a second difference, for their robot and rate: not transferable.)
  PidGains yaw_pid{.kp = 2.0, .ki = 1.0, .kd = 0.1, .integral_limit = 0.6, .output_limit = 1.0,
                   .derivative_time_constant_s = 0.1, .max_dt_s = 0.5, .angular = true};
  /// Speed smoothing: dv/dt = PID(v_desired − v); P only: a first-order lag with τ = 1/kp = 0.5 s.
  /// output_limit is replaced by max_accel_mps2. (SFU: (0.5, 0.25, 0.25) per update.)
  PidGains speed_pid{.kp = 2.0, .ki = 0.0, .kd = 0.0, .integral_limit = 0.0, .output_limit = 0.5,
                     .derivative_time_constant_s = 0.0, .max_dt_s = 0.5, .angular = false};

  /// Throws InvalidArgument listing every broken rule ("orbit_controller.desired_ratio = 1.4: ...").
  void validate() const;
  /// d̂_T for target height `height_m` (eq. 3).
  double desired_distance_m(double height_m) const;
};

/// Why the controller is in its mode.
enum class OrbitReason : std::uint8_t {
  kOrbiting,            ///< target tracked, inputs fresh
  kTargetLost,          ///< RECOVERING toward the last known position
  kNoOwnPose,           ///< STOPPED: no own pose received
  kOwnPoseNotFinite,    ///< STOPPED: own pose has NaN/inf
  kOwnPoseStale,        ///< STOPPED: own pose older than pose_deadline_s
  kOwnPoseFromFuture,   ///< STOPPED: own pose stamped ahead of now
  kNoTarget,            ///< STOPPED: no target estimate received
  kTargetNeverSeen,     ///< STOPPED: the estimator has not seen the target yet
  kTargetNotFinite,     ///< STOPPED: target position NaN/inf
  kTargetStale,         ///< STOPPED: target estimate older than target_deadline_s
  kTargetFromFuture,    ///< STOPPED: target estimate stamped ahead of now
  kTargetSearch,        ///< RECOVERING: turning in place toward where the target should be (search_timeout_s)
};
/// "orbiting", "target_lost", "no_own_pose", ...
const char* to_string(OrbitReason r);

/// The neighbour part of the diagnostics (NaN / empty when none is used).
struct NeighbourDiagnostics {
  std::string name;                ///< neighbour used ("" if none)
  std::string note;                ///< why none is used, or "a priori" / "closest"
  double distance_m = kNaN;        ///< d_N, robot centre to robot centre
  double bearing_rad = kNaN;       ///< bearing from our heading, (−π, π], CCW positive
  bool ahead = false;              ///< |bearing| < 90°
  double desired_distance_m = kNaN;///< d̂_N (eq. 4)
  double angle_about_target_rad = kNaN;  ///< angle robot–target–neighbour (θ_N, seed 000 §IV-C)
  double angle_error_rad = kNaN;         ///< θ_N − θ̂_N ("neighbour error", seed 000 Fig. 9)
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
};

/// The team part of the diagnostics: who is out and what is kept off.
struct TeamDiagnostics {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::string> dropped;    ///< neighbours out of the team now, by name
  std::vector<std::string> obstacles;  ///< robots kept off (their last known positions)
  std::string note;                    ///< why each is dropped ("r3: silent for 1.05 s")
  std::string shifted_by;              ///< obstacle that raised d̂_T ("" none)
  double orbit_shift_m = 0.0;          ///< d̂_T raised by this for the obstacle
  std::string limited_by;              ///< robot in the path that limits the speed ("" none)
  double speed_limit_mps = std::numeric_limits<double>::infinity();  ///< from the path check
  /// Backing up (OrbitOptions::backup_speed_mps): the obstacle it backs away from, or the
  /// neighbour ahead it backs up with; "" when driving forward.
  std::string backing_from;
  bool backing_with_neighbour = false;  ///< backing_from is a neighbour backing up, not an obstacle
  bool pass_pace = false;               ///< Table I's nominal speed is pass_speed_mps this step
};

/// Everything step() computed (NaN where not computed, e.g. when STOPPED early).
struct OrbitDiagnostics {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double dt_s = kNaN;                        ///< time since the previous step (NaN on the first)
  Eigen::Vector2d target_world_m = Eigen::Vector2d::Constant(kNaN);  ///< target position used
  double theta_target_rad = kNaN;            ///< θ_T
  double theta_orbit_rad = kNaN;             ///< θ_O
  double theta_desired_unclamped_rad = kNaN; ///< θ_D from eq. 1, before the FOV clamp
  double theta_desired_rad = kNaN;           ///< θ_D after the clamp
  FovClamp clamp = FovClamp::kNone;
  double rho = kNaN;                         ///< eq. 2
  double distance_planar_m = kNaN;           ///< camera to target on the floor plane
  double distance_optical_m = kNaN;          ///< d_T used in eq. 2 (depth along the optical axis)
  bool depth_fallback = false;               ///< target behind the image plane: d_T = planar distance
  double desired_distance_m = kNaN;          ///< d̂_T (eq. 3)
  double target_height_used_m = kNaN;        ///< H_T used
  bool height_from_estimate = false;         ///< H_T came from the estimate
  double predicted_ratio = kNaN;             ///< f·H_T/(d_T·image height): the image-height ratio
  double yaw_error_rad = kNaN;               ///< wrap(θ_D − yaw)
  double target_bearing_in_camera_rad = kNaN;///< target angle off the optical axis (+ = image left)
  double speed_desired_mps = kNaN;           ///< before smoothing
  TableIRule rule = TableIRule::kNoNeighbour;
  NeighbourDiagnostics neighbour;
  TeamDiagnostics team;
  PidOutput yaw_pid;
  PidOutput speed_pid;
};

/// One velocity command with its reasons.
struct OrbitCommand {
  double v_mps = 0.0;        ///< forward speed command
  double omega_rad_s = 0.0;  ///< yaw rate command, CCW positive
  OrbitMode mode = OrbitMode::kStopped;
  OrbitReason reason = OrbitReason::kNoOwnPose;
  std::string detail;        ///< human-readable reason with the numbers
  OrbitDiagnostics diag;
};

/// Stateful orbit controller of one robot (seed 000 eqs. 1–4, Table I). Not thread-safe.
class OrbitController {
 public:
  /// Validates the options (throws InvalidArgument).
  explicit OrbitController(OrbitOptions options = {});

  /// One control step at time `now` (the same clock as the input stamps).
  OrbitCommand step(const OrbitInputs& inputs, Time now);
  /// Forgets the PIDs, the commanded speed, the chosen neighbour and what it knew of its team.
  void reset();
  const OrbitOptions& options() const { return options_; }
  /// True when `name` is out of the team as of the last step (OrbitOptions::neighbour_timeout_s).
  bool dropped(const std::string& name) const { return dropped_.count(name) > 0; }

 private:
  /// What the controller remembers of one neighbour's states.
  struct Member {
    Time last_stamp;                    ///< the newest state's stamp
    bool moved = false;                 ///< it has been ORBITING or RECOVERING
    std::optional<Time> stopped_since;  ///< first STOPPED state after it moved
  };

  OrbitCommand stop(OrbitReason reason, std::string detail, OrbitDiagnostics diag);
  /// The search (OrbitOptions::search_timeout_s): turn in place toward the predicted position.
  OrbitCommand search(const geometry::Pose2D& own, Time now, double dt_s, std::optional<Time> searching_since,
                      OrbitDiagnostics diag);
  void update_team(const OrbitInputs& inputs, Time now, TeamDiagnostics& team);
  void choose_neighbour(const OrbitInputs& inputs, const geometry::Pose2D& own, Time now,
                        OrbitDiagnostics& diag);
  bool pose_fresh(const StampedPose2D& sp, Time now) const;
  /// Backing up (OrbitOptions::backup_speed_mps): away from the obstacle `ahead` is braked by when
  /// a pass outside cannot clear it, until it can; or with the Table I neighbour ahead when it
  /// says it backs up (leader_v_mps = its speed). Fills diag.team.backing_*.
  void update_backing(const OrbitInputs& inputs, const geometry::Pose2D& own, Time now, double half_width_rad,
                      bool recovering, const std::vector<Eigen::Vector2d>& obstacles_m, const PathLimit& ahead,
                      double& leader_v_mps, OrbitDiagnostics& diag);

  OrbitOptions options_;
  Pid yaw_pid_;
  Pid speed_pid_;
  std::optional<Time> previous_now_;
  double v_command_mps_ = 0.0;
  double omega_command_rad_s_ = 0.0;
  std::string current_neighbour_;
  std::map<std::string, Member> team_;
  std::set<std::string> dropped_;
  std::string backing_from_;  ///< obstacle this robot is backing away from ("" none)
  bool was_backing_ = false;  ///< the previous step backed up (away from an obstacle or with a neighbour)
  bool aligning_ = false;     ///< turning on the spot after a change of direction
  /// The last TRACKING estimate used (for the search after a restarted estimator).
  struct Tracked {
    Eigen::Vector2d position_m;
    Eigen::Vector2d velocity_mps;
    Time stamp;
  };
  std::optional<Tracked> last_tracked_;
  std::optional<Time> search_since_;         ///< the current search's first step
  Eigen::Vector2d search_point_m = Eigen::Vector2d::Zero();  ///< where it predicted the target then
};

}  // namespace encircle::orbit_controller
