#include "encircle/orbit_controller/orbit_controller.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "encircle/core/check.hpp"
#include "encircle/orbit_controller/keep_off.hpp"

namespace encircle::orbit_controller {

const char* to_string(OrbitMode m) {
  switch (m) {
    case OrbitMode::kOrbiting: return "ORBITING";
    case OrbitMode::kRecovering: return "RECOVERING";
    case OrbitMode::kStopped: return "STOPPED";
  }
  return "?";
}

const char* to_string(OrbitReason r) {
  switch (r) {
    case OrbitReason::kOrbiting: return "orbiting";
    case OrbitReason::kTargetLost: return "target_lost";
    case OrbitReason::kNoOwnPose: return "no_own_pose";
    case OrbitReason::kOwnPoseNotFinite: return "own_pose_not_finite";
    case OrbitReason::kOwnPoseStale: return "own_pose_stale";
    case OrbitReason::kOwnPoseFromFuture: return "own_pose_from_future";
    case OrbitReason::kNoTarget: return "no_target";
    case OrbitReason::kTargetNeverSeen: return "target_never_seen";
    case OrbitReason::kTargetNotFinite: return "target_not_finite";
    case OrbitReason::kTargetStale: return "target_stale";
    case OrbitReason::kTargetFromFuture: return "target_from_future";
    case OrbitReason::kTargetSearch: return "target_search";
  }
  return "?";
}

void OrbitOptions::validate() const {
  OptionChecker c("orbit_controller");
  c.finite("mount.yaw_offset_rad", mount.yaw_offset_rad)
      .require(std::abs(mount.yaw_offset_rad) > 0.0 && std::abs(mount.yaw_offset_rad) < kPi,
               "mount.yaw_offset_rad", "must be in (-pi, 0) or (0, pi): the camera must look sideways");
  c.finite("mount.forward_m", mount.forward_m).finite("mount.left_m", mount.left_m);
  c.gt("desired_ratio", desired_ratio, 0.0).le("desired_ratio", desired_ratio, 1.0);
  c.gt("target_height_m", target_height_m, 0.0).finite("target_height_m", target_height_m);
  c.gt("min_estimated_height_m", min_estimated_height_m, 0.0);
  c.ge("max_estimated_height_m", max_estimated_height_m, bound(min_estimated_height_m, "min_estimated_height_m"))
      .finite("max_estimated_height_m", max_estimated_height_m);
  c.in("rho_min", rho_min, -1.0, 0.0);
  c.gt("rho_gain", rho_gain, 0.0).finite("rho_gain", rho_gain);
  const double half_fov = 0.5 * camera.horizontal_fov_rad();
  c.ge("fov_margin_rad", fov_margin_rad, 0.0)
      .lt("fov_margin_rad", fov_margin_rad, bound(half_fov, "half the camera's horizontal field of view"));
  c.gt("min_depth_m", min_depth_m, 0.0).finite("min_depth_m", min_depth_m);
  c.gt("nominal_speed_mps", nominal_speed_mps, 0.0).finite("nominal_speed_mps", nominal_speed_mps);
  c.ge("speed_adjust_mps", speed_adjust_mps, 0.0);
  c.ge("recovery_speed_mps", recovery_speed_mps, 0.0);
  c.ge("min_speed_mps", min_speed_mps, 0.0);
  c.ge("max_speed_mps", max_speed_mps, bound(min_speed_mps, "min_speed_mps")).finite("max_speed_mps", max_speed_mps);
  c.le("nominal_speed_mps + speed_adjust_mps", nominal_speed_mps + speed_adjust_mps,
       bound(max_speed_mps, "max_speed_mps"));
  c.ge("nominal_speed_mps - speed_adjust_mps", nominal_speed_mps - speed_adjust_mps,
       bound(min_speed_mps, "min_speed_mps"));
  c.le("recovery_speed_mps", recovery_speed_mps, bound(max_speed_mps, "max_speed_mps"));
  c.gt("max_omega_rad_s", max_omega_rad_s, 0.0).finite("max_omega_rad_s", max_omega_rad_s);
  c.gt("max_accel_mps2", max_accel_mps2, 0.0).finite("max_accel_mps2", max_accel_mps2);
  c.ge("max_angular_accel_rad_s2", max_angular_accel_rad_s2, 0.0)
      .finite("max_angular_accel_rad_s2", max_angular_accel_rad_s2);
  c.gt("neighbour_angle_rad", neighbour_angle_rad, 0.0).lt("neighbour_angle_rad", neighbour_angle_rad, bound(kPi, "pi"));
  c.ge("neighbour_deadband_m", neighbour_deadband_m, 0.0).finite("neighbour_deadband_m", neighbour_deadband_m);
  c.ge("neighbour_ramp_m", neighbour_ramp_m, 0.0).finite("neighbour_ramp_m", neighbour_ramp_m);
  c.ge("neighbour_switch_hysteresis_m", neighbour_switch_hysteresis_m, 0.0);
  c.gt("pose_deadline_s", pose_deadline_s, 0.0).finite("pose_deadline_s", pose_deadline_s);
  c.gt("target_deadline_s", target_deadline_s, 0.0).finite("target_deadline_s", target_deadline_s);
  c.gt("neighbour_deadline_s", neighbour_deadline_s, 0.0).finite("neighbour_deadline_s", neighbour_deadline_s);
  c.ge("future_tolerance_s", future_tolerance_s, 0.0).finite("future_tolerance_s", future_tolerance_s);
  c.gt("neighbour_timeout_s", neighbour_timeout_s, 0.0).finite("neighbour_timeout_s", neighbour_timeout_s);
  c.ge("obstacle_clearance_m", obstacle_clearance_m, 0.0).finite("obstacle_clearance_m", obstacle_clearance_m);
  c.ge("obstacle_lookahead_rad", obstacle_lookahead_rad, 0.0)
      .le("obstacle_lookahead_rad", obstacle_lookahead_rad, bound(kPi, "pi"));
  c.ge("obstacle_behind_rad", obstacle_behind_rad, 0.0).le("obstacle_behind_rad", obstacle_behind_rad, bound(kPi, "pi"));
  c.gt("obstacle_stop_m", obstacle_stop_m, 0.0).finite("obstacle_stop_m", obstacle_stop_m);
  c.ge("obstacle_slow_m", obstacle_slow_m, 0.0).finite("obstacle_slow_m", obstacle_slow_m);
  c.gt("backup_speed_mps", backup_speed_mps, 0.0)
      .le("backup_speed_mps", backup_speed_mps, bound(max_speed_mps, "max_speed_mps"));
  c.ge("backup_margin_m", backup_margin_m, 0.0).finite("backup_margin_m", backup_margin_m);
  c.ge("pass_speed_mps", pass_speed_mps, bound(nominal_speed_mps, "nominal_speed_mps"))
      .le("pass_speed_mps + speed_adjust_mps", pass_speed_mps + speed_adjust_mps, bound(max_speed_mps, "max_speed_mps"));
  c.ge("pass_return_m", pass_return_m, 0.0).finite("pass_return_m", pass_return_m);
  c.ge("search_timeout_s", search_timeout_s, 0.0).finite("search_timeout_s", search_timeout_s);
  c.ge("search_point_s", search_point_s, 0.0).finite("search_point_s", search_point_s);
  c.gt("search_sweep_rad_s", search_sweep_rad_s, 0.0).finite("search_sweep_rad_s", search_sweep_rad_s);
  c.ge("obstacle_max_inside_m", obstacle_max_inside_m, 0.0).finite("obstacle_max_inside_m", obstacle_max_inside_m);
  c.require(self_name.empty() || self_name != neighbour_name, "neighbour_name", "must not be self_name",
            "both are \"" + neighbour_name + "\"");
  c.nested([&] { camera.validate("orbit_controller.camera"); });
  c.nested([&] { yaw_pid.validate("orbit_controller.yaw_pid"); });
  c.nested([&] { speed_pid.validate("orbit_controller.speed_pid"); });
  c.throw_if_any();
}

double OrbitOptions::desired_distance_m(double height_m) const {
  return orbit_controller::desired_target_distance_m(camera.fy_px(), height_m,
                                                     desired_ratio * camera.height_px);
}

namespace {

/// After starting or ending a back-up, the robot turns on the spot until its heading is this
/// close to θ_D, then drives.
constexpr double kAlignedRad = 2.0 * kPi / 180.0;
constexpr double kReverseHysteresisMps = 0.02;

PidGains with_output_limit(PidGains g, double limit) {
  g.output_limit = limit;
  return g;
}

bool finite_pose(const geometry::Pose2D& p) {
  return std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.yaw_rad);
}

}  // namespace

