#pragma once
/// @file
/// A deterministic synthetic run for the metrics tests: a target driving seed 000's 3 m × 1 m
/// rectangle at 0.06 m/s and robots converging onto the desired orbit with the desired neighbour
/// spacing, plus estimates with noise and a growing scale error (the drift of seed 000 Fig. 8).
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "encircle/metrics/instant.hpp"

namespace encircle::metrics::testing {

struct SyntheticRunOptions {
  int num_robots = 3;
  double dt_s = 0.5;
  int num_samples = 300;              ///< 150 s: the 133 s rectangle is completed
  double scale_drift_per_s = 0.0015;  ///< estimated positions scale by 1 + this·t about the origin
  unsigned seed = 7;
};

/// Target base pose on the rectangle (0,0) → (3,0) → (3,1) → (0,1) → (0,0) at 0.06 m/s.
inline geometry::Pose2D rectangle_target(double t_s) {
  const double kSpeed = 0.06, kPerimeter = 8.0;
  double s = std::min(kSpeed * t_s, kPerimeter);
  if (s < 3.0) return {s, 0.0, 0.0};
  if (s < 4.0) return {3.0, s - 3.0, kPi / 2};
  if (s < 7.0) return {3.0 - (s - 4.0), 1.0, kPi};
  return {0.0, 1.0 - (s - 7.0), -kPi / 2};
}

inline std::vector<Snapshot> synthetic_run(const SyntheticRunOptions& o, const MetricsOptions& m) {
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double d_hat = m.desired_target_distance_m();
  std::vector<Snapshot> out;
  for (int i = 0; i < o.num_samples; ++i) {
    const double t = i * o.dt_s;
    Snapshot s;
    s.stamp = Time::from_seconds(t);
    s.target_truth = rectangle_target(t);
    s.target_path_progress = std::min(1.0, 0.06 * t / 8.0);
    s.target_path_completed = 0.06 * t >= 8.0;
    const double scale = 1.0 + o.scale_drift_per_s * t;
    if (t >= 2.0) {
      TargetEstimate e;
      e.p_target_in_world = Eigen::Vector3d(scale * s.target_truth.x_m + 0.04 * noise(rng),
                                            scale * s.target_truth.y_m + 0.04 * noise(rng), 0.43);
      e.height_m = 0.86;
      e.state = TargetTrack::kTracking;
      s.target_estimate = e;
    }
    const double base_phase = -kPi / 2 + 0.08 * t;  // orbiting CCW
    const double spacing = deg_to_rad(30.0 + 25.0 * std::exp(-t / 10.0) + 3.0 * std::sin(0.15 * t));
    for (int k = 0; k < o.num_robots; ++k) {
      const double phi = base_phase + k * spacing;
      const double radius = d_hat * (1.0 + 0.7 * std::exp(-t / 6.0)) + 0.06 * std::sin(0.3 * t + k);
      const double yaw_off = deg_to_rad(50.0 * std::exp(-t / 4.0) + 4.0 * std::sin(0.7 * t + k));
      RobotSnapshot r;
      r.name = "r" + std::to_string(k + 1);
      r.base_truth = {s.target_truth.x_m + radius * std::cos(phi),
                      s.target_truth.y_m + radius * std::sin(phi),
                      wrap_angle(phi + kPi / 2 + yaw_off)};
      r.base_estimate =
          geometry::Pose2D{scale * r.base_truth.x_m + 0.02 * noise(rng),
                           scale * r.base_truth.y_m + 0.02 * noise(rng),
                           wrap_angle(r.base_truth.yaw_rad + deg_to_rad(1.0) * noise(rng))};
      s.robots.push_back(r);
    }
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace encircle::metrics::testing
