// Unicycle kinematics and Create 1 limits (encircle/world_sim/unicycle.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "encircle/core/check.hpp"
#include "encircle/world_sim/unicycle.hpp"

namespace encircle::world_sim {
namespace {

constexpr double kExactTol = 1e-12;   // exact formulas: rounding only
constexpr double kStepsTol = 1e-11;   // hundreds of exact steps: accumulated rounding
constexpr int kNumTrials = 1000;

geometry::Pose2D drive(geometry::Pose2D p, geometry::Twist2D tw, double dt_s, int steps) {
  for (int i = 0; i < steps; ++i) p = integrate_unicycle(p, tw, dt_s);
  return p;
}

TEST(Unicycle, StraightLineIsExact) {
  // v = 0.5 m/s, ω = 0 for 100 steps of 10 ms = 1 s from the origin heading +x: x = 0.5 m, y = 0.
  const geometry::Pose2D p = drive({0.0, 0.0, 0.0}, {0.5, 0.0}, 0.01, 100);
  EXPECT_NEAR(p.x_m, 0.5, kStepsTol);
  EXPECT_NEAR(p.y_m, 0.0, kStepsTol);
  EXPECT_NEAR(p.yaw_rad, 0.0, kExactTol);
}

TEST(Unicycle, ArcIsExactNotEuler) {
  // v = 0.25 m/s, ω = 0.5 rad/s: radius r = 0.5 m, centre (0, 0.5). After 2 s, θ = 1 rad:
  // x = r·sin 1 = 0.42073549, y = r·(1 − cos 1) = 0.22984885. Euler with 10 ms steps would be off
  // by about r·θ·ω·dt/2 ≈ 1e-3 m, so 1e-11 only passes for exact arcs.
  const geometry::Pose2D p = drive({0.0, 0.0, 0.0}, {0.25, 0.5}, 0.01, 200);
  EXPECT_NEAR(p.x_m, 0.5 * std::sin(1.0), kStepsTol);
  EXPECT_NEAR(p.y_m, 0.5 * (1.0 - std::cos(1.0)), kStepsTol);
  EXPECT_NEAR(p.yaw_rad, 1.0, kStepsTol);
}

TEST(Unicycle, ArcFromRotatedStart) {
  // Same arc starting at (1, 2) heading +y: the displacement (0.4207, 0.2298) rotated by +90°
  // is (−0.2298, 0.4207), so the end is (0.77015115, 2.42073549), heading π/2 + 1.
  const geometry::Pose2D p = drive({1.0, 2.0, kPi / 2.0}, {0.25, 0.5}, 0.01, 200);
  EXPECT_NEAR(p.x_m, 1.0 - 0.5 * (1.0 - std::cos(1.0)), kStepsTol);
  EXPECT_NEAR(p.y_m, 2.0 + 0.5 * std::sin(1.0), kStepsTol);
  EXPECT_NEAR(p.yaw_rad, kPi / 2.0 + 1.0, kStepsTol);
}

TEST(Unicycle, TurnInPlaceDoesNotTranslate) {
  // v = 0, ω = 1 rad/s for 1 s: position unchanged, yaw 1 rad.
  const geometry::Pose2D p = drive({0.3, -0.4, 0.2}, {0.0, 1.0}, 0.01, 100);
  EXPECT_NEAR(p.x_m, 0.3, kExactTol);
  EXPECT_NEAR(p.y_m, -0.4, kExactTol);
  EXPECT_NEAR(p.yaw_rad, 1.2, kStepsTol);
}

TEST(Unicycle, PropertyStepsComposeAndReverse) {
  // Exact integration: one step of dt1 + dt2 equals two steps; driving (−v, −ω) undoes (v, ω).
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> pos(-3.0, 3.0), ang(-kPi, kPi), v(-0.5, 0.5), w(-2.0, 2.0),
      dt(1e-4, 0.5);
  for (int i = 0; i < kNumTrials; ++i) {
    const geometry::Pose2D p0{pos(rng), pos(rng), ang(rng)};
    const geometry::Twist2D tw{v(rng), w(rng)};
    const double dt1 = dt(rng), dt2 = dt(rng);
    const geometry::Pose2D one = integrate_unicycle(p0, tw, dt1 + dt2);
    const geometry::Pose2D two = integrate_unicycle(integrate_unicycle(p0, tw, dt1), tw, dt2);
    EXPECT_NEAR(one.x_m, two.x_m, kStepsTol);
    EXPECT_NEAR(one.y_m, two.y_m, kStepsTol);
    EXPECT_NEAR(angle_diff(one.yaw_rad, two.yaw_rad), 0.0, kStepsTol);
    const geometry::Pose2D back = integrate_unicycle(one, {-tw.v_mps, -tw.omega_rad_s}, dt1 + dt2);
    EXPECT_NEAR(back.x_m, p0.x_m, kStepsTol);
    EXPECT_NEAR(back.y_m, p0.y_m, kStepsTol);
    EXPECT_NEAR(angle_diff(back.yaw_rad, p0.yaw_rad), 0.0, kStepsTol);
  }
}

TEST(Limits, SpeedAndTurnRateAreClipped) {
  // Create defaults: |v| ≤ 0.5, |ω| ≤ 2. (0.8, 0) → (0.5, 0); (0, −3) → (0, −2) (wheels 0.26 m/s: ok).
  const UnicycleLimits lim;
  const geometry::Twist2D a = saturate_twist({0.8, 0.0}, lim);
  EXPECT_DOUBLE_EQ(a.v_mps, 0.5);
  EXPECT_DOUBLE_EQ(a.omega_rad_s, 0.0);
  const geometry::Twist2D b = saturate_twist({0.0, -3.0}, lim);
  EXPECT_DOUBLE_EQ(b.v_mps, 0.0);
  EXPECT_DOUBLE_EQ(b.omega_rad_s, -2.0);
}

TEST(Limits, WheelSpeedScalesKeepingCurvature) {
  // (0.5, 1.0): faster wheel 0.5 + 1.0·0.13 = 0.63 > 0.5 → scale k = 0.5/0.63 = 0.79365:
  // (0.39683, 0.79365); curvature ω/v = 2 1/m kept; faster wheel exactly 0.5 m/s.
  const UnicycleLimits lim;
  const geometry::Twist2D t = saturate_twist({0.5, 1.0}, lim);
  EXPECT_NEAR(t.v_mps, 0.5 * 0.5 / 0.63, kExactTol);
  EXPECT_NEAR(t.omega_rad_s, 1.0 * 0.5 / 0.63, kExactTol);
  EXPECT_NEAR(t.omega_rad_s / t.v_mps, 2.0, kExactTol);
  EXPECT_NEAR(std::abs(t.v_mps) + std::abs(t.omega_rad_s) * 0.13, 0.5, kExactTol);
}

TEST(Limits, PropertySaturatedTwistIsWithinEveryLimit) {
  const UnicycleLimits lim;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> v(-3.0, 3.0), w(-10.0, 10.0);
  for (int i = 0; i < kNumTrials; ++i) {
    const geometry::Twist2D t = saturate_twist({v(rng), w(rng)}, lim);
    EXPECT_LE(std::abs(t.v_mps), lim.max_speed_mps + kExactTol);
    EXPECT_LE(std::abs(t.omega_rad_s), lim.max_omega_rad_s + kExactTol);
    EXPECT_LE(std::abs(t.v_mps) + std::abs(t.omega_rad_s) * 0.5 * lim.wheel_base_m,
              lim.max_wheel_speed_mps + kExactTol);
  }
}

TEST(Limits, AccelerationRampsFromRest) {
  // a = 0.5 m/s², dt = 10 ms: +0.005 m/s per step; 0.3 m/s is reached after exactly 60 steps.
  const UnicycleLimits lim;
  geometry::Twist2D cur{};
  for (int i = 0; i < 10; ++i) cur = accelerate_towards(cur, {0.3, 0.0}, lim, 0.01);
  EXPECT_NEAR(cur.v_mps, 0.05, kExactTol);
  for (int i = 10; i < 60; ++i) cur = accelerate_towards(cur, {0.3, 0.0}, lim, 0.01);
  EXPECT_NEAR(cur.v_mps, 0.3, 1e-12);
  cur = accelerate_towards(cur, {0.3, 0.0}, lim, 0.01);
  EXPECT_DOUBLE_EQ(cur.v_mps, 0.3);
}

TEST(Limits, AccelerationMovesAlongTheSegment) {
  // From rest to (0.2, 1.0): fractions 0.005/0.2 = 0.025 (linear) and 0.02/1.0 = 0.02 (angular):
  // the smaller wins, so the step is (0.004, 0.02): ω at its limit, v proportionally less.
  const UnicycleLimits lim;
  const geometry::Twist2D t = accelerate_towards({}, {0.2, 1.0}, lim, 0.01);
  EXPECT_NEAR(t.v_mps, 0.004, kExactTol);
  EXPECT_NEAR(t.omega_rad_s, 0.02, kExactTol);
}

TEST(Limits, PropertyAccelerationStepsRespectLimitsAndWheels) {
  const UnicycleLimits lim;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> v(-0.6, 0.6), w(-3.0, 3.0), dt(1e-3, 0.1);
  for (int i = 0; i < kNumTrials; ++i) {
    const geometry::Twist2D cur = saturate_twist({v(rng), w(rng)}, lim);
    const geometry::Twist2D tgt = saturate_twist({v(rng), w(rng)}, lim);
    const double h = dt(rng);
    const geometry::Twist2D nxt = accelerate_towards(cur, tgt, lim, h);
    EXPECT_LE(std::abs(nxt.v_mps - cur.v_mps), lim.max_linear_accel_mps2 * h + kExactTol);
    EXPECT_LE(std::abs(nxt.omega_rad_s - cur.omega_rad_s), lim.max_angular_accel_rad_s2 * h + kExactTol);
    EXPECT_LE(std::abs(nxt.v_mps) + std::abs(nxt.omega_rad_s) * 0.5 * lim.wheel_base_m,
              lim.max_wheel_speed_mps + kExactTol);
  }
}

TEST(Limits, ValidateNamesTheField) {
  UnicycleLimits lim;
  lim.max_linear_accel_mps2 = 0.0;
  try {
    lim.validate();
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("world_sim.limits.max_linear_accel_mps2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace encircle::world_sim
