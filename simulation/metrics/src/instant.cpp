#include "encircle/metrics/instant.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "encircle/core/check.hpp"

namespace encircle::metrics {
namespace {

constexpr double kDegenerateDistanceM = 1e-9;
constexpr double kMinDepthM = 1e-6;  // same cut as geometry::target_image_height_px

bool safe_name(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-' || c == '.';
    if (!ok) return false;
  }
  return true;
}

bool finite_pose(const geometry::Pose2D& p) {
  return std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.yaw_rad);
}

[[noreturn]] void bad_snapshot(const Snapshot& s, const std::string& what) {
  std::ostringstream os;
  os << "metrics snapshot at t = " << s.stamp.seconds() << " s: " << what;
  throw InvalidArgument(os.str());
}

void validate_snapshot(const Snapshot& s, const MetricsOptions& o) {
  if (s.robots.empty()) bad_snapshot(s, "robots is empty: need at least one robot");
  std::set<std::string> names;
  for (std::size_t i = 0; i < s.robots.size(); ++i) {
    const auto& r = s.robots[i];
    const std::string where = "robots[" + std::to_string(i) + "] ('" + r.name + "')";
    if (!safe_name(r.name)) bad_snapshot(s, where + ".name: must match [A-Za-z0-9_.-]+");
    if (!names.insert(r.name).second) bad_snapshot(s, where + ".name: duplicate robot name");
    if (!finite_pose(r.base_truth)) bad_snapshot(s, where + ".base_truth: must be finite");
    if (r.base_estimate && !finite_pose(*r.base_estimate)) {
      bad_snapshot(s, where + ".base_estimate: must be finite when present");
    }
  }
  if (!finite_pose(s.target_truth)) bad_snapshot(s, "target_truth: must be finite");
  if (s.target_estimate && s.target_estimate->state != TargetTrack::kNeverSeen &&
      !s.target_estimate->p_target_in_world.allFinite()) {
    bad_snapshot(s, "target_estimate.p_target_in_world: must be finite once the target was seen");
  }
  if (!std::isfinite(s.target_path_progress))
    bad_snapshot(s, "target_path_progress: must be finite");
  for (const auto& [robot, neighbour] : o.neighbour_of) {
    if (names.count(robot) == 0) continue;  // an assignment for a robot not in this run is harmless
    if (names.count(neighbour) == 0) {
      bad_snapshot(s, "neighbour_of['" + robot + "'] = '" + neighbour + "': no such robot");
    }
  }
}

Eigen::Vector2d xy(const geometry::Pose2D& p) {
  return {p.x_m, p.y_m};
}

/// acc = min(acc, v) where NaN means "nothing yet" for acc and "not available" for v.
void keep_min(double& acc, double v) {
  if (!std::isnan(v) && !(acc <= v)) acc = v;
}

}  // namespace

void MetricsOptions::validate() const {
  OptionChecker c("metrics");
  c.gt("target.height_m", target.height_m, 0.0)
      .ge("target.radius_m", target.radius_m, 0.0)
      .ge("target.faces", target.faces, 3)
      .finite("mount.yaw_offset_rad", mount.yaw_offset_rad)
      .finite("mount.height_m", mount.height_m)
      .finite("mount.pitch_up_rad", mount.pitch_up_rad)
      .in_open_closed("desired_ratio", desired_ratio, 0.0, 1.0)
      .gt("desired_neighbour_angle_rad", desired_neighbour_angle_rad, 0.0)
      .lt("desired_neighbour_angle_rad", desired_neighbour_angle_rad, bound(kPi, "pi"));
  for (const auto& [robot, neighbour] : neighbour_of) {
    c.require(safe_name(robot) && safe_name(neighbour), "neighbour_of",
              "names must match [A-Za-z0-9_.-]+", "not '" + robot + "' -> '" + neighbour + "'");
    c.require(robot != neighbour, "neighbour_of", "no robot may be its own neighbour",
              "'" + robot + "' is");
  }
  if (room) {
    c.require(std::isfinite(room->x_min_m) && std::isfinite(room->x_max_m) &&
                  room->x_min_m < room->x_max_m,
              "room", "x_min_m < x_max_m (finite) required");
    c.require(std::isfinite(room->y_min_m) && std::isfinite(room->y_max_m) &&
                  room->y_min_m < room->y_max_m,
              "room", "y_min_m < y_max_m (finite) required");
  }
  c.nested([&] { camera.validate("metrics.camera"); });
  c.throw_if_any();
}

