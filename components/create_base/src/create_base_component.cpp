// create_base component (one per robot): the iRobot Create 1 / Create 2 on its serial port.
//   reads  rt/<robot>/cmd_vel      geometry_msgs/Twist     (command) — v = linear.x, ω = angular.z
//   writes rt/<robot>/odom         nav_msgs/Odometry       (state)   — per sensor frame (15 ms)
//   writes rt/<robot>/base/state   encircle::msg::BaseState (state)  — 10 Hz and on every change
// The rules (watchdog on the receive clock, hazards, reconnection) are the core's
// (base_controller.hpp); this file moves bytes and samples. A device that cannot be opened or
// disappears is a status condition (DEGRADED with the reason on rt/encircle/status, counters,
// BaseState.connected/detail, a warning), reopened every reconnect_period_s without stopping;
// deactivation sends a zero Drive Direct and Start (the OI returns to Passive) — SIGTERM goes
// through deactivation.
#include <array>

#include "encircle/core/angles.hpp"
#include "encircle/create_base/base_controller.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/runtime/registry.hpp"
#include "encircle/serial/serial_port.hpp"

namespace encircle::create_base {
namespace {

using namespace std::chrono_literals;

struct Params {
  std::string robot;
  std::string device;
  int baud = 0;            // 0: the model's
  std::string odom_frame;  // default "<robot>/odom"
  std::string base_frame;  // default "<robot>/base"
  double state_period_s = 0.1;
  BaseOptions core;

  int baud_rate() const { return baud > 0 ? baud : oi::spec(core.model).baud; }
  void validate() const {
    OptionChecker c("create_base");
    c.require(!robot.empty(), "robot", "must name the robot");
    c.require(!device.empty(), "device",
              "must name the serial device (e.g. /dev/serial/by-id/...)");
    c.require(baud == 0 || serial::is_supported_baud(baud), "baud",
              std::string("must be 0 (the model's) or ") + serial::kSupportedBauds);
    c.gt("state_period_s", state_period_s, 0.0);
    c.nested([&] { core.validate(); });
    c.throw_if_any();
  }
};

class CreateBaseComponent : public runtime::Component {
 public:
  using Options = Params;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc(
        "iRobot Create 1 / Create 2 base over its Open Interface serial port: cmd_vel -> Drive "
        "Direct with a "
        "receive-clock watchdog, odometry, bumps/wheel drops/cliffs, battery (seed 000 §IV, seed "
        "001 §3)");
    d.param("robot", &Params::robot, "", "this robot's name (topics rt/<robot>/...)").required();
    d.param("device", &Params::device, "", "serial device path (udev name, see docs/hardware.md)")
        .required();
    d.choice<oi::Model>("model", [](Params& p) -> oi::Model& { return p.core.model; },
                        "robot model",
                        {{"create1", oi::Model::kCreate1}, {"create2", oi::Model::kCreate2}});
    d.param("baud", &Params::baud, "1/s", "serial baud (0: 57600 Create 1, 115200 Create 2)");
    d.param("full_mode", &Params::core, &BaseOptions::full_mode, "",
            "Full mode instead of Safe: the robot's own cliff/wheel-drop/charger stops are OFF");
    d.param("command_timeout_s", &Params::core, &BaseOptions::command_timeout_s, "s",
            "a command older than this on this host's receive clock is not executed");
    d.param("max_wheel_speed_mps", &Params::core, &BaseOptions::max_wheel_speed_mps, "m/s",
            "per-wheel limit (the OI's is 0.5); both wheels scale to keep the turn radius");
    d.param("wheel_separation_m", &Params::core, &BaseOptions::wheel_separation_m, "m",
            "0: the model's (0.258 Create 1, 0.235 Create 2)");
    d.param("sensor_timeout_s", &Params::core, &BaseOptions::sensor_timeout_s, "s",
            "no valid sensor frame for this long: the robot is not answering, nothing is driven");
    d.param("reconnect_period_s", &Params::core, &BaseOptions::reconnect_period_s, "s",
            "between attempts to reopen the device or restart the OI");
    d.param("odom_frame", &Params::odom_frame, "", "odometry frame id (default <robot>/odom)");
    d.param("base_frame", &Params::base_frame, "", "body frame id (default <robot>/base)");
    d.param("state_period_s", &Params::state_period_s, "s", "base state publication period");
    d.ports([](const Options& o, runtime::PortSet& p) {
      p.reads<ros_msg::Twist>("cmd_vel", "rt/" + o.robot + "/cmd_vel", "command",
                              "velocity command");
      p.writes<ros_msg::Odometry>("odom", "rt/" + o.robot + "/odom", "state", "wheel odometry");
      p.writes<msg::BaseState>("base_state", "rt/" + o.robot + "/base/state", "state",
                               "hazards, battery, OI mode, what is driven and why");
    });
  }

