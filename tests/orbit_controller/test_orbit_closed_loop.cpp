// Closed-loop kinematic tests of the default gains (seed 000 §IV-B setup): unicycle robots at
// 100 Hz, controllers at 20 Hz, target on the 3 m × 1 m rectangle at 0.06 m/s or a figure eight.
// Pass criteria (after a 40 s settling time unless said otherwise):
//   mean |ratio − 0.6| < 0.05; the whole target inside every camera's image at every control tick
//   of the run; robots never closer than 0.5 m to each other or the target; |neighbour angle
//   error| < 10°.
#include <gtest/gtest.h>

#include <cstdio>

#include "closed_loop_sim.hpp"

namespace encircle::orbit_controller::testing {
namespace {

constexpr double kMaxMeanRatioError = 0.05;
constexpr double kMinDistanceM = 0.5;
constexpr double kMaxNeighbourErrorDeg = 10.0;

// The figures, for the report and for tuning (stdout of the test binary).
void print(const char* name, const SimResult& r) {
  std::printf(
      "[%s] ratio error mean %.4f max %.4f | ticks without the whole target in view %d | worst target bearing "
      "in camera %.1f deg | min robot-robot %.2f m, robot-target %.2f m | neighbour error max %.2f deg, mean "
      "%.2f deg | stops %d\n",
      name, r.mean_ratio_error, r.max_ratio_error, r.frames_target_not_whole, r.worst_bearing_in_camera_deg,
      r.min_robot_robot_m < 1e8 ? r.min_robot_robot_m : -1.0, r.min_robot_target_m, r.max_neighbour_error_deg,
      r.mean_neighbour_error_deg, r.stops);
}

void expect_meets_criteria(const SimResult& r, bool check_neighbours) {
  EXPECT_LT(r.mean_ratio_error, kMaxMeanRatioError);
  EXPECT_EQ(r.frames_target_not_whole, 0) << "first at " << r.first_not_whole_s << " s";
  EXPECT_GT(r.min_robot_target_m, kMinDistanceM);
  if (check_neighbours) {
    EXPECT_GT(r.min_robot_robot_m, kMinDistanceM);
    EXPECT_LT(r.max_neighbour_error_deg, kMaxNeighbourErrorDeg);
  }
  EXPECT_EQ(r.stops, 0);
}

TEST(OrbitClosedLoop, OneRobotRectangle) {
  SimConfig cfg;
  cfg.robots = {{"r1", ""}};
  const SimResult r = run_closed_loop(cfg);
  print("1 robot, rectangle", r);
  expect_meets_criteria(r, false);
}

TEST(OrbitClosedLoop, TwoRobotsRectangleClosestNeighbour) {
  SimConfig cfg;
  cfg.robots = {{"r1", ""}, {"r2", ""}};
  const SimResult r = run_closed_loop(cfg);
  print("2 robots, rectangle, closest", r);
  expect_meets_criteria(r, true);
}

TEST(OrbitClosedLoop, ThreeRobotsRectangleAPrioriChain) {
  // r1 leads; r2 keeps its spacing to r1 and r1 to r2; r3 to r2 (seed 000 §IV-B: neighbours assigned).
  SimConfig cfg;
  cfg.robots = {{"r1", "r2"}, {"r2", "r1"}, {"r3", "r2"}};
  const SimResult r = run_closed_loop(cfg);
  print("3 robots, rectangle, a priori", r);
  expect_meets_criteria(r, true);
}

TEST(OrbitClosedLoop, ThreeRobotsRectangleClosestNeighbour) {
  SimConfig cfg;
  cfg.robots = {{"r1", ""}, {"r2", ""}, {"r3", ""}};
  const SimResult r = run_closed_loop(cfg);
  print("3 robots, rectangle, closest", r);
  expect_meets_criteria(r, true);
}

TEST(OrbitClosedLoop, TwoRobotsFigureEight) {
  SimConfig cfg;
  cfg.robots = {{"r1", "r2"}, {"r2", "r1"}};
  cfg.target_path = figure_eight_path();
  const SimResult r = run_closed_loop(cfg);
  print("2 robots, figure eight", r);
  expect_meets_criteria(r, true);
}

TEST(OrbitClosedLoop, ThreeRobotsFigureEight) {
  SimConfig cfg;
  cfg.robots = {{"r1", "r2"}, {"r2", "r1"}, {"r3", "r2"}};
  cfg.target_path = figure_eight_path();
  const SimResult r = run_closed_loop(cfg);
  print("3 robots, figure eight", r);
  expect_meets_criteria(r, true);
}

TEST(OrbitClosedLoop, TwoRobotsWithPoseNoiseAndLatency) {
  // CoSLAM-like pose errors: 2 cm and 1° white noise, poses 0.1 s old.
  SimConfig cfg;
  cfg.robots = {{"r1", "r2"}, {"r2", "r1"}};
  cfg.pose_noise_m = 0.02;
  cfg.yaw_noise_rad = deg_to_rad(1.0);
  cfg.pose_latency_s = 0.1;
  const SimResult r = run_closed_loop(cfg);
  print("2 robots, rectangle, noise + latency", r);
  expect_meets_criteria(r, true);
}

TEST(OrbitClosedLoop, StartingFarAwayKeepsTheTargetInView) {
  // Detected 4 m away (seed 000 §III-B.2: "the target is first detected too far away and the
  // robots need to close the gap without losing sight"): the FOV clamp limits the approach angle.
  SimConfig cfg;
  cfg.robots = {{"r1", "r2"}, {"r2", "r1"}};
  cfg.initial_radius_m = 4.0;
  cfg.spacing_deg = 20.0;
  cfg.settle_s = 60.0;
  cfg.duration_s = 160.0;
  const SimResult r = run_closed_loop(cfg);
  print("2 robots, start at 4 m", r);
  expect_meets_criteria(r, true);
}

TEST(OrbitClosedLoop, TwoRobotsWithTheTargetEstimatorInTheLoop) {
  // The controllers orbit the TargetEstimator's output, fed at 10 Hz with 30 points per camera on
  // the target's visible side (2 cm noise) plus 20 % outliers within 5 m. The median of the visible
  // side sits ≈ r·2/π = 0.13 m toward the cameras, so the robots orbit that far outside the true
  // axis (ratio ≈ 0.6·1.92/2.05 = 0.56): the ratio criterion is checked with that bias allowed for.
  constexpr double kMaxMeanRatioErrorWithMedianBias = 0.06;
  constexpr double kMaxEstimateErrorM = 0.2;
  SimConfig cfg;
  cfg.robots = {{"r1", "r2"}, {"r2", "r1"}};
  cfg.estimator.enabled = true;
  const SimResult r = run_closed_loop(cfg);
  print("2 robots, rectangle, estimator in the loop", r);
  std::printf("  mean |estimate - true centre| %.3f m\n", r.mean_estimate_error_m);
  EXPECT_LT(r.mean_ratio_error, kMaxMeanRatioErrorWithMedianBias);
  EXPECT_LT(r.mean_estimate_error_m, kMaxEstimateErrorM);
  EXPECT_EQ(r.frames_target_not_whole, 0);
  EXPECT_GT(r.min_robot_target_m, kMinDistanceM);
  EXPECT_GT(r.min_robot_robot_m, kMinDistanceM);
  EXPECT_LT(r.max_neighbour_error_deg, kMaxNeighbourErrorDeg);
  EXPECT_EQ(r.stops, 0);
}

TEST(OrbitClosedLoop, PaperGainAlsoConverges) {
  // rho_gain = 1 (eq. 2 as printed, with the outward-heading rho_min): meets the criteria with less
  // margin (mean ratio error ≈ 0.04 against 0.02 for the default gain 2).
  SimConfig cfg;
  cfg.robots = {{"r1", "r2"}, {"r2", "r1"}};
  cfg.options.rho_gain = 1.0;
  const SimResult r = run_closed_loop(cfg);
  print("2 robots, rectangle, rho_gain 1", r);
  expect_meets_criteria(r, true);
}

TEST(OrbitClosedLoop, PaperLowerClampRatchetsInward) {
  // Why rho_min defaults to −1: with eq. 2's max(0, ·) a robot inside d̂_T only drives the tangent,
  // and the target's motion ratchets it inward. Expected: far too close (< 1.2 m of the 1.92 m
  // orbit), the mean ratio error well above the 0.05 criterion and the target partly out of view.
  SimConfig cfg;
  cfg.robots = {{"r1", ""}};
  cfg.options.rho_min = 0.0;
  const SimResult r = run_closed_loop(cfg);
  print("1 robot, rectangle, rho_min 0 (paper clamp)", r);
  EXPECT_LT(r.min_robot_target_m, 1.2);
  EXPECT_GT(r.mean_ratio_error, 2.0 * kMaxMeanRatioError);
  EXPECT_GT(r.frames_target_not_whole, 0);
}

TEST(OrbitClosedLoop, IsDeterministic) {
  SimConfig cfg;
  cfg.robots = {{"r1", "r2"}, {"r2", "r1"}};
  cfg.pose_noise_m = 0.02;
  cfg.duration_s = 30.0;
  const SimResult a = run_closed_loop(cfg);
  const SimResult b = run_closed_loop(cfg);
  for (std::size_t i = 0; i < a.final_poses.size(); ++i) {
    EXPECT_EQ(a.final_poses[i].x_m, b.final_poses[i].x_m);
    EXPECT_EQ(a.final_poses[i].y_m, b.final_poses[i].y_m);
    EXPECT_EQ(a.final_poses[i].yaw_rad, b.final_poses[i].yaw_rad);
  }
}

}  // namespace
}  // namespace encircle::orbit_controller::testing
