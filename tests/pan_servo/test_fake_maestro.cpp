// The fake Maestro on its pseudo-terminal, driven byte by byte through a SerialPort as the
// adapter would: replies byte-exact (low byte first), the speed limit and the jump from off, the
// device's reactions to protocol errors (error bit, servos home, Get Errors clears), CRC mode,
// clamped targets, muting and the power cycle of a replug. Expected values from the User's Guide
// (§4.b, §5.d, §5.e) as in test_maestro.cpp.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "encircle/pan_servo/fake_maestro.hpp"
#include "encircle/serial/serial_port.hpp"
#include "encircle/test/wait.hpp"

namespace encircle::pan_servo {
namespace {

using namespace std::chrono_literals;
using maestro::Bytes;

struct Wire {
  FakeMaestro fake;
  serial::SerialPort port;
  explicit Wire(FakeMaestroOptions o = {}) : fake(o) { port.open(fake.path(), 115200); }
  void send(const Bytes& b) { ASSERT_TRUE(port.write_all(b, 100ms).ok()); }
  /// Reads exactly n bytes (or what came within 2 s).
  Bytes read(std::size_t n) {
    Bytes out(n);
    std::size_t got = 0;
    const auto end = std::chrono::steady_clock::now() + 2s;
    while (got < n && std::chrono::steady_clock::now() < end) {
      const auto r = port.read_some(std::span(out).subspan(got), 50ms);
      if (r.ok()) got += r.bytes;
    }
    out.resize(got);
    return out;
  }
  int position(int ch) {
    send(maestro::get_position(ch));
    const Bytes r = read(2);
    return r.size() == 2 ? maestro::decode_u16(std::span<const std::uint8_t, 2>(r.data(), 2)) : -1;
  }
  std::uint16_t errors() {
    send(maestro::get_errors());
    const Bytes r = read(2);
    return r.size() == 2 ? maestro::decode_u16(std::span<const std::uint8_t, 2>(r.data(), 2))
                         : 0xFFFF;
  }
};

TEST(FakeMaestro, FirstTargetFromOffIsImmediateThenTheSpeedLimitRamps) {
  Wire w;
  EXPECT_EQ(w.position(0), 0);        // off at power-up (factory "On startup or error: Off")
  w.send(maestro::set_speed(0, 20));  // 20 qus per 10 ms = 2000 qus/s
  w.send(maestro::set_target(0, 6000));
  // From off there is no position to ramp from: straight to the target. 6000 = 0x1770.
  ASSERT_TRUE(test::wait_until([&] { return w.position(0) == 6000; }, "the jump to 6000", 2s));
  w.send(maestro::get_position(0));
  EXPECT_EQ(w.read(2), (Bytes{0x70, 0x17}));
  // 6000 -> 8000 at 20 qus per 10 ms takes 100 ticks (1 s): ramping in between, never beyond.
  w.send(maestro::set_target(0, 8000));
  std::this_thread::sleep_for(300ms);
  const int mid = w.position(0);
  EXPECT_GT(mid, 6000);
  EXPECT_LT(mid, 8000);
  EXPECT_EQ((mid - 6000) % 20, 0) << "moves in whole speed steps from 6000";
  ASSERT_TRUE(test::wait_until([&] { return w.position(0) == 8000; }, "the ramp's end", 5s));
  const auto s = w.fake.snapshot();
  EXPECT_EQ(s.channels[0].speed, 20);
  EXPECT_EQ(s.set_targets, 2u);
  EXPECT_EQ(s.violations, 0u) << s.last_violation;
}

TEST(FakeMaestro, AccelerationRampsUpAndStopsOnTheTarget) {
  Wire w;
  w.send(maestro::set_target(1, 4000));
  ASSERT_TRUE(test::wait_until([&] { return w.position(1) == 4000; }, "the jump", 2s));
  w.send(maestro::set_acceleration(1, 8));  // +1 qus per 10 ms every 10 ms
  w.send(maestro::set_target(1, 4400));
  // Accelerating then decelerating over 400 qus: 1 + 2 + ... ≈ 40 ticks; it ends exactly there.
  ASSERT_TRUE(test::wait_until([&] { return w.position(1) == 4400; }, "the target", 5s));
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(w.position(1), 4400) << "no overshoot";
  EXPECT_EQ(w.fake.snapshot().violations, 0u);
}

TEST(FakeMaestro, ProtocolErrorSetsTheBitSendsServosHomeAndGetErrorsClears) {
  FakeMaestroOptions o;
  o.home_mode = HomeMode::kGoTo;
  o.home_us = 1500;
  Wire w(o);
  ASSERT_TRUE(test::wait_until([&] { return w.position(2) == 6000; }, "home at start-up", 2s));
  w.send(maestro::set_target(2, 8000));
  ASSERT_TRUE(test::wait_until([&] { return w.position(2) == 8000; }, "8000", 2s));
  w.send({0x05});                                   // a data byte without a command
  EXPECT_EQ(w.errors(), maestro::kSerialProtocol);  // reply 0x10 0x00
  EXPECT_EQ(w.errors(), 0);                         // reading cleared it
  EXPECT_EQ(w.fake.snapshot().channels[2].target_qus, 6000) << "the error sent it home";
  w.send({0x84, 0x02, 0x70, 0x90});  // Set Target cut short by a command byte (0x90)
  // 0x90 then starts Get Position; its channel byte completes it and it is answered.
  w.send({0x02});
  EXPECT_EQ(w.read(2).size(), 2u);
  EXPECT_EQ(w.errors(), maestro::kSerialProtocol);
  w.send({0x85});  // not a compact-protocol command
  EXPECT_EQ(w.errors(), maestro::kSerialProtocol);
  w.send(maestro::set_target(6, 6000));  // channel 6 on a 6-channel Maestro
  EXPECT_EQ(w.errors(), maestro::kSerialProtocol);
  const auto s = w.fake.snapshot();
  EXPECT_EQ(s.violations, 4u);
  EXPECT_EQ(s.last_violation, "command 0x84 for channel 6 (the device has 6)");
}

TEST(FakeMaestro, CrcModeChecksEveryCommand) {
  FakeMaestroOptions o;
  o.crc = true;
  Wire w(o);
  w.send(maestro::with_crc(maestro::set_target(0, 6000)));
  ASSERT_TRUE(test::wait_until([&] { return w.fake.snapshot().channels[0].target_qus == 6000; },
                               "the target", 2s));
  Bytes bad = maestro::with_crc(maestro::set_target(0, 7000));
  bad.back() ^= 0x01;
  w.send(bad);
  w.send(maestro::with_crc(maestro::get_errors()));
  const Bytes r = w.read(2);
  EXPECT_EQ(r, (Bytes{maestro::kSerialCrc, 0x00}));
  const auto s = w.fake.snapshot();
  EXPECT_EQ(s.channels[0].target_qus, 0) << "ignored, and the error turned the pulses off";
  EXPECT_EQ(s.violations, 1u);
}

TEST(FakeMaestro, TargetOutsideTheChannelRangeIsClampedAndCounted) {
  FakeMaestroOptions o;
  o.min_pulse_us = 992;  // the Maestro's factory range
  o.max_pulse_us = 2000;
  Wire w(o);
  w.send(maestro::set_target(0, 10000));  // 2500 µs
  ASSERT_TRUE(test::wait_until([&] { return w.fake.snapshot().violations == 1; }, "the clamp", 2s));
  EXPECT_EQ(w.fake.snapshot().channels[0].target_qus, 8000);
  EXPECT_EQ(w.errors(), 0) << "the device clamps silently";
}

TEST(FakeMaestro, MutedAnswersNothingAndReplugIsAPowerCycle) {
  Wire w;
  w.send(maestro::set_speed(0, 5));
  w.send(maestro::set_target(0, 6000));
  ASSERT_TRUE(test::wait_until([&] { return w.position(0) == 6000; }, "the target", 2s));
  w.fake.set_muted(true);
  w.send(maestro::get_position(0));
  EXPECT_TRUE(w.read(2).empty());
  w.fake.set_muted(false);
  w.fake.unplug();
  EXPECT_FALSE(w.fake.snapshot().plugged);
  w.fake.replug();
  w.port.open(w.fake.path(), 115200);
  EXPECT_EQ(w.position(0), 0) << "off again after the power cycle";
  const auto s = w.fake.snapshot();
  EXPECT_EQ(s.channels[0].speed, 0) << "no speed limit after power-up";
}

TEST(FakeMaestro, InjectedBytesReachTheAdapterSide) {
  Wire w;
  w.fake.inject({0xDE, 0xAD});
  EXPECT_EQ(w.read(2), (Bytes{0xDE, 0xAD}));
  w.send(maestro::go_home());
  w.send(maestro::get_position(0));
  EXPECT_EQ(w.read(2), (Bytes{0x00, 0x00}));
  EXPECT_EQ(w.fake.take_received(), (Bytes{0xA2, 0x90, 0x00}));
  EXPECT_EQ(w.fake.snapshot().violations, 0u);
}

}  // namespace
}  // namespace encircle::pan_servo
