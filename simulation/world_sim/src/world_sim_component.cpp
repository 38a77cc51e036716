// world_sim component: binds the world simulator core (world.hpp, reference_source.hpp) to topics.
//   reads  rt/<r>/cmd_vel             geometry_msgs/Twist     (command)  — one per robot
//   writes rt/sim/ground_truth        encircle::msg::GroundTruth (truth)
//   writes rt/<r>/pose                PoseWithCovarianceStamped  (state) — reference pose source
//   writes rt/slam/dynamic_points     encircle::msg::DynamicPoints (state) — reference pose source
//   reads  rt/<r>/goal_pose           geometry_msgs/PoseStamped (state) — holonomic bodies
//                                     instead of cmd_vel (seed 001 §11): x, y on the floor, z = lift
//   reads  rt/<r>/pan/command         encircle::msg::PanCommand (command) — robots with a pan joint
//   writes rt/<r>/pan/state           encircle::msg::PanState (state)     — (seed 001 §12)
//   writes rt/<r>/pose                PoseWithCovarianceStamped (state) — mocap pose source
//   writes rt/<r>/camera/pose         PoseWithCovarianceStamped (state) — mocap on the camera rig
// The reference pose source stands in for CoSLAM (seed 000 §III-A) until it runs: disable it with
// reference: false when a real SLAM publishes those topics. The mocap pose source (mocap: true)
// stands in for OptiTrack (seed 001 §4): the true base pose and the true camera pose (optical
// frame, through mount, pan and lift) at mocap_period_s, with Gaussian noise of the given sigmas.
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <random>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/runtime/registry.hpp"
#include "encircle/world_sim/reference_source.hpp"
#include "encircle/world_sim/world.hpp"

namespace encircle::world_sim {
namespace {

struct WorldSimParams {
  std::vector<std::string> robots{"r1", "r2"};
  double step_s = 0.01;
  double truth_period_s = 0.05;
  double command_timeout_s = 0.5;
  // Create 1 limits
  double max_speed_mps = 0.5;
  double max_wheel_speed_mps = 0.5;
  double wheel_base_m = 0.26;
  double max_omega_rad_s = 2.0;
  double max_linear_accel_mps2 = 0.5;
  double max_angular_accel_rad_s2 = 2.0;
  // target
  std::string target_path = "rectangle";
  double target_speed_mps = 0.06;
  double target_start_delay_s = 0.0;
  int target_laps = 1;
  double rectangle_length_m = 3.0;
  double rectangle_width_m = 1.0;
  std::int64_t random_walk_seed = 1;
  double target_height_m = 0.86;
  double target_radius_m = 0.2;
  // camera and placement
  double fx_px = 643.0;
  double camera_height_m = 0.45;
  double desired_ratio = 0.6;
  double neighbour_angle_deg = 30.0;
  std::vector<std::vector<double>> initial_poses;  // [x_m, y_m, yaw_deg] per robot
  std::vector<double> look_at;                     // [x_m, y_m] the start cameras aim at; empty: target start
  // run end
  bool stop_when_path_completed = true;
  double end_delay_s = 2.0;
  // reference pose source (CoSLAM stand-in)
  bool reference = true;
  std::int64_t seed = 1;
  double frame_period_s = 1.0 / 30.0;
  double latency_s = 0.1;
  double pose_position_sigma_m = 0.01;
  double pose_yaw_sigma_deg = 0.5;
  int num_points = 60;
  double point_sigma_m = 0.02;
  double outlier_fraction = 0.05;
  double dropout_probability = 0.0;
  double scale_drift_per_s = 0.0;
  // holonomic camera bodies and pan joints (seed 001 §11-12)
  std::vector<std::string> holonomic;
  double holonomic_speed_mps = 0.5;
  double holonomic_yaw_rate_deg_s = 60.0;
  double min_lift_m = -0.3;
  double max_lift_m = 1.0;
  std::vector<std::string> pan;
  double pan_min_deg = -180.0;
  double pan_max_deg = 180.0;
  double pan_rate_deg_s = 90.0;
  double pan_accel_deg_s2 = 180.0;
  double camera_yaw_offset_deg = 90.0;
  // mocap pose source (seed 001 §4)
  bool mocap = false;
  double mocap_period_s = 0.01;
  double mocap_position_sigma_m = 0.0;
  double mocap_angle_sigma_deg = 0.0;
  std::vector<double> room;  // [x_min, x_max, y_min, y_max] m; empty: the default room

