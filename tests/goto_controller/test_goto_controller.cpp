// goto_controller core (seed 001 §5): the potential-field law with its unicycle inversion, the
// rotate-translate-rotate variant (§12), arrival hysteresis and bad input. Hand-worked values in
// the comments; closed-loop runs integrate the unicycle exactly (arcs) at 100 Hz.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"
#include "encircle/goto_controller/goto_controller.hpp"
#include "encircle/test/errors.hpp"

using namespace encircle;
using namespace encircle::goto_controller;

namespace {

constexpr double kTol = 1e-12;

struct Unicycle {
  double x = 0, y = 0, yaw = 0;
  /// Exact arc integration of (v, ω) for dt.
  void drive(double v, double w, double dt) {
    if (std::abs(w) < 1e-12) {
      x += v * dt * std::cos(yaw);
      y += v * dt * std::sin(yaw);
    } else {
      x += v / w * (std::sin(yaw + w * dt) - std::sin(yaw));
      y -= v / w * (std::cos(yaw + w * dt) - std::cos(yaw));
    }
    yaw = wrap_angle(yaw + w * dt);
  }
};

GotoOptions gains(double k_theta) {
  GotoOptions o;
  o.heading_gain_per_s = k_theta;
  return o;
}

}  // namespace

// Facing the goal 1 m ahead (r > slow radius): full speed k = 0.3 m/s, no turn.
TEST(GotoLaw, FacingTheGoalDrivesStraightAtK) {
  GotoController c(GotoOptions{});
  c.set_goal({1.0, 0.0, std::nullopt});
  const auto cmd = c.step(0.0, 0.0, 0.0);
  EXPECT_EQ(cmd.state, GotoState::kDriving);
  EXPECT_NEAR(cmd.v_mps, 0.3, kTol);
  EXPECT_NEAR(cmd.omega_rad_s, 0.0, kTol);
  EXPECT_NEAR(cmd.distance_m, 1.0, kTol);
}

// Heading π/4 with the goal 1 m along +x: e = −π/4, v = 0.3·cos(π/4) = 0.212132 m/s,
// ω = (v/r)·sin e + k_θ·e = 0.212132·(−0.707107) + 1·(−0.785398) = −0.15 − 0.785398 = −0.935398.
TEST(GotoLaw, HandWorkedInversionPlusHeadingFeedback) {
  GotoController c(gains(1.0));
  c.set_goal({1.0, 0.0, std::nullopt});
  const auto cmd = c.step(0.0, 0.0, kPi / 4);
  EXPECT_NEAR(cmd.heading_error_rad, -kPi / 4, kTol);
  EXPECT_NEAR(cmd.v_mps, 0.3 * std::sqrt(0.5), kTol);
  EXPECT_NEAR(cmd.omega_rad_s, -0.15 - kPi / 4, 1e-12);
}

// Facing away (e = −2π/3): the projection of u onto the heading is negative, so v = 0 and the
// robot turns in place; k_θ·e = −4.19 rad/s is clamped to −max_omega = −1.5.
TEST(GotoLaw, FacingAwayTurnsInPlaceAtTheLimit) {
  GotoController c(GotoOptions{});
  c.set_goal({1.0, 0.0, std::nullopt});
  const auto cmd = c.step(0.0, 0.0, 2 * kPi / 3);
  EXPECT_EQ(cmd.state, GotoState::kTurning);
  EXPECT_EQ(cmd.v_mps, 0.0);
  EXPECT_NEAR(cmd.omega_rad_s, -1.5, kTol);
}

// Inside the slow radius (0.25 m) the speed falls linearly: r = 0.1 m → v = 0.3·0.1/0.25 = 0.12.
TEST(GotoLaw, BrakesLinearlyInsideTheSlowRadius) {
  GotoController c(GotoOptions{});
  c.set_goal({0.1, 0.0, std::nullopt});
  EXPECT_NEAR(c.step(0.0, 0.0, 0.0).v_mps, 0.12, kTol);
}

