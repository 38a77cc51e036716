// orbit_controller component (one per robot): seed 000 §III-B on topics.
//   reads  rt/<robot>/pose       PoseWithCovarianceStamped (state) — own pose, world frame
//   reads  rt/<n>/pose           PoseWithCovarianceStamped (state) — each listed neighbour
//   reads  rt/target/estimate    encircle::msg::TargetEstimate (state)
//   writes rt/<robot>/cmd_vel    geometry_msgs/Twist (command)
//   writes rt/<robot>/orbit/state encircle::msg::OrbitState (state) — every step, to the team
//   reads  rt/<n>/orbit/state    encircle::msg::OrbitState (state) — each listed neighbour
// Steps at rate_hz on the system clock; stale or missing inputs stop the robot (the core says why;
// counted per reason as stopped_<reason>), and deactivation or an error publishes a zero command.
// A neighbour silent or stopped for longer than neighbour_timeout_s is dropped from the pairing
// and kept off (the core's team rules); the log says when, the counters team_dropped / obstacles
// say how many, and rt/<robot>/orbit/state says which. A robot blocked by a dropped one backs up
// (its orbit/state says v_mps < 0) until it can pass it outside, and the neighbour behind it backs
// up with it (counter steps_backing).
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <map>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/orbit_controller/orbit_controller.hpp"
#include "encircle/runtime/registry.hpp"

namespace encircle::orbit_controller {
namespace {

struct Params {
  std::string robot;
  std::vector<std::string> neighbours;  // robots whose poses are read (a priori or closest among them)
  std::string target_topic = "rt/target/estimate";
  double rate_hz = 20.0;
  double fx_px = 643.0;
  double camera_yaw_offset_deg = 90.0;
  double fov_margin_deg = 10.0;
  double neighbour_angle_deg = 30.0;
  OrbitOptions core;