double yaw_error_rad(const Eigen::Isometry3d& T_world_camera, const Eigen::Vector3d& p_in_world) {
  const Eigen::Vector3d axis = T_world_camera.linear().col(2);
  const Eigen::Vector3d d = p_in_world - T_world_camera.translation();
  if (std::hypot(d.x(), d.y()) < kDegenerateDistanceM) return kNaN;
  if (std::hypot(axis.x(), axis.y()) < kDegenerateDistanceM) return kNaN;  // looking straight up
  return angle_diff(std::atan2(d.y(), d.x()), std::atan2(axis.y(), axis.x()));
}

double ratio_from_depth(const geometry::CameraModel& camera,
                        const Eigen::Isometry3d& T_world_camera,
                        const Eigen::Vector3d& p_centre_in_world, double target_height_m) {
  const double depth_m = (T_world_camera.inverse() * p_centre_in_world).z();
  if (depth_m <= kMinDepthM) return 0.0;
  return camera.fy_px() * target_height_m / depth_m / camera.height_px;
}

double subtended_angle_rad(const Eigen::Vector2d& centre, const Eigen::Vector2d& a,
                           const Eigen::Vector2d& b) {
  const Eigen::Vector2d u = a - centre, v = b - centre;
  if (u.norm() < kDegenerateDistanceM || v.norm() < kDegenerateDistanceM) return kNaN;
  const double cross = u.x() * v.y() - u.y() * v.x();
  return std::atan2(std::abs(cross), u.dot(v));
}