// The derivation's claim: with the feed-forward β̇ = (v/r) sin e the heading error obeys
// ė = −k_θ e, so from e0 = 0.4 rad with k_θ = 1 it is 0.4·e^{−1} = 0.14715 after 1 s (the goal
// 5 m away keeps r large and ω = 0.024 + 0.4 unsaturated). 1 ms steps: first-order error ~1e-3.
TEST(GotoLaw, HeadingErrorDecaysExponentiallyAtTheGain) {
  GotoController c(gains(1.0));
  c.set_goal({5.0, 0.0, std::nullopt});
  Unicycle u;
  u.yaw = -0.4;
  for (int i = 0; i < 1000; ++i) {
    const auto cmd = c.step(u.x, u.y, u.yaw);
    u.drive(cmd.v_mps, cmd.omega_rad_s, 0.001);
  }
  const double e = angle_diff(std::atan2(-u.y, 5.0 - u.x), u.yaw);
  EXPECT_NEAR(e, 0.4 * std::exp(-1.0), 0.002);
}

// Closed loop from 200 random starts (up to 3 m away, any heading) with a goal yaw: every run
// ends arrived within the stop radius and the yaw tolerance, within 30 s.
TEST(GotoLaw, ReachesEveryGoalAndItsYaw) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-3.0, 3.0), ang(-kPi, kPi);
  for (GotoLaw law : {GotoLaw::kPotentialField, GotoLaw::kRotateTranslateRotate}) {
    for (int trial = 0; trial < 100; ++trial) {
      GotoOptions o;
      o.law = law;
      GotoController c(o);
      const double goal_yaw = ang(rng);
      c.set_goal({pos(rng), pos(rng), goal_yaw});
      Unicycle u{pos(rng), pos(rng), ang(rng)};
      GotoCommand cmd;
      for (int i = 0; i < 3000 && cmd.state != GotoState::kArrived; ++i) {
        cmd = c.step(u.x, u.y, u.yaw);
        u.drive(cmd.v_mps, cmd.omega_rad_s, 0.01);
      }
      ASSERT_EQ(cmd.state, GotoState::kArrived) << to_string(law) << " trial " << trial;
      EXPECT_LE(std::hypot(c.goal()->x_m - u.x, c.goal()->y_m - u.y), o.resume_radius_m);
      EXPECT_LE(std::abs(angle_diff(goal_yaw, u.yaw)), o.yaw_tolerance_rad);
    }
  }
}

// reverse_when_behind: heading π − 0.3 with the goal 1 m along +x (e = −(π − 0.3), behind).
// Reversed heading θ + π = −0.3 → e_r = 0.3, v = −0.3·cos 0.3 = −0.286601 m/s,
// ω = (0.286601/1)·sin 0.3 + 2·0.3 = 0.084695 + 0.6 = 0.684695 rad/s. Without the option the same
// pose turns in place (v = 0).
TEST(GotoLaw, ReverseWhenBehindHandWorked) {
  GotoOptions o;
  o.reverse_when_behind = true;
  GotoController c(o);
  c.set_goal({1.0, 0.0, std::nullopt});
  const auto cmd = c.step(0.0, 0.0, kPi - 0.3);
  EXPECT_TRUE(cmd.reverse);
  EXPECT_EQ(cmd.state, GotoState::kDriving);
  EXPECT_NEAR(cmd.heading_error_rad, 0.3, kTol);
  EXPECT_NEAR(cmd.v_mps, -0.3 * std::cos(0.3), kTol);
  EXPECT_NEAR(cmd.omega_rad_s, 0.3 * std::cos(0.3) * std::sin(0.3) + 0.6, kTol);
  GotoController forward(GotoOptions{});
  forward.set_goal({1.0, 0.0, std::nullopt});
  const auto f = forward.step(0.0, 0.0, kPi - 0.3);
  EXPECT_FALSE(f.reverse);
  EXPECT_EQ(f.v_mps, 0.0);
}