  bool is_holonomic(const std::string& r) const {
    return std::find(holonomic.begin(), holonomic.end(), r) != holonomic.end();
  }
  bool has_pan(const std::string& r) const { return std::find(pan.begin(), pan.end(), r) != pan.end(); }

  /// Checks this struct, then the core's own option rules (so a manifest is rejected before
  /// anything runs).
  void validate() const;
};

WorldOptions world_options(const WorldSimParams& p, Time start) {
  WorldOptions o;
  o.robot_names = p.robots;
  o.step_s = p.step_s;
  o.command_timeout_s = p.command_timeout_s;
  o.limits.max_speed_mps = p.max_speed_mps;
  o.limits.max_wheel_speed_mps = p.max_wheel_speed_mps;
  o.limits.wheel_base_m = p.wheel_base_m;
  o.limits.max_omega_rad_s = p.max_omega_rad_s;
  o.limits.max_linear_accel_mps2 = p.max_linear_accel_mps2;
  o.limits.max_angular_accel_rad_s2 = p.max_angular_accel_rad_s2;
  if (p.target_path == "rectangle") o.target.kind = TargetPathKind::kRectangle;
  else if (p.target_path == "figure_eight") o.target.kind = TargetPathKind::kFigureEight;
  else if (p.target_path == "random_walk") o.target.kind = TargetPathKind::kRandomWalk;
  else o.target.kind = TargetPathKind::kStationary;
  o.target.speed_mps = p.target_speed_mps;
  o.target.start_delay_s = p.target_start_delay_s;
  o.target.laps = p.target_laps;
  o.target.rectangle_length_m = p.rectangle_length_m;
  o.target.rectangle_width_m = p.rectangle_width_m;
  o.target.random_walk_seed = static_cast<std::uint64_t>(p.random_walk_seed);
  o.target_model.height_m = p.target_height_m;
  o.target_model.radius_m = p.target_radius_m;
  o.camera = geometry::CameraModel::pinhole(o.camera.width_px, o.camera.height_px, p.fx_px, p.fx_px,
                                            o.camera.cx_px(), o.camera.cy_px());
  o.mount.height_m = p.camera_height_m;
  o.placement.desired_ratio = p.desired_ratio;
  o.placement.neighbour_angle_rad = deg_to_rad(p.neighbour_angle_deg);
  for (const auto& ip : p.initial_poses) o.placement.explicit_poses.push_back({ip[0], ip[1], deg_to_rad(ip[2])});
  if (p.look_at.size() == 2) o.placement.look_at = Eigen::Vector2d(p.look_at[0], p.look_at[1]);
  o.start_time = start;
  o.mount.yaw_offset_rad = deg_to_rad(p.camera_yaw_offset_deg);
  o.holonomic_robots = p.holonomic;
  o.holonomic.max_speed_mps = p.holonomic_speed_mps;
  o.holonomic.max_yaw_rate_rad_s = deg_to_rad(p.holonomic_yaw_rate_deg_s);
  o.holonomic.min_lift_m = p.min_lift_m;
  o.holonomic.max_lift_m = p.max_lift_m;
  o.pan_robots = p.pan;
  o.pan.min_angle_rad = deg_to_rad(p.pan_min_deg);
  o.pan.max_angle_rad = deg_to_rad(p.pan_max_deg);
  o.pan.max_rate_rad_s = deg_to_rad(p.pan_rate_deg_s);
  o.pan.max_accel_rad_s2 = deg_to_rad(p.pan_accel_deg_s2);
  if (p.room.size() == 4) {
    o.room.x_min_m = p.room[0];
    o.room.x_max_m = p.room[1];
    o.room.y_min_m = p.room[2];
    o.room.y_max_m = p.room[3];
  }
  return o;
}

ReferenceOptions reference_options(const WorldSimParams& p) {
  ReferenceOptions r;
  r.frame_period_s = p.frame_period_s;
  r.latency_s = p.latency_s;
  r.pose_position_sigma_m = p.pose_position_sigma_m;
  r.pose_yaw_sigma_rad = deg_to_rad(p.pose_yaw_sigma_deg);
  r.num_points = p.num_points;
  r.point_sigma_m = p.point_sigma_m;
  r.outlier_fraction = p.outlier_fraction;
  r.dropout_probability = p.dropout_probability;
  r.scale_drift_per_s = p.scale_drift_per_s;
  return r;
}

void WorldSimParams::validate() const {
  OptionChecker c("world_sim");
  c.require(!robots.empty(), "robots", "needs at least one robot");
  c.require(initial_poses.empty() || initial_poses.size() == robots.size(), "initial_poses",
            "needs one [x_m, y_m, yaw_deg] per robot");
  for (const auto& p : initial_poses) c.require(p.size() == 3, "initial_poses", "each entry is [x_m, y_m, yaw_deg]");
  c.require(truth_period_s >= step_s, "truth_period_s", "must be >= step_s");
  c.require(look_at.empty() || look_at.size() == 2, "look_at", "is [x_m, y_m] or empty");
  c.require(room.empty() || room.size() == 4, "room", "is [x_min_m, x_max_m, y_min_m, y_max_m] or empty");
  c.require(!(mocap && reference), "mocap", "and reference both publish rt/<r>/pose: enable one of them");
  // What only this binding uses (the cores' rules are theirs, below).
  c.ge("random_walk_seed", random_walk_seed, std::int64_t{0}).ge("seed", seed, std::int64_t{0});
  c.gt("fx_px", fx_px, 0.0);  // before the camera model is built from it
  c.gt("camera_height_m", camera_height_m, 0.0);
  c.ge("end_delay_s", end_delay_s, 0.0);
  c.gt("mocap_period_s", mocap_period_s, 0.0);
  c.ge("mocap_position_sigma_m", mocap_position_sigma_m, 0.0).ge("mocap_angle_sigma_deg", mocap_angle_sigma_deg, 0.0);
  c.throw_if_any();  // world_options() reads initial_poses, look_at and room
  const WorldOptions w = world_options(*this, Time{0});
  c.nested([&] { w.validate(); });
  c.nested([&] { reference_options(*this).validate(); });
  c.throw_if_any();
  TargetPath(w.target, w.room);  // the path must fit in the room
}

class WorldSimComponent : public runtime::Component {
 public:
  using Options = WorldSimParams;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc("simulated world (seed 000 §IV): unicycle robots with iRobot Create limits, the moving target, "
          "ground truth, and a CoSLAM stand-in publishing noisy poses and dynamic points");
    d.param("robots", &Options::robots, "", "robot names (topics rt/<name>/...)").validated_as("robot_names");
    d.param("step_s", &Options::step_s, "s", "integration step (fixed)");
    d.param("truth_period_s", &Options::truth_period_s, "s", "ground truth publication period");
    d.param("command_timeout_s", &Options::command_timeout_s, "s", "older commands are not executed: the robot stops");
    d.param("max_speed_mps", &Options::max_speed_mps, "m/s", "|v| limit (Create 1: 0.5)");
    d.param("max_wheel_speed_mps", &Options::max_wheel_speed_mps, "m/s", "per-wheel speed limit");
    d.param("wheel_base_m", &Options::wheel_base_m, "m", "distance between the wheels");
    d.param("max_omega_rad_s", &Options::max_omega_rad_s, "rad/s", "|ω| limit");
    d.param("max_linear_accel_mps2", &Options::max_linear_accel_mps2, "m/s^2", "|dv/dt| limit");
    d.param("max_angular_accel_rad_s2", &Options::max_angular_accel_rad_s2, "rad/s^2", "|dω/dt| limit");
    d.param("target_path", &Options::target_path, "", "target path")
        .choices({"rectangle", "figure_eight", "random_walk", "stationary"});
    d.param("target_speed_mps", &Options::target_speed_mps, "m/s", "target speed along its path (paper: 0.06)").validated_as("target.speed_mps");
    d.param("target_start_delay_s", &Options::target_start_delay_s, "s", "target waits this long before driving").validated_as("target.start_delay_s");
    d.param("target_laps", &Options::target_laps, "1", "times around a closed path").validated_as("target.laps");
    d.param("rectangle_length_m", &Options::rectangle_length_m, "m", "rectangle side along +x");
    d.param("rectangle_width_m", &Options::rectangle_width_m, "m", "rectangle side along +y");
    d.param("random_walk_seed", &Options::random_walk_seed, "1", "seed of the random-walk path");
    d.param("target_height_m", &Options::target_height_m, "m", "target height (paper: 0.86)").validated_as("target_model.height_m");
    d.param("target_radius_m", &Options::target_radius_m, "m", "target prism circumradius").validated_as("target_model.radius_m");
    d.param("fx_px", &Options::fx_px, "px", "camera focal length (640x480)");
    d.param("camera_height_m", &Options::camera_height_m, "m", "optical centre above the floor");
    d.param("desired_ratio", &Options::desired_ratio, "1", "sets the initial stand-off d̂_T (eq. 3)");
    d.param("neighbour_angle_deg", &Options::neighbour_angle_deg, "deg", "sets the initial spacing d̂_N (eq. 4)").validated_as("placement.neighbour_angle_rad");
    d.param("look_at", &Options::look_at, "m", "[x, y] the cameras aim at when placed side by side (default: the target's start)").validated_as("look_at.x").validated_as("look_at.y");
    d.param("initial_poses", &Options::initial_poses, "m, m, deg", "explicit [x, y, yaw] per robot (default: side by side)").validated_as("placement.explicit_poses");
    d.param("stop_when_path_completed", &Options::stop_when_path_completed, "", "end the run when the target path is done");
    d.param("end_delay_s", &Options::end_delay_s, "s", "keep running this long after the path is done");
    d.param("reference", &Options::reference, "", "publish CoSLAM-like poses and dynamic points from ground truth");
    d.param("seed", &Options::seed, "1", "seed of the reference source noise");
    d.param("frame_period_s", &Options::frame_period_s, "s", "reference source frame period (camera rate)");
    d.param("latency_s", &Options::latency_s, "s", "reference outputs delayed by this (SLAM latency)");
    d.param("pose_position_sigma_m", &Options::pose_position_sigma_m, "m", "pose noise per axis");
    d.param("pose_yaw_sigma_deg", &Options::pose_yaw_sigma_deg, "deg", "pose yaw noise").validated_as("pose_yaw_sigma_rad");
    d.param("num_points", &Options::num_points, "1", "dynamic points per frame");
    d.param("point_sigma_m", &Options::point_sigma_m, "m", "dynamic point noise per axis");
    d.param("outlier_fraction", &Options::outlier_fraction, "1", "fraction of points that are outliers");
    d.param("dropout_probability", &Options::dropout_probability, "1", "probability of a frame without points");
    d.param("scale_drift_per_s", &Options::scale_drift_per_s, "1/s", "SLAM scale drift rate (s(t) = 1 + rate·t)");
    d.param("holonomic", &Options::holonomic, "", "robots that are holonomic camera bodies taking rt/<r>/goal_pose (seed 001 §11)").validated_as("holonomic_robots");
    d.param("holonomic_speed_mps", &Options::holonomic_speed_mps, "m/s", "holonomic body speed limit").validated_as("holonomic.max_speed_mps");
    d.param("holonomic_yaw_rate_deg_s", &Options::holonomic_yaw_rate_deg_s, "deg/s", "holonomic body turn-rate limit").validated_as("holonomic.max_yaw_rate_rad_s");
    d.param("min_lift_m", &Options::min_lift_m, "m", "holonomic body: lowest commanded lift (goal z)").validated_as("holonomic.min_lift_m");
    d.param("max_lift_m", &Options::max_lift_m, "m", "holonomic body: highest commanded lift (goal z)").validated_as("holonomic.max_lift_m");
    d.param("pan", &Options::pan, "", "robots whose camera sits on a pan joint, on rt/<r>/pan/* (seed 001 §12)").validated_as("pan_robots");
    d.param("pan_min_deg", &Options::pan_min_deg, "deg", "pan commands below are refused");
    d.param("pan_max_deg", &Options::pan_max_deg, "deg", "pan commands above are refused").validated_as("pan.max_angle_rad");
    d.param("pan_rate_deg_s", &Options::pan_rate_deg_s, "deg/s", "pan joint speed limit").validated_as("pan.max_rate_rad_s");
    d.param("pan_accel_deg_s2", &Options::pan_accel_deg_s2, "deg/s^2", "pan joint acceleration limit").validated_as("pan.max_accel_rad_s2");
    d.param("camera_yaw_offset_deg", &Options::camera_yaw_offset_deg, "deg", "camera (pan zero) relative to the heading (seed 000: 90)");
    d.param("mocap", &Options::mocap, "", "publish rt/<r>/pose and rt/<r>/camera/pose from truth (OptiTrack stand-in)");
    d.param("mocap_period_s", &Options::mocap_period_s, "s", "mocap pose period (OptiTrack: 100 Hz)");
    d.param("mocap_position_sigma_m", &Options::mocap_position_sigma_m, "m", "mocap position noise per axis");
    d.param("mocap_angle_sigma_deg", &Options::mocap_angle_sigma_deg, "deg", "mocap orientation noise per axis");
    d.param("room", &Options::room, "m", "[x_min, x_max, y_min, y_max] of the walls (default: the lab room)");
    d.ports([](const Options& o, runtime::PortSet& p) {
      for (const auto& r : o.robots) {
        if (o.is_holonomic(r)) {
          p.reads<ros_msg::PoseStamped>("goal_pose_" + r, "rt/" + r + "/goal_pose", "state",
                                        "pose command of the holonomic body " + r);
        } else {
          p.reads<ros_msg::Twist>("cmd_vel_" + r, "rt/" + r + "/cmd_vel", "command", "velocity command of " + r);
        }
        if (o.has_pan(r)) {
          p.reads<msg::PanCommand>("pan_command_" + r, "rt/" + r + "/pan/command", "command", "pan joint command of " + r);
          p.writes<msg::PanState>("pan_state_" + r, "rt/" + r + "/pan/state", "state", "pan joint state of " + r);
        }
        if (o.mocap) {
          p.writes<ros_msg::PoseWithCovarianceStamped>("mocap_pose_" + r, "rt/" + r + "/pose", "state",
                                                       "mocap pose of " + r + " (world frame)");
          p.writes<ros_msg::PoseWithCovarianceStamped>("mocap_camera_" + r, "rt/" + r + "/camera/pose", "state",
                                                       "mocap pose of " + r + "'s camera optical frame (world)");
        }
      }
      p.writes<msg::GroundTruth>("ground_truth", "rt/sim/ground_truth", "truth");
      if (o.reference) {
        for (const auto& r : o.robots) {
          p.writes<ros_msg::PoseWithCovarianceStamped>("pose_" + r, "rt/" + r + "/pose", "state",
                                                       "reference pose of " + r + " (world frame)");
        }
        p.writes<msg::DynamicPoints>("dynamic_points", "rt/slam/dynamic_points", "state");
      }
    });
  }

