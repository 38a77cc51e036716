#include "encircle/pan_servo/fake_maestro.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <utility>

#include "encircle/core/check.hpp"
#include "encircle/serial/fake_device.hpp"

namespace encircle::pan_servo {
namespace {

using namespace std::chrono_literals;

std::string hex(std::uint8_t b) {
  char s[8];
  std::snprintf(s, sizeof s, "0x%02X", b);
  return s;
}

/// Commands of the compact protocol the Micro Maestro knows (User's Guide §5.e-f; Set PWM and
/// Set Multiple Targets are Mini Maestro only). Script commands (0xA4 stop, 0xA7 restart, 0xA8
/// with parameter, 0xAE status) are accepted with their data and do nothing here (no script).
int compact_data_bytes(std::uint8_t cmd) {
  const int n = maestro::data_bytes(cmd);
  if (n >= 0) return n;
  switch (cmd) {
    case 0xA4:  // Stop Script
    case 0xAE:  // Get Script Status
      return 0;
    case 0xA7:  // Restart Script at Subroutine: subroutine
      return 1;
    case 0xA8:  // ... with Parameter: subroutine, parameter lo7, hi7
      return 3;
    default:
      return -1;
  }
}

constexpr auto kTick = 10ms;  // the Maestro's speed/acceleration time base
constexpr std::size_t kMaxReceivedLog = std::size_t{1} << 20;

}  // namespace

void FakeMaestroOptions::validate() const {
  OptionChecker c("fake_maestro");
  c.in("channels", channels, 1, 24);
  c.in("min_pulse_us", min_pulse_us, 64.0, 4000.0).in("max_pulse_us", max_pulse_us, 64.0, 4000.0);
  c.require(min_pulse_us < max_pulse_us, "min_pulse_us", "must be < max_pulse_us");
  c.require(home_mode != HomeMode::kGoTo || (home_us >= min_pulse_us && home_us <= max_pulse_us),
            "home_us", "must be inside [min_pulse_us, max_pulse_us]");
  c.throw_if_any();
}

struct FakeMaestro::Impl {
  struct Channel {
    FakeServoChannel c;
    double position = 0;  // qus, fractional while ramping
    double velocity = 0;  // qus per 10 ms
  };

  FakeMaestroOptions o;
  mutable std::mutex mu;
  std::vector<Channel> ch;
  FakeMaestroSnapshot snap;
  maestro::Bytes received;
  maestro::Bytes pending;  // the command being received (command byte first)
  bool skipping = false;   // inside a Pololu-protocol (0xAA) packet
  bool muted = false;
  TargetListener listener;
  // Declared last: destroyed (its thread joined) before the state its hooks use.
  serial::FakeDeviceLoop loop;

  static const FakeMaestroOptions& validated(const FakeMaestroOptions& opt) {
    opt.validate();
    return opt;
  }
  explicit Impl(const FakeMaestroOptions& opt) : o(validated(opt)), loop(opt.link_path, kTick, mu) {
    power_up();
  }

  int min_qus() const { return static_cast<int>(std::lround(4 * o.min_pulse_us)); }
  int max_qus() const { return static_cast<int>(std::lround(4 * o.max_pulse_us)); }

  // Power-up: "On startup, there are no speed or acceleration limits"; each channel off, or at
  // home with "Go to" (User's Guide §3, default settings; §4.b channel settings).
  void power_up() {
    ch.assign(static_cast<std::size_t>(o.channels), Channel{});
    if (o.home_mode == HomeMode::kGoTo) {
      for (auto& c : ch) set_target(c, static_cast<int>(std::lround(4 * o.home_us)));
    }
    snap.errors = 0;
    pending.clear();
    skipping = false;
  }

  void violation(const std::string& what) {
    ++snap.violations;
    snap.last_violation = what;
  }

  // An error: the bit is latched until Get Errors, and the servos go home (§4.b "On startup or
  // error": off stops the pulses, ignore leaves them, go to sets the home target).
  void raise(std::uint16_t bits) {
    snap.errors = static_cast<std::uint16_t>(snap.errors | bits);
    go_home();
  }

