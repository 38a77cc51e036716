// The world (encircle/world_sim/world.hpp): placement, commands, limits, staleness, walls, truth.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "encircle/core/check.hpp"
#include "encircle/world_sim/world.hpp"

namespace encircle::world_sim {
namespace {

constexpr double kTol = 1e-9;

Time at_s(double s) { return Time::from_seconds(s); }

// One robot at `pose`, the target standing at the origin.
WorldOptions one_robot(geometry::Pose2D pose) {
  WorldOptions o;
  o.robot_names = {"r1"};
  o.placement.explicit_poses = {pose};
  o.target.kind = TargetPathKind::kStationary;
  return o;
}

TEST(Placement, DefaultMatchesThePaper) {
  // d̂_T = f·H_T / (0.6·480) = 643·0.86 / 288 = 1.920069 m (eq. 3);
  // d̂_N = 2·d̂_T·sin 15° = 0.993902 m (eq. 4). Three robots on y = −d̂_T at x = −d̂_N, 0, +d̂_N,
  // each turned so its camera (yaw + 90°) looks at the origin: the middle one has yaw 0.
  const World w(WorldOptions{});
  const GroundTruth g = w.truth();
  const double dT = 643.0 * 0.86 / 288.0;
  const double dN = 2.0 * dT * std::sin(deg_to_rad(15.0));
  ASSERT_EQ(g.robots.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const auto& r = g.robots[static_cast<std::size_t>(i)];
    EXPECT_NEAR(r.pose.x_m, (i - 1) * dN, kTol);
    EXPECT_NEAR(r.pose.y_m, -dT, kTol);
    // Optical axis through the origin.
    const double look = r.pose.yaw_rad + kPi / 2.0;
    EXPECT_NEAR(angle_diff(look, std::atan2(-r.pose.y_m, -r.pose.x_m)), 0.0, kTol);
  }
  EXPECT_NEAR(g.robots[1].pose.yaw_rad, 0.0, kTol);
}

TEST(Placement, InitialPlacementSeesTheTargetStartFromAtLeastTwoCameras) {
  // Every camera is aimed at the start (0, 0) from 1.92 … 2.43 m (4 robots: outer ones at
  // x = ±1.49): the whole 0.86 m target fits in each 640×480 view.
  for (int n : {2, 3, 4}) {
    WorldOptions o;
    o.robot_names.clear();
    for (int i = 0; i < n; ++i) o.robot_names.push_back(std::string("r").append(std::to_string(i + 1)));  // (GCC 12 -Wrestrict false positive on "r" + s)
    const GroundTruth g = World(o).truth();
    EXPECT_GE(g.num_cameras_seeing_whole_target, 2) << n;
    EXPECT_EQ(g.num_cameras_seeing_whole_target, n) << n;
  }
}

TEST(Placement, ParallelHeadingsMissTheTargetFromTheOuterRobots) {
  // aim_cameras = false: all robots face +x; the outer ones see the origin at atan(0.994/1.92) =
  // 27.4° off axis, beyond the 26.4° half field of view, so only the middle camera sees it whole.
  WorldOptions o;
  o.placement.aim_cameras = false;
  const GroundTruth g = World(o).truth();
  EXPECT_EQ(g.num_cameras_seeing_whole_target, 1);
  EXPECT_TRUE(g.robots[1].sees_whole_target);
}

TEST(Placement, ExplicitPosesAreUsedAsGiven) {
  WorldOptions o;
  o.robot_names = {"a", "b"};
  o.placement.explicit_poses = {{1.0, 2.0, 0.5}, {-1.0, -2.0, -0.5}};
  const GroundTruth g = World(o).truth();
  EXPECT_EQ(g.robots[0].name, "a");
  EXPECT_EQ(g.robots[0].pose.x_m, 1.0);
  EXPECT_EQ(g.robots[0].pose.yaw_rad, 0.5);
  EXPECT_EQ(g.robots[1].pose.y_m, -2.0);
}

TEST(Placement, RobotInAWallIsRejected) {
  // x = 6.4 is 0.1 m from the wall at 6.5, less than the 0.17 m body radius.
  EXPECT_THROW(World(one_robot({6.4, 0.0, 0.0})), InvalidArgument);
  WorldOptions o;
  o.placement.explicit_poses = {{0.0, 0.0, 0.0}};  // 1 pose for 3 robots
  EXPECT_THROW(World{o}, InvalidArgument);
}

TEST(WorldOptions, DuplicateRobotNamesAreRejected) {
  WorldOptions o;
  o.robot_names = {"r1", "r1"};
  try {
    o.validate();
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("world_sim.robot_names"), std::string::npos) << e.what();
  }
}

TEST(World, StepsStayOnTheGrid) {
  // 10 ms steps: step_to(1.005 s) takes 100 steps and stops at 1.000 s; step_to(0.5 s) is a no-op.
  World w(one_robot({0.0, -2.0, 0.0}));
  EXPECT_EQ(w.step_to(at_s(1.005)), 100);
  EXPECT_EQ(w.now(), at_s(1.0));
  EXPECT_EQ(w.step_to(at_s(0.5)), 0);
  EXPECT_EQ(w.truth().stamp, at_s(1.0));
}

TEST(World, StraightDriveWithAccelerationRamp) {
  // Command 0.3 m/s, refreshed every 0.1 s, for 2 s (200 steps). Ramp: +0.005 m/s per step for 60
  // steps (Σ 0.005·k·0.01, k = 1..60 = 0.0915 m), then 140 steps at 0.3 m/s (0.42 m): x = 0.5115 m.
  World w(one_robot({0.0, -2.0, 0.0}));
  for (int k = 0; k < 20; ++k) {
    ASSERT_EQ(w.set_command("r1", 0.3, 0.0, w.now()), CommandStatus::kAccepted);
    w.step_to(w.now() + seconds_to_duration(0.1));
  }
  const GroundTruth g = w.truth();
  EXPECT_NEAR(g.robots[0].pose.x_m, 0.5115, 1e-9);
  EXPECT_NEAR(g.robots[0].pose.y_m, -2.0, kTol);
  EXPECT_NEAR(g.robots[0].velocity.v_mps, 0.3, kTol);
  EXPECT_TRUE(g.robots[0].command_fresh);
}

TEST(World, StaleCommandStopsTheRobot) {
  // One command at t = 0, timeout 0.5 s: executed in the 51 steps starting at 0 … 0.50 s (peak
  // v = 51·0.005 = 0.255 m/s at 0.51 s), then the robot decelerates at 0.5 m/s² and stands still
  // from 1.02 s on; it never resumes on the old command.
  World w(one_robot({0.0, -2.0, 0.0}));
  w.set_command("r1", 0.3, 0.0, at_s(0.0));
  w.step_to(at_s(0.51));
  EXPECT_NEAR(w.truth().robots[0].velocity.v_mps, 0.255, kTol);
  w.step_to(at_s(1.02));
  EXPECT_NEAR(w.truth().robots[0].velocity.v_mps, 0.0, kTol);
  EXPECT_FALSE(w.truth().robots[0].command_fresh);
  w.step_to(at_s(1.1));
  EXPECT_EQ(w.truth().robots[0].velocity.v_mps, 0.0);
  const double x_stopped = w.truth().robots[0].pose.x_m;
  w.step_to(at_s(5.0));
  EXPECT_EQ(w.truth().robots[0].pose.x_m, x_stopped);
  EXPECT_EQ(w.diagnostics().robots[0].stale_steps, 500u - 51u);
}

TEST(World, CommandOlderThanTheTimeoutIsNeverExecuted) {
  // At t = 2 s a command stamped 1.4 s (0.6 s old > 0.5 s) arrives: the robot does not move.
  World w(one_robot({0.0, -2.0, 0.0}));
  w.step_to(at_s(2.0));
  w.set_command("r1", 0.3, 0.5, at_s(1.4));
  w.step_to(at_s(3.0));
  const GroundTruth g = w.truth();
  EXPECT_EQ(g.robots[0].pose.x_m, 0.0);
  EXPECT_EQ(g.robots[0].pose.yaw_rad, 0.0);
  EXPECT_EQ(g.robots[0].velocity.v_mps, 0.0);
}

TEST(World, NonFiniteCommandIsRejectedAndStopsTheRobot) {
  // Driving at 0.3 m/s, then NaN: rejected, and the robot decelerates (0.3 / 0.005 = 60 steps)
  // although the previous command is still fresh. Same for an infinite ω.
  for (double bad_omega : {std::nan(""), std::numeric_limits<double>::infinity()}) {
    World w(one_robot({0.0, -2.0, 0.0}));
    for (int k = 0; k < 10; ++k) {
      w.set_command("r1", 0.3, 0.0, w.now());
      w.step_to(w.now() + seconds_to_duration(0.1));
    }
    ASSERT_NEAR(w.truth().robots[0].velocity.v_mps, 0.3, kTol);
    EXPECT_EQ(w.set_command("r1", 0.3, bad_omega, w.now()), CommandStatus::kRejectedNonFinite);
    w.step_to(w.now() + seconds_to_duration(0.6));
    EXPECT_NEAR(w.truth().robots[0].velocity.v_mps, 0.0, kTol);
    EXPECT_NEAR(w.truth().robots[0].velocity.omega_rad_s, 0.0, kTol);
    EXPECT_EQ(w.diagnostics().robots[0].commands_rejected_nonfinite, 1u);
  }
}

TEST(World, OutOfOrderCommandIsIgnored) {
  World w(one_robot({0.0, -2.0, 0.0}));
  EXPECT_EQ(w.set_command("r1", 0.2, 0.0, at_s(1.0)), CommandStatus::kAccepted);
  EXPECT_EQ(w.set_command("r1", -0.2, 0.0, at_s(0.5)), CommandStatus::kOutOfOrder);
  w.step_to(at_s(1.0));
  w.step_to(at_s(1.5));
  EXPECT_GT(w.truth().robots[0].velocity.v_mps, 0.0);
  EXPECT_EQ(w.diagnostics().robots[0].commands_out_of_order, 1u);
}

TEST(World, CommandBeyondTheLimitsIsSaturated) {
  // (0.8, 0) → 0.5 m/s; after 2 s of refreshed commands the robot runs at 0.5 m/s, no faster.
  World w(one_robot({-3.0, -2.0, 0.0}));
  for (int k = 0; k < 20; ++k) {
    EXPECT_EQ(w.set_command("r1", 0.8, 0.0, w.now()), CommandStatus::kSaturated);
    w.step_to(w.now() + seconds_to_duration(0.1));
  }
  EXPECT_NEAR(w.truth().robots[0].velocity.v_mps, 0.5, kTol);
}

TEST(World, UnknownRobotIsAWiringError) {
  World w(one_robot({0.0, -2.0, 0.0}));
  EXPECT_THROW(w.set_command("r9", 0.1, 0.0, w.now()), InvalidArgument);
}

TEST(World, WallHoldsTheRobotAndContactIsReported) {
  // Start at x = 5.0 heading +x at 0.5 m/s; the wall is at 6.5, the body radius 0.17 m: the centre
  // stops at 6.33 m (clearance 0) after about 3 s and stays there; contact steps are counted.
  World w(one_robot({5.0, 0.0, 0.0}));
  for (int k = 0; k < 60; ++k) {
    w.set_command("r1", 0.5, 0.0, w.now());
    w.step_to(w.now() + seconds_to_duration(0.1));
  }
  const GroundTruth g = w.truth();
  EXPECT_NEAR(g.robots[0].pose.x_m, 6.5 - 0.17, kTol);
  EXPECT_NEAR(g.robots[0].wall_clearance_m, 0.0, kTol);
  EXPECT_GT(w.diagnostics().robots[0].wall_contact_steps, 100u);
  EXPECT_NEAR(w.diagnostics().robots[0].min_wall_clearance_m, 0.0, kTol);
}

TEST(World, RectangleCompletesAt133sThroughTheWorld) {
  // Default world (3 robots, rectangle): 8 m at 0.06 m/s. At 133.33 s (s = 7.9998 m) not yet done;
  // at 133.34 s completed, the target back at (0, 0) and standing still.
  World w(WorldOptions{});
  w.step_to(at_s(133.33));
  EXPECT_FALSE(w.truth().target.path_completed);
  EXPECT_NEAR(w.truth().target.path_progress, 7.9998 / 8.0, 1e-9);
  w.step_to(at_s(133.34));
  const GroundTruth g = w.truth();
  EXPECT_TRUE(g.target.path_completed);
  EXPECT_DOUBLE_EQ(g.target.path_progress, 1.0);
  EXPECT_NEAR(g.target.pose.x_m, 0.0, kTol);
  EXPECT_NEAR(g.target.pose.y_m, 0.0, kTol);
  EXPECT_EQ(g.target.velocity_mps.norm(), 0.0);
}

TEST(World, TargetStaysInTheRoomOnEveryPath) {
  for (TargetPathKind kind : {TargetPathKind::kRectangle, TargetPathKind::kFigureEight, TargetPathKind::kRandomWalk}) {
    WorldOptions o;
    o.target.kind = kind;
    o.target.random_walk_length_m = 20.0;
    World w(o);
    for (double t = 0.0; t < 400.0; t += 1.0) {
      w.step_to(at_s(t));
      const auto& p = w.truth().target.pose;
      ASSERT_TRUE(o.room.contains(p.x_m, p.y_m)) << static_cast<int>(kind) << " t=" << t;
      ASSERT_GE(o.room.distance_to_walls_m(p.x_m, p.y_m), o.target_model.radius_m);
    }
    EXPECT_TRUE(w.truth().target.path_completed);
  }
}

TEST(World, TruthIsConsistentWithSharedGeometry) {
  // Camera poses come from geometry::camera_pose_in_world; distances are floor-plane centre
  // distances.
  const World w(WorldOptions{});
  const GroundTruth g = w.truth();
  const double dN = 2.0 * (643.0 * 0.86 / 288.0) * std::sin(deg_to_rad(15.0));
  for (const auto& r : g.robots) {
    EXPECT_TRUE(r.T_world_camera.isApprox(geometry::camera_pose_in_world(r.pose, g.mount), 1e-12));
    EXPECT_NEAR(r.distance_to_target_m, std::hypot(r.pose.x_m, r.pose.y_m), kTol);
    EXPECT_NEAR(r.nearest_robot_distance_m, dN, kTol);
    EXPECT_GT(r.target_image_height_px, 0.0);
  }
  EXPECT_EQ(g.target_model.height_m, 0.86);
  EXPECT_EQ(g.room.x_max_m, 6.5);
}

}  // namespace
}  // namespace encircle::world_sim
