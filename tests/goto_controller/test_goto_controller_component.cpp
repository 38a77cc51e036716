// The goto_controller component on topics (wall clock, 20 Hz): rt/r1/pose and rt/r1/goal_pose
// in, rt/r1/cmd_vel out. Hand-worked command from the core's law; a stale pose stops the robot
// (stopped_pose_stale), a non-finite goal is refused (goals_rejected) and the previous goal kept;
// stopping the host leaves a zero command.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

#include "encircle/core/angles.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/runtime/clock.hpp"
#include "encircle/test/harness.hpp"

void encircle_register_component_goto_controller(encircle::runtime::Registry&);

using namespace encircle;
using namespace std::chrono_literals;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Command {
  double v = kNaN, omega = kNaN;
  bool zero() const { return v == 0.0 && omega == 0.0; }
};

class GotoOnTopics : public ::testing::Test {
 protected:
  GotoOnTopics()
      : reg_(test::registry_with({encircle_register_component_goto_controller})),
        domain_(test::unique_domain()),
        host_(reg_, domain_,
              "- type: goto_controller\n"
              "  name: go\n"
              "  params: {robot: r1, heading_gain_per_s: 1.0}\n"),
        p_(test::loopback(domain_)),
        status_(p_, "go") {
    host_.start();
  }
  void SetUp() override {
    ASSERT_TRUE(test::readers_matched(pose_));
    ASSERT_TRUE(test::readers_matched(goal_));
    ASSERT_TRUE(test::writers_matched(cmd_));
  }
  void pose(double x, double y, double yaw) {
    dds::Sample<ros_msg::PoseWithCovarianceStamped> s;
    dds::fill_header(s->header, runtime::wall_now(), "world");
    s->pose.pose = dds::planar_pose(x, y, yaw);
    pose_.write(*s);
  }
  void goal(double x, double y, double yaw) {
    dds::Sample<ros_msg::PoseStamped> s;
    dds::fill_header(s->header, runtime::wall_now(), "world");
    s->pose = dds::planar_pose(x, y, yaw);
    goal_.write(*s);
  }
  void take() {
    test::drain(cmd_, [&](const auto& s) { last_ = {s.data.linear.x, s.data.angular.z}; });
  }
  template <class Step, class Done>
  ::testing::AssertionResult drive(Step&& step, Done&& done, const std::string& what) {
    return test::wait_until(
        [&] {
          step();
          std::this_thread::sleep_for(25ms);
          take();
          return done();
        },
        what, test::kWaitTimeout,
        [&] {
          return "last command v = " + std::to_string(last_.v) +
                 ", ω = " + std::to_string(last_.omega);
        });
  }

  runtime::Registry reg_;
  int domain_;
  test::ComponentHost host_;
  dds::Participant p_;
  test::StatusMonitor status_;
  dds::Writer<ros_msg::PoseWithCovarianceStamped> pose_{p_, "rt/r1/pose", test::profile("state")};
  dds::Writer<ros_msg::PoseStamped> goal_{p_, "rt/r1/goal_pose", test::profile("state")};
  dds::Reader<ros_msg::Twist> cmd_{p_, "rt/r1/cmd_vel", test::observer_of("command")};
  Command last_;
};

// Robot at the origin heading π/4, goal 1 m along +x: v = 0.3·cos(π/4) = 0.212132 m/s,
// ω = 0.212132·sin(−π/4) − π/4 = −0.935398 rad/s (test_goto_controller.cpp works it out).
const Command kHandWorked{0.3 * std::sqrt(0.5), -0.15 - kPi / 4};

bool is_hand_worked(const Command& c) {
  return std::abs(c.v - kHandWorked.v) < 1e-9 && std::abs(c.omega - kHandWorked.omega) < 1e-9;
}

}  // namespace

TEST_F(GotoOnTopics, DrivesTheHandWorkedCommandAndStopsOnAStalePose) {
  ASSERT_TRUE(status_.wait_for_counter("stopped_no_pose", 1));
  ASSERT_TRUE(drive(
      [&] {
        pose(0.0, 0.0, kPi / 4);
        goal(1.0, 0.0, 0.0);
      },
      [&] { return is_hand_worked(last_); }, "the hand-worked command"));
  // No more poses: after pose_deadline_s (0.5 s) the commands are zero.
  ASSERT_TRUE(drive([] {}, [&] { return last_.zero(); }, "a zero command"));
  ASSERT_TRUE(status_.wait_for_counter("stopped_pose_stale", 1));
  EXPECT_EQ(status_.last().state, encircle_msg_STATE_ACTIVE);
}

TEST_F(GotoOnTopics, NonFiniteGoalIsRefusedAndThePreviousKept) {
  ASSERT_TRUE(drive(
      [&] {
        pose(0.0, 0.0, kPi / 4);
        goal(1.0, 0.0, 0.0);
      },
      [&] { return is_hand_worked(last_); }, "the hand-worked command"));
  ASSERT_TRUE(drive(
      [&] {
        pose(0.0, 0.0, kPi / 4);
        goal(kNaN, 0.0, 0.0);
      },
      [&] { return status_.poll().counter("goals_rejected") >= 3; }, "three goals refused"));
  take();
  EXPECT_TRUE(is_hand_worked(last_)) << "v = " << last_.v << ", ω = " << last_.omega;
  EXPECT_EQ(status_.last().last_error, "");
}

TEST_F(GotoOnTopics, StoppingTheHostLeavesAZeroCommand) {
  ASSERT_TRUE(drive(
      [&] {
        pose(0.0, 0.0, kPi / 4);
        goal(1.0, 0.0, 0.0);
      },
      [&] { return is_hand_worked(last_); }, "the hand-worked command"));
  std::atomic<bool> stopped{false};
  std::thread stopper([&] {
    host_.stop();
    stopped = true;
  });
  while (!stopped) {
    take();
    std::this_thread::sleep_for(2ms);
  }
  stopper.join();
  take();
  EXPECT_EQ(host_.stop().exit_code, 0) << host_.stop().reason;
  EXPECT_TRUE(last_.zero()) << "last command v = " << last_.v << ", ω = " << last_.omega;
}