  explicit CreateBaseComponent(runtime::Context& ctx)
      : ctx_(ctx),
        p_(ctx.options<Options>()),
        core_(p_.core),
        odom_pub_(ctx.publisher<ros_msg::Odometry>("odom")),
        state_pub_(ctx.publisher<msg::BaseState>("base_state")),
        odom_frame_(p_.odom_frame.empty() ? p_.robot + "/odom" : p_.odom_frame),
        base_frame_(p_.base_frame.empty() ? p_.robot + "/base" : p_.base_frame) {
    ctx.subscribe<ros_msg::Twist>(
        "cmd_vel", [this](const ros_msg::Twist& t, const runtime::SampleMeta& m) {
          write(core_.on_command(t.linear.x, t.angular.z, m.received, m.source_timestamp));
          sync_counters();
        });
    ctx.every(
        seconds_to_duration(oi::kStreamPeriodS), [this] { step(); }, "serial");
  }

  void on_activate() override { try_open(ctx_.clock().now()); }

  void on_deactivate() override { stop_robot(); }
  void on_error(const std::string&) override {
    try {
      stop_robot();
    } catch (...) {
    }
  }

 private:
  void stop_robot() {
    if (port_.is_open()) {
      const auto b = core_.shutdown();
      port_.write_all(b, 100ms);
      ctx_.log().info("{}: zero Drive Direct sent, OI back to Passive", port_.device());
    }
    port_.close();
  }

  void try_open(Time now) {
    last_open_attempt_ = now;
    try {
      port_.open(p_.device, p_.baud_rate());
      ctx_.log().info("{}: open at {} baud ({})", p_.device, p_.baud_rate(),
                      oi::to_string(p_.core.model));
      write(core_.on_connected(now));
    } catch (const serial::SerialError& e) {
      ++ctx_.counter("device_open_failures");
      if (core_.error() != e.what())
        ctx_.log().warn("{} (retrying every {} s)", e.what(), p_.core.reconnect_period_s);
      core_.on_disconnected(now, e.what());
    }
  }

  void lost(const std::string& why) {
    ctx_.log().warn(
        "{}: device lost; nothing is driven until it is back and a fresh command arrives", why);
    port_.close();
    core_.on_disconnected(ctx_.clock().now(), why);
  }

  void write(const oi::Bytes& b) {
    if (b.empty() || !port_.is_open()) return;
    const auto r = port_.write_all(b, 50ms);
    if (!r.ok()) {
      ++ctx_.counter("write_failures");
      lost(r.error);
    }
  }

  void step() {
    const Time now = ctx_.clock().now();
    if (!port_.is_open()) {
      if (to_seconds(now - last_open_attempt_) >= p_.core.reconnect_period_s) try_open(now);
    }
    if (port_.is_open()) {
      std::array<std::uint8_t, 1024> buf{};
      for (int i = 0; i < 16;
           ++i) {  // drain what arrived (bounded: garbage floods cannot stall us)
        const auto r = port_.read_some(buf, Duration::zero());
        if (r.status == serial::IoStatus::kOk) {
          core_.on_bytes(std::span<const std::uint8_t>(buf.data(), r.bytes), now);
          if (r.bytes < buf.size()) break;
        } else if (r.status == serial::IoStatus::kTimeout) {
          break;
        } else {
          lost(r.error);
          break;
        }
      }
      if (port_.is_open()) write(core_.tick(now));
    } else {
      core_.tick(now);
    }
    if (core_.take_new_frames() > 0) publish_odometry();
    const bool changed = core_.drive_state() != last_state_ || core_.detail() != last_detail_;
    if (changed || to_seconds(now - last_state_pub_) >= p_.state_period_s) publish_state(now);
    if (changed) {
      ctx_.log().info("{}: {}", to_string(core_.drive_state()), core_.detail());
      last_state_ = core_.drive_state();
      last_detail_ = core_.detail();
    }
    // No device, no sensor data or the wrong OI mode: DEGRADED on the status with the reason (the
    // adapter keeps reopening / re-requesting by itself); ACTIVE again once the robot answers.
    ctx_.set_degraded(core_.error());
    sync_counters();
  }

  void publish_odometry() {
    const auto& o = core_.odometry();
    dds::Sample<ros_msg::Odometry> s;
    dds::fill_header(s->header, o.stamp, odom_frame_);
    dds::set_string(s->child_frame_id, base_frame_);
    s->pose.pose = dds::planar_pose(o.x_m, o.y_m, o.yaw_rad);
    s->twist.twist.linear.x = o.v_mps;
    s->twist.twist.angular.z = o.omega_rad_s;
    // Wheel odometry drifts without bound: a nominal 1 cm / 1° per metre-class variance, planar
    // axes only (the others are fixed at 0 with a tiny variance).
    s->pose.covariance[0] = s->pose.covariance[7] = 1e-4 * (1.0 + o.distance_m);
    s->pose.covariance[14] = s->pose.covariance[21] = s->pose.covariance[28] = 1e-9;
    s->pose.covariance[35] = std::pow(deg_to_rad(1.0), 2) * (1.0 + o.distance_m);
    s->twist.covariance[0] = 1e-4;
    s->twist.covariance[35] = 1e-3;
    odom_pub_.publish(*s);
  }

