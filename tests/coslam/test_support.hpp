#pragma once
// Shared helpers of the coslam tests: seeded random scenes (cameras looking at a point cloud).
#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "encircle/coslam/geometry.hpp"

namespace encircle::coslam::testing {

/// The seed 000 camera (640×480, f = 643 px, c = (319.5, 239.5)) for views: a View keeps a
/// pointer to its model, so tests point it here.
inline const geometry::CameraModel kCamera{};

/// T_camera_world of a camera at `centre` whose optical axis points at `target`, rolled by
/// `roll_rad` about that axis (world z up is the reference for "no roll").
inline Eigen::Isometry3d look_at(const Eigen::Vector3d& centre, const Eigen::Vector3d& target,
                                 double roll_rad = 0.0) {
  const Eigen::Vector3d z = (target - centre).normalized();
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  if (std::abs(z.dot(up)) > 0.99) up = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d x = z.cross(up).normalized();  // image right (y = z × x points down)
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R_wc;
  R_wc.col(0) = x;
  R_wc.col(1) = y;
  R_wc.col(2) = z;
  R_wc = R_wc * Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Isometry3d T_wc = Eigen::Isometry3d::Identity();
  T_wc.linear() = R_wc;
  T_wc.translation() = centre;
  return T_wc.inverse();
}

/// A uniformly random unit vector.
inline Eigen::Vector3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v(n(rng), n(rng), n(rng));
  return v.normalized();
}

/// A random rotation (uniform axis, angle uniform in [0, max_angle]).
inline Eigen::Matrix3d random_rotation(std::mt19937_64& rng, double max_angle_rad = 3.14159) {
  std::uniform_real_distribution<double> a(0.0, max_angle_rad);
  return Eigen::AngleAxisd(a(rng), random_unit(rng)).toRotationMatrix();
}

/// A camera 3–6 m from the origin looking at a random point within 0.3 m of it.
inline Eigen::Isometry3d random_camera(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> r(3.0, 6.0), j(-0.3, 0.3), roll(-0.5, 0.5);
  const Eigen::Vector3d c = r(rng) * random_unit(rng);
  return look_at(c, Eigen::Vector3d(j(rng), j(rng), j(rng)), roll(rng));
}

/// A point uniform in the cube [-h, h]³.
inline Eigen::Vector3d random_point(std::mt19937_64& rng, double h = 1.0) {
  std::uniform_real_distribution<double> u(-h, h);
  return {u(rng), u(rng), u(rng)};
}

}  // namespace encircle::coslam::testing
