#include "encircle/world_sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "encircle/core/check.hpp"

namespace encircle::world_sim {

void PlacementOptions::validate() const {
  OptionChecker c("world_sim.placement");
  for (const auto& p : explicit_poses) {
    c.require(std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.yaw_rad), "explicit_poses",
              "every pose must be finite");
  }
  if (look_at) c.finite("look_at.x", look_at->x()).finite("look_at.y", look_at->y());
  c.gt("desired_ratio", desired_ratio, 0.0).le("desired_ratio", desired_ratio, 1.0);
  c.gt("neighbour_angle_rad", neighbour_angle_rad, 0.0).lt("neighbour_angle_rad", neighbour_angle_rad, bound(kPi, "pi"));
  if (standoff_m) c.gt("standoff_m", *standoff_m, 0.0).finite("standoff_m", *standoff_m);
  if (spacing_m) c.gt("spacing_m", *spacing_m, 0.0).finite("spacing_m", *spacing_m);
  c.finite("line_heading_rad", line_heading_rad);
  c.throw_if_any();
}

void WorldOptions::validate() const {
  OptionChecker c("world_sim");
  c.require(!robot_names.empty(), "robot_names", "must name at least one robot");
  std::set<std::string> seen;
  std::string repeated;
  bool empty_name = false;
  for (const auto& n : robot_names) {
    empty_name = empty_name || n.empty();
    if (!seen.insert(n).second) repeated += (repeated.empty() ? "'" : ", '") + n + "'";
  }
  c.require(!empty_name, "robot_names", "names must not be empty");
  c.require(repeated.empty(), "robot_names", "no name may appear twice", "repeated: " + repeated);
  // (0, 0.1 s]: the step must resolve the 20 Hz commands and the 0.5 m/s^2 acceleration limits.
  c.in_open_closed("step_s", step_s, 0.0, 0.1);
  c.gt("command_timeout_s", command_timeout_s, 0.0).finite("command_timeout_s", command_timeout_s);
  c.ge("robot_radius_m", robot_radius_m, 0.0).finite("robot_radius_m", robot_radius_m);
  c.finite("room.x_min_m", room.x_min_m).finite("room.x_max_m", room.x_max_m);
  c.finite("room.y_min_m", room.y_min_m).finite("room.y_max_m", room.y_max_m);
  c.require(room.x_min_m < room.x_max_m, "room", "x_min_m must be < x_max_m");
  c.require(room.y_min_m < room.y_max_m, "room", "y_min_m must be < y_max_m");
  c.gt("room.wall_height_m", room.wall_height_m, 0.0)
      .finite("room.wall_height_m", room.wall_height_m);
  c.finite("mount.yaw_offset_rad", mount.yaw_offset_rad).finite("mount.height_m", mount.height_m);
  c.finite("mount.forward_m", mount.forward_m).finite("mount.left_m", mount.left_m);
  c.finite("mount.pitch_up_rad", mount.pitch_up_rad);
  c.gt("target_model.height_m", target_model.height_m, 0.0).finite("target_model.height_m", target_model.height_m);
  c.gt("target_model.radius_m", target_model.radius_m, 0.0).finite("target_model.radius_m", target_model.radius_m);
  c.ge("target_model.faces", target_model.faces, 3);
  c.require(placement.explicit_poses.empty() || placement.explicit_poses.size() == robot_names.size(),
            "placement.explicit_poses", "must be empty or give one pose per robot",
            std::to_string(placement.explicit_poses.size()) + " poses for " + std::to_string(robot_names.size()) +
                " robots");
  for (const auto* list : {&holonomic_robots, &pan_robots}) {
    std::string unknown;
    for (const auto& n : *list) {
      if (seen.count(n) == 0) unknown += (unknown.empty() ? "'" : ", '") + n + "'";
    }
    c.require(unknown.empty(), list == &holonomic_robots ? "holonomic_robots" : "pan_robots",
              "each must be one of robot_names", "not " + unknown);
  }
  c.nested([&] { camera.validate("world_sim.camera"); });
  c.nested([&] { limits.validate(); });
  c.nested([&] { target.validate(); });
  c.nested([&] { placement.validate(); });
  c.nested([&] { holonomic.validate(); });
  c.nested([&] { pan.validate(); });
  c.throw_if_any();
}