// A preferred drive heading decides the direction instead of the current heading: the goal 1 m
// along +x, the base facing +x (forwards would need no turn), but the goal prefers heading π
// (a pan-mounted rig looking back along −x): the base reverses, so its heading stays within π/2
// of π. Preferring 0 drives forwards. A non-finite preference is bad input.
TEST(GotoLaw, PreferredDriveHeadingChoosesTheDirection) {
  GotoOptions o;
  o.reverse_when_behind = true;
  GotoController c(o);
  c.set_goal({1.0, 0.0, std::nullopt, kPi});
  const auto back = c.step(0.0, 0.0, 0.0);
  EXPECT_TRUE(back.reverse);
  EXPECT_EQ(back.state, GotoState::kTurning);  // e_r = π: turn in place first
  GotoController f(o);
  f.set_goal({1.0, 0.0, std::nullopt, 0.1});
  const auto fwd = f.step(0.0, 0.0, 0.0);
  EXPECT_FALSE(fwd.reverse);
  EXPECT_NEAR(fwd.v_mps, 0.3, kTol);
  GotoController bad(o);
  bad.set_goal({1.0, 0.0, std::nullopt, std::nan("")});
  EXPECT_EQ(bad.step(0.0, 0.0, 0.0).state, GotoState::kBadInput);
}

// Closed loop: from 200 random starts with the goal behind, reversing reaches every goal (and its
// yaw) turning at most a quarter turn plus the heading corrections on the way (< π/2 + 0.2 of
// net heading change before the final alignment), where driving forwards turns up to a half
// turn. The direction is chosen once: v never changes sign during an approach.
TEST(GotoLaw, ReverseWhenBehindReachesEveryGoalWithAtMostAQuarterTurn) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> pos(-3.0, 3.0), ang(-kPi, kPi);
  int reversed = 0;
  for (GotoLaw law : {GotoLaw::kPotentialField, GotoLaw::kRotateTranslateRotate}) {
    for (int trial = 0; trial < 100; ++trial) {
      GotoOptions o;
      o.law = law;
      o.reverse_when_behind = true;
      GotoController c(o);
      const double goal_yaw = ang(rng);
      c.set_goal({pos(rng), pos(rng), goal_yaw});
      Unicycle u{pos(rng), pos(rng), ang(rng)};
      const double yaw0 = u.yaw;
      double turned = 0.0;
      int sign = 0;
      GotoCommand cmd;
      for (int i = 0; i < 3000 && cmd.state != GotoState::kArrived; ++i) {
        cmd = c.step(u.x, u.y, u.yaw);
        if (cmd.state == GotoState::kTurning || cmd.state == GotoState::kDriving) {
          turned = std::max(turned, std::abs(angle_diff(u.yaw, yaw0)));
        }
        if (cmd.v_mps != 0.0) {
          const int s = cmd.v_mps > 0.0 ? 1 : -1;
          if (sign == 0) sign = s;
          ASSERT_EQ(s, sign) << to_string(law) << " trial " << trial << " step " << i;
        }
        u.drive(cmd.v_mps, cmd.omega_rad_s, 0.01);
      }
      ASSERT_EQ(cmd.state, GotoState::kArrived) << to_string(law) << " trial " << trial;
      EXPECT_LE(std::hypot(c.goal()->x_m - u.x, c.goal()->y_m - u.y), o.resume_radius_m);
      EXPECT_LE(std::abs(angle_diff(goal_yaw, u.yaw)), o.yaw_tolerance_rad);
      EXPECT_LT(turned, kPi / 2 + 0.2) << to_string(law) << " trial " << trial;
      reversed += sign < 0 ? 1 : 0;
    }
  }
  EXPECT_GT(reversed, 50);  // about half the random starts have the goal behind
}

// Rotate-translate-rotate drives the straight segment: from (0, 0) facing +y to (2, 0), it turns
// in place until |e| ≤ 0.05 rad, then drives with e decaying at k_θ = 1/s, so the lateral
// excursion is at most ∫ v·e dt ≤ v·e0/k_θ = 0.3·0.05/1 = 1.5 cm. The potential-field law, which
// drives while it turns, swings out further (> 5 cm).
TEST(GotoLaw, RotateTranslateRotateKeepsToTheLine) {
  auto max_lateral = [](GotoLaw law) {
    GotoOptions o;
    o.law = law;
    o.heading_gain_per_s = 1.0;
    GotoController c(o);
    c.set_goal({2.0, 0.0, kPi / 2});
    Unicycle u{0.0, 0.0, kPi / 2};
    double lateral = 0.0;
    for (int i = 0; i < 4000; ++i) {
      const auto cmd = c.step(u.x, u.y, u.yaw);
      if (cmd.state == GotoState::kArrived) break;
      u.drive(cmd.v_mps, cmd.omega_rad_s, 0.01);
      lateral = std::max(lateral, std::abs(u.y));
    }
    return lateral;
  };
  EXPECT_LT(max_lateral(GotoLaw::kRotateTranslateRotate), 0.015);
  EXPECT_GT(max_lateral(GotoLaw::kPotentialField), 0.05);
}

