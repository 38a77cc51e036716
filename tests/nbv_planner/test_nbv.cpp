// The NBV step (seed 001 §10): the gradient of the fused trace against numeric differentiation,
// descent, the constraints (range, walls, obstacles, field of view) and the two kinds of motion
// the seed expects — closer, and around. The rig model here is a test fixture, not the stereo
// model: a smooth covariance field elongated along the ray and growing with range (what matters
// to the planner's algebra).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdio>
#include <random>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"
#include "encircle/nbv/nbv.hpp"
#include "encircle/nbv/realise.hpp"
#include "encircle/test/errors.hpp"

using namespace encircle;
using namespace encircle::nbv;

namespace {

/// Σ(q) = 1e-6·(|q|² I + 20 q qᵀ)·|q|²/1 m⁴: lateral σ ∝ r², depth σ ≈ 4.6× larger, along the ray.
Eigen::Matrix3d fixture_sigma(const Eigen::Vector3d& q) {
  const double r2 = q.squaredNorm();
  return 1e-6 * (r2 * Eigen::Matrix3d::Identity() + 20.0 * q * q.transpose()) * r2;
}

RigModel fixture_model(double half_fov = 0.45) {
  RigModel m;
  m.covariance = [](const PlannedTarget&,
                    const Eigen::Vector3d& q) -> std::optional<ViewCovariance> {
    if (q.z() <= 0.05) return std::nullopt;
    ViewCovariance v;
    v.sigma = fixture_sigma(q);
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d dq = Eigen::Vector3d::Zero();
      dq(k) = h;
      v.d_sigma_dq[static_cast<std::size_t>(k)] =
          (fixture_sigma(q + dq) - fixture_sigma(q - dq)) / (2 * h);
    }
    return v;
  };
  m.in_view = [half_fov](const Eigen::Vector3d& q) {
    return q.z() > 0.05 && std::abs(q.x() / q.z()) < std::tan(half_fov) &&
           std::abs(q.y() / q.z()) < 0.35;
  };
  return m;
}

/// The fixture's rig pose after a relative motion ξ (t in the rig frame, φ about the vertical).
Eigen::Isometry3d moved(const Eigen::Isometry3d& T, const Eigen::Vector3d& t, double phi) {
  Eigen::Isometry3d out = T;
  out.translation() = T.translation() + T.linear() * t;
  out.linear() = T.linear() * Eigen::AngleAxisd(phi, Eigen::Vector3d(0, -1, 0)).toRotationMatrix();
  return out;
}

PlannedTarget fused_once(const std::string& id, const Eigen::Vector3d& x,
                         const Eigen::Isometry3d& T) {
  const Eigen::Matrix3d R = T.linear();
  return {id, x, R * fixture_sigma(R.transpose() * (x - T.translation())) * R.transpose(), 0};
}

/// Fuses the model's covariance of a view into each target (what one observation does).
void fuse_view(std::vector<PlannedTarget>& targets, const Eigen::Isometry3d& T) {
  for (auto& t : targets) {
    const Eigen::Matrix3d R = T.linear();
    const Eigen::Matrix3d S =
        R * fixture_sigma(R.transpose() * (t.x_world - T.translation())) * R.transpose();
    t.P_world = (t.P_world.inverse() + S.inverse()).inverse();
    t.P_world = 0.5 * (t.P_world + t.P_world.transpose()).eval();
  }
}

}  // namespace

