// Kalman fusion of triangulations (seed 001 §10; information form, research/nbv_hw_anchors.md
// §1.4): equivalence with the gain form, hand-worked fusions, consistency (NEES ~ χ²₃) by Monte
// Carlo, gating, process noise, and every bad input refused without touching the estimate.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "encircle/core/check.hpp"
#include "encircle/nbv/fusion.hpp"
#include "encircle/nbv/nbv.hpp"
#include "encircle/stereo/covariance.hpp"
#include "encircle/test/errors.hpp"

using namespace encircle;
using namespace encircle::nbv;

namespace {

const Time kT0 = Time::from_seconds(10.0);

Eigen::Matrix3d random_spd(std::mt19937& rng, double lo_m, double hi_m) {
  std::uniform_real_distribution<double> s(lo_m, hi_m), a(-1.0, 1.0);
  const Eigen::Matrix3d Q =
      Eigen::Quaterniond(Eigen::Vector4d(a(rng), a(rng), a(rng), a(rng)).normalized())
          .toRotationMatrix();
  const Eigen::Vector3d sd(s(rng), s(rng), s(rng));
  return Q * sd.cwiseAbs2().asDiagonal() * Q.transpose();
}

Eigen::Vector3d sample(std::mt19937& rng, const Eigen::Vector3d& mean, const Eigen::Matrix3d& cov) {
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Matrix3d L = cov.llt().matrixL();
  return mean + L * Eigen::Vector3d(n(rng), n(rng), n(rng));
}

}  // namespace

// Information form = gain form: x⁺ = x + K(z − x), K = P(P + R)⁻¹, P⁺ = (I − K)P, over 1000
// random pairs of covariances (0.1 mm to 5 cm standard deviations).
TEST(Fusion, InformationFormEqualsGainForm) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  FusionOptions o;
  o.gate = false;
  for (int trial = 0; trial < 1000; ++trial) {
    const Eigen::Matrix3d P = random_spd(rng, 1e-4, 0.05), R = random_spd(rng, 1e-4, 0.05);
    const Eigen::Vector3d x(u(rng), u(rng), u(rng)), z(u(rng), u(rng), u(rng));
    TargetFilter f(o);
    ASSERT_EQ(f.update(x, P, kT0), UpdateResult::kInitialised);
    ASSERT_EQ(f.update(z, R, kT0), UpdateResult::kFused);
    const Eigen::Matrix3d K = P * (P + R).inverse();
    const Eigen::Vector3d x_gain = x + K * (z - x);
    const Eigen::Matrix3d P_gain = (Eigen::Matrix3d::Identity() - K) * P;
    EXPECT_LT((f.position() - x_gain).norm(), 1e-9) << trial;
    EXPECT_LT((f.covariance() - P_gain).norm(), 1e-9 * P_gain.norm()) << trial;
    EXPECT_LT((f.information() * f.covariance() - Eigen::Matrix3d::Identity()).norm(), 1e-8);
  }
}

// Two views with the same covariance R = diag(4, 1, 9)·1e-4 m² at z1 = (1, 2, 3) and
// z2 = (1.02, 2, 3): the mean (1.01, 2, 3) with P = R/2; d² of the second = 0.02²/(2·4e-4) = 0.5.
TEST(Fusion, EqualCovariancesAverage) {
  const Eigen::Matrix3d R = Eigen::Vector3d(4e-4, 1e-4, 9e-4).asDiagonal();
  TargetFilter f;
  EXPECT_EQ(f.update({1.0, 2.0, 3.0}, R, kT0), UpdateResult::kInitialised);
  EXPECT_EQ(f.update({1.02, 2.0, 3.0}, R, kT0 + std::chrono::seconds(1)), UpdateResult::kFused);
  EXPECT_LT((f.position() - Eigen::Vector3d(1.01, 2.0, 3.0)).norm(), 1e-12);
  EXPECT_LT((f.covariance() - R / 2).norm(), 1e-15);
  EXPECT_NEAR(f.last_mahalanobis_sq(), 0.5, 1e-12);
  EXPECT_EQ(f.updates(), 2u);
}