  OrbitOptions options() const {
    OrbitOptions o = core;
    o.self_name = robot;
    o.camera = geometry::CameraModel::pinhole(o.camera.width_px, o.camera.height_px, fx_px, fx_px,
                                              o.camera.cx_px(), o.camera.cy_px());
    o.mount.yaw_offset_rad = deg_to_rad(camera_yaw_offset_deg);
    o.fov_margin_rad = deg_to_rad(fov_margin_deg);
    o.neighbour_angle_rad = deg_to_rad(neighbour_angle_deg);
    return o;
  }
  void validate() const {
    OptionChecker c("orbit_controller");
    c.require(!robot.empty(), "robot", "must name the robot");
    c.gt("rate_hz", rate_hz, 0.0);
    c.gt("fx_px", fx_px, 0.0);  // before the camera model is built from it
    bool listed = core.neighbour_name.empty();
    for (const auto& n : neighbours) {
      c.require(n != robot, "neighbours", "must not contain the robot itself");
      listed = listed || n == core.neighbour_name;
    }
    c.require(listed, "neighbour", "must be empty or one of neighbours",
              "'" + core.neighbour_name + "' is not");
    c.throw_if_any();
    c.nested([&] { options().validate(); });
    c.throw_if_any();
  }
};

geometry::Pose2D planar(const ros_msg::PoseWithCovarianceStamped& m) {
  return {m.pose.pose.position.x, m.pose.pose.position.y, dds::yaw_of(m.pose.pose.orientation)};
}

class OrbitControllerComponent : public runtime::Component {
 public:
  using Options = Params;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc("orbit a moving target keeping it in the side camera's view at the desired image height and "
          "the camera overlap with a neighbour (seed 000 §III-B, eqs. 1-4, Table I)");
    d.param("robot", &Params::robot, "", "this robot's name (topics rt/<robot>/...)").required();
    d.param("neighbours", &Params::neighbours, "", "robots whose poses are read for the overlap rule");
    d.param("neighbour", &Params::core, &OrbitOptions::neighbour_name, "",
            "a priori neighbour (one of neighbours); empty: the closest");
    d.param("target_topic", &Params::target_topic, "", "target estimate topic");
    d.param("rate_hz", &Params::rate_hz, "Hz", "control rate");
    d.param("fx_px", &Params::fx_px, "px", "camera focal length");
    d.param("camera_yaw_offset_deg", &Params::camera_yaw_offset_deg, "deg", "optical axis relative to heading (paper: 90)")
        .validated_as("mount.yaw_offset_rad");
    d.param("desired_ratio", &Params::core, &OrbitOptions::desired_ratio, "1", "target image height / image height (paper: 0.6)");
    d.param("target_height_m", &Params::core, &OrbitOptions::target_height_m, "m", "H_T a priori (paper: 0.86)");
    d.param("use_estimated_height", &Params::core, &OrbitOptions::use_estimated_height, "",
            "use the estimator's height instead of the prior");
    d.param("rho_min", &Params::core, &OrbitOptions::rho_min, "1", "lower clamp of eq. 2 (paper 0; see docs)");
    d.param("rho_gain", &Params::core, &OrbitOptions::rho_gain, "1", "gain of eq. 2 (paper 1)");
    d.param("fov_margin_deg", &Params::fov_margin_deg, "deg", "FOV clamp margin inside ±FOV/2")
        .validated_as("fov_margin_rad");
    d.param("nominal_speed_mps", &Params::core, &OrbitOptions::nominal_speed_mps, "m/s", "orbit speed (paper: 0.3)");
    d.param("speed_adjust_mps", &Params::core, &OrbitOptions::speed_adjust_mps, "m/s", "Table I change");
    d.param("recovery_speed_mps", &Params::core, &OrbitOptions::recovery_speed_mps, "m/s", "speed when the target is lost");
    d.param("max_speed_mps", &Params::core, &OrbitOptions::max_speed_mps, "m/s", "speed limit");
    d.param("max_omega_rad_s", &Params::core, &OrbitOptions::max_omega_rad_s, "rad/s", "turn-rate limit");
    d.param("max_accel_mps2", &Params::core, &OrbitOptions::max_accel_mps2, "m/s^2", "acceleration limit");
    d.param("neighbour_angle_deg", &Params::neighbour_angle_deg, "deg", "θ̂_N, desired angle to the neighbour (paper: 30)")
        .validated_as("neighbour_angle_rad");
    d.param("neighbour_deadband_m", &Params::core, &OrbitOptions::neighbour_deadband_m, "m", "Table I deadband");
    d.param("neighbour_ramp_m", &Params::core, &OrbitOptions::neighbour_ramp_m, "m", "Table I ramp");
    d.param("pose_deadline_s", &Params::core, &OrbitOptions::pose_deadline_s, "s", "own pose older than this: stop");
    d.param("target_deadline_s", &Params::core, &OrbitOptions::target_deadline_s, "s", "target older than this: stop");
    d.param("neighbour_deadline_s", &Params::core, &OrbitOptions::neighbour_deadline_s, "s", "older neighbour poses unused");
    d.param("neighbour_timeout_s", &Params::core, &OrbitOptions::neighbour_timeout_s, "s",
            "a neighbour silent, or stopped after orbiting, longer than this leaves the team: not paired, kept off");
    d.param("obstacle_clearance_m", &Params::core, &OrbitOptions::obstacle_clearance_m, "m",
            "pass a dropped robot's last position this far outside (centre to centre)");
    d.param("obstacle_max_inside_m", &Params::core, &OrbitOptions::obstacle_max_inside_m, "m",
            "pass a dropped robot outside the orbit inside instead when that changes d̂_T less, by at most this");
    d.param("obstacle_stop_m", &Params::core, &OrbitOptions::obstacle_stop_m, "m",
            "brake to stop this far (centre to centre) from any robot in the path");
    d.param("pass_speed_mps", &Params::core, &OrbitOptions::pass_speed_mps, "m/s", "with a dropped robot about: nominal speed while passing it or outside d̂_T by more than pass_return_m");
    d.param("pass_return_m", &Params::core, &OrbitOptions::pass_return_m, "m", "outside d̂_T by more than this with a dropped robot about: pass_speed_mps");
    d.param("search_timeout_s", &Params::core, &OrbitOptions::search_timeout_s, "s",
            "after the estimator restarted: turn toward the predicted target for up to this long after it was last "
            "tracked (0: never)");
    d.param("search_point_s", &Params::core, &OrbitOptions::search_point_s, "s",
            "searching: point the camera at the predicted target this long, then sweep");
    d.param("search_sweep_rad_s", &Params::core, &OrbitOptions::search_sweep_rad_s, "rad/s",
            "searching: turn in place at this rate after search_point_s");
    d.param("backup_speed_mps", &Params::core, &OrbitOptions::backup_speed_mps, "m/s",
            "back up at this speed when an obstacle blocks the way and a pass outside cannot clear it");
    d.param_at<double>("yaw_kp", [](Params& p) -> double& { return p.core.yaw_pid.kp; }, "1/s", "yaw PID P").validated_as("yaw_pid.kp");
    d.param_at<double>("yaw_ki", [](Params& p) -> double& { return p.core.yaw_pid.ki; }, "1/s^2", "yaw PID I").validated_as("yaw_pid.ki");
    d.param_at<double>("yaw_kd", [](Params& p) -> double& { return p.core.yaw_pid.kd; }, "1", "yaw PID D").validated_as("yaw_pid.kd");
    d.param_at<double>("speed_kp", [](Params& p) -> double& { return p.core.speed_pid.kp; }, "1/s", "speed PID P").validated_as("speed_pid.kp");
    d.param_at<double>("speed_ki", [](Params& p) -> double& { return p.core.speed_pid.ki; }, "1/s^2", "speed PID I").validated_as("speed_pid.ki");
    d.param_at<double>("speed_kd", [](Params& p) -> double& { return p.core.speed_pid.kd; }, "1", "speed PID D").validated_as("speed_pid.kd");
    d.ports([](const Options& o, runtime::PortSet& p) {
      p.reads<ros_msg::PoseWithCovarianceStamped>("pose", "rt/" + o.robot + "/pose", "state", "own pose (world)");
      for (const auto& n : o.neighbours) {
        p.reads<ros_msg::PoseWithCovarianceStamped>("neighbour_" + n, "rt/" + n + "/pose", "state", "pose of " + n);
      }
      p.reads<msg::TargetEstimate>("target", o.target_topic, "state", "target estimate");
      p.writes<ros_msg::Twist>("cmd_vel", "rt/" + o.robot + "/cmd_vel", "command", "velocity command");
      p.writes<msg::OrbitState>("orbit_state", "rt/" + o.robot + "/orbit/state", "state",
                                "this controller's mode, neighbour and dropped robots, to its team");
      for (const auto& n : o.neighbours) {
        p.reads<msg::OrbitState>("orbit_state_" + n, "rt/" + n + "/orbit/state", "state",
                                 "the state of " + n + "'s controller (team membership)");
      }
    });
  }

