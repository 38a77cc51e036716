// Per-instant metrics, worked by hand. Defaults: camera 640×480, f = 643 px, mounted looking 90°
// CCW from the heading at 0.45 m; target 0.86 m tall; desired ratio 0.6; θ̂_N = 30°.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "encircle/core/check.hpp"
#include "encircle/metrics/instant.hpp"

namespace encircle::metrics {
namespace {

constexpr double kAngleTol = 1e-9;
constexpr double kRatioTol = 1e-9;
constexpr double kDistTol = 1e-9;
// d̂_T = f·H / (ratio · image height) = 643 · 0.86 / (0.6 · 480) = 552.98 / 288 = 1.920069 m
// (seed 000 eq. 3; the paper rounds it to 1.92 m).
constexpr double kDesiredDistanceM = 643.0 * 0.86 / 288.0;

RobotSnapshot robot(const std::string& name, double x, double y, double yaw) {
  RobotSnapshot r;
  r.name = name;
  r.base_truth = {x, y, yaw};
  return r;
}

Snapshot one_robot(double x, double y, double yaw, geometry::Pose2D target = {0.0, 0.0, 0.0}) {
  Snapshot s;
  s.stamp = Time::from_seconds(1.0);
  s.robots.push_back(robot("r1", x, y, yaw));
  s.target_truth = target;
  return s;
}

TEST(InstantMetrics, YawErrorIsZeroWhenTheCameraLooksAtTheTarget) {
  // Robot at (0, −2) heading +x: the camera looks +y, straight at the target at the origin.
  const InstantMetrics m = compute_instant(one_robot(0.0, -2.0, 0.0), MetricsOptions{});
  EXPECT_NEAR(m.robots[0].yaw_error_rad, 0.0, kAngleTol);
}

TEST(InstantMetrics, YawErrorIsNegativeWhenTheTargetIsRightOfTheAxis) {
  // Same robot, target at (1, 0): bearing atan2(2, 1) = 63.435°, optical axis 90° →
  // error = −atan(1/2) = −26.565° (target right of the axis, camera must turn clockwise).
  const InstantMetrics m =
      compute_instant(one_robot(0.0, -2.0, 0.0, {1.0, 0.0, 0.0}), MetricsOptions{});
  EXPECT_NEAR(m.robots[0].yaw_error_rad, -std::atan(0.5), kAngleTol);
}

TEST(InstantMetrics, YawErrorWrapsAcrossPi) {
  // Heading π (camera looks −y), target straight ahead of the camera's back: bearing +90°,
  // axis −90° → difference 180°, wrapped to +π (the (−π, π] convention).
  const InstantMetrics m = compute_instant(one_robot(0.0, -2.0, kPi), MetricsOptions{});
  EXPECT_NEAR(m.robots[0].yaw_error_rad, kPi, kAngleTol);
}

TEST(InstantMetrics, RatioIsDesiredAtTheDesiredDistance) {
  // Depth d̂_T: 643 · 0.86 / d̂_T = 288 px; 288 / 480 = 0.6 → error 0.
  const InstantMetrics m =
      compute_instant(one_robot(0.0, -kDesiredDistanceM, 0.0), MetricsOptions{});
  EXPECT_NEAR(m.robots[0].ratio, 0.6, kRatioTol);
  EXPECT_NEAR(m.robots[0].ratio_error, 0.0, kRatioTol);
}

TEST(InstantMetrics, RatioAtThePapersRoundedDistance) {
  // Depth 1.92 m: 552.98 / 1.92 = 288.0104 px → ratio 0.600022, error 2.17e-5.
  const InstantMetrics m = compute_instant(one_robot(0.0, -1.92, 0.0), MetricsOptions{});
  EXPECT_NEAR(m.robots[0].ratio_error, 552.98 / 1.92 / 480.0 - 0.6, kRatioTol);
  EXPECT_NEAR(m.robots[0].ratio_error, 2.17e-5, 1e-7);
}

TEST(InstantMetrics, RatioErrorIsPositiveWhenTooClose) {
  // Depth d̂_T / 2: ratio doubles to 1.2 → error +0.6.
  const InstantMetrics m =
      compute_instant(one_robot(0.0, -kDesiredDistanceM / 2, 0.0), MetricsOptions{});
  EXPECT_NEAR(m.robots[0].ratio_error, 0.6, kRatioTol);
}

TEST(InstantMetrics, TargetBehindTheCameraHasRatioZero) {
  // Heading π: the camera looks −y, away from the target → not in the image, ratio 0, error −0.6.
  const InstantMetrics m = compute_instant(one_robot(0.0, -1.92, kPi), MetricsOptions{});
  EXPECT_EQ(m.robots[0].ratio, 0.0);
  EXPECT_NEAR(m.robots[0].ratio_error, -0.6, kRatioTol);
}

TEST(InstantMetrics, EstimatedRatioUsesDepthAlongTheOpticalAxis) {
  // Estimated target centre at (0.5, 0, 0.43) seen from an estimated camera at (0, −d̂_T) looking
  // +y: its depth along the axis is still d̂_T (the 0.5 m offset is sideways), so the estimated
  // ratio is 643 · 0.86 / d̂_T / 480 = 0.6, although the distance is sqrt(d̂_T² + 0.5²) m.
  Snapshot s = one_robot(0.0, -kDesiredDistanceM, 0.0);
  s.robots[0].base_estimate = geometry::Pose2D{0.0, -kDesiredDistanceM, 0.0};
  s.target_estimate = TargetEstimate{{0.5, 0.0, 0.43}, 0.86, TargetTrack::kTracking};
  const InstantMetrics m = compute_instant(s, MetricsOptions{});
  EXPECT_NEAR(m.robots[0].est_ratio, 0.6, kRatioTol);
  EXPECT_NEAR(m.robots[0].est_ratio_error, 0.0, kRatioTol);
  // Its yaw error: bearing atan2(d̂_T, 0.5) vs axis 90° → −atan(0.5 / d̂_T).
  EXPECT_NEAR(m.robots[0].est_yaw_error_rad, -std::atan(0.5 / kDesiredDistanceM), kAngleTol);
  EXPECT_NEAR(m.target_position_error_m, 0.5, kDistTol);
}

TEST(InstantMetrics, EstimatedRatioUsesTheEstimatedHeightWhenAsked) {
  // H = 0.43 m estimated (half the truth) at depth d̂_T → ratio 0.3 → error −0.3.
  Snapshot s = one_robot(0.0, -kDesiredDistanceM, 0.0);
  s.robots[0].base_estimate = geometry::Pose2D{0.0, -kDesiredDistanceM, 0.0};
  s.target_estimate = TargetEstimate{{0.0, 0.0, 0.43}, 0.43, TargetTrack::kTracking};
  MetricsOptions o;
  o.use_estimated_target_height = true;
  EXPECT_NEAR(compute_instant(s, o).robots[0].est_ratio_error, -0.3, kRatioTol);
  o.use_estimated_target_height = false;  // a priori 0.86 m: ratio 0.6
  EXPECT_NEAR(compute_instant(s, o).robots[0].est_ratio_error, 0.0, kRatioTol);
}

TEST(InstantMetrics, NoEstimateGivesNaNEstimateMetrics) {
  Snapshot s = one_robot(0.0, -1.92, 0.0);
  s.robots[0].base_estimate = geometry::Pose2D{0.0, -1.92, 0.0};
  s.target_estimate = TargetEstimate{};  // kNeverSeen
  const InstantMetrics m = compute_instant(s, MetricsOptions{});
  EXPECT_TRUE(std::isnan(m.robots[0].est_yaw_error_rad));
  EXPECT_TRUE(std::isnan(m.robots[0].est_ratio_error));
  EXPECT_TRUE(std::isnan(m.target_position_error_m));
  EXPECT_NEAR(m.robots[0].position_error_m, 0.0, kDistTol);  // the robot pose estimate exists
}

Snapshot pair_around_target(double angle_deg, double radius_m) {
  // Robots at −90° ± angle/2 on a circle around the target at the origin.
  Snapshot s;
  s.stamp = Time::from_seconds(2.0);
  const double a = deg_to_rad(angle_deg / 2.0);
  s.robots.push_back(
      robot("r1", radius_m * std::cos(-kPi / 2 - a), radius_m * std::sin(-kPi / 2 - a), 0.0));
  s.robots.push_back(
      robot("r2", radius_m * std::cos(-kPi / 2 + a), radius_m * std::sin(-kPi / 2 + a), 0.0));
  return s;
}

TEST(InstantMetrics, NeighboursFifteenDegreesEitherSideAreThirtyDegreesApart) {
  // Robots at −90° ± 15° around the target: subtended angle 30° = θ̂_N → neighbour error 0.
  const InstantMetrics m = compute_instant(pair_around_target(30.0, 2.0), MetricsOptions{});
  EXPECT_NEAR(m.robots[0].neighbour_angle_rad, deg_to_rad(30.0), kAngleTol);
  EXPECT_NEAR(m.robots[0].neighbour_error_rad, 0.0, kAngleTol);
  EXPECT_NEAR(m.robots[1].neighbour_error_rad, 0.0, kAngleTol);
  EXPECT_EQ(m.robots[0].neighbour, "r2");
}

TEST(InstantMetrics, NeighbourErrorIsAngleMinusDesired) {
  // 90° apart → error 90° − 30° = 60°; 10° apart → −20° (too close).
  EXPECT_NEAR(compute_instant(pair_around_target(90.0, 2.0), MetricsOptions{})
                  .robots[0]
                  .neighbour_error_rad,
              deg_to_rad(60.0), kAngleTol);
  EXPECT_NEAR(compute_instant(pair_around_target(10.0, 2.0), MetricsOptions{})
                  .robots[0]
                  .neighbour_error_rad,
              deg_to_rad(-20.0), kAngleTol);
}

TEST(InstantMetrics, NeighbourAngleDoesNotDependOnRadius) {
  // r1 at radius 2 at −105°, r2 at radius 4 at −75°: still 30° at the target.
  Snapshot s;
  s.robots.push_back(
      robot("r1", 2.0 * std::cos(deg_to_rad(-105)), 2.0 * std::sin(deg_to_rad(-105)), 0.0));
  s.robots.push_back(
      robot("r2", 4.0 * std::cos(deg_to_rad(-75)), 4.0 * std::sin(deg_to_rad(-75)), 0.0));
  EXPECT_NEAR(compute_instant(s, MetricsOptions{}).robots[0].neighbour_angle_rad, deg_to_rad(30.0),
              kAngleTol);
}

TEST(InstantMetrics, ClosestNeighbourIsChosenWithoutAnAssignment) {
  // r1 (0,−2), r2 (0.5,−2) at 0.5 m, r3 (−2, 0) farther: r1's neighbour is r2, r3's is r1
  // (|r3−r1| = 2.83 m < |r3−r2| = 3.20 m).
  Snapshot s;
  s.robots = {robot("r1", 0.0, -2.0, 0.0), robot("r2", 0.5, -2.0, 0.0),
              robot("r3", -2.0, 0.0, 0.0)};
  const InstantMetrics m = compute_instant(s, MetricsOptions{});
  EXPECT_EQ(m.robots[0].neighbour, "r2");
  EXPECT_EQ(m.robots[1].neighbour, "r1");
  EXPECT_EQ(m.robots[2].neighbour, "r1");
  // r3 and r1 subtend 90° at the target → error 60°.
  EXPECT_NEAR(m.robots[2].neighbour_error_rad, deg_to_rad(60.0), kAngleTol);
}

TEST(InstantMetrics, AssignedNeighbourOverridesTheClosest) {
  Snapshot s;
  s.robots = {robot("r1", 0.0, -2.0, 0.0), robot("r2", 0.5, -2.0, 0.0),
              robot("r3", -2.0, 0.0, 0.0)};
  MetricsOptions o;
  o.neighbour_of = {{"r1", "r3"}};
  const InstantMetrics m = compute_instant(s, o);
  EXPECT_EQ(m.robots[0].neighbour, "r3");
  EXPECT_NEAR(m.robots[0].neighbour_error_rad, deg_to_rad(60.0), kAngleTol);
  EXPECT_EQ(m.robots[1].neighbour, "r1");  // r2 has no assignment: closest
}

TEST(InstantMetrics, NoNeighbourWithoutFallback) {
  MetricsOptions o;
  o.closest_neighbour_fallback = false;
  const InstantMetrics m = compute_instant(pair_around_target(30.0, 2.0), o);
  EXPECT_TRUE(m.robots[0].neighbour.empty());
  EXPECT_TRUE(std::isnan(m.robots[0].neighbour_error_rad));
}

TEST(InstantMetrics, EstimatedNeighbourErrorUsesEstimates) {
  // Truth 30° apart; estimates put them 60° apart about the estimated target → est error 30°.
  Snapshot s = pair_around_target(30.0, 2.0);
  const double a = deg_to_rad(30.0);
  s.robots[0].base_estimate =
      geometry::Pose2D{2.0 * std::cos(-kPi / 2 - a), 2.0 * std::sin(-kPi / 2 - a), 0.0};
  s.robots[1].base_estimate =
      geometry::Pose2D{2.0 * std::cos(-kPi / 2 + a), 2.0 * std::sin(-kPi / 2 + a), 0.0};
  s.target_estimate = TargetEstimate{{0.0, 0.0, 0.43}, 0.86, TargetTrack::kTracking};
  const InstantMetrics m = compute_instant(s, MetricsOptions{});
  EXPECT_NEAR(m.robots[0].neighbour_error_rad, 0.0, kAngleTol);
  EXPECT_NEAR(m.robots[0].est_neighbour_error_rad, deg_to_rad(30.0), kAngleTol);
}

TEST(InstantMetrics, CountsCamerasThatSeeTheWholeTarget) {
  // r1 at the desired distance looking at the target sees it whole (288 px tall of 480, centred);
  // r2 looks away (heading π at (0, −1.92)); r3 at (0, −0.5) is too close (ratio 2.3: cut off).
  Snapshot s;
  s.robots = {robot("r1", 0.0, -1.92, 0.0), robot("r2", 1.0, -1.92, kPi),
              robot("r3", 0.0, -0.5, 0.0)};
  const InstantMetrics m = compute_instant(s, MetricsOptions{});
  EXPECT_TRUE(m.robots[0].sees_whole_target);
  EXPECT_FALSE(m.robots[1].sees_whole_target);
  EXPECT_FALSE(m.robots[2].sees_whole_target);
  EXPECT_EQ(m.cameras_seeing_target, 1);
}

TEST(InstantMetrics, ClosestApproaches) {
  // Robots at (0, −2) and (3, 2): 5 m apart (3-4-5). Target at the origin: 2 m and sqrt(13) m.
  // Room [−5, 5]²: r1 is 3 m from the wall y = −5, r2 2 m from x = 5 → min 2 m.
  Snapshot s;
  s.robots = {robot("r1", 0.0, -2.0, 0.0), robot("r2", 3.0, 2.0, 0.0)};
  MetricsOptions o;
  o.room = geometry::Room{-5.0, 5.0, -5.0, 5.0};
  const InstantMetrics m = compute_instant(s, o);
  EXPECT_NEAR(m.min_robot_robot_distance_m, 5.0, kDistTol);
  EXPECT_NEAR(m.min_robot_target_distance_m, 2.0, kDistTol);
  EXPECT_NEAR(m.robots[1].target_distance_m, std::sqrt(13.0), kDistTol);
  EXPECT_NEAR(m.robots[0].wall_distance_m, 3.0, kDistTol);
  EXPECT_NEAR(m.min_robot_wall_distance_m, 2.0, kDistTol);
}

TEST(InstantMetrics, OneRobotHasNoRobotRobotDistanceAndNoRoomNoWallDistance) {
  const InstantMetrics m = compute_instant(one_robot(0.0, -2.0, 0.0), MetricsOptions{});
  EXPECT_TRUE(std::isnan(m.min_robot_robot_distance_m));
  EXPECT_TRUE(std::isnan(m.min_robot_wall_distance_m));
  EXPECT_TRUE(std::isnan(m.robots[0].neighbour_error_rad));
}

TEST(InstantMetrics, OutsideTheRoomIsNegativeWallDistance) {
  // (6, −2) in [−5, 5]²: 1 m beyond the wall x = 5.
  MetricsOptions o;
  o.room = geometry::Room{-5.0, 5.0, -5.0, 5.0};
  EXPECT_NEAR(compute_instant(one_robot(6.0, -2.0, 0.0), o).robots[0].wall_distance_m, -1.0,
              kDistTol);
}

TEST(InstantMetrics, ControllerDiagnosticsArePassedThrough) {
  Snapshot s = one_robot(0.0, -2.0, 0.0);
  s.robots[0].controller = ControllerDiagnostics{0.1, -0.02, 0.3};
  const InstantMetrics m = compute_instant(s, MetricsOptions{});
  EXPECT_EQ(m.robots[0].controller.yaw_error_rad, 0.1);
  EXPECT_EQ(m.robots[0].controller.ratio_error, -0.02);
  EXPECT_EQ(m.robots[0].controller.neighbour_error_rad, 0.3);
}

TEST(InstantMetrics, PerfectEstimatesReproduceTruthOverRandomPoses) {
  // Property: estimates equal to the truth give the truth's yaw / ratio / neighbour errors; a robot
  // on a circle of radius d facing tangentially (camera at the target) has yaw error 0 and ratio
  // f·H / (d · 480). 1000 seeded trials.
  constexpr int kTrials = 1000;
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> pos(-3.0, 3.0), ang(-kPi, kPi), rad(1.0, 4.0);
  for (int i = 0; i < kTrials; ++i) {
    Snapshot s;
    s.target_truth = {pos(rng), pos(rng), ang(rng)};
    s.target_estimate = TargetEstimate{
        {s.target_truth.x_m, s.target_truth.y_m, 0.43}, 0.86, TargetTrack::kTracking};
    for (int k = 0; k < 2; ++k) {
      const double phi = ang(rng), d = rad(rng);
      RobotSnapshot r = robot("r" + std::to_string(k), s.target_truth.x_m + d * std::cos(phi),
                              s.target_truth.y_m + d * std::sin(phi), wrap_angle(phi + kPi / 2));
      r.base_estimate = r.base_truth;
      s.robots.push_back(r);
    }
    const InstantMetrics m = compute_instant(s, MetricsOptions{});
    for (int k = 0; k < 2; ++k) {
      const RobotMetrics& rm = m.robots[k];
      const double d = rm.target_distance_m;
      ASSERT_NEAR(rm.yaw_error_rad, 0.0, 1e-9) << "trial " << i;
      ASSERT_NEAR(rm.ratio, 643.0 * 0.86 / (d * 480.0), 1e-9) << "trial " << i;
      ASSERT_NEAR(rm.est_yaw_error_rad, rm.yaw_error_rad, 1e-9) << "trial " << i;
      ASSERT_NEAR(rm.est_ratio_error, rm.ratio_error, 1e-9) << "trial " << i;
      ASSERT_NEAR(rm.est_neighbour_error_rad, rm.neighbour_error_rad, 1e-9) << "trial " << i;
    }
  }
}

TEST(InstantMetrics, YawErrorFollowsAHeadingRotation) {
  // Property: rotating the robot by δ (about its centre, camera on the axis) changes the yaw error
  // by −δ, wrapped. 1000 seeded trials.
  constexpr int kTrials = 1000;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ang(-kPi, kPi);
  for (int i = 0; i < kTrials; ++i) {
    const double phi = ang(rng), delta = ang(rng);
    const double x = 2.0 * std::cos(phi), y = 2.0 * std::sin(phi);
    const InstantMetrics m =
        compute_instant(one_robot(x, y, phi + kPi / 2 + delta), MetricsOptions{});
    ASSERT_NEAR(std::abs(angle_diff(m.robots[0].yaw_error_rad, -delta)), 0.0, 1e-9)
        << "trial " << i;
  }
}

TEST(InstantMetricsValidation, DuplicateRobotNamesAreRejected) {
  Snapshot s = pair_around_target(30.0, 2.0);
  s.robots[1].name = "r1";
  try {
    compute_instant(s, MetricsOptions{});
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("robots[1] ('r1').name: duplicate"), std::string::npos)
        << e.what();
  }
}

TEST(InstantMetricsValidation, NonFinitePoseIsRejectedNamingTheRobot) {
  Snapshot s = one_robot(kNaN, 0.0, 0.0);
  try {
    compute_instant(s, MetricsOptions{});
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("robots[0] ('r1').base_truth"), std::string::npos)
        << e.what();
  }
}

TEST(InstantMetricsValidation, UnsafeNamesAndEmptyTeamsAreRejected) {
  EXPECT_THROW(compute_instant(Snapshot{}, MetricsOptions{}), InvalidArgument);
  Snapshot s = one_robot(0.0, -2.0, 0.0);
  s.robots[0].name = "r,1";  // would break the CSV
  EXPECT_THROW(compute_instant(s, MetricsOptions{}), InvalidArgument);
}

TEST(InstantMetricsValidation, UnknownAssignedNeighbourIsRejected) {
  MetricsOptions o;
  o.neighbour_of = {{"r1", "r9"}};
  try {
    compute_instant(pair_around_target(30.0, 2.0), o);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("neighbour_of['r1'] = 'r9': no such robot"),
              std::string::npos)
        << e.what();
  }
}

TEST(InstantMetricsValidation, OptionsNameTheBrokenField) {
  MetricsOptions o;
  o.desired_ratio = 1.4;
  o.room = geometry::Room{1.0, 0.0, -1.0, 1.0};
  try {
    o.validate();
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("metrics.desired_ratio"), std::string::npos) << what;
    EXPECT_NE(what.find("metrics.room"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace encircle::metrics