// Seed 001 §10: two views 90° apart, each long in depth (σ_l = 3 cm) and narrow across
// (σ_w = 2 mm), fuse to an error "circular, equal to the width": per axis
// 1/(1/σ_l² + 1/σ_w²) = 1/(1111.1 + 250000) = 3.98230e-6 m² (σ = 1.9956 mm), and σ_w²/2 on the
// shared narrow axis.
TEST(Fusion, PerpendicularViewsFuseToTheWidth) {
  const double l2 = 0.03 * 0.03, w2 = 0.002 * 0.002;
  TargetFilter f;
  f.update(Eigen::Vector3d::Zero(), Eigen::Vector3d(l2, w2, w2).asDiagonal(), kT0);
  f.update(Eigen::Vector3d::Zero(), Eigen::Vector3d(w2, l2, w2).asDiagonal(), kT0);
  const double across = 1.0 / (1.0 / l2 + 1.0 / w2);
  EXPECT_NEAR(f.covariance()(0, 0), across, 1e-18);
  EXPECT_NEAR(f.covariance()(1, 1), across, 1e-18);
  EXPECT_NEAR(f.covariance()(2, 2), w2 / 2, 1e-18);
  EXPECT_NEAR(std::sqrt(across), 1.9956e-3, 1e-7);
}

// Consistency: observations drawn from their stated covariances give a fused NEES with mean 3
// (χ²₃). 4000 runs of 6 views each: the mean of 4000 χ²₃ has standard deviation √(6/4000) = 0.039,
// so [2.85, 3.15] is ±3.9σ. The d² of the innovations is χ²₃ too, so the default gate (the χ²₃
// 0.999 quantile, 16.27) refuses 0.1 % of good observations: 20 of 20000 expected, [5, 45] is
// ±5.6σ of a Poisson count.
TEST(Fusion, ConsistentWithTheStatedCovariances) {
  std::mt19937 rng(11);
  const Eigen::Vector3d truth(0.5, -1.0, 2.5);
  FusionOptions o;
  o.gate = false;
  double nees_sum = 0.0, d2_sum = 0.0;
  int d2_count = 0, beyond_gate = 0;
  const int kRuns = 4000;
  for (int run = 0; run < kRuns; ++run) {
    TargetFilter f(o);
    for (int view = 0; view < 6; ++view) {
      const Eigen::Matrix3d R = random_spd(rng, 2e-4, 0.03);
      const auto r = f.update(sample(rng, truth, R), R, kT0);
      ASSERT_TRUE(accepted(r)) << to_string(r);
      if (view > 0) {
        d2_sum += f.last_mahalanobis_sq(), ++d2_count;
        beyond_gate += f.last_mahalanobis_sq() > FusionOptions{}.gate_chi2;
      }
    }
    nees_sum += nees(f.position(), f.covariance(), truth);
  }
  EXPECT_GT(nees_sum / kRuns, 2.85);
  EXPECT_LT(nees_sum / kRuns, 3.15);
  EXPECT_NEAR(d2_sum / d2_count, 3.0, 0.1);  // 20000 samples: σ of the mean 0.017
  EXPECT_GE(beyond_gate, 5);
  EXPECT_LE(beyond_gate, 45);
}

// An observation 10σ away (d² = 100 > 16.27) is refused and the estimate kept; the third that
// agrees with the refused ones before it restarts the filter from their fusion
// (reinit_after_gated = 3): three alike observations, the covariance R/3.
TEST(Fusion, GatesOutliersThenReinitialises) {
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * 1e-6;  // σ = 1 mm
  TargetFilter f;
  f.update({0.0, 0.0, 2.0}, R, kT0);
  const Eigen::Vector3d far(0.0, 0.0, 2.0 + 10.0 * std::sqrt(2e-6));  // 10σ of S = 2R
  EXPECT_EQ(f.update(far, R, kT0), UpdateResult::kGated);
  EXPECT_NEAR(f.last_mahalanobis_sq(), 100.0, 1e-6);
  EXPECT_EQ(f.position(), Eigen::Vector3d(0.0, 0.0, 2.0));
  EXPECT_EQ(f.update(far, R, kT0), UpdateResult::kGated);
  EXPECT_EQ(f.gated_in_a_row(), 2);
  EXPECT_EQ(f.update(far, R, kT0), UpdateResult::kReinitialised);
  EXPECT_NEAR((f.position() - far).norm(), 0.0, 1e-12);
  EXPECT_NEAR((f.covariance() - R / 3.0).norm(), 0.0, 1e-15);
  EXPECT_EQ(f.gated_in_a_row(), 0);
  // gate off: fused instead
  FusionOptions o;
  o.gate = false;
  TargetFilter g(o);
  g.update({0.0, 0.0, 2.0}, R, kT0);
  EXPECT_EQ(g.update(far, R, kT0), UpdateResult::kFused);
}