OrbitController::OrbitController(OrbitOptions options)
    : options_((options.validate(), std::move(options))),
      yaw_pid_(with_output_limit(options_.yaw_pid, options_.max_omega_rad_s), "orbit_controller.yaw_pid"),
      speed_pid_(with_output_limit(options_.speed_pid, options_.max_accel_mps2), "orbit_controller.speed_pid") {}

void OrbitController::reset() {
  yaw_pid_.reset();
  speed_pid_.reset();
  previous_now_.reset();
  v_command_mps_ = 0.0;
  omega_command_rad_s_ = 0.0;
  current_neighbour_.clear();
  team_.clear();
  dropped_.clear();
  backing_from_.clear();
  was_backing_ = false;
  aligning_ = false;
  last_tracked_.reset();
  search_since_.reset();
}

bool OrbitController::pose_fresh(const StampedPose2D& sp, Time now) const {
  const double age_s = to_seconds(now - sp.stamp);
  return finite_pose(sp.pose) && age_s <= options_.neighbour_deadline_s && age_s >= -options_.future_tolerance_s;
}

void OrbitController::update_team(const OrbitInputs& inputs, Time now, TeamDiagnostics& team) {
  const double timeout_s = options_.neighbour_timeout_s;
  for (const auto& [name, st] : inputs.neighbour_states) {
    if (name == options_.self_name) continue;
    if (to_seconds(st.stamp - now) > options_.future_tolerance_s) continue;  // from the future: not heard
    auto [it, first] = team_.try_emplace(name);
    Member& m = it->second;
    if (!first && st.stamp <= m.last_stamp) continue;  // nothing new
    m.last_stamp = st.stamp;
    if (st.mode != OrbitMode::kStopped) {
      m.moved = true;
      m.stopped_since.reset();
    } else if (m.moved && !m.stopped_since) {
      m.stopped_since = st.stamp;
    }
  }
  dropped_.clear();
  for (const auto& [name, m] : team_) {
    const double silent_s = to_seconds(now - m.last_stamp);
    std::string why;
    if (silent_s > timeout_s) {
      why = fmt::format("{}: silent for {:.2f} s (timeout {:.2f} s)", name, silent_s, timeout_s);
    } else if (m.stopped_since && to_seconds(now - *m.stopped_since) > timeout_s) {
      const auto st = inputs.neighbour_states.find(name);
      why = fmt::format("{}: stopped for {:.2f} s ({})", name, to_seconds(now - *m.stopped_since),
                        st == inputs.neighbour_states.end() ? "" : st->second.reason);
    }
    if (why.empty()) continue;
    dropped_.insert(name);
    team.dropped.push_back(name);
    if (!team.note.empty()) team.note += "; ";
    team.note += why;
  }
  // Obstacles: every dropped robot, and a robot whose pose went stale while it said STOPPED (or
  // never said anything): both may still be physically where they were last seen.
  for (const auto& [name, sp] : inputs.neighbours) {
    if (name == options_.self_name || !finite_pose(sp.pose)) continue;
    bool obstacle = dropped_.count(name) > 0;
    if (!obstacle && !pose_fresh(sp, now)) {
      const auto st = inputs.neighbour_states.find(name);
      obstacle = st == inputs.neighbour_states.end() || st->second.mode == OrbitMode::kStopped;
    }
    if (obstacle) team.obstacles.push_back(name);
  }
}