  explicit WorldSimComponent(runtime::Context& ctx)
      : ctx_(ctx),
        p_(ctx.options<Options>()),
        world_(world_options(p_, ctx.clock().now())),
        truth_pub_(ctx.publisher<msg::GroundTruth>("ground_truth")) {
    for (const auto& r : p_.robots) {
      if (p_.is_holonomic(r)) {
        ctx.subscribe<ros_msg::PoseStamped>("goal_pose_" + r, [this, r](const ros_msg::PoseStamped& g, const runtime::SampleMeta&) {
          on_pose_command(r, g);
        }, runtime::Delivery::kNoWrite);  // commands are cached: the world steps in its timer
      } else {
        ctx.subscribe<ros_msg::Twist>("cmd_vel_" + r, [this, r](const ros_msg::Twist& t, const runtime::SampleMeta& m) {
          on_command(r, t, m);
        }, runtime::Delivery::kNoWrite);
      }
      if (p_.has_pan(r)) {
        ctx.subscribe<msg::PanCommand>("pan_command_" + r, [this, r](const msg::PanCommand& c, const runtime::SampleMeta&) {
          on_pan_command(r, c);
        }, runtime::Delivery::kNoWrite);
        pan_pubs_[r] = &ctx.publisher<msg::PanState>("pan_state_" + r);
      }
      if (p_.mocap) {
        mocap_pubs_[r] = {&ctx.publisher<ros_msg::PoseWithCovarianceStamped>("mocap_pose_" + r),
                          &ctx.publisher<ros_msg::PoseWithCovarianceStamped>("mocap_camera_" + r)};
      }
    }
    if (p_.reference) {
      reference_ = std::make_unique<ReferenceSource>(reference_options(p_), static_cast<std::uint64_t>(p_.seed));
      for (const auto& r : p_.robots) pose_pubs_[r] = &ctx.publisher<ros_msg::PoseWithCovarianceStamped>("pose_" + r);
      points_pub_ = &ctx.publisher<msg::DynamicPoints>("dynamic_points");
    }
    ctx.every(seconds_to_duration(p_.step_s), [this] { step(); }, "world step");
  }