  void go_home() {
    ++snap.homings;
    for (auto& c : ch) {
      if (o.home_mode == HomeMode::kOff) {
        set_target(c, 0);
      } else if (o.home_mode == HomeMode::kGoTo) {
        set_target(c, static_cast<int>(std::lround(4 * o.home_us)));
      }
    }
  }

  static void set_target(Channel& c, int qus) {
    c.c.target_qus = qus;
    if (qus == 0) {  // pulses off: the position is unknown to the Maestro
      c.position = c.velocity = 0;
    } else if (c.position == 0) {  // from off: no position to ramp from, straight to the target
      c.position = qus;
      c.velocity = 0;
    }
    c.c.position_qus = static_cast<int>(std::lround(c.position));
  }

  void reply(std::initializer_list<std::uint8_t> bytes) {
    if (muted) return;
    ++snap.queries_answered;
    loop.write(maestro::Bytes(bytes), 50ms);
  }

  // One complete command in `pending` (command byte first, CRC byte last in CRC mode).
  void execute(Clock::time_point arrival) {
    maestro::Bytes c = pending;
    if (o.crc) {
      const std::uint8_t got = c.back();
      c.pop_back();
      const std::uint8_t want = maestro::crc7(c);
      if (got != want) {
        violation("CRC byte " + hex(got) + " after command " + hex(c[0]) + " (expected " +
                  hex(want) + ")");
        raise(maestro::kSerialCrc);
        return;
      }
    }
    const std::uint8_t cmd = c[0];
    const bool has_channel = maestro::data_bytes(cmd) >= 1;
    if (has_channel && c[1] >= o.channels) {
      violation("command " + hex(cmd) + " for channel " + std::to_string(c[1]) +
                " (the device has " + std::to_string(o.channels) + ")");
      raise(maestro::kSerialProtocol);
      return;
    }
    const int value = c.size() >= 4 ? (c[2] | (c[3] << 7)) : 0;
    ++snap.commands;
    switch (cmd) {
      case maestro::command::kSetTarget: {
        ++snap.set_targets;
        int t = value;
        if (t != 0 && (t < min_qus() || t > max_qus())) {
          violation("Set Target " + std::to_string(t) + " qus on channel " + std::to_string(c[1]) +
                    " outside its range [" + std::to_string(min_qus()) + ", " +
                    std::to_string(max_qus()) + "] (clamped)");
          t = std::clamp(t, min_qus(), max_qus());
        }
        set_target(ch[c[1]], t);
        if (listener) listener(c[1], value, arrival);
        break;
      }
      case maestro::command::kSetSpeed:
        ch[c[1]].c.speed = value;
        break;
      case maestro::command::kSetAcceleration:
        ch[c[1]].c.acceleration = std::min(value, 255);  // the Maestro caps acceleration at 255
        break;
      case maestro::command::kGetPosition: {
        const int p = ch[c[1]].c.position_qus;
        reply({static_cast<std::uint8_t>(p & 0xFF), static_cast<std::uint8_t>((p >> 8) & 0xFF)});
        break;
      }
      case maestro::command::kGetMovingState: {
        bool moving = false;
        for (const auto& x : ch) moving = moving || x.c.position_qus != x.c.target_qus;
        reply({static_cast<std::uint8_t>(moving ? 1 : 0)});
        break;
      }
      case maestro::command::kGetErrors: {
        const std::uint16_t e = snap.errors;
        if (!muted) snap.errors = 0;  // reading clears the register
        reply({static_cast<std::uint8_t>(e & 0xFF), static_cast<std::uint8_t>(e >> 8)});
        break;
      }
      case maestro::command::kGoHome:
        go_home();
        break;
      default:
        break;  // script commands: no script here
    }
  }