  void publish_state(Time now) {
    last_state_pub_ = now;
    const auto& z = core_.sensors();
    dds::Sample<msg::BaseState> s;
    dds::fill_header(s->header, now, state_pub_.next_seq(), base_frame_);
    dds::set_string(s->model, oi::to_string(p_.core.model));
    s->connected = core_.connected() && core_.has_sensors();
    s->oi_mode = core_.has_sensors() ? z.oi_mode : 0;
    dds::set_string(s->drive_state, to_string(core_.drive_state()));
    dds::set_string(s->detail, core_.error().empty() ? core_.detail() : core_.error());
    s->bump_left = z.bump_left;
    s->bump_right = z.bump_right;
    s->wheel_drop_left = z.wheel_drop_left;
    s->wheel_drop_right = z.wheel_drop_right;
    s->wheel_drop_caster = z.wheel_drop_caster;
    s->cliff_left = z.cliff_left;
    s->cliff_front_left = z.cliff_front_left;
    s->cliff_front_right = z.cliff_front_right;
    s->cliff_right = z.cliff_right;
    s->charging_state = z.charging_state;
    s->battery_voltage_v = z.voltage_mv / 1000.0;
    s->battery_current_a = z.current_ma / 1000.0;
    s->battery_temperature_c = z.temperature_c;
    s->battery_charge_ah = z.charge_mah / 1000.0;
    s->battery_capacity_ah = z.capacity_mah / 1000.0;
    s->command_v_mps = core_.command_v_mps();
    s->command_omega_rad_s = core_.command_omega_rad_s();
    s->wheel_right_mm_s = static_cast<std::int16_t>(core_.sent().right_mm_s);
    s->wheel_left_mm_s = static_cast<std::int16_t>(core_.sent().left_mm_s);
    state_pub_.publish(*s);
  }

  void sync_counters() {
    const auto& k = core_.counters();
    ctx_.counter("connected") = core_.connected() && core_.has_sensors() ? 1 : 0;
    ctx_.counter("commands") = static_cast<double>(k.commands);
    ctx_.counter("commands_nonfinite") = static_cast<double>(k.commands_nonfinite);
    ctx_.counter("commands_clamped") = static_cast<double>(k.commands_clamped);
    ctx_.counter("commands_refused_hazard") = static_cast<double>(k.commands_refused_hazard);
    ctx_.counter("commands_refused_offline") = static_cast<double>(k.commands_refused_offline);
    ctx_.counter("commands_clock_skew") = static_cast<double>(k.commands_clock_skew);
    ctx_.counter("watchdog_stops") = static_cast<double>(k.watchdog_stops);
    ctx_.counter("hazard_stops") = static_cast<double>(k.hazard_stops);
    ctx_.counter("mode_reverts") = static_cast<double>(k.mode_reverts);
    ctx_.counter("drive_commands_sent") = static_cast<double>(k.drive_commands_sent);
    ctx_.counter("connects") = static_cast<double>(k.connects);
    ctx_.counter("disconnects") = static_cast<double>(k.disconnects);
    ctx_.counter("sensor_timeouts") = static_cast<double>(k.sensor_timeouts);
    const auto& q = core_.parser_counters();
    ctx_.counter("sensor_frames") = static_cast<double>(q.frames);
    ctx_.counter("serial_bytes_skipped") = static_cast<double>(q.bytes_skipped);
    ctx_.counter("serial_checksum_errors") = static_cast<double>(q.checksum_errors);
    ctx_.counter("serial_malformed_frames") = static_cast<double>(q.malformed_frames);
    ctx_.counter("serial_checksum_other_convention") =
        static_cast<double>(q.checksum_header_convention);
    ctx_.counter("odometry_jumps") = static_cast<double>(core_.odometry_jumps());
  }

  runtime::Context& ctx_;
  const Params& p_;
  BaseController core_;
  runtime::Publisher<ros_msg::Odometry>& odom_pub_;
  runtime::Publisher<msg::BaseState>& state_pub_;
  std::string odom_frame_, base_frame_;
  serial::SerialPort port_;
  Time last_open_attempt_{0};
  Time last_state_pub_{0};
  DriveState last_state_ = DriveState::kDisconnected;
  std::string last_detail_;
};

}  // namespace
}  // namespace encircle::create_base

ENCIRCLE_REGISTER_COMPONENT(create_base, encircle::create_base::CreateBaseComponent)
