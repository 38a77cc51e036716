// The pan joint (seed 001 §12) and the holonomic camera body (seed 001 §11) of world_sim, alone
// and in the World: trapezoidal pan profiles worked out by hand, synchronised holonomic motion,
// refused commands, the camera pose through pan and lift.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"
#include "encircle/world_sim/holonomic_body.hpp"
#include "encircle/world_sim/pan_joint.hpp"
#include "encircle/world_sim/world.hpp"

namespace encircle::world_sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Profile {
  double arrival_s = -1.0;
  double max_rate = 0.0;
  double max_dv = 0.0;
  double overshoot = 0.0;
};

/// Runs the joint at 1 ms steps toward its target, recording the arrival (first step at rest on
/// the target), the largest rate, the largest rate change per step and the overshoot.
Profile run(PanJoint& j, double seconds) {
  Profile p;
  const double target = j.target_rad(), start = j.angle_rad();
  const double dir = target >= start ? 1.0 : -1.0;
  double prev = j.rate_rad_s();
  for (int i = 1; i <= static_cast<int>(seconds * 1000); ++i) {
    j.step(0.001);
    p.max_rate = std::max(p.max_rate, std::abs(j.rate_rad_s()));
    p.max_dv = std::max(p.max_dv, std::abs(j.rate_rad_s() - prev));
    prev = j.rate_rad_s();
    p.overshoot = std::max(p.overshoot, dir * (j.angle_rad() - target));
    if (p.arrival_s < 0 && !j.moving()) p.arrival_s = i * 0.001;
  }
  return p;
}

}  // namespace

// 0 → 1 rad at 90°/s (1.5708 rad/s) and 180°/s² (3.1416 rad/s²): accelerate 0.5 s over
// ½·a·t² = 0.3927 rad, cruise (1 − 2·0.3927)/1.5708 = 0.1366 s, brake 0.5 s: 1.1366 s in all.
TEST(PanJoint, TrapezoidalProfileWorkedByHand) {
  PanJoint j(PanJointLimits{});
  ASSERT_EQ(j.command(1.0), PanCommandStatus::kAccepted);
  EXPECT_TRUE(j.moving());
  const Profile p = run(j, 2.0);
  EXPECT_NEAR(p.arrival_s, 1.1366, 0.01);
  EXPECT_NEAR(p.max_rate, kPi / 2, 1e-9);
  EXPECT_LE(p.max_dv, kPi * 0.001 + 1e-12);  // a·dt
  EXPECT_LT(p.overshoot, 1e-3);
  EXPECT_EQ(j.angle_rad(), 1.0);
  EXPECT_EQ(j.rate_rad_s(), 0.0);
  EXPECT_FALSE(j.moving());
}

// A short move never reaches the speed limit (triangular): 0.1 rad peaks at √(a·d) = 0.5605 rad/s
// and takes 2·√(d/a) = 0.3568 s. A command's own speed limit (0.3 rad/s) caps the rate.
TEST(PanJoint, ShortMovesAndCommandedSpeed) {
  PanJoint j(PanJointLimits{});
  j.command(-0.1);
  Profile p = run(j, 1.0);
  EXPECT_NEAR(p.arrival_s, 0.3568, 0.01);
  EXPECT_NEAR(p.max_rate, std::sqrt(kPi * 0.1), 0.01);
  PanJoint k(PanJointLimits{});
  k.command(1.0, 0.3);
  p = run(k, 5.0);
  EXPECT_NEAR(p.max_rate, 0.3, 1e-9);
  EXPECT_NEAR(p.arrival_s, 1.0 / 0.3 + 0.3 / kPi, 0.01);  // cruise + one accel/brake time
}

// Turning back mid-move decelerates within the acceleration limit (no jump in rate).
TEST(PanJoint, ReversalRespectsTheAccelerationLimit) {
  PanJoint j(PanJointLimits{});
  j.command(1.0);
  for (int i = 0; i < 400; ++i) j.step(0.001);
  ASSERT_GT(j.rate_rad_s(), 1.0);
  j.command(0.0);
  const Profile p = run(j, 3.0);
  EXPECT_LE(p.max_dv, kPi * 0.001 + 1e-12);
  EXPECT_EQ(j.angle_rad(), 0.0);
}

TEST(PanJoint, RefusesNonFiniteAndBeyondTheLimits) {
  PanJointLimits l;
  l.min_angle_rad = -1.0;
  l.max_angle_rad = 1.0;
  PanJoint j(l);
  j.command(0.5);
  EXPECT_EQ(j.command(kNaN), PanCommandStatus::kRefusedNonFinite);
  EXPECT_EQ(j.command(0.2, kNaN), PanCommandStatus::kRefusedNonFinite);
  EXPECT_EQ(j.command(1.2), PanCommandStatus::kRefusedBeyondLimits);
  EXPECT_EQ(j.target_rad(), 0.5);
  l.max_rate_rad_s = 0.0;
  EXPECT_THROW(l.validate(), InvalidArgument);
}

