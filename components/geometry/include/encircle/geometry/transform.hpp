#pragma once
/// @file
/// A rigid transform from the [x, y, z, roll, pitch, yaw] list manifests use for mounting offsets
/// (a rig on the body carrying it, stereo_target's pose_offset, stereo_projector's rig_offset):
/// metres and radians, R = Rz(yaw)·Ry(pitch)·Rx(roll) (ROS's fixed-axis roll-pitch-yaw, as in
/// tf2's setRPY).
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <span>
#include <string>

#include "encircle/core/check.hpp"

namespace encircle::geometry {

/// T from [x, y, z, roll, pitch, yaw]; an empty list is the identity. Any other length throws
/// InvalidArgument naming `what` (the caller's option has already said so in its validate()).
inline Eigen::Isometry3d isometry_from_xyz_rpy(std::span<const double> v,
                                               const std::string& what = "offset") {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (v.empty()) return T;
  if (v.size() != 6)
    throw InvalidArgument(what + ": [x, y, z, roll, pitch, yaw] has 6 values, got " +
                          std::to_string(v.size()));
  T.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  T.linear() = (Eigen::AngleAxisd(v[5], Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(v[4], Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(v[3], Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  return T;
}

/// The inverse of isometry_from_xyz_rpy: [x, y, z, roll, pitch, yaw] of T (pitch in
/// [−π/2, π/2]; roll and yaw in (−π, π]), what a manifest's offset option takes.
inline std::array<double, 6> xyz_rpy_from_isometry(const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d R = T.linear();
  const Eigen::Vector3d t = T.translation();
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return {t.x(), t.y(), t.z(), roll, pitch, yaw};
}

}  // namespace encircle::geometry
