// pan_servo component (one per pan axis): the stereo rig's pan gearbox servo on a Pololu Micro
// Maestro (seed 001 §12).
//   reads  rt/<robot>/pan/command   encircle::msg::PanCommand (command) — angle, speed limit
//   writes rt/<robot>/pan/state     encircle::msg::PanState   (state)   — every poll (20 Hz)
// The rules (calibration, limits, the poll, what an error does) are the core's (pan_core.hpp);
// this file moves bytes and samples. A command is written to the Maestro as soon as it arrives or
// never: refused while there is no device, never replayed after reconnection. A device that
// cannot be opened, disappears or does not answer is DEGRADED on rt/encircle/status with the
// reason (and PanState.connected false), reopened every reconnect_period_s without stopping.
// Deactivation (and so SIGTERM) stops the servo where it is and holds it there (Set Target = the
// position just polled), or with release_on_stop stops its pulses (Set Target 0).
#include <array>

#include "encircle/core/angles.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/pan_servo/pan_core.hpp"
#include "encircle/runtime/registry.hpp"
#include "encircle/serial/serial_port.hpp"

namespace encircle::pan_servo {
namespace {

using namespace std::chrono_literals;

struct Params {
  std::string robot;
  std::string device;
  int baud = 115200;
  double poll_period_s = 0.05;
  double reconnect_period_s = 1.0;
  bool release_on_stop = false;
  std::string frame_id;  // default "<robot>/pan"
  PanOptions core;

  void validate() const {
    OptionChecker c("pan_servo");
    c.require(!robot.empty(), "robot", "must name the robot");
    c.require(!device.empty(), "device",
              "must name the Maestro's Command Port (e.g. /dev/serial/by-id/...-if00)");
    c.require(serial::is_supported_baud(baud), "baud",
              std::string("must be ") + serial::kSupportedBauds);
    c.gt("poll_period_s", poll_period_s, 0.0).gt("reconnect_period_s", reconnect_period_s, 0.0);
    c.nested([&] { core.validate(); });
    c.throw_if_any();
  }
};

class PanServoComponent : public runtime::Component {
 public:
  using Options = Params;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc(
        "pan gearbox servo on a Pololu Maestro (compact protocol, optional CRC-7): PanCommand -> "
        "Set Target with the angle calibration and limits, Get Position + Get Errors polled -> "
        "PanState (seed 001 §12)");
    d.param("robot", &Params::robot, "", "this robot's name (topics rt/<robot>/pan/...)")
        .required();
    d.param("device", &Params::device, "",
            "the Maestro's Command Port (udev name, see docs/hardware.md)")
        .required();
    d.param("baud", &Params::baud, "1/s", "serial baud (ignored by the USB Command Port)");
    d.param("channel", &Params::core, &PanOptions::channel, "", "Maestro channel of the servo");
    d.param("center_us", &Params::core, &PanOptions::center_us, "us", "pulse at angle 0");
    d.param("us_per_deg", &Params::core, &PanOptions::us_per_deg, "us/deg",
            "pulse change per degree (negative: reversed)");
    d.param("min_angle_deg", &Params::core, &PanOptions::min_angle_deg, "deg",
            "commands below are refused");
    d.param("max_angle_deg", &Params::core, &PanOptions::max_angle_deg, "deg",
            "commands above are refused");
    d.param("min_pulse_us", &Params::core, &PanOptions::min_pulse_us, "us",
            "the channel's minimum in the Maestro settings");
    d.param("max_pulse_us", &Params::core, &PanOptions::max_pulse_us, "us",
            "the channel's maximum in the Maestro settings");
    d.param("speed_deg_s", &Params::core, &PanOptions::speed_deg_s, "deg/s",
            "speed limit when the command gives none (0: unlimited)");
    d.param("acceleration_deg_s2", &Params::core, &PanOptions::acceleration_deg_s2, "deg/s^2",
            "acceleration limit (0: unlimited)");
    d.choice<HomeMode>(
        "home_mode", [](Params& p) -> HomeMode& { return p.core.home_mode; },
        "the channel's 'On startup or error' setting in the Maestro: off, ignore or goto",
        {{"off", HomeMode::kOff}, {"ignore", HomeMode::kIgnore}, {"goto", HomeMode::kGoTo}});
    d.param("home_deg", &Params::core, &PanOptions::home_deg, "deg",
            "the home position with home_mode goto");
    d.param("crc", &Params::core, &PanOptions::crc, "",
            "the Maestro requires CRC-7 (its 'Enable CRC' setting)");
    d.param("moving_tolerance_deg", &Params::core, &PanOptions::moving_tolerance_deg, "deg",
            "|position - target| above this is moving");
    d.param("silent_polls", &Params::core, &PanOptions::silent_polls, "",
            "unanswered polls in a row after which the Maestro is not answering");
    d.param("reply_timeout_s", &Params::core, &PanOptions::reply_timeout_s, "s",
            "a reply not complete this long after its request is lost");
    d.param("poll_period_s", &Params::poll_period_s, "s",
            "Get Position + Get Errors period (PanState rate)");
    d.param("reconnect_period_s", &Params::reconnect_period_s, "s",
            "between attempts to reopen the device");
    d.param("release_on_stop", &Params::release_on_stop, "",
            "deactivation stops the pulses (servo limp) instead of holding where it is");
    d.param("frame_id", &Params::frame_id, "", "PanState frame id (default <robot>/pan)");
    d.ports([](const Options& o, runtime::PortSet& p) {
      p.reads<msg::PanCommand>("command", "rt/" + o.robot + "/pan/command", "command",
                               "pan angle and speed limit");
      p.writes<msg::PanState>("state", "rt/" + o.robot + "/pan/state", "state",
                              "polled angle, target, moving, Maestro errors");
    });
  }