// 1 m and 0.5 rad away, 0.5 m/s and 1 rad/s: translation needs 2 s, rotation 0.5 s, so both take
// 2 s — halfway after 1 s in position and in yaw (linear interpolation of the pose).
TEST(HolonomicBody, TranslationAndRotationFinishTogether) {
  HolonomicBody b(HolonomicLimits{}, 0.0, 0.0, 0.0);
  ASSERT_EQ(b.command(0.6, 0.8, 0.0, 0.5), PoseCommandStatus::kAccepted);
  for (int i = 0; i < 100; ++i) b.step(0.01);
  EXPECT_NEAR(b.x_m(), 0.3, 1e-9);
  EXPECT_NEAR(b.y_m(), 0.4, 1e-9);
  EXPECT_NEAR(b.yaw_rad(), 0.25, 1e-9);
  EXPECT_NEAR(std::hypot(b.vx_mps(), b.vy_mps()), 0.5, 1e-9);
  EXPECT_FALSE(b.at_goal());
  for (int i = 0; i < 101; ++i) b.step(0.01);
  EXPECT_TRUE(b.at_goal());
  EXPECT_EQ(b.x_m(), 0.6);
  EXPECT_EQ(b.yaw_rad(), 0.5);
  EXPECT_EQ(b.command(kNaN, 0, 0, 0), PoseCommandStatus::kRefusedNonFinite);
  EXPECT_EQ(b.command(0, 0, 5.0, 0), PoseCommandStatus::kRefusedBeyondLimits);
  b.step(0.01);
  EXPECT_EQ(b.x_m(), 0.6);
}

// In the World: a holonomic body takes pose commands (not velocities), its camera rises with the
// lift; a pan joint turns the camera away from the mount direction.
TEST(WorldBodies, HolonomicBodyAndPanJointMoveTheCamera) {
  WorldOptions o;
  o.robot_names = {"rig", "r1"};
  o.placement.explicit_poses = {{0.0, 0.0, 0.0}, {1.0, -1.0, 0.0}};
  o.target.kind = TargetPathKind::kStationary;
  o.mount.yaw_offset_rad = 0.0;  // cameras look ahead
  o.holonomic_robots = {"rig"};
  o.pan_robots = {"r1"};
  World w(o);
  EXPECT_THROW(w.set_command("rig", 0.1, 0.0, w.now()), InvalidArgument);
  EXPECT_THROW(w.set_pose_command("r1", 0, 0, 0, 0), InvalidArgument);
  EXPECT_THROW(w.set_pan_command("rig", 0.1), InvalidArgument);
  EXPECT_THROW(w.set_pan_command("nobody", 0.1), InvalidArgument);
  EXPECT_EQ(w.set_pose_command("rig", 0.5, 0.0, 0.2, kPi / 2), PoseCommandStatus::kAccepted);
  EXPECT_EQ(w.set_pan_command("r1", kPi / 2), PanCommandStatus::kAccepted);
  EXPECT_EQ(w.set_pan_command("r1", 7.0), PanCommandStatus::kRefusedBeyondLimits);
  w.step_to(Time::from_seconds(5.0));
  const GroundTruth g = w.truth();
  const auto& rig = g.robots[0];
  EXPECT_TRUE(rig.holonomic);
  EXPECT_NEAR(rig.pose.x_m, 0.5, 1e-9);
  EXPECT_NEAR(rig.pose.yaw_rad, kPi / 2, 1e-9);
  EXPECT_NEAR(rig.lift_m, 0.2, 1e-9);
  EXPECT_NEAR(rig.T_world_camera.translation().z(), o.mount.height_m + 0.2, 1e-9);
  // optical axis along the heading (+y)
  EXPECT_NEAR(rig.T_world_camera.linear().col(2).y(), 1.0, 1e-9);
  const auto& r1 = g.robots[1];
  EXPECT_TRUE(r1.has_pan);
  EXPECT_NEAR(r1.pan_rad, kPi / 2, 1e-12);
  EXPECT_FALSE(r1.pan_moving);
  EXPECT_NEAR(r1.T_world_camera.linear().col(2).y(), 1.0, 1e-9);  // heading 0 + pan 90°
  EXPECT_EQ(w.diagnostics().robots[1].pan_commands_refused, 1u);
  EXPECT_EQ(w.diagnostics().robots[1].pan_commands_accepted, 1u);
  EXPECT_EQ(w.diagnostics().robots[0].stale_steps, 0u);
}

TEST(WorldBodies, ListsMustNameRobots) {
  WorldOptions o;
  o.holonomic_robots = {"ghost"};
  try {
    o.validate();
    FAIL() << "validated";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "world_sim.holonomic_robots: each must be one of robot_names (not 'ghost')"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace encircle::world_sim
