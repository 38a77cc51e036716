// Byte-exact tests of the Maestro compact protocol and of the pan core. Expected bytes worked by
// hand from the Pololu Maestro Servo Controller User's Guide (§5.d CRC, §5.e servo commands,
// §4.b errors; shared/research/nbv_hw_anchors.md §4).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "encircle/core/check.hpp"
#include "encircle/pan_servo/maestro.hpp"
#include "encircle/pan_servo/pan_core.hpp"

namespace encircle::pan_servo {
namespace {

using maestro::Bytes;

TEST(Maestro, SetTargetManualExample) {
  // §5.e: channel 2 to 1500 µs = 6000 quarter-µs = 0b01011101110000: low 7 bits 0x70, high 0x2E.
  EXPECT_EQ(maestro::set_target(2, 6000), (Bytes{0x84, 0x02, 0x70, 0x2E}));
  // 0 = stop pulses; the largest 14-bit value 16383 = 0x7F, 0x7F.
  EXPECT_EQ(maestro::set_target(0, 0), (Bytes{0x84, 0x00, 0x00, 0x00}));
  EXPECT_EQ(maestro::set_target(5, 16383), (Bytes{0x84, 0x05, 0x7F, 0x7F}));
  EXPECT_THROW(maestro::set_target(0, 16384), InvalidArgument);
  EXPECT_THROW(maestro::set_target(24, 6000), InvalidArgument);
}

TEST(Maestro, SetSpeedManualExampleAndAcceleration) {
  // §5.e: "0x87, 0x05, 0x0C, 0x01 sets the speed of servo channel 5 to a value of 140"
  // (140 = 0b1_0001100: low 7 bits 0x0C, high 0x01).
  EXPECT_EQ(maestro::set_speed(5, 140), (Bytes{0x87, 0x05, 0x0C, 0x01}));
  // Acceleration 255 on channel 0: 0x7F, 0x01.
  EXPECT_EQ(maestro::set_acceleration(0, 255), (Bytes{0x89, 0x00, 0x7F, 0x01}));
}

TEST(Maestro, QueriesAndReplies) {
  EXPECT_EQ(maestro::get_position(3), (Bytes{0x90, 0x03}));
  EXPECT_EQ(maestro::get_errors(), (Bytes{0xA1}));
  EXPECT_EQ(maestro::go_home(), (Bytes{0xA2}));
  // Replies are low byte first, full 8-bit bytes: 6000 = 0x1770 → 0x70, 0x17.
  const std::uint8_t pos[] = {0x70, 0x17};
  EXPECT_EQ(maestro::decode_u16(pos), 6000);
  const std::uint8_t err[] = {0x10, 0x01};  // bits 4 and 8
  EXPECT_EQ(maestro::decode_u16(err), 0x0110);
  EXPECT_EQ(maestro::error_names(0x0110), "serial_protocol, script_program_counter");
  EXPECT_EQ(maestro::data_bytes(0x84), 3);
  EXPECT_EQ(maestro::data_bytes(0x90), 1);
  EXPECT_EQ(maestro::data_bytes(0xA1), 0);
  EXPECT_EQ(maestro::data_bytes(0x85), -1);
  EXPECT_EQ(maestro::reply_bytes(0x90), 2);
}

TEST(Maestro, Crc7ManualExample) {
  // §5.d worked example: the packet 0x83, 0x01 gets the CRC byte 0x17.
  const std::uint8_t msg[] = {0x83, 0x01};
  EXPECT_EQ(maestro::crc7(msg), 0x17);
  EXPECT_EQ(maestro::with_crc({0x83, 0x01}), (Bytes{0x83, 0x01, 0x17}));
  // The CRC byte always has its MSB clear.
  for (int b = 0; b < 256; ++b) {
    const std::uint8_t one[] = {static_cast<std::uint8_t>(b)};
    EXPECT_LT(maestro::crc7(one), 0x80);
  }
}

TEST(PanOptions, CalibrationAndUnits) {
  PanOptions o;  // 1500 µs at 0°, 2000/360 µs per degree
  EXPECT_EQ(o.qus_for_deg(0.0), 6000);
  EXPECT_EQ(o.qus_for_deg(90.0), 4 * 2000);  // 1500 + 500 µs
  EXPECT_EQ(o.qus_for_deg(-180.0), 4 * 500);
  EXPECT_NEAR(o.deg_for_qus(8000), 90.0, 1e-9);
  // 90 °/s at 5.556 µs/° = 500 µs/s = 20 units of 25 µs/s.
  EXPECT_EQ(o.speed_units(90.0), 20);
  EXPECT_EQ(o.speed_units(0.0), 0);
  EXPECT_EQ(o.speed_units(0.01), 1);  // never rounds a limit down to "unlimited"
  // 180 °/s² = 1000 µs/s² = 3.2 units of 312.5 µs/s² → 3.
  EXPECT_EQ(o.accel_units(180.0), 3);
  o.max_angle_deg = 200.0;  // maps to 2611 µs: beyond the 2500 µs pulse limit
  EXPECT_THROW(o.validate(), InvalidArgument);
}

Time at(double s) {
  return Time::from_seconds(s);
}

TEST(PanCore, CommandsAndRefusals) {
  PanOptions o;
  o.channel = 1;
  PanCore c(o);
  Refusal r;
  EXPECT_TRUE(c.on_command(0.1, 0.0, r).empty());
  EXPECT_EQ(r, Refusal::kNotConnected);
  // Connecting sets the channel's speed (20 units) and acceleration (0 = unlimited), then reads
  // the errors pending from before (Get Errors 0xA1). No Set Target: the refused command above
  // is not replayed.
  EXPECT_EQ(c.on_connected(at(0)), (Bytes{0x87, 0x01, 20, 0x00, 0x89, 0x01, 0x00, 0x00, 0xA1}));
  // 90° (π/2): 2000 µs = 8000 qus = 0x1F40: low 7 bits 0x40, high 0x3E.
  EXPECT_EQ(c.on_command(M_PI / 2, 0.0, r), (Bytes{0x84, 0x01, 0x40, 0x3E}));
  EXPECT_EQ(r, Refusal::kNone);
  // A speed limit of π/4 rad/s = 45 °/s → 10 units, sent before the target.
  EXPECT_EQ(c.on_command(0.0, M_PI / 4, r), (Bytes{0x87, 0x01, 10, 0x00, 0x84, 0x01, 0x70, 0x2E}));
  // The default speed again (max_speed 0): 20 units are restored before the target.
  EXPECT_EQ(c.on_command(0.0, 0.0, r), (Bytes{0x87, 0x01, 20, 0x00, 0x84, 0x01, 0x70, 0x2E}));
  // Beyond limits (181°), NaN, negative speed: refused and counted, nothing sent.
  EXPECT_TRUE(c.on_command(181.0 * M_PI / 180, 0.0, r).empty());
  EXPECT_EQ(r, Refusal::kBeyondLimits);
  EXPECT_TRUE(c.on_command(std::numeric_limits<double>::quiet_NaN(), 0.0, r).empty());
  EXPECT_TRUE(c.on_command(0.2, -1.0, r).empty());
  EXPECT_EQ(c.counters().commands_beyond_limits, 1u);
  EXPECT_EQ(c.counters().commands_nonfinite, 2u);
  EXPECT_EQ(c.counters().commands_not_connected, 1u);
}

TEST(PanCore, PollRequestAndReplies) {
  PanOptions o;
  PanCore c(o);
  c.on_connected(at(0));
  const std::uint8_t no_errors[] = {0x00, 0x00};
  c.on_reply(no_errors, at(0.01));  // the Get Errors sent at connection
  Refusal r;
  c.on_command(M_PI / 2, 0.0, r);
  EXPECT_EQ(c.poll_request(at(0.04)), (Bytes{0x90, 0x00, 0xA1}));
  EXPECT_TRUE(c.awaiting_reply());
  // Position 7000 qus (1750 µs = 45°), no errors: moving towards 90°.
  const std::uint8_t reply[] = {0x58, 0x1B, 0x00, 0x00};  // 7000 = 0x1B58
  c.on_reply(reply, at(0.05));
  EXPECT_FALSE(c.awaiting_reply());
  EXPECT_NEAR(c.angle_rad(), M_PI / 4, 1e-9);
  EXPECT_NEAR(c.target_rad(), M_PI / 2, 1e-9);
  EXPECT_TRUE(c.moving());
  EXPECT_TRUE(c.error().empty());
  EXPECT_EQ(c.problem(), "");
  // A reply in pieces is put together (a late byte is no timeout while reply_timeout_s runs).
  c.poll_request(at(0.06));
  c.on_reply(std::span(reply).first(1), at(0.07));
  c.on_reply({}, at(0.1));
  EXPECT_TRUE(c.awaiting_reply());
  c.on_reply(std::span(reply).subspan(1), at(0.12));
  EXPECT_FALSE(c.awaiting_reply());
  EXPECT_EQ(c.counters().reply_timeouts, 0u);
  // A short reply past the 0.1 s timeout and a long one are counted, not believed: the position
  // stays the last good one.
  c.poll_request(at(0.2));
  const std::uint8_t short_reply[] = {0x58};
  c.on_reply(short_reply, at(0.25));
  EXPECT_TRUE(c.awaiting_reply());
  c.on_reply({}, at(0.3));
  EXPECT_FALSE(c.awaiting_reply());
  EXPECT_EQ(c.counters().reply_timeouts, 1u);
  EXPECT_EQ(c.error(), "Maestro did not answer the poll (1 of 4 bytes)");
  c.poll_request(at(0.35));
  const std::uint8_t long_reply[] = {0x40, 0x1F, 0, 0, 0x42};
  c.on_reply(long_reply, at(0.36));
  EXPECT_EQ(c.counters().reply_garbage, 1u);
  // 0xFFFF as a position is no servo pulse: garbage.
  c.poll_request(at(0.4));
  const std::uint8_t impossible[] = {0xFF, 0xFF, 0, 0};
  c.on_reply(impossible, at(0.41));
  EXPECT_EQ(c.counters().reply_garbage, 2u);
  EXPECT_EQ(c.error(), "Maestro poll: implausible reply (position 65535 qus, errors 0x0000)");
  EXPECT_NEAR(c.angle_rad(), M_PI / 4, 1e-9);
  // Bytes when no reply is due (nothing was asked since the last reply): counted.
  c.on_reply(reply, at(0.45));
  EXPECT_EQ(c.counters().unexpected_bytes, 4u);
}

TEST(PanCore, ErrorsPendingAtConnectionAreCountedApart) {
  PanCore c(PanOptions{});
  c.on_connected(at(0));
  const std::uint8_t signal_error[] = {0x01, 0x00};  // serial_signal, from the USB re-enumeration
  c.on_reply(signal_error, at(0.01));
  EXPECT_EQ(c.counters().errors_before_connect, 1u);
  EXPECT_EQ(c.counters().device_errors, 0u);
  EXPECT_EQ(c.problem(), "");
}

TEST(PanCore, DeviceErrorSendsTheServoHome) {
  PanOptions o;
  o.home_mode = HomeMode::kGoTo;
  o.home_deg = -30.0;
  PanCore c(o);
  c.on_connected(at(0));
  Refusal r;
  c.on_command(M_PI / 2, 0.0, r);
  c.poll_request(at(0.04));
  const std::uint8_t reply[] = {0x40, 0x1F, 0x10, 0x00};  // at 8000 (90°), serial protocol error
  c.on_reply(reply, at(0.05));
  EXPECT_EQ(c.counters().device_errors, 1u);
  EXPECT_EQ(c.counters().homed_by_error, 1u);
  EXPECT_EQ(c.last_errors(), 0x0010);
  EXPECT_EQ(c.error(), "Maestro error: serial_protocol (servo sent home)");
  // Home −30° is 1333.33 µs, sent as 5333 quarter-µs: within one quarter-µs (0.045°, 7.9e-4 rad).
  EXPECT_NEAR(c.target_rad(), -30.0 * M_PI / 180, 7.9e-4);  // the Maestro is taking it home
  EXPECT_TRUE(c.moving());
  // The register clears on reading: the next poll is clean, yet the servo is still not where it
  // was told until a fresh command.
  c.poll_request(at(0.09));
  const std::uint8_t clean[] = {0x40, 0x1F, 0x00, 0x00};
  c.on_reply(clean, at(0.1));
  EXPECT_EQ(c.error(), "");
  EXPECT_EQ(c.problem(),
            "servo sent home by Maestro error: serial_protocol; waiting for a fresh command");
  c.on_command(0.0, 0.0, r);
  EXPECT_EQ(c.problem(), "");
  EXPECT_EQ(c.errors_seen(), 0x0010);
}

TEST(PanCore, HomeModeOffStopsThePulsesAndIgnoreKeepsTheTarget) {
  PanOptions o;  // the factory default: off
  PanCore off(o);
  off.on_connected(at(0));
  Refusal r;
  off.on_command(M_PI / 2, 0.0, r);
  off.poll_request(at(0.04));
  const std::uint8_t crc_error[] = {0x40, 0x1F, 0x08, 0x00};  // serial_crc
  off.on_reply(crc_error, at(0.05));
  EXPECT_TRUE(std::isnan(off.target_rad()));
  EXPECT_FALSE(off.moving());
  EXPECT_EQ(off.problem(),
            "servo pulses stopped by Maestro error: serial_crc; waiting for a fresh command");
  // The Maestro reports position 0 with the pulses off: no angle.
  off.poll_request(at(0.09));
  const std::uint8_t limp[] = {0x00, 0x00, 0x00, 0x00};
  off.on_reply(limp, at(0.1));
  EXPECT_TRUE(std::isnan(off.angle_rad()));
  // The next command starts from an off channel: the Maestro cannot ramp it (counted).
  off.on_command(0.0, 0.0, r);
  EXPECT_EQ(off.counters().unlimited_first_moves, 1u);

  o.home_mode = HomeMode::kIgnore;
  PanCore ignore(o);
  ignore.on_connected(at(0));
  ignore.on_command(M_PI / 2, 0.0, r);
  ignore.poll_request(at(0.04));
  ignore.on_reply(crc_error, at(0.05));
  EXPECT_NEAR(ignore.target_rad(), M_PI / 2, 1e-9);
  EXPECT_EQ(ignore.counters().device_errors, 1u);
  EXPECT_EQ(ignore.counters().homed_by_error, 0u);
  EXPECT_EQ(ignore.problem(), "");
  EXPECT_EQ(home_mode_from_string("goto"), HomeMode::kGoTo);
  EXPECT_THROW(home_mode_from_string("home"), InvalidArgument);
}

TEST(PanCore, SilentMaestroIsNotAnswering) {
  PanOptions o;
  o.silent_polls = 3;
  o.reply_timeout_s = 0.1;
  PanCore c(o);
  c.on_connected(at(0));
  c.on_reply({}, at(0.05));  // the connection's Get Errors: not yet, still due
  EXPECT_TRUE(c.awaiting_reply());
  c.on_reply({}, at(0.1));  // 0.1 s: lost (1)
  EXPECT_FALSE(c.awaiting_reply());
  c.poll_request(at(0.1));
  c.on_reply({}, at(0.2));  // 2
  EXPECT_TRUE(c.answering());
  c.poll_request(at(0.2));
  c.on_reply({}, at(0.3));  // 3
  EXPECT_FALSE(c.answering());
  EXPECT_EQ(c.counters().reply_timeouts, 3u);
  EXPECT_EQ(
      c.problem(),
      "the Maestro does not answer polls (3 in a row): is the device its Command Port, and the "
      "baud right?");
  c.poll_request(at(0.3));
  const std::uint8_t reply[] = {0x70, 0x17, 0x00, 0x00};
  c.on_reply(reply, at(0.31));
  EXPECT_TRUE(c.answering());
  EXPECT_EQ(c.problem(), "");
}

TEST(PanCore, StopHoldsWhereItIsOrReleases) {
  PanOptions o;
  PanCore c(o);
  EXPECT_TRUE(c.stop_request(false).empty());  // not connected: nothing to say
  c.on_connected(at(0));
  Refusal r;
  c.on_command(M_PI / 2, 0.0, r);
  c.poll_request(at(0.04));
  const std::uint8_t halfway[] = {0x58, 0x1B, 0x00, 0x00};  // 7000 qus, still ramping to 8000
  c.on_reply(halfway, at(0.05));
  // Hold: the target becomes the position (7000 = 0x1B58 → 0x58, 0x36), the ramp stops there.
  EXPECT_EQ(c.stop_request(false), (Bytes{0x84, 0x00, 0x58, 0x36}));
  EXPECT_FALSE(c.moving());
  // Release: target 0, no more pulses.
  EXPECT_EQ(c.stop_request(true), (Bytes{0x84, 0x00, 0x00, 0x00}));
  EXPECT_TRUE(std::isnan(c.target_rad()));
}

TEST(PanCore, CrcModeAppendsCrcToEveryCommand) {
  PanOptions o;
  o.crc = true;
  PanCore c(o);
  const Bytes b = c.poll_request(at(0));
  ASSERT_EQ(b.size(), 5u);
  const std::uint8_t pos_cmd[] = {0x90, 0x00};
  const std::uint8_t err_cmd[] = {0xA1};
  EXPECT_EQ(b[2], maestro::crc7(pos_cmd));
  EXPECT_EQ(b[4], maestro::crc7(err_cmd));
}

}  // namespace
}  // namespace encircle::pan_servo
