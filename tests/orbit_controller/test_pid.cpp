// Pid: terms, anti-windup, filtered derivative, time handling (Δt ≤ 0, gaps), angular wrapping.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"
#include "encircle/orbit_controller/pid.hpp"

namespace encircle::orbit_controller {
namespace {

constexpr double kTol = 1e-12;

TEST(Pid, FirstCallIsProportionalOnlyAndFlagsTheReset) {
  // kp = 2, ki = 1, kd = 1; e = 0.5: no previous error and no Δt yet → u = 2·0.5 = 1.
  Pid pid({.kp = 2.0, .ki = 1.0, .kd = 1.0});
  const PidOutput o = pid.update(0.5, 0.1);
  EXPECT_TRUE(o.reset);
  EXPECT_NEAR(o.output, 1.0, kTol);
  EXPECT_NEAR(o.i, 0.0, kTol);
  EXPECT_NEAR(o.d, 0.0, kTol);
}

TEST(Pid, IntegralAccumulatesErrorTimesDt) {
  // ki = 1, e = 1 constant, Δt = 0.1: the first call does not integrate, the next nine add 0.1 each.
  Pid pid({.ki = 1.0});
  PidOutput o;
  for (int i = 0; i < 10; ++i) o = pid.update(1.0, 0.1);
  EXPECT_NEAR(o.i, 0.9, 1e-12);
  EXPECT_NEAR(o.output, 0.9, 1e-12);
}

TEST(Pid, IntegralIsClampedToItsLimit) {
  // ki = 1, e = 1 for 2 s would give 2; integral_limit = 0.5.
  Pid pid({.ki = 1.0, .integral_limit = 0.5});
  PidOutput o;
  for (int i = 0; i < 21; ++i) o = pid.update(1.0, 0.1);
  EXPECT_NEAR(o.i, 0.5, kTol);
}

TEST(Pid, IntegralFreezesWhileSaturatedInTheErrorsDirection) {
  // kp = 2, e = 1 → P = 2 > output_limit = 1: integrating would only wind up; I stays 0. When the
  // error reverses (e = −0.1: u = −0.2 + I, inside the limit) integration resumes: I = −0.01.
  Pid pid({.kp = 2.0, .ki = 1.0, .output_limit = 1.0});
  PidOutput o;
  for (int i = 0; i < 20; ++i) o = pid.update(1.0, 0.1);
  EXPECT_TRUE(o.saturated);
  EXPECT_NEAR(o.output, 1.0, kTol);
  EXPECT_NEAR(o.i, 0.0, kTol);
  o = pid.update(-0.1, 0.1);
  EXPECT_NEAR(o.i, -0.01, kTol);
}

TEST(Pid, DerivativeIsTheDifferenceQuotientWithoutFilter) {
  // kd = 1: e 0 → 0.1 in 0.1 s → de/dt = 1.
  Pid pid({.kd = 1.0});
  pid.update(0.0, 0.1);
  EXPECT_NEAR(pid.update(0.1, 0.1).d, 1.0, 1e-12);
}

TEST(Pid, DerivativeFilterIsFirstOrderInTime) {
  // τ_d = 0.1 s, Δt = 0.1 s: β = 1 − e^−1; one step of raw derivative 1 gives D = 0.632...
  Pid pid({.kd = 1.0, .derivative_time_constant_s = 0.1});
  pid.update(0.0, 0.1);
  EXPECT_NEAR(pid.update(0.1, 0.1).d, 1.0 - std::exp(-1.0), 1e-12);
}

TEST(Pid, NonPositiveDtIntegratesAndDifferentiatesNothing) {
  // After I = 0.1 (two calls with e = 1, Δt = 0.1) and D = kd·(1 − 0)/0.1... a repeated stamp
  // (Δt = 0) and a negative Δt leave I and D as they were.
  Pid pid({.ki = 1.0, .kd = 0.5});
  pid.update(0.0, 0.1);
  const PidOutput a = pid.update(1.0, 0.1);  // I = 0.1, D = 0.5·10 = 5
  EXPECT_NEAR(a.i, 0.1, kTol);
  EXPECT_NEAR(a.d, 5.0, 1e-12);
  const PidOutput b = pid.update(3.0, 0.0);
  EXPECT_NEAR(b.i, 0.1, kTol);
  EXPECT_NEAR(b.d, 5.0, 1e-12);
  EXPECT_FALSE(b.reset);
  const PidOutput c = pid.update(3.0, -0.2);
  EXPECT_NEAR(c.i, 0.1, kTol);
}

TEST(Pid, GapLongerThanMaxDtResets) {
  // max_dt_s = 0.5: a 2 s gap forgets the integral (0.1) and the derivative: P only.
  Pid pid({.kp = 1.0, .ki = 1.0, .kd = 1.0, .max_dt_s = 0.5});
  pid.update(1.0, 0.1);
  pid.update(1.0, 0.1);
  const PidOutput o = pid.update(0.2, 2.0);
  EXPECT_TRUE(o.reset);
  EXPECT_NEAR(o.i, 0.0, kTol);
  EXPECT_NEAR(o.d, 0.0, kTol);
  EXPECT_NEAR(o.output, 0.2, kTol);
}

TEST(Pid, AngularErrorDifferenceIsWrapped) {
  // Error 3.1 rad → −3.1 rad (through ±π) in 0.1 s is a change of 2π − 6.2 ≈ 0.0832 rad, not −6.2:
  // D = 0.0832/0.1 = 0.832 with kd = 1.
  Pid pid({.kd = 1.0, .angular = true});
  pid.update(3.1, 0.1);
  EXPECT_NEAR(pid.update(-3.1, 0.1).d, (2.0 * kPi - 6.2) / 0.1, 1e-9);
  Pid linear({.kd = 1.0});
  linear.update(3.1, 0.1);
  EXPECT_NEAR(linear.update(-3.1, 0.1).d, -62.0, 1e-9);
}

TEST(Pid, RejectsNonFiniteInputAndBadGains) {
  Pid pid({.kp = 1.0});
  EXPECT_THROW(pid.update(std::numeric_limits<double>::quiet_NaN(), 0.1), InvalidArgument);
  EXPECT_THROW(pid.update(0.1, std::numeric_limits<double>::infinity()), InvalidArgument);
  try {
    Pid bad({.kp = -1.0}, "orbit_controller.yaw_pid");
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("orbit_controller.yaw_pid.kp = -1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace encircle::orbit_controller
