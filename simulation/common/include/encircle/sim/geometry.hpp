#pragma once
/// @file
/// Shared world geometry of the simulation (seed 000 §IV defaults): ground robots as planar poses,
/// a side-looking pinhole camera mounted 90° counter-clockwise from the heading, and the target as
/// an upright prism. world: x, y on the floor, z up (m). Camera optical frame: z forward, x right,
/// y down (OpenCV convention).
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "encircle/core/angles.hpp"

namespace encircle::sim {

/// Planar pose of a ground robot or the target in world: position (m) and heading (rad, CCW from +x).
struct Pose2D {
  double x_m = 0.0;
  double y_m = 0.0;
  double yaw_rad = 0.0;
};

/// Pinhole camera (no distortion). Defaults: 640×480, fx = fy = 643 px (seed 000 §IV, SFU code).
struct PinholeCamera {
  int width_px = 640;
  int height_px = 480;
  double fx_px = 643.0;
  double fy_px = 643.0;
  double cx_px = 319.5;
  double cy_px = 239.5;

  /// Full horizontal field of view, rad (2·atan(w / 2fx) ≈ 52.9° by default).
  double horizontal_fov_rad() const { return 2.0 * std::atan(0.5 * width_px / fx_px); }
  double vertical_fov_rad() const { return 2.0 * std::atan(0.5 * height_px / fy_px); }

  /// Projects a point in the optical frame; valid only for p.z() > 0.
  Eigen::Vector2d project(const Eigen::Vector3d& p_cam) const {
    return {fx_px * p_cam.x() / p_cam.z() + cx_px, fy_px * p_cam.y() / p_cam.z() + cy_px};
  }
  /// True when the point is in front of the camera and projects inside the image.
  bool sees(const Eigen::Vector3d& p_cam, double margin_px = 0.0) const {
    if (p_cam.z() <= 1e-6) return false;
    const Eigen::Vector2d uv = project(p_cam);
    return uv.x() >= -0.5 + margin_px && uv.x() <= width_px - 0.5 - margin_px &&
           uv.y() >= -0.5 + margin_px && uv.y() <= height_px - 0.5 - margin_px;
  }
};

/// Where the camera sits on the robot. yaw_offset = +π/2: looking to the robot's left (seed 000 §III).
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
  const Eigen::Vector3d z_axis =
      (std::cos(mount.pitch_up_rad) * fwd_flat + std::sin(mount.pitch_up_rad) * Eigen::Vector3d::UnitZ());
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

/// True when every corner of the target is in front of the camera and inside the image.
inline bool sees_whole_target(const PinholeCamera& cam, const Eigen::Isometry3d& T_world_camera,
                              const Pose2D& target, const TargetModel& m) {
  const Eigen::Isometry3d T_camera_world = T_world_camera.inverse();
  for (const auto& p : target_corners(target, m)) {
    if (!cam.sees(T_camera_world * p)) return false;
  }
  return true;
}

/// Height of the target in the image, px: the projected length of its vertical axis segment
/// (bottom centre to top centre). This is the "target height in the camera view" of seed 000
/// Fig. 8; ratio = this / image height. Returns 0 when the axis is behind the camera.
inline double target_image_height_px(const PinholeCamera& cam, const Eigen::Isometry3d& T_world_camera,
                                     const Pose2D& target, const TargetModel& m) {
  const Eigen::Isometry3d T_camera_world = T_world_camera.inverse();
  const Eigen::Vector3d b = T_camera_world * Eigen::Vector3d(target.x_m, target.y_m, 0.0);
  const Eigen::Vector3d t = T_camera_world * Eigen::Vector3d(target.x_m, target.y_m, m.height_m);
  if (b.z() <= 1e-6 || t.z() <= 1e-6) return 0.0;
  return (cam.project(b) - cam.project(t)).norm();
}

/// The room: an axis-aligned box of walls (the renderer draws them as textured planes) on the
/// floor z = 0. Defaults: 10 m × 8 m around the seed 000 §IV-B rectangle (0,0)–(3,1), 2.5 m walls.
struct Room {
  double x_min_m = -3.5;
  double x_max_m = 6.5;
  double y_min_m = -3.5;
  double y_max_m = 4.5;
  double wall_height_m = 2.5;

