// keep_off.hpp, hand-worked: the orbit passes a dropped robot outside, and the path check brakes
// for any robot in the way (issue 13; seed 000 eqs. 1-3 are what the shifted d̂_T feeds).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"
#include "encircle/orbit_controller/keep_off.hpp"

namespace encircle::orbit_controller {
namespace {

constexpr double kTol = 1e-12;
constexpr double kD = 1.92;  // d̂_T
constexpr double kC = 0.7;   // clearance
const double kAhead = deg_to_rad(100.0);
const double kBehind = deg_to_rad(25.0);

// A point on the circle of radius r about the origin at polar angle a (deg).
Eigen::Vector2d polar(double r, double a_deg) {
  return {r * std::cos(deg_to_rad(a_deg)), r * std::sin(deg_to_rad(a_deg))};
}

// We are at polar −90° on the orbit (0, −1.92); counter-clockwise travel increases the angle.
const Eigen::Vector2d kOwn = polar(kD, -90.0);
const Eigen::Vector2d kTarget = Eigen::Vector2d::Zero();

TEST(KeepOffShift, AnObstacleAheadOnTheOrbitIsPassedOutsideByTheClearance) {
  // 45° ahead, on the orbit circle: |r_o − d̂| = 0 < 0.7 → d̂' = 1.92 + 0.7.
  const auto s =
      keep_off_desired_distance(kOwn, kTarget, {polar(kD, -45.0)}, kD, kC, kAhead, kBehind, 1);
  EXPECT_EQ(s.obstacle, 0);
  EXPECT_NEAR(s.desired_distance_m, kD + kC, kTol);
  // 0.3 m outside the orbit: passed 0.7 m outside that.
  const auto t = keep_off_desired_distance(kOwn, kTarget, {polar(kD + 0.3, -45.0)}, kD, kC, kAhead,
                                           kBehind, 1);
  EXPECT_NEAR(t.desired_distance_m, kD + 0.3 + kC, kTol);
  // 20° behind (within 25°): still passing it.
  EXPECT_EQ(
      keep_off_desired_distance(kOwn, kTarget, {polar(kD, -110.0)}, kD, kC, kAhead, kBehind, 1)
          .obstacle,
      0);
}

TEST(KeepOffShift, ObstaclesBehindBeyondTheWindowOrClearOfTheOrbitDoNotShift) {
  for (const Eigen::Vector2d& o :
       {polar(kD, -135.0),                // 45° behind
        polar(kD, 30.0),                  // 120° ahead: beyond the look-ahead
        polar(kD + kC + 0.01, -45.0),     // outside the orbit by more than the clearance
        polar(kD - kC - 0.01, -45.0)}) {  // inside by more
    const auto s = keep_off_desired_distance(kOwn, kTarget, {o}, kD, kC, kAhead, kBehind, 1);
    EXPECT_EQ(s.obstacle, -1) << o.transpose();
    EXPECT_EQ(s.desired_distance_m, kD);
  }
}

TEST(KeepOffShift, AClockwiseOrbitLooksTheOtherWay) {
  // Camera on the right: the robot travels clockwise, so −45° is behind it and −135° ahead.
  EXPECT_EQ(
      keep_off_desired_distance(kOwn, kTarget, {polar(kD, -45.0)}, kD, kC, kAhead, kBehind, -1)
          .obstacle,
      -1);
  EXPECT_EQ(
      keep_off_desired_distance(kOwn, kTarget, {polar(kD, -135.0)}, kD, kC, kAhead, kBehind, -1)
          .obstacle,
      0);
}

TEST(KeepOffShift, TheFarthestPassWins) {
  const auto s = keep_off_desired_distance(
      kOwn, kTarget, {polar(kD - 0.2, -60.0), polar(kD + 0.4, -30.0)}, kD, kC, kAhead, kBehind, 1);
  EXPECT_EQ(s.obstacle, 1);
  EXPECT_NEAR(s.desired_distance_m, kD + 0.4 + kC, kTol);
}

TEST(KeepOffShift, AnObstacleOutsideTheOrbitIsPassedInsideWhenThatIsTheSmallerChange) {
  // 0.4 m outside the orbit: outside would be d̂ + 1.1, inside d̂ − 0.3 — within max_inside 0.5.
  const auto in = keep_off_desired_distance(kOwn, kTarget, {polar(kD + 0.4, -45.0)}, kD, kC, kAhead,
                                            kBehind, 1, 0.5);
  EXPECT_EQ(in.obstacle, 0);
  EXPECT_NEAR(in.desired_distance_m, kD + 0.4 - kC, kTol);
  // 0.1 m outside: inside would be d̂ − 0.6, beyond max_inside: outside, d̂ + 0.8.
  const auto out = keep_off_desired_distance(kOwn, kTarget, {polar(kD + 0.1, -45.0)}, kD, kC,
                                             kAhead, kBehind, 1, 0.5);
  EXPECT_NEAR(out.desired_distance_m, kD + 0.1 + kC, kTol);
  // On or inside the orbit: always outside; max_inside 0 (the default): never inside.
  EXPECT_NEAR(keep_off_desired_distance(kOwn, kTarget, {polar(kD - 0.1, -45.0)}, kD, kC, kAhead,
                                        kBehind, 1, 0.5)
                  .desired_distance_m,
              kD - 0.1 + kC, kTol);
  EXPECT_NEAR(
      keep_off_desired_distance(kOwn, kTarget, {polar(kD + 0.4, -45.0)}, kD, kC, kAhead, kBehind, 1)
          .desired_distance_m,
      kD + 0.4 + kC, kTol);
  // A robot already outside it (2.5 m out, passing it): outside it stays, d̂ + 1.1.
  EXPECT_NEAR(keep_off_desired_distance(polar(2.5, -90.0), kTarget, {polar(kD + 0.4, -45.0)}, kD,
                                        kC, kAhead, kBehind, 1, 0.5)
                  .desired_distance_m,
              kD + 0.4 + kC, kTol);
  EXPECT_THROW(keep_off_desired_distance(kOwn, kTarget, {}, kD, kC, kAhead, kBehind, 1, -0.1),
               InvalidArgument);
}

TEST(KeepOffShift, BadInputIsRefusedWithTheValues) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(keep_off_desired_distance(kOwn, kTarget, {Eigen::Vector2d(nan, 0.0)}, kD, kC, kAhead,
                                         kBehind, 1),
               InvalidArgument);
  EXPECT_THROW(keep_off_desired_distance(kOwn, kTarget, {}, kD, kC, kAhead, kBehind, 0),
               InvalidArgument);
  EXPECT_THROW(keep_off_desired_distance(kOwn, kTarget, {}, kD, -0.1, kAhead, kBehind, 1),
               InvalidArgument);
  try {
    keep_off_desired_distance(Eigen::Vector2d(nan, 0.0), kTarget, {}, kD, kC, kAhead, kBehind, 1);
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("keep_off_desired_distance: own (nan"), std::string::npos)
        << e.what();
  }
}

