#pragma once
/// @file
/// The simulated world of seed 000 §IV: N ground robots (unicycles with iRobot Create 1 limits),
/// each carrying one side-looking camera, a target driving a path, and the room's walls.
/// Advances in fixed steps of simulation time; knows nothing of DDS (the binding feeds it
/// `rt/<r>/cmd_vel` and publishes truth() on `rt/sim/ground_truth`).
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/geometry/camera_model.hpp"
#include "encircle/geometry/camera_mount.hpp"
#include "encircle/geometry/pose.hpp"
#include "encircle/geometry/room.hpp"
#include "encircle/geometry/target.hpp"
#include "encircle/world_sim/holonomic_body.hpp"
#include "encircle/world_sim/pan_joint.hpp"
#include "encircle/world_sim/target_path.hpp"
#include "encircle/world_sim/unicycle.hpp"

namespace encircle::world_sim {

/// Where the robots start. Default (seed 000 §IV-B, "after CoSLAM initialization, the target
/// started driving into view"): side by side on a line, d̂_N apart (eq. 4), d̂_T (eq. 3) from the
/// target's start, every camera aimed at it. With the default line heading 0 and the target
/// starting at the origin, the robots stand at y = −d̂_T ≈ −1.92 m facing about +x, their cameras
/// (90° CCW of the heading) looking at the origin.
struct PlacementOptions {
  /// One pose per robot, in robot order; when non-empty, used as given and the rest is ignored.
  std::vector<geometry::Pose2D> explicit_poses;
  /// Point the cameras look at; default: the target's start position.
  std::optional<Eigen::Vector2d> look_at;
  /// Desired target height / image height: sets d̂_T = f·H_T / (ratio·h_img) (seed 000 eq. 3).
  double desired_ratio = 0.6;
  /// Desired angle between neighbours on the orbit: sets d̂_N = 2·d̂_T·sin(θ_N/2) (seed 000 eq. 4).
  double neighbour_angle_rad = deg_to_rad(30.0);
  std::optional<double> standoff_m;  ///< override d̂_T: distance of the robot line from look_at
  std::optional<double> spacing_m;   ///< override d̂_N: distance between neighbours on the line
  double line_heading_rad = 0.0;     ///< direction of the robot line (robots stand to its right of look_at)
  /// true: each robot turns so its optical axis passes through look_at (all cameras see it);
  /// false: every robot faces line_heading_rad (outer cameras may miss look_at for N ≥ 3).
  bool aim_cameras = true;

  /// Throws encircle::InvalidArgument naming every broken rule (scope "world_sim.placement").
  void validate() const;
};

/// World options (SI units). Defaults reproduce the SFU experiment (design.md "Simulation defaults").
struct WorldOptions {
  std::vector<std::string> robot_names{"r1", "r2", "r3"};  ///< topic names `rt/<name>/...`
  UnicycleLimits limits;
  double step_s = 0.01;            ///< fixed integration step
  double command_timeout_s = 0.5;  ///< a command older than this is not executed: the robot stops
  double robot_radius_m = 0.17;    ///< body radius (Create 1: 0.34 m diameter), for wall contact
  bool walls_block_robots = true;  ///< true: a robot touching a wall is held at the wall
  geometry::Room room;
  geometry::CameraModel camera;  ///< every robot's camera
  geometry::CameraMount mount;   ///< every robot's camera mount
  geometry::TargetModel target_model;
  TargetPathOptions target;
  PlacementOptions placement;
  Time start_time{0};  ///< simulation time of the first state
  /// Robots (of robot_names) that are holonomic camera bodies (seed 001 §11) taking pose commands
  /// (set_pose_command) instead of unicycles taking velocities.
  std::vector<std::string> holonomic_robots;
  HolonomicLimits holonomic;
  /// Robots (of robot_names) whose camera sits on a pan joint (seed 001 §12): the camera looks
  /// mount.yaw_offset_rad + the pan angle from the heading.
  std::vector<std::string> pan_robots;
  PanJointLimits pan;

