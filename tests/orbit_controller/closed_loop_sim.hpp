#pragma once
// A small closed-loop kinematic simulation for the orbit controller tests: unicycle robots
// integrated exactly at physics_hz, controllers stepped at control_hz with a zero-order hold,
// a target moving along a path, and the seed 000 metrics measured with the shared simulation
// geometry (components/geometry): the target's image-height ratio, whole-target visibility,
// robot–robot and robot–target distances, neighbour angle error.
#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "encircle/core/angles.hpp"
#include "encircle/geometry/camera_model.hpp"
#include "encircle/geometry/camera_mount.hpp"
#include "encircle/geometry/pose.hpp"
#include "encircle/geometry/target.hpp"
#include "encircle/orbit_controller/orbit_controller.hpp"
#include "encircle/target_estimator/target_estimator.hpp"

namespace encircle::orbit_controller::testing {

/// Target position (floor, m) at time t (s).
using TargetPath = std::function<Eigen::Vector2d(double t_s)>;

/// seed 000 §IV-B: a 3 m × 1 m rectangle from (0, 0) counter-clockwise at speed_mps.
inline TargetPath rectangle_path(double speed_mps = 0.06, double length_m = 3.0, double width_m = 1.0) {
  return [=](double t) {
    const double perimeter = 2.0 * (length_m + width_m);
    double s = std::fmod(speed_mps * t, perimeter);
    if (s < length_m) return Eigen::Vector2d(s, 0.0);
    s -= length_m;
    if (s < width_m) return Eigen::Vector2d(length_m, s);
    s -= width_m;
    if (s < length_m) return Eigen::Vector2d(length_m - s, width_m);
    s -= length_m;
    return Eigen::Vector2d(0.0, width_m - s);
  };
}

/// A figure eight over the same 3 m × 1.5 m area: x = 1.5 + 1.5 sin ωt, y = 0.5 + 0.75 sin 2ωt,
/// period_s per loop (140 s: mean speed ≈ 0.06 m/s, peak ≈ 0.095 m/s).
inline TargetPath figure_eight_path(double period_s = 140.0) {
  return [=](double t) {
    const double w = 2.0 * kPi / period_s;
    return Eigen::Vector2d(1.5 + 1.5 * std::sin(w * t), 0.5 + 0.75 * std::sin(2.0 * w * t));
  };
}

/// Optional target estimator in the loop: instead of the true target position the controllers get
/// the TargetEstimator's output, fed at rate_hz with CoSLAM-like dynamic points: points on the
/// target's side surface that face a camera and project into its image (so they lie on the
/// visible side: their median sits ≈ r·2/π toward the cameras), with noise, plus outliers.
struct EstimatorInLoop {
  bool enabled = false;
  double rate_hz = 10.0;
  int points_per_camera = 30;
  double noise_m = 0.02;
  double outlier_fraction = 0.2;   ///< of the batch, uniform within outlier_radius_m of the target
  double outlier_radius_m = 5.0;
  target_estimator::TargetEstimatorOptions options;
};

struct RobotSetup {
  std::string name;
  std::string neighbour;  ///< a priori neighbour, "" = closest
};

struct SimConfig {
  std::vector<RobotSetup> robots;
  TargetPath target_path = rectangle_path();
  OrbitOptions options;            ///< base options (self_name / neighbour_name set per robot)
  double duration_s = 140.0;
  double settle_s = 40.0;          ///< metrics of "after settling" start here
  double physics_hz = 100.0;
  double control_hz = 20.0;
  double initial_radius_m = 2.6;   ///< robots start on a circle about the target's start
  double first_angle_deg = -60.0;  ///< polar angle (about the target) of robots[0]
  double spacing_deg = 45.0;       ///< robots[i] at first_angle − i·spacing (robots[0] leads, CCW)
  double pose_noise_m = 0.0;       ///< Gaussian noise on the poses given to the controllers
  double yaw_noise_rad = 0.0;
  double pose_latency_s = 0.0;     ///< the controllers see poses this old (stamped accordingly)
  unsigned seed = 1;
  EstimatorInLoop estimator;
};

struct SimResult {
  double mean_ratio_error = 0.0;      ///< mean |ratio − desired| after settling, all robots
  double max_ratio_error = 0.0;       ///< after settling
  int frames_target_not_whole = 0;    ///< control ticks (any robot) where the whole target was not in view, whole run
  double first_not_whole_s = -1.0;
  double worst_bearing_in_camera_deg = 0.0;  ///< |target centre off the optical axis|, whole run
  double min_robot_robot_m = 1e9;     ///< whole run
  double min_robot_target_m = 1e9;    ///< whole run
  double max_neighbour_error_deg = 0.0;  ///< |θ_N − θ̂_N| of each robot's neighbour after settling
  double mean_neighbour_error_deg = 0.0;
  int stops = 0;                      ///< STOPPED commands
  double mean_estimate_error_m = 0.0; ///< |estimate − true centre| on the floor (estimator in the loop)
  std::vector<geometry::Pose2D> final_poses;
};

inline void integrate_unicycle(geometry::Pose2D& p, double v, double w, double dt) {
  if (std::abs(w) < 1e-9) {
    p.x_m += v * dt * std::cos(p.yaw_rad);
    p.y_m += v * dt * std::sin(p.yaw_rad);
  } else {
    const double y1 = p.yaw_rad + w * dt;
    p.x_m += v / w * (std::sin(y1) - std::sin(p.yaw_rad));
    p.y_m -= v / w * (std::cos(y1) - std::cos(p.yaw_rad));
    p.yaw_rad = wrap_angle(y1);
  }
}

inline SimResult run_closed_loop(const SimConfig& cfg) {
  const geometry::CameraModel& cam = cfg.options.camera;
  const geometry::CameraMount& mount = cfg.options.mount;
  const geometry::TargetModel model{.height_m = cfg.options.target_height_m};
  std::mt19937 rng(cfg.seed);
  std::normal_distribution<double> noise(0.0, 1.0);

  const std::size_t n = cfg.robots.size();
  std::vector<std::unique_ptr<OrbitController>> ctrl;
  std::vector<geometry::Pose2D> pose(n);
  std::vector<double> v(n, 0.0), w(n, 0.0);
  const Eigen::Vector2d t0 = cfg.target_path(0.0);
  for (std::size_t i = 0; i < n; ++i) {
    OrbitOptions o = cfg.options;
    o.self_name = cfg.robots[i].name;
    o.neighbour_name = cfg.robots[i].neighbour;
    ctrl.push_back(std::make_unique<OrbitController>(o));
    const double a = deg_to_rad(cfg.first_angle_deg - cfg.spacing_deg * static_cast<double>(i));
    pose[i] = {t0.x() + cfg.initial_radius_m * std::cos(a), t0.y() + cfg.initial_radius_m * std::sin(a),
               wrap_angle(a + kPi / 2)};  // tangent, counter-clockwise: the target on the left
  }
  // Pose history for latency (ring of physics steps).
  const int latency_steps = static_cast<int>(std::lround(cfg.pose_latency_s * cfg.physics_hz));
  std::vector<std::vector<geometry::Pose2D>> history;

  target_estimator::TargetEstimator estimator(cfg.estimator.options);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const int per_batch = cfg.estimator.enabled ? static_cast<int>(std::lround(cfg.physics_hz / cfg.estimator.rate_hz)) : 1;
  double estimate_error_sum = 0.0;
  long estimate_count = 0;

  SimResult r;
  double ratio_sum = 0.0, nerr_sum = 0.0;
  long ratio_count = 0, nerr_count = 0;
  const int steps = static_cast<int>(std::lround(cfg.duration_s * cfg.physics_hz));
  const int per_control = static_cast<int>(std::lround(cfg.physics_hz / cfg.control_hz));
  const double dt = 1.0 / cfg.physics_hz;
  for (int k = 0; k <= steps; ++k) {
    const double t = k * dt;
    history.push_back(pose);
    if (cfg.estimator.enabled && k % per_batch == 0) {
      // One batch of dynamic points from every camera (true poses: the points are in world).
      const Eigen::Vector2d c = cfg.target_path(t);
      std::vector<Eigen::Vector3d> points;
      for (std::size_t i = 0; i < n; ++i) {
        const Eigen::Isometry3d T_world_camera = geometry::camera_pose_in_world(pose[i], mount);
        const Eigen::Isometry3d T_camera_world = T_world_camera.inverse();
        int made = 0;
        for (int attempt = 0; attempt < 50 * cfg.estimator.points_per_camera && made < cfg.estimator.points_per_camera;
             ++attempt) {
          const double a = 2.0 * kPi * uniform(rng);
          const Eigen::Vector3d normal(std::cos(a), std::sin(a), 0.0);
          const Eigen::Vector3d p(c.x() + model.radius_m * normal.x(), c.y() + model.radius_m * normal.y(),
                                  model.height_m * uniform(rng));
          if (normal.dot(T_world_camera.translation() - p) <= 0.0) continue;  // faces away
          if (!cam.sees_ideal(T_camera_world * p)) continue;
          points.push_back(p + cfg.estimator.noise_m * Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
          ++made;
        }
      }
      const auto outliers = static_cast<int>(std::lround(cfg.estimator.outlier_fraction * static_cast<double>(points.size()) /
                                                         (1.0 - cfg.estimator.outlier_fraction)));
      for (int o = 0; o < outliers; ++o) {
        const double rr = cfg.estimator.outlier_radius_m * std::sqrt(uniform(rng)), aa = 2.0 * kPi * uniform(rng);
        points.emplace_back(c.x() + rr * std::cos(aa), c.y() + rr * std::sin(aa), 2.0 * uniform(rng));
      }
      const auto& e = estimator.update(points, Time::from_seconds(t));
      if (e.state == target_estimator::TargetState::kTracking) {
        estimate_error_sum += (e.position_world_m.head<2>() - c).norm();
        ++estimate_count;
      }
    }
    if (k % per_control == 0) {
      const Eigen::Vector2d target = cfg.target_path(t);
      const Eigen::Vector2d target_next = cfg.target_path(t + 0.1);
      const geometry::Pose2D target_pose{
          target.x(), target.y(),
          std::atan2(target_next.y() - target.y(), target_next.x() - target.x())};
      const std::size_t seen_index = history.size() - 1 - std::min<std::size_t>(latency_steps, history.size() - 1);
      const double seen_t = (static_cast<double>(seen_index)) * dt;
      std::vector<geometry::Pose2D> seen = history[seen_index];
      for (auto& p : seen) {
        p.x_m += cfg.pose_noise_m * noise(rng);
        p.y_m += cfg.pose_noise_m * noise(rng);
        p.yaw_rad = wrap_angle(p.yaw_rad + cfg.yaw_noise_rad * noise(rng));
      }
      const Time now = Time::from_seconds(t);
      const Time pose_stamp = Time::from_seconds(seen_t);
      for (std::size_t i = 0; i < n; ++i) {
        OrbitInputs in;
        in.own = StampedPose2D{seen[i], pose_stamp};
        if (cfg.estimator.enabled) {
          const auto& e = estimator.latest();
          in.target = TargetObservation{e.position_world_m.head<2>(), e.height_m,
                                        static_cast<TargetTrack>(static_cast<std::uint8_t>(e.state)), e.stamp};
        } else {
          in.target = TargetObservation{target, model.height_m, TargetTrack::kTracking, now};
        }
        for (std::size_t j = 0; j < n; ++j) {
          if (j != i) in.neighbours[cfg.robots[j].name] = StampedPose2D{seen[j], pose_stamp};
        }
        const OrbitCommand cmd = ctrl[i]->step(in, now);
        v[i] = cmd.v_mps;
        w[i] = cmd.omega_rad_s;
        if (cmd.mode == OrbitMode::kStopped) ++r.stops;

        // Metrics from the true poses.
        const Eigen::Isometry3d T_world_camera = geometry::camera_pose_in_world(pose[i], mount);
        const double ratio =
            geometry::target_image_height_px(cam, T_world_camera, target_pose, model) /
            cam.height_px;
        if (!geometry::sees_whole_target(cam, T_world_camera, target_pose, model)) {
          if (r.frames_target_not_whole == 0) r.first_not_whole_s = t;
          ++r.frames_target_not_whole;
        }
        const double look = pose[i].yaw_rad + mount.yaw_offset_rad;
        const double bearing =
            angle_diff(std::atan2(target.y() - pose[i].y_m, target.x() - pose[i].x_m), look);
        r.worst_bearing_in_camera_deg = std::max(r.worst_bearing_in_camera_deg, std::abs(rad_to_deg(bearing)));
        r.min_robot_target_m =
            std::min(r.min_robot_target_m, std::hypot(target.x() - pose[i].x_m, target.y() - pose[i].y_m));
        for (std::size_t j = i + 1; j < n; ++j) {
          r.min_robot_robot_m =
              std::min(r.min_robot_robot_m, std::hypot(pose[j].x_m - pose[i].x_m, pose[j].y_m - pose[i].y_m));
        }
        if (t >= cfg.settle_s) {
          const double err = std::abs(ratio - cfg.options.desired_ratio);
          ratio_sum += err;
          ++ratio_count;
          r.max_ratio_error = std::max(r.max_ratio_error, err);
          if (n > 1 && !cmd.diag.neighbour.name.empty()) {
            // Neighbour error of the true poses (seed 000 Fig. 9).
            std::size_t j = 0;
            while (cfg.robots[j].name != cmd.diag.neighbour.name) ++j;
            const Eigen::Vector2d a(pose[i].x_m - target.x(), pose[i].y_m - target.y());
            const Eigen::Vector2d b(pose[j].x_m - target.x(), pose[j].y_m - target.y());
            const double angle = std::atan2(std::abs(a.x() * b.y() - a.y() * b.x()), a.dot(b));
            const double e = std::abs(rad_to_deg(angle - cfg.options.neighbour_angle_rad));
            r.max_neighbour_error_deg = std::max(r.max_neighbour_error_deg, e);
            nerr_sum += e;
            ++nerr_count;
          }
        }
      }
    }
    for (std::size_t i = 0; i < n; ++i) integrate_unicycle(pose[i], v[i], w[i], dt);
  }
  r.mean_ratio_error = ratio_count > 0 ? ratio_sum / static_cast<double>(ratio_count) : 0.0;
  r.mean_neighbour_error_deg = nerr_count > 0 ? nerr_sum / static_cast<double>(nerr_count) : 0.0;
  r.final_poses = pose;
  r.mean_estimate_error_m = estimate_count > 0 ? estimate_error_sum / static_cast<double>(estimate_count) : 0.0;
  return r;
}

}  // namespace encircle::orbit_controller::testing
