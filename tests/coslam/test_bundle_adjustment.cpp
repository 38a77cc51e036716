// Bundle adjustment: the analytic reprojection Jacobians against numeric differentiation
// (own central differences over random trials, and ceres::GradientChecker), then the solver on
// synthetic windows: convergence from perturbed poses and points, fixed gauge, robust loss.
#include <gtest/gtest.h>

#include <ceres/gradient_checker.h>

#include <cmath>
#include <random>
#include <vector>

#include "encircle/core/check.hpp"
#include "encircle/coslam/bundle_adjustment.hpp"
#include "reprojection_cost.hpp"
#include "test_support.hpp"

namespace encircle::coslam {
namespace {

using testing::random_camera;
using testing::random_point;
using testing::random_unit;

constexpr int kNumTrials = 1000;

// Central differences of the cost's residual with respect to both blocks.
void numeric_jacobians(const detail::ReprojectionCost& cost, const Vector6d& pose,
                       const Eigen::Vector3d& X, Eigen::Matrix<double, 2, 6>& Jpose,
                       Eigen::Matrix<double, 2, 3>& Jpoint) {
  const double h = 1e-6;
  auto eval = [&](const Vector6d& p, const Eigen::Vector3d& x) {
    const double* params[2] = {p.data(), x.data()};
    Eigen::Vector2d r;
    EXPECT_TRUE(cost.Evaluate(params, r.data(), nullptr));
    return r;
  };
  for (int k = 0; k < 6; ++k) {
    Vector6d a = pose, b = pose;
    a(k) += h;
    b(k) -= h;
    Jpose.col(k) = (eval(a, X) - eval(b, X)) / (2.0 * h);
  }
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d a = X, b = X;
    a(k) += h;
    b(k) -= h;
    Jpoint.col(k) = (eval(pose, a) - eval(pose, b)) / (2.0 * h);
  }
}

TEST(ReprojectionCost, AnalyticJacobiansMatchCentralDifferences) {
  // Residuals are whitened by σ = 0.7 px; Jacobian entries are O(10²–10³) per metre/radian, and
  // central differences with h = 1e-6 are accurate to ~1e-7 relative: tolerance 1e-5 relative.
  constexpr double kRelTol = 1e-5;
  std::mt19937_64 rng(51);
  std::uniform_real_distribution<double> angle(0.0, 3.0);
  for (int i = 0; i < kNumTrials; ++i) {
    const Eigen::Isometry3d T = random_camera(rng);
    const Eigen::Vector3d X = random_point(rng);
    const Vector6d pose = pose_to_params(T);
    const geometry::CameraModel& K = testing::kCamera;
    const Eigen::Vector2d uv = K.project_ideal(T * X) + Eigen::Vector2d(3.0, -2.0);
    const detail::ReprojectionCost cost(K, uv, 0.7);
    const double* params[2] = {pose.data(), X.data()};
    Eigen::Vector2d r;
    Eigen::Matrix<double, 2, 6, Eigen::RowMajor> Ja;
    Eigen::Matrix<double, 2, 3, Eigen::RowMajor> Jb;
    double* jac[2] = {Ja.data(), Jb.data()};
    ASSERT_TRUE(cost.Evaluate(params, r.data(), jac));
    // Residual = projection − observation = (−3, 2) px, whitened by σ = 0.7.
    EXPECT_NEAR(r.x(), -3.0 / 0.7, 1e-6);
    EXPECT_NEAR(r.y(), 2.0 / 0.7, 1e-6);
    Eigen::Matrix<double, 2, 6> Jn;
    Eigen::Matrix<double, 2, 3> Jpn;
    numeric_jacobians(cost, pose, X, Jn, Jpn);
    EXPECT_LT((Ja - Jn).norm(), kRelTol * Jn.norm()) << "trial " << i << "\nanalytic\n"
                                                     << Ja << "\nnumeric\n"
                                                     << Jn;
    EXPECT_LT((Jb - Jpn).norm(), kRelTol * Jpn.norm()) << "trial " << i;
  }
}

TEST(ReprojectionCost, JacobianIsCorrectNearZeroRotation) {
  // The small-angle branch of the right Jacobian (|ω| < 1e-6).
  constexpr double kRelTol = 1e-5;
  std::mt19937_64 rng(52);
  for (int i = 0; i < 100; ++i) {
    Vector6d pose;
    pose.head<3>() = 1e-8 * random_unit(rng);
    pose.tail<3>() = Eigen::Vector3d(0.1, -0.2, 3.0);
    const Eigen::Vector3d X = random_point(rng);
    const detail::ReprojectionCost cost(testing::kCamera, Eigen::Vector2d(300, 200), 1.0);
    const double* params[2] = {pose.data(), X.data()};
    Eigen::Vector2d r;
    Eigen::Matrix<double, 2, 6, Eigen::RowMajor> Ja;
    Eigen::Matrix<double, 2, 3, Eigen::RowMajor> Jb;
    double* jac[2] = {Ja.data(), Jb.data()};
    ASSERT_TRUE(cost.Evaluate(params, r.data(), jac));
    Eigen::Matrix<double, 2, 6> Jn;
    Eigen::Matrix<double, 2, 3> Jpn;
    numeric_jacobians(cost, pose, X, Jn, Jpn);
    EXPECT_LT((Ja - Jn).norm(), kRelTol * Jn.norm()) << "trial " << i;
  }
}

TEST(ReprojectionCost, PassesCeresGradientChecker) {
  std::mt19937_64 rng(53);
  // GradientChecker differentiates with Ridders' method; its default initial step (1e-2 of the
  // parameter) is too coarse for rotation vectors of ~2.6 rad (measured 2.6e-4 relative error
  // there while central differences at h = 1e-3…1e-7 agree with the analytic value to 1e-8):
  // start at 1e-4.
  ceres::NumericDiffOptions nd;
  nd.ridders_relative_initial_step_size = 1e-4;
  for (int i = 0; i < 100; ++i) {
    const Eigen::Isometry3d T = random_camera(rng);
    const Eigen::Vector3d X = random_point(rng);
    const Vector6d pose = pose_to_params(T);
    const detail::ReprojectionCost cost(testing::kCamera, testing::kCamera.project_ideal(T * X),
                                        1.0);
    const std::vector<const ceres::Manifold*> manifolds{nullptr, nullptr};
    const ceres::GradientChecker checker(&cost, &manifolds, nd);
    const double* params[2] = {pose.data(), X.data()};
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(params, 1e-6, &results))
        << "trial " << i << ": " << results.error_log;
  }
}

