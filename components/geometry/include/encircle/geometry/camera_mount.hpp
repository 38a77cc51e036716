#pragma once
/// @file
/// Where a camera sits on a ground robot, and the camera's optical frame in world for a robot
/// pose (frames: README.md of components/geometry).
#include <Eigen/Geometry>
#include <cmath>

#include "encircle/core/angles.hpp"
#include "encircle/geometry/pose.hpp"

namespace encircle::geometry {

/// Where the camera sits on the robot. yaw_offset = +π/2: looking to the robot's left (seed 000
/// §III).
struct CameraMount {
  double yaw_offset_rad = kPi / 2.0;  ///< optical axis heading relative to the robot heading, CCW
  double height_m = 0.45;             ///< optical centre above the floor
  double forward_m = 0.0;             ///< optical centre ahead of the base centre
  double left_m = 0.0;                ///< optical centre left of the base centre
  double pitch_up_rad = 0.0;          ///< optical axis tilted up from horizontal
};

/// The camera's optical frame in world for a robot at `base` (T_world_camera: camera -> world).
inline Eigen::Isometry3d camera_pose_in_world(const Pose2D& base, const CameraMount& mount) {
  const double c = std::cos(base.yaw_rad), s = std::sin(base.yaw_rad);
  const Eigen::Vector3d centre(base.x_m + c * mount.forward_m - s * mount.left_m,
                               base.y_m + s * mount.forward_m + c * mount.left_m, mount.height_m);
  const double look = base.yaw_rad + mount.yaw_offset_rad;
  // Axes of the optical frame expressed in world.
  const Eigen::Vector3d fwd_flat(std::cos(look), std::sin(look), 0.0);
  const Eigen::Vector3d z_axis = (std::cos(mount.pitch_up_rad) * fwd_flat +
                                  std::sin(mount.pitch_up_rad) * Eigen::Vector3d::UnitZ());
  const Eigen::Vector3d x_axis(std::sin(look), -std::cos(look), 0.0);  // image right
  const Eigen::Vector3d y_axis = z_axis.cross(x_axis);                 // image down
  Eigen::Matrix3d R;
  R.col(0) = x_axis;
  R.col(1) = y_axis;
  R.col(2) = z_axis;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = centre;
  return T;
}

/// The mount as a fixed transform: the camera's optical frame in the robot's base frame
/// (T_base_camera = camera_pose_in_world at the origin pose).
inline Eigen::Isometry3d camera_pose_in_base(const CameraMount& mount) {
  return camera_pose_in_world(Pose2D{}, mount);
}

}  // namespace encircle::geometry