std::vector<geometry::Pose2D> initial_robot_poses(const WorldOptions& o,
                                                  const geometry::Pose2D& target_start) {
  const std::size_t n = o.robot_names.size();
  std::vector<geometry::Pose2D> poses;
  if (!o.placement.explicit_poses.empty()) {
    poses = o.placement.explicit_poses;
  } else {
    const PlacementOptions& p = o.placement;
    // seed 000 eq. 3 (d̂_T = f·H_T/h_D) and eq. 4 (d̂_N = 2·d̂_T·sin(θ_N/2)).
    const double standoff = p.standoff_m.value_or(
        geometry::desired_target_distance_m(o.camera, o.target_model.height_m, p.desired_ratio));
    const double spacing = p.spacing_m.value_or(2.0 * standoff * std::sin(0.5 * p.neighbour_angle_rad));
    const Eigen::Vector2d look = p.look_at.value_or(Eigen::Vector2d(target_start.x_m, target_start.y_m));
    const Eigen::Vector2d along(std::cos(p.line_heading_rad), std::sin(p.line_heading_rad));
    const Eigen::Vector2d right(along.y(), -along.x());
    const Eigen::Vector2d centre = look + standoff * right;
    for (std::size_t i = 0; i < n; ++i) {
      const double offset = (static_cast<double>(i) - 0.5 * static_cast<double>(n - 1)) * spacing;
      const Eigen::Vector2d q = centre + offset * along;
      double yaw = p.line_heading_rad;
      if (p.aim_cameras) yaw = std::atan2(look.y() - q.y(), look.x() - q.x()) - o.mount.yaw_offset_rad;
      poses.push_back({q.x(), q.y(), wrap_angle(yaw)});
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double clearance = o.room.distance_to_walls_m(poses[i].x_m, poses[i].y_m) - o.robot_radius_m;
    if (clearance < 0.0) {
      throw InvalidArgument("world_sim.placement: robot '" + o.robot_names[i] + "' would start at (" +
                            std::to_string(poses[i].x_m) + ", " + std::to_string(poses[i].y_m) +
                            "), outside the room or in a wall");
    }
  }
  return poses;
}

namespace {
const WorldOptions& validated(const WorldOptions& o) {
  o.validate();
  return o;
}
}  // namespace

World::World(WorldOptions options)
    : options_(std::move(options)),
      path_(validated(options_).target, options_.room),
      step_(seconds_to_duration(options_.step_s)),
      now_(options_.start_time) {
  if (step_.count() <= 0) throw InvalidArgument("world_sim.step_s: rounds to 0 ns");
  const auto poses = initial_robot_poses(options_, path_.start_pose());
  const auto listed = [](const std::vector<std::string>& names, const std::string& n) {
    return std::find(names.begin(), names.end(), n) != names.end();
  };
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const auto& p = poses[i];
    Robot r{p, {}, {}, std::nullopt, std::nullopt, false, std::nullopt, std::nullopt};
    if (listed(options_.holonomic_robots, options_.robot_names[i])) {
      r.body.emplace(options_.holonomic, p.x_m, p.y_m, p.yaw_rad);
    }
    if (listed(options_.pan_robots, options_.robot_names[i])) r.pan.emplace(options_.pan, 0.0);
    robots_.push_back(std::move(r));
  }
  diagnostics_.robots.resize(robots_.size());
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    diagnostics_.robots[i].min_wall_clearance_m =
        options_.room.distance_to_walls_m(robots_[i].pose.x_m, robots_[i].pose.y_m) - options_.robot_radius_m;
  }
}

