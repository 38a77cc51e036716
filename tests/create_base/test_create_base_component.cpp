// create_base on topics against the fake Create on a pseudo-terminal: commands reach the wheels,
// the watchdog stops them 0.5 s after the last command (receive clock), odometry comes back,
// NaN is refused, an unplugged device is reopened and nothing moves until a fresh command, and
// deactivation leaves the robot stopped in Passive.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <mutex>
#include <thread>

#include "encircle/create_base/fake_create.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/test/component_host.hpp"
#include "encircle/test/dds_test.hpp"
#include "encircle/test/domain.hpp"
#include "encircle/test/status.hpp"

void encircle_register_component_create_base(encircle::runtime::Registry&);

using namespace encircle;
using namespace std::chrono_literals;
using create_base::FakeCreate;
using Clock = std::chrono::steady_clock;

namespace {

dds::QosProfile command_qos() {
  dds::QosProfile q;  // qos/profiles.yaml `command` as a writer offers it
  q.reliability = dds::Reliability::kBestEffort;
  q.depth = 1;
  q.deadline = 500ms;
  q.lifespan = 300ms;
  return q;
}

template <class Pred>
bool wait_until(Pred p, std::chrono::milliseconds timeout) {
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end) {
    if (p()) return true;
    std::this_thread::sleep_for(5ms);
  }
  return p();
}

struct Rig {
  std::string link = (std::filesystem::temp_directory_path() /
                      ("encircle_fake_create_" + std::to_string(::getpid()) + "_" +
                       ::testing::UnitTest::GetInstance()->current_test_info()->name()))
                         .string();
  FakeCreate fake;
  runtime::Registry reg;
  int domain = test::unique_domain();
  std::unique_ptr<test::ComponentHost> host;
  dds::Participant p{test::loopback(domain)};
  dds::Writer<ros_msg::Twist> cmd{p, "rt/rb/cmd_vel", command_qos()};
  test::StatusMonitor status{p, "create_base"};

  explicit Rig(create_base::oi::Model m)
      : fake(create_base::FakeCreateOptions{m, link, 2000, 2600}) {
    encircle_register_component_create_base(reg);
    host = std::make_unique<test::ComponentHost>(
        reg, domain,
        "- type: create_base\n"
        "  params: {robot: rb, device: " +
            link + ", model: " + create_base::oi::to_string(m) + ", reconnect_period_s: 0.2}\n");
    host->start();
  }
  void send(double v, double w = 0.0) {
    ros_msg::Twist t{};
    t.linear.x = v;
    t.angular.z = w;
    cmd.write(t);
  }
  /// The adapter has the robot in Safe mode, streaming, and says it is idle (ready for commands).
  bool ready() {
    dds::Reader<msg::BaseState> state(p, "rt/rb/base/state", dds::QosProfile{});
    bool idle = false;
    return cmd.wait_for_readers(1, 10s) && wait_until(
                                               [&] {
                                                 for (const auto& s : state.take()) {
                                                   idle = dds::view(s.data.drive_state) == "idle";
                                                 }
                                                 return idle;
                                               },
                                               5000ms);
  }
};

}  // namespace