OrbitCommand OrbitController::search(const geometry::Pose2D& own, Time now, double dt_s,
                                     std::optional<Time> searching_since, OrbitDiagnostics diag) {
  if (!searching_since) {  // a new search: predict once, from the last tracked estimate to now
    searching_since = now;
    search_point_m = last_tracked_->position_m + to_seconds(now - last_tracked_->stamp) * last_tracked_->velocity_mps;
  }
  search_since_ = searching_since;
  const double since_s = to_seconds(now - last_tracked_->stamp);
  const double searching_s = to_seconds(now - *searching_since);
  const bool sweeping = searching_s > options_.search_point_s;
  const Eigen::Vector2d predicted = search_point_m;
  // The yaw that puts the predicted position on the optical axis (camera at its mount offset).
  const double c = std::cos(own.yaw_rad), s = std::sin(own.yaw_rad);
  const Eigen::Vector2d camera_m(own.x_m + c * options_.mount.forward_m - s * options_.mount.left_m,
                                 own.y_m + s * options_.mount.forward_m + c * options_.mount.left_m);
  const Eigen::Vector2d to_target = predicted - camera_m;
  diag.target_world_m = predicted;
  diag.distance_planar_m = to_target.norm();
  diag.theta_target_rad = std::atan2(to_target.y(), to_target.x());
  diag.theta_desired_rad = wrap_angle(diag.theta_target_rad - options_.mount.yaw_offset_rad);
  diag.yaw_error_rad = angle_diff(diag.theta_desired_rad, own.yaw_rad);
  // In place: P only (as when turning on the spot to back up), the angular limits as orbiting.
  yaw_pid_.reset();
  speed_pid_.reset();
  diag.yaw_pid = yaw_pid_.update(diag.yaw_error_rad, dt_s);
  double omega = sweeping ? options_.search_sweep_rad_s : diag.yaw_pid.output;
  if (options_.max_angular_accel_rad_s2 > 0.0 && dt_s > 0.0) {
    const double step_rad_s = options_.max_angular_accel_rad_s2 * dt_s;
    omega = std::clamp(omega, omega_command_rad_s_ - step_rad_s, omega_command_rad_s_ + step_rad_s);
  }
  omega = std::clamp(omega, -options_.max_omega_rad_s, options_.max_omega_rad_s);
  v_command_mps_ = 0.0;
  omega_command_rad_s_ = omega;
  OrbitCommand cmd;
  cmd.v_mps = 0.0;
  cmd.omega_rad_s = omega;
  cmd.mode = OrbitMode::kRecovering;
  cmd.reason = OrbitReason::kTargetSearch;
  cmd.detail =
      sweeping
          ? fmt::format("searching: the target estimator restarted and has not seen the target; not at ({:.2f}, "
                        "{:.2f}) after {:.1f} s: sweeping at {:.2f} rad/s ({:.1f} s since last tracked; the search "
                        "ends at {:.1f} s)",
                        predicted.x(), predicted.y(), options_.search_point_s, options_.search_sweep_rad_s, since_s,
                        options_.search_timeout_s)
          : fmt::format("searching: the target estimator restarted and has not seen the target; turning toward "
                        "({:.2f}, {:.2f}), its last tracked position moved on to then (yaw error {:.1f} deg; {:.1f} s "
                        "since last tracked; the search ends at {:.1f} s)",
                        predicted.x(), predicted.y(), rad_to_deg(diag.yaw_error_rad), since_s,
                        options_.search_timeout_s);
  cmd.diag = std::move(diag);
  return cmd;
}