// ---- the path check: stop 0.6 m, ramp 0.25 m, max 0.5 m/s ----
constexpr double kStop = 0.6, kSlow = 0.25, kMax = 0.5;

TEST(PathLimit, StraightAheadRampsDownToAStopAtTheStopDistance) {
  const geometry::Pose2D own{0.0, 0.0, 0.0};
  // 1.0 m ahead: gap 0.4 ≥ 0.25 → full speed allowed (the paper's neighbours, ≥ 0.88 m, never
  // brake).
  EXPECT_NEAR(path_speed_limit(own, {{1.0, 0.0}}, kStop, kSlow, kMax).speed_limit_mps, kMax, kTol);
  // 0.7 m: gap 0.1 → 0.5 · 0.1 / 0.25 = 0.2 m/s.
  const auto l = path_speed_limit(own, {{0.7, 0.0}}, kStop, kSlow, kMax);
  EXPECT_EQ(l.obstacle, 0);
  EXPECT_NEAR(l.gap_m, 0.1, kTol);
  EXPECT_NEAR(l.speed_limit_mps, 0.2, kTol);
  // At and inside the stop distance: 0.
  EXPECT_EQ(path_speed_limit(own, {{0.6, 0.0}}, kStop, kSlow, kMax).speed_limit_mps, 0.0);
  EXPECT_EQ(path_speed_limit(own, {{0.3, 0.1}}, kStop, kSlow, kMax).speed_limit_mps, 0.0);
  // slow 0: a step at the stop distance.
  EXPECT_EQ(path_speed_limit(own, {{0.7, 0.0}}, kStop, 0.0, kMax).speed_limit_mps, kMax);
  EXPECT_EQ(path_speed_limit(own, {{0.6, 0.0}}, kStop, 0.0, kMax).speed_limit_mps, 0.0);
}

TEST(PathLimit, OffTheAxisThePathMeetsTheDiscLater) {
  // y = 0.36: the path enters the 0.6 m disc √(0.36 − 0.1296) = 0.48 m before x; at x = 0.6 the
  // gap is 0.12 → 0.5 · 0.12 / 0.25 = 0.24 m/s.
  const auto l = path_speed_limit({0.0, 0.0, 0.0}, {{0.6, -0.36}}, kStop, kSlow, kMax);
  EXPECT_NEAR(l.gap_m, 0.12, 1e-12);
  EXPECT_NEAR(l.speed_limit_mps, 0.24, 1e-12);
}