TEST(ReprojectionCost, PointBehindCameraFailsEvaluation) {
  const Vector6d pose = Vector6d::Zero();
  const Eigen::Vector3d X(0, 0, -1);
  const detail::ReprojectionCost cost(testing::kCamera, Eigen::Vector2d(300, 200), 1.0);
  const double* params[2] = {pose.data(), X.data()};
  Eigen::Vector2d r;
  EXPECT_FALSE(cost.Evaluate(params, r.data(), nullptr));
}

TEST(PoseParams, RoundTrip) {
  std::mt19937_64 rng(54);
  for (int i = 0; i < kNumTrials; ++i) {
    const Eigen::Isometry3d T = random_camera(rng);
    EXPECT_LT((params_to_pose(pose_to_params(T)).matrix() - T.matrix()).norm(), 1e-9);
  }
}

// ---- the solver -------------------------------------------------------------------------------

struct Window {
  std::vector<Eigen::Isometry3d> T_true;
  std::vector<Eigen::Vector3d> X_true;
  BaProblem problem;
};

// Cameras on an arc 4 m from a 2 m cube of points, each seeing every point it can.
Window make_window(std::mt19937_64& rng, int cameras, int points, double sigma_px,
                   double outlier_ratio, double pose_noise_m, double point_noise_m) {
  Window w;
  const geometry::CameraModel& K = testing::kCamera;
  std::normal_distribution<double> pix(0.0, sigma_px), pn(0.0, 1.0);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int c = 0; c < cameras; ++c) {
    const double a = 0.15 * c;
    const Eigen::Vector3d centre(4.0 * std::sin(a), -4.0 * std::cos(a), 0.3 * std::sin(3.0 * a));
    w.T_true.push_back(testing::look_at(centre, Eigen::Vector3d::Zero()));
  }
  for (int p = 0; p < points; ++p) w.X_true.push_back(random_point(rng));
  for (int c = 0; c < cameras; ++c) {
    BaCamera cam;
    cam.T_camera_world = w.T_true[static_cast<std::size_t>(c)];
    if (c >= 2) {
      Vector6d d;
      d << pn(rng), pn(rng), pn(rng), pn(rng), pn(rng), pn(rng);
      d.head<3>() *= pose_noise_m / 4.0;  // radians: the same image shift at 4 m
      d.tail<3>() *= pose_noise_m;
      cam.T_camera_world = perturb_left(cam.T_camera_world, d);
    }
    cam.fixed = c < 2;  // gauge: the two oldest cameras
    w.problem.cameras.push_back(cam);
  }
  for (int p = 0; p < points; ++p) {
    const Eigen::Vector3d X = w.X_true[static_cast<std::size_t>(p)];
    w.problem.points.push_back(
        BaPoint{X + point_noise_m * Eigen::Vector3d(pn(rng), pn(rng), pn(rng)), false});
    for (int c = 0; c < cameras; ++c) {
      const Eigen::Vector3d pc = w.T_true[static_cast<std::size_t>(c)] * X;
      const Eigen::Vector2d uv = K.project_ideal(pc);
      if (pc.z() < 0.5 || !K.contains(uv)) continue;
      Eigen::Vector2d obs = uv + Eigen::Vector2d(pix(rng), pix(rng));
      if (u01(rng) < outlier_ratio)
        obs += Eigen::Vector2d(20.0 + 30.0 * u01(rng), -20.0 - 30.0 * u01(rng));
      w.problem.observations.push_back(BaObservation{c, p, obs});
    }
  }
  return w;
}

