// The full covariance model (covariance.hpp): each term against a Monte-Carlo simulation of its
// error source, ∂Σ/∂q against numeric differentiation over many random points, the pose
// covariance conversion, world transforms by hand, every bad-input path.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <random>

#include "encircle/core/check.hpp"
#include "encircle/stereo/covariance.hpp"
#include "encircle/test/errors.hpp"

namespace encircle::stereo {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kF = 643.0;  // px (the simulated 640×480 camera)
constexpr double kB = 0.20;   // m
constexpr double kCx = 319.5, kCy = 239.5;

Eigen::Matrix3d random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n;
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

Eigen::Matrix3d exp_so3(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-300) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

Eigen::Vector3d log_so3(const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

Eigen::Vector3d random_point(std::mt19937& rng) {
  std::uniform_real_distribution<double> depth(0.5, 8.0), angle(-0.6, 0.6);
  const double z = depth(rng);
  return {z * std::tan(angle(rng)), z * std::tan(angle(rng)), z};
}

// A random symmetric positive definite 6×6 (position σ ~ mm, rotation σ ~ 0.1°).
PoseCovariance random_pose_covariance(std::mt19937& rng) {
  std::normal_distribution<double> n;
  Eigen::Matrix<double, 6, 6> a;
  for (int i = 0; i < 36; ++i) a(i / 6, i % 6) = n(rng);
  a.topRows<3>() *= 2e-3;
  a.bottomRows<3>() *= 2e-3;
  return a * a.transpose() + 1e-9 * PoseCovariance::Identity();
}

// ---- Monte-Carlo: simulate every error source the way the model describes it ----------------

struct Sources {
  bool quantization = false, detection = false, row = false, baseline = false, focal = false,
       disparity = false, principal = false, pose = false;
};

// The error sources of one experiment (σ's deliberately large so each term dominates its test).
struct NoiseSetup {
  CovarianceModel model;
  DetectionNoise detection{0.4, 0.05, 0.04, 0.35};
  PoseCovariance pose = PoseCovariance::Zero();
};

// Empirical covariance (world) of p̂ − p over n trials, drawing only the enabled sources:
// pixels of the true point at the true calibration, plus uniform rounding errors, correlated
// Gaussian detection errors and a row misalignment; triangulated with a perturbed calibration
// (b, f, disparity offset, cx, cy); moved to world with a perturbed pose (R exp([δφ]×), c + R δt).
Eigen::Matrix3d monte_carlo(const NoiseSetup& s, const Sources& on, const Eigen::Vector3d& q,
                            const Eigen::Isometry3d& T, int n, std::mt19937& rng) {
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  const auto& cal = s.model.calibration;
  const Eigen::Vector3d p_world = T * q;
  const Eigen::Matrix<double, 6, 6> lp = on.pose
                                             ? Eigen::Matrix<double, 6, 6>(s.pose.llt().matrixL())
                                             : Eigen::Matrix<double, 6, 6>::Zero();
  const double sd = std::sqrt(s.detection.variance_px2(q.z(), kF));
  const double rho = s.detection.left_right_correlation;
  Eigen::Matrix3d acc = Eigen::Matrix3d::Zero();
  for (int i = 0; i < n; ++i) {
    double xl = kCx + kF * (q.x() + kB / 2) / q.z();
    double xr = kCx + kF * (q.x() - kB / 2) / q.z();
    double yl = kCy + kF * q.y() / q.z(), yr = yl;
    if (on.quantization) {
      xl += u(rng);
      xr += u(rng);
      const double ry = u(rng);  // rows of a rectified pair round alike
      yl += ry;
      yr += ry;
    }
    if (on.detection) {
      const double a = g(rng), b = g(rng), c = g(rng), d = g(rng);
      xl += sd * a;
      xr += sd * (rho * a + std::sqrt(1 - rho * rho) * b);
      yl += sd * c;
      yr += sd * (rho * c + std::sqrt(1 - rho * rho) * d);
    }
    if (on.row) yr += cal.row_alignment_sigma_px * g(rng);
    const double b_est = kB + (on.baseline ? cal.baseline_sigma_m * g(rng) : 0.0);
    const double f_est = kF + (on.focal ? cal.focal_sigma_px * g(rng) : 0.0);
    const double dd = on.disparity ? cal.disparity_offset_sigma_px * g(rng) : 0.0;
    const double cx_est = kCx + (on.principal ? cal.principal_point_sigma_px * g(rng) : 0.0);
    const double cy_est = kCy + (on.principal ? cal.principal_point_sigma_px * g(rng) : 0.0);
    // The offset splits between the two columns, as stereoRectify splits the relative rotation.
    const StereoPixels px{xl - cx_est + 0.5 * dd, xr - cx_est - 0.5 * dd, 0.5 * (yl + yr) - cy_est};
    const auto q_est = triangulate(px, f_est, b_est);
    EXPECT_TRUE(q_est);
    Eigen::Matrix<double, 6, 1> w;
    for (int k = 0; k < 6; ++k) w(k) = g(rng);
    const Eigen::Matrix<double, 6, 1> dpose = lp * w;
    const Eigen::Matrix3d r_est = T.linear() * exp_so3(dpose.tail<3>());
    const Eigen::Vector3d c_est = T.translation() + T.linear() * dpose.head<3>();
    const Eigen::Vector3d e = r_est * q_est.value + c_est - p_world;
    acc += e * e.transpose();
  }
  return acc / n;
}

NoiseSetup large_sources() {
  NoiseSetup s;
  s.model.quantization_sigma_px = 1e-3;  // keeps the total definite when it is not under test
  s.model.calibration = {0.002, 6.0, 0.3, 0.25, 4.0};
  std::mt19937 rng(3);
  s.pose = random_pose_covariance(rng);
  return s;
}

double relative_difference(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return (a - b).norm() / b.norm();
}

// Tolerance of the Monte-Carlo comparisons: sampling error of a covariance from 1e5 draws is
// ≈ √(2/1e5) ≈ 0.5 %; the first-order model's linearization error at these noise levels ≲ 1 %.
constexpr double kMonteCarloTol = 0.03;
constexpr int kDraws = 100000;

class CovarianceTerm : public ::testing::TestWithParam<int> {};

TEST_P(CovarianceTerm, MatchesMonteCarloOfItsSource) {
  NoiseSetup s = large_sources();
  Sources on;
  std::mt19937 rng(100 + GetParam());
  const Eigen::Vector3d q(0.35, -0.2, 2.5);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = random_rotation(rng);
  T.translation() = Eigen::Vector3d(1.0, -2.0, 0.5);
  const auto terms = relative_covariance(q, kF, kB, s.model, s.detection, s.pose);
  ASSERT_TRUE(terms) << to_string(terms.error);
  Eigen::Matrix3d expected;
  const char* name = "";
  switch (GetParam()) {
    case 0:
      s.model.quantization_sigma_px = std::sqrt(1.0 / 12.0);
      on.quantization = true;
      expected = relative_covariance(q, kF, kB, s.model, s.detection, s.pose).value.quantization;
      name = "quantization";
      break;
    case 1:
      on.detection = true;
      expected = terms.value.detection;
      name = "detection";
      break;
    case 2: {
      // Each calibration parameter alone: zero the others in the model.
      on.row = true;
      s.model.calibration = {0.0, 0.0, 0.0, 0.25, 0.0};
      expected = relative_covariance(q, kF, kB, s.model, s.detection, s.pose).value.calibration;
      name = "row alignment";
      break;
    }
    case 3:
      on.baseline = true;
      s.model.calibration = {0.002, 0.0, 0.0, 0.0, 0.0};
      expected = relative_covariance(q, kF, kB, s.model, s.detection, s.pose).value.calibration;
      name = "baseline";
      break;
    case 4:
      on.focal = true;
      s.model.calibration = {0.0, 6.0, 0.0, 0.0, 0.0};
      expected = relative_covariance(q, kF, kB, s.model, s.detection, s.pose).value.calibration;
      name = "focal";
      break;
    case 5:
      on.disparity = true;
      s.model.calibration = {0.0, 0.0, 0.3, 0.0, 0.0};
      expected = relative_covariance(q, kF, kB, s.model, s.detection, s.pose).value.calibration;
      name = "disparity offset";
      break;
    case 6:
      on.principal = true;
      s.model.calibration = {0.0, 0.0, 0.0, 0.0, 4.0};
      expected = relative_covariance(q, kF, kB, s.model, s.detection, s.pose).value.calibration;
      name = "principal point";
      break;
    case 7:
      on.pose = true;
      expected = terms.value.pose;
      name = "pose";
      break;
    default:
      // Everything at once against the total.
      s.model.quantization_sigma_px = std::sqrt(1.0 / 12.0);
      on = {true, true, true, true, true, true, true, true};
      expected = relative_covariance(q, kF, kB, s.model, s.detection, s.pose).value.total;
      name = "all";
  }
  const Eigen::Matrix3d r = T.linear();
  const Eigen::Matrix3d expected_world = r * expected * r.transpose();
  const Eigen::Matrix3d empirical = monte_carlo(s, on, q, T, kDraws, rng);
  EXPECT_LT(relative_difference(empirical, expected_world), kMonteCarloTol)
      << name << "\nempirical\n"
      << empirical << "\nmodel\n"
      << expected_world;
}

INSTANTIATE_TEST_SUITE_P(EachSourceAndAll, CovarianceTerm, ::testing::Range(0, 9));

TEST(Covariance, QuantizationOnlyIsSeedModelAndTermsSumToTotal) {
  CovarianceModel m;  // σ_q = √(1/12), nothing else
  const Eigen::Vector3d q(0.4, 0.1, 3.0);
  const auto t = relative_covariance(q, kF, kB, m, {}, m.pose_covariance());
  ASSERT_TRUE(t);
  const Eigen::Matrix3d j = triangulation_jacobian(q, kF, kB);
  EXPECT_LT((t.value.total - j * j.transpose() / 12.0).norm(), 1e-15);
  EXPECT_TRUE(t.value.detection.isZero());
  EXPECT_TRUE(t.value.calibration.isZero());
  EXPECT_TRUE(t.value.pose.isZero());
  // On the axis at 3 m: σ_z = √2·√(1/12)·9/(0.2·643) = 0.028575 m.
  const auto axis = relative_covariance({0.0, 0.0, 3.0}, kF, kB, m, {}, m.pose_covariance());
  EXPECT_NEAR(std::sqrt(axis.value.total(2, 2)), std::sqrt(2.0 / 12.0) * 9.0 / (0.2 * 643.0),
              1e-12);

  NoiseSetup s = large_sources();
  const auto all = relative_covariance(q, kF, kB, s.model, s.detection, s.pose);
  ASSERT_TRUE(all);
  const auto& a = all.value;
  EXPECT_LT((a.quantization + a.detection + a.calibration + a.pose - a.total).norm(), 1e-15);
}

// The calibration error of a view as L·ε (ε ~ N(0, I₆), common to every view of a rig): L Lᵀ is
// the model's calibration term at random points; each column is the error of its parameter at
// +1σ, by triangulating the exact pixels with that parameter perturbed (finite difference, the
// linearisation error at 1σ of large σ's below 1e-3 relative); bad input is a named error.
TEST(Covariance, CalibrationSensitivityIsTheCalibrationTermAndItsColumnsArePerturbations) {
  const NoiseSetup s = large_sources();
  const auto& cal = s.model.calibration;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> lateral(-1.0, 1.0), depth(0.8, 5.0);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d q(lateral(rng), 0.5 * lateral(rng), depth(rng));
    const auto l = calibration_sensitivity(q, kF, kB, cal);
    ASSERT_TRUE(l);
    const auto t = relative_covariance(q, kF, kB, s.model, s.detection, s.pose);
    ASSERT_TRUE(t);
    EXPECT_LT((l.value * l.value.transpose() - t.value.calibration).norm(),
              1e-12 * t.value.calibration.norm())
        << i;
  }
  // Columns against perturbed triangulations at q = (0.3, -0.2, 2.5), each parameter at +σ/100
  // (scaled back by 100): the exact pixels, read with the perturbed calibration.
  const Eigen::Vector3d q(0.3, -0.2, 2.5);
  const auto l = calibration_sensitivity(q, kF, kB, cal);
  ASSERT_TRUE(l);
  const auto px = project(q, kF, kB).value;
  const double h = 0.01;
  const auto column = [&](double db, double df, double dd, double dcx, double dcy, double dr) {
    // Rows disagreeing by dr: the right row is dr lower, the mean row dr/2.
    const StereoPixels p{px.x_left_px - dcx + 0.5 * dd, px.x_right_px - dcx - 0.5 * dd,
                         px.y_px - dcy + 0.5 * dr};
    return Eigen::Vector3d((triangulate(p, kF + df, kB + db).value - q) / h);
  };
  const Eigen::Vector3d expected[] = {column(h * cal.baseline_sigma_m, 0, 0, 0, 0, 0),
                                      column(0, h * cal.focal_sigma_px, 0, 0, 0, 0),
                                      column(0, 0, h * cal.disparity_offset_sigma_px, 0, 0, 0),
                                      column(0, 0, 0, h * cal.principal_point_sigma_px, 0, 0),
                                      column(0, 0, 0, 0, h * cal.principal_point_sigma_px, 0),
                                      column(0, 0, 0, 0, 0, h * cal.row_alignment_sigma_px)};
  for (int k = 0; k < kCalibrationParameters; ++k) {
    // The sign of a column is a convention (ε is symmetric); its line is not.
    const Eigen::Vector3d c = l.value.col(k);
    const double err = std::min((c - expected[k]).norm(), (c + expected[k]).norm());
    EXPECT_LT(err, 1e-2 * expected[k].norm())
        << "parameter " << k << ": " << c.transpose() << " vs " << expected[k].transpose();
  }
  EXPECT_EQ(calibration_sensitivity({0.0, 0.0, -1.0}, kF, kB, cal).error,
            StereoError::kBehindCamera);
  EXPECT_EQ(calibration_sensitivity(q, 0.0, kB, cal).error, StereoError::kBadIntrinsics);
  CalibrationUncertainty bad = cal;
  bad.focal_sigma_px = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(calibration_sensitivity(q, kF, kB, bad).error, StereoError::kNonFinite);
  EXPECT_TRUE(calibration_sensitivity(q, kF, kB, CalibrationUncertainty{}).value.isZero());
}

TEST(Covariance, PoseTermByHand) {
  // Rotation noise only, σ_φ = 0.01 rad, target on the axis at 2 m: δp = −[q]× δφ =
  // (−2 δφ_y... ) → σ_x = σ_y = 2·0.01 = 0.02 m, nothing along the axis.
  CovarianceModel m;
  m.pose_orientation_sigma_rad = 0.01;
  const auto t = relative_covariance({0.0, 0.0, 2.0}, kF, kB, m, {}, m.pose_covariance());
  ASSERT_TRUE(t);
  EXPECT_NEAR(t.value.pose(0, 0), 4e-4, 1e-15);
  EXPECT_NEAR(t.value.pose(1, 1), 4e-4, 1e-15);
  EXPECT_NEAR(t.value.pose(2, 2), 0.0, 1e-15);
  // Position noise adds σ_p² on every axis, in any direction.
  m.pose_orientation_sigma_rad = 0.0;
  m.pose_position_sigma_m = 0.003;
  const auto p = relative_covariance({1.0, 0.5, 2.0}, kF, kB, m, {}, m.pose_covariance());
  EXPECT_LT((p.value.pose - 9e-6 * Eigen::Matrix3d::Identity()).norm(), 1e-18);
}

TEST(Covariance, WorldTransformByHand) {
  // The rig at c = (1, 2, 0.5) looking along world +x: optical z → world +x, x (right) → world
  // −y, y (down) → world −z. A target 2 m ahead on the axis: world (3, 2, 0.5); its depth
  // variance Σ_rig(z, z) is the world Σ(x, x), its lateral Σ_rig(x, x) the world Σ(y, y).
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  T.translation() = Eigen::Vector3d(1.0, 2.0, 0.5);
  const CovarianceModel m;
  const auto px = project({0.0, 0.0, 2.0}, kF, kB);
  const auto t = triangulate_in_world(px.value, kF, kB, m, {}, m.pose_covariance(), T);
  ASSERT_TRUE(t) << to_string(t.error);
  EXPECT_LT((t.value.p_world_m - Eigen::Vector3d(3.0, 2.0, 0.5)).norm(), 1e-12);
  EXPECT_NEAR(t.value.covariance_world_m2(0, 0), t.value.covariance_rig_m2(2, 2), 1e-18);
  EXPECT_NEAR(t.value.covariance_world_m2(1, 1), t.value.covariance_rig_m2(0, 0), 1e-18);
  EXPECT_NEAR(t.value.covariance_world_m2(2, 2), t.value.covariance_rig_m2(1, 1), 1e-18);
}

TEST(Covariance, DerivativesMatchNumericDifferentiationOverRandomPoints) {
  NoiseSetup s = large_sources();
  s.model.quantization_sigma_px = std::sqrt(1.0 / 12.0);
  std::mt19937 rng(21);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector3d q = random_point(rng);
    const auto d = relative_covariance_derivatives(q, kF, kB, s.model, s.detection, s.pose);
    ASSERT_TRUE(d) << to_string(d.error);
    const auto base = relative_covariance(q, kF, kB, s.model, s.detection, s.pose);
    EXPECT_LT((d.value.covariance - base.value.total).norm(), 1e-15 * base.value.total.norm());
    for (int k = 0; k < 3; ++k) {
      const double h = 1e-5 * q.norm();
      const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(k);
      const auto plus = relative_covariance(q + e, kF, kB, s.model, s.detection, s.pose);
      const auto minus = relative_covariance(q - e, kF, kB, s.model, s.detection, s.pose);
      const Eigen::Matrix3d numeric = (plus.value.total - minus.value.total) / (2 * h);
      // Scale: |Σ|/|q|, the size of a derivative of a quantity ~|Σ| over a length ~|q|.
      const double scale = std::max(numeric.norm(), base.value.total.norm() / q.norm());
      EXPECT_LT((d.value.d_covariance_dq[static_cast<std::size_t>(k)] - numeric).norm(),
                1e-6 * scale)
          << "trial " << i << " k = " << k << " q = " << q.transpose();
    }
  }
}

