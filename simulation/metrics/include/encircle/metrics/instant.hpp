#pragma once
/// @file
/// Per-instant run metrics (seed 000 §IV-C): yaw error, ratio error and neighbour error of every
/// robot, computed side by side from ground truth and from the system's own estimates (the green
/// and blue curves of seed 000 Figs. 7–8), plus the number of cameras that see the whole target
/// and the closest approaches (robot–robot, robot–target, robot–wall).
///
/// Conventions (all angles in rad, positions in the world frame, m):
/// - yaw error = wrap(bearing from the camera to the target centre − heading of the optical axis),
///   both measured in the floor plane: > 0 when the target is to the left of the optical axis
///   (the camera must turn CCW). The target centre is at half the target height; its height does
///   not enter the yaw error (robots are planar).
/// - ratio = target image height / image height (seed 000 Fig. 8); ratio error = ratio − desired.
///   Truth: geometry::target_image_height_px. Estimate: f·H / d_T with d_T the estimated depth of
///   the estimated target centre along the estimated optical axis (seed 000 eq. 3 inverted). A
///   target behind the camera has ratio 0.
/// - neighbour angle = angle subtended at the target centre by the robot and its neighbour (base
///   centres, floor plane), in [0, π]; neighbour error = angle − θ̂_N (seed 000 §III-B.3, eq. 4).
/// - NaN marks "not available" (no estimate yet, no neighbour, no room bounds).
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "encircle/core/angles.hpp"
#include "encircle/core/time.hpp"
#include "encircle/geometry/camera_model.hpp"
#include "encircle/geometry/camera_mount.hpp"
#include "encircle/geometry/pose.hpp"
#include "encircle/geometry/room.hpp"
#include "encircle/geometry/target.hpp"