TEST(CreateBaseComponent, DrivesThenWatchdogStopsWithinTimeoutPlusOnePeriod) {
  Rig r(create_base::oi::Model::kCreate2);
  ASSERT_TRUE(r.ready());
  std::mutex mu;
  Clock::time_point zero_at{};
  r.fake.set_drive_listener([&](const create_base::WheelSpeeds& w, Clock::time_point t) {
    std::lock_guard lk(mu);
    if (w.is_zero() && zero_at == Clock::time_point{}) zero_at = t;
  });
  dds::Reader<ros_msg::Odometry> odom(r.p, "rt/rb/odom", dds::QosProfile{});
  Clock::time_point last_sent{};
  const Clock::time_point first_sent = Clock::now();
  for (int i = 0; i < 20; ++i) {  // 20 Hz for 1 s
    {
      std::lock_guard lk(mu);
      zero_at = {};
    }
    r.send(0.2, 0.0);
    last_sent = Clock::now();
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_EQ(r.fake.snapshot().wheels, (create_base::WheelSpeeds{200, 200}));
  ASSERT_TRUE(wait_until(
      [&] {
        std::lock_guard lk(mu);
        return zero_at != Clock::time_point{};
      },
      2000ms));
  const double stop_s = std::chrono::duration<double>(zero_at - last_sent).count();
  // The rule: stale 0.5 s after reception, acted on at the next 15 ms tick. Reception is after
  // publication, so the zero comes ≥ 0.5 s after the last publication; ≤ 0.5 + 0.015 s plus
  // delivery and scheduling on a shared 2-core machine (0.1 s margin).
  EXPECT_GE(stop_s, 0.5);
  EXPECT_LE(stop_s, 0.5 + 0.015 + 0.1);
  EXPECT_TRUE(r.fake.snapshot().wheels.is_zero());
  // Odometry: 0.2 m/s from the first command until the zero, straight ahead (the fake integrates
  // in 15 ms steps and reports whole encoder counts: 4 cm covers both plus scheduling).
  std::this_thread::sleep_for(100ms);
  double x = 0, y = 0;
  for (const auto& s : odom.take()) {
    x = s.data.pose.pose.position.x;
    y = s.data.pose.pose.position.y;
  }
  const double driven_m = 0.2 * std::chrono::duration<double>(zero_at - first_sent).count();
  EXPECT_NEAR(x, driven_m, 0.04);
  EXPECT_NEAR(y, 0.0, 0.01);
  EXPECT_EQ(r.fake.snapshot().violations, 0u) << r.fake.snapshot().last_violation;
}

TEST(CreateBaseComponent, NonFiniteCommandStopsAndIsRefused) {
  Rig r(create_base::oi::Model::kCreate1);
  ASSERT_TRUE(r.ready());
  r.send(0.1);
  ASSERT_TRUE(wait_until(
      [&] {
        return r.fake.snapshot().wheels == create_base::WheelSpeeds{100, 100};
      },
      2000ms));
  r.send(std::numeric_limits<double>::quiet_NaN());
  EXPECT_TRUE(wait_until([&] { return r.fake.snapshot().wheels.is_zero(); }, 500ms));
  EXPECT_EQ(r.fake.snapshot().violations, 0u) << r.fake.snapshot().last_violation;
}

TEST(CreateBaseComponent, UnplugReplugNothingMovesUntilAFreshCommand) {
  Rig r(create_base::oi::Model::kCreate2);
  ASSERT_TRUE(r.ready());
  dds::Reader<msg::BaseState> state(r.p, "rt/rb/base/state", dds::QosProfile{});
  r.fake.unplug();
  bool disconnected_seen = false;
  ASSERT_TRUE(wait_until(
      [&] {
        for (const auto& s : state.take())
          disconnected_seen = disconnected_seen || !s.data.connected;
        return disconnected_seen;
      },
      3000ms));
  // Not fatal: DEGRADED on the status, naming what is missing, while it keeps reopening.
  EXPECT_TRUE(r.status.wait_until(
      [&](const test::ComponentStatusView& v) {
        return v.state == encircle_msg_STATE_DEGRADED &&
               v.last_error.find(r.link) != std::string::npos;
      },
      "to report DEGRADED naming the device"));
  for (int i = 0; i < 5; ++i) {  // commands while unplugged go nowhere
    r.send(0.3);
    std::this_thread::sleep_for(20ms);
  }
  const auto commands_before = r.fake.snapshot().commands;
  r.fake.replug();
  // The adapter reopens (every 0.2 s here) and restarts the OI: Start, Safe, Stream, zero.
  ASSERT_TRUE(wait_until(
      [&] {
        return r.fake.snapshot().commands > commands_before + 3 && r.fake.snapshot().streaming;
      },
      3000ms));
  EXPECT_TRUE(r.status.wait_until(
      [](const test::ComponentStatusView& v) {
        return v.state == encircle_msg_STATE_ACTIVE && v.last_error.empty();
      },
      "to report ACTIVE again once the robot streams"));
  std::this_thread::sleep_for(200ms);
  EXPECT_TRUE(r.fake.snapshot().wheels.is_zero()) << "moved without a fresh command";
  r.send(0.15);
  EXPECT_TRUE(wait_until(
      [&] {
        return r.fake.snapshot().wheels == create_base::WheelSpeeds{150, 150};
      },
      2000ms));
  EXPECT_EQ(r.fake.snapshot().violations, 0u) << r.fake.snapshot().last_violation;
}

TEST(CreateBaseComponent, BumpStopsAndGarbageIsSkipped) {
  Rig r(create_base::oi::Model::kCreate1);
  ASSERT_TRUE(r.ready());
  r.send(0.2);
  ASSERT_TRUE(wait_until(
      [&] {
        return r.fake.snapshot().wheels == create_base::WheelSpeeds{200, 200};
      },
      2000ms));
  // Garbage and a truncated frame on the line: skipped, the stream resynchronises.
  r.fake.inject({19, 40, 7, 0, 0xFF, 19, 19, 0x42, 0x00});
  r.fake.set_bumps(true, false);
  EXPECT_TRUE(wait_until([&] { return r.fake.snapshot().wheels.is_zero(); }, 500ms));
  r.send(0.2);  // forward refused while bumped
  std::this_thread::sleep_for(100ms);
  EXPECT_TRUE(r.fake.snapshot().wheels.is_zero());
  r.send(-0.1);  // backing away is allowed
  EXPECT_TRUE(wait_until(
      [&] {
        return r.fake.snapshot().wheels == create_base::WheelSpeeds{-100, -100};
      },
      1000ms));
}

TEST(CreateBaseComponent, DeactivationStopsAndReturnsToPassive) {
  Rig r(create_base::oi::Model::kCreate2);
  ASSERT_TRUE(r.ready());
  r.send(0.2);
  ASSERT_TRUE(wait_until([&] { return !r.fake.snapshot().wheels.is_zero(); }, 2000ms));
  r.host->stop();
  const auto s = r.fake.snapshot();
  EXPECT_TRUE(wait_until(
      [&] { return r.fake.snapshot().mode == create_base::oi::OiMode::kPassive; }, 1000ms));
  EXPECT_TRUE(r.fake.snapshot().wheels.is_zero());
  (void)s;
}