TEST(Covariance, DerivativesOfEachTermAlone) {
  // Each source alone (plus a tiny quantization term to keep Σ definite), so that an error in
  // one term's derivative cannot hide under a larger one.
  const NoiseSetup all = large_sources();
  std::mt19937 rng(22);
  for (int which = 0; which < 4; ++which) {
    NoiseSetup s;
    s.model.quantization_sigma_px = which == 0 ? 0.3 : 1e-3;
    s.detection = which == 1 ? all.detection : DetectionNoise{};
    if (which == 2) s.model.calibration = all.model.calibration;
    if (which == 3) s.pose = all.pose;
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector3d q = random_point(rng);
      const auto d = relative_covariance_derivatives(q, kF, kB, s.model, s.detection, s.pose);
      ASSERT_TRUE(d);
      for (int k = 0; k < 3; ++k) {
        const double h = 1e-5 * q.norm();
        const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(k);
        const Eigen::Matrix3d numeric =
            (relative_covariance(q + e, kF, kB, s.model, s.detection, s.pose).value.total -
             relative_covariance(q - e, kF, kB, s.model, s.detection, s.pose).value.total) /
            (2 * h);
        const double scale = std::max(numeric.norm(), d.value.covariance.norm() / q.norm());
        EXPECT_LT((d.value.d_covariance_dq[static_cast<std::size_t>(k)] - numeric).norm(),
                  1e-6 * scale)
            << "source " << which << " trial " << i << " k = " << k;
      }
    }
  }
}