double max_camera_error_m(const Window& w, const BaResult& r) {
  double e = 0.0;
  for (std::size_t c = 0; c < w.T_true.size(); ++c) {
    e = std::max(
        e,
        (r.T_camera_world[c].inverse().translation() - w.T_true[c].inverse().translation()).norm());
  }
  return e;
}

TEST(BundleAdjustment, ConvergesFromPerturbedWindow) {
  // 6 cameras, 300 points, σ = 0.5 px; cameras 2–5 start 5 cm off, points 5 cm off.
  // Expected: RMS near σ (≈ 0.5 px·√((2m − p)/2m) with m ≈ 1800 observations, p ≈ 924
  // parameters → 0.35 px), camera centres within 1 cm of the truth.
  std::mt19937_64 rng(61);
  const Window w = make_window(rng, 6, 300, 0.5, 0.0, 0.05, 0.05);
  BaOptions o;
  o.pixel_sigma_px = 0.5;
  o.loss = BaLoss::kNone;
  o.max_iterations = 50;
  o.max_solver_time_s = 30.0;
  const BaResult r = solve_bundle_adjustment(w.problem, o);
  ASSERT_TRUE(r.usable) << r.termination;
  EXPECT_LT(r.final_cost, r.initial_cost);
  EXPECT_GT(r.initial_rms_px, 5.0);
  EXPECT_LT(r.final_rms_px, 0.55);
  EXPECT_GT(r.final_rms_px, 0.25);
  EXPECT_LT(max_camera_error_m(w, r), 0.01);
  double pt_err = 0.0;
  for (std::size_t p = 0; p < w.X_true.size(); ++p) pt_err += (r.p_world[p] - w.X_true[p]).norm();
  EXPECT_LT(pt_err / static_cast<double>(w.X_true.size()), 0.01);
}

