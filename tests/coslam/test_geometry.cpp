// Geometry of the CoSLAM back-end: projection, triangulation with covariance, robust PnP with
// covariance, Umeyama similarity, χ² quantiles. Hand-worked cases plus seeded property trials.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "encircle/core/check.hpp"
#include "encircle/coslam/geometry.hpp"
#include "test_support.hpp"

namespace encircle::coslam {
namespace {

using testing::look_at;
using testing::random_camera;
using testing::random_point;
using testing::random_rotation;
using testing::random_unit;

constexpr int kNumTrials = 1000;

Eigen::Isometry3d translated(double x, double y, double z) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

View view_of(const Eigen::Isometry3d& T_cw, const Eigen::Vector3d& p,
             const geometry::CameraModel& K = testing::kCamera) {
  return View{T_cw, &K, K.project_ideal(T_cw * p)};
}

// ---- χ² quantiles -----------------------------------------------------------------------------

TEST(Chi2Quantile, MatchesTableValues) {
  // Standard table values (e.g. NIST/SEMATECH e-Handbook 1.3.6.7.4); χ²₂(p) = −2 ln(1 − p) exactly.
  constexpr double kTol = 1e-3;
  EXPECT_NEAR(chi2_quantile(1, 0.95), 3.841, kTol);
  EXPECT_NEAR(chi2_quantile(2, 0.95), 5.991, kTol);
  EXPECT_NEAR(chi2_quantile(2, 0.999), -2.0 * std::log(0.001), 1e-9);
  EXPECT_NEAR(chi2_quantile(3, 0.99), 11.345, kTol);
  EXPECT_NEAR(chi2_quantile(6, 0.95), 12.592, kTol);
  EXPECT_NEAR(chi2_quantile(10, 0.5), 9.342, kTol);
  EXPECT_NEAR(chi2_quantile(30, 0.99), 50.892, kTol);
}

TEST(Chi2Quantile, RejectsBadArguments) {
  EXPECT_THROW(chi2_quantile(0, 0.5), InvalidArgument);
  EXPECT_THROW(chi2_quantile(2, 1.0), InvalidArgument);
  EXPECT_THROW(chi2_quantile(2, 0.0), InvalidArgument);
}

// ---- rotations --------------------------------------------------------------------------------

TEST(So3, ExpLogRoundTripOverRandomRotations) {
  constexpr double kTol = 1e-10;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> a(0.0, 3.1);  // stay below π (log is ambiguous at π)
  for (int i = 0; i < kNumTrials; ++i) {
    const Eigen::Vector3d w = a(rng) * random_unit(rng);
    EXPECT_LT((so3_log(so3_exp(w)) - w).norm(), kTol);
    EXPECT_LT((so3_exp(w) * so3_exp(w).transpose() - Eigen::Matrix3d::Identity()).norm(), kTol);
  }
}

TEST(So3, ExpOfQuarterTurnAboutZ) {
  // exp((0, 0, π/2)) maps x onto y.
  const Eigen::Vector3d y = so3_exp(Eigen::Vector3d(0, 0, M_PI / 2)) * Eigen::Vector3d::UnitX();
  EXPECT_LT((y - Eigen::Vector3d::UnitY()).norm(), 1e-12);
}

// ---- projection and residuals -----------------------------------------------------------------

TEST(Projection, ResidualAndChi2HandWorked) {
  // Camera at the origin, point (0.5, 0, 2): u = 643·0.25 + 319.5 = 480.25, v = 239.5.
  // Observed at (477.25, 243.5): residual (3, −4), |e|² = 25; σ = 1 px, no point covariance → 25.
  const geometry::CameraModel& K = testing::kCamera;
  View v{Eigen::Isometry3d::Identity(), &K, Eigen::Vector2d(477.25, 243.5)};
  const Eigen::Vector3d p(0.5, 0.0, 2.0);
  const auto e = reprojection_residual(v, p);
  ASSERT_TRUE(e.has_value());
  EXPECT_NEAR(e->x(), 3.0, 1e-9);
  EXPECT_NEAR(e->y(), -4.0, 1e-9);
  EXPECT_NEAR(reprojection_chi2(v, p, Eigen::Matrix3d::Zero(), 1.0), 25.0, 1e-9);
  // σ = 2 px: 25 / 4 = 6.25.
  EXPECT_NEAR(reprojection_chi2(v, p, Eigen::Matrix3d::Zero(), 2.0), 6.25, 1e-9);
}

TEST(Projection, Chi2IncludesPointCovariance) {
  // Point (0, 0, 2) seen at the principal point shifted 3 px in u. An x variance of
  // (3·2/643)² m² maps to 3² px² in u (∂u/∂x = f/z = 321.5): S_uu = 1 + 9 = 10, d² = 9/10.
  const geometry::CameraModel& K = testing::kCamera;
  View v{Eigen::Isometry3d::Identity(), &K, Eigen::Vector2d(319.5 - 3.0, 239.5)};
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  cov(0, 0) = std::pow(3.0 * 2.0 / 643.0, 2);
  EXPECT_NEAR(reprojection_chi2(v, Eigen::Vector3d(0, 0, 2), cov, 1.0), 0.9, 1e-9);
}

TEST(Projection, BehindCameraHasNoResidual) {
  View v{Eigen::Isometry3d::Identity(), &testing::kCamera, Eigen::Vector2d(300, 200)};
  EXPECT_FALSE(reprojection_residual(v, Eigen::Vector3d(0, 0, -1)).has_value());
  EXPECT_TRUE(
      std::isinf(reprojection_chi2(v, Eigen::Vector3d(0, 0, -1), Eigen::Matrix3d::Zero(), 1.0)));
  EXPECT_FALSE(in_front(Eigen::Isometry3d::Identity(), Eigen::Vector3d(0, 0, -1)));
  EXPECT_TRUE(in_front(Eigen::Isometry3d::Identity(), Eigen::Vector3d(0, 0, 1)));
}

// ---- triangulation ----------------------------------------------------------------------------

TEST(Triangulate, StereoPairHandWorked) {
  // Cameras at x = 0 and x = 1 (T_cw of the second translates by −1), point (0.5, 0, 2):
  // u0 = 480.25, u1 = 158.75. Exact observations give the point back.
  const Eigen::Vector3d p(0.5, 0.0, 2.0);
  const std::vector<View> views{view_of(Eigen::Isometry3d::Identity(), p),
                                view_of(translated(-1, 0, 0), p)};
  EXPECT_NEAR(views[0].uv_px.x(), 480.25, 1e-9);
  EXPECT_NEAR(views[1].uv_px.x(), 158.75, 1e-9);
  const auto dlt = triangulate_dlt(views);
  ASSERT_TRUE(dlt.has_value());
  EXPECT_LT((*dlt - p).norm(), 1e-9);
  const Triangulation t = triangulate(views);
  ASSERT_TRUE(t.ok()) << to_string(t.status);
  EXPECT_LT((t.p_world - p).norm(), 1e-9);
  EXPECT_LT(t.rms_px, 1e-6);
  // Parallax: rays from (0,0,0) and (1,0,0) to (0.5,0,2): 2·atan(0.5/2) = 0.4900 rad.
  EXPECT_NEAR(t.parallax_rad, 2.0 * std::atan(0.25), 1e-9);
}

TEST(Triangulate, StereoCovarianceMatchesDisparityFormula) {
  // Rectified stereo, baseline b = 1 m, f = 643 px, σ = 1 px, point at Z = 2 m on the
  // mid-line. Z = f·b/d with var(d) = 2σ² → σ_Z = √2·σ·Z²/(f·b) = √2·4/643 = 8.798 mm.
  // Y = Z·(v0 + v1)/(2f) → σ_Y = σ·Z/(√2·f) = 2/(√2·643) = 2.199 mm.
  const Eigen::Vector3d p(0.5, 0.0, 2.0);
  const std::vector<View> views{view_of(Eigen::Isometry3d::Identity(), p),
                                view_of(translated(-1, 0, 0), p)};
  const Triangulation t = triangulate(views, TriangulationOptions{.pixel_sigma_px = 1.0});
  ASSERT_TRUE(t.ok());
  constexpr double kRel = 1e-6;
  const double sz = std::sqrt(2.0) * 4.0 / 643.0;
  const double sy = 2.0 / (std::sqrt(2.0) * 643.0);
  EXPECT_NEAR(std::sqrt(t.covariance_m2(2, 2)), sz, kRel * sz * 1e3);
  EXPECT_NEAR(std::sqrt(t.covariance_m2(1, 1)), sy, kRel * sy * 1e3);
}

TEST(Triangulate, NoiseFreeRoundTripOverRandomScenes) {
  constexpr double kTol = 1e-7;  // m, scenes of a few metres
  std::mt19937_64 rng(21);
  std::uniform_int_distribution<int> nv(2, 5);
  int tried = 0;
  for (int i = 0; i < kNumTrials; ++i) {
    const Eigen::Vector3d p = random_point(rng);
    std::vector<View> views;
    const int n = nv(rng);
    for (int k = 0; k < n; ++k) views.push_back(view_of(random_camera(rng), p));
    const Triangulation t = triangulate(views);
    if (t.parallax_rad < 0.02) continue;  // nearly parallel rays: covered by the degenerate test
    ++tried;
    ASSERT_TRUE(t.ok()) << "trial " << i << ": " << to_string(t.status);
    EXPECT_LT((t.p_world - p).norm(), kTol) << "trial " << i;
  }
  EXPECT_GT(tried, kNumTrials * 9 / 10);
}

TEST(Triangulate, NoisyErrorsAreConsistentWithTheCovariance) {
  // With Gaussian pixel noise σ the error e = p̂ − p should satisfy eᵀΣ⁻¹e ~ χ²(3):
  // mean 3; and the χ² of the fit ~ χ²(2n − 3). Checked on the means over 1000 trials.
  constexpr double kSigma = 0.5;
  std::mt19937_64 rng(22);
  std::normal_distribution<double> noise(0.0, kSigma);
  std::uniform_int_distribution<int> nv(2, 4);
  double sum_d2 = 0.0, sum_fit = 0.0, sum_dof = 0.0;
  int count = 0;
  for (int i = 0; i < kNumTrials; ++i) {
    const Eigen::Vector3d p = random_point(rng);
    std::vector<View> views;
    const int n = nv(rng);
    for (int k = 0; k < n; ++k) {
      View v = view_of(random_camera(rng), p);
      v.uv_px += Eigen::Vector2d(noise(rng), noise(rng));
      views.push_back(v);
    }
    const Triangulation t = triangulate(views, TriangulationOptions{.pixel_sigma_px = kSigma});
    if (!t.ok() || t.parallax_rad < 0.1) continue;
    const Eigen::Vector3d e = t.p_world - p;
    sum_d2 += e.dot(t.covariance_m2.inverse() * e);
    sum_fit += t.chi2;
    sum_dof += 2.0 * n - 3.0;
    ++count;
  }
  ASSERT_GT(count, 500);
  // Standard error of a χ²(3) mean over ~900 trials: √(6/900) ≈ 0.08; allow ±0.4 (5σ) for the
  // first-order approximation.
  EXPECT_NEAR(sum_d2 / count, 3.0, 0.4);
  EXPECT_NEAR(sum_fit / sum_dof, 1.0, 0.1);
}

TEST(Triangulate, PointBehindCamerasIsRejected) {
  // The point (0.5, 0, −2) projects (through the centre) to the same pixels as a point in
  // front would for a camera looking backwards; DLT finds it, cheirality rejects it.
  const Eigen::Vector3d p(0.5, 0.0, -2.0);
  std::vector<View> views{
      View{Eigen::Isometry3d::Identity(), &testing::kCamera, Eigen::Vector2d::Zero()},
      View{translated(-1, 0, 0), &testing::kCamera, Eigen::Vector2d::Zero()}};
  for (View& v : views) {
    const Eigen::Vector3d pc = v.T_camera_world * p;
    v.uv_px = v.camera->project_ideal(pc);  // the formula mirrors points behind the camera
  }
  const Triangulation t = triangulate(views);
  EXPECT_EQ(t.status, TriangulationStatus::kBehindCamera);
}

TEST(Triangulate, SameCentreIsDegenerate) {
  // Two views from one centre (pure rotation): no depth information.
  const Eigen::Vector3d p(0.2, 0.1, 3.0);
  Eigen::Isometry3d R = Eigen::Isometry3d::Identity();
  R.linear() = so3_exp(Eigen::Vector3d(0.0, 0.1, 0.0));
  const std::vector<View> views{view_of(Eigen::Isometry3d::Identity(), p), view_of(R, p)};
  EXPECT_FALSE(triangulate(views).ok());
}

TEST(Triangulate, OneViewIsTooFew) {
  const std::vector<View> views{view_of(Eigen::Isometry3d::Identity(), Eigen::Vector3d(0, 0, 2))};
  EXPECT_EQ(triangulate(views).status, TriangulationStatus::kTooFewViews);
  EXPECT_FALSE(triangulate_dlt(views).has_value());
}

TEST(Triangulate, RejectsNonFiniteObservation) {
  std::vector<View> views{view_of(Eigen::Isometry3d::Identity(), Eigen::Vector3d(0, 0, 2)),
                          view_of(translated(-1, 0, 0), Eigen::Vector3d(0, 0, 2))};
  views[1].uv_px.x() = std::nan("");
  EXPECT_THROW(triangulate(views), InvalidArgument);
}

// ---- robust PnP -------------------------------------------------------------------------------

struct PnpScene {
  Eigen::Isometry3d T_cw;
  std::vector<Eigen::Vector3d> P;
  std::vector<Eigen::Vector2d> uv;
  std::vector<bool> outlier;
};

PnpScene make_pnp_scene(std::mt19937_64& rng, int n, double outlier_ratio, double sigma) {
  PnpScene s;
  const geometry::CameraModel& K = testing::kCamera;
  s.T_cw = random_camera(rng);
  std::normal_distribution<double> noise(0.0, sigma);
  std::uniform_real_distribution<double> u01(0.0, 1.0), px(0.0, 640.0), py(0.0, 480.0);
  while (static_cast<int>(s.P.size()) < n) {
    const Eigen::Vector3d p = random_point(rng);
    const Eigen::Vector3d pc = s.T_cw * p;
    if (pc.z() < 0.5 || !K.contains(K.project_ideal(pc))) continue;
    s.P.push_back(p);
    const bool out = u01(rng) < outlier_ratio;
    s.outlier.push_back(out);
    s.uv.push_back(out ? Eigen::Vector2d(px(rng), py(rng))
                       : K.project_ideal(pc) + Eigen::Vector2d(noise(rng), noise(rng)));
  }
  return s;
}

// Error of T_world_camera in the covariance's convention (position, then rotation in world).
Vector6d pose_error(const Eigen::Isometry3d& est_cw, const Eigen::Isometry3d& true_cw) {
  const Eigen::Isometry3d e = est_cw.inverse(), t = true_cw.inverse();
  Vector6d d;
  d.head<3>() = e.translation() - t.translation();
  d.tail<3>() = so3_log(e.linear() * t.linear().transpose());
  return d;
}

TEST(Pnp, RecoversPoseWithThirtyPercentOutliers) {
  constexpr double kSigma = 0.5;
  constexpr double kPosTol = 0.02;   // m at 3–6 m with 200 points
  constexpr double kRotTol = 0.005;  // rad
  std::mt19937_64 rng(31);
  int outliers_caught = 0, outliers = 0, inliers_kept = 0, inliers = 0;
  for (int i = 0; i < 200; ++i) {
    const PnpScene s = make_pnp_scene(rng, 200, 0.3, kSigma);
    const PnpResult r =
        solve_pnp(s.P, s.uv, geometry::CameraModel{}, PnpOptions{.pixel_sigma_px = kSigma});
    ASSERT_TRUE(r.ok) << "trial " << i << ": " << r.failure;
    const Vector6d e = pose_error(r.T_camera_world, s.T_cw);
    EXPECT_LT(e.head<3>().norm(), kPosTol) << "trial " << i;
    EXPECT_LT(e.tail<3>().norm(), kRotTol) << "trial " << i;
    for (std::size_t k = 0; k < s.P.size(); ++k) {
      if (s.outlier[k]) {
        ++outliers;
        outliers_caught += r.inliers[k] == 0;
      } else {
        ++inliers;
        inliers_kept += r.inliers[k] == 1;
      }
    }
  }
  // A random pixel can land within the 3.7σ gate of its true projection by chance (about
  // π·(3.7·0.5)²/(640·480) ≈ 3.5e-5 of the time): essentially every outlier is caught.
  EXPECT_GT(static_cast<double>(outliers_caught) / outliers, 0.995);
  // χ²(2) gate at 0.999: 99.9 % of the inliers pass.
  EXPECT_GT(static_cast<double>(inliers_kept) / inliers, 0.99);
}

TEST(Pnp, CovarianceIsConsistentWithTheErrors) {
  // Inlier-only scenes: the pose error's Mahalanobis² under the returned covariance ~ χ²(6).
  constexpr double kSigma = 1.0;
  std::mt19937_64 rng(32);
  double sum = 0.0;
  constexpr int kTrials = 300;
  for (int i = 0; i < kTrials; ++i) {
    const PnpScene s = make_pnp_scene(rng, 60, 0.0, kSigma);
    const PnpResult r =
        solve_pnp(s.P, s.uv, geometry::CameraModel{}, PnpOptions{.pixel_sigma_px = kSigma});
    ASSERT_TRUE(r.ok) << r.failure;
    const Vector6d e = pose_error(r.T_camera_world, s.T_cw);
    sum += e.dot(r.covariance.inverse() * e);
  }
  // Mean of χ²(6) = 6; standard error over 300 trials √(12/300) = 0.2; allow ±1.
  EXPECT_NEAR(sum / kTrials, 6.0, 1.0);
}

TEST(Pnp, RefinesFromAPriorWithoutRansac) {
  constexpr double kSigma = 0.5;
  std::mt19937_64 rng(33);
  for (int i = 0; i < 100; ++i) {
    const PnpScene s = make_pnp_scene(rng, 150, 0.2, kSigma);
    // Prior 5 cm and 1° away: a tracking frame's motion.
    Vector6d d;
    d << 0.017, -0.01, 0.005, 0.05, 0.0, -0.02;
    const Eigen::Isometry3d prior = perturb_left(s.T_cw, d);
    PnpOptions o{.pixel_sigma_px = kSigma};
    o.use_ransac = false;
    const PnpResult r = solve_pnp(s.P, s.uv, geometry::CameraModel{}, o, prior);
    ASSERT_TRUE(r.ok) << r.failure;
    EXPECT_FALSE(r.used_ransac);
    EXPECT_LT(pose_error(r.T_camera_world, s.T_cw).head<3>().norm(), 0.02);
  }
}

TEST(Pnp, BadPriorFallsBackToRansac) {
  std::mt19937_64 rng(34);
  const PnpScene s = make_pnp_scene(rng, 150, 0.1, 0.5);
  Eigen::Isometry3d prior = s.T_cw;
  prior.linear() = so3_exp(Eigen::Vector3d(0, 2.5, 0)) * prior.linear();  // 143° off
  const PnpResult r =
      solve_pnp(s.P, s.uv, geometry::CameraModel{}, PnpOptions{.pixel_sigma_px = 0.5}, prior);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_TRUE(r.used_ransac);
  EXPECT_LT(pose_error(r.T_camera_world, s.T_cw).head<3>().norm(), 0.02);
}

TEST(Pnp, TooFewPointsFailsWithReason) {
  std::mt19937_64 rng(35);
  const PnpScene s = make_pnp_scene(rng, 5, 0.0, 0.5);
  const PnpResult r = solve_pnp(s.P, s.uv, geometry::CameraModel{});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.failure.find("too few points"), std::string::npos) << r.failure;
}

TEST(Pnp, AllOutliersFails) {
  std::mt19937_64 rng(36);
  const PnpScene s = make_pnp_scene(rng, 100, 1.0, 0.5);
  EXPECT_FALSE(solve_pnp(s.P, s.uv, geometry::CameraModel{}).ok);
}

TEST(Pnp, RejectsMismatchedOrNonFiniteInput) {
  std::vector<Eigen::Vector3d> P(10, Eigen::Vector3d(0, 0, 2));
  std::vector<Eigen::Vector2d> uv(9, Eigen::Vector2d(300, 200));
  EXPECT_THROW(solve_pnp(P, uv, geometry::CameraModel{}), InvalidArgument);
  uv.emplace_back(std::nan(""), 0.0);
  EXPECT_THROW(solve_pnp(P, uv, geometry::CameraModel{}), InvalidArgument);
}

TEST(RobustWeight, HandValues) {
  // Huber k = 1.345: r = 2.69 → 0.5. Tukey k = 4: r = 2 → (1 − 0.25)² = 0.5625; r ≥ k → 0.
  EXPECT_DOUBLE_EQ(robust_weight(RobustKernel::kHuber, 1.0, 1.345), 1.0);
  EXPECT_NEAR(robust_weight(RobustKernel::kHuber, 2.69, 1.345), 0.5, 1e-12);
  EXPECT_NEAR(robust_weight(RobustKernel::kTukey, 2.0, 4.0), 0.5625, 1e-12);
  EXPECT_DOUBLE_EQ(robust_weight(RobustKernel::kTukey, 4.0, 4.0), 0.0);
  EXPECT_DOUBLE_EQ(robust_weight(RobustKernel::kNone, 100.0, 1.0), 1.0);
}

// ---- Umeyama similarity -----------------------------------------------------------------------

TEST(Similarity, HandWorkedScaleRotationTranslation) {
  // dst = 2·Rz(90°)·src + (1, 2, 3): (1,0,0) → (1, 4, 3); (0,1,0) → (−1, 2, 3); (0,0,1) → (1, 2,
  // 5).
  const std::vector<Eigen::Vector3d> src{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const std::vector<Eigen::Vector3d> dst{{1, 2, 3}, {1, 4, 3}, {-1, 2, 3}, {1, 2, 5}};
  const SimilarityFit f = fit_similarity(src, dst);
  EXPECT_NEAR(f.transform.scale, 2.0, 1e-12);
  EXPECT_LT((f.transform.t - Eigen::Vector3d(1, 2, 3)).norm(), 1e-12);
  EXPECT_LT(
      (f.transform.R - Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix())
          .norm(),
      1e-12);
  EXPECT_LT(f.rms, 1e-12);
}

TEST(Similarity, RandomTransformsRoundTrip) {
  constexpr double kTol = 1e-9;
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> s(0.05, 20.0), t(-10.0, 10.0);
  std::uniform_int_distribution<int> np(3, 20);
  for (int i = 0; i < kNumTrials; ++i) {
    Similarity3 T;
    T.scale = s(rng);
    T.R = random_rotation(rng);
    T.t = Eigen::Vector3d(t(rng), t(rng), t(rng));
    std::vector<Eigen::Vector3d> src, dst;
    const int n = np(rng);
    for (int k = 0; k < n; ++k) {
      src.push_back(random_point(rng, 2.0));
      dst.push_back(T.apply(src.back()));
    }
    const SimilarityFit f = fit_similarity(src, dst);
    EXPECT_NEAR(f.transform.scale, T.scale, kTol * T.scale) << "trial " << i;
    EXPECT_LT((f.transform.R - T.R).norm(), kTol) << "trial " << i;
    EXPECT_LT((f.transform.t - T.t).norm(), kTol * (1.0 + T.t.norm() + T.scale)) << "trial " << i;
    // The inverse maps back.
    const Similarity3 inv = f.transform.inverse();
    EXPECT_LT((inv.apply(dst[0]) - src[0]).norm(), kTol * 10.0);
  }
}

TEST(Similarity, NoisyCornersGiveResidualsOfTheNoiseSize) {
  // 16 marker corners in a 1 m box, 1 mm isotropic noise on the destination: the residual RMS
  // estimates σ·√(3(n − 7/3)/n) ≈ 1.6 mm (7 parameters fitted from 3n coordinates).
  std::mt19937_64 rng(42);
  std::normal_distribution<double> noise(0.0, 0.001);
  double rms_sum = 0.0;
  constexpr int kTrials = 200;
  for (int i = 0; i < kTrials; ++i) {
    Similarity3 T;
    T.scale = 3.0;
    T.R = random_rotation(rng);
    std::vector<Eigen::Vector3d> src, dst;
    for (int k = 0; k < 16; ++k) {
      src.push_back(random_point(rng, 0.17));  // map units (1 m / 3)
      dst.push_back(T.apply(src.back()) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    }
    rms_sum += fit_similarity(src, dst).rms;
  }
  const double expected = 0.001 * std::sqrt(3.0 * (16.0 - 7.0 / 3.0) / 16.0);
  EXPECT_NEAR(rms_sum / kTrials, expected, 0.15 * expected);
}

TEST(Similarity, AppliesToPosesAndCovariances) {
  // A camera at (1, 0, 0) looking along +x under s = 2, Rz(90°), t = (0, 0, 1): centre (0, 2, 1),
  // optical axis along +y; a covariance diag(1, 0, 0) becomes diag(0, 4, 0).
  Similarity3 S;
  S.scale = 2.0;
  S.R = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  S.t = Eigen::Vector3d(0, 0, 1);
  Eigen::Isometry3d T_wc = look_at(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(2, 0, 0)).inverse();
  const Eigen::Isometry3d out = S.apply_to_pose(T_wc);
  EXPECT_LT((out.translation() - Eigen::Vector3d(0, 2, 1)).norm(), 1e-12);
  EXPECT_LT((out.linear().col(2) - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  cov(0, 0) = 1.0;
  const Eigen::Matrix3d c2 = S.apply_to_covariance(cov);
  EXPECT_NEAR(c2(1, 1), 4.0, 1e-12);
  EXPECT_NEAR(c2(0, 0), 0.0, 1e-12);
}

TEST(Similarity, RejectsCollinearAndTooFewPoints) {
  const std::vector<Eigen::Vector3d> line{{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}};
  EXPECT_THROW(fit_similarity(line, line), InvalidArgument);
  const std::vector<Eigen::Vector3d> two{{0, 0, 0}, {1, 0, 0}};
  EXPECT_THROW(fit_similarity(two, two), InvalidArgument);
  const std::vector<Eigen::Vector3d> three{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_THROW(fit_similarity(three, two), InvalidArgument);
}

TEST(Triangulate, ViewWithoutACameraIsAnError) {
  std::vector<View> views{view_of(Eigen::Isometry3d::Identity(), Eigen::Vector3d(0, 0, 2)),
                          view_of(translated(-1, 0, 0), Eigen::Vector3d(0, 0, 2))};
  views[1].camera = nullptr;
  EXPECT_THROW(triangulate(views), InvalidArgument);
}

TEST(FitRotation, PureRotationExplainedAndRecoveredDespiteOutliers) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  const Eigen::Matrix3d R = so3_exp(Eigen::Vector3d(0.01, -0.03, 0.02));
  std::vector<Eigen::Vector3d> b0, b1;
  for (int i = 0; i < 100; ++i) {
    b0.emplace_back(u(rng), u(rng), 1.0);
    b1.push_back(R * b0.back());
  }
  RotationFit fit = fit_rotation(b0, b1, 1e-3);
  EXPECT_DOUBLE_EQ(fit.explained_share, 1.0);
  EXPECT_LT(so3_log(fit.R * R.transpose()).norm(), 1e-9);
  EXPECT_LT(fit.median_residual_rad, 1e-9);
  // 30 tracks that moved on their own (a moving object): the rotation is still the background's.
  for (int i = 0; i < 30; ++i) b1[static_cast<std::size_t>(i)] += Eigen::Vector3d(0.05, 0.0, 0.0);
  fit = fit_rotation(b0, b1, 1e-3);
  EXPECT_NEAR(fit.explained_share, 0.7, 1e-12);
  EXPECT_LT(so3_log(fit.R * R.transpose()).norm(), 1e-9);
  // The same seed, the same answer.
  EXPECT_TRUE(fit_rotation(b0, b1, 1e-3).R.isApprox(fit.R, 0.0));
}

TEST(FitRotation, BadInputIsNamed) {
  const std::vector<Eigen::Vector3d> two{{0, 0, 1}, {0.1, 0, 1}}, one{{0, 0, 1}};
  EXPECT_THROW(fit_rotation(two, one, 1e-3), InvalidArgument);
  EXPECT_THROW(fit_rotation(one, one, 1e-3), InvalidArgument);
  EXPECT_THROW(fit_rotation(two, two, 0.0), InvalidArgument);
  EXPECT_THROW(fit_rotation(two, two, 1e-3, 0), InvalidArgument);
  const std::vector<Eigen::Vector3d> bad{{0, 0, 1}, {std::nan(""), 0, 1}};
  EXPECT_THROW(fit_rotation(two, bad, 1e-3), InvalidArgument);
  const std::vector<Eigen::Vector3d> zero{{0, 0, 1}, {0, 0, 0}};
  EXPECT_THROW(fit_rotation(zero, two, 1e-3), InvalidArgument);
}

}  // namespace
}  // namespace encircle::coslam