TEST(Covariance, RigPoseCovarianceFromABodyPose) {
  // The exact rig pose error of a perturbed body pose, linearised numerically, against the
  // analytic conversion, for random bodies, offsets and covariances.
  std::mt19937 rng(31);
  std::normal_distribution<double> n;
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::Isometry3d T_wb = Eigen::Isometry3d::Identity(), T_br = Eigen::Isometry3d::Identity();
    T_wb.linear() = random_rotation(rng);
    T_wb.translation() = Eigen::Vector3d(n(rng), n(rng), n(rng));
    T_br.linear() = random_rotation(rng);
    T_br.translation() = 0.3 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    const Eigen::Isometry3d T_wr = T_wb * T_br;
    // (δc, δθ) in world → (δt, δφ) of the rig, exactly.
    const auto rig_error = [&](const Eigen::Matrix<double, 6, 1>& w) {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.linear() = exp_so3(w.tail<3>()) * T_wb.linear();
      T.translation() = T_wb.translation() + w.head<3>();
      const Eigen::Isometry3d T_wr2 = T * T_br;
      Eigen::Matrix<double, 6, 1> e;
      e.head<3>() = T_wr.linear().transpose() * (T_wr2.translation() - T_wr.translation());
      e.tail<3>() = log_so3(T_wr.linear().transpose() * T_wr2.linear());
      return e;
    };
    Eigen::Matrix<double, 6, 6> a;
    const double h = 1e-6;
    for (int k = 0; k < 6; ++k) {
      Eigen::Matrix<double, 6, 1> w = Eigen::Matrix<double, 6, 1>::Zero();
      w(k) = h;
      a.col(k) = (rig_error(w) - rig_error(-w)) / (2 * h);
    }
    const PoseCovariance world = random_pose_covariance(rng);
    const PoseCovariance expected = a * world * a.transpose();
    const PoseCovariance got = rig_pose_covariance_from_world(world, T_wr, T_wb.translation());
    EXPECT_LT((got - expected).norm(), 1e-6 * expected.norm()) << "trial " << trial;
  }
  // Isotropic noise of a body at the rig's own origin is the same isotropic noise in the rig.
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = random_rotation(rng);
  const PoseCovariance iso = isotropic_pose_covariance(0.01, 0.02);
  EXPECT_LT((rig_pose_covariance_from_world(iso, T, T.translation()) - iso).norm(), 1e-15);
}