// Outliers that do not agree with each other (10σ off the estimate, 10–14σ off one another, in
// different directions) are refused and never restart the filter; three that agree (within 1σ
// of each other) after them do, from their fusion.
TEST(Fusion, ScatteredOutliersNeverRestartTheFilter) {
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * 1e-6;  // σ = 1 mm
  const double k = 10.0 * std::sqrt(2e-6);                       // 10σ of S = 2R
  TargetFilter f;
  const Eigen::Vector3d x0(0.0, 0.0, 2.0);
  f.update(x0, R, kT0);
  const Eigen::Vector3d scattered[] = {{k, 0, 0}, {-k, 0, 0}, {0, k, 0}, {0, -k, 0}, {0, 0, k}};
  for (const auto& d : scattered) {
    EXPECT_EQ(f.update(x0 + d, R, kT0), UpdateResult::kGated);
    EXPECT_EQ(f.gated_in_a_row(), 1);  // each starts the run again
  }
  EXPECT_EQ(f.position(), x0);
  EXPECT_EQ(f.covariance(), R);
  const Eigen::Vector3d a = x0 + Eigen::Vector3d(0, 0, -k);
  const Eigen::Vector3d e(0.0005, 0.0, 0.0);  // 0.5 mm apart
  EXPECT_EQ(f.update(a + e, R, kT0), UpdateResult::kGated);
  EXPECT_EQ(f.update(a - e, R, kT0), UpdateResult::kGated);
  EXPECT_EQ(f.gated_in_a_row(), 2);
  EXPECT_EQ(f.update(a, R, kT0), UpdateResult::kReinitialised);
  EXPECT_NEAR((f.position() - a).norm(), 0.0, 1e-12);  // the mean of the three
  EXPECT_NEAR((f.covariance() - R / 3.0).norm(), 0.0, 1e-15);
}

// Random walk q = 1e-4 m²/s: 2 s after an update with P = 1e-4·I the prediction is 3e-4·I; fusing
// an observation with R = 3e-4·I then halves it (1.5e-4·I) and averages the positions.
TEST(Fusion, ProcessNoiseGrowsTheCovarianceBetweenViews) {
  FusionOptions o;
  o.process_noise_m2_per_s = 1e-4;
  TargetFilter f(o);
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  f.update({1.0, 0.0, 0.0}, 1e-4 * I, kT0);
  const Time t = kT0 + std::chrono::seconds(2);
  EXPECT_LT((f.predicted_covariance(t) - 3e-4 * I).norm(), 1e-18);
  EXPECT_EQ(f.update({1.01, 0.0, 0.0}, 3e-4 * I, t), UpdateResult::kFused);
  EXPECT_LT((f.covariance() - 1.5e-4 * I).norm(), 1e-16);
  EXPECT_NEAR(f.position().x(), 1.005, 1e-12);
}