int World::robot_index(std::string_view name) const {
  for (std::size_t i = 0; i < options_.robot_names.size(); ++i) {
    if (options_.robot_names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

World::Robot& World::robot_named(std::string_view name, const char* what) {
  const int idx = robot_index(name);
  if (idx < 0) throw InvalidArgument(std::string("world_sim.") + what + ": unknown robot '" + std::string(name) + "'");
  return robots_[static_cast<std::size_t>(idx)];
}

PoseCommandStatus World::set_pose_command(std::string_view robot, double x_m, double y_m, double lift_m,
                                          double yaw_rad) {
  Robot& r = robot_named(robot, "set_pose_command");
  if (!r.body) {
    throw InvalidArgument("world_sim.set_pose_command: robot '" + std::string(robot) +
                          "' is not holonomic (it takes velocity commands)");
  }
  RobotCounters& k = diagnostics_.robots[static_cast<std::size_t>(robot_index(robot))];
  const auto status = r.body->command(x_m, y_m, lift_m, yaw_rad);
  ++(status == PoseCommandStatus::kAccepted ? k.pose_commands_accepted : k.pose_commands_refused);
  return status;
}

PanCommandStatus World::set_pan_command(std::string_view robot, double angle_rad, double max_speed_rad_s) {
  Robot& r = robot_named(robot, "set_pan_command");
  if (!r.pan) {
    throw InvalidArgument("world_sim.set_pan_command: robot '" + std::string(robot) + "' has no pan joint");
  }
  RobotCounters& k = diagnostics_.robots[static_cast<std::size_t>(robot_index(robot))];
  const auto status = r.pan->command(angle_rad, max_speed_rad_s);
  ++(status == PanCommandStatus::kAccepted ? k.pan_commands_accepted : k.pan_commands_refused);
  return status;
}

CommandStatus World::set_command(std::string_view robot, double v_mps, double omega_rad_s, Time stamp) {
  const int idx = robot_index(robot);
  if (idx < 0) throw InvalidArgument("world_sim.set_command: unknown robot '" + std::string(robot) + "'");
  Robot& r = robots_[static_cast<std::size_t>(idx)];
  if (r.body) {
    throw InvalidArgument("world_sim.set_command: robot '" + std::string(robot) +
                          "' is holonomic (it takes pose commands)");
  }
  RobotCounters& k = diagnostics_.robots[static_cast<std::size_t>(idx)];
  if (r.last_command_stamp && stamp < *r.last_command_stamp) {
    ++k.commands_out_of_order;
    return CommandStatus::kOutOfOrder;
  }
  r.last_command_stamp = stamp;
  if (!std::isfinite(v_mps) || !std::isfinite(omega_rad_s)) {
    // Garbage in: never drive on it, and do not keep driving on the previous command either.
    r.command = {};
    r.command_stamp.reset();
    ++k.commands_rejected_nonfinite;
    return CommandStatus::kRejectedNonFinite;
  }
  const geometry::Twist2D asked{v_mps, omega_rad_s};
  r.command = saturate_twist(asked, options_.limits);
  r.command_stamp = stamp;
  ++k.commands_accepted;
  if (r.command.v_mps != asked.v_mps || r.command.omega_rad_s != asked.omega_rad_s) {
    ++k.commands_saturated;
    return CommandStatus::kSaturated;
  }
  return CommandStatus::kAccepted;
}

void World::step() {
  const double dt = to_seconds(step_);
  const double timeout = options_.command_timeout_s;
  const double r_body = options_.robot_radius_m;
  const geometry::Room& room = options_.room;
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    Robot& r = robots_[i];
    RobotCounters& k = diagnostics_.robots[i];
    // A stale command is never executed (the base adapter does the same): decelerate to a stop.
    r.command_fresh = r.command_stamp && to_seconds(now_ - *r.command_stamp) <= timeout;
    if (r.pan) r.pan->step(dt);
    if (r.body) {
      // A holonomic body has no velocity command to go stale: it holds its last pose goal.
      r.command_fresh = true;
      r.body->step(dt);
      r.pose = {r.body->x_m(), r.body->y_m(), r.body->yaw_rad()};
      const double c = std::cos(r.pose.yaw_rad), sn = std::sin(r.pose.yaw_rad);
      r.velocity = {c * r.body->vx_mps() + sn * r.body->vy_mps(), r.body->yaw_rate_rad_s()};
    } else {
      if (!r.command_fresh) ++k.stale_steps;
      const geometry::Twist2D target = r.command_fresh ? r.command : geometry::Twist2D{};
      r.velocity = accelerate_towards(r.velocity, target, options_.limits, dt);
      r.pose = integrate_unicycle(r.pose, r.velocity, dt);
    }
    if (options_.walls_block_robots) {
      // The body cannot pass a wall: hold it at the wall (its wheels keep turning).
      r.pose.x_m = std::clamp(r.pose.x_m, std::min(room.x_min_m + r_body, 0.5 * (room.x_min_m + room.x_max_m)),
                              std::max(room.x_max_m - r_body, 0.5 * (room.x_min_m + room.x_max_m)));
      r.pose.y_m = std::clamp(r.pose.y_m, std::min(room.y_min_m + r_body, 0.5 * (room.y_min_m + room.y_max_m)),
                              std::max(room.y_max_m - r_body, 0.5 * (room.y_min_m + room.y_max_m)));
    }
    const double clearance = room.distance_to_walls_m(r.pose.x_m, r.pose.y_m) - r_body;
    if (clearance <= 1e-12) ++k.wall_contact_steps;
    k.min_wall_clearance_m = std::min(k.min_wall_clearance_m, clearance);
    // Held at a wall: the body stays where the wall let it be (its goal is kept).
    if (r.body) r.body->place(r.pose.x_m, r.pose.y_m);
  }
  now_ += step_;
  ++diagnostics_.steps;
}

int World::step_to(Time t) {
  int n = 0;
  while (now_ + step_ <= t) {
    step();
    ++n;
  }
  return n;
}

GroundTruth World::truth() const {
  GroundTruth g;
  g.stamp = now_;
  g.target_model = options_.target_model;
  g.room = options_.room;
  g.camera = options_.camera;
  g.mount = options_.mount;
  const TargetState ts = path_.at(to_seconds(now_ - options_.start_time));
  g.target = {ts.pose, ts.velocity_mps, ts.progress, ts.completed, ts.moving};
  g.robots.reserve(robots_.size());
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    const Robot& r = robots_[i];
    RobotTruth rt;
    rt.name = options_.robot_names[i];
    rt.pose = r.pose;
    geometry::CameraMount mount = options_.mount;
    if (r.pan) {
      rt.has_pan = true;
      rt.pan_rad = r.pan->angle_rad();
      rt.pan_target_rad = r.pan->target_rad();
      rt.pan_rate_rad_s = r.pan->rate_rad_s();
      rt.pan_moving = r.pan->moving();
      mount.yaw_offset_rad += rt.pan_rad;
    }
    rt.T_world_camera = geometry::camera_pose_in_world(r.pose, mount);
    if (r.body) {
      rt.holonomic = true;
      rt.lift_m = r.body->lift_m();
      rt.T_world_camera.translation().z() += rt.lift_m;
    }
    rt.velocity = r.velocity;
    rt.command_fresh = r.command_fresh;
    rt.wall_clearance_m = options_.room.distance_to_walls_m(r.pose.x_m, r.pose.y_m) - options_.robot_radius_m;
    rt.distance_to_target_m = std::hypot(r.pose.x_m - ts.pose.x_m, r.pose.y_m - ts.pose.y_m);
    rt.nearest_robot_distance_m = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < robots_.size(); ++j) {
      if (j == i) continue;
      rt.nearest_robot_distance_m = std::min(
          rt.nearest_robot_distance_m, std::hypot(r.pose.x_m - robots_[j].pose.x_m, r.pose.y_m - robots_[j].pose.y_m));
    }
    rt.sees_whole_target = geometry::sees_whole_target(options_.camera, rt.T_world_camera, ts.pose,
                                                       options_.target_model);
    rt.target_image_height_px = geometry::target_image_height_px(options_.camera, rt.T_world_camera,
                                                                 ts.pose, options_.target_model);
    if (rt.sees_whole_target) ++g.num_cameras_seeing_whole_target;
    g.robots.push_back(std::move(rt));
  }
  return g;
}

}  // namespace encircle::world_sim