 private:
  void on_command(const std::string& robot, const ros_msg::Twist& t, const runtime::SampleMeta& m) {
    // Freshness is judged on this host's receive clock, never on the writer's source stamp: a
    // writer whose clock runs ahead would otherwise keep its robot going long after it stopped
    // sending (and one running behind would never move). In lockstep runs the receive clock is
    // the simulation clock (the tick that delivers the sample), so runs stay deterministic.
    const auto status = world_.set_command(robot, t.linear.x, t.angular.z, m.received);
    ++ctx_.counter("commands");
    if (status == CommandStatus::kRejectedNonFinite) {
      ++ctx_.counter("commands_rejected");
      ctx_.log().warn("{}: non-finite command (v = {}, ω = {}) rejected: robot stops", robot, t.linear.x, t.angular.z);
    }
  }

  void on_pose_command(const std::string& robot, const ros_msg::PoseStamped& g) {
    const auto& q = g.pose.orientation;
    const auto status = world_.set_pose_command(robot, g.pose.position.x, g.pose.position.y, g.pose.position.z,
                                                dds::yaw_of(q));
    ++ctx_.counter("pose_commands");
    if (status != PoseCommandStatus::kAccepted) {
      ++ctx_.counter("pose_commands_refused");
      ctx_.log().warn("{}: pose command ({}, {}, {}) refused ({}): previous goal kept", robot, g.pose.position.x,
                      g.pose.position.y, g.pose.position.z,
                      status == PoseCommandStatus::kRefusedNonFinite ? "not finite" : "lift beyond limits");
    }
  }

