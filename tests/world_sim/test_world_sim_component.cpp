// world_sim on topics (wall clock): the world it starts in as ground truth, the reference source's
// poses and dynamic points (noise off: exact), velocity commands saturated to the Create limits,
// and bad commands (NaN, stale) stopping the robot, counted on rt/encircle/status.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <thread>

#include "encircle/core/angles.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/runtime/clock.hpp"
#include "encircle/test/harness.hpp"

void encircle_register_component_world_sim(encircle::runtime::Registry&);

using namespace encircle;
using namespace std::chrono_literals;

namespace {

constexpr double kTol = 1e-9;
// d̂_T for the default camera and target (eq. 3): 643 · 0.86 / (0.6 · 480) = 1.920069 m.
const double kD = 643.0 * 0.86 / (0.6 * 480.0);

// The target stands at the origin (stationary path, start (0, 0)). r1 at (0, −d̂_T) heading +x:
// its side camera (90° left) looks along +y at the target. r2 30° further round the target,
// (d̂_T·sin 30°, −d̂_T·cos 30°) heading 30°: its camera looks along 120°, at the target too. Two
// views of the target: the reference source emits dynamic points.
std::string world(const std::string& extra = "") {
  return "- type: world_sim\n"
         "  name: world\n"
         "  params: {robots: [r1, r2], target_path: stationary, stop_when_path_completed: false,\n"
         "           initial_poses: [[0, " +
         std::to_string(-kD) + ", 0], [" + std::to_string(kD * 0.5) + ", " +
         std::to_string(-kD * std::sqrt(3.0) / 2) +
         ", 30]],\n"
         "           pose_position_sigma_m: 0, pose_yaw_sigma_deg: 0, latency_s: 0, point_sigma_m: "
         "0,\n"
         "           outlier_fraction: 0, num_points: 40, command_timeout_s: 0.5" +
         extra + "}\n";
}

struct RobotTruth {
  double x, y, yaw, v, omega;
  Eigen::Vector3d camera;
};

class WorldSimOnTopics : public ::testing::Test {
 protected:
  void SetUp() override {
    host_.start();
    ASSERT_TRUE(test::readers_matched(cmd_));
    ASSERT_TRUE(test::writers_matched(truth_));
  }

  /// Takes the ground truth that arrived; keeps the latest per robot.
  void take_truth() {
    test::drain(truth_, [&](const auto& s) {
      target_ = {s.data.target_pose.position.x, s.data.target_pose.position.y,
                 s.data.target_height_m, s.data.target_radius_m};
      for (const auto& r : dds::as_span(s.data.robots)) {
        robots_[std::string(dds::view(r.name))] = {
            r.pose.position.x,
            r.pose.position.y,
            dds::yaw_of(r.pose.orientation),
            r.velocity.linear.x,
            r.velocity.angular.z,
            {r.camera_pose.position.x, r.camera_pose.position.y, r.camera_pose.position.z}};
      }
      ++truth_samples_;
    });
  }

  void command(double v, double omega) {
    ros_msg::Twist t{};
    t.linear.x = v;
    t.angular.z = omega;
    cmd_.write(t);
  }

  /// Sends (v, ω) at 20 Hz until r1's true velocity satisfies `ok`; bounded.
  ::testing::AssertionResult drive_until(double v, double omega,
                                         const std::function<bool(const RobotTruth&)>& ok,
                                         const std::string& what, bool send = true) {
    return test::wait_until(
        [&] {
          if (send) command(v, omega);
          std::this_thread::sleep_for(50ms);
          take_truth();
          return robots_.count("r1") && ok(robots_.at("r1"));
        },
        what, test::kWaitTimeout,
        [&] {
          if (!robots_.count("r1")) return std::string("no truth of r1");
          return "r1 v = " + std::to_string(robots_.at("r1").v) +
                 ", ω = " + std::to_string(robots_.at("r1").omega);
        });
  }

  runtime::Registry reg_ = test::registry_with({encircle_register_component_world_sim});
  int domain_ = test::unique_domain();
  dds::Participant p_{test::loopback(domain_)};
  test::StatusMonitor status_{p_, "world"};
  test::ComponentHost host_{reg_, domain_, world()};
  dds::Writer<ros_msg::Twist> cmd_{p_, "rt/r1/cmd_vel", test::profile("command")};
  dds::Reader<msg::GroundTruth> truth_{p_, "rt/sim/ground_truth", test::observer_of("truth")};
  std::map<std::string, RobotTruth> robots_;
  struct {
    double x = NAN, y = NAN, height = NAN, radius = NAN;
  } target_;
  int truth_samples_ = 0;
};

}  // namespace