  /// Throws encircle::InvalidArgument naming every broken rule (scope "world_sim").
  void validate() const;
};

/// What became of a command handed to set_command().
enum class CommandStatus {
  kAccepted,         ///< stored; executed (saturated to the limits) while fresh
  kSaturated,        ///< stored, but beyond the limits: executed clipped
  kRejectedNonFinite,///< NaN or infinite v or ω: rejected, the robot decelerates to a stop
  kOutOfOrder,       ///< stamped before the command in force: ignored
};

/// One robot in the ground-truth snapshot.
struct RobotTruth {
  std::string name;
  geometry::Pose2D pose;  ///< base in world (z = 0 plane)
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();  ///< optical frame → world
  geometry::Twist2D velocity;           ///< body frame: the wheel velocity being driven
  bool command_fresh = false;           ///< a fresh command is being executed (else: stopping)
  double wall_clearance_m = 0.0;        ///< body edge to the nearest wall (≤ 0: touching)
  double distance_to_target_m = 0.0;   ///< base centre to target axis, floor plane
  double nearest_robot_distance_m = 0.0;///< base centre to the nearest other robot (inf if alone)
  bool sees_whole_target = false;       ///< geometry::sees_whole_target for this camera
  double target_image_height_px = 0.0;  ///< geometry::target_image_height_px (seed 000 Fig. 8)
  bool holonomic = false;               ///< a holonomic body (pose commands)
  double lift_m = 0.0;                  ///< holonomic body: height above its nominal one
  bool has_pan = false;                 ///< the camera sits on a pan joint
  double pan_rad = 0.0;                 ///< pan angle (CCW, 0 = the mount's direction)
  double pan_target_rad = 0.0;          ///< commanded pan angle
  double pan_rate_rad_s = 0.0;
  bool pan_moving = false;
};

/// The target in the ground-truth snapshot.
struct TargetTruth {
  geometry::Pose2D pose;                   ///< base centre on the floor, yaw = direction of travel
  Eigen::Vector2d velocity_mps{0.0, 0.0};  ///< world frame
  double path_progress = 0.0;              ///< [0, 1]
  bool path_completed = false;
  bool moving = false;
};

/// Everything true about the world at one instant (rt/sim/ground_truth), plus the static
/// description (room, camera, target model) so consumers agree on the geometry.
struct GroundTruth {
  Time stamp;
  std::vector<RobotTruth> robots;  ///< in WorldOptions::robot_names order
  TargetTruth target;
  geometry::TargetModel target_model;  ///< height and radius of the target
  geometry::Room room;
  geometry::CameraModel camera;
  geometry::CameraMount mount;
  int num_cameras_seeing_whole_target = 0;  ///< must never drop below 2 (design.md metrics)
};

/// Per-robot counters since the world started.
struct RobotCounters {
  std::uint64_t commands_accepted = 0;   ///< including saturated ones
  std::uint64_t commands_saturated = 0;
  std::uint64_t commands_rejected_nonfinite = 0;
  std::uint64_t commands_out_of_order = 0;
  std::uint64_t stale_steps = 0;         ///< steps without a fresh command (stopping or stopped)
  std::uint64_t wall_contact_steps = 0;  ///< steps that ended touching a wall
  double min_wall_clearance_m = 0.0;     ///< smallest wall_clearance_m seen
  std::uint64_t pose_commands_accepted = 0;  ///< holonomic bodies
  std::uint64_t pose_commands_refused = 0;   ///< not finite, or a lift beyond the limits
  std::uint64_t pan_commands_accepted = 0;
  std::uint64_t pan_commands_refused = 0;    ///< not finite, or beyond the angle limits
};

/// World counters since start.
struct WorldDiagnostics {
  std::uint64_t steps = 0;
  std::vector<RobotCounters> robots;  ///< in robot order
};

/// The world. Not thread-safe: one owner calls set_command() and step_to().
class World {
 public:
  /// Validates the options (throws encircle::InvalidArgument) and places robots and target.
  explicit World(WorldOptions options);

  /// Hands robot `robot` a velocity command stamped `stamp` — when it was received, on the
  /// simulator's own clock (the binding passes the receive time, never the writer's source stamp,
  /// so a writer's clock offset cannot extend or deny a command's life). Executed from the
  /// next step on while now − stamp ≤ command_timeout_s; a stale or rejected command makes the
  /// robot decelerate (within the acceleration limits) to a stop. Throws encircle::InvalidArgument
  /// for an unknown robot name (a wiring error, not data).
  CommandStatus set_command(std::string_view robot, double v_mps, double omega_rad_s, Time stamp);

  /// Hands a holonomic body its next pose: floor position, lift and heading of the body (the
  /// camera follows through the mount). Throws encircle::InvalidArgument for an unknown robot or
  /// one that is not holonomic (wiring errors); refuses non-finite poses and lifts beyond the
  /// limits (counted), keeping the previous goal.
  PoseCommandStatus set_pose_command(std::string_view robot, double x_m, double y_m, double lift_m,
                                     double yaw_rad);
  /// Hands a robot's pan joint its target angle (rad) and speed limit (rad/s, 0: the joint's).
  /// Throws encircle::InvalidArgument for an unknown robot or one without a pan joint; refuses
  /// (counted) non-finite angles and angles beyond the limits, keeping the previous target.
  PanCommandStatus set_pan_command(std::string_view robot, double angle_rad, double max_speed_rad_s = 0.0);

  /// Advances in fixed steps of step_s while now() + step_s ≤ t; returns the number of steps.
  /// now() therefore stays on the step grid (start_time + k·step_s); t < now() does nothing.
  int step_to(Time t);
  /// Advances exactly one step.
  void step();

  /// Current simulation time.
  Time now() const { return now_; }
  /// Snapshot of the world at now().
  GroundTruth truth() const;
  /// Counters since start.
  const WorldDiagnostics& diagnostics() const { return diagnostics_; }
  const WorldOptions& options() const { return options_; }
  const TargetPath& target_path() const { return path_; }
  /// Index of a robot by name, or -1.
  int robot_index(std::string_view name) const;

 private:
  struct Robot {
    geometry::Pose2D pose;
    geometry::Twist2D velocity;
    geometry::Twist2D command;               // already saturated
    std::optional<Time> command_stamp;       // none: never commanded, or rejected
    std::optional<Time> last_command_stamp;  // newest stamp handed in (ordering)
    bool command_fresh = false;
    std::optional<HolonomicBody> body;       // holonomic bodies only
    std::optional<PanJoint> pan;             // robots with a pan joint only
  };
  Robot& robot_named(std::string_view name, const char* what);
  WorldOptions options_;
  TargetPath path_;
  Duration step_;
  Time now_;
  std::vector<Robot> robots_;
  WorldDiagnostics diagnostics_;
};

/// Initial robot poses for these options (PlacementOptions), given where the target starts.
/// Throws encircle::InvalidArgument when a robot would start outside the room or in a wall.
std::vector<geometry::Pose2D> initial_robot_poses(const WorldOptions& options,
                                                  const geometry::Pose2D& target_start);

}  // namespace encircle::world_sim
