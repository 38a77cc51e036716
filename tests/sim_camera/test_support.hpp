#pragma once
/// Shared fixtures of the sim_camera tests: one scene per process (texture generation is the
/// expensive part), camera poses by look-at, and orbit poses of seed 000 §IV-B.
#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/core.hpp>

#include "encircle/geometry/pose.hpp"
#include "encircle/sim_camera/renderer.hpp"
#include "encircle/sim_camera/scene.hpp"

namespace encircle::sim_camera::test {

/// Default scene, except that the markers are taken away at t = 100 s.
inline constexpr double kMarkerRemovalS = 100.0;
inline SceneOptions test_scene_options() {
  SceneOptions o;
  for (auto& m : o.markers) m.removed_at = Time::from_seconds(kMarkerRemovalS);
  return o;
}
inline const Scene& test_scene() {
  static const Scene scene(test_scene_options());
  return scene;
}

/// Default renderer options without sensor noise, grey output: the image is the texture.
inline RendererOptions clean_options(bool colour = false) {
  RendererOptions o;
  o.noise_sigma_dn = 0.0;
  o.colour = colour;
  return o;
}

/// Optical frame (z forward, x right, y down) at `eye` looking at `at`, image "up" towards +z.
inline Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& at) {
  const Eigen::Vector3d z = (at - eye).normalized();
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  if (std::abs(z.dot(up)) > 0.999) up = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d x = z.cross(up).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

/// Base pose of a robot on a circle of `radius` around `target` at polar angle `angle_rad`,
/// heading so that its side camera (90° CCW) looks at the target.
inline geometry::Pose2D orbit_robot(const geometry::Pose2D& target, double radius,
                                    double angle_rad) {
  return {target.x_m + radius * std::cos(angle_rad), target.y_m + radius * std::sin(angle_rad),
          angle_rad + kPi / 2};
}

/// Grey version of a rendered image.
cv::Mat to_grey(const cv::Mat& image);

/// Bilinear sample of a CV_8UC1 image at (x, y), replicating the border (OpenCV pixel centres).
double bilinear(const cv::Mat& img, double x, double y);

}  // namespace encircle::sim_camera::test