// Ground truth before any command: the robots where they were placed, still, cameras 0.45 m up;
// the target at the origin with its model. The reference poses (noise and latency off) are the
// true poses exactly; the dynamic points lie on the target (prism of circumradius 0.2 m, 0.86 m
// tall) and are seen by both cameras.
TEST_F(WorldSimOnTopics, PublishesTheWorldAndExactReferenceOutputs) {
  dds::Reader<ros_msg::PoseWithCovarianceStamped> pose(p_, "rt/r2/pose",
                                                       test::observer_of("state"));
  dds::Reader<msg::DynamicPoints> points(p_, "rt/slam/dynamic_points", test::observer_of("state"));
  ASSERT_TRUE(test::writers_matched(pose));
  ASSERT_TRUE(test::writers_matched(points));
  ASSERT_TRUE(test::wait_until(
      [&] {
        take_truth();
        return robots_.size() == 2;
      },
      "ground truth of both robots"));
  const auto& r1 = robots_.at("r1");
  EXPECT_NEAR(r1.x, 0.0, kTol);
  EXPECT_NEAR(r1.y, -kD, 1e-6);  // the manifest carries 6 decimals
  EXPECT_NEAR(r1.yaw, 0.0, kTol);
  EXPECT_EQ(r1.v, 0.0);
  EXPECT_EQ(r1.omega, 0.0);
  EXPECT_NEAR(r1.camera.z(), 0.45, kTol);
  EXPECT_NEAR(r1.camera.x(), 0.0, kTol);
  const auto& r2 = robots_.at("r2");
  EXPECT_NEAR(r2.yaw, deg_to_rad(30.0), kTol);
  EXPECT_NEAR(std::hypot(r2.x, r2.y), kD, 2e-6);
  EXPECT_NEAR(target_.x, 0.0, kTol);
  EXPECT_NEAR(target_.y, 0.0, kTol);
  EXPECT_EQ(target_.height, 0.86);
  EXPECT_EQ(target_.radius, 0.2);

  bool pose_checked = false;
  ASSERT_TRUE(test::take_until(
      pose, 1,
      [&](const auto& s) {
        EXPECT_NEAR(s.data.pose.pose.position.x, r2.x, kTol);
        EXPECT_NEAR(s.data.pose.pose.position.y, r2.y, kTol);
        EXPECT_NEAR(dds::yaw_of(s.data.pose.pose.orientation), deg_to_rad(30.0), kTol);
        EXPECT_EQ(s.data.pose.covariance[0], 0.0) << "σ = 0";
        pose_checked = true;
      },
      "a reference pose of r2"));
  EXPECT_TRUE(pose_checked);
  std::size_t n_points = 0;
  ASSERT_TRUE(test::take_until(
      points, 1,
      [&](const auto& s) {
        for (const auto& p : dds::as_span(s.data.points)) {
          ++n_points;
          EXPECT_EQ(p.point_class, encircle_msg_POINT_DYNAMIC);
          EXPECT_GE(p.num_views, 2u);
          EXPECT_LE(std::hypot(p.position.x, p.position.y), 0.2 + kTol) << "off the target";
          EXPECT_GE(p.position.z, -kTol);
          EXPECT_LE(p.position.z, 0.86 + kTol);
        }
      },
      "a batch of dynamic points"));
  EXPECT_EQ(n_points, 40u) << "num_points, no outliers";
}

// v = 0.8 m/s is saturated to the Create's 0.5 m/s; ω = 3 rad/s to 2 rad/s. A NaN command is
// rejected and the robot decelerates to a stop; so does a robot whose commands stop (stale after
// command_timeout_s). r2, never commanded, stays still. All counted; the component never errs.
TEST_F(WorldSimOnTopics, CommandsAreSaturatedAndBadOnesStopTheRobot) {
  ASSERT_TRUE(drive_until(
      0.8, 0.0, [](const RobotTruth& r) { return r.v == 0.5; }, "r1 at 0.5 m/s"));
  ASSERT_TRUE(status_.wait_for_counter("r1.commands_saturated", 1));

  ASSERT_TRUE(drive_until(
      std::nan(""), 0.0, [](const RobotTruth& r) { return r.v == 0.0; }, "r1 stopped by NaN"));
  ASSERT_TRUE(status_.wait_for_counter("commands_rejected", 1));

  ASSERT_TRUE(drive_until(
      0.0, 3.0, [](const RobotTruth& r) { return r.omega == 2.0; }, "r1 turning at 2 rad/s"));
  const double stale_before = status_.poll().counter("r1.stale_steps");
  ASSERT_TRUE(drive_until(
      0.0, 0.0, [](const RobotTruth& r) { return r.omega == 0.0 && r.v == 0.0; },
      "r1 stopped once its commands went stale", /*send=*/false));
  // 0.5 s without a fresh command at 100 Hz steps: tens of stale steps more.
  ASSERT_TRUE(status_.wait_for_counter("r1.stale_steps", stale_before + 10));

  take_truth();
  EXPECT_EQ(robots_.at("r2").v, 0.0);
  EXPECT_EQ(robots_.at("r2").omega, 0.0);
  EXPECT_GT(status_.last().counter("r2.stale_steps"), 0.0) << "never commanded";
  EXPECT_EQ(status_.last().state, encircle_msg_STATE_ACTIVE);
  EXPECT_EQ(status_.last().last_error, "");
  EXPECT_EQ(host_.stop().exit_code, 0);
}