// Stage 1 and the chain to the relative motion: ∂U/∂t and ∂U/∂φ against central differences of
// U(T·ξ), over 300 random poses with 1-3 targets and random priors. Relative error < 1e-4.
TEST(NbvGradient, MatchesNumericDifferentiation) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0), depth(1.0, 4.0), yaw(-kPi, kPi);
  const RigModel model = fixture_model(0.7);
  int checked = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::Isometry3d T = level_rig_pose({u(rng), u(rng), 0.5 + 0.3 * u(rng)}, yaw(rng));
    std::vector<PlannedTarget> targets;
    const int n = 1 + trial % 3;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d q(0.4 * u(rng), 0.2 * u(rng), depth(rng));
      const Eigen::Vector3d x = T * q;
      // a prior from another view: the fixture's covariance seen from elsewhere, scaled
      const Eigen::Isometry3d other = level_rig_pose(
          x - 2.0 * Eigen::Vector3d(std::cos(u(rng) * 3), std::sin(u(rng) * 3), 0), 0);
      const Eigen::Vector3d axis = (x - other.translation()).normalized();
      const Eigen::Matrix3d P =
          1e-5 * (Eigen::Matrix3d::Identity() + (5.0 + 5.0 * u(rng)) * axis * axis.transpose());
      targets.push_back({"t" + std::to_string(i), x, P, 0});
    }
    const auto g = objective_gradient(targets, T, model);
    ASSERT_TRUE(g);
    const double h = 1e-5;
    Eigen::Vector4d numeric;
    for (int k = 0; k < 4; ++k) {
      Eigen::Vector3d dt = Eigen::Vector3d::Zero();
      double dphi = 0.0;
      if (k < 3)
        dt(k) = h;
      else
        dphi = h;
      const double up = *objective(targets, moved(T, dt, dphi), model);
      const double down = *objective(targets, moved(T, -dt, -dphi), model);
      numeric(k) = (up - down) / (2 * h);
    }
    const Eigen::Vector4d analytic(g->d_translation.x(), g->d_translation.y(), g->d_translation.z(),
                                   g->d_yaw);
    EXPECT_LT((analytic - numeric).norm(), 1e-4 * numeric.norm() + 1e-14)
        << "trial " << trial << "\nanalytic " << analytic.transpose() << "\nnumeric  "
        << numeric.transpose();
    EXPECT_NEAR(g->value_m2, *objective(targets, T, model), 1e-18);
    ++checked;
  }
  EXPECT_EQ(checked, 300);
}

// With an uninformative prior (P = 1 m²·I) the fused trace is the new view's own trace, which
// shrinks with range: the gradient drives the rig toward the target (∂U/∂t_z < 0), and the step
// goes straight ahead, a full step_m, with U decreasing.
TEST(NbvStep, FirstMotionIsTowardTheTarget) {
  const Eigen::Isometry3d T = level_rig_pose({0, 0, 0.5}, 0.0);
  std::vector<PlannedTarget> targets{{"a", {3.0, 0.0, 0.5}, Eigen::Matrix3d::Identity()}};
  NbvOptions o;
  const auto s = next_best_view(targets, T, fixture_model(), o);
  EXPECT_LT(s.gradient.d_translation.z(), 0.0);
  EXPECT_FALSE(s.converged);
  EXPECT_NEAR(s.step_fraction, 1.0, 0.0);
  EXPECT_NEAR(s.next_view.translation().x(), 0.25, 1e-6);
  EXPECT_NEAR(s.next_view.translation().y(), 0.0, 1e-6);
  EXPECT_LT(s.objective_after_m2, s.objective_before_m2);
}

// Seed 001 §10: "the robot should move closer to the targets ... Secondly, the robot should move
// around the targets". 25 iterations from 3 m, fusing each view: the rig closes to min_range_m
// and swings round the target by more than 45° (bearing from the target), U falls every step,
// the target stays in view, the range constraint holds.
TEST(NbvStep, MovesCloserThenAround) {
  Eigen::Isometry3d T = level_rig_pose({0.0, 0.05, 0.5}, 0.0);
  const Eigen::Vector3d x(3.0, 0.0, 0.5);
  std::vector<PlannedTarget> targets{fused_once("a", x, T)};
  NbvOptions o;
  o.min_range_m = 1.0;
  const RigModel model = fixture_model();
  const double start_bearing = std::atan2(T.translation().y() - x.y(), T.translation().x() - x.x());
  double previous = *objective(targets, T, model);
  for (int it = 0; it < 25; ++it) {
    const auto s = next_best_view(targets, T, model, o);
    ASSERT_TRUE(constraint_violation(targets, s.next_view, model, o).empty()) << it;
    EXPECT_LE(s.objective_after_m2, previous + 1e-18) << it;
    T = s.next_view;
    fuse_view(targets, T);
    previous = *objective(targets, T, model);
  }
  const Eigen::Vector3d c = T.translation();
  EXPECT_NEAR((c - x).norm(), 1.0, 0.05);
  const double swung =
      std::abs(angle_diff(std::atan2(c.y() - x.y(), c.x() - x.x()), start_bearing));
  EXPECT_GT(swung, deg_to_rad(45.0)) << "swung " << rad_to_deg(swung) << " deg";
}