// Bad input is refused with its reason and leaves the estimate as it was (no NaN can get in).
TEST(Fusion, BadInputIsRefusedAndChangesNothing) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * 1e-4;
  TargetFilter f;
  // a singular first observation does not initialise
  Eigen::Matrix3d rank2 = R;
  rank2(2, 2) = 0.0;
  EXPECT_EQ(f.update({0, 0, 1}, rank2, kT0), UpdateResult::kSingularCovariance);
  EXPECT_FALSE(f.initialised());
  ASSERT_EQ(f.update({0, 0, 1}, R, kT0), UpdateResult::kInitialised);
  const Eigen::Vector3d x = f.position();
  const Eigen::Matrix3d P = f.covariance();
  Eigen::Matrix3d asym = R;
  asym(0, 1) = 1e-5;
  Eigen::Matrix3d nan_cov = R;
  nan_cov(1, 1) = nan;
  Eigen::Matrix3d ill = R;
  ill(0, 0) = 1e-17;  // eigenvalue below 1e-14 m²
  EXPECT_EQ(f.update({nan, 0, 1}, R, kT0), UpdateResult::kNotFinite);
  EXPECT_EQ(f.update({0, 0, 1}, nan_cov, kT0), UpdateResult::kNotFinite);
  EXPECT_EQ(f.update({0, 0, 1}, rank2, kT0), UpdateResult::kSingularCovariance);
  EXPECT_EQ(f.update({0, 0, 1}, asym, kT0), UpdateResult::kSingularCovariance);
  EXPECT_EQ(f.update({0, 0, 1}, ill, kT0), UpdateResult::kSingularCovariance);
  EXPECT_EQ(f.update({0, 0, 1}, -R, kT0), UpdateResult::kSingularCovariance);
  EXPECT_EQ(f.update({0, 0, 1}, R, kT0 - std::chrono::seconds(1)), UpdateResult::kOutOfOrder);
  EXPECT_EQ(f.position(), x);
  EXPECT_EQ(f.covariance(), P);
  EXPECT_EQ(f.updates(), 1u);
  EXPECT_EQ(covariance_problem(asym, FusionOptions{}), "not symmetric");
  EXPECT_EQ(covariance_problem(nan_cov, FusionOptions{}), "not finite");
  EXPECT_NE(covariance_problem(rank2, FusionOptions{}).find("singular"), std::string::npos);
}

// P = diag(1e-4, 4e-4, 1e-6), error (1 cm, 2 cm, 1 mm): 1 + 1 + 1 = 3. A singular P gives NaN.
TEST(Fusion, NeesHandWorked) {
  const Eigen::Matrix3d P = Eigen::Vector3d(1e-4, 4e-4, 1e-6).asDiagonal();
  EXPECT_NEAR(nees({0.01, 0.02, 0.001}, P, Eigen::Vector3d::Zero()), 3.0, 1e-9);
  EXPECT_TRUE(
      std::isnan(nees(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Zero(), Eigen::Vector3d::Ones())));
}

TEST(Fusion, OptionsValidateNamesTheField) {
  FusionOptions o;
  o.process_noise_m2_per_s = -1.0;
  o.gate_chi2 = 0.0;
  const std::string e = test::error_of([&] { o.validate(); });
  EXPECT_NE(e.find("fusion.process_noise_m2_per_s = -1: must be >= 0"), std::string::npos) << e;
  EXPECT_NE(e.find("fusion.gate_chi2 = 0: must be > 0"), std::string::npos) << e;
}