  void on_pan_command(const std::string& robot, const msg::PanCommand& c) {
    const auto status = world_.set_pan_command(robot, c.angle_rad, c.max_speed_rad_s);
    ++ctx_.counter("pan_commands");
    if (status != PanCommandStatus::kAccepted) {
      ++ctx_.counter("pan_commands_refused");
      ctx_.log().warn("{}: pan command {} rad refused ({}): previous target kept", robot, c.angle_rad,
                      status == PanCommandStatus::kRefusedNonFinite ? "not finite" : "beyond the limits");
    }
  }

  void step() {
    const Time now = ctx_.clock().now();
    world_.step_to(now);
    const GroundTruth gt = world_.truth();
    if (now >= next_truth_) {
      publish_truth(gt);
      next_truth_ = now + seconds_to_duration(p_.truth_period_s);
      update_robot_counters();
      publish_pan_states(gt);
    }
    if (p_.mocap && now >= next_mocap_) {
      publish_mocap(gt);
      next_mocap_ = now + seconds_to_duration(p_.mocap_period_s);
    }
    if (reference_) publish_reference(reference_->sample(gt, now));
    if (gt.target.path_completed && p_.stop_when_path_completed) {
      if (!completed_at_) {
        completed_at_ = now;
        ctx_.log().info("target path completed at t = {:.2f} s", now.seconds());
      }
      if (now - *completed_at_ >= seconds_to_duration(p_.end_delay_s)) ctx_.request_stop("target path completed");
    }
    ctx_.counter("sim_time_s") = now.seconds();
    ctx_.counter("cameras_seeing_target") = gt.num_cameras_seeing_whole_target;
  }