// Three targets: every view keeps all three in view (the field-of-view projection), and the summed
// trace falls by at least 10× over 20 iterations.
TEST(NbvStep, SeveralTargetsStayInView) {
  Eigen::Isometry3d T = level_rig_pose({0.0, 0.0, 0.5}, 0.0);
  std::vector<PlannedTarget> targets;
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(3.0, 0.5, 0.4), Eigen::Vector3d(3.3, -0.4, 0.6),
                                   Eigen::Vector3d(2.8, 0.0, 0.5)}) {
    targets.push_back(fused_once("t" + std::to_string(targets.size()), x, T));
  }
  NbvOptions o;
  const RigModel model = fixture_model();
  const double u0 = *objective(targets, T, model);
  for (int it = 0; it < 20; ++it) {
    const auto s = next_best_view(targets, T, model, o);
    EXPECT_EQ(constraint_violation(targets, s.next_view, model, o), "") << it;
    T = s.next_view;
    fuse_view(targets, T);
  }
  EXPECT_LT(*objective(targets, T, model), u0 / 10);
}

// A wide symmetric group (the realistic run's: targets 1.8 m apart across) bounds the range by
// the field of view, not by min range: the plain descent points straight at the group and the
// line search halves its steps into millimetres at the field-of-view limit — a base parks there
// and takes the same view again and again. With min_step_m every step the planner returns moves
// the rig at least that far (or the view is kept as converged), and slide_when_blocked moves it
// across the line of sight instead: it leaves the axis of symmetry and ends lower in U.
TEST(NbvStep, BlockedByTheFieldOfViewItSlidesAcrossInsteadOfParking) {
  const RigModel model = fixture_model(0.45);
  const auto run = [&](const NbvOptions& o, double& min_step, Eigen::Isometry3d& T) {
    T = level_rig_pose({0.0, 0.0, 0.5}, 0.0);
    std::vector<PlannedTarget> targets;
    for (const Eigen::Vector3d& x :
         {Eigen::Vector3d(3.0, 0.9, 0.5), Eigen::Vector3d(3.2, -0.9, 0.6),
          Eigen::Vector3d(2.9, 0.05, 0.4)}) {
      targets.push_back(fused_once("t" + std::to_string(targets.size()), x, T));
    }
    min_step = 1e9;
    for (int it = 0; it < 30; ++it) {
      const auto s = next_best_view(targets, T, model, o);
      EXPECT_EQ(constraint_violation(targets, s.next_view, model, o), "") << it;
      if (!s.converged) {
        min_step = std::min(min_step, (s.next_view.translation() - T.translation()).norm() +
                                          std::abs(angle_diff(look_yaw(s.next_view), look_yaw(T))) *
                                              o.yaw_length_m);
      }
      T = s.next_view;
      fuse_view(targets, T);
    }
    return *objective(targets, T, model);
  };
  NbvOptions plain;
  plain.step_m = 0.3;
  double plain_min = 0.0, fixed_min = 0.0;
  Eigen::Isometry3d plain_T, fixed_T;
  const double u_plain = run(plain, plain_min, plain_T);
  EXPECT_LT(plain_min, 0.01) << "the plain descent parks in steps below 1 cm";
  EXPECT_LT(std::abs(plain_T.translation().y()), 0.05);
  NbvOptions fixed = plain;
  fixed.min_step_m = 0.05;
  fixed.slide_when_blocked = true;
  const double u_fixed = run(fixed, fixed_min, fixed_T);
  EXPECT_GE(fixed_min, 0.05 - 1e-9);
  EXPECT_GT(std::abs(fixed_T.translation().y()), 0.2) << fixed_T.translation().transpose();
  EXPECT_LT(u_fixed, u_plain);
  std::printf(
      "blocked by the FOV: plain ends at (%.2f, %.2f), min step %.4f m, U %.3g; sliding "
      "ends at (%.2f, %.2f), min step %.3f m, U %.3g\n",
      plain_T.translation().x(), plain_T.translation().y(), plain_min, u_plain,
      fixed_T.translation().x(), fixed_T.translation().y(), fixed_min, u_fixed);
  NbvOptions bad = plain;
  bad.min_step_m = 0.5;
  EXPECT_NE(test::error_of([&] { bad.validate(); }).find("nbv.min_step_m"), std::string::npos);
}