OrbitCommand OrbitController::stop(OrbitReason reason, std::string detail, OrbitDiagnostics diag) {
  yaw_pid_.reset();
  speed_pid_.reset();
  v_command_mps_ = 0.0;
  omega_command_rad_s_ = 0.0;
  OrbitCommand cmd;
  cmd.mode = OrbitMode::kStopped;
  cmd.reason = reason;
  cmd.detail = std::move(detail);
  cmd.diag = std::move(diag);
  return cmd;
}

void OrbitController::choose_neighbour(const OrbitInputs& inputs, const geometry::Pose2D& own,
                                       Time now, OrbitDiagnostics& diag) {
  NeighbourDiagnostics& nd = diag.neighbour;
  const Eigen::Vector2d p_own(own.x_m, own.y_m);
  auto usable = [&](const StampedPose2D& sp, std::string& why) {
    if (!finite_pose(sp.pose)) {
      why = "pose not finite";
      return false;
    }
    const double age_s = to_seconds(now - sp.stamp);
    if (age_s > options_.neighbour_deadline_s) {
      why = fmt::format("pose {:.3f} s old (deadline {:.3f} s)", age_s, options_.neighbour_deadline_s);
      return false;
    }
    if (age_s < -options_.future_tolerance_s) {
      why = fmt::format("pose stamped {:.3f} s in the future", -age_s);
      return false;
    }
    return true;
  };
  auto distance = [&](const StampedPose2D& sp) {
    return (Eigen::Vector2d(sp.pose.x_m, sp.pose.y_m) - p_own).norm();
  };

  const StampedPose2D* chosen = nullptr;
  std::string why;
  // An a priori neighbour that has dropped out of the team: the closest of the others instead.
  const bool a_priori_dropped = !options_.neighbour_name.empty() && dropped_.count(options_.neighbour_name) > 0;
  if (!options_.neighbour_name.empty() && !a_priori_dropped) {
    const auto it = inputs.neighbours.find(options_.neighbour_name);
    if (it == inputs.neighbours.end()) {
      nd.note = "a priori neighbour \"" + options_.neighbour_name + "\" not received";
    } else if (!usable(it->second, why)) {
      nd.note = "a priori neighbour \"" + options_.neighbour_name + "\": " + why;
    } else {
      chosen = &it->second;
      current_neighbour_ = it->first;
      nd.note = "a priori";
    }
  } else {
    const StampedPose2D* closest = nullptr;
    std::string closest_name;
    double closest_m = std::numeric_limits<double>::infinity();
    const StampedPose2D* current = nullptr;
    for (const auto& [name, sp] : inputs.neighbours) {
      if (name == options_.self_name || dropped_.count(name) > 0 || !usable(sp, why)) continue;
      const double d = distance(sp);
      if (d < closest_m) {
        closest_m = d;
        closest = &sp;
        closest_name = name;
      }
      if (name == current_neighbour_) current = &sp;
    }
    if (closest == nullptr) {
      nd.note = "no usable neighbour";
      current_neighbour_.clear();
    } else if (current != nullptr && distance(*current) <= closest_m + options_.neighbour_switch_hysteresis_m) {
      chosen = current;  // hysteresis: keep the current one unless another is clearly closer
      nd.note = "closest (kept)";
    } else {
      chosen = closest;
      current_neighbour_ = closest_name;
      nd.note = "closest";
    }
    if (a_priori_dropped) nd.note = "a priori neighbour \"" + options_.neighbour_name + "\" dropped; " + nd.note;
  }
  if (chosen == nullptr) return;

  nd.name = current_neighbour_;
  const Eigen::Vector2d p_n(chosen->pose.x_m, chosen->pose.y_m);
  const Eigen::Vector2d to_n = p_n - p_own;
  nd.distance_m = to_n.norm();
  nd.bearing_rad = angle_diff(std::atan2(to_n.y(), to_n.x()), own.yaw_rad);
  nd.ahead = std::abs(nd.bearing_rad) < 0.5 * kPi;
  nd.desired_distance_m = desired_neighbour_distance_m(diag.desired_distance_m, options_.neighbour_angle_rad);
  if (!diag.team.obstacles.empty()) {
    // Keeping off an obstacle the team leaves the circle of eq. 4 (passing outside, backing up
    // with the spiral out): the chord that puts the neighbour θ̂_N away about the target at the
    // radii the two robots are at, so that θ_N, not the chord, stays at θ̂_N.
    const double ra = (p_own - diag.target_world_m).norm(), rb = (p_n - diag.target_world_m).norm();
    nd.desired_distance_m =
        std::sqrt(std::max(0.0, ra * ra + rb * rb - 2.0 * ra * rb * std::cos(options_.neighbour_angle_rad)));
  }
  const Eigen::Vector2d a = p_own - diag.target_world_m;
  const Eigen::Vector2d b = p_n - diag.target_world_m;
  nd.angle_about_target_rad = std::atan2(std::abs(a.x() * b.y() - a.y() * b.x()), a.dot(b));
  nd.angle_error_rad = nd.angle_about_target_rad - options_.neighbour_angle_rad;
}

