#pragma once
/// @file
/// A rigid transform from the [x, y, z, roll, pitch, yaw] list manifests use for mounting offsets
/// (a rig on the body carrying it, stereo_target's pose_offset, stereo_projector's rig_offset):
/// metres and radians, R = Rz(yaw)·Ry(pitch)·Rx(roll) (ROS's fixed-axis roll-pitch-yaw, as in
/// tf2's setRPY).
#include <Eigen/Geometry>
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

}  // namespace encircle::geometry
