// pan_servo on topics against the fake Maestro on a pseudo-terminal: a PanCommand becomes the
// exact Set Target bytes on the line, the polled position comes back on PanState, limits and
// NaN send nothing, a Maestro error shows on PanState and the status (DEGRADED until a fresh
// command), an unplugged device is reopened and nothing moves until a fresh command, a Maestro
// that does not answer is reported, garbage is skipped, and deactivation holds the servo where it
// is (or releases it).
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <thread>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/pan_servo/fake_maestro.hpp"
#include "encircle/test/harness.hpp"

void encircle_register_component_pan_servo(encircle::runtime::Registry&);

using namespace encircle;
using namespace std::chrono_literals;
using pan_servo::FakeMaestro;
using pan_servo::maestro::Bytes;

namespace {

/// The commands in a byte stream the adapter sent (no CRC): each as its bytes.
std::vector<Bytes> split_commands(const Bytes& b) {
  std::vector<Bytes> out;
  for (std::size_t i = 0; i < b.size();) {
    const int n = pan_servo::maestro::data_bytes(b[i]);
    if (n < 0 || i + 1 + static_cast<std::size_t>(n) > b.size()) {
      out.push_back(Bytes(b.begin() + static_cast<std::ptrdiff_t>(i), b.end()));
      break;
    }
    out.emplace_back(b.begin() + static_cast<std::ptrdiff_t>(i),
                     b.begin() + static_cast<std::ptrdiff_t>(i + 1 + n));
    i += 1 + static_cast<std::size_t>(n);
  }
  return out;
}

/// The commands other than the poll (Get Position 0x90 ch, Get Errors 0xA1).
std::vector<Bytes> non_polls(const Bytes& b) {
  std::vector<Bytes> out;
  for (auto& c : split_commands(b)) {
    if (c[0] != 0x90 && c[0] != 0xA1) out.push_back(c);
  }
  return out;
}

struct Rig {
  std::string link = (std::filesystem::temp_directory_path() /
                      ("encircle_fake_maestro_" + std::to_string(::getpid()) + "_" +
                       ::testing::UnitTest::GetInstance()->current_test_info()->name()))
                         .string();
  FakeMaestro fake;
  runtime::Registry reg;
  int domain = test::unique_domain();
  dds::Participant p{test::loopback(domain)};
  dds::Writer<msg::PanCommand> cmd{p, "rt/rb/pan/command", test::profile("command")};
  dds::Reader<msg::PanState> state{p, "rt/rb/pan/state", test::observer_of("state")};
  test::StatusMonitor status{p, "pan"};
  std::unique_ptr<test::ComponentHost> host;
  /// The latest PanState, copied (the sample's strings live in the reader's loan).
  struct Seen {
    double angle_rad = std::nan(""), target_rad = std::nan("");
    bool moving = false, connected = false;
    std::uint16_t errors = 0;
    std::string detail;
  } last;