namespace {

// A synthetic biased rig (seed 001 §9's rectified pair, f = 700 px, b = 0.20 m): each trial draws
// ONE calibration error (baseline, focal, disparity offset, cx, cy, row alignment, each from its
// σ) and keeps it for all views, as a real rig keeps its calibration. Each view projects the true
// target with the true (perturbed) rig, adds independent detection noise (σ_d per coordinate)
// and triangulates with the nominal calibration — nonlinear, as stereo_target does. The views
// are alike (a parked base: positions within ±3 cm, look ±1°, 1.6–1.7 m from the target), the
// case where an independent fusion divides the common error by the number of views.
struct BiasedRig {
  double f = 700.0, b = 0.20;
  stereo::CalibrationUncertainty cal{0.0005, 1.5, 0.15, 1.5, 0.0};  // b m, f, δd, c, row px
  double detection_sigma_px = 0.08;
  Eigen::Vector3d truth{3.0, 0.2, 0.6};
};

struct TrialResult {
  double nees_consider = 0.0, nees_independent = 0.0;
  std::vector<UpdateResult> consider_results;
};

TrialResult biased_rig_trial(const BiasedRig& rig, int views, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto& c = rig.cal;
  c.validate();
  // The rig's calibration error, one draw for all views (row alignment σ as a 6th parameter).
  const double db = c.baseline_sigma_m * n(rng), df = c.focal_sigma_px * n(rng);
  const double dd = c.disparity_offset_sigma_px * n(rng);
  const double dcx = c.principal_point_sigma_px * n(rng), dcy = c.principal_point_sigma_px * n(rng);
  const double dr = c.row_alignment_sigma_px * n(rng);
  stereo::CovarianceModel model;
  model.quantization_sigma_px = 0.0;
  model.calibration = c;
  const stereo::DetectionNoise det{rig.detection_sigma_px, 0.0, 0.04, 0.0};
  const stereo::PoseCovariance no_pose = stereo::PoseCovariance::Zero();
  FusionOptions consider_o, independent_o;
  consider_o.gate = independent_o.gate = false;
  independent_o.consider_calibration = false;
  TargetFilter consider(consider_o), independent(independent_o);
  TrialResult out;
  for (int v = 0; v < views; ++v) {
    const Eigen::Vector3d centre(1.35 + 0.03 * u(rng), 0.03 * u(rng), 0.45);
    const double yaw =
        std::atan2(rig.truth.y() - centre.y(), rig.truth.x() - centre.x()) + 0.0175 * u(rng);
    const Eigen::Isometry3d T = level_rig_pose(centre, yaw);
    const Eigen::Vector3d q = T.linear().transpose() * (rig.truth - T.translation());
    // The true rig's pixels (relative to the nominal principal point), then detection noise.
    const auto px = stereo::project(q, rig.f + df, rig.b + db).value;
    const double ny = rig.detection_sigma_px * n(rng);
    const stereo::StereoPixels seen{
        px.x_left_px + dcx + 0.5 * dd + rig.detection_sigma_px * n(rng),
        px.x_right_px + dcx - 0.5 * dd + rig.detection_sigma_px * n(rng),
        px.y_px + dcy + 0.5 * dr + ny / std::sqrt(2.0)};  // the mean row of two detections
    const auto t = stereo::triangulate_in_world(seen, rig.f, rig.b, model, det, no_pose, T);
    EXPECT_TRUE(t) << to_string(t.error);
    const auto l = stereo::calibration_sensitivity(t.value.p_rig_m, rig.f, rig.b, c);
    EXPECT_TRUE(l);
    const ConsiderSensitivity L = T.linear() * l.value;
    const Time stamp = kT0 + std::chrono::milliseconds(100 * v);
    out.consider_results.push_back(
        consider.update(t.value.p_world_m, t.value.covariance_world_m2, stamp, L));
    independent.update(t.value.p_world_m, t.value.covariance_world_m2, stamp, L);
  }
  out.nees_consider = nees(consider.position(), consider.covariance(), rig.truth);
  out.nees_independent = nees(independent.position(), independent.covariance(), rig.truth);
  return out;
}

}  // namespace

// The consider filter is consistent where the independent fusion is not: 2000 trials of 20 alike
// views from a rig with a calibration error drawn once per trial. The mean of 2000 χ²₃ has
// σ = √(6/2000) = 0.055, so [2.75, 3.25] is ±4.5σ (the model is first order: at these σ's the
// linearisation is far below that). The independent fusion of the same views (the old fusion:
// L Lᵀ divided by 20) is far above the band — the test fails on it.
TEST(Fusion, CommonCalibrationErrorIsConsideredNotAveraged) {
  std::mt19937 rng(17);
  const BiasedRig rig;
  const int kTrials = 2000, kViews = 20;
  double consider_sum = 0.0, independent_sum = 0.0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const TrialResult r = biased_rig_trial(rig, kViews, rng);
    for (const auto u : r.consider_results) ASSERT_TRUE(accepted(u)) << to_string(u);
    consider_sum += r.nees_consider;
    independent_sum += r.nees_independent;
  }
  const double consider_mean = consider_sum / kTrials, independent_mean = independent_sum / kTrials;
  EXPECT_GT(consider_mean, 2.75);
  EXPECT_LT(consider_mean, 3.25);
  EXPECT_GT(independent_mean, 6.0);  // the old fusion over-trusts the alike views
  std::printf(
      "biased rig, %d trials of %d alike views: NEES mean %.2f consider, %.2f independent\n",
      kTrials, kViews, consider_mean, independent_mean);
}

