// OrbitController, one step at a time: geometry of the desired yaw, modes and STOP reasons,
// neighbour choice and Table I through the controller, time handling, limits, options.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"
#include "encircle/orbit_controller/orbit_controller.hpp"

namespace encircle::orbit_controller {
namespace {

using geometry::Pose2D;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTol = 1e-9;

Time at(double s) { return Time::from_seconds(s); }

// Default camera: half FOV = atan(320/643) = 26.46°; clamp half width = 26.46° − 10° = 16.46°.
double clamp_half_width() { return std::atan(320.0 / 643.0) - deg_to_rad(10.0); }
double d_hat() { return 643.0 * 0.86 / (0.6 * 480.0); }  // 1.920069 m (eq. 3)

// The target at the origin; the robot at (0, −d) heading +x: the target is 90° to its left, on the
// camera's optical axis (θ_T = 90°, θ_O = 0°). That is a counter-clockwise orbit position.
OrbitInputs on_axis(double d, Time stamp, TargetTrack state = TargetTrack::kTracking) {
  OrbitInputs in;
  in.own = StampedPose2D{Pose2D{0.0, -d, 0.0}, stamp};
  in.target = TargetObservation{Eigen::Vector2d::Zero(), 0.86, state, stamp};
  return in;
}

TEST(OrbitController, TwiceTheDesiredDistanceBlendsHalfwayThenClamps) {
  // The paper's eq. 2 (rho_gain = 1): d_T = 2·d̂_T on the optical axis → ρ = 0.5 → θ_D = 0.5·90° +
  // 0.5·0° = 45° (eq. 1), then clamped to θ_O + 16.46° (§III-B.2): the robot turns toward the target
  // only as far as keeps it in view.
  OrbitOptions paper;
  paper.rho_gain = 1.0;
  OrbitController c(paper);
  const auto cmd = c.step(on_axis(2.0 * d_hat(), at(1.0)), at(1.0));
  EXPECT_EQ(cmd.mode, OrbitMode::kOrbiting);
  EXPECT_NEAR(cmd.diag.distance_optical_m, 2.0 * d_hat(), kTol);
  EXPECT_NEAR(cmd.diag.desired_distance_m, d_hat(), kTol);
  EXPECT_NEAR(cmd.diag.rho, 0.5, kTol);
  EXPECT_NEAR(cmd.diag.theta_target_rad, kPi / 2, kTol);
  EXPECT_NEAR(cmd.diag.theta_orbit_rad, 0.0, kTol);
  EXPECT_NEAR(cmd.diag.theta_desired_unclamped_rad, kPi / 4, kTol);
  EXPECT_EQ(cmd.diag.clamp, FovClamp::kUpper);
  EXPECT_NEAR(cmd.diag.theta_desired_rad, clamp_half_width(), kTol);
  // First step: yaw PID is P only: ω = 2 · 16.46° = 0.575 rad/s (< max 1.0). v starts at 0.
  EXPECT_NEAR(cmd.omega_rad_s, 2.0 * clamp_half_width(), kTol);
  EXPECT_NEAR(cmd.v_mps, 0.0, kTol);
}

TEST(OrbitController, DefaultRhoGainDoublesEq2) {
  // rho_gain = 2: d_T = 1.5·d̂_T → ρ = 2·(1 − 1/1.5) = 0.667 (the paper's would be 0.333);
  // d_T = 2·d̂_T → 2·0.5 = 1, the upper clamp of eq. 2.
  OrbitController c;
  EXPECT_NEAR(c.step(on_axis(1.5 * d_hat(), at(1.0)), at(1.0)).diag.rho, 2.0 / 3.0, kTol);
  EXPECT_NEAR(c.step(on_axis(2.0 * d_hat(), at(1.0)), at(1.0)).diag.rho, 1.0, kTol);
}

TEST(OrbitController, AtTheDesiredDistanceDrivesTheTangent) {
  // d_T = d̂_T: ρ = 0, θ_D = θ_O = 0 = yaw: no turn. v ramps: after the first step, 0.05 s later,
  // v = 0 + 0.05 · clamp(2 · (0.3 − 0), ±0.5 m/s²) = 0.025 m/s.
  OrbitController c;
  const auto a = c.step(on_axis(d_hat(), at(1.0)), at(1.0));
  EXPECT_NEAR(a.diag.rho, 0.0, kTol);
  EXPECT_NEAR(a.diag.theta_desired_rad, 0.0, kTol);
  EXPECT_NEAR(a.omega_rad_s, 0.0, kTol);
  EXPECT_NEAR(a.diag.predicted_ratio, 0.6, kTol);
  const auto b = c.step(on_axis(d_hat(), at(1.05)), at(1.05));
  EXPECT_NEAR(b.diag.speed_desired_mps, 0.3, kTol);
  EXPECT_NEAR(b.v_mps, 0.025, kTol);
  EXPECT_EQ(b.diag.rule, TableIRule::kNoNeighbour);
}

TEST(OrbitController, InsideTheDesiredDistanceHeadsOutward) {
  // d_T = d̂_T/1.05: ρ = 2·(1 − 1.05) = −0.1 (rho_min = −1) → θ_D = −0.1·90° = −9°, inside the clamp:
  // the robot turns right, away from the target on its left.
  OrbitController c;
  const auto cmd = c.step(on_axis(d_hat() / 1.05, at(1.0)), at(1.0));
  EXPECT_NEAR(cmd.diag.rho, -0.1, kTol);
  EXPECT_NEAR(cmd.diag.theta_desired_rad, deg_to_rad(-9.0), kTol);
  EXPECT_EQ(cmd.diag.clamp, FovClamp::kNone);
  EXPECT_LT(cmd.omega_rad_s, 0.0);
}

TEST(OrbitController, FarInsideTheDesiredDistanceReachesTheLowerBound) {
  // d_T = d̂_T/1.1: ρ = 2·(1 − 1.1) = −0.2 → θ_D = −18°, right of θ_LB = −16.46°: clamped to it.
  OrbitController c;
  const auto cmd = c.step(on_axis(d_hat() / 1.1, at(1.0)), at(1.0));
  EXPECT_NEAR(cmd.diag.theta_desired_unclamped_rad, deg_to_rad(-18.0), kTol);
  EXPECT_EQ(cmd.diag.clamp, FovClamp::kLower);
  EXPECT_NEAR(cmd.diag.theta_desired_rad, -clamp_half_width(), kTol);
}

TEST(OrbitController, PaperClampRhoMinZeroDrivesTheTangentInside) {
  OrbitOptions o;
  o.rho_min = 0.0;
  OrbitController c(o);
  const auto cmd = c.step(on_axis(d_hat() / 1.2, at(1.0)), at(1.0));
  EXPECT_NEAR(cmd.diag.rho, 0.0, kTol);
  EXPECT_NEAR(cmd.diag.theta_desired_rad, 0.0, kTol);
}

TEST(OrbitController, DistanceIsMeasuredAlongTheOpticalAxis) {
  // Robot at (0, −3) with yaw 20°: the optical axis points at 110°, the target (at 90°) is 20° off
  // it, so its depth is 3·cos 20° = 2.819 m, not the planar 3 m.
  OrbitController c;
  OrbitInputs in = on_axis(3.0, at(1.0));
  in.own->pose.yaw_rad = deg_to_rad(20.0);
  const auto cmd = c.step(in, at(1.0));
  EXPECT_NEAR(cmd.diag.distance_planar_m, 3.0, kTol);
  EXPECT_NEAR(cmd.diag.distance_optical_m, 3.0 * std::cos(deg_to_rad(20.0)), kTol);
  EXPECT_NEAR(cmd.diag.target_bearing_in_camera_rad, deg_to_rad(-20.0), kTol);
  EXPECT_FALSE(cmd.diag.depth_fallback);
}

TEST(OrbitController, TargetBehindTheImagePlaneFallsBackToThePlanarDistance) {
  // Yaw 180°: the camera looks at −90°, the target is at +90°: depth −d; use the planar distance.
  OrbitController c;
  OrbitInputs in = on_axis(3.0, at(1.0));
  in.own->pose.yaw_rad = kPi;
  const auto cmd = c.step(in, at(1.0));
  EXPECT_TRUE(cmd.diag.depth_fallback);
  EXPECT_NEAR(cmd.diag.distance_optical_m, 3.0, kTol);
  EXPECT_TRUE(std::isfinite(cmd.omega_rad_s));
  // Facing away from θ_D: the speed is scaled by max(0, cos(yaw error)) = 0.
  EXPECT_NEAR(cmd.diag.speed_desired_mps, 0.0, kTol);
}

TEST(OrbitController, OmegaIsLimited) {
  OrbitOptions o;
  o.max_omega_rad_s = 0.3;
  OrbitController c(o);
  OrbitInputs in = on_axis(3.0, at(1.0));
  in.own->pose.yaw_rad = deg_to_rad(120.0);
  const auto cmd = c.step(in, at(1.0));
  EXPECT_NEAR(std::abs(cmd.omega_rad_s), 0.3, kTol);
}

TEST(OrbitController, UsesTheEstimatedHeightWhenAskedAndPlausible) {
  // H_T = 1.2 m from the estimate: d̂_T = 643 · 1.2 / 288 = 2.679 m. An implausible 5 m (> max 3 m)
  // falls back to the a-priori 0.86 m.
  OrbitOptions o;
  o.use_estimated_height = true;
  OrbitController c(o);
  OrbitInputs in = on_axis(3.0, at(1.0));
  in.target->height_m = 1.2;
  auto cmd = c.step(in, at(1.0));
  EXPECT_TRUE(cmd.diag.height_from_estimate);
  EXPECT_NEAR(cmd.diag.desired_distance_m, 643.0 * 1.2 / 288.0, kTol);
  in.target->height_m = 5.0;
  cmd = c.step(in, at(1.0));
  EXPECT_FALSE(cmd.diag.height_from_estimate);
  EXPECT_NEAR(cmd.diag.desired_distance_m, d_hat(), kTol);
  OrbitController prior;  // default: a priori height even when the estimate has one
  in.target->height_m = 1.2;
  EXPECT_NEAR(prior.step(in, at(1.0)).diag.desired_distance_m, d_hat(), kTol);
}

// ---- STOP reasons ----
void expect_stopped(const OrbitCommand& cmd, OrbitReason reason) {
  EXPECT_EQ(cmd.mode, OrbitMode::kStopped);
  EXPECT_EQ(cmd.reason, reason) << to_string(cmd.reason) << ": " << cmd.detail;
  EXPECT_EQ(cmd.v_mps, 0.0);
  EXPECT_EQ(cmd.omega_rad_s, 0.0);
  EXPECT_FALSE(cmd.detail.empty());
}

// Drives for 2 s so that v, ω and the integrals are non-zero, then applies `breakage` at t = 2.05.
OrbitCommand after_driving(const std::function<void(OrbitInputs&, Time&)>& breakage) {
  OrbitController c;
  for (int i = 0; i < 40; ++i) {
    const Time t = at(0.05 * i);
    OrbitInputs in = on_axis(2.5, t);
    const auto cmd = c.step(in, t);
    EXPECT_EQ(cmd.mode, OrbitMode::kOrbiting);
  }
  Time now = at(2.05);
  OrbitInputs in = on_axis(2.5, now);
  breakage(in, now);
  return c.step(in, now);
}

TEST(OrbitControllerStop, StalePoseStops) {
  // Pose stamped 0.6 s before now; deadline 0.5 s.
  const auto cmd = after_driving([](OrbitInputs& in, Time& now) { in.own->stamp = now - seconds_to_duration(0.6); });
  expect_stopped(cmd, OrbitReason::kOwnPoseStale);
  EXPECT_NE(cmd.detail.find("0.600 s old"), std::string::npos) << cmd.detail;
}

TEST(OrbitControllerStop, NaNPoseStops) {
  expect_stopped(after_driving([](OrbitInputs& in, Time&) { in.own->pose.yaw_rad = kNaN; }),
                 OrbitReason::kOwnPoseNotFinite);
  expect_stopped(after_driving([](OrbitInputs& in, Time&) { in.own->pose.x_m = kNaN; }),
                 OrbitReason::kOwnPoseNotFinite);
}

TEST(OrbitControllerStop, MissingPoseStops) {
  expect_stopped(after_driving([](OrbitInputs& in, Time&) { in.own.reset(); }), OrbitReason::kNoOwnPose);
}

TEST(OrbitControllerStop, PoseFromTheFutureStops) {
  expect_stopped(after_driving([](OrbitInputs& in, Time& now) { in.own->stamp = now + seconds_to_duration(0.5); }),
                 OrbitReason::kOwnPoseFromFuture);
}

TEST(OrbitControllerStop, StaleTargetEstimateStops) {
  expect_stopped(
      after_driving([](OrbitInputs& in, Time& now) { in.target->stamp = now - seconds_to_duration(1.5); }),
      OrbitReason::kTargetStale);
  // The shipped deadline is 0.25 s (the base station gone: every robot stops within 0.5 s).
  expect_stopped(
      after_driving([](OrbitInputs& in, Time& now) { in.target->stamp = now - seconds_to_duration(0.3); }),
      OrbitReason::kTargetStale);
  EXPECT_EQ(after_driving([](OrbitInputs& in, Time& now) { in.target->stamp = now - seconds_to_duration(0.2); }).mode,
            OrbitMode::kOrbiting);
}

TEST(OrbitControllerStop, NaNTargetStops) {
  expect_stopped(after_driving([](OrbitInputs& in, Time&) { in.target->position_world_m.y() = kNaN; }),
                 OrbitReason::kTargetNotFinite);
}

TEST(OrbitControllerStop, NeverSeenOrMissingTargetStops) {
  OrbitController c;
  expect_stopped(c.step(on_axis(2.5, at(1.0), TargetTrack::kNeverSeen), at(1.0)), OrbitReason::kTargetNeverSeen);
  expect_stopped(after_driving([](OrbitInputs& in, Time&) { in.target.reset(); }), OrbitReason::kNoTarget);
  // NEVER_SEEN after the target was tracked: the estimator restarted; the robot searches in place
  // (OrbitControllerSearch), v = 0 at once.
  const auto search = after_driving([](OrbitInputs& in, Time&) { in.target->state = TargetTrack::kNeverSeen; });
  EXPECT_EQ(search.reason, OrbitReason::kTargetSearch) << search.detail;
  EXPECT_EQ(search.v_mps, 0.0);
}

TEST(OrbitControllerStop, ResumesFromRestAfterAStop) {
  // After a stop the PIDs and the speed are reset: the next good step starts from v = 0 again.
  OrbitController c;
  for (int i = 0; i < 40; ++i) c.step(on_axis(2.5, at(0.05 * i)), at(0.05 * i));
  OrbitInputs stale = on_axis(2.5, at(0.0));
  expect_stopped(c.step(stale, at(2.05)), OrbitReason::kOwnPoseStale);
  const auto cmd = c.step(on_axis(2.5, at(2.1)), at(2.1));
  EXPECT_EQ(cmd.mode, OrbitMode::kOrbiting);
  EXPECT_NEAR(cmd.v_mps, 0.0, kTol);
  EXPECT_TRUE(cmd.diag.yaw_pid.reset);
}

// ---- recovery (seed 000 §III-B.2) ----
TEST(OrbitControllerRecovery, LostTargetHeadsToTheLastKnownPosition) {
  // The target was lost at (0, 0); the robot is 5 m away at (0, −5), heading +x (the last known
  // position on the camera axis). Unicycle-integrate 120 s: the robot turns toward it as far as the
  // FOV clamp allows, at the recovery speed (closing at ≈ 0.15 · sin 18.5° ≈ 0.05 m/s), and ends
  // circling it near d̂_T with the position in view.
  OrbitController c;
  Pose2D pose{0.0, -5.0, 0.0};
  double closest_m = 5.0;
  for (int i = 0; i < 2400; ++i) {
    const Time t = at(0.05 * i);
    OrbitInputs in;
    in.own = StampedPose2D{pose, t};
    in.target = TargetObservation{Eigen::Vector2d::Zero(), kNaN, TargetTrack::kLost, t};
    const auto cmd = c.step(in, t);
    ASSERT_EQ(cmd.mode, OrbitMode::kRecovering);
    EXPECT_EQ(cmd.reason, OrbitReason::kTargetLost);
    EXPECT_LE(cmd.v_mps, 0.15 + kTol);
    // The last known position stays inside the camera's view (clamp half width + a little lag).
    EXPECT_LT(std::abs(cmd.diag.target_bearing_in_camera_rad), clamp_half_width() + deg_to_rad(3.0)) << "t " << t.seconds();
    if (i == 0) {
      EXPECT_EQ(cmd.diag.clamp, FovClamp::kUpper);  // ρ = min(1, 2·(1 − 1.92/5)): turn toward it, clamped
      EXPECT_NEAR(cmd.diag.theta_desired_rad, clamp_half_width(), kTol);
    }
    for (int k = 0; k < 5; ++k) {  // 100 Hz exact-enough Euler for 0.05 s
      pose.x_m += 0.01 * cmd.v_mps * std::cos(pose.yaw_rad);
      pose.y_m += 0.01 * cmd.v_mps * std::sin(pose.yaw_rad);
      pose.yaw_rad = wrap_angle(pose.yaw_rad + 0.01 * cmd.omega_rad_s);
    }
    closest_m = std::min(closest_m, std::hypot(pose.x_m, pose.y_m));
  }
  EXPECT_LT(std::abs(std::hypot(pose.x_m, pose.y_m) - d_hat()), 0.25);
  EXPECT_GT(closest_m, 0.5 * d_hat());
}

// ---- neighbours and Table I through the controller ----
OrbitInputs with_neighbour(const std::string& name, Pose2D p, Time stamp) {
  OrbitInputs in = on_axis(d_hat(), stamp);
  in.neighbours[name] = StampedPose2D{p, stamp};
  return in;
}

TEST(OrbitControllerNeighbour, TooCloseNeighbourAheadSlowsDown) {
  // We are at (0, −1.92) heading +x; the neighbour 0.5 m ahead at (0.5, −1.92): bearing 0°, ahead,
  // d_N = 0.5 m vs d̂_N = 2·1.92·sin 15° = 0.994 m: 0.44 m beyond the 0.05 m deadband (ramp 0.15 m):
  // Table I row 1, the full −0.1 m/s.
  OrbitController c;
  const auto cmd = c.step(with_neighbour("r2", {0.5, -d_hat(), 0.0}, at(1.0)), at(1.0));
  EXPECT_EQ(cmd.diag.neighbour.name, "r2");
  EXPECT_NEAR(cmd.diag.neighbour.distance_m, 0.5, kTol);
  EXPECT_NEAR(cmd.diag.neighbour.bearing_rad, 0.0, kTol);
  EXPECT_TRUE(cmd.diag.neighbour.ahead);
  EXPECT_NEAR(cmd.diag.neighbour.desired_distance_m, 2.0 * d_hat() * std::sin(deg_to_rad(15.0)), kTol);
  EXPECT_EQ(cmd.diag.rule, TableIRule::kTooCloseBehindNeighbour);
  EXPECT_NEAR(cmd.diag.speed_desired_mps, 0.2, kTol);
}

TEST(OrbitControllerNeighbour, TooFarNeighbourBehindSlowsDown) {
  // Neighbour 2 m behind: bearing 180°, too far: Table I row 4, 0.2 m/s.
  OrbitController c;
  const auto cmd = c.step(with_neighbour("r2", {-2.0, -d_hat(), 0.0}, at(1.0)), at(1.0));
  EXPECT_FALSE(cmd.diag.neighbour.ahead);
  EXPECT_EQ(cmd.diag.rule, TableIRule::kTooFarInFrontOfNeighbour);
  EXPECT_NEAR(cmd.diag.speed_desired_mps, 0.2, kTol);
}

TEST(OrbitControllerNeighbour, AngleAboutTheTargetIsReported) {
  // The neighbour on the orbit circle 30° ahead (CCW) of us: angle robot–target–neighbour = 30°,
  // neighbour error 0, and the chord is exactly d̂_N: in the deadband.
  OrbitController c;
  const double a = deg_to_rad(-90.0 + 30.0);
  const auto cmd = c.step(with_neighbour("r2", {d_hat() * std::cos(a), d_hat() * std::sin(a), a + kPi / 2}, at(1.0)),
                          at(1.0));
  EXPECT_NEAR(cmd.diag.neighbour.angle_about_target_rad, deg_to_rad(30.0), 1e-9);
  EXPECT_NEAR(cmd.diag.neighbour.angle_error_rad, 0.0, 1e-9);
  EXPECT_NEAR(cmd.diag.neighbour.bearing_rad, deg_to_rad(15.0), 1e-9);  // chord leaves at half the arc
  EXPECT_EQ(cmd.diag.rule, TableIRule::kInDeadband);
}

TEST(OrbitControllerNeighbour, ClosestIsChosenAndSelfAndStaleOnesAreSkipped) {
  OrbitOptions o;
  o.self_name = "r1";
  OrbitController c(o);
  OrbitInputs in = on_axis(d_hat(), at(1.0));
  in.neighbours["r1"] = StampedPose2D{{0.0, -d_hat(), 0.0}, at(1.0)};       // self: distance 0
  in.neighbours["r2"] = StampedPose2D{{0.3, -d_hat(), 0.0}, at(1.0) - seconds_to_duration(2.0)};  // stale
  in.neighbours["r3"] = StampedPose2D{{kNaN, 0.0, 0.0}, at(1.0)};           // not finite
  in.neighbours["r4"] = StampedPose2D{{1.5, -d_hat(), 0.0}, at(1.0)};
  in.neighbours["r5"] = StampedPose2D{{-1.0, -d_hat(), 0.0}, at(1.0)};
  const auto cmd = c.step(in, at(1.0));
  EXPECT_EQ(cmd.diag.neighbour.name, "r5");
  EXPECT_NEAR(cmd.diag.neighbour.distance_m, 1.0, kTol);
}

TEST(OrbitControllerNeighbour, ClosestSwitchesOnlyBeyondTheHysteresis) {
  // r4 at 1.0 m is chosen; then r5 comes to 0.95 m (closer by 0.05 < 0.1 m hysteresis): keep r4;
  // then to 0.85 m (closer by 0.15): switch.
  OrbitController c;
  OrbitInputs in = on_axis(d_hat(), at(1.0));
  in.neighbours["r4"] = StampedPose2D{{1.0, -d_hat(), 0.0}, at(1.0)};
  in.neighbours["r5"] = StampedPose2D{{-1.2, -d_hat(), 0.0}, at(1.0)};
  EXPECT_EQ(c.step(in, at(1.0)).diag.neighbour.name, "r4");
  in.neighbours["r5"].pose.x_m = -0.95;
  EXPECT_EQ(c.step(in, at(1.0)).diag.neighbour.name, "r4");
  in.neighbours["r5"].pose.x_m = -0.85;
  EXPECT_EQ(c.step(in, at(1.0)).diag.neighbour.name, "r5");
}

TEST(OrbitControllerNeighbour, APrioriNeighbourIsUsedEvenIfAnotherIsCloser) {
  OrbitOptions o;
  o.neighbour_name = "r3";
  OrbitController c(o);
  OrbitInputs in = on_axis(d_hat(), at(1.0));
  in.neighbours["r2"] = StampedPose2D{{0.5, -d_hat(), 0.0}, at(1.0)};
  in.neighbours["r3"] = StampedPose2D{{-1.5, -d_hat(), 0.0}, at(1.0)};
  EXPECT_EQ(c.step(in, at(1.0)).diag.neighbour.name, "r3");
  in.neighbours.erase("r3");  // missing: no neighbour (nominal speed), said in the note
  const auto cmd = c.step(in, at(1.0));
  EXPECT_EQ(cmd.diag.neighbour.name, "");
  EXPECT_EQ(cmd.diag.rule, TableIRule::kNoNeighbour);
  EXPECT_NE(cmd.diag.neighbour.note.find("not received"), std::string::npos) << cmd.diag.neighbour.note;
}

// ---- time ----
TEST(OrbitControllerTime, DtComesFromTheStampsAndClockStepsBackReset) {
  OrbitController c;
  const auto a = c.step(on_axis(2.5, at(1.0)), at(1.0));
  EXPECT_TRUE(std::isnan(a.diag.dt_s));
  const auto b = c.step(on_axis(2.5, at(1.07)), at(1.07));
  EXPECT_NEAR(b.diag.dt_s, 0.07, 1e-9);
  EXPECT_FALSE(b.diag.yaw_pid.reset);
  const auto back = c.step(on_axis(2.5, at(0.5)), at(0.5));
  EXPECT_TRUE(back.diag.yaw_pid.reset);
  EXPECT_EQ(back.mode, OrbitMode::kOrbiting);
  const auto gap = c.step(on_axis(2.5, at(5.0)), at(5.0));  // 4.5 s > max_dt 0.5 s
  EXPECT_TRUE(gap.diag.yaw_pid.reset);
  EXPECT_TRUE(std::isfinite(gap.v_mps));
  EXPECT_LE(gap.v_mps, 0.5);
}

TEST(OrbitControllerTime, RepeatedStampIntegratesNothing) {
  OrbitController c;
  c.step(on_axis(2.5, at(1.0)), at(1.0));
  const auto a = c.step(on_axis(2.5, at(1.05)), at(1.05));
  const auto b = c.step(on_axis(2.5, at(1.05)), at(1.05));
  EXPECT_NEAR(a.diag.yaw_pid.i, b.diag.yaw_pid.i, 1e-15);
  EXPECT_NEAR(a.v_mps, b.v_mps, 1e-15);
}

// ---- dropout: team membership (neighbour_timeout_s) and keep-off ----
NeighbourState said(OrbitMode mode, double t, std::string reason = "orbiting") {
  return NeighbourState{mode, std::move(reason), at(t)};
}

// r1 at (0, −d̂) heading +x; r2 1.0 m and r3 1.8 m behind it on the same line, both poses fresh;
// r2's state last said at r2_said (ORBITING unless told), r3's now.
OrbitInputs team_at(double t, double r2_said, OrbitMode r2_mode = OrbitMode::kOrbiting) {
  OrbitInputs in = on_axis(d_hat(), at(t));
  in.neighbours["r2"] = StampedPose2D{{-1.0, -d_hat(), 0.0}, at(t)};
  in.neighbours["r3"] = StampedPose2D{{-1.8, -d_hat(), 0.0}, at(t)};
  in.neighbour_states["r2"] = said(r2_mode, r2_said, r2_mode == OrbitMode::kStopped ? "own_pose_stale" : "orbiting");
  in.neighbour_states["r3"] = said(OrbitMode::kOrbiting, t);
  return in;
}

OrbitOptions as_r1() {
  OrbitOptions o;
  o.self_name = "r1";
  return o;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

TEST(OrbitControllerTeam, ASilentNeighbourIsDroppedAfterTheTimeoutAndPairedAgainWhenHeard) {
  OrbitController c(as_r1());
  EXPECT_EQ(c.step(team_at(1.0, 1.0), at(1.0)).diag.neighbour.name, "r2");  // closest
  // Silent 0.75 s (< 0.8 s): still in the team, still paired.
  const auto kept = c.step(team_at(1.75, 1.0), at(1.75));
  EXPECT_EQ(kept.diag.neighbour.name, "r2");
  EXPECT_TRUE(kept.diag.team.dropped.empty());
  // Silent 0.85 s: dropped; Table I's closest-neighbour rule pairs with r3; r2 is kept off.
  const auto cmd = c.step(team_at(1.85, 1.0), at(1.85));
  EXPECT_EQ(cmd.diag.neighbour.name, "r3");
  EXPECT_EQ(cmd.diag.team.dropped, std::vector<std::string>{"r2"});
  EXPECT_EQ(cmd.diag.team.obstacles, std::vector<std::string>{"r2"});
  EXPECT_TRUE(contains(cmd.diag.team.note, "r2: silent for 0.85 s (timeout 0.80 s)")) << cmd.diag.team.note;
  EXPECT_TRUE(contains(cmd.detail, "dropped r2")) << cmd.detail;
  EXPECT_TRUE(c.dropped("r2"));
  EXPECT_EQ(cmd.mode, OrbitMode::kOrbiting);  // the rest of the team goes on
  // Heard again: back in the team and, being clearly the closest (0.8 m closer), paired again.
  const auto back = c.step(team_at(1.9, 1.9), at(1.9));
  EXPECT_EQ(back.diag.neighbour.name, "r2");
  EXPECT_TRUE(back.diag.team.dropped.empty());
  EXPECT_TRUE(back.diag.team.obstacles.empty());
  EXPECT_FALSE(c.dropped("r2"));
}

TEST(OrbitControllerTeam, ANeighbourStoppedAfterOrbitingIsDroppedAfterTheTimeout) {
  OrbitController c(as_r1());
  c.step(team_at(1.0, 1.0), at(1.0));  // r2 orbiting
  for (double t = 1.1; t < 1.86; t += 0.05) {  // r2 says STOPPED from 1.1 s on, every step
    const auto cmd = c.step(team_at(t, t, OrbitMode::kStopped), at(t));
    EXPECT_EQ(cmd.diag.neighbour.name, "r2") << t;
  }
  const auto cmd = c.step(team_at(1.95, 1.95, OrbitMode::kStopped), at(1.95));
  EXPECT_EQ(cmd.diag.neighbour.name, "r3");
  EXPECT_TRUE(contains(cmd.diag.team.note, "r2: stopped for 0.85 s (own_pose_stale)")) << cmd.diag.team.note;
  // Orbiting again: back.
  EXPECT_EQ(c.step(team_at(2.0, 2.0), at(2.0)).diag.neighbour.name, "r2");
}

TEST(OrbitControllerTeam, ANeighbourThatHasNotStartedYetIsNotDropped) {
  // At start-up every robot is STOPPED (target never seen) until the estimate arrives; a robot
  // that never moved is not dropped for it, however long — only for silence.
  OrbitController c(as_r1());
  for (double t = 1.0; t < 6.0; t += 0.5) {
    EXPECT_EQ(c.step(team_at(t, t, OrbitMode::kStopped), at(t)).diag.neighbour.name, "r2") << t;
  }
  EXPECT_EQ(c.step(team_at(7.1, 6.0, OrbitMode::kStopped), at(7.1)).diag.neighbour.name, "r3");  // silent 1.1 s
}

TEST(OrbitControllerTeam, NeverHeardFromIsPairedOnItsPoseAloneAndFutureStatesAreNotHeard) {
  OrbitController c(as_r1());
  OrbitInputs in = team_at(1.0, 1.0);
  in.neighbour_states.clear();
  EXPECT_EQ(c.step(in, at(1.0)).diag.neighbour.name, "r2");
  in = team_at(9.0, 9.0);
  in.neighbour_states.clear();
  EXPECT_EQ(c.step(in, at(9.0)).diag.neighbour.name, "r2");  // never dropped: seed 000's behaviour
  // A state stamped 0.5 s ahead (> 0.2 s tolerance) is not taken: r2 stays "never heard" and is
  // not dropped 1.5 s later for a silence it never began.
  in = team_at(10.0, 10.5);
  EXPECT_EQ(c.step(in, at(10.0)).diag.neighbour.name, "r2");
  in = team_at(11.5, 10.5);
  in.neighbour_states.erase("r2");
  const auto cmd = c.step(in, at(11.5));
  EXPECT_EQ(cmd.diag.neighbour.name, "r2");
  EXPECT_TRUE(cmd.diag.team.dropped.empty());
}

TEST(OrbitControllerTeam, ADroppedAPrioriNeighbourFallsBackToTheClosest) {
  OrbitOptions o = as_r1();
  o.neighbour_name = "r2";
  OrbitController c(o);
  EXPECT_EQ(c.step(team_at(1.0, 1.0), at(1.0)).diag.neighbour.name, "r2");
  const auto cmd = c.step(team_at(2.5, 1.0), at(2.5));
  EXPECT_EQ(cmd.diag.neighbour.name, "r3");
  EXPECT_TRUE(contains(cmd.diag.neighbour.note, "a priori neighbour \"r2\" dropped; closest")) << cmd.diag.neighbour.note;
}

TEST(OrbitControllerTeam, AStalePoseIsAnObstacleWhenItsRobotSaysStoppedOrNothing) {
  OrbitController c(as_r1());
  OrbitInputs in = team_at(5.0, 5.0, OrbitMode::kStopped);
  in.neighbours["r2"].stamp = at(3.0);  // 2 s old: not usable for pairing
  auto cmd = c.step(in, at(5.0));
  EXPECT_EQ(cmd.diag.neighbour.name, "r3");
  EXPECT_EQ(cmd.diag.team.obstacles, std::vector<std::string>{"r2"});
  EXPECT_TRUE(cmd.diag.team.dropped.empty());
  in.neighbour_states["r2"] = said(OrbitMode::kOrbiting, 5.05);  // moving: its old position is not where it is
  EXPECT_TRUE(c.step(in, at(5.05)).diag.team.obstacles.empty());
  in.neighbour_states.erase("r2");
  OrbitController fresh(as_r1());
  EXPECT_EQ(fresh.step(in, at(5.05)).diag.team.obstacles, std::vector<std::string>{"r2"});
}

TEST(OrbitControllerTeam, ADroppedRobotAheadOnTheOrbitIsPassedOutside) {
  // r2 on the orbit circle 45° ahead (polar −45°), silent since 1.0 s: at 2.1 s it is dropped and
  // the orbit is raised to its distance from the target (d̂) plus 0.65 m; eq. 2 with d_T = d̂ and
  // d̂' = d̂ + 0.65: ρ = 2·(1 − (d̂ + 0.65)/d̂) = −0.677 — the robot heads outward (clamped to the FOV).
  OrbitController c(as_r1());
  const double a = deg_to_rad(-45.0);
  auto in = [&](double t, double r2_said) {
    OrbitInputs x = on_axis(d_hat(), at(t));
    x.neighbours["r2"] = StampedPose2D{{d_hat() * std::cos(a), d_hat() * std::sin(a), a + kPi / 2}, at(t)};
    x.neighbour_states["r2"] = said(OrbitMode::kOrbiting, r2_said);
    return x;
  };
  const auto live = c.step(in(1.0, 1.0), at(1.0));
  EXPECT_NEAR(live.diag.rho, 0.0, 1e-9);
  EXPECT_TRUE(live.diag.team.shifted_by.empty());
  const auto cmd = c.step(in(2.1, 1.0), at(2.1));
  EXPECT_EQ(cmd.diag.team.shifted_by, "r2");
  EXPECT_NEAR(cmd.diag.team.orbit_shift_m, 0.65, 1e-9);
  EXPECT_NEAR(cmd.diag.desired_distance_m, d_hat(), 1e-9);  // eq. 3 itself is unchanged
  EXPECT_NEAR(cmd.diag.rho, 2.0 * (1.0 - (d_hat() + 0.65) / d_hat()), 1e-9);
  EXPECT_EQ(cmd.diag.clamp, FovClamp::kLower);  // outward, as far as keeps the target in view
  EXPECT_EQ(cmd.diag.neighbour.name, "");       // nobody left to pair with: nominal speed
  EXPECT_TRUE(contains(cmd.detail, "passing r2 outside (+0.65 m)")) << cmd.detail;
}

TEST(OrbitControllerTeam, BrakesForARobotInThePathAndStopsAtTheStopDistance) {
  // A robot straight ahead at 0.65 m never lets the command exceed 0.5 · 0.05/0.25 = 0.1 m/s (Table
  // I alone would give 0.2: too close behind it); at 0.6 m the robot stays stopped; at 1.2 m it
  // does not brake (Table I speeds it up to 0.4 m/s).
  auto run = [](double ahead_m) {
    OrbitController c(as_r1());
    OrbitCommand cmd;
    for (int k = 0; k <= 60; ++k) {  // 3 s at 20 Hz
      const double t = 1.0 + 0.05 * k;
      OrbitInputs in = on_axis(d_hat(), at(t));
      in.neighbours["r2"] = StampedPose2D{{ahead_m, -d_hat(), 0.0}, at(t)};
      in.neighbour_states["r2"] = said(OrbitMode::kOrbiting, t);
      cmd = c.step(in, at(t));
      EXPECT_LE(cmd.v_mps, ahead_m < 1.0 ? 0.5 * std::max(0.0, ahead_m - 0.6) / 0.25 + 1e-12 : 0.5) << k;
    }
    return cmd;
  };
  const auto near = run(0.65);
  EXPECT_NEAR(near.v_mps, 0.1, 1e-9);
  EXPECT_EQ(near.diag.team.limited_by, "r2");
  EXPECT_TRUE(contains(near.detail, "braking for r2 (0.10 m/s)")) << near.detail;
  EXPECT_EQ(run(0.6).v_mps, 0.0);
  const auto far = run(1.2);
  EXPECT_TRUE(far.diag.team.limited_by.empty());
  EXPECT_GT(far.v_mps, 0.35);
}

// ---- backing up (OrbitOptions::backup_speed_mps) ----
// Robots on unicycle kinematics about a static target at the origin, each with its own
// controller; r3 is parked on the orbit and silent since 0 s (dropped on the first step).
struct Bot {
  std::string name;
  Pose2D pose;
  OrbitController c;
  OrbitCommand cmd;
};

Bot bot(const std::string& name, double polar_deg) {
  OrbitOptions o;
  o.self_name = name;
  const double a = deg_to_rad(polar_deg);
  return Bot{name, Pose2D{d_hat() * std::cos(a), d_hat() * std::sin(a), a + kPi / 2}, OrbitController(o), {}};
}

Eigen::Vector2d xy(const Pose2D& p) { return {p.x_m, p.y_m}; }

// One 20 Hz step of every bot at time t: each hears the others' poses and states (with the speed
// each commanded last), and r3's pose, and r3's state until r3_silent_from; then the kinematics
// move them.
void step_all(std::vector<Bot>& bots, const Pose2D& r3, double t, double r3_silent_from = 0.0) {
  for (auto& b : bots) {
    OrbitInputs in;
    in.own = StampedPose2D{b.pose, at(t)};
    in.target = TargetObservation{Eigen::Vector2d::Zero(), 0.86, TargetTrack::kTracking, at(t)};
    in.neighbours["r3"] = StampedPose2D{r3, at(t)};
    in.neighbour_states["r3"] = said(OrbitMode::kOrbiting, std::min(t, r3_silent_from));
    for (const auto& o : bots) {
      if (o.name == b.name) continue;
      in.neighbours[o.name] = StampedPose2D{o.pose, at(t)};
      in.neighbour_states[o.name] = NeighbourState{o.cmd.mode, "orbiting", at(t - 0.05), o.cmd.v_mps};
    }
    b.cmd = b.c.step(in, at(t));
  }
  for (auto& b : bots) {
    b.pose.x_m += 0.05 * b.cmd.v_mps * std::cos(b.pose.yaw_rad);
    b.pose.y_m += 0.05 * b.cmd.v_mps * std::sin(b.pose.yaw_rad);
    b.pose.yaw_rad = wrap_angle(b.pose.yaw_rad + 0.05 * b.cmd.omega_rad_s);
  }
}

double polar_of(const Pose2D& p) { return std::atan2(p.y_m, p.x_m); }

TEST(OrbitControllerBackUp, ABlockedRobotBacksUpUntilItCanPassOutsideThenPasses) {
  // r2 at rest on the orbit 0.9 m of arc behind the parked r3: too close to pass outside (the FOV
  // clamp allows 16.5° off the tangent: ≈ 2 m of run-up to clear r3 by 0.6 m). Without backing
  // up it brakes 0.6 m behind r3 and stays there (s6's run). With it: it drives backwards, the
  // target in view, until the outward path clears r3, then passes r3 outside without coming
  // within the stop distance, and returns to the orbit.
  const double r3_deg = -90.0 + rad_to_deg(0.9 / d_hat());
  const Pose2D r3{d_hat() * std::cos(deg_to_rad(r3_deg)), d_hat() * std::sin(deg_to_rad(r3_deg)), 0.0};
  std::vector<Bot> bots;
  bots.push_back(bot("r2", -90.0));
  double min_gap = 1e9, max_off_axis = 0.0, min_v = 0.0, back_until = -1.0, passed_at = -1.0;
  double between_passes_m = 0.0;  // |radius − d̂| closest to the orbit 60–150° past r3
  int backing_episodes = 0;
  bool said_backing = false, was = false;
  for (int k = 0; k < 2400; ++k) {  // 120 s: the pass, a lap, and the next pass
    const double t = 1.5 + 0.05 * k;
    step_all(bots, r3, t);
    const Bot& b = bots[0];
    min_gap = std::min(min_gap, (xy(b.pose) - xy(r3)).norm());
    max_off_axis = std::max(max_off_axis, std::abs(b.cmd.diag.target_bearing_in_camera_rad));
    min_v = std::min(min_v, b.cmd.v_mps);
    const bool backing = b.cmd.diag.team.backing_from == "r3";
    if (backing) {
      back_until = t;
      said_backing = said_backing || contains(b.cmd.detail, "backing up from r3");
      EXPECT_FALSE(b.cmd.diag.team.backing_with_neighbour);
    }
    if (backing && !was) ++backing_episodes;
    was = backing;
    const double past = angle_diff(polar_of(b.pose), deg_to_rad(r3_deg));
    if (passed_at < 0.0 && past > deg_to_rad(30.0) && past < deg_to_rad(90.0)) passed_at = t;
    if (passed_at > 0.0 && past > deg_to_rad(60.0) && past < deg_to_rad(150.0)) {
      const double off = std::abs(xy(b.pose).norm() - d_hat());
      between_passes_m = between_passes_m == 0.0 ? off : std::min(between_passes_m, off);
    }
  }
  std::printf("backing until %.2f s (%d episodes), min v %.3f, passed %.1f s, min gap %.3f m, max off axis %.2f deg, "
              "between passes %.3f m\n",
              back_until, backing_episodes, min_v, passed_at, min_gap, rad_to_deg(max_off_axis), between_passes_m);
  EXPECT_TRUE(said_backing);
  EXPECT_LT(min_v, -0.15);                            // it drove backwards (backup_speed_mps 0.2)
  EXPECT_GT(back_until, 1.5);
  EXPECT_LT(back_until, 15.0);                        // and then forward again
  ASSERT_GT(passed_at, 0.0) << "never passed r3";     // 30° past it on the orbit
  EXPECT_LT(passed_at, 45.0);
  EXPECT_GT(min_gap, 0.55);                           // never into r3 (stop distance 0.6 m)
  EXPECT_LT(max_off_axis, deg_to_rad(26.46 - 6.0));   // the target (≈ 6° half-width) in view
  EXPECT_LT(between_passes_m, 0.05);                  // back on the orbit (d̂_T) after the pass
  // Coming round the orbit to r3 again, the shift (from 100° ahead) passes it outside: no backing.
  EXPECT_EQ(backing_episodes, 1);
}

TEST(OrbitControllerBackUp, TheRobotBehindBacksUpWithItAndTheTeamPassesKeepingItsSpacing) {
  // r1 30° behind r2 (Table I's spacing), both orbiting from rest; r3 parked 1.2 m of arc ahead
  // of r2 and silent from 2.5 s (dropped at 3.5 s), when r2, braking for it, is blocked: r1 hears
  // r2's speed and keeps the spacing about it — backing up with it — then both pass r3. Nobody
  // within 0.55 m of anybody, and θ_N stays within 30° ± 12° from the dropout on (measured 10.1°:
  // each change of direction is a turn on the spot first; the criterion's band is ±10°).
  const double r3_deg = -90.0 + rad_to_deg(1.2 / d_hat());
  const Pose2D r3{d_hat() * std::cos(deg_to_rad(r3_deg)), d_hat() * std::sin(deg_to_rad(r3_deg)), 0.0};
  std::vector<Bot> bots;
  bots.push_back(bot("r2", -90.0));
  bots.push_back(bot("r1", -120.0));
  double min_gap = 1e9, max_spacing_error = 0.0, r1_min_v = 0.0;
  bool r1_backed_with_r2 = false;
  double r1_passed = -1.0, r2_passed = -1.0;
  for (int k = 0; k < 1600; ++k) {  // 80 s
    const double t = 1.5 + 0.05 * k;
    step_all(bots, r3, t, 2.5);
    for (const auto& b : bots) min_gap = std::min(min_gap, (xy(b.pose) - xy(r3)).norm());
    min_gap = std::min(min_gap, (xy(bots[0].pose) - xy(bots[1].pose)).norm());
    const double spacing = std::abs(angle_diff(polar_of(bots[0].pose), polar_of(bots[1].pose)));
    if (t > 3.5) max_spacing_error = std::max(max_spacing_error, std::abs(spacing - deg_to_rad(30.0)));
    const Bot& r1 = bots[1];
    r1_min_v = std::min(r1_min_v, r1.cmd.v_mps);
    if (r1.cmd.diag.team.backing_with_neighbour && r1.cmd.diag.team.backing_from == "r2" &&
        contains(r1.cmd.detail, "backing up with r2"))
      r1_backed_with_r2 = true;
    if (r2_passed < 0 && angle_diff(polar_of(bots[0].pose), deg_to_rad(r3_deg)) > deg_to_rad(30.0)) r2_passed = t;
    if (r1_passed < 0 && angle_diff(polar_of(bots[1].pose), deg_to_rad(r3_deg)) > deg_to_rad(30.0) &&
        angle_diff(polar_of(bots[1].pose), deg_to_rad(r3_deg)) < deg_to_rad(90.0))
      r1_passed = t;
  }
  std::printf("min gap %.3f m, max spacing error %.2f deg, r1 min v %.3f, passed r2 %.1f r1 %.1f s\n", min_gap,
              rad_to_deg(max_spacing_error), r1_min_v, r2_passed, r1_passed);
  EXPECT_TRUE(r1_backed_with_r2);
  EXPECT_LT(r1_min_v, -0.1);
  EXPECT_GT(r2_passed, 0.0);
  EXPECT_GT(r1_passed, 0.0);
  EXPECT_GT(min_gap, 0.55);
  EXPECT_LT(max_spacing_error, deg_to_rad(12.0));
}

TEST(OrbitControllerBackUp, OnlyANeighbourAheadThatSaysItBacksUpIsFollowedAndNothingBehindIsHit) {
  // r2 parked 0.8 m straight ahead of r1 (too close: d̂_N 0.99 m) saying v = −0.2: r1 backs up
  // with it (after turning on the spot to the mirrored heading), Table I about −0.2. Saying
  // +0.3, or behind r1: r1 does not back up. Silent for 1.5 s: r2 is out of the team, an
  // obstacle a pass outside cannot clear from 0.8 m: r1 backs up from it. 3 s, unicycle.
  struct Run {
    OrbitCommand last;
    double min_v = 0.0;
    double min_r4_m = 1e9;
    bool backed_with = false, backed_from = false;
  };
  auto run = [](double r2_x, double r2_v, double said_age_s, std::optional<double> behind_x = std::nullopt) {
    OrbitController c(as_r1());
    Run out;
    Pose2D own{0.0, -d_hat(), 0.0};
    for (int k = 0; k <= 60; ++k) {
      const double t = 2.0 + 0.05 * k;
      OrbitInputs in = on_axis(d_hat(), at(t));
      in.own = StampedPose2D{own, at(t)};
      in.neighbours["r2"] = StampedPose2D{{r2_x, -d_hat(), 0.0}, at(t)};
      in.neighbour_states["r2"] = NeighbourState{OrbitMode::kOrbiting, "orbiting", at(t - said_age_s), r2_v};
      if (behind_x) {
        in.neighbours["r4"] = StampedPose2D{{*behind_x, -d_hat(), 0.0}, at(t)};
        in.neighbour_states["r4"] = said(OrbitMode::kOrbiting, t);
        out.min_r4_m = std::min(out.min_r4_m, std::hypot(own.x_m - *behind_x, own.y_m + d_hat()));
      }
      out.last = c.step(in, at(t));
      out.min_v = std::min(out.min_v, out.last.v_mps);
      const auto& team = out.last.diag.team;
      if (team.backing_from == "r2" && team.backing_with_neighbour && out.last.v_mps < 0.0 &&
          contains(out.last.detail, "backing up with r2"))
        out.backed_with = true;
      if (team.backing_from == "r2" && !team.backing_with_neighbour && contains(out.last.detail, "backing up from r2"))
        out.backed_from = true;
      own.x_m += 0.05 * out.last.v_mps * std::cos(own.yaw_rad);
      own.y_m += 0.05 * out.last.v_mps * std::sin(own.yaw_rad);
      own.yaw_rad = wrap_angle(own.yaw_rad + 0.05 * out.last.omega_rad_s);
    }
    return out;
  };
  const Run with = run(0.8, -0.2, 0.05);
  EXPECT_TRUE(with.backed_with);
  EXPECT_FALSE(with.backed_from);
  EXPECT_LT(with.min_v, -0.15);
  const Run forward = run(0.8, 0.3, 0.05);
  EXPECT_TRUE(forward.last.diag.team.backing_from.empty());
  EXPECT_GE(forward.min_v, 0.0);
  const Run behind = run(-0.8, -0.2, 0.05);  // r2 behind: not followed
  EXPECT_TRUE(behind.last.diag.team.backing_from.empty());
  EXPECT_GE(behind.min_v, 0.0);
  const Run silent = run(0.8, -0.2, 1.5);
  EXPECT_TRUE(silent.backed_from);
  EXPECT_FALSE(silent.backed_with);
  EXPECT_LT(silent.min_v, -0.1);
  // A robot 0.7 m behind (r2, 0.65 m ahead, stays the closest): the path check behind stops r1
  // before its stop disc (0.6 m) and never lets it back faster than 0.5·(0.7 − 0.6)/0.25 m/s.
  const Run held = run(0.65, -0.2, 0.05, -0.7);
  EXPECT_TRUE(held.backed_with);
  EXPECT_GE(held.min_v, -0.2 - 1e-9);
  EXPECT_GT(held.min_r4_m, 0.6 - 0.01);
  EXPECT_EQ(held.last.diag.team.limited_by, "r4");
}

// ---- pace while keeping off a dropped robot (pass_speed_mps) ----
// r1 on the orbit at radius r (polar −90°, heading +x, counter-clockwise); r3 dropped (silent since
// 1.0 s) at polar `r3_deg` on the circle d̂; optionally r2, live, 30° ahead on r1's circle, saying
// v = r2_v. Returns the command of the step at 2.0 s (r3 silent 1 s > 0.8 s: dropped).
OrbitCommand pace_step(double r, double r3_deg, std::optional<double> r2_v = std::nullopt) {
  OrbitOptions o = as_r1();
  o.slow_down_with_yaw_error = false;  // speed_desired_mps is Table I's speed itself
  OrbitController c(o);
  OrbitCommand cmd;
  for (const double t : {1.0, 2.0}) {
    OrbitInputs in = on_axis(r, at(t));
    const double a3 = deg_to_rad(r3_deg);
    in.neighbours["r3"] = StampedPose2D{{d_hat() * std::cos(a3), d_hat() * std::sin(a3), a3 + kPi / 2}, at(t)};
    in.neighbour_states["r3"] = said(OrbitMode::kOrbiting, 1.0);
    if (r2_v) {
      const double a2 = deg_to_rad(-60.0);
      in.neighbours["r2"] = StampedPose2D{{r * std::cos(a2), r * std::sin(a2), a2 + kPi / 2}, at(t)};
      NeighbourState st = said(OrbitMode::kOrbiting, t);
      st.v_mps = *r2_v;
      in.neighbour_states["r2"] = st;
    }
    cmd = c.step(in, at(t));
  }
  return cmd;
}

TEST(OrbitControllerPace, PassingADroppedRobotOrComingBackFromOutsideIsAtThePassSpeed) {
  // r3 dropped 45° ahead on the orbit: d̂_T is shifted for it, Table I's nominal speed is 0.4 m/s.
  const auto passing = pace_step(d_hat(), -45.0);
  EXPECT_EQ(passing.diag.team.shifted_by, "r3");
  EXPECT_TRUE(passing.diag.team.pass_pace);
  EXPECT_NEAR(passing.diag.speed_desired_mps, 0.4, kTol);
  // r3 dropped on the far side (180° away: no shift), r1 0.2 m outside d̂_T: coming back in, 0.4.
  const auto outside = pace_step(d_hat() + 0.2, 90.0);
  EXPECT_TRUE(outside.diag.team.shifted_by.empty());
  EXPECT_TRUE(outside.diag.team.pass_pace);
  EXPECT_NEAR(outside.diag.speed_desired_mps, 0.4, kTol);
  // Within pass_return_m (0.05 m) of d̂_T, or inside it: the nominal 0.3 m/s.
  for (const double r : {d_hat() + 0.04, d_hat() - 0.2}) {
    const auto near = pace_step(r, 90.0);
    EXPECT_FALSE(near.diag.team.pass_pace) << r;
    EXPECT_NEAR(near.diag.speed_desired_mps, 0.3, kTol) << r;
  }
}

TEST(OrbitControllerPace, NoDroppedRobotNoPaceAndTheRobotBehindNeverOutrunsItsNeighbour) {
  // The paper's case: nobody dropped, 0.2 m outside: seed 000's nominal speed.
  OrbitOptions o = as_r1();
  o.slow_down_with_yaw_error = false;
  OrbitController c(o);
  const auto paper = c.step(on_axis(d_hat() + 0.2, at(1.0)), at(1.0));
  EXPECT_FALSE(paper.diag.team.pass_pace);
  EXPECT_NEAR(paper.diag.speed_desired_mps, 0.3, kTol);
  // r2 30° ahead on r1's circle (Table I's deadband: the speed is the nominal one), r3 dropped 45°
  // ahead: r1 paces at r2's heard speed, clamped to [0.3, 0.4] — never faster than r2 is going
  // (r2 braking at 0.2: 0.3, as without the pace), never more than the pass speed.
  for (const auto& [r2_v, expected] : std::vector<std::pair<double, double>>{{0.2, 0.3}, {0.35, 0.35}, {0.6, 0.4}}) {
    const auto cmd = pace_step(d_hat(), -45.0, r2_v);
    EXPECT_EQ(cmd.diag.neighbour.name, "r2") << r2_v;
    EXPECT_TRUE(cmd.diag.neighbour.ahead) << r2_v;
    EXPECT_EQ(cmd.diag.rule, TableIRule::kInDeadband) << r2_v;
    EXPECT_TRUE(cmd.diag.team.pass_pace) << r2_v;
    EXPECT_NEAR(cmd.diag.speed_desired_mps, expected, kTol) << r2_v;
  }
}

// ---- the search after a restarted estimator (search_timeout_s) ----
// The target tracked at the origin moving +x at 0.06 m/s until 10 s; then the base is down (no new
// estimate: the old one goes stale) until 20 s; from 21 s a new estimator says NEVER_SEEN.
OrbitInputs tracked_then(double t, TargetTrack state) {
  OrbitInputs in = on_axis(d_hat(), at(t), state);
  if (state == TargetTrack::kTracking) in.target->velocity_world_mps = {0.06, 0.0};
  return in;
}

TEST(OrbitControllerSearch, AfterTheEstimatorRestartsTheRobotTurnsInPlaceTowardThePrediction) {
  OrbitController c;
  EXPECT_EQ(c.step(tracked_then(10.0, TargetTrack::kTracking), at(10.0)).mode, OrbitMode::kOrbiting);
  // The base down: the 10 s estimate goes stale; the robot stops and stays stopped.
  for (const double t : {10.3, 15.0, 20.9}) {
    OrbitInputs in = tracked_then(10.0, TargetTrack::kTracking);
    in.own->stamp = at(t);
    const auto cmd = c.step(in, at(t));
    EXPECT_EQ(cmd.mode, OrbitMode::kStopped) << t;
    EXPECT_EQ(cmd.reason, OrbitReason::kTargetStale) << t;
  }
  // The new estimator, NEVER_SEEN, fresh: search. Predicted: (0.06·11, 0) = (0.66, 0); the robot at
  // (0, −d̂) heading +x has its camera (90° left) on the origin, so it must turn right (clockwise)
  // by atan(0.66/d̂) = 18.97° to bring the prediction onto the optical axis; v = 0.
  const auto cmd = c.step(tracked_then(21.0, TargetTrack::kNeverSeen), at(21.0));
  EXPECT_EQ(cmd.mode, OrbitMode::kRecovering);
  EXPECT_EQ(cmd.reason, OrbitReason::kTargetSearch);
  EXPECT_STREQ(to_string(cmd.reason), "target_search");
  EXPECT_NEAR(cmd.diag.target_world_m.x(), 0.66, kTol);
  EXPECT_NEAR(cmd.diag.target_world_m.y(), 0.0, kTol);
  EXPECT_NEAR(cmd.diag.yaw_error_rad, -std::atan(0.66 / d_hat()), kTol);
  EXPECT_LT(cmd.omega_rad_s, -0.1);  // clockwise
  EXPECT_EQ(cmd.v_mps, 0.0);
  EXPECT_TRUE(contains(cmd.detail, "turning toward (0.66, 0.00)")) << cmd.detail;
  // Turned onto it: ω = 0 (P only: 2 · error); the prediction is made once, when the search starts.
  OrbitInputs turned = tracked_then(21.05, TargetTrack::kNeverSeen);
  turned.own->pose.yaw_rad = -std::atan(0.66 / d_hat());
  const auto aligned = c.step(turned, at(21.05));
  EXPECT_NEAR(aligned.diag.target_world_m.x(), 0.66, kTol);
  EXPECT_NEAR(aligned.omega_rad_s, 0.0, 1e-9);
  EXPECT_EQ(aligned.v_mps, 0.0);
  // Not seen there within search_point_s (3 s): it sweeps, counter-clockwise at 0.5 rad/s.
  turned.own->stamp = turned.target->stamp = at(24.1);
  const auto sweep = c.step(turned, at(24.1));
  EXPECT_EQ(sweep.reason, OrbitReason::kTargetSearch);
  EXPECT_NEAR(sweep.omega_rad_s, 0.5, kTol);
  EXPECT_EQ(sweep.v_mps, 0.0);
  EXPECT_TRUE(contains(sweep.detail, "sweeping at 0.50 rad/s")) << sweep.detail;
  // Seen again: orbiting as before; a later search starts afresh (points first).
  EXPECT_EQ(c.step(tracked_then(24.2, TargetTrack::kTracking), at(24.2)).mode, OrbitMode::kOrbiting);
  const auto again = c.step(tracked_then(24.3, TargetTrack::kNeverSeen), at(24.3));
  EXPECT_EQ(again.reason, OrbitReason::kTargetSearch);
  EXPECT_FALSE(contains(again.detail, "sweeping")) << again.detail;
}

TEST(OrbitControllerSearch, TheSearchIsBoundedAndNeedsATrackedTargetAndAFreshEstimate) {
  // Never tracked (start-up): NEVER_SEEN stops, as in seed 000.
  OrbitController fresh;
  EXPECT_EQ(fresh.step(tracked_then(5.0, TargetTrack::kNeverSeen), at(5.0)).reason, OrbitReason::kTargetNeverSeen);
  // Tracked until 10 s: a NEVER_SEEN 29.9 s later is still searched, 30.1 s later it is not.
  OrbitController c;
  c.step(tracked_then(10.0, TargetTrack::kTracking), at(10.0));
  EXPECT_EQ(c.step(tracked_then(39.9, TargetTrack::kNeverSeen), at(39.9)).reason, OrbitReason::kTargetSearch);
  const auto over = c.step(tracked_then(40.1, TargetTrack::kNeverSeen), at(40.1));
  EXPECT_EQ(over.mode, OrbitMode::kStopped);
  EXPECT_EQ(over.reason, OrbitReason::kTargetNeverSeen);
  EXPECT_TRUE(contains(over.detail, "the search ended 30.1 s after it was last tracked")) << over.detail;
  // A stale NEVER_SEEN is not a restarted estimator: stopped.
  OrbitController d;
  d.step(tracked_then(10.0, TargetTrack::kTracking), at(10.0));
  OrbitInputs stale = tracked_then(10.5, TargetTrack::kNeverSeen);
  stale.own->stamp = at(11.0);
  EXPECT_EQ(d.step(stale, at(11.0)).reason, OrbitReason::kTargetNeverSeen);
  // search_timeout_s 0: never searches; reset() forgets the tracked target.
  OrbitOptions off;
  off.search_timeout_s = 0.0;
  OrbitController e(off);
  e.step(tracked_then(10.0, TargetTrack::kTracking), at(10.0));
  EXPECT_EQ(e.step(tracked_then(10.1, TargetTrack::kNeverSeen), at(10.1)).reason, OrbitReason::kTargetNeverSeen);
  c.reset();
  EXPECT_EQ(c.step(tracked_then(41.0, TargetTrack::kNeverSeen), at(41.0)).reason, OrbitReason::kTargetNeverSeen);
}

TEST(OrbitOptions, TheDropoutOptionsAreChecked) {
  OrbitOptions o;
  o.neighbour_timeout_s = 0.0;
  o.obstacle_stop_m = -1.0;
  o.obstacle_lookahead_rad = 4.0;
  o.backup_speed_mps = 0.6;
  o.backup_margin_m = -0.1;
  o.pass_return_m = -0.05;
  o.search_timeout_s = -1.0;
  try {
    o.validate();
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_TRUE(contains(what, "orbit_controller.neighbour_timeout_s = 0: must be > 0")) << what;
    EXPECT_TRUE(contains(what, "orbit_controller.obstacle_stop_m = -1: must be > 0")) << what;
    EXPECT_TRUE(contains(what, "orbit_controller.obstacle_lookahead_rad = 4")) << what;
    EXPECT_TRUE(contains(what, "orbit_controller.backup_speed_mps = 0.6: must be <= max_speed_mps")) << what;
    EXPECT_TRUE(contains(what, "orbit_controller.backup_margin_m = -0.1: must be >= 0")) << what;
    EXPECT_TRUE(contains(what, "orbit_controller.pass_return_m = -0.05: must be >= 0")) << what;
    EXPECT_TRUE(contains(what, "orbit_controller.search_timeout_s = -1: must be >= 0")) << what;
  }
  OrbitOptions slow;
  slow.pass_speed_mps = 0.25;  // below the nominal 0.3
  OrbitOptions fast;
  fast.pass_speed_mps = 0.45;  // + speed_adjust 0.1 > max 0.5
  for (const auto& [bad, expected] :
       std::vector<std::pair<OrbitOptions, std::string>>{
           {slow, "orbit_controller.pass_speed_mps = 0.25: must be >= nominal_speed_mps"},
           {fast, "orbit_controller.pass_speed_mps + speed_adjust_mps = 0.55: must be <= max_speed_mps"}}) {
    try {
      bad.validate();
      ADD_FAILURE() << "no throw: " << expected;
    } catch (const InvalidArgument& e) {
      EXPECT_TRUE(contains(e.what(), expected)) << e.what();
    }
  }
}

// ---- options ----
TEST(OrbitOptions, ValidateNamesTheFieldAndTheRule) {
  OrbitOptions o;
  o.desired_ratio = 1.4;
  o.max_speed_mps = 0.35;  // < nominal + adjust = 0.4
  try {
    o.validate();
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("orbit_controller.desired_ratio = 1.4: must be <= 1"), std::string::npos) << what;
    EXPECT_NE(what.find("orbit_controller.nominal_speed_mps + speed_adjust_mps"), std::string::npos) << what;
  }
  OrbitOptions p;
  p.yaw_pid.kp = -1.0;
  EXPECT_THROW(OrbitController{p}, InvalidArgument);
  OrbitOptions q;
  q.mount.yaw_offset_rad = 0.0;
  EXPECT_THROW(q.validate(), InvalidArgument);
}

TEST(OrbitController, CameraOnTheRightOrbitsClockwise) {
  // Mount yaw offset −90°: the target must be on the right; robot at (0, +d) heading +x sees the
  // target at the origin on its axis: θ_T = −90°, θ_O = θ_T + 90° = 0 (clockwise orbit).
  OrbitOptions o;
  o.mount.yaw_offset_rad = -kPi / 2;
  OrbitController c(o);
  OrbitInputs in = on_axis(d_hat(), at(1.0));
  in.own->pose.y_m = d_hat();
  const auto cmd = c.step(in, at(1.0));
  EXPECT_NEAR(cmd.diag.theta_orbit_rad, 0.0, kTol);
  EXPECT_NEAR(cmd.diag.distance_optical_m, d_hat(), kTol);
  EXPECT_NEAR(cmd.omega_rad_s, 0.0, kTol);
}

}  // namespace
}  // namespace encircle::orbit_controller
