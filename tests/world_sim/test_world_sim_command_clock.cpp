// world_sim on topics: a command's freshness is judged on world_sim's receive clock. A writer
// whose clock runs 10 s ahead stamps its one command "fresh for 10.5 s"; the robot must still stop
// within command_timeout_s of receiving it. And a writer whose clock runs 10 s behind still drives.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/test/harness.hpp"
#include "encircle/test/wait.hpp"

void encircle_register_component_world_sim(encircle::runtime::Registry&);

using namespace encircle;
using namespace std::chrono_literals;

namespace {

dds::QosProfile reliable(int depth) {
  dds::QosProfile q;
  q.reliability = dds::Reliability::kReliable;
  q.depth = depth;
  return q;
}

/// As qos/profiles.yaml `command` offers it (deadline 500 ms), without the lifespan: these tests
/// are about world_sim's own rule, not about DDS dropping old samples.
dds::QosProfile command() {
  dds::QosProfile q = reliable(1);
  q.deadline = std::chrono::milliseconds(500);
  return q;
}

/// Speed of robot r1 in the newest ground truth (NaN when none arrived within 2 s).
double r1_speed(dds::Reader<msg::GroundTruth>& truth) {
  double v = std::nan("");
  const auto deadline = std::chrono::steady_clock::now() + 2s;
  while (std::isnan(v) && std::chrono::steady_clock::now() < deadline) {
    truth.wait_for_data(100ms);
    for (const auto& s : truth.take()) {
      for (const auto& r : dds::as_span(s.data.robots)) {
        if (dds::view(r.name) == "r1") v = r.velocity.linear.x;
      }
    }
  }
  return v;
}

struct WorldSimHost {
  runtime::Registry reg = test::registry_with({encircle_register_component_world_sim});
  int domain = test::unique_domain();
  test::ComponentHost host{
      reg, domain,
      "- type: world_sim\n"
      "  params: {robots: [r1], reference: false, stop_when_path_completed: false,\n"
      "           target_path: stationary, command_timeout_s: 0.5, truth_period_s: 0.05}\n"};
  WorldSimHost() { host.start(); }
};

}  // namespace

TEST(WorldSimCommandClock, FutureStampedCommandStopsHalfASecondAfterReception) {
  WorldSimHost w;
  dds::Participant p(test::loopback(w.domain));
  dds::Writer<ros_msg::Twist> cmd(p, "rt/r1/cmd_vel", command());
  dds::Reader<msg::GroundTruth> truth(p, "rt/sim/ground_truth", reliable(1));
  ASSERT_TRUE(cmd.wait_for_readers(1, 10s));
  ASSERT_TRUE(truth.wait_for_writers(1, 10s));
  ros_msg::Twist t{};
  t.linear.x = 0.3;
  // One command, stamped 10 s in the writer's future.
  cmd.write(t, Time::from_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                 std::chrono::system_clock::now().time_since_epoch())
                                 .count()) +
                   10s);
  // Bounded waits rather than a sample after a fixed sleep, so a loaded machine delays them
  // instead of failing them. The robot moves while the command is fresh (0.5 s of reception)...
  double v = 0.0;
  const auto seen = [&v] { return "r1 speed " + std::to_string(v) + " m/s"; };
  EXPECT_TRUE(test::wait_until([&] { return (v = r1_speed(truth)) > 0.05; },
                               "r1 to move on the fresh command", 5s, seen));
  // ... and stops by itself after 0.5 s + deceleration from <= 0.3 m/s at 0.5 m/s^2 (0.6 s).
  // The bound (5 s) can fail: a command trusted for its 10.5 s stamp would keep r1 going.
  EXPECT_TRUE(test::wait_until([&] { return (v = r1_speed(truth)) == 0.0; },
                               "r1 to stop despite the command's future stamp", 5s, seen));
}

TEST(WorldSimCommandClock, PastStampedCommandStillDrives) {
  WorldSimHost w;
  dds::Participant p(test::loopback(w.domain));
  dds::Writer<ros_msg::Twist> cmd(p, "rt/r1/cmd_vel", command());
  dds::Reader<msg::GroundTruth> truth(p, "rt/sim/ground_truth", reliable(1));
  ASSERT_TRUE(cmd.wait_for_readers(1, 10s));
  ASSERT_TRUE(truth.wait_for_writers(1, 10s));
  ros_msg::Twist t{};
  t.linear.x = 0.3;
  const auto behind = Time::from_ns(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count()) -
                      10s;
  for (int i = 0; i < 10; ++i) {  // 20 Hz for 0.5 s, every stamp 10 s old
    cmd.write(t, behind + std::chrono::milliseconds(50 * i));
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_GT(r1_speed(truth), 0.05) << "a writer whose clock runs behind never moved its robot";
}