  explicit OrbitControllerComponent(runtime::Context& ctx)
      : ctx_(ctx),
        controller_(ctx.options<Options>().options()),
        cmd_(ctx.publisher<ros_msg::Twist>("cmd_vel")),
        state_(ctx.publisher<msg::OrbitState>("orbit_state")),
        robot_(ctx.options<Options>().robot) {
    const auto& p = ctx.options<Options>();
    ctx.subscribe<ros_msg::PoseWithCovarianceStamped>(
        "pose", [this](const ros_msg::PoseWithCovarianceStamped& m, const runtime::SampleMeta&) {
          inputs_.own = StampedPose2D{planar(m), dds::from_msg_time(m.header.stamp)};
        }, runtime::Delivery::kNoWrite);  // every input is cached; the control timer writes
    for (const auto& n : p.neighbours) {
      ctx.subscribe<ros_msg::PoseWithCovarianceStamped>(
          "neighbour_" + n, [this, n](const ros_msg::PoseWithCovarianceStamped& m, const runtime::SampleMeta&) {
            inputs_.neighbours[n] = StampedPose2D{planar(m), dds::from_msg_time(m.header.stamp)};
          }, runtime::Delivery::kNoWrite);
      ctx.subscribe<msg::OrbitState>("orbit_state_" + n, [this, n](const msg::OrbitState& m,
                                                                   const runtime::SampleMeta&) {
        NeighbourState st;
        st.mode = m.mode == encircle_msg_ORBIT_ORBITING     ? OrbitMode::kOrbiting
                  : m.mode == encircle_msg_ORBIT_RECOVERING ? OrbitMode::kRecovering
                                                            : OrbitMode::kStopped;
        st.reason = std::string(dds::view(m.reason));
        st.stamp = dds::from_msg_time(m.header.stamp);
        st.v_mps = m.v_mps;
        inputs_.neighbour_states[n] = st;
      }, runtime::Delivery::kNoWrite);
    }
    ctx.subscribe<msg::TargetEstimate>("target", [this](const msg::TargetEstimate& m, const runtime::SampleMeta&) {
      TargetObservation t;
      t.position_world_m = {m.position.x, m.position.y};
      t.velocity_world_mps = {m.velocity.x, m.velocity.y};
      t.height_m = m.height_m;
      t.state = static_cast<TargetTrack>(m.state);
      t.stamp = dds::from_msg_time(m.header.stamp);
      inputs_.target = t;
    }, runtime::Delivery::kNoWrite);
    ctx.never_requests_stop();
    ctx.every(seconds_to_duration(1.0 / p.rate_hz), [this] { step(); }, "control");
  }

