#include "encircle/pan_servo/pan_core.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"

namespace encircle::pan_servo {

HomeMode home_mode_from_string(const std::string& s) {
  if (s == "off") return HomeMode::kOff;
  if (s == "ignore") return HomeMode::kIgnore;
  if (s == "goto") return HomeMode::kGoTo;
  throw InvalidArgument("pan_servo.home_mode = '" + s + "': must be off, ignore or goto");
}

std::string to_string(HomeMode m) {
  switch (m) {
    case HomeMode::kOff:
      return "off";
    case HomeMode::kIgnore:
      return "ignore";
    case HomeMode::kGoTo:
      return "goto";
  }
  return "?";
}

void PanOptions::validate() const {
  OptionChecker c("pan_servo");
  c.in("channel", channel, 0, 23);
  c.in("center_us", center_us, 64.0, 4000.0);
  c.require(std::isfinite(us_per_deg) && std::abs(us_per_deg) > 1e-6, "us_per_deg",
            "must be finite and non-zero");
  c.finite("min_angle_deg", min_angle_deg).finite("max_angle_deg", max_angle_deg);
  c.require(min_angle_deg < max_angle_deg, "min_angle_deg", "must be < max_angle_deg");
  c.require(min_pulse_us < max_pulse_us, "min_pulse_us", "must be < max_pulse_us");
  c.in("min_pulse_us", min_pulse_us, 64.0, 4000.0).in("max_pulse_us", max_pulse_us, 64.0, 4000.0);
  c.ge("speed_deg_s", speed_deg_s, 0.0).ge("acceleration_deg_s2", acceleration_deg_s2, 0.0);
  c.ge("moving_tolerance_deg", moving_tolerance_deg, 0.0);
  c.in("silent_polls", silent_polls, 1, 1000);
  c.gt("reply_timeout_s", reply_timeout_s, 0.0);
  auto pulse = [&](double deg) { return center_us + us_per_deg * deg; };
  auto inside = [&](double us) { return us >= min_pulse_us - 1e-9 && us <= max_pulse_us + 1e-9; };
  c.require(inside(pulse(min_angle_deg)) && inside(pulse(max_angle_deg)), "min_angle_deg",
            "the angle limits must map inside [min_pulse_us, max_pulse_us]");
  c.require(
      home_mode != HomeMode::kGoTo || (home_deg >= min_angle_deg && home_deg <= max_angle_deg),
      "home_deg", "must be inside the angle limits");
  c.throw_if_any();
}

int PanOptions::qus_for_deg(double a) const {
  return static_cast<int>(std::lround(4.0 * (center_us + us_per_deg * a)));
}
double PanOptions::deg_for_qus(int q) const {
  return (q / 4.0 - center_us) / us_per_deg;
}

int PanOptions::speed_units(double deg_s) const {
  if (deg_s <= 0.0) return 0;
  const double units = std::abs(us_per_deg) * deg_s / maestro::kSpeedUnitUsPerS;
  return static_cast<int>(
      std::clamp(std::lround(units), 1L, static_cast<long>(maestro::kMax14Bit)));
}

int PanOptions::accel_units(double deg_s2) const {
  if (deg_s2 <= 0.0) return 0;
  const double units = std::abs(us_per_deg) * deg_s2 / maestro::kAccelUnitUsPerS2;
  return static_cast<int>(
      std::clamp(std::lround(units), 1L, 255L));  // the Maestro caps acceleration at 255
}

PanCore::PanCore(const PanOptions& o) : o_(o) {
  o_.validate();
}

maestro::Bytes PanCore::on_connected(Time now) {
  connected_ = true;
  reply_.clear();
  requested_at_ = now;
  position_qus_.reset();
  target_qus_.reset();
  silent_polls_ = 0;
  last_errors_ = errors_seen_ = 0;
  homed_.clear();
  error_.clear();
  speed_units_in_force_ = o_.speed_units(o_.speed_deg_s);
  maestro::Bytes b = frame(maestro::set_speed(o_.channel, speed_units_in_force_));
  const auto a =
      frame(maestro::set_acceleration(o_.channel, o_.accel_units(o_.acceleration_deg_s2)));
  const auto e = frame(maestro::get_errors());
  b.insert(b.end(), a.begin(), a.end());
  b.insert(b.end(), e.begin(), e.end());
  pending_ = Pending::kConnectErrors;
  return b;
}

void PanCore::on_disconnected(const std::string& why) {
  connected_ = false;
  pending_ = Pending::kNone;
  reply_.clear();
  position_qus_.reset();
  target_qus_.reset();
  homed_.clear();
  error_ = why;
}

maestro::Bytes PanCore::on_command(double angle_rad, double max_speed_rad_s, Refusal& refusal) {
  ++counters_.commands;
  refusal = Refusal::kNone;
  if (!std::isfinite(angle_rad) || !std::isfinite(max_speed_rad_s) || max_speed_rad_s < 0.0) {
    ++counters_.commands_nonfinite;
    refusal = Refusal::kNonFinite;
    return {};
  }
  const double deg = rad_to_deg(angle_rad);
  if (deg < o_.min_angle_deg || deg > o_.max_angle_deg) {
    ++counters_.commands_beyond_limits;
    refusal = Refusal::kBeyondLimits;
    return {};
  }
  if (!connected_) {
    ++counters_.commands_not_connected;
    refusal = Refusal::kNotConnected;
    return {};
  }
  maestro::Bytes b;
  const int speed = max_speed_rad_s > 0.0 ? o_.speed_units(rad_to_deg(max_speed_rad_s))
                                          : o_.speed_units(o_.speed_deg_s);
  if (speed != speed_units_in_force_) {
    b = frame(maestro::set_speed(o_.channel, speed));
    speed_units_in_force_ = speed;
  }
  // A channel that is off (position 0, or never polled since connection and not commanded) has
  // no position the Maestro could ramp from: its first target is reached at full speed
  // (Pololu: "speed and acceleration limits cannot be applied to the first movement after
  // startup or after a channel is disabled"). Counted; docs/hardware.md says how to avoid it.
  if ((position_qus_ && *position_qus_ == 0) || (target_qus_ && *target_qus_ == 0))
    ++counters_.unlimited_first_moves;
  const int q = o_.qus_for_deg(deg);
  const auto t = frame(maestro::set_target(o_.channel, q));
  b.insert(b.end(), t.begin(), t.end());
  target_qus_ = q;
  homed_.clear();
  return b;
}

maestro::Bytes PanCore::poll_request(Time now) {
  ++counters_.polls;
  requested_at_ = now;
  reply_.clear();
  maestro::Bytes b = frame(maestro::get_position(o_.channel));
  const auto e = frame(maestro::get_errors());
  b.insert(b.end(), e.begin(), e.end());
  pending_ = Pending::kPoll;
  return b;
}

void PanCore::on_reply(std::span<const std::uint8_t> r, Time now) {
  if (!connected_) return;
  if (pending_ == Pending::kNone) {
    counters_.unexpected_bytes += r.size();
    return;
  }
  reply_.insert(reply_.end(), r.begin(), r.end());
  const std::size_t due = pending_ == Pending::kPoll ? kPollReplyBytes : 2;
  if (reply_.size() < due && to_seconds(now - requested_at_) < o_.reply_timeout_s) return;
  const Pending was = std::exchange(pending_, Pending::kNone);
  const maestro::Bytes reply = std::exchange(reply_, {});
  if (was == Pending::kPoll) {
    on_poll_reply(reply);
    return;
  }
  // The Get Errors sent at connection.
  if (reply.size() == 2) {
    silent_polls_ = 0;
    if (maestro::decode_u16(std::span<const std::uint8_t, 2>(reply.data(), 2)) != 0)
      ++counters_.errors_before_connect;
  } else if (reply.size() < 2) {
    ++counters_.reply_timeouts;
    if (reply.empty()) ++silent_polls_;
  } else {
    ++counters_.reply_garbage;
  }
}

void PanCore::on_poll_reply(std::span<const std::uint8_t> r) {
  if (r.size() < kPollReplyBytes) {
    ++counters_.reply_timeouts;
    if (r.empty()) ++silent_polls_;
    error_ = "Maestro did not answer the poll (" + std::to_string(r.size()) + " of 4 bytes)";
    return;
  }
  silent_polls_ = 0;
  if (r.size() > kPollReplyBytes) {
    ++counters_.reply_garbage;
    error_ = "Maestro poll: " + std::to_string(r.size()) +
             " bytes for a 4-byte reply (garbage on the line)";
    return;
  }
  const int pos = maestro::decode_u16(std::span<const std::uint8_t, 2>(r.data(), 2));
  const auto errors = maestro::decode_u16(std::span<const std::uint8_t, 2>(r.data() + 2, 2));
  // A servo channel's position is 0 (no pulses) or a pulse within the channel's limits.
  const bool plausible = pos == 0 || (pos >= std::lround(4 * o_.min_pulse_us) - 4 &&
                                      pos <= std::lround(4 * o_.max_pulse_us) + 4);
  if (!plausible || errors > 0x01FF) {
    ++counters_.reply_garbage;
    char hex[8];
    std::snprintf(hex, sizeof hex, "%04X", errors);
    error_ = "Maestro poll: implausible reply (position " + std::to_string(pos) +
             " qus, errors 0x" + hex + ")";
    return;
  }
  position_qus_ = pos;
  last_errors_ = errors;
  if (errors == 0) {
    error_.clear();
    return;
  }
  ++counters_.device_errors;
  errors_seen_ |= errors;
  // Any error sends the servos home (User's Guide §4.b "On startup or error"): what that means
  // for this channel is its home mode.
  const std::string names = maestro::error_names(errors);
  switch (o_.home_mode) {
    case HomeMode::kOff:
      ++counters_.homed_by_error;
      target_qus_ = 0;
      homed_ = "servo pulses stopped by Maestro error: " + names;
      error_ = "Maestro error: " + names + " (servo pulses stopped)";
      break;
    case HomeMode::kGoTo:
      ++counters_.homed_by_error;
      target_qus_ = o_.qus_for_deg(o_.home_deg);
      homed_ = "servo sent home by Maestro error: " + names;
      error_ = "Maestro error: " + names + " (servo sent home)";
      break;
    case HomeMode::kIgnore:
      error_ = "Maestro error: " + names + " (home mode ignore: the servo keeps its target)";
      break;
  }
}

maestro::Bytes PanCore::stop_request(bool release) {
  if (!connected_) return {};
  if (release) {
    target_qus_ = 0;
    return frame(maestro::set_target(o_.channel, 0));
  }
  if (!position_qus_ || *position_qus_ == 0) return {};  // off or unknown: nothing is moving it
  target_qus_ = *position_qus_;
  return frame(maestro::set_target(o_.channel, *position_qus_));
}

std::string PanCore::problem() const {
  if (!connected_) return error_.empty() ? "not connected" : error_;
  if (!answering())
    return "the Maestro does not answer polls (" + std::to_string(silent_polls_) +
           " in a row): is the device its Command Port, and the baud right?";
  if (!homed_.empty()) return homed_ + "; waiting for a fresh command";
  return {};
}

double PanCore::angle_rad() const {
  return position_qus_ && *position_qus_ > 0 ? deg_to_rad(o_.deg_for_qus(*position_qus_))
                                             : std::nan("");
}

double PanCore::target_rad() const {
  return target_qus_ && *target_qus_ > 0 ? deg_to_rad(o_.deg_for_qus(*target_qus_)) : std::nan("");
}

bool PanCore::moving() const {
  if (!position_qus_ || !target_qus_ || *target_qus_ == 0 || *position_qus_ == 0) return false;
  return std::abs(o_.deg_for_qus(*position_qus_) - o_.deg_for_qus(*target_qus_)) >
         o_.moving_tolerance_deg;
}

}  // namespace encircle::pan_servo