  /// The core's per-robot counters on the status: stale_steps (steps without a fresh command: the
  /// robot stops), saturated and out-of-order commands, wall contacts.
  void update_robot_counters() {
    const auto& k = world_.diagnostics().robots;
    for (std::size_t i = 0; i < k.size(); ++i) {
      const std::string& r = p_.robots[i];
      ctx_.counter(r + ".stale_steps") = static_cast<double>(k[i].stale_steps);
      ctx_.counter(r + ".commands_saturated") = static_cast<double>(k[i].commands_saturated);
      ctx_.counter(r + ".commands_out_of_order") = static_cast<double>(k[i].commands_out_of_order);
      ctx_.counter(r + ".wall_contact_steps") = static_cast<double>(k[i].wall_contact_steps);
      if (p_.is_holonomic(r)) ctx_.counter(r + ".pose_commands_refused") = static_cast<double>(k[i].pose_commands_refused);
      if (p_.has_pan(r)) ctx_.counter(r + ".pan_commands_refused") = static_cast<double>(k[i].pan_commands_refused);
    }
  }

  void publish_pan_states(const GroundTruth& gt) {
    for (const auto& r : gt.robots) {
      if (!r.has_pan) continue;
      auto& pub = *pan_pubs_.at(r.name);
      dds::Sample<msg::PanState> s;
      dds::fill_header(s->header, gt.stamp, pub.next_seq(), r.name + "/pan");
      s->angle_rad = r.pan_rad;
      s->target_rad = r.pan_target_rad;
      s->moving = r.pan_moving;
      s->connected = true;  // a simulated joint always answers
      s->errors = 0;
      dds::set_string(s->detail, "");
      pub.publish(*s);
    }
  }

