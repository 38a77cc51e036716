// Scale-drift signals (scale.hpp): camera height above the fitted floor plane, target height
// from its dynamic points, and the bounded low-gain correction factor.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "encircle/core/check.hpp"
#include "encircle/coslam/scale.hpp"

namespace encircle::coslam {
namespace {

// A map drifted by k: the camera 0.45·k above a floor of 400 points within 4 m, plus 25 %
// clutter (walls, objects) above half the camera height, 2 mm of noise.
std::vector<Eigen::Vector3d> drifted_scene(double k, std::mt19937_64& rng,
                                           const Eigen::Vector3d& c) {
  std::uniform_real_distribution<double> u(-3.5, 3.5), h(0.5 * 0.45 * k, 2.0);
  std::normal_distribution<double> n(0.0, 0.002);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 400; ++i) pts.emplace_back(c.x() + u(rng), c.y() + u(rng), n(rng));
  for (int i = 0; i < 100; ++i) pts.emplace_back(c.x() + u(rng), c.y() + u(rng), h(rng));
  return pts;
}

TEST(ScaleFromFloor, MeasuresTheDriftOverRandomScenes) {
  // Camera at 0.45·k over the floor: ratio = k. Noise 2 mm on 400 points: ±1 mm on the height
  // → ±0.3 % on k. Clutter above the camera's half height is not a floor candidate.
  constexpr double kTol = 0.005;
  std::mt19937_64 rng(91);
  std::uniform_real_distribution<double> kd(0.8, 1.25);
  ScaleCorrectionOptions o;
  for (int trial = 0; trial < 200; ++trial) {
    const double k = kd(rng);
    const Eigen::Vector3d c(1.0, -2.0, 0.45 * k);
    const auto pts = drifted_scene(k, rng, c);
    const ScaleMeasurement m = measure_scale_from_floor(c, pts, o);
    ASSERT_TRUE(m.ok) << m.failure;
    EXPECT_NEAR(m.ratio, k, kTol) << "trial " << trial;
    EXPECT_GE(m.num_points, 300);
  }
}

TEST(ScaleFromFloor, TiltedOrSparseFloorIsRejected) {
  ScaleCorrectionOptions o;
  const Eigen::Vector3d c(0.0, 0.0, 0.45);
  std::vector<Eigen::Vector3d> few{{1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  EXPECT_FALSE(measure_scale_from_floor(c, few, o).ok);
  // A "floor" tilted by 30° (> max_floor_tilt_rad = 0.2): z = 0.577·x.
  std::vector<Eigen::Vector3d> tilted;
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 20; ++j) {
      const double x = -0.6 + 0.03 * i, y = -1.0 + 0.1 * j;
      tilted.emplace_back(x, y, std::tan(0.5236) * x - 0.1);
    }
  }
  const ScaleMeasurement m = measure_scale_from_floor(c, tilted, o);
  EXPECT_FALSE(m.ok);
}

TEST(ScaleFromTarget, ExtentOverCoverageGivesTheDrift) {
  // Points uniform over the visible height [0, 0.86·k]: the 5 %–95 % quantile extent is
  // 0.9 · 0.86 · k, and coverage 0.9 is what the option assumes → ratio k.
  std::mt19937_64 rng(92);
  ScaleCorrectionOptions o;
  for (double k : {0.9, 1.0, 1.1}) {
    std::uniform_real_distribution<double> z(0.0, 0.86 * k);
    std::vector<Eigen::Vector3d> pts;
    for (int i = 0; i < 2000; ++i) pts.emplace_back(0.0, 0.0, z(rng));
    const ScaleMeasurement m = measure_scale_from_target(pts, o);
    ASSERT_TRUE(m.ok);
    EXPECT_NEAR(m.ratio, k, 0.01) << "k " << k;
  }
  std::vector<Eigen::Vector3d> few(5, Eigen::Vector3d::Zero());
  EXPECT_FALSE(measure_scale_from_target(few, o).ok);
}

TEST(ScaleCorrection, FactorIsBoundedLowGainAndHasADeadband) {
  ScaleCorrectionOptions o;  // gain 0.2, max step 1 %, deadband 0.3 %
  // k = 1.02: exp(−0.2·ln 1.02) = 0.996047.
  EXPECT_NEAR(scale_correction_factor(1.02, o), std::exp(-0.2 * std::log(1.02)), 1e-12);
  // k = 1.2: −0.2·ln 1.2 = −0.0365 → clipped to −ln 1.01 → 1/1.01.
  EXPECT_NEAR(scale_correction_factor(1.2, o), 1.0 / 1.01, 1e-12);
  EXPECT_NEAR(scale_correction_factor(0.8, o), 1.01, 1e-12);
  EXPECT_DOUBLE_EQ(scale_correction_factor(1.002, o), 1.0);
  EXPECT_DOUBLE_EQ(scale_correction_factor(std::nan(""), o), 1.0);
}

TEST(ScaleCorrection, RepeatedCorrectionsConvergeToTheTruth) {
  // The loop of measure → factor → rescale on a constant 8 % error: after n updates the error
  // is below 0.5 % (the deadband holds it within ±0.3 %).
  ScaleCorrectionOptions o;
  double k = 1.08;
  int n = 0;
  while (std::abs(k - 1.0) > 0.003 && n < 100) {
    k *= scale_correction_factor(k, o);
    ++n;
  }
  EXPECT_LT(std::abs(k - 1.0), 0.005);
  EXPECT_LT(n, 40);  // 1 % steps for ~6 updates, then the 0.2 gain: ≈ 25
}

TEST(ScaleCorrectionPlan, MedianOfTheCamerasFloorsAboutTheirCentroid) {
  // Three cameras over floors drifted by 1.05, 1.2 and 1.1: k is the median camera's (1.1,
  // within the floor fit's ±0.5 %), the factor is that k's, the pivot the mean of the centres.
  std::mt19937_64 rng(93);
  ScaleCorrectionOptions o;
  o.signal = ScaleSignal::kCameraHeight;
  ScaleInputs in;
  const double ks[] = {1.05, 1.2, 1.1};
  for (int c = 0; c < 3; ++c) {
    const Eigen::Vector3d centre(1.0 * c, -0.5 * c, 0.45 * ks[c]);
    in.camera_centres_world.push_back(centre);
    in.static_points_world.push_back(drifted_scene(ks[c], rng, centre));
  }
  const auto plan = plan_scale_correction(in, o);
  ASSERT_TRUE(plan.has_value());
  EXPECT_NEAR(plan->measured_ratio, 1.1, 0.005);
  EXPECT_DOUBLE_EQ(plan->factor, scale_correction_factor(plan->measured_ratio, o));
  EXPECT_LT(plan->factor, 1.0) << "a map too large shrinks";
  const Eigen::Vector3d centroid =
      (in.camera_centres_world[0] + in.camera_centres_world[1] + in.camera_centres_world[2]) / 3.0;
  EXPECT_LT((plan->pivot_world - centroid).norm(), 1e-12);
  EXPECT_EQ(plan->signal, ScaleSignal::kCameraHeight);

  // A camera without a usable floor does not vote: the two others' upper median (1.2).
  in.static_points_world[2].resize(10);
  const auto two = plan_scale_correction(in, o);
  ASSERT_TRUE(two.has_value());
  EXPECT_NEAR(two->measured_ratio, 1.2, 0.005);
}

TEST(ScaleCorrectionPlan, TargetSignalUsesTheDynamicPoints) {
  std::mt19937_64 rng(94);
  ScaleCorrectionOptions o;
  o.signal = ScaleSignal::kTargetHeight;
  ScaleInputs in;
  in.camera_centres_world = {Eigen::Vector3d(0.0, 0.0, 0.45), Eigen::Vector3d(2.0, 0.0, 0.45)};
  std::uniform_real_distribution<double> z(0.0, 0.86 * 0.9);
  for (int i = 0; i < 2000; ++i) in.target_points_world.emplace_back(1.0, 0.0, z(rng));
  const auto plan = plan_scale_correction(in, o);
  ASSERT_TRUE(plan.has_value());
  EXPECT_NEAR(plan->measured_ratio, 0.9, 0.01);
  EXPECT_GT(plan->factor, 1.0) << "a map too small grows";
  EXPECT_LT((plan->pivot_world - Eigen::Vector3d(1.0, 0.0, 0.45)).norm(), 1e-12);
}

TEST(ScaleCorrectionPlan, NothingToCorrect) {
  std::mt19937_64 rng(95);
  ScaleCorrectionOptions o;
  ScaleInputs in;
  const Eigen::Vector3d centre(0.0, 0.0, 0.45 * 1.1);
  in.camera_centres_world = {centre};
  in.static_points_world = {drifted_scene(1.1, rng, centre)};
  EXPECT_FALSE(plan_scale_correction(in, o).has_value()) << "signal none";
  o.signal = ScaleSignal::kCameraHeight;
  EXPECT_TRUE(plan_scale_correction(in, o).has_value());
  ScaleInputs no_camera;
  EXPECT_FALSE(plan_scale_correction(no_camera, o).has_value()) << "no camera tracks";
  ScaleInputs no_floor = in;
  no_floor.static_points_world[0].clear();
  EXPECT_FALSE(plan_scale_correction(no_floor, o).has_value()) << "nothing measured";
  ScaleInputs level;
  const Eigen::Vector3d at_height(0.0, 0.0, 0.45 * 1.001);
  level.camera_centres_world = {at_height};
  level.static_points_world = {drifted_scene(1.001, rng, at_height)};
  o.deadband = 0.02;  // the fit's ±0.5 % stays inside it
  EXPECT_FALSE(plan_scale_correction(level, o).has_value()) << "within the deadband";
}

TEST(ScaleOptions, ValidateNamesTheField) {
  ScaleCorrectionOptions o;
  o.gain = 0.0;
  try {
    o.validate();
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("coslam.scale.gain"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace encircle::coslam