// The floor: n identical views with a purely common error (R_v tiny) fuse to P → L Lᵀ (the
// calibration error cannot be averaged), where the independent fusion gives R/n. With L = 0 the
// consider filter is the information filter bit for bit.
TEST(Fusion, ConsiderFilterKeepsTheCalibrationFloor) {
  const Eigen::Matrix3d Rv = Eigen::Vector3d(1e-8, 2e-8, 4e-8).asDiagonal();
  ConsiderSensitivity L = ConsiderSensitivity::Zero();
  L(0, 0) = 1e-3;
  L(2, 1) = 2e-3;
  L(1, 3) = 5e-4;
  const Eigen::Matrix3d LLt = L * L.transpose();
  const Eigen::Matrix3d R = Rv + LLt;
  FusionOptions o;
  o.gate = false;
  TargetFilter f(o);
  for (int i = 0; i < 50; ++i) {
    ASSERT_TRUE(accepted(f.update({1.0, 2.0, 3.0}, R, kT0, L)));
  }
  // P = L Lᵀ + R_v/50 exactly for identical views (the batch estimate of a common error).
  EXPECT_LT((f.covariance() - (LLt + Rv / 50.0)).norm(), 1e-9 * LLt.norm());
  EXPECT_LT((f.calibration_correlation() - L).norm(), 1e-9 * L.norm());
  FusionOptions ind = o;
  ind.consider_calibration = false;
  TargetFilter g(ind);
  for (int i = 0; i < 50; ++i) g.update({1.0, 2.0, 3.0}, R, kT0, L);
  EXPECT_LT((g.covariance() - R / 50.0).norm(), 1e-9 * R.norm());

  // L = 0: the same numbers as the information filter.
  std::mt19937 rng(3);
  TargetFilter a(o), b(o);
  for (int i = 0; i < 10; ++i) {
    const Eigen::Matrix3d Ri = random_spd(rng, 1e-3, 0.02);
    const Eigen::Vector3d z = sample(rng, Eigen::Vector3d(1, 2, 3), Ri);
    a.update(z, Ri, kT0);
    b.update(z, Ri, kT0, ConsiderSensitivity::Zero());
  }
  EXPECT_EQ(a.position(), b.position());
  EXPECT_EQ(a.covariance(), b.covariance());
}

// A sensitivity larger than the covariance it is part of (R − L Lᵀ not positive definite: the
// planner's calibration σ's exceed those the triangulation used) is refused by name; a non-finite
// L is refused as not finite; neither changes the estimate.
TEST(Fusion, CalibrationSensitivityBeyondTheCovarianceIsRefused) {
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() * 1e-6;
  ConsiderSensitivity L = ConsiderSensitivity::Zero();
  L(0, 0) = 2e-3;  // (2 mm)² > 1 mm²
  TargetFilter f;
  EXPECT_EQ(f.update({0, 0, 1}, R, kT0, L), UpdateResult::kCalibrationExceedsCovariance);
  EXPECT_FALSE(f.initialised());
  ASSERT_EQ(f.update({0, 0, 1}, R, kT0), UpdateResult::kInitialised);
  ConsiderSensitivity nan_l = ConsiderSensitivity::Zero();
  nan_l(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(f.update({0, 0, 1}, R, kT0, nan_l), UpdateResult::kNotFinite);
  EXPECT_EQ(f.update({0, 0, 1}, R, kT0, L), UpdateResult::kCalibrationExceedsCovariance);
  EXPECT_EQ(f.updates(), 1u);
  EXPECT_STREQ(to_string(UpdateResult::kCalibrationExceedsCovariance),
               "calibration_exceeds_covariance");
}