InstantMetrics compute_instant(const Snapshot& s, const MetricsOptions& o) {
  validate_snapshot(s, o);
  InstantMetrics out;
  out.stamp = s.stamp;
  out.target_truth = s.target_truth;
  out.target_path_progress = s.target_path_progress;
  out.target_path_completed = s.target_path_completed;

  const Eigen::Vector3d target_centre(s.target_truth.x_m, s.target_truth.y_m,
                                      0.5 * o.target.height_m);
  const Eigen::Vector2d target_xy = xy(s.target_truth);
  const bool have_est_target =
      s.target_estimate && s.target_estimate->state != TargetTrack::kNeverSeen;
  Eigen::Vector3d est_centre(kNaN, kNaN, kNaN);
  double est_height_m = o.target.height_m;
  if (have_est_target) {
    est_centre = s.target_estimate->p_target_in_world;
    out.est_target_in_world = est_centre;
    out.est_target_state = s.target_estimate->state;
    out.target_position_error_m = (est_centre.head<2>() - target_xy).norm();
    if (o.use_estimated_target_height && s.target_estimate->height_m > 0.0) {
      est_height_m = s.target_estimate->height_m;
    }
  }

  const std::size_t n = s.robots.size();
  out.robots.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const RobotSnapshot& r = s.robots[i];
    RobotMetrics& m = out.robots[i];
    m.name = r.name;
    m.base_truth = r.base_truth;
    if (r.controller) m.controller = *r.controller;

    // Ground truth: seed 000 Figs. 7-8 green curves.
    const Eigen::Isometry3d T_world_camera = geometry::camera_pose_in_world(r.base_truth, o.mount);
    m.sees_whole_target =
        geometry::sees_whole_target(o.camera, T_world_camera, s.target_truth, o.target);
    if (m.sees_whole_target && r.in_team) ++out.cameras_seeing_target;
    m.yaw_error_rad = yaw_error_rad(T_world_camera, target_centre);
    m.ratio = geometry::target_image_height_px(o.camera, T_world_camera, s.target_truth, o.target) /
              o.camera.height_px;
    m.ratio_error = m.ratio - o.desired_ratio;
    m.target_distance_m = (xy(r.base_truth) - target_xy).norm();
    if (o.room) m.wall_distance_m = o.room->distance_to_walls_m(r.base_truth.x_m, r.base_truth.y_m);

    if (!r.in_team) {  // out of the team: not judged (instant.hpp, RobotSnapshot::in_team)
      m.yaw_error_rad = m.ratio = m.ratio_error = kNaN;
      if (r.base_estimate) m.base_estimate = *r.base_estimate;
      continue;
    }
    // The system's belief: seed 000 Figs. 7-8 blue curves.
    if (r.base_estimate) {
      m.base_estimate = *r.base_estimate;
      m.position_error_m = (xy(*r.base_estimate) - xy(r.base_truth)).norm();
      if (have_est_target) {
        const Eigen::Isometry3d T_est = geometry::camera_pose_in_world(*r.base_estimate, o.mount);
        m.est_yaw_error_rad = yaw_error_rad(T_est, est_centre);
        m.est_ratio = ratio_from_depth(o.camera, T_est, est_centre, est_height_m);
        m.est_ratio_error = m.est_ratio - o.desired_ratio;
      }
    }
  }

  // Neighbours: a priori assignment, else the closest robot by ground truth (seed 000 §III-B.3).
  // A robot out of the team has none and is nobody's: an a priori neighbour that dropped out falls
  // back to the closest robot of the team (as the controllers re-pair).
  for (std::size_t i = 0; i < n; ++i) {
    RobotMetrics& m = out.robots[i];
    if (!s.robots[i].in_team) continue;
    std::size_t j = n;
    bool a_priori_out = false;
    const auto it = o.neighbour_of.find(m.name);
    if (it != o.neighbour_of.end()) {
      for (std::size_t k = 0; k < n; ++k) {
        if (out.robots[k].name != it->second) continue;
        if (s.robots[k].in_team) {
          j = k;
        } else {
          a_priori_out = true;
        }
      }
    }
    if (a_priori_out || (it == o.neighbour_of.end() && o.closest_neighbour_fallback)) {
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k < n; ++k) {
        if (k == i || !s.robots[k].in_team) continue;
        const double d = (xy(out.robots[k].base_truth) - xy(m.base_truth)).norm();
        if (d < best) best = d, j = k;
      }
    }
    if (j == n) continue;
    const RobotMetrics& nb = out.robots[j];
    m.neighbour = nb.name;
    m.neighbour_angle_rad = subtended_angle_rad(target_xy, xy(m.base_truth), xy(nb.base_truth));
    m.neighbour_error_rad = m.neighbour_angle_rad - o.desired_neighbour_angle_rad;
    if (have_est_target && std::isfinite(m.base_estimate.x_m) &&
        std::isfinite(nb.base_estimate.x_m)) {
      m.est_neighbour_angle_rad =
          subtended_angle_rad(est_centre.head<2>(), xy(m.base_estimate), xy(nb.base_estimate));
      m.est_neighbour_error_rad = m.est_neighbour_angle_rad - o.desired_neighbour_angle_rad;
    }
  }

  // Closest approaches.
  for (std::size_t i = 0; i < n; ++i) {
    const RobotMetrics& m = out.robots[i];
    for (std::size_t k = i + 1; k < n; ++k) {
      keep_min(out.min_robot_robot_distance_m,
               (xy(m.base_truth) - xy(out.robots[k].base_truth)).norm());
    }
    keep_min(out.min_robot_target_distance_m, m.target_distance_m);
    keep_min(out.min_robot_wall_distance_m, m.wall_distance_m);
  }
  return out;
}

}  // namespace encircle::metrics
