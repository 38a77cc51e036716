// Rig poses by stamp: interpolation between bracketing samples, the nearest within the gap,
// missing and too-old poses as reasons.
#include <gtest/gtest.h>

#include "encircle/stereo_target/pose_history.hpp"

namespace encircle::stereo_target {
namespace {

using namespace std::chrono_literals;

RigPose pose_at(double t_s, double x_m, double yaw_rad) {
  RigPose p;
  p.stamp = Time::from_seconds(t_s);
  p.T_world_rig = Eigen::Isometry3d::Identity();
  p.T_world_rig.translation() = Eigen::Vector3d(x_m, 0, 0);
  p.T_world_rig.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.covariance_rig = (x_m + 1.0) * stereo::PoseCovariance::Identity();
  return p;
}

TEST(PoseHistory, EmptyIsMissing) {
  PoseHistory h;
  RigPose out;
  EXPECT_EQ(h.at(Time::from_seconds(1), 50ms, out), PoseLookup::kMissing);
  EXPECT_STREQ(to_string(PoseLookup::kMissing), "pose_missing");
}

// Samples at 1.00 s (x 0, yaw 0) and 1.02 s (x 1, yaw 0.2): at 1.005 s a quarter of the way:
// x = 0.25, yaw = 0.05 (slerp about one axis is linear in the angle); the covariance is the
// nearer sample's (the first).
TEST(PoseHistory, BetweenTwoSamplesThePoseIsInterpolated) {
  PoseHistory h;
  h.add(pose_at(1.02, 1.0, 0.2));
  h.add(pose_at(1.00, 0.0, 0.0));  // out of order: inserted before
  RigPose out;
  ASSERT_EQ(h.at(Time::from_seconds(1.005), 50ms, out), PoseLookup::kOk);
  EXPECT_NEAR(out.T_world_rig.translation().x(), 0.25, 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(out.T_world_rig.linear()).angle(), 0.05, 1e-9);
  EXPECT_EQ(out.stamp, Time::from_seconds(1.005));
  EXPECT_DOUBLE_EQ(out.covariance_rig(0, 0), 1.0);
}

TEST(PoseHistory, OutsideTheSamplesTheNearestWithinTheGapElseTooOld) {
  PoseHistory h;
  h.add(pose_at(1.00, 0.0, 0.0));
  h.add(pose_at(1.02, 1.0, 0.0));
  RigPose out;
  ASSERT_EQ(h.at(Time::from_seconds(1.06), 50ms, out), PoseLookup::kOk);
  EXPECT_DOUBLE_EQ(out.T_world_rig.translation().x(), 1.0);
  ASSERT_EQ(h.at(Time::from_seconds(0.97), 50ms, out), PoseLookup::kOk);
  EXPECT_DOUBLE_EQ(out.T_world_rig.translation().x(), 0.0);
  EXPECT_EQ(h.at(Time::from_seconds(1.08), 50ms, out), PoseLookup::kTooOld);
  EXPECT_EQ(h.at(Time::from_seconds(0.9), 50ms, out), PoseLookup::kTooOld);
}

// Two samples 0.5 s apart do not bracket a stamp in between with a 50 ms gap: the nearest of
// them is 0.2 s away, too old.
TEST(PoseHistory, SamplesTooFarApartAreNotInterpolated) {
  PoseHistory h;
  h.add(pose_at(1.0, 0.0, 0.0));
  h.add(pose_at(1.5, 1.0, 0.0));
  RigPose out;
  EXPECT_EQ(h.at(Time::from_seconds(1.2), 50ms, out), PoseLookup::kTooOld);
}

TEST(PoseHistory, OldSamplesAreDropped) {
  PoseHistory h(1s);
  for (int i = 0; i <= 300; ++i) h.add(pose_at(0.01 * i, 0.0, 0.0));
  EXPECT_LE(h.size(), 102u);
  RigPose out;
  EXPECT_EQ(h.at(Time::from_seconds(0.5), 50ms, out), PoseLookup::kTooOld);
}

}  // namespace
}  // namespace encircle::stereo_target