// Walls and obstacles: a rig driven toward a wall stops at wall margin + body radius, and one
// whose step would enter an obstacle is pushed out to its edge.
TEST(NbvConstraints, ProjectionKeepsOutOfWallsAndObstacles) {
  NbvOptions o;
  o.room_min_m = {-1.0, -1.0};
  o.room_max_m = {1.0, 1.0};
  o.body_radius_m = 0.2;
  o.wall_margin_m = 0.05;
  o.obstacles = {{0.0, 0.0, 0.1}};
  const RigModel model = fixture_model(1.2);
  std::vector<PlannedTarget> none;
  auto T = project_to_constraints(none, {2.0, 0.3, 0.5}, 0.0, model, o);
  EXPECT_NEAR(T.translation().x(), 0.75, 1e-12);
  EXPECT_NEAR(T.translation().y(), 0.3, 1e-12);
  T = project_to_constraints(none, {0.1, 0.0, 0.5}, 0.0, model, o);
  EXPECT_NEAR(T.translation().x(), 0.35, 1e-6);
  EXPECT_EQ(constraint_violation(none, T, model, o), "");
  EXPECT_EQ(constraint_violation(none, level_rig_pose({0.9, 0, 0.5}, 0), model, o),
            "too close to a wall");
  EXPECT_EQ(constraint_violation(none, level_rig_pose({0.2, 0, 0.5}, 0), model, o),
            "too close to obstacle 0");
}

// The field-of-view projection: a yaw that loses a target is turned toward the centring yaw just
// far enough; min range pushes the rig out horizontally; a target behind is reported.
TEST(NbvConstraints, FieldOfViewAndRange) {
  NbvOptions o;
  const RigModel model = fixture_model(0.45);
  std::vector<PlannedTarget> targets{{"a", {2.0, 0.0, 0.5}, Eigen::Matrix3d::Identity()}};
  EXPECT_NEAR(centring_yaw(targets, {0, 0, 0.5}), 0.0, 1e-12);
  const auto T = project_to_constraints(targets, {0, 0, 0.5}, 0.8, model, o);
  const double yaw = look_yaw(T);
  EXPECT_LT(yaw, 0.45 + 1e-6);
  EXPECT_GT(yaw, 0.45 - 1e-4);  // as close to 0.8 as the FOV allows
  EXPECT_EQ(constraint_violation(targets, T, model, o), "");
  const auto near = project_to_constraints(targets, {1.8, 0.0, 0.5}, 0.0, model, o);
  EXPECT_NEAR((near.translation() - targets[0].x_world).norm(), o.min_range_m, 1e-6);
  EXPECT_EQ(constraint_violation(targets, level_rig_pose({0, 0, 0.5}, kPi), model, o),
            "target a out of view");
  EXPECT_EQ(constraint_violation(targets, level_rig_pose({1.9, 0, 0.5}, 0), model, o),
            "target a closer than min_range_m");
}

TEST(NbvStep, BadRequestsAreNamedErrors) {
  const RigModel model = fixture_model();
  const auto T = level_rig_pose({0, 0, 0.5}, 0.0);
  EXPECT_THROW(next_best_view({}, T, model, NbvOptions{}), InvalidArgument);
  std::vector<PlannedTarget> behind{{"b", {-2.0, 0.0, 0.5}, Eigen::Matrix3d::Identity()}};
  EXPECT_THROW(next_best_view(behind, T, model, NbvOptions{}), InvalidArgument);
  NbvOptions o;
  o.max_range_m = o.min_range_m;
  EXPECT_THROW(o.validate(), InvalidArgument);
}

// pan = wrap(look − heading − mount): look 0 from a base heading 2.5 rad with the camera at +90°
// → wrap(−4.0708) = 2.2124 rad; with a 360° gearbox (±π) that is the only equivalent. With limits
// ±2π the equivalent nearest the current pan is chosen: −4.0708 when the joint stands at −3.
TEST(Realise, PanForLook) {
  auto p = pan_for_look(0.0, 2.5, kPi / 2, 0.0, -kPi, kPi);
  ASSERT_TRUE(p);
  EXPECT_NEAR(*p, 2.0 * kPi - 4.0707963, 1e-6);
  p = pan_for_look(0.0, 2.5, kPi / 2, -3.0, -2 * kPi, 2 * kPi);
  ASSERT_TRUE(p);
  EXPECT_NEAR(*p, -4.0707963, 1e-6);
  EXPECT_FALSE(pan_for_look(kPi / 2, 0.0, 0.0, 0.0, -0.5, 0.5));
  const auto g = holonomic_goal(1.0, 2.0, 0.7, 1.0, kPi / 2, 0.45);
  EXPECT_NEAR(g.lift_m, 0.25, 1e-12);
  EXPECT_NEAR(g.yaw_rad, 1.0 - kPi / 2, 1e-12);
}