TEST(BundleAdjustment, FixedCamerasDoNotMove) {
  std::mt19937_64 rng(62);
  const Window w = make_window(rng, 4, 100, 0.5, 0.0, 0.05, 0.05);
  const BaResult r = solve_bundle_adjustment(w.problem, BaOptions{.pixel_sigma_px = 0.5});
  ASSERT_TRUE(r.usable);
  for (int c = 0; c < 2; ++c) {
    EXPECT_EQ(r.T_camera_world[static_cast<std::size_t>(c)].matrix(),
              w.problem.cameras[static_cast<std::size_t>(c)].T_camera_world.matrix());
  }
  EXPECT_NE(r.T_camera_world[2].matrix(), w.problem.cameras[2].T_camera_world.matrix());
}

TEST(BundleAdjustment, RobustLossResistsOutliersAndFlagsThem) {
  // 5 % of the observations shifted by 28–71 px. With the Huber loss the cameras land within
  // 1.5 cm; the shifted observations are flagged; the plain least squares is worse.
  std::mt19937_64 rng(63);
  const Window w = make_window(rng, 6, 300, 0.5, 0.05, 0.05, 0.05);
  BaOptions o;
  o.pixel_sigma_px = 0.5;
  o.max_iterations = 50;
  o.max_solver_time_s = 30.0;
  const BaResult robust = solve_bundle_adjustment(w.problem, o);
  o.loss = BaLoss::kNone;
  const BaResult plain = solve_bundle_adjustment(w.problem, o);
  ASSERT_TRUE(robust.usable);
  ASSERT_TRUE(plain.usable);
  EXPECT_LT(max_camera_error_m(w, robust), 0.015);
  EXPECT_LT(max_camera_error_m(w, robust), max_camera_error_m(w, plain));
  // Flagged observations are the shifted ones: count those whose residual to the truth is > 20 px.
  int shifted = 0, caught = 0;
  const geometry::CameraModel& K = testing::kCamera;
  for (std::size_t i = 0; i < w.problem.observations.size(); ++i) {
    const BaObservation& ob = w.problem.observations[i];
    const Eigen::Vector2d truth = K.project_ideal(w.T_true[static_cast<std::size_t>(ob.camera)] *
                                                  w.X_true[static_cast<std::size_t>(ob.point)]);
    if ((ob.uv_px - truth).norm() > 20.0) {
      ++shifted;
      caught += robust.outlier[i];
    }
  }
  ASSERT_GT(shifted, 20);
  EXPECT_GT(static_cast<double>(caught) / shifted, 0.95);
  EXPECT_LT(robust.num_outliers, shifted + shifted / 5);
}

TEST(BundleAdjustment, SingleObservationPointsAreLeftOut) {
  BaProblem p;
  p.cameras.push_back(BaCamera{Eigen::Isometry3d::Identity(), geometry::CameraModel{}, true});
  p.points.push_back(BaPoint{Eigen::Vector3d(0, 0, 2), false});
  p.observations.push_back(BaObservation{0, 0, Eigen::Vector2d(330, 240)});
  const BaResult r = solve_bundle_adjustment(p);
  EXPECT_EQ(r.point_optimised[0], 0);
  EXPECT_EQ(r.p_world[0], Eigen::Vector3d(0, 0, 2));
  EXPECT_EQ(r.termination, "nothing to optimise");
}

TEST(BundleAdjustment, RejectsBadIndices) {
  BaProblem p;
  p.cameras.push_back(BaCamera{});
  p.points.push_back(BaPoint{Eigen::Vector3d(0, 0, 2), false});
  p.observations.push_back(BaObservation{1, 0, Eigen::Vector2d(330, 240)});
  try {
    solve_bundle_adjustment(p);
    FAIL() << "expected a throw";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("observation 0 refers to camera 1"), std::string::npos)
        << e.what();
  }
}

TEST(BundleAdjustment, RejectsBadOptions) {
  BaOptions o;
  o.pixel_sigma_px = 0.0;
  EXPECT_THROW(o.validate(), InvalidArgument);
}

}  // namespace
}  // namespace encircle::coslam