  explicit Rig(const std::string& extra_params = "", pan_servo::FakeMaestroOptions fo = {})
      : fake((fo.link_path = link, fo)) {
    encircle_register_component_pan_servo(reg);
    host = std::make_unique<test::ComponentHost>(
        reg, domain,
        "- type: pan_servo\n"
        "  name: pan\n"
        "  params: {robot: rb, device: " +
            link + ", channel: 1, reconnect_period_s: 0.2" + extra_params + "}\n");
    host->start();
  }
  void send(double angle_rad, double max_speed_rad_s = 0.0) {
    msg::PanCommand c{};
    c.angle_rad = angle_rad;
    c.max_speed_rad_s = max_speed_rad_s;
    cmd.write(c);
  }
  /// Waits for a PanState satisfying ok (the latest is kept in `last`).
  ::testing::AssertionResult state_until(const std::function<bool(const Seen&)>& ok,
                                         std::string_view what, Duration timeout = 10s) {
    bool hit = false;
    return test::wait_until(
        [&] {
          test::drain(state, [&](const auto& s) {
            last = Seen{s.data.angle_rad, s.data.target_rad, s.data.moving,
                        s.data.connected, s.data.errors,     std::string(dds::view(s.data.detail))};
            hit = hit || ok(last);
          });
          return hit;
        },
        what, timeout,
        [&] {
          return "last PanState: angle " + std::to_string(last.angle_rad) + ", target " +
                 std::to_string(last.target_rad) + ", connected " + std::to_string(last.connected) +
                 ", detail '" + last.detail + "'";
        });
  }
  /// The adapter is connected and answering, and the command writer is matched.
  ::testing::AssertionResult ready() {
    if (auto r = test::readers_matched(cmd); !r) return r;
    return state_until([](const Seen& s) { return s.connected; }, "connected");
  }
};

constexpr double kQusTolRad = 0.25 / (2000.0 / 360) * M_PI / 180;  // one quarter-µs in rad

TEST(PanServoComponent, CommandIsTheExactSetTargetAndThePositionComesBack) {
  Rig r;
  ASSERT_TRUE(r.ready());
  // On connection: Set Speed ch1 20 (90 °/s at 2000/360 µs/°), Set Acceleration ch1 0, Get Errors.
  const auto first = split_commands(r.fake.take_received());
  ASSERT_GE(first.size(), 3u);
  EXPECT_EQ(first[0], (Bytes{0x87, 0x01, 20, 0x00}));
  EXPECT_EQ(first[1], (Bytes{0x89, 0x01, 0x00, 0x00}));
  EXPECT_EQ(first[2], (Bytes{0xA1}));
  for (std::size_t i = 3; i < first.size(); ++i) {  // then only polls: Get Position ch1, Get Errors
    EXPECT_TRUE(first[i] == (Bytes{0x90, 0x01}) || first[i] == (Bytes{0xA1}));
  }
  r.send(-M_PI / 4);  // −45°: 1250 µs = 5000 qus = 0x1388 → 0x08, 0x27
  ASSERT_TRUE(test::wait_until([&] { return r.fake.snapshot().set_targets == 1; }, "Set Target"));
  EXPECT_EQ(non_polls(r.fake.take_received()), (std::vector<Bytes>{{0x84, 0x01, 0x08, 0x27}}));
  // From off the Maestro jumps to the first target; the state reports it, not moving.
  ASSERT_TRUE(r.state_until(
      [](const Rig::Seen& s) { return std::abs(s.angle_rad + M_PI / 4) < kQusTolRad && !s.moving; },
      "the angle at −45°"));
  EXPECT_NEAR(r.last.target_rad, -M_PI / 4, kQusTolRad);
  EXPECT_EQ(r.last.errors, 0);
  EXPECT_EQ(r.last.detail, "");
  // +45° at the command's 30 °/s (π/6 rad/s → 30 · 2000/360 / 25 = 6.67 → 7 units, sent before
  // the target): 90° takes ~2.9 s; moving on the way, there at the end.
  r.send(M_PI / 4, M_PI / 6);
  ASSERT_TRUE(r.state_until([](const Rig::Seen& s) { return s.moving; }, "moving"));
  EXPECT_NEAR(r.last.target_rad, M_PI / 4, kQusTolRad);
  EXPECT_GE(r.last.angle_rad, -M_PI / 4 - kQusTolRad);
  EXPECT_LT(r.last.angle_rad, M_PI / 4);
  EXPECT_EQ(non_polls(r.fake.take_received()),
            (std::vector<Bytes>{{0x87, 0x01, 7, 0x00}, {0x84, 0x01, 0x58, 0x36}}));  // 7000 qus
  ASSERT_TRUE(r.state_until(
      [](const Rig::Seen& s) { return std::abs(s.angle_rad - M_PI / 4) < kQusTolRad && !s.moving; },
      "the angle at +45°", 15s));
  EXPECT_EQ(r.fake.snapshot().violations, 0u) << r.fake.snapshot().last_violation;
  EXPECT_TRUE(r.status.wait_until(
      [](const test::ComponentStatusView& v) {
        // A reply later than reply_timeout_s (0.1 s) can happen when the fake's thread is
        // starved on a loaded machine; a broken poll would lose them all.
        return v.state == encircle_msg_STATE_ACTIVE && v.counter("polls") > 10 &&
               v.counter("reply_timeouts") + v.counter("reply_garbage") <= v.counter("polls") / 20;
      },
      "to poll with (almost) every reply in time"));
}

TEST(PanServoComponent, BeyondLimitsAndNonFiniteSendNothing) {
  Rig r(", min_angle_deg: -90, max_angle_deg: 90");
  ASSERT_TRUE(r.ready());
  r.fake.take_received();
  // One at a time: the command QoS keeps only the newest sample (keep_last 1).
  for (auto [angle, speed] : {std::pair{100.0 * M_PI / 180, 0.0},
                              {std::numeric_limits<double>::quiet_NaN(), 0.0},
                              {0.1, std::numeric_limits<double>::infinity()}}) {
    const double before = r.status.poll().counter("commands");
    r.send(angle, speed);
    ASSERT_TRUE(r.status.wait_for_counter("commands", before + 1));
  }
  ASSERT_TRUE(r.status.wait_until(
      [](const test::ComponentStatusView& v) {
        return v.counter("commands_beyond_limits") == 1 && v.counter("commands_nonfinite") == 2;
      },
      "to count the refusals"));
  EXPECT_TRUE(non_polls(r.fake.take_received()).empty());
  EXPECT_EQ(r.fake.snapshot().set_targets, 0u);
  EXPECT_EQ(r.fake.snapshot().violations, 0u) << r.fake.snapshot().last_violation;
}

TEST(PanServoComponent, MaestroErrorShowsOnStateAndStatusUntilAFreshCommand) {
  pan_servo::FakeMaestroOptions fo;
  fo.home_mode = pan_servo::HomeMode::kGoTo;
  fo.home_us = 1500;
  Rig r(", home_mode: goto, home_deg: 0", fo);
  ASSERT_TRUE(r.ready());
  r.send(M_PI / 2);
  ASSERT_TRUE(r.state_until(
      [](const Rig::Seen& s) { return std::abs(s.angle_rad - M_PI / 2) < kQusTolRad; }, "at 90°",
      15s));
  r.fake.raise_errors(pan_servo::maestro::kSerialRxBufferFull);
  ASSERT_TRUE(r.state_until([](const Rig::Seen& s) { return s.errors != 0; }, "the error"));
  EXPECT_EQ(r.last.errors, pan_servo::maestro::kSerialRxBufferFull);
  EXPECT_EQ(r.last.detail,
            "servo sent home by Maestro error: serial_rx_buffer_full; waiting for a fresh command");
  EXPECT_NEAR(r.last.target_rad, 0.0, kQusTolRad);
  ASSERT_TRUE(r.status.wait_until(
      [](const test::ComponentStatusView& v) {
        return v.state == encircle_msg_STATE_DEGRADED &&
               v.last_error.find("serial_rx_buffer_full") != std::string::npos &&
               v.counter("maestro_error.serial_rx_buffer_full") == 1;
      },
      "to report DEGRADED with the error bit"));
  // The Maestro takes it home at the speed limit; the next poll reads a clean register.
  ASSERT_TRUE(r.state_until(
      [](const Rig::Seen& s) { return std::abs(s.angle_rad) < kQusTolRad && s.errors == 0; },
      "home", 15s));
  r.send(M_PI / 4);
  EXPECT_TRUE(r.status.wait_until(
      [](const test::ComponentStatusView& v) {
        return v.state == encircle_msg_STATE_ACTIVE && v.last_error.empty();
      },
      "to be ACTIVE again after a fresh command"));
  EXPECT_EQ(r.fake.snapshot().violations, 0u) << r.fake.snapshot().last_violation;
}

TEST(PanServoComponent, UnplugReplugNothingMovesUntilAFreshCommand) {
  Rig r;
  ASSERT_TRUE(r.ready());
  r.send(0.3);
  ASSERT_TRUE(test::wait_until([&] { return r.fake.snapshot().set_targets == 1; }, "Set Target"));
  r.fake.unplug();
  ASSERT_TRUE(r.state_until([](const Rig::Seen& s) { return !s.connected; }, "disconnected"));
  EXPECT_TRUE(std::isnan(r.last.angle_rad));
  EXPECT_TRUE(r.status.wait_until(
      [&](const test::ComponentStatusView& v) {
        return v.state == encircle_msg_STATE_DEGRADED &&
               v.last_error.find(r.link) != std::string::npos;
      },
      "to report DEGRADED naming the device"));
  for (int i = 0; i < 5; ++i) {  // commands while unplugged: dropped
    r.send(-0.5);
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_TRUE(r.status.wait_for_counter("commands_not_connected", 1));
  r.fake.take_received();  // what came before the unplug
  r.fake.replug();         // a power cycle: the channel is off again
  ASSERT_TRUE(r.state_until([](const Rig::Seen& s) { return s.connected; }, "reconnected"));
  std::this_thread::sleep_for(300ms);
  const auto after = r.fake.take_received();
  for (const auto& c : non_polls(after)) EXPECT_NE(c[0], 0x84) << "a target replayed";
  EXPECT_EQ(r.fake.snapshot().channels[1].target_qus, 0) << "moved without a fresh command";
  EXPECT_EQ(non_polls(after).front(), (Bytes{0x87, 0x01, 20, 0x00})) << "limits set again";
  r.send(-0.5);
  EXPECT_TRUE(test::wait_until([&] { return r.fake.snapshot().channels[1].target_qus != 0; },
                               "the fresh command"));
  EXPECT_TRUE(r.status.wait_until(
      [](const test::ComponentStatusView& v) {
        return v.state == encircle_msg_STATE_ACTIVE && v.counter("connects") == 2;
      },
      "ACTIVE after the second connection"));
  EXPECT_EQ(r.fake.snapshot().violations, 0u) << r.fake.snapshot().last_violation;
}

TEST(PanServoComponent, SilentMaestroAndGarbageAreReportedNotFatal) {
  Rig r;
  ASSERT_TRUE(r.ready());
  r.fake.set_muted(true);
  ASSERT_TRUE(r.status.wait_until(
      [](const test::ComponentStatusView& v) {
        return v.state == encircle_msg_STATE_DEGRADED &&
               v.last_error.find("does not answer polls") != std::string::npos;
      },
      "to report a silent Maestro"));
  EXPECT_TRUE(r.state_until([](const Rig::Seen& s) { return !s.connected; }, "not answering"));
  r.fake.set_muted(false);
  r.fake.inject({0x42, 0x13, 0x37, 0xFF, 0x00, 0x01, 0x02});
  ASSERT_TRUE(r.status.wait_until(
      [](const test::ComponentStatusView& v) {
        return v.state == encircle_msg_STATE_ACTIVE &&
               v.counter("reply_garbage") + v.counter("unexpected_bytes") > 0;
      },
      "to count the garbage and answer again"));
  r.send(0.2);
  EXPECT_TRUE(
      r.state_until([](const Rig::Seen& s) { return std::abs(s.target_rad - 0.2) < kQusTolRad; },
                    "a command after the garbage"));
}

TEST(PanServoComponent, DeactivationHoldsWhereItIs) {
  Rig r(", speed_deg_s: 20");
  ASSERT_TRUE(r.ready());
  r.send(-M_PI / 2);  // from off: a jump to −90°
  ASSERT_TRUE(r.state_until(
      [](const Rig::Seen& s) { return std::abs(s.angle_rad + M_PI / 2) < kQusTolRad; }, "at −90°"));
  r.send(M_PI / 2);  // 180° at 20 °/s: 9 s
  ASSERT_TRUE(r.state_until([](const Rig::Seen& s) { return s.moving; }, "moving"));
  r.host->stop();
  // The bytes are on the line when stop() returns; the fake reads them within a few ms.
  ASSERT_TRUE(test::wait_until([&] { return r.fake.snapshot().channels[1].target_qus != 8000; },
                               "the hold (a target other than +90°)", 2s));
  const auto s = r.fake.snapshot();
  const auto& ch = s.channels[1];
  // The target is the position polled at deactivation: at 20 °/s = 111 µs/s = 4.4 qus per 10 ms,
  // the fake moved at most a few ticks since (5 qus each) — 100 qus is 4.5°.
  EXPECT_NEAR(ch.target_qus, ch.position_qus, 100);
  std::this_thread::sleep_for(300ms);
  const auto later = r.fake.snapshot().channels[1];
  EXPECT_EQ(later.position_qus, later.target_qus) << "stopped";
  EXPECT_EQ(later.target_qus, ch.target_qus);
  EXPECT_GT(later.target_qus, 0) << "held, pulses still on";
}

TEST(PanServoComponent, DeactivationReleasesWhenAsked) {
  Rig r(", release_on_stop: true");
  ASSERT_TRUE(r.ready());
  r.send(0.5);
  ASSERT_TRUE(test::wait_until([&] { return r.fake.snapshot().channels[1].target_qus != 0; },
                               "the target"));
  r.host->stop();
  EXPECT_TRUE(test::wait_until([&] { return r.fake.snapshot().channels[1].target_qus == 0; },
                               "the pulses off", 2s));
  EXPECT_EQ(r.fake.snapshot().violations, 0u) << r.fake.snapshot().last_violation;
}

}  // namespace