  explicit PanServoComponent(runtime::Context& ctx)
      : ctx_(ctx),
        p_(ctx.options<Options>()),
        core_(p_.core),
        state_pub_(ctx.publisher<msg::PanState>("state")),
        frame_id_(p_.frame_id.empty() ? p_.robot + "/pan" : p_.frame_id) {
    ctx.subscribe<msg::PanCommand>(
        "command", [this](const msg::PanCommand& c, const runtime::SampleMeta&) {
          Refusal why = Refusal::kNone;
          write(core_.on_command(c.angle_rad, c.max_speed_rad_s, why));
          if (why != last_refusal_ && why != Refusal::kNone) {
            ctx_.log().warn("command refused ({} rad, {} rad/s): {}", c.angle_rad,
                            c.max_speed_rad_s, refusal_text(why));
          }
          last_refusal_ = why;
          sync_counters();
        });
    ctx.every(
        seconds_to_duration(p_.poll_period_s), [this] { step(); }, "poll");
  }

  void on_activate() override { try_open(ctx_.clock().now()); }
  void on_deactivate() override { stop_servo(); }
  void on_error(const std::string&) override {
    try {
      stop_servo();
    } catch (...) {
    }
  }

 private:
  std::string refusal_text(Refusal r) const {
    switch (r) {
      case Refusal::kNonFinite:
        return "non-finite angle or speed, or a negative speed";
      case Refusal::kBeyondLimits:
        return "angle outside [" + std::to_string(p_.core.min_angle_deg) + ", " +
               std::to_string(p_.core.max_angle_deg) + "] deg";
      case Refusal::kNotConnected:
        return "no device (" + core_.problem() + "): dropped, not replayed later";
      case Refusal::kNone:
        break;
    }
    return "accepted";
  }

  // Deactivation: a fresh position (the reply due, then one more poll, each answered within
  // 150 ms), then hold there or release.
  void stop_servo() {
    if (port_.is_open()) {
      await_reply(150ms);
      if (port_.is_open() && !core_.awaiting_reply()) write(core_.poll_request(ctx_.clock().now()));
      await_reply(150ms);
      write(core_.stop_request(p_.release_on_stop));
      if (port_.is_open()) {
        ctx_.log().info("{}: servo {}", port_.device(),
                        p_.release_on_stop ? "pulses stopped" : "held where it is");
      }
    }
    port_.close();
  }

  // Reads until the reply due is complete (or timed out by the core), at most `limit`.
  void await_reply(Duration limit) {
    const auto deadline = std::chrono::steady_clock::now() + limit;
    while (port_.is_open() && core_.awaiting_reply() &&
           std::chrono::steady_clock::now() < deadline) {
      std::array<std::uint8_t, 16> buf{};
      const auto r = port_.read_some(buf, 10ms);
      if (r.status == serial::IoStatus::kOk) {
        core_.on_reply(std::span<const std::uint8_t>(buf.data(), r.bytes), ctx_.clock().now());
      } else if (r.status == serial::IoStatus::kTimeout) {
        core_.on_reply({}, ctx_.clock().now());
      } else {
        lost(r.error);
      }
    }
  }

  void try_open(Time now) {
    last_open_attempt_ = now;
    try {
      port_.open(p_.device, p_.baud);
      ctx_.log().info("{}: open (channel {}, {})", p_.device, p_.core.channel,
                      p_.core.crc ? "CRC-7" : "no CRC");
      ++ctx_.counter("connects");
      write(core_.on_connected(now));
    } catch (const serial::SerialError& e) {
      ++ctx_.counter("device_open_failures");
      core_.on_disconnected(e.what());  // logged by step() when the reason changes
    }
  }