TEST(Covariance, CheckCovarianceNamesSingularAndNonFinite) {
  EXPECT_EQ(check_covariance(Eigen::Matrix3d::Identity()), StereoError::kNone);
  EXPECT_EQ(check_covariance(Eigen::Matrix3d::Zero()), StereoError::kSingularCovariance);
  EXPECT_EQ(check_covariance(Eigen::Vector3d(1.0, 1.0, -1.0).asDiagonal()),
            StereoError::kSingularCovariance);
  EXPECT_EQ(check_covariance(Eigen::Vector3d(1.0, 1.0, 1e-13).asDiagonal()),
            StereoError::kSingularCovariance);
  EXPECT_EQ(check_covariance(Eigen::Vector3d(1.0, 1.0, 1e-11).asDiagonal()), StereoError::kNone);
  Eigen::Matrix3d asym = Eigen::Matrix3d::Identity();
  asym(0, 1) = 0.1;
  EXPECT_EQ(check_covariance(asym), StereoError::kSingularCovariance);
  Eigen::Matrix3d nan = Eigen::Matrix3d::Identity();
  nan(2, 2) = kNaN;
  EXPECT_EQ(check_covariance(nan), StereoError::kNonFinite);
  const Eigen::Vector3d v(1.0, 2.0, 3.0);
  EXPECT_EQ(check_covariance(v * v.transpose()), StereoError::kSingularCovariance);  // rank 1
}