namespace encircle::metrics {

/// Quiet NaN, the "not available" value of every metric.
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// State of the system's target estimate (values mirror encircle::msg TARGET_*).
enum class TargetTrack : std::uint8_t { kNeverSeen = 0, kTracking = 1, kLost = 2 };

/// The system's target estimate at an instant (rt/target/estimate).
struct TargetEstimate {
  Eigen::Vector3d p_target_in_world = Eigen::Vector3d::Zero();  ///< m, estimated target centre
  double height_m = 0.0;  ///< m, estimated physical height; <= 0 when unknown
  TargetTrack state = TargetTrack::kNeverSeen;
};

/// The errors an orbit controller reports it measured (its own view, plotted for comparison),
/// in this file's conventions. From orbit_controller::OrbitDiagnostics: yaw_error_rad =
/// target_bearing_in_camera_rad (NOT its yaw_error_rad, which is θ_D − heading), ratio_error =
/// predicted_ratio − desired ratio, neighbour_error_rad = neighbour.angle_error_rad.
struct ControllerDiagnostics {
  double yaw_error_rad = kNaN;        ///< target off the optical axis, + = left
  double ratio_error = kNaN;          ///< ratio − desired ratio
  double neighbour_error_rad = kNaN;  ///< θ_N − θ̂_N
};

/// One robot at an instant: ground truth and what the system believes.
struct RobotSnapshot {
  std::string name;             ///< robot name, [A-Za-z0-9_.-]+ ("r1")
  geometry::Pose2D base_truth;  ///< base pose in world (ground truth)
  std::optional<geometry::Pose2D>
      base_estimate;  ///< base pose as the robot believes it (rt/<r>/pose)
  std::optional<ControllerDiagnostics> controller;  ///< what its orbit controller reported
  /// False: the robot has dropped out of the team (issue 13; summary.hpp "dropouts"). It still
  /// counts in the closest approaches (it may be parked on the orbit: driving into it is a
  /// collision), but not as a camera seeing the target nor as anyone's neighbour, and its own
  /// orbit errors are NaN (not judged).
  bool in_team = true;
};

/// Everything the metrics need at one instant.
struct Snapshot {
  Time stamp;                                     ///< simulation time of the ground truth
  std::vector<RobotSnapshot> robots;              ///< at least one; names unique
  geometry::Pose2D target_truth;                  ///< target base centre on the floor
  std::optional<TargetEstimate> target_estimate;  ///< absent or kNeverSeen: no estimate yet
  double target_path_progress = 0.0;              ///< [0, 1] of the configured path
  bool target_path_completed = false;
};

/// How the metrics see the world; defaults reproduce seed 000 §IV-B.
struct MetricsOptions {
  geometry::CameraModel camera;  ///< every robot's camera
  geometry::CameraMount mount;   ///< every robot's camera mount
  geometry::TargetModel target;  ///< truth model; height_m is also the a priori H for the estimate
  double desired_ratio = 0.6;    ///< h_D / image height (seed 000 §IV-B)
  double desired_neighbour_angle_rad = deg_to_rad(30.0);  ///< θ̂_N (seed 000 §IV-B)
  /// A priori neighbour of each robot (robot -> neighbour), as in seed 000 §IV-B.
  std::map<std::string, std::string> neighbour_of;
  /// Robots without an a priori neighbour use the closest other robot by ground truth (for both
  /// the truth and the estimate errors, so the two curves compare the same pair).
  bool closest_neighbour_fallback = true;
  /// Estimate ratio uses the estimated target height when it is > 0 (else target.height_m).
  bool use_estimated_target_height = false;
  std::optional<geometry::Room> room;  ///< walls for the robot–wall distance; none: NaN
  /// Throws InvalidArgument naming every broken field.
  void validate() const;
  /// d̂_T, m (seed 000 eq. 3).
  double desired_target_distance_m() const {
    return geometry::desired_target_distance_m(camera, target.height_m, desired_ratio);
  }
};

/// Metrics of one robot at one instant (NaN: not available).
struct RobotMetrics {
  std::string name;
  std::string neighbour;  ///< name of the neighbour used; empty when none
  geometry::Pose2D base_truth;
  geometry::Pose2D base_estimate{kNaN, kNaN, kNaN};
  double position_error_m = kNaN;   ///< |estimated − true base position|, floor plane
  bool sees_whole_target = false;   ///< ground truth (geometry::sees_whole_target)
  double target_distance_m = kNaN;  ///< true base centre to true target centre, floor plane
  double wall_distance_m = kNaN;    ///< base centre to the closest wall; < 0 outside the room
  double yaw_error_rad = kNaN;
  double est_yaw_error_rad = kNaN;
  double ratio = kNaN;
  double est_ratio = kNaN;
  double ratio_error = kNaN;
  double est_ratio_error = kNaN;
  double neighbour_angle_rad = kNaN;
  double est_neighbour_angle_rad = kNaN;
  double neighbour_error_rad = kNaN;
  double est_neighbour_error_rad = kNaN;
  ControllerDiagnostics controller;  ///< as reported; NaN when not reported
};

/// Metrics of the whole team at one instant.
struct InstantMetrics {
  Time stamp;
  std::vector<RobotMetrics> robots;  ///< in the snapshot's order
  geometry::Pose2D target_truth;
  Eigen::Vector3d est_target_in_world{kNaN, kNaN, kNaN};  ///< m; NaN when no estimate
  TargetTrack est_target_state = TargetTrack::kNeverSeen;
  double target_position_error_m = kNaN;      ///< floor plane, estimate vs truth centre
  int cameras_seeing_target = 0;              ///< cameras that see the whole target (truth)
  double min_robot_robot_distance_m = kNaN;   ///< base centres; NaN with one robot
  double min_robot_target_distance_m = kNaN;  ///< base centre to target centre
  double min_robot_wall_distance_m = kNaN;    ///< NaN without room bounds
  double target_path_progress = 0.0;
  bool target_path_completed = false;
};

/// Yaw error of a camera towards a point, rad, floor plane (see the file comment).
/// NaN when the point is (horizontally) at the camera centre.
double yaw_error_rad(const Eigen::Isometry3d& T_world_camera, const Eigen::Vector3d& p_in_world);

/// Ratio f·H / d / image height for a target of height H whose centre lies at depth d along the
/// optical axis; 0 when the centre is behind the camera.
double ratio_from_depth(const geometry::CameraModel& camera,
                        const Eigen::Isometry3d& T_world_camera,
                        const Eigen::Vector3d& p_centre_in_world, double target_height_m);

/// Angle subtended at `centre` by points a and b (floor plane), rad in [0, π]; NaN if degenerate.
double subtended_angle_rad(const Eigen::Vector2d& centre, const Eigen::Vector2d& a,
                           const Eigen::Vector2d& b);

/// Computes every per-instant metric. Throws InvalidArgument on a malformed snapshot (no robot,
/// duplicate or unsafe names, non-finite poses, an a priori neighbour that is not in the team).
InstantMetrics compute_instant(const Snapshot& snapshot, const MetricsOptions& options);

}  // namespace encircle::metrics