void OrbitController::update_backing(const OrbitInputs& inputs, const geometry::Pose2D& own, Time now,
                                     double half_width_rad, bool recovering,
                                     const std::vector<Eigen::Vector2d>& obstacles_m, const PathLimit& ahead,
                                     double& leader_v_mps, OrbitDiagnostics& diag) {
  TeamDiagnostics& team = diag.team;
  if (recovering) {
    backing_from_.clear();
    return;
  }
  // How far out a pass at the FOV clamp's outward bound gets by the obstacle (keep_off.hpp); it
  // must clear the obstacle by obstacle_clearance_m (the keep-off shift) to start, and by
  // backup_margin_m more to stop backing up (the law relaxes off the clamp as it nears d̂_T).
  const int direction = options_.mount.yaw_offset_rad > 0.0 ? 1 : -1;
  const Eigen::Vector2d own_m(own.x_m, own.y_m);
  // On the side the keep-off shift passes it (inside only when it chose to: keep_off.hpp).
  const bool inward = diag.team.orbit_shift_m < 0.0;
  auto clears = [&](const Eigen::Vector2d& o, double by_m) {
    const double r_pass = pass_radius_m(own_m, diag.target_world_m, o, half_width_rad, direction, !inward);
    const double r_o = (o - diag.target_world_m).norm();
    return inward ? r_pass <= r_o - by_m : r_pass >= r_o + by_m;
  };
  if (!backing_from_.empty()) {
    const auto it = std::find(team.obstacles.begin(), team.obstacles.end(), backing_from_);
    if (it == team.obstacles.end() ||
        clears(obstacles_m[static_cast<std::size_t>(it - team.obstacles.begin())],
               options_.obstacle_clearance_m + options_.backup_margin_m)) {
      backing_from_.clear();  // heard again, or a pass outside clears it now
    }
  }
  if (backing_from_.empty() && ahead.obstacle >= 0 && static_cast<std::size_t>(ahead.obstacle) < obstacles_m.size() &&
      ahead.gap_m <= options_.obstacle_slow_m &&
      !clears(obstacles_m[static_cast<std::size_t>(ahead.obstacle)], options_.obstacle_clearance_m)) {
    backing_from_ = team.obstacles[static_cast<std::size_t>(ahead.obstacle)];
  }
  if (!backing_from_.empty()) {
    team.backing_from = backing_from_;
    return;
  }
  // The neighbour ahead backs up (its own state says so), or — with an obstacle about — is
  // below half Table I's slowest speed (braking for it, or turning on the spot to back up):
  // keep the spacing about its speed, backing up with it when that is negative.
  if (diag.neighbour.name.empty() || !diag.neighbour.ahead) return;
  const auto st = inputs.neighbour_states.find(diag.neighbour.name);
  if (st == inputs.neighbour_states.end() || to_seconds(now - st->second.stamp) > options_.neighbour_timeout_s) return;
  const double v = st->second.v_mps;
  const bool blocked = !obstacles_m.empty() && v < 0.5 * (options_.nominal_speed_mps - options_.speed_adjust_mps);
  if (!(v < 0.0) && !blocked) return;
  team.backing_from = diag.neighbour.name;
  team.backing_with_neighbour = true;
  leader_v_mps = st->second.v_mps;
}

