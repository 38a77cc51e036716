#include "encircle/tracker_eval/scenario.hpp"

#include <cmath>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"

namespace encircle::tracker_eval {

const char* to_string(ScenarioKind kind) {
  switch (kind) {
    case ScenarioKind::kOrbit:
      return "orbit";
    case ScenarioKind::kStaticCrossing:
      return "static";
    case ScenarioKind::kTwoRobots:
      return "two_robots";
  }
  return "?";
}

std::optional<ScenarioKind> parse_scenario(const std::string& name) {
  for (const auto k :
       {ScenarioKind::kOrbit, ScenarioKind::kStaticCrossing, ScenarioKind::kTwoRobots}) {
    if (name == to_string(k)) return k;
  }
  return std::nullopt;
}

void ScenarioOptions::validate() const {
  OptionChecker c("tracker_eval.scenario");
  c.in("frames", frames, 1, 100000);
  c.finite("fps", fps).gt("fps", fps, 0.0).le("fps", fps, 1000.0);
  c.in("world_steps_per_frame", world_steps_per_frame, 1, 1000);
  c.finite("target_speed_mps", target_speed_mps).ge("target_speed_mps", target_speed_mps, 0.0);
  c.finite("robot_speed_mps", robot_speed_mps).ge("robot_speed_mps", robot_speed_mps, 0.0);
  c.finite("orbit_radius_m", orbit_radius_m).gt("orbit_radius_m", orbit_radius_m, 0.3);
  c.finite("two_robot_separation_rad", two_robot_separation_rad)
      .gt("two_robot_separation_rad", two_robot_separation_rad, 0.0)
      .lt("two_robot_separation_rad", two_robot_separation_rad, 2.0 * kPi);
  c.finite("crossing_start_x_m", crossing_start_x_m);
  c.finite("noise_sigma_dn", noise_sigma_dn);
  c.finite("exposure_time_s", exposure_time_s).ge("exposure_time_s", exposure_time_s, 0.0);
  c.throw_if_any();
}

sim_camera::SceneOptions scenario_scene_options(std::uint64_t texture_seed) {
  sim_camera::SceneOptions s;
  s.texture_seed = texture_seed;
  s.markers.clear();
  return s;
}

geometry::Twist2D orbit_command(const geometry::Pose2D& robot, const world_sim::TargetTruth& target,
                                double radius_m, double speed_mps) {
  // Gains: heading error → turn rate, 2 /s; radial error → heading offset, atan(1.5 · e) (a
  // 0.1 m error turns the robot 8.5° inwards). Smooth enough at 30 Hz; the evaluation only
  // needs the target in view and an orbit-like camera motion, not a tuned controller.
  constexpr double kHeadingGainPerS = 2.0;
  constexpr double kRadialGainPerM = 1.5;
  const double dx = robot.x_m - target.pose.x_m;
  const double dy = robot.y_m - target.pose.y_m;
  const double d = std::hypot(dx, dy);
  const double phi = std::atan2(dy, dx);
  // Counter-clockwise tangent with the centre on the left (the camera looks 90° left).
  const double heading_des = phi + kPi / 2.0 + std::atan(kRadialGainPerM * (d - radius_m));
  const double err = angle_diff(heading_des, robot.yaw_rad);
  const double c = std::cos(robot.yaw_rad), s = std::sin(robot.yaw_rad);
  const double v_target_along = target.velocity_mps.x() * c + target.velocity_mps.y() * s;
  geometry::Twist2D cmd;
  cmd.v_mps = speed_mps + v_target_along;
  cmd.omega_rad_s = cmd.v_mps / radius_m + kHeadingGainPerS * err;
  return cmd;
}

namespace {

world_sim::WorldOptions world_options(const ScenarioOptions& o) {
  world_sim::WorldOptions w;
  w.step_s = 1.0 / (o.fps * o.world_steps_per_frame);
  w.command_timeout_s = std::max(0.5, 3.0 / o.fps);
  w.target.speed_mps = o.target_speed_mps;
  const double R = o.orbit_radius_m;
  switch (o.kind) {
    case ScenarioKind::kOrbit:
      w.robot_names = {"r1"};
      // Target on the seed 000 §IV-B rectangle from (0, 0) heading +x; the robot on the orbit
      // below it, heading +x, camera looking +y at the target.
      w.placement.explicit_poses = {geometry::Pose2D{0.0, -R, 0.0}};
      break;
    case ScenarioKind::kStaticCrossing:
      w.robot_names = {"r1"};
      w.target.start = geometry::Pose2D{o.crossing_start_x_m, 0.0, 0.0};
      w.placement.explicit_poses = {geometry::Pose2D{0.0, -R, 0.0}};
      break;
    case ScenarioKind::kTwoRobots: {
      w.robot_names = {"r1", "r2"};
      const double a0 = -kPi / 2.0;
      const double a1 = a0 + o.two_robot_separation_rad;
      w.placement.explicit_poses = {
          geometry::Pose2D{R * std::cos(a0), R * std::sin(a0), a0 + kPi / 2.0},
          geometry::Pose2D{R * std::cos(a1), R * std::sin(a1), wrap_angle(a1 + kPi / 2.0)}};
      break;
    }
  }
  return w;
}

sim_camera::RendererOptions renderer_options(const ScenarioOptions& o) {
  sim_camera::RendererOptions r;
  r.colour = o.colour;
  r.noise_sigma_dn = o.noise_sigma_dn;
  r.exposure_time_s = o.exposure_time_s;
  r.seed = o.seed;
  return r;
}

}  // namespace

RenderedScenario::RenderedScenario(const sim_camera::Scene& scene, const ScenarioOptions& options)
    : options_(options) {
  options_.validate();
  world_ = std::make_unique<world_sim::World>(world_options(options_));
  renderer_ = std::make_unique<sim_camera::Renderer>(scene, renderer_options(options_));
}

RenderedScenario::~RenderedScenario() = default;

void RenderedScenario::command_robots() {
  if (options_.kind == ScenarioKind::kStaticCrossing) return;  // never commanded: stands still
  const auto g = world_->truth();
  for (const auto& r : g.robots) {
    const auto cmd =
        orbit_command(r.pose, g.target, options_.orbit_radius_m, options_.robot_speed_mps);
    world_->set_command(r.name, cmd.v_mps, cmd.omega_rad_s, world_->now());
  }
}

bool RenderedScenario::next(ScenarioFrame& out) {
  if (index_ >= options_.frames) return false;
  if (index_ > 0) {
    // One command per frame (a 30 Hz controller), held over the frame's world steps.
    command_robots();
    for (int i = 0; i < options_.world_steps_per_frame; ++i) world_->step();
  }
  out.index = index_;
  out.time = world_->now();
  out.truth = world_->truth();
  out.inputs = sim_camera::FrameInputs{};
  out.inputs.target = out.truth.target.pose;
  for (std::size_t i = 1; i < out.truth.robots.size(); ++i) {
    out.inputs.other_robots.push_back(out.truth.robots[i].pose);
  }
  const Eigen::Isometry3d T_world_camera = out.truth.robots.front().T_world_camera;
  out.inputs.previous = previous_;
  out.frame = renderer_->render(T_world_camera, out.inputs, out.time);
  previous_ = sim_camera::FrameInputs::Previous{T_world_camera, out.time};
  ++index_;
  return true;
}

}  // namespace encircle::tracker_eval