// Seed 001 §11-12 on topics: r1 a holonomic camera body taking rt/r1/goal_pose, r2 a unicycle
// with its camera on a pan joint (rt/r2/pan/command -> rt/r2/pan/state). The body reaches the
// goal (x, y, lift, heading) and its camera follows (0.45 m + lift up, looking heading + 90°);
// the joint reaches the commanded angle and reports it, connected; a NaN pan command and a lift
// beyond max_lift_m are refused, counted, and the previous goals kept.
TEST(WorldSimBodiesOnTopics, HolonomicBodyAndPanJoint) {
  runtime::Registry reg = test::registry_with({encircle_register_component_world_sim});
  const int domain = test::unique_domain();
  dds::Participant p(test::loopback(domain));
  test::StatusMonitor status(p, "world");
  test::ComponentHost host(reg, domain,
                           world(", holonomic: [r1], pan: [r2], holonomic_speed_mps: 1.0,\n"
                                 "           holonomic_yaw_rate_deg_s: 180, pan_rate_deg_s: 180,\n"
                                 "           pan_accel_deg_s2: 720"));
  host.start();
  dds::Writer<ros_msg::PoseStamped> goal(p, "rt/r1/goal_pose", test::profile("state"));
  dds::Writer<msg::PanCommand> pan(p, "rt/r2/pan/command", test::profile("command"));
  dds::Reader<msg::PanState> pan_state(p, "rt/r2/pan/state", test::observer_of("state"));
  dds::Reader<msg::GroundTruth> truth(p, "rt/sim/ground_truth", test::observer_of("truth"));
  ASSERT_TRUE(test::readers_matched(goal));
  ASSERT_TRUE(test::readers_matched(pan));
  ASSERT_TRUE(test::writers_matched(pan_state));

  const auto send_goal = [&](double x, double y, double lift, double yaw) {
    dds::Sample<ros_msg::PoseStamped> s;
    dds::fill_header(s->header, runtime::wall_now(), "world");
    s->pose = dds::planar_pose(x, y, yaw);
    s->pose.position.z = lift;
    goal.write(*s);
  };
  const auto send_pan = [&](double angle) {
    dds::Sample<msg::PanCommand> s;
    dds::fill_header(s->header, runtime::wall_now(), 0, "r2/pan");
    s->angle_rad = angle;
    pan.write(*s);
  };
  std::optional<Eigen::Isometry3d> camera;
  std::optional<double> angle;
  bool connected = false;
  const auto take = [&] {
    test::drain(truth, [&](const auto& s) {
      for (const auto& r : dds::as_span(s.data.robots)) {
        if (dds::view(r.name) == "r1") camera = dds::to_eigen(r.camera_pose);
      }
    });
    test::drain(pan_state, [&](const auto& s) {
      angle = s.data.angle_rad;
      connected = s.data.connected;
    });
  };
  ASSERT_TRUE(test::wait_until(
      [&] {
        send_goal(0.3, -1.5, 0.2, kPi / 2);
        send_pan(-kPi / 4);
        std::this_thread::sleep_for(50ms);
        take();
        return camera && angle &&
               (camera->translation() - Eigen::Vector3d(0.3, -1.5, 0.65)).norm() < 1e-6 &&
               std::abs(*angle + kPi / 4) < 1e-9;
      },
      "r1's camera at (0.3, -1.5, 0.65) and r2's pan at -45°"));
  // Heading 90° + mount 90°: the optical axis looks along -x.
  EXPECT_NEAR(camera->linear().col(2).x(), -1.0, 1e-9);
  EXPECT_TRUE(connected);

  send_pan(std::nan(""));
  send_goal(0.0, 0.0, 5.0, 0.0);  // lift beyond max_lift_m (1 m)
  ASSERT_TRUE(status.wait_for_counter("pan_commands_refused", 1));
  ASSERT_TRUE(status.wait_for_counter("pose_commands_refused", 1));
  std::this_thread::sleep_for(200ms);
  take();
  EXPECT_NEAR((camera->translation() - Eigen::Vector3d(0.3, -1.5, 0.65)).norm(), 0.0, 1e-6);
  EXPECT_NEAR(*angle, -kPi / 4, 1e-9);
  EXPECT_EQ(status.last().last_error, "");
}
