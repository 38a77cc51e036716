// seed 000 eqs. 1–4, the FOV clamp (§III-B.2) and Table I, one function at a time, hand-worked.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"
#include "encircle/orbit_controller/orbit_law.hpp"

namespace encircle::orbit_controller {
namespace {

constexpr double kTol = 1e-12;

TEST(Eq3, DesiredDistanceOfTheSfuSetup) {
  // f = 643 px, H_T = 0.86 m, h_D = 0.6 · 480 = 288 px: d̂_T = 643 · 0.86 / 288 = 1.920069 m
  // (seed 000 §IV-B: "a radius of around 1.92 m").
  EXPECT_NEAR(desired_target_distance_m(643.0, 0.86, 288.0), 643.0 * 0.86 / 288.0, kTol);
  EXPECT_NEAR(desired_target_distance_m(643.0, 0.86, 288.0), 1.920069, 1e-6);
  EXPECT_THROW(desired_target_distance_m(643.0, 0.86, 0.0), InvalidArgument);
  EXPECT_THROW(desired_target_distance_m(643.0, -1.0, 288.0), InvalidArgument);
}

TEST(Eq2, TwiceTheDesiredDistanceGivesHalf) {
  // ρ = 1 − d̂/d = 1 − 1/2 = 0.5.
  EXPECT_NEAR(blend_weight(1.92, 3.84), 0.5, kTol);
}

TEST(Eq2, AtTheDesiredDistanceIsZeroAndFarAwayApproachesOne) {
  EXPECT_NEAR(blend_weight(1.92, 1.92), 0.0, kTol);
  EXPECT_NEAR(blend_weight(1.92, 19.2), 0.9, kTol);  // 1 − 0.1
  EXPECT_LE(blend_weight(1.92, 1e12), 1.0);
}

TEST(Eq2, InsideTheDesiredDistanceClampsAtRhoMin) {
  // d = d̂/1.5: 1 − 1.5 = −0.5. The paper's clamp (rho_min = 0) gives 0; rho_min = −1 keeps −0.5;
  // d = d̂/3: 1 − 3 = −2 → clamped to −1.
  EXPECT_NEAR(blend_weight(1.5, 1.0), 0.0, kTol);
  EXPECT_NEAR(blend_weight(1.5, 1.0, -1.0), -0.5, kTol);
  EXPECT_NEAR(blend_weight(3.0, 1.0, -1.0), -1.0, kTol);
}

TEST(Eq2, RejectsNonPositiveDistance) {
  EXPECT_THROW(blend_weight(1.92, 0.0), InvalidArgument);
  EXPECT_THROW(blend_weight(1.92, -1.0), InvalidArgument);
  EXPECT_THROW(blend_weight(1.92, std::nan("")), InvalidArgument);
}

TEST(Eq1, BlendsLinearlyAwayFromTheSeam) {
  // θ_T = 90°, θ_O = 0°, ρ = 0.5 → 45°; ρ = 0 → θ_O; ρ = 1 → θ_T.
  EXPECT_NEAR(desired_yaw_rad(kPi / 2, 0.0, 0.5), kPi / 4, kTol);
  EXPECT_NEAR(desired_yaw_rad(kPi / 2, 0.0, 0.0), 0.0, kTol);
  EXPECT_NEAR(desired_yaw_rad(kPi / 2, 0.0, 1.0), kPi / 2, kTol);
}

TEST(Eq1, BlendsAcrossThePlusMinusPiSeam) {
  // θ_T = −150°, θ_O = 120° (θ_T is 90° CCW of θ_O, across ±180°). ρ = 0.8: 120° + 0.8·90° = 192°
  // = −168°. The naive 0.8·(−150°) + 0.2·120° = −96° would point the camera away.
  EXPECT_NEAR(desired_yaw_rad(deg_to_rad(-150.0), deg_to_rad(120.0), 0.8), deg_to_rad(-168.0), 1e-12);
  // ρ = 0.5 from 135° toward −135° (= 225°): 180°.
  EXPECT_NEAR(std::abs(desired_yaw_rad(deg_to_rad(-135.0), deg_to_rad(135.0), 0.5)), kPi, 1e-12);
}

TEST(FovClamp, ExactlyOnTheBoundsIsNotClamped) {
  // θ_O = 0.25, half width 0.5 (binary-exact): θ_UB = 0.75, θ_LB = −0.25.
  const auto up = clamp_to_fov(0.75, 0.25, 0.5);
  EXPECT_EQ(up.side, FovClamp::kNone);
  EXPECT_DOUBLE_EQ(up.yaw_rad, 0.75);
  const auto lo = clamp_to_fov(-0.25, 0.25, 0.5);
  EXPECT_EQ(lo.side, FovClamp::kNone);
  EXPECT_DOUBLE_EQ(lo.yaw_rad, -0.25);
}

TEST(FovClamp, BeyondTheBoundsIsClampedToThem) {
  const auto up = clamp_to_fov(0.75 + 1e-9, 0.25, 0.5);
  EXPECT_EQ(up.side, FovClamp::kUpper);
  EXPECT_DOUBLE_EQ(up.yaw_rad, 0.75);
  const auto lo = clamp_to_fov(-0.25 - 1e-9, 0.25, 0.5);
  EXPECT_EQ(lo.side, FovClamp::kLower);
  EXPECT_DOUBLE_EQ(lo.yaw_rad, -0.25);
}

TEST(FovClamp, WorksAcrossTheSeam) {
  // θ_O = 170°, half 20°: θ_D = −160° is 30° left of θ_O → θ_UB = 190° = −170°.
  const auto r = clamp_to_fov(deg_to_rad(-160.0), deg_to_rad(170.0), deg_to_rad(20.0));
  EXPECT_EQ(r.side, FovClamp::kUpper);
  EXPECT_NEAR(r.yaw_rad, deg_to_rad(-170.0), 1e-12);
  // θ_D = 175° is within 20° of θ_O: unchanged.
  EXPECT_EQ(clamp_to_fov(deg_to_rad(175.0), deg_to_rad(170.0), deg_to_rad(20.0)).side, FovClamp::kNone);
}

TEST(FovClampProperty, ResultIsAlwaysWithinTheBounds) {
  constexpr int kTrials = 1000;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> angle(-3.0 * kPi, 3.0 * kPi), half(0.0, 1.5);
  for (int i = 0; i < kTrials; ++i) {
    const double o = angle(rng), d = angle(rng), h = half(rng);
    const auto r = clamp_to_fov(d, o, h);
    EXPECT_LE(std::abs(angle_diff(r.yaw_rad, o)), h + 1e-12) << "trial " << i;
    EXPECT_GT(r.yaw_rad, -kPi - 1e-15);
    EXPECT_LE(r.yaw_rad, kPi);
    if (r.side == FovClamp::kNone) {
      EXPECT_NEAR(angle_diff(r.yaw_rad, d), 0.0, 1e-12) << "trial " << i;
    }
  }
}

TEST(Eq4, DesiredNeighbourDistance) {
  // d̂_T = 1.92 m, θ̂_N = 30°: 2 · 1.92 · sin 15° = 3.84 · 0.258819 = 0.993865 m (design.md: ≈ 0.99 m).
  EXPECT_NEAR(desired_neighbour_distance_m(1.92, deg_to_rad(30.0)), 2.0 * 1.92 * std::sin(deg_to_rad(15.0)), kTol);
  EXPECT_NEAR(desired_neighbour_distance_m(1.92, deg_to_rad(30.0)), 0.993865, 1e-6);
  // θ̂_N = 60°: an equilateral triangle with the target, d̂_N = d̂_T.
  EXPECT_NEAR(desired_neighbour_distance_m(1.92, deg_to_rad(60.0)), 1.92, 1e-12);
}

// Table I with d̂_N = 1.0 m, nominal 0.3 m/s, adjust 0.1 m/s, deadband 0.1 m, ramp 0.3 m. The
// distances 0.5 and 1.5 m are 0.4 m beyond the deadband: the full ±0.1 m/s.
constexpr double kNominal = 0.3, kAdjust = 0.1, kDeadband = 0.1, kRamp = 0.3;
TableISpeed rule(double d_n, bool ahead) { return table_one_speed(d_n, 1.0, ahead, kNominal, kAdjust, kDeadband, kRamp); }

TEST(TableI, Row1TooCloseBehindTheNeighbourDecreases) {
  const auto r = rule(0.5, /*neighbour ahead*/ true);
  EXPECT_EQ(r.rule, TableIRule::kTooCloseBehindNeighbour);
  EXPECT_NEAR(r.speed_mps, 0.2, kTol);
}

TEST(TableI, Row2TooCloseInFrontOfTheNeighbourIncreases) {
  const auto r = rule(0.5, /*neighbour ahead*/ false);
  EXPECT_EQ(r.rule, TableIRule::kTooCloseInFrontOfNeighbour);
  EXPECT_NEAR(r.speed_mps, 0.4, kTol);
}

TEST(TableI, Row3TooFarBehindTheNeighbourIncreases) {
  const auto r = rule(1.5, /*neighbour ahead*/ true);
  EXPECT_EQ(r.rule, TableIRule::kTooFarBehindNeighbour);
  EXPECT_NEAR(r.speed_mps, 0.4, kTol);
}

TEST(TableI, Row4TooFarInFrontOfTheNeighbourDecreases) {
  const auto r = rule(1.5, /*neighbour ahead*/ false);
  EXPECT_EQ(r.rule, TableIRule::kTooFarInFrontOfNeighbour);
  EXPECT_NEAR(r.speed_mps, 0.2, kTol);
}

TEST(TableI, DeadbandKeepsTheNominalSpeed) {
  for (double d : {0.91, 0.95, 1.0, 1.05, 1.09}) {
    const auto r = rule(d, true);
    EXPECT_EQ(r.rule, TableIRule::kInDeadband) << d;
    EXPECT_NEAR(r.speed_mps, kNominal, kTol) << d;
  }
}

TEST(TableI, RampIsLinearBeyondTheDeadbandAndContinuousAtItsEdge) {
  // d_N = 0.75: 0.25 m too close, 0.15 m beyond the deadband = half the ramp → 0.3 − 0.05 = 0.25.
  EXPECT_NEAR(rule(0.75, true).speed_mps, 0.25, 1e-12);
  // Just outside the deadband the change is tiny: no jump to ±0.1 (no chattering).
  EXPECT_NEAR(rule(0.9 - 1e-6, true).speed_mps, kNominal, 1e-6);
  // ramp_m = 0: the SFU code's step VEL ± 0.1.
  EXPECT_NEAR(table_one_speed(0.9 - 1e-6, 1.0, true, kNominal, kAdjust, kDeadband, 0.0).speed_mps, 0.2, kTol);
}

}  // namespace
}  // namespace encircle::orbit_controller