  /// Signed distance from a floor point to the nearest wall, m: positive inside, negative outside.
  double distance_to_walls_m(double x_m, double y_m) const {
    return std::min(std::min(x_m - x_min_m, x_max_m - x_m), std::min(y_m - y_min_m, y_max_m - y_m));
  }
  /// True when the floor point is inside the room (on a wall counts as inside).
  bool contains(double x_m, double y_m) const { return distance_to_walls_m(x_m, y_m) >= 0.0; }
};

/// Desired distance to the target from the desired image-height ratio: seed 000 eq. 3,
/// d̂_T = f·H_T / h_D with h_D = ratio · image height.
inline double desired_target_distance_m(const PinholeCamera& cam, double target_height_m,
                                        double desired_ratio) {
  return cam.fy_px * target_height_m / (desired_ratio * cam.height_px);
}

/// An AR tag (ArUco marker) standing in the world: the world description shared by the renderer
/// (which draws it) and CoSLAM (which registers its map to the world with it, seed 000 §III-A.1).
struct ArTag {
  int id = 0;                     ///< id in DICT_4X4_50
  double x_m = 0.0;               ///< centre of the black square, world
  double y_m = 0.0;
  double centre_height_m = 0.45;  ///< above the floor
  double yaw_rad = -kPi / 2.0;    ///< direction the printed face looks (outward normal), CCW from +x
  double side_m = 0.2;            ///< side of the black square
};

/// The four corners of a tag's black square in world, in cv::aruco order (top-left, top-right,
/// bottom-right, bottom-left as seen from the front).
inline std::array<Eigen::Vector3d, 4> ar_tag_corners_in_world(const ArTag& t) {
  const Eigen::Vector3d c(t.x_m, t.y_m, t.centre_height_m);
  const Eigen::Vector3d right(-std::sin(t.yaw_rad), std::cos(t.yaw_rad), 0.0);  // seen from the front
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const double h = 0.5 * t.side_m;
  return {c - h * right + h * up, c + h * right + h * up, c + h * right - h * up, c - h * right - h * up};
}

/// The default tag layout (the simulated lab): ids 0..3, 0.2 m, facing −y (towards robots
/// starting around y ≈ −1.9 looking +y), inside the seed 000 §IV-B rectangle, at different
/// heights so that they are not coplanar.
inline std::vector<ArTag> default_ar_tags() {
  const auto make = [](int id, double x, double y, double h) {
    ArTag t;
    t.id = id;
    t.x_m = x;
    t.y_m = y;
    t.centre_height_m = h;
    return t;
  };
  return {make(0, 0.55, 0.50, 0.30), make(1, 0.95, 0.70, 0.65), make(2, 1.35, 0.50, 0.35), make(3, 0.95, 0.35, 0.14)};
}

/// Tags from manifest rows [id, x_m, y_m, centre_height_m, yaw_deg, side_m]; empty rows: defaults.
/// Throws std::invalid_argument naming the row when one is not 6 finite numbers.
inline std::vector<ArTag> ar_tags_from_rows(const std::vector<std::vector<double>>& rows) {
  if (rows.empty()) return default_ar_tags();
  std::vector<ArTag> out;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    bool ok = r.size() == 6;
    for (double v : r) ok = ok && std::isfinite(v);
    if (!ok || r[5] <= 0.0) {
      throw std::invalid_argument("tag row " + std::to_string(i) +
                                  ": expected [id, x_m, y_m, centre_height_m, yaw_deg, side_m > 0]");
    }
    out.push_back({static_cast<int>(r[0]), r[1], r[2], r[3], deg_to_rad(r[4]), r[5]});
  }
  return out;
}

}  // namespace encircle::sim