TEST(Covariance, BadInputIsANamedErrorNeverANaN) {
  CovarianceModel m;
  const PoseCovariance p = m.pose_covariance();
  const Eigen::Vector3d q(0.0, 0.0, 2.0);
  const auto err = [&](const CovarianceModel& mm, const DetectionNoise& d, const PoseCovariance& pp,
                       const Eigen::Vector3d& qq, double f = kF, double b = kB) {
    const auto r = relative_covariance(qq, f, b, mm, d, pp);
    const auto rd = relative_covariance_derivatives(qq, f, b, mm, d, pp);
    EXPECT_EQ(r.error, rd.error);
    EXPECT_TRUE(r.value.total.isZero());
    EXPECT_TRUE(rd.value.covariance.isZero());
    return r.error;
  };
  EXPECT_EQ(err(m, {}, p, {0.0, 0.0, 0.0}), StereoError::kBehindCamera);
  EXPECT_EQ(err(m, {}, p, {0.0, 1.0, -3.0}), StereoError::kBehindCamera);
  EXPECT_EQ(err(m, {}, p, {kNaN, 0.0, 2.0}), StereoError::kNonFinite);
  EXPECT_EQ(err(m, {}, p, q, 0.0), StereoError::kBadIntrinsics);
  EXPECT_EQ(err(m, {}, p, q, kF, kNaN), StereoError::kBadIntrinsics);
  PoseCovariance pn = p;
  pn(3, 3) = kNaN;
  EXPECT_EQ(err(m, {}, pn, q), StereoError::kNonFinite);
  CovarianceModel mn = m;
  mn.calibration.focal_sigma_px = kNaN;
  EXPECT_EQ(err(mn, {}, p, q), StereoError::kNonFinite);
  EXPECT_EQ(err(m, {kNaN, 0, 0, 0}, p, q), StereoError::kNonFinite);
  // No noise at all: the covariance is zero, which no filter can invert.
  CovarianceModel zero;
  zero.quantization_sigma_px = 0.0;
  EXPECT_EQ(err(zero, {}, zero.pose_covariance(), q), StereoError::kSingularCovariance);
  // Baseline noise alone is rank one (along q).
  zero.calibration.baseline_sigma_m = 0.001;
  EXPECT_EQ(err(zero, {}, zero.pose_covariance(), q), StereoError::kSingularCovariance);

  // triangulate_in_world: a pose that is not finite or not a rotation, bad pixels.
  const StereoPixels px{10.0, -10.0, 0.0};
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  EXPECT_TRUE(triangulate_in_world(px, kF, kB, m, {}, p, T));
  T.translation().x() = kNaN;
  EXPECT_EQ(triangulate_in_world(px, kF, kB, m, {}, p, T).error, StereoError::kBadPose);
  T = Eigen::Isometry3d::Identity();
  T.linear() *= 2.0;
  EXPECT_EQ(triangulate_in_world(px, kF, kB, m, {}, p, T).error, StereoError::kBadPose);
  T.linear() = -Eigen::Matrix3d::Identity();  // a reflection
  EXPECT_EQ(triangulate_in_world(px, kF, kB, m, {}, p, T).error, StereoError::kBadPose);
  T = Eigen::Isometry3d::Identity();
  EXPECT_EQ(triangulate_in_world({10.0, 10.0, 0.0}, kF, kB, m, {}, p, T).error,
            StereoError::kNonPositiveDisparity);
  EXPECT_EQ(triangulate_in_world(px, kF, kB, zero, {}, zero.pose_covariance(), T).error,
            StereoError::kSingularCovariance);
  const auto bad = triangulate_in_world({kNaN, 0.0, 0.0}, kF, kB, m, {}, p, T);
  EXPECT_EQ(bad.error, StereoError::kNonFinite);
  EXPECT_TRUE(bad.value.p_world_m.isZero());
}

TEST(Covariance, ValidateNamesTheFieldAndTheRule) {
  using test::error_of;
  EXPECT_EQ(error_of<InvalidArgument>([] {
              DetectionNoise{-1.0, 0.0, 0.0, 0.0}.validate("stereo.ball");
            }),
            "stereo.ball.sigma_px = -1: must be >= 0");
  EXPECT_EQ(error_of<InvalidArgument>([] {
              DetectionNoise{0.1, 0.0, 0.0, 1.5}.validate();
            }),
            "detection_noise.left_right_correlation = 1.5: must be in [-1, 1]");
  CovarianceModel m;
  m.quantization_sigma_px = -0.1;
  m.calibration.focal_sigma_px = kNaN;
  EXPECT_EQ(error_of<InvalidArgument>([&] { m.validate("stereo_target"); }),
            "stereo_target.quantization_sigma_px = -0.1: must be >= 0\n"
            "stereo_target.calibration.focal_sigma_px = nan: must be finite\n"
            "stereo_target.calibration.focal_sigma_px = nan: must be >= 0");
  EXPECT_EQ(error_of<InvalidArgument>([] { CovarianceModel{}.validate(); }), "(nothing thrown)");
}

}  // namespace
}  // namespace encircle::stereo
