#pragma once
/// @file
/// The target (seed 000: a teddy bear on a robot) as an upright prism standing on the floor, and
/// what a camera sees of it: whole-target visibility, its height in the image (seed 000 Fig. 8)
/// and the distance that gives a desired image-height ratio (seed 000 eq. 3). Frames: README.md
/// of components/geometry. The image measures use the camera's ideal (undistorted) image.
#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "encircle/core/angles.hpp"
#include "encircle/geometry/camera_model.hpp"
#include "encircle/geometry/pose.hpp"

namespace encircle::geometry {

/// The target: an upright regular prism standing on the floor (teddy bear on a robot, 0.86 m).
struct TargetModel {
  double height_m = 0.86;
  double radius_m = 0.2;  ///< circumradius of the prism's cross-section
  int faces = 8;          ///< number of side faces (4 = a box)
};

/// Corners of the target prism (bottom ring then top ring) in world, for a target at `pose`.
inline std::vector<Eigen::Vector3d> target_corners(const Pose2D& pose, const TargetModel& m) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(2 * m.faces);
  for (int ring = 0; ring < 2; ++ring) {
    for (int i = 0; i < m.faces; ++i) {
      const double a = pose.yaw_rad + 2.0 * kPi * i / m.faces;
      out.emplace_back(pose.x_m + m.radius_m * std::cos(a), pose.y_m + m.radius_m * std::sin(a),
                       ring == 0 ? 0.0 : m.height_m);
    }
  }
  return out;
}

/// True when every corner of the target is in front of the camera and inside the (ideal) image.
inline bool sees_whole_target(const CameraModel& cam, const Eigen::Isometry3d& T_world_camera,
                              const Pose2D& target, const TargetModel& m) {
  const Eigen::Isometry3d T_camera_world = T_world_camera.inverse();
  for (const auto& p : target_corners(target, m)) {
    if (!cam.sees_ideal(T_camera_world * p)) return false;
  }
  return true;
}

/// Height of the target in the image, px: the projected length of its vertical axis segment
/// (bottom centre to top centre). This is the "target height in the camera view" of seed 000
/// Fig. 8; ratio = this / image height. Returns 0 when the axis is behind the camera.
inline double target_image_height_px(const CameraModel& cam,
                                     const Eigen::Isometry3d& T_world_camera, const Pose2D& target,
                                     const TargetModel& m) {
  const Eigen::Isometry3d T_camera_world = T_world_camera.inverse();
  const Eigen::Vector3d b = T_camera_world * Eigen::Vector3d(target.x_m, target.y_m, 0.0);
  const Eigen::Vector3d t = T_camera_world * Eigen::Vector3d(target.x_m, target.y_m, m.height_m);
  if (b.z() <= 1e-6 || t.z() <= 1e-6) return 0.0;
  return (cam.project_ideal(b) - cam.project_ideal(t)).norm();
}

/// Desired distance to the target from the desired image-height ratio: seed 000 eq. 3,
/// d̂_T = f·H_T / h_D with h_D = ratio · image height (f = fy).
inline double desired_target_distance_m(const CameraModel& cam, double target_height_m,
                                        double desired_ratio) {
  return cam.fy_px() * target_height_m / (desired_ratio * cam.height_px);
}

}  // namespace encircle::geometry