  void parse(const std::uint8_t* b, std::size_t n, Clock::time_point arrival) {
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint8_t x = b[i];
      // Kept for take_received(), bounded: a fake left running by hand keeps the newest 1 MiB.
      if (received.size() >= kMaxReceivedLog)
        received.erase(received.begin(), received.begin() + kMaxReceivedLog / 2);
      received.push_back(x);
      const bool command_byte = (x & 0x80) != 0;
      if (skipping) {
        if (!command_byte) continue;
        skipping = false;
      }
      if (!pending.empty() && command_byte) {
        violation("command " + hex(pending[0]) + " cut short by " + hex(x) + " after " +
                  std::to_string(pending.size() - 1) + " data byte(s)");
        raise(maestro::kSerialProtocol);
        pending.clear();
      }
      if (pending.empty()) {
        if (!command_byte) {
          violation("data byte " + hex(x) + " without a command");
          raise(maestro::kSerialProtocol);
          continue;
        }
        if (x == 0xAA) {
          violation("Pololu protocol packet (0xAA): the adapter speaks the compact protocol");
          skipping = true;
          continue;
        }
        if (compact_data_bytes(x) < 0) {
          violation("unknown command byte " + hex(x));
          raise(maestro::kSerialProtocol);
          continue;
        }
      }
      pending.push_back(x);
      const std::size_t need =
          1 + static_cast<std::size_t>(compact_data_bytes(pending[0])) + (o.crc ? 1 : 0);
      if (pending.size() == need) {
        execute(arrival);
        pending.clear();
      }
    }
  }

  // One 10 ms step of every channel toward its target: the speed limit is qus per 10 ms, the
  // acceleration limit 1/8 qus per 10 ms per 10 ms per unit ((0.25 µs)/(10 ms)/(80 ms)), with the
  // deceleration that stops on the target.
  void move() {
    for (auto& x : ch) {
      auto& c = x.c;
      if (c.target_qus == 0 || x.position == 0) continue;
      const double dist = c.target_qus - x.position;
      if (dist == 0) {
        x.velocity = 0;
        continue;
      }
      double step = std::abs(dist);
      if (c.acceleration > 0) {
        const double a = c.acceleration / 8.0;
        x.velocity = std::min({x.velocity + a, std::sqrt(2 * a * std::abs(dist)),
                               c.speed > 0 ? static_cast<double>(c.speed) : 1e9});
        step = std::min(step, x.velocity);
      } else if (c.speed > 0) {
        step = std::min(step, static_cast<double>(c.speed));
      }
      x.position += dist > 0 ? step : -step;
      if (std::abs(c.target_qus - x.position) < 1e-9) x.velocity = 0;
      c.position_qus = static_cast<int>(std::lround(x.position));
    }
  }

  serial::FakeDeviceLoop::Hooks hooks() {
    return {[this](std::span<const std::uint8_t> b, serial::FakeDeviceLoop::Clock::time_point t) {
              snap.bytes_received += b.size();
              parse(b.data(), b.size(), t);
            },
            [this] { move(); }, [this] { power_up(); }};
  }
};

FakeMaestro::FakeMaestro(const FakeMaestroOptions& o) : impl_(std::make_unique<Impl>(o)) {
  impl_->loop.start(impl_->hooks());
}

FakeMaestro::~FakeMaestro() {
  impl_->loop.stop();
}

std::string FakeMaestro::path() const {
  return impl_->loop.path();
}

FakeMaestroSnapshot FakeMaestro::snapshot() const {
  std::lock_guard lk(impl_->mu);
  FakeMaestroSnapshot s = impl_->snap;
  for (const auto& c : impl_->ch) s.channels.push_back(c.c);
  s.plugged = impl_->loop.plugged();
  return s;
}

maestro::Bytes FakeMaestro::take_received() {
  std::lock_guard lk(impl_->mu);
  return std::exchange(impl_->received, {});
}

void FakeMaestro::raise_errors(std::uint16_t bits) {
  std::lock_guard lk(impl_->mu);
  impl_->raise(bits);
}

void FakeMaestro::inject(const maestro::Bytes& bytes) {
  impl_->loop.inject(bytes);
}

void FakeMaestro::set_muted(bool muted) {
  std::lock_guard lk(impl_->mu);
  impl_->muted = muted;
}

void FakeMaestro::unplug() {
  impl_->loop.unplug();
}
void FakeMaestro::replug() {
  impl_->loop.replug();
}

void FakeMaestro::set_target_listener(TargetListener l) {
  std::lock_guard lk(impl_->mu);
  impl_->listener = std::move(l);
}

}  // namespace encircle::pan_servo
