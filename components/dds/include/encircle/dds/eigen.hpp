#pragma once
/// @file
/// Conversions between geometry_msgs and Eigen, for component edges.
#include <Eigen/Geometry>

#include "encircle/dds/msg.hpp"

namespace encircle::dds {

inline Eigen::Vector3d to_eigen(const ros_msg::Point& p) { return {p.x, p.y, p.z}; }
inline Eigen::Vector3d to_eigen(const ros_msg::Vector3& v) { return {v.x, v.y, v.z}; }
inline Eigen::Quaterniond to_eigen(const ros_msg::Quaternion& q) { return {q.w, q.x, q.y, q.z}; }
/// Pose -> T_frame_body.
inline Eigen::Isometry3d to_eigen(const ros_msg::Pose& p) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = to_eigen(p.orientation).normalized().toRotationMatrix();
  T.translation() = to_eigen(p.position);
  return T;
}

inline ros_msg::Point to_point(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
inline ros_msg::Vector3 to_vector3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
inline ros_msg::Quaternion to_quaternion(const Eigen::Quaterniond& q) {
  return {q.x(), q.y(), q.z(), q.w()};
}
inline ros_msg::Pose to_pose(const Eigen::Isometry3d& T) {
  return {to_point(T.translation()), to_quaternion(Eigen::Quaterniond(T.linear()))};
}

/// Yaw (rad, about +z) of a pose's orientation.
inline double yaw_of(const ros_msg::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}
/// Planar pose (x, y, yaw) -> Pose with z = 0.
inline ros_msg::Pose planar_pose(double x_m, double y_m, double yaw_rad) {
  return {{x_m, y_m, 0.0}, {0.0, 0.0, std::sin(0.5 * yaw_rad), std::cos(0.5 * yaw_rad)}};
}

}  // namespace encircle::dds