OrbitCommand OrbitController::step(const OrbitInputs& inputs, Time now) {
  OrbitDiagnostics diag;
  double dt_s = 0.0;
  if (previous_now_) {
    dt_s = to_seconds(now - *previous_now_);
    diag.dt_s = dt_s;
    if (dt_s < 0.0) {  // the clock stepped back: the PIDs' memory means nothing
      yaw_pid_.reset();
      speed_pid_.reset();
      dt_s = 0.0;
    }
  }
  previous_now_ = now;
  const std::optional<Time> searching_since = std::exchange(search_since_, std::nullopt);  // kept by search()
  update_team(inputs, now, diag.team);

  // ---- freshness: STOP on anything missing, non-finite or stale ----
  if (!inputs.own) return stop(OrbitReason::kNoOwnPose, "no own pose received", diag);
  const geometry::Pose2D& own = inputs.own->pose;
  if (!finite_pose(own)) {
    return stop(OrbitReason::kOwnPoseNotFinite,
                fmt::format("own pose ({}, {}, {}) is not finite", own.x_m, own.y_m, own.yaw_rad), diag);
  }
  const double pose_age_s = to_seconds(now - inputs.own->stamp);
  if (pose_age_s > options_.pose_deadline_s) {
    return stop(OrbitReason::kOwnPoseStale,
                fmt::format("own pose is {:.3f} s old (deadline {:.3f} s)", pose_age_s, options_.pose_deadline_s),
                diag);
  }
  if (pose_age_s < -options_.future_tolerance_s) {
    return stop(OrbitReason::kOwnPoseFromFuture,
                fmt::format("own pose is stamped {:.3f} s in the future (tolerance {:.3f} s)", -pose_age_s,
                            options_.future_tolerance_s),
                diag);
  }
  if (!inputs.target) return stop(OrbitReason::kNoTarget, "no target estimate received", diag);
  const TargetObservation& target = *inputs.target;
  if (target.state == TargetTrack::kNeverSeen) {
    // A fresh NEVER_SEEN after the target had been tracked: the estimator restarted. Search for it
    // (OrbitOptions::search_timeout_s), bounded in time; a stale one stops the robot below.
    const double age_s = to_seconds(now - target.stamp);
    const bool fresh = age_s <= options_.target_deadline_s && age_s >= -options_.future_tolerance_s;
    if (last_tracked_ && fresh && options_.search_timeout_s > 0.0) {
      const double since_s = to_seconds(now - last_tracked_->stamp);
      if (since_s <= options_.search_timeout_s) return search(own, now, dt_s, searching_since, diag);
      return stop(OrbitReason::kTargetNeverSeen,
                  fmt::format("the target estimator has not seen the target since it restarted; the search "
                              "ended {:.1f} s after it was last tracked (search_timeout_s {:.1f} s)",
                              since_s, options_.search_timeout_s),
                  diag);
    }
    return stop(OrbitReason::kTargetNeverSeen, "the target estimator has not seen the target yet", diag);
  }
  if (!target.position_world_m.allFinite()) {
    return stop(OrbitReason::kTargetNotFinite,
                fmt::format("target position ({}, {}) is not finite", target.position_world_m.x(),
                            target.position_world_m.y()),
                diag);
  }
  const double target_age_s = to_seconds(now - target.stamp);
  if (target_age_s > options_.target_deadline_s) {
    return stop(OrbitReason::kTargetStale,
                fmt::format("target estimate is {:.3f} s old (deadline {:.3f} s)", target_age_s,
                            options_.target_deadline_s),
                diag);
  }
  if (target_age_s < -options_.future_tolerance_s) {
    return stop(OrbitReason::kTargetFromFuture,
                fmt::format("target estimate is stamped {:.3f} s in the future (tolerance {:.3f} s)", -target_age_s,
                            options_.future_tolerance_s),
                diag);
  }
  const bool recovering = target.state == TargetTrack::kLost;
  if (target.state == TargetTrack::kTracking)
    last_tracked_ = Tracked{target.position_world_m, target.velocity_world_mps.allFinite()
                                                         ? target.velocity_world_mps
                                                         : Eigen::Vector2d::Zero().eval(),
                            target.stamp};

  // ---- seed 000 §III-B.1-2: desired yaw ----
  const double c = std::cos(own.yaw_rad), s = std::sin(own.yaw_rad);
  const Eigen::Vector2d camera_m(own.x_m + c * options_.mount.forward_m - s * options_.mount.left_m,
                                 own.y_m + s * options_.mount.forward_m + c * options_.mount.left_m);
  diag.target_world_m = target.position_world_m;
  const Eigen::Vector2d to_target = target.position_world_m - camera_m;
  diag.distance_planar_m = to_target.norm();
  diag.theta_target_rad = std::atan2(to_target.y(), to_target.x());
  diag.theta_orbit_rad = wrap_angle(diag.theta_target_rad - options_.mount.yaw_offset_rad);
  const double axis_rad = own.yaw_rad + options_.mount.yaw_offset_rad;
  const double depth_m = to_target.dot(Eigen::Vector2d(std::cos(axis_rad), std::sin(axis_rad)));
  diag.target_bearing_in_camera_rad = angle_diff(diag.theta_target_rad, axis_rad);
  diag.depth_fallback = !(depth_m >= options_.min_depth_m);
  diag.distance_optical_m = diag.depth_fallback ? std::max(diag.distance_planar_m, options_.min_depth_m) : depth_m;

  diag.target_height_used_m = options_.target_height_m;
  if (options_.use_estimated_height && std::isfinite(target.height_m) &&
      target.height_m >= options_.min_estimated_height_m && target.height_m <= options_.max_estimated_height_m) {
    diag.target_height_used_m = target.height_m;
    diag.height_from_estimate = true;
  }
  diag.desired_distance_m = options_.desired_distance_m(diag.target_height_used_m);            // eq. 3
  // Keep off a dropped robot (keep_off.hpp): pass it outside the orbit.
  std::vector<Eigen::Vector2d> obstacles_m;
  for (const auto& name : diag.team.obstacles) {
    const auto& p = inputs.neighbours.at(name).pose;
    obstacles_m.emplace_back(p.x_m, p.y_m);
  }
  double orbit_distance_m = diag.desired_distance_m;
  if (!obstacles_m.empty()) {
    const KeepOffShift shift = keep_off_desired_distance(
        Eigen::Vector2d(own.x_m, own.y_m), target.position_world_m, obstacles_m, diag.desired_distance_m,
        options_.obstacle_clearance_m, options_.obstacle_lookahead_rad, options_.obstacle_behind_rad,
        options_.mount.yaw_offset_rad > 0.0 ? 1 : -1, options_.obstacle_max_inside_m);
    if (shift.obstacle >= 0) {
      orbit_distance_m = shift.desired_distance_m;
      diag.team.shifted_by = diag.team.obstacles[static_cast<std::size_t>(shift.obstacle)];
      diag.team.orbit_shift_m = orbit_distance_m - diag.desired_distance_m;
    }
  }
  diag.predicted_ratio = options_.camera.fy_px() * diag.target_height_used_m /
                         (diag.distance_optical_m * options_.camera.height_px);
  diag.rho = blend_weight(orbit_distance_m, diag.distance_optical_m, options_.rho_min, options_.rho_gain);  // eq. 2
  diag.theta_desired_unclamped_rad = desired_yaw_rad(diag.theta_target_rad, diag.theta_orbit_rad, diag.rho);  // eq. 1
  const double half_width = 0.5 * options_.camera.horizontal_fov_rad() - options_.fov_margin_rad;
  if (!recovering) choose_neighbour(inputs, own, now, diag);

  // ---- the robots around (keep_off.hpp): what is in the path, and whether to back up ----
  std::vector<Eigen::Vector2d> others_m = obstacles_m;  // obstacles first: index < size() is one
  std::vector<std::string> names = diag.team.obstacles;
  for (const auto& [name, sp] : inputs.neighbours) {
    if (name == options_.self_name || dropped_.count(name) > 0 || !pose_fresh(sp, now)) continue;
    if (std::find(names.begin(), names.end(), name) != names.end()) continue;
    others_m.emplace_back(sp.pose.x_m, sp.pose.y_m);
    names.push_back(name);
  }
  const PathLimit ahead =
      path_speed_limit(own, others_m, options_.obstacle_stop_m, options_.obstacle_slow_m, options_.max_speed_mps);
  double leader_v_mps = 0.0;
  update_backing(inputs, own, now, half_width, recovering, obstacles_m, ahead, leader_v_mps, diag);
  // Driving backwards: away from an obstacle, or with the neighbour ahead when Table I about its
  // speed is negative (a 0.02 m/s hysteresis, so a leader at rest does not flip the heading).
  bool backing = !diag.team.backing_from.empty() && !diag.team.backing_with_neighbour;
  if (diag.team.backing_with_neighbour) {
    const double follow_mps =
        table_one_speed(diag.neighbour.distance_m, diag.neighbour.desired_distance_m, diag.neighbour.ahead,
                        leader_v_mps, options_.speed_adjust_mps, options_.neighbour_deadband_m,
                        options_.neighbour_ramp_m)
            .speed_mps;
    backing = follow_mps < (was_backing_ ? kReverseHysteresisMps : -kReverseHysteresisMps);
  }
  // The yaw PID's integral holds the orbit's turn rate, whose sign flips with the direction of
  // travel: forget it when the robot starts or stops backing up (it overshoots the FOV clamp else).
  // Turning to the new heading (up to 2·half width away) is done first, on the spot: driving
  // while the heading swings moves θ_O with it and the yaw PID overshoots the FOV clamp.
  // A robot backing up with its neighbour does not stop to turn: it would lose the spacing.
  if (backing != was_backing_) {
    yaw_pid_.reset();
    aligning_ = !diag.team.backing_with_neighbour;
  }
  was_backing_ = backing;

  // Backing up, the velocity points the other way: eq. 1's θ_D mirrored about θ_O keeps the same
  // radial correction (and the same FOV clamp keeps the target in view).
  // Backing up with the neighbour ahead, without the turn on the spot that would lose the
  // spacing: along the tangent (θ_O), so the heading swings at most half the clamp's width.
  const double theta_d = !backing ? diag.theta_desired_unclamped_rad
                         : diag.team.backing_with_neighbour
                             ? diag.theta_orbit_rad
                             : wrap_angle(2.0 * diag.theta_orbit_rad - diag.theta_desired_unclamped_rad);
  const FovClampResult clamped = clamp_to_fov(theta_d, diag.theta_orbit_rad, half_width);
  diag.theta_desired_rad = clamped.yaw_rad;
  diag.clamp = clamped.side;
  diag.yaw_error_rad = angle_diff(diag.theta_desired_rad, own.yaw_rad);

  // ---- yaw rate: PID toward θ_D ----
  // Turning on the spot (aligning_): P only, so the step of up to 2·half width does not wind the
  // integral up into an overshoot past the clamp.
  if (aligning_) yaw_pid_.reset();
  diag.yaw_pid = yaw_pid_.update(diag.yaw_error_rad, dt_s);
  double omega = diag.yaw_pid.output;
  if (options_.max_angular_accel_rad_s2 > 0.0 && dt_s > 0.0) {
    const double step_rad_s = options_.max_angular_accel_rad_s2 * dt_s;
    omega = std::clamp(omega, omega_command_rad_s_ - step_rad_s, omega_command_rad_s_ + step_rad_s);
  }
  omega = std::clamp(omega, -options_.max_omega_rad_s, options_.max_omega_rad_s);

  // ---- forward speed: Table I (seed 000 §III-B.3), smoothed ----
  double v_desired = options_.recovery_speed_mps;
  if (!recovering) {
    // Passing an obstacle, and coming back in after it (or whenever the robot is outside d̂_T with
    // a dropped robot about): pass_speed_mps, so the excursion lasts less time (OrbitOptions).
    const bool shifted = !diag.team.shifted_by.empty();
    const bool outside = diag.distance_optical_m > diag.desired_distance_m + options_.pass_return_m;
    const bool pace = diag.team.backing_from.empty() && !diag.team.obstacles.empty() && (shifted || outside);
    diag.team.pass_pace = pace;
    double nominal_mps = pace ? options_.pass_speed_mps : options_.nominal_speed_mps;
    if (pace && !diag.neighbour.name.empty() && diag.neighbour.ahead) {
      const auto st = inputs.neighbour_states.find(diag.neighbour.name);
      if (st != inputs.neighbour_states.end() && to_seconds(now - st->second.stamp) <= options_.neighbour_timeout_s)
        nominal_mps = std::clamp(st->second.v_mps, options_.nominal_speed_mps, options_.pass_speed_mps);
    }
    TableISpeed rule{TableIRule::kNoNeighbour, nominal_mps};
    if (!diag.neighbour.name.empty()) {
      // Backing up with the neighbour ahead: Table I about its (negative) speed instead of the
      // nominal one, so the spacing is kept while both back up.
      rule = table_one_speed(diag.neighbour.distance_m, diag.neighbour.desired_distance_m, diag.neighbour.ahead,
                             diag.team.backing_with_neighbour ? leader_v_mps : nominal_mps,
                             options_.speed_adjust_mps, options_.neighbour_deadband_m, options_.neighbour_ramp_m);
    }
    diag.rule = rule.rule;
    v_desired = backing && !diag.team.backing_with_neighbour ? -options_.backup_speed_mps : rule.speed_mps;
  } else {
    diag.neighbour.note = "not used while recovering";
  }
  if (aligning_ && std::abs(diag.yaw_error_rad) < kAlignedRad) aligning_ = false;
  if (aligning_) v_desired = 0.0;
  if (options_.slow_down_with_yaw_error) v_desired *= std::max(0.0, std::cos(diag.yaw_error_rad));
  const double v_min = backing ? -options_.max_speed_mps : options_.min_speed_mps;
  v_desired = std::clamp(v_desired, v_min, options_.max_speed_mps);
  diag.speed_desired_mps = v_desired;
  diag.speed_pid = speed_pid_.update(v_desired - v_command_mps_, dt_s);
  if (!diag.speed_pid.reset && dt_s > 0.0) v_command_mps_ += diag.speed_pid.output * dt_s;
  v_command_mps_ = std::clamp(v_command_mps_, v_min, options_.max_speed_mps);
  // Safety (keep_off.hpp): brake for any robot in the path — obstacles and live neighbours alike;
  // backwards, for any robot behind. Applied to the command itself, not through the speed
  // smoothing: braking must not lag.
  if (ahead.obstacle >= 0 && ahead.speed_limit_mps < v_command_mps_) {
    v_command_mps_ = ahead.speed_limit_mps;  // below min_speed_mps too: braking wins
    diag.team.limited_by = names[static_cast<std::size_t>(ahead.obstacle)];
    diag.team.speed_limit_mps = ahead.speed_limit_mps;
  }
  if (v_command_mps_ < 0.0) {
    const geometry::Pose2D reversed{own.x_m, own.y_m, wrap_angle(own.yaw_rad + kPi)};
    const PathLimit behind = path_speed_limit(reversed, others_m, options_.obstacle_stop_m, options_.obstacle_slow_m,
                                              options_.max_speed_mps);
    if (behind.obstacle >= 0 && behind.speed_limit_mps < -v_command_mps_) {
      v_command_mps_ = -behind.speed_limit_mps;
      diag.team.limited_by = names[static_cast<std::size_t>(behind.obstacle)];
      diag.team.speed_limit_mps = behind.speed_limit_mps;
    }
  }
  omega_command_rad_s_ = omega;

  OrbitCommand cmd;
  cmd.v_mps = v_command_mps_;
  cmd.omega_rad_s = omega;
  cmd.mode = recovering ? OrbitMode::kRecovering : OrbitMode::kOrbiting;
  cmd.reason = recovering ? OrbitReason::kTargetLost : OrbitReason::kOrbiting;
  cmd.detail = recovering ? fmt::format("target lost: recovering toward its last known position ({:.2f}, {:.2f})",
                                        target.position_world_m.x(), target.position_world_m.y())
                          : fmt::format("orbiting: d_T {:.2f} m (desired {:.2f} m), rule {}", diag.distance_optical_m,
                                        diag.desired_distance_m, to_string(diag.rule));
  if (!diag.team.dropped.empty()) cmd.detail += "; dropped " + diag.team.note;
  if (!diag.team.shifted_by.empty()) {
    cmd.detail += fmt::format("; passing {} {} ({:+.2f} m)", diag.team.shifted_by,
                              diag.team.orbit_shift_m < 0.0 ? "inside" : "outside", diag.team.orbit_shift_m);
  }
  if (!diag.team.backing_from.empty()) {
    cmd.detail += !diag.team.backing_with_neighbour
                      ? fmt::format("; backing up from {} ({:.2f} m/s)", diag.team.backing_from, cmd.v_mps)
                  : cmd.v_mps < 0.0 ? fmt::format("; backing up with {} ({:.2f} m/s)", diag.team.backing_from, cmd.v_mps)
                                    : fmt::format("; pacing {}, which is blocked ({:.2f} m/s)", diag.team.backing_from,
                                                  cmd.v_mps);
  }
  if (!diag.team.limited_by.empty()) {
    cmd.detail += fmt::format("; braking for {} ({:.2f} m/s)", diag.team.limited_by, diag.team.speed_limit_mps);
  }
  cmd.diag = std::move(diag);
  return cmd;
}

}  // namespace encircle::orbit_controller