  /// The mocap stand-in: true poses plus Gaussian noise (position per axis, orientation as a small
  /// rotation about a random axis per axis), with the noise's covariance.
  void publish_mocap(const GroundTruth& gt) {
    const double ps = p_.mocap_position_sigma_m, as = deg_to_rad(p_.mocap_angle_sigma_deg);
    const auto noisy = [&](Eigen::Isometry3d T) {
      std::normal_distribution<double> n(0.0, 1.0);
      const Eigen::Vector3d dp(n(rng_) * ps, n(rng_) * ps, n(rng_) * ps);
      const Eigen::Vector3d da(n(rng_) * as, n(rng_) * as, n(rng_) * as);
      T.translation() += dp;
      if (da.norm() > 0.0) T.linear() = Eigen::AngleAxisd(da.norm(), da.normalized()).toRotationMatrix() * T.linear();
      return T;
    };
    for (const auto& r : gt.robots) {
      auto [base_pub, camera_pub] = mocap_pubs_.at(r.name);
      Eigen::Isometry3d T_base = Eigen::Isometry3d::Identity();
      T_base.linear() = Eigen::AngleAxisd(r.pose.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      T_base.translation() = Eigen::Vector3d(r.pose.x_m, r.pose.y_m, r.lift_m);
      for (auto [pub, T] : {std::pair{base_pub, noisy(T_base)}, std::pair{camera_pub, noisy(r.T_world_camera)}}) {
        dds::Sample<ros_msg::PoseWithCovarianceStamped> s;
        dds::fill_header(s->header, gt.stamp, "world");
        s->pose.pose = dds::to_pose(T);
        for (int i = 0; i < 3; ++i) {
          s->pose.covariance[i * 7] = std::max(ps * ps, 1e-12);
          s->pose.covariance[21 + i * 7] = std::max(as * as, 1e-12);
        }
        pub->publish(*s);
      }
    }
  }

  void publish_truth(const GroundTruth& gt) {
    dds::Sample<msg::GroundTruth> s;
    dds::fill_header(s->header, gt.stamp, truth_pub_.next_seq(), "world");
    auto* robots = dds::resize_sequence(s->robots, static_cast<std::uint32_t>(gt.robots.size()));
    for (std::size_t i = 0; i < gt.robots.size(); ++i) {
      const auto& r = gt.robots[i];
      dds::set_string(robots[i].name, r.name);
      robots[i].pose = dds::planar_pose(r.pose.x_m, r.pose.y_m, r.pose.yaw_rad);
      robots[i].camera_pose = dds::to_pose(r.T_world_camera);
      robots[i].velocity.linear.x = r.velocity.v_mps;
      robots[i].velocity.angular.z = r.velocity.omega_rad_s;
      robots[i].pose.position.z = r.lift_m;
    }
    s->target_pose = dds::planar_pose(gt.target.pose.x_m, gt.target.pose.y_m, gt.target.pose.yaw_rad);
    s->target_velocity = {gt.target.velocity_mps.x(), gt.target.velocity_mps.y(), 0.0};
    s->target_height_m = gt.target_model.height_m;
    s->target_radius_m = gt.target_model.radius_m;
    s->target_path_progress = gt.target.path_progress;
    s->target_path_completed = gt.target.path_completed;
    truth_pub_.publish(*s);
  }

  void publish_reference(const ReferenceOutput& out) {
    const double pos_var = p_.pose_position_sigma_m * p_.pose_position_sigma_m;
    const double yaw_var = std::pow(deg_to_rad(p_.pose_yaw_sigma_deg), 2);
    for (const auto& rp : out.poses) {
      dds::Sample<ros_msg::PoseWithCovarianceStamped> s;
      dds::fill_header(s->header, rp.stamp, "world");
      s->pose.pose = dds::planar_pose(rp.pose.x_m, rp.pose.y_m, rp.pose.yaw_rad);
      s->pose.covariance[0] = s->pose.covariance[7] = pos_var;
      s->pose.covariance[14] = s->pose.covariance[21] = s->pose.covariance[28] = 1e-6;  // planar robot
      s->pose.covariance[35] = yaw_var;
      pose_pubs_.at(rp.robot)->publish(*s);
    }
    for (const auto& b : out.point_batches) {
      dds::Sample<msg::DynamicPoints> s;
      dds::fill_header(s->header, b.stamp, points_pub_->next_seq(), "world");
      auto* pts = dds::resize_sequence(s->points, static_cast<std::uint32_t>(b.points.size()));
      const float var = static_cast<float>(b.point_sigma_m * b.point_sigma_m);
      for (std::size_t i = 0; i < b.points.size(); ++i) {
        const auto& dp = b.points[i];
        pts[i].id = dp.id;
        pts[i].position = dds::to_point(dp.p_in_world);
        pts[i].covariance[0] = pts[i].covariance[3] = pts[i].covariance[5] = var;
        pts[i].point_class = encircle_msg_POINT_DYNAMIC;
        pts[i].num_views = static_cast<std::uint16_t>(dp.num_views);
      }
      points_pub_->publish(*s);
      ctx_.counter("point_frames") += 1;
    }
  }

  runtime::Context& ctx_;
  const Options& p_;
  World world_;
  runtime::Publisher<msg::GroundTruth>& truth_pub_;
  std::unique_ptr<ReferenceSource> reference_;
  std::map<std::string, runtime::Publisher<ros_msg::PoseWithCovarianceStamped>*> pose_pubs_;
  runtime::Publisher<msg::DynamicPoints>* points_pub_ = nullptr;
  std::map<std::string, runtime::Publisher<msg::PanState>*> pan_pubs_;
  std::map<std::string, std::pair<runtime::Publisher<ros_msg::PoseWithCovarianceStamped>*,
                                  runtime::Publisher<ros_msg::PoseWithCovarianceStamped>*>>
      mocap_pubs_;
  std::mt19937_64 rng_{static_cast<std::uint64_t>(p_.seed) * 7919u + 17u};
  Time next_truth_{INT64_MIN};
  Time next_mocap_{INT64_MIN};
  std::optional<Time> completed_at_;
};

}  // namespace
}  // namespace encircle::world_sim

ENCIRCLE_REGISTER_COMPONENT(world_sim, encircle::world_sim::WorldSimComponent)