  void on_deactivate() override {
    publish(0.0, 0.0);
    publish_state(OrbitMode::kStopped, "deactivated", {}, 0.0, 0.0);
  }
  void on_error(const std::string&) override {
    try {
      publish(0.0, 0.0);
    } catch (...) {
    }
  }

 private:
  void step() {
    const Time now = ctx_.clock().now();
    const OrbitCommand c = controller_.step(inputs_, now);
    publish(c.v_mps, c.omega_rad_s);
    publish_state(c.mode, to_string(c.reason), c, c.v_mps, c.omega_rad_s);
    const TeamDiagnostics& team = c.diag.team;
    if (team.dropped != last_dropped_) {
      if (team.dropped.empty()) {
        ctx_.log().info("team: every neighbour is back ({})", fmt::join(last_dropped_, ", "));
      } else {
        ctx_.log().info("team: dropped {}", team.note);
      }
      last_dropped_ = team.dropped;
    }
    ctx_.counter("team_dropped") = static_cast<double>(team.dropped.size());
    ctx_.counter("obstacles") = static_cast<double>(team.obstacles.size());
    if (!team.shifted_by.empty()) ++ctx_.counter("steps_passing_obstacle");
    if (!team.limited_by.empty()) ++ctx_.counter("steps_braking");
    if (!team.backing_from.empty()) ++ctx_.counter("steps_backing");
    if (team.backing_from != last_backing_) {
      if (team.backing_from.empty()) {
        ctx_.log().info("team: forward again (was backing up {} {})", last_backing_with_ ? "with" : "from",
                        last_backing_);
      } else {
        ctx_.log().info("team: {}", c.detail);
      }
      last_backing_ = team.backing_from;
      last_backing_with_ = team.backing_with_neighbour;
    }
    if (c.mode != last_mode_ || c.reason != last_reason_) {
      ctx_.log().info("{} ({}): {}", to_string(c.mode), to_string(c.reason), c.detail);
      last_mode_ = c.mode;
      last_reason_ = c.reason;
    }
    ++ctx_.counter(std::string("steps_") + to_string(c.mode));
    // Why the robot was held still, per step: bad input (a non-finite, stale or future-stamped
    // pose or estimate) shows here on rt/encircle/status, e.g. stopped_own_pose_stale.
    if (c.mode == OrbitMode::kStopped) ++ctx_.counter(std::string("stopped_") + to_string(c.reason));
    ctx_.counter("rho") = c.diag.rho;
    ctx_.counter("d_T_m") = c.diag.distance_optical_m;
  }

  void publish_state(OrbitMode mode, std::string_view reason, const OrbitCommand& c, double v, double w) {
    dds::Sample<msg::OrbitState> s;
    dds::fill_header(s->header, ctx_.clock().now(), state_.next_seq(), "world");
    dds::set_string(s->robot, robot_);
    dds::set_string(s->host, ctx_.host());
    s->mode = mode == OrbitMode::kOrbiting     ? encircle_msg_ORBIT_ORBITING
              : mode == OrbitMode::kRecovering ? encircle_msg_ORBIT_RECOVERING
                                               : encircle_msg_ORBIT_STOPPED;
    dds::set_string(s->reason, reason);
    dds::set_string(s->neighbour, c.diag.neighbour.name);
    auto fill = [](auto& seq, const std::vector<std::string>& names) {
      auto* buf = dds::resize_sequence(seq, static_cast<std::uint32_t>(names.size()));
      for (std::size_t i = 0; i < names.size(); ++i) dds::set_string(buf[i], names[i]);
    };
    fill(s->dropped, c.diag.team.dropped);
    fill(s->obstacles, c.diag.team.obstacles);
    s->v_mps = v;
    s->omega_rad_s = w;
    state_.publish(*s);
  }

  void publish(double v, double w) {
    ros_msg::Twist t{};
    t.linear.x = v;
    t.angular.z = w;
    cmd_.publish(t);
  }

  runtime::Context& ctx_;
  OrbitController controller_;
  runtime::Publisher<ros_msg::Twist>& cmd_;
  runtime::Publisher<msg::OrbitState>& state_;
  std::string robot_;
  OrbitInputs inputs_;
  std::vector<std::string> last_dropped_;
  std::string last_backing_;
  bool last_backing_with_ = false;
  OrbitMode last_mode_ = OrbitMode::kStopped;
  OrbitReason last_reason_ = OrbitReason::kNoOwnPose;
};

}  // namespace
}  // namespace encircle::orbit_controller

ENCIRCLE_REGISTER_COMPONENT(orbit_controller, encircle::orbit_controller::OrbitControllerComponent)