  void lost(const std::string& why) {
    ctx_.log().warn(
        "{}: device lost; the servo does nothing until it is back and a fresh command "
        "arrives",
        why);
    ++ctx_.counter("disconnects");
    port_.close();
    core_.on_disconnected(why);
  }

  void write(const maestro::Bytes& b) {
    if (b.empty() || !port_.is_open()) return;
    const auto r = port_.write_all(b, 50ms);
    if (!r.ok()) {
      ++ctx_.counter("write_failures");
      lost(r.error);
    }
  }

  // Everything that arrived since the last call, to the core (the reply to the last request).
  void collect() {
    std::array<std::uint8_t, 64> buf{};
    std::size_t got = 0;
    while (port_.is_open() && got < buf.size()) {
      const auto r = port_.read_some(std::span(buf).subspan(got), Duration::zero());
      if (r.status == serial::IoStatus::kOk) {
        got += r.bytes;
      } else if (r.status == serial::IoStatus::kTimeout) {
        break;
      } else {
        lost(r.error);
        return;
      }
    }
    if (got == buf.size()) port_.discard_input();  // a flood: the rest is garbage too
    const auto errors_before = core_.counters().device_errors;
    core_.on_reply(std::span<const std::uint8_t>(buf.data(), got), ctx_.clock().now());
    if (core_.counters().device_errors > errors_before) {
      for (int bit = 0; bit < 16; ++bit) {
        if ((core_.last_errors() & (1u << bit)) != 0)
          ++ctx_.counter("maestro_error." + maestro::error_bit_name(bit));
      }
    }
  }

  void step() {
    const Time now = ctx_.clock().now();
    if (!port_.is_open() && to_seconds(now - last_open_attempt_) >= p_.reconnect_period_s)
      try_open(now);
    if (port_.is_open()) {
      collect();
      if (port_.is_open() && !core_.awaiting_reply()) write(core_.poll_request(now));
    }
    const std::string problem = core_.problem();
    if (problem != last_problem_) {
      if (problem.empty()) {
        ctx_.log().info("{}: answering", p_.device);
      } else if (!core_.connected()) {
        ctx_.log().warn("{} (retrying every {} s)", problem, p_.reconnect_period_s);
      } else {
        ctx_.log().warn("{}: {}", p_.device, problem);
      }
      last_problem_ = problem;
    }
    ctx_.set_degraded(problem);
    publish_state(now, problem);
    sync_counters();
  }

  void publish_state(Time now, const std::string& problem) {
    dds::Sample<msg::PanState> s;
    dds::fill_header(s->header, now, state_pub_.next_seq(), frame_id_);
    s->angle_rad = core_.angle_rad();
    s->target_rad = core_.target_rad();
    s->moving = core_.moving();
    s->connected = core_.answering();
    s->errors = core_.last_errors();
    dds::set_string(s->detail, problem.empty() ? core_.error() : problem);
    state_pub_.publish(*s);
  }

  void sync_counters() {
    const auto& k = core_.counters();
    ctx_.counter("connected") = core_.answering() ? 1 : 0;
    ctx_.counter("commands") = static_cast<double>(k.commands);
    ctx_.counter("commands_nonfinite") = static_cast<double>(k.commands_nonfinite);
    ctx_.counter("commands_beyond_limits") = static_cast<double>(k.commands_beyond_limits);
    ctx_.counter("commands_not_connected") = static_cast<double>(k.commands_not_connected);
    ctx_.counter("unlimited_first_moves") = static_cast<double>(k.unlimited_first_moves);
    ctx_.counter("polls") = static_cast<double>(k.polls);
    ctx_.counter("reply_timeouts") = static_cast<double>(k.reply_timeouts);
    ctx_.counter("reply_garbage") = static_cast<double>(k.reply_garbage);
    ctx_.counter("unexpected_bytes") = static_cast<double>(k.unexpected_bytes);
    ctx_.counter("device_errors") = static_cast<double>(k.device_errors);
    ctx_.counter("homed_by_error") = static_cast<double>(k.homed_by_error);
    ctx_.counter("errors_before_connect") = static_cast<double>(k.errors_before_connect);
  }

  runtime::Context& ctx_;
  const Params& p_;
  PanCore core_;
  runtime::Publisher<msg::PanState>& state_pub_;
  std::string frame_id_;
  serial::SerialPort port_;
  Time last_open_attempt_{0};
  std::string last_problem_;
  Refusal last_refusal_ = Refusal::kNone;
};

}  // namespace
}  // namespace encircle::pan_servo

ENCIRCLE_REGISTER_COMPONENT(pan_servo, encircle::pan_servo::PanServoComponent)