TEST(PathLimit, RobotsBehindOrBesideThePathDoNotLimit) {
  const geometry::Pose2D own{0.0, 0.0, 0.0};
  EXPECT_EQ(path_speed_limit(own, {{-0.3, 0.0}}, kStop, kSlow, kMax).obstacle,
            -1);  // behind, even close
  EXPECT_EQ(path_speed_limit(own, {{0.3, 0.61}}, kStop, kSlow, kMax).obstacle,
            -1);  // beside the path
  EXPECT_TRUE(std::isinf(path_speed_limit(own, {}, kStop, kSlow, kMax).speed_limit_mps));
}

TEST(PathLimit, TheHeadingSetsWhatIsAheadAndTheNearestLimits) {
  // Heading +y from (1, 1): (1, 1.7) is 0.7 m straight ahead, (1, 2.2) 1.2 m; (1.7, 1) is beside.
  const auto l = path_speed_limit({1.0, 1.0, kPi / 2}, {{1.0, 2.2}, {1.0, 1.7}, {1.7, 1.0}}, kStop,
                                  kSlow, kMax);
  EXPECT_EQ(l.obstacle, 1);
  EXPECT_NEAR(l.speed_limit_mps, 0.2, 1e-12);
}

TEST(PassRadius, TheRadiusGrowsAsALogSpiralToTheObstacle) {
  // From (0, −1.92), counter-clockwise: an obstacle 26.9° ahead on the orbit is reached at
  // 1.92·exp(tan 16.5°·0.4695) = 2.206 m; 60° ahead at 1.92·exp(0.2962·1.0472) = 2.618 m. The
  // obstacle's own radius does not matter, only its angle; behind (−10°) is no growth at all.
  const double hw = deg_to_rad(16.5);
  EXPECT_NEAR(pass_radius_m(kOwn, kTarget, polar(kD, -90.0 + 26.9), hw, 1, true),
              kD * std::exp(std::tan(hw) * deg_to_rad(26.9)), 1e-12);
  EXPECT_NEAR(pass_radius_m(kOwn, kTarget, polar(kD, -90.0 + 26.9), hw, 1, true), 2.206, 1e-3);
  EXPECT_NEAR(pass_radius_m(kOwn, kTarget, polar(3.0, -30.0), hw, 1, true), 2.618, 1e-3);
  // Inward: the same spiral the other way, 1.92/exp(0.2962·1.0472) = 1.408 m.
  EXPECT_NEAR(pass_radius_m(kOwn, kTarget, polar(3.0, -30.0), hw, 1, false), kD * kD / 2.618284,
              1e-3);
  EXPECT_NEAR(pass_radius_m(kOwn, kTarget, polar(kD, -100.0), hw, 1, true), kD, 1e-12);
  // Clockwise (camera on the right): "ahead" is the other way round.
  EXPECT_NEAR(pass_radius_m(kOwn, kTarget, polar(kD, -100.0), hw, -1, true),
              kD * std::exp(std::tan(hw) * deg_to_rad(10.0)), 1e-12);
  // The target elsewhere: angles and radii are about it.
  const Eigen::Vector2d t(5.0, -2.0);
  EXPECT_NEAR(pass_radius_m(kOwn + t, t, polar(kD, -30.0) + t, hw, 1, true), 2.618, 1e-3);
}

TEST(PassRadius, BadInputIsRefused) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double hw = deg_to_rad(16.5);
  EXPECT_THROW(pass_radius_m({nan, 0.0}, kTarget, polar(kD, 0.0), hw, 1, true), InvalidArgument);
  EXPECT_THROW(pass_radius_m(kOwn, kTarget, {0.0, nan}, hw, 1, true), InvalidArgument);
  EXPECT_THROW(pass_radius_m(kOwn, kTarget, polar(kD, 0.0), 0.0, 1, true), InvalidArgument);
  EXPECT_THROW(pass_radius_m(kOwn, kTarget, polar(kD, 0.0), kPi / 2, 1, true), InvalidArgument);
  try {
    pass_radius_m(kOwn, kTarget, polar(kD, 0.0), hw, 0, true);
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("direction = 0"), std::string::npos) << e.what();
  }
}

TEST(PathLimit, BadInputIsRefused) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(path_speed_limit({nan, 0.0, 0.0}, {}, kStop, kSlow, kMax), InvalidArgument);
  EXPECT_THROW(path_speed_limit({0.0, 0.0, 0.0}, {{nan, 1.0}}, kStop, kSlow, kMax),
               InvalidArgument);
  EXPECT_THROW(path_speed_limit({0.0, 0.0, 0.0}, {}, 0.0, kSlow, kMax), InvalidArgument);
  EXPECT_THROW(path_speed_limit({0.0, 0.0, 0.0}, {}, kStop, -1.0, kMax), InvalidArgument);
}

}  // namespace
}  // namespace encircle::orbit_controller