// Arrival is latched: pushed 2 cm off the goal (< resume 3 cm) the robot stays put; 4 cm away it
// drives again.
TEST(GotoLaw, ArrivalHysteresis) {
  GotoController c(GotoOptions{});
  c.set_goal({1.0, 1.0, std::nullopt});
  EXPECT_EQ(c.step(1.005, 1.0, 0.0).state, GotoState::kArrived);
  const auto held = c.step(1.02, 1.0, 0.0);
  EXPECT_EQ(held.state, GotoState::kArrived);
  EXPECT_EQ(held.v_mps, 0.0);
  EXPECT_EQ(held.omega_rad_s, 0.0);
  EXPECT_NE(c.step(1.04, 1.0, kPi).state, GotoState::kArrived);
}

// Re-sending the same goal (or one within the stop radius) does not restart an arrived robot;
// a goal moved further does.
TEST(GotoLaw, RepublishedGoalKeepsTheArrival) {
  GotoController c(GotoOptions{});
  c.set_goal({1.0, 0.0, std::nullopt});
  ASSERT_EQ(c.step(1.009, 0.0, 0.0).state, GotoState::kArrived);
  c.set_goal({1.0, 0.0, std::nullopt});
  EXPECT_EQ(c.step(1.02, 0.0, 0.0).state, GotoState::kArrived);
  c.set_goal({1.5, 0.0, std::nullopt});
  EXPECT_EQ(c.step(1.02, 0.0, 0.0).state, GotoState::kDriving);
}

// At the position with a goal yaw π/2 while facing 0: turn in place, ω = clamp(2·π/2) = 1.5.
TEST(GotoLaw, AlignsToTheGoalYawInPlace) {
  GotoController c(GotoOptions{});
  c.set_goal({0.0, 0.0, kPi / 2});
  const auto cmd = c.step(0.0, 0.0, 0.0);
  EXPECT_EQ(cmd.state, GotoState::kAligning);
  EXPECT_EQ(cmd.v_mps, 0.0);
  EXPECT_NEAR(cmd.omega_rad_s, 1.5, kTol);
  EXPECT_EQ(c.step(0.0, 0.0, kPi / 2 - 0.005).state, GotoState::kArrived);
}

TEST(GotoLaw, NoGoalAndBadInputStandStill) {
  GotoController c(GotoOptions{});
  auto cmd = c.step(0.0, 0.0, 0.0);
  EXPECT_EQ(cmd.state, GotoState::kNoGoal);
  EXPECT_EQ(cmd.v_mps, 0.0);
  c.set_goal({1.0, 0.0, std::nullopt});
  cmd = c.step(std::nan(""), 0.0, 0.0);
  EXPECT_EQ(cmd.state, GotoState::kBadInput);
  EXPECT_EQ(cmd.detail, "pose not finite");
  EXPECT_EQ(cmd.v_mps, 0.0);
  EXPECT_EQ(cmd.omega_rad_s, 0.0);
  c.set_goal({1.0, std::numeric_limits<double>::infinity(), std::nullopt});
  cmd = c.step(0.0, 0.0, 0.0);
  EXPECT_EQ(cmd.state, GotoState::kBadInput);
  EXPECT_EQ(cmd.detail, "goal not finite");
  EXPECT_EQ(cmd.omega_rad_s, 0.0);
  c.set_goal({1.0, 0.0, std::nan("")});
  EXPECT_EQ(c.step(0.0, 0.0, 0.0).state, GotoState::kBadInput);
}

TEST(GotoOptions, ValidateNamesTheField) {
  GotoOptions o;
  o.resume_radius_m = o.stop_radius_m;
  o.max_omega_rad_s = 0.0;
  const std::string e = test::error_of([&] { o.validate(); });
  EXPECT_NE(e.find("goto_controller.resume_radius_m: must be > stop_radius_m"), std::string::npos)
      << e;
  EXPECT_NE(e.find("goto_controller.max_omega_rad_s = 0: must be > 0"), std::string::npos) << e;
  EXPECT_THROW(GotoController{o}, InvalidArgument);
}
