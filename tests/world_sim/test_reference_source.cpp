// The CoSLAM stand-in (encircle/world_sim/reference_source.hpp): visibility gating, noise,
// outliers, dropouts, latency, scale drift, determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <numeric>

#include "encircle/core/check.hpp"
#include "encircle/world_sim/reference_source.hpp"

namespace encircle::world_sim {
namespace {

constexpr double kTol = 1e-12;

Time at_s(double s) { return Time::from_seconds(s); }

// Yaw that points the side camera (90° CCW of the heading) from (x, y) at the origin.
geometry::Pose2D aimed_at_origin(double x, double y) {
  return {x, y, std::atan2(-y, -x) - kPi / 2.0};
}

// A world with robots at `poses` and the target standing at the origin, heading +x.
GroundTruth truth_for(const std::vector<geometry::Pose2D>& poses) {
  WorldOptions o;
  o.robot_names.clear();
  for (std::size_t i = 0; i < poses.size(); ++i) o.robot_names.push_back(std::string("r").append(std::to_string(i + 1)));  // (GCC 12 -Wrestrict false positive on "r" + s)
  o.placement.explicit_poses = poses;
  o.target.kind = TargetPathKind::kStationary;
  return World(o).truth();
}

// Two cameras 1 m apart looking at the target from 1.92 m, a third looking away.
GroundTruth two_views() {
  return truth_for({aimed_at_origin(-0.5, -1.92), aimed_at_origin(0.5, -1.92), {0.0, 3.0, 0.0}});
}

// Noise-free, every call a frame, no latency: the geometry alone.
ReferenceOptions clean() {
  ReferenceOptions o;
  o.frame_period_s = 0.0;
  o.latency_s = 0.0;
  o.pose_position_sigma_m = 0.0;
  o.pose_yaw_sigma_rad = 0.0;
  o.point_sigma_m = 0.0;
  o.outlier_fraction = 0.0;
  o.dropout_probability = 0.0;
  return o;
}

// Runs `frames` frames of a static scene, stamps 10 ms apart, and collects everything released.
ReferenceOutput run(ReferenceSource& src, GroundTruth g, int frames) {
  ReferenceOutput all;
  for (int k = 0; k < frames; ++k) {
    g.stamp = Time::from_ns(k * 10'000'000LL);
    ReferenceOutput out = src.sample(g, g.stamp);
    all.poses.insert(all.poses.end(), out.poses.begin(), out.poses.end());
    all.point_batches.insert(all.point_batches.end(), out.point_batches.begin(), out.point_batches.end());
  }
  return all;
}

// Independent check: cameras that see the surface point p of the target at the origin (yaw 0):
// p in the image, and the camera on the outer side of p's face.
int views_of(const GroundTruth& g, const Eigen::Vector3d& p) {
  const int n = g.target_model.faces;
  double a = std::atan2(p.y() - g.target.pose.y_m, p.x() - g.target.pose.x_m) - g.target.pose.yaw_rad;
  a = std::fmod(a + 4.0 * kPi, 2.0 * kPi);
  const int face = std::min(n - 1, static_cast<int>(a / (2.0 * kPi / n)));
  const double mid = g.target.pose.yaw_rad + 2.0 * kPi * (face + 0.5) / n;
  const Eigen::Vector3d normal(std::cos(mid), std::sin(mid), 0.0);
  int views = 0;
  for (const auto& r : g.robots) {
    const bool facing = normal.dot(r.T_world_camera.translation() - p) > 0.0;
    if (facing && g.camera.sees_ideal(r.T_world_camera.inverse() * p)) ++views;
  }
  return views;
}

TEST(ReferenceSource, PointsLieOnTheVisibleSurfaceSeenByTwoCameras) {
  const GroundTruth g = two_views();
  ReferenceSource src(clean(), 1);
  const ReferenceOutput out = run(src, g, 50);
  ASSERT_EQ(out.point_batches.size(), 50u);
  const double r_in = 0.2 * std::cos(kPi / 8.0);  // face centre distance of the octagonal prism
  for (const auto& b : out.point_batches) {
    EXPECT_EQ(b.status, BatchStatus::kOk);
    EXPECT_EQ(b.num_cameras_seeing_target, 2);
    ASSERT_EQ(b.points.size(), 60u);  // whole target in both views: no sample is rejected
    for (const auto& p : b.points) {
      const double rho = std::hypot(p.p_true_in_world.x(), p.p_true_in_world.y());
      EXPECT_GE(rho, r_in - 1e-9);
      EXPECT_LE(rho, 0.2 + 1e-9);
      EXPECT_GE(p.p_true_in_world.z(), 0.0);
      EXPECT_LE(p.p_true_in_world.z(), 0.86);
      EXPECT_GE(views_of(g, p.p_true_in_world), 2);
      EXPECT_EQ(p.num_views, views_of(g, p.p_true_in_world));
      EXPECT_EQ(p.p_in_world, p.p_true_in_world);  // noise-free
      EXPECT_LT(p.p_true_in_world.y(), 0.0);       // on the side facing the cameras (y < 0)
    }
  }
  EXPECT_EQ(src.diagnostics().point_attempts_failed, 0u);
}

TEST(ReferenceSource, NoPointsWhenOnlyOneCameraSeesTheTarget) {
  // r1 looks at the target; r2 and r3 look away (camera towards −y and +y, away from the origin).
  const GroundTruth g = truth_for({aimed_at_origin(0.0, -1.92), {2.0, -2.0, kPi}, {0.0, 3.0, 0.0}});
  ReferenceSource src(clean(), 1);
  const ReferenceOutput out = run(src, g, 100);
  ASSERT_EQ(out.point_batches.size(), 100u);
  for (const auto& b : out.point_batches) {
    EXPECT_EQ(b.status, BatchStatus::kTooFewViews);
    EXPECT_TRUE(b.points.empty());
    EXPECT_EQ(b.num_cameras_seeing_target, 1);
  }
  EXPECT_EQ(out.poses.size(), 300u);  // poses are reported regardless
  EXPECT_EQ(src.diagnostics().frames_too_few_views, 100u);
}

TEST(ReferenceSource, NoPointsWhenTwoCamerasSeeOppositeSides) {
  // Cameras at (0, ∓1.92) both see the target, but no face faces both: no point has two views.
  const GroundTruth g = truth_for({aimed_at_origin(0.0, -1.92), aimed_at_origin(0.0, 1.92)});
  ReferenceSource src(clean(), 1);
  const ReferenceOutput out = run(src, g, 20);
  for (const auto& b : out.point_batches) {
    EXPECT_EQ(b.status, BatchStatus::kTooFewViews);
    EXPECT_TRUE(b.points.empty());
    EXPECT_EQ(b.num_cameras_seeing_target, 2);
  }
}

TEST(ReferenceSource, OneViewSufficesWhenMinViewsIsOne) {
  const GroundTruth g = truth_for({aimed_at_origin(0.0, -1.92), {2.0, -2.0, kPi}});
  ReferenceOptions o = clean();
  o.min_views = 1;
  ReferenceSource src(o, 1);
  const ReferenceOutput out = run(src, g, 5);
  for (const auto& b : out.point_batches) EXPECT_EQ(b.points.size(), 60u);
}

TEST(ReferenceSource, PointNoiseMatchesSigma) {
  // σ = 0.02 m per axis, 200 frames × 60 points = 12000 samples: the sample std has a relative
  // standard error of 1/sqrt(2n) ≈ 0.65 %, so 5 % is a > 7σ bound; the mean is within 4σ/sqrt(n).
  ReferenceOptions o = clean();
  o.point_sigma_m = 0.02;
  ReferenceSource src(o, 123);
  const ReferenceOutput out = run(src, two_views(), 200);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum_sq = Eigen::Vector3d::Zero();
  double n = 0.0;
  for (const auto& b : out.point_batches) {
    for (const auto& p : b.points) {
      const Eigen::Vector3d e = p.p_in_world - p.p_true_in_world;
      sum += e;
      sum_sq += e.cwiseProduct(e);
      n += 1.0;
    }
  }
  ASSERT_EQ(n, 12000.0);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(sum[a] / n, 0.0, 4.0 * 0.02 / std::sqrt(n));
    EXPECT_NEAR(std::sqrt(sum_sq[a] / n), 0.02, 0.05 * 0.02);
  }
}

TEST(ReferenceSource, PoseNoiseMatchesSigma) {
  // σ_xy = 0.05 m, σ_yaw = 0.01 rad over 3000 frames × 3 robots = 9000 samples (5 % ≈ 6.7σ).
  ReferenceOptions o = clean();
  o.pose_position_sigma_m = 0.05;
  o.pose_yaw_sigma_rad = 0.01;
  ReferenceSource src(o, 9);
  const GroundTruth g = two_views();
  const ReferenceOutput out = run(src, g, 3000);
  ASSERT_EQ(out.poses.size(), 9000u);
  double sx = 0.0, sy = 0.0, syaw = 0.0;
  for (std::size_t i = 0; i < out.poses.size(); ++i) {
    const auto& truth = g.robots[i % 3].pose;
    const auto& p = out.poses[i];
    ASSERT_EQ(p.robot, g.robots[i % 3].name);
    sx += std::pow(p.pose.x_m - truth.x_m, 2);
    sy += std::pow(p.pose.y_m - truth.y_m, 2);
    syaw += std::pow(angle_diff(p.pose.yaw_rad, truth.yaw_rad), 2);
    // The camera pose is the shared mount applied to the noisy base.
    EXPECT_TRUE(p.T_world_camera.isApprox(geometry::camera_pose_in_world(p.pose, g.mount), 1e-12));
  }
  const double n = static_cast<double>(out.poses.size());
  EXPECT_NEAR(std::sqrt(sx / n), 0.05, 0.05 * 0.05);
  EXPECT_NEAR(std::sqrt(sy / n), 0.05, 0.05 * 0.05);
  EXPECT_NEAR(std::sqrt(syaw / n), 0.01, 0.05 * 0.01);
}

TEST(ReferenceSource, OutlierFractionAndPlacement) {
  // 20 % outliers over 300 × 60 = 18000 points: standard error sqrt(0.2·0.8/18000) = 0.003, so
  // ±0.015 is 5σ. Outliers are in the room, ≥ 0.5 m from the target axis; inliers on the target.
  ReferenceOptions o = clean();
  o.outlier_fraction = 0.2;
  ReferenceSource src(o, 5);
  const GroundTruth g = two_views();
  const ReferenceOutput out = run(src, g, 300);
  double outliers = 0.0, total = 0.0;
  for (const auto& b : out.point_batches) {
    ASSERT_EQ(b.points.size(), 60u);
    for (const auto& p : b.points) {
      total += 1.0;
      const double rho = std::hypot(p.p_true_in_world.x(), p.p_true_in_world.y());
      if (p.is_outlier) {
        outliers += 1.0;
        EXPECT_GE(rho, 0.5);
        EXPECT_TRUE(g.room.contains(p.p_true_in_world.x(), p.p_true_in_world.y()));
        EXPECT_GE(p.p_true_in_world.z(), 0.0);
        EXPECT_LE(p.p_true_in_world.z(), g.room.wall_height_m);
      } else {
        EXPECT_LE(rho, 0.2 + 1e-9);
      }
    }
  }
  EXPECT_NEAR(outliers / total, 0.2, 0.015);
  EXPECT_EQ(src.diagnostics().outliers_emitted, static_cast<std::uint64_t>(outliers));
}

TEST(ReferenceSource, DropoutsEmptyFramesButKeepPoses) {
  // p = 0.3 over 2000 frames: standard error 0.0102, ±0.04 is ~4σ.
  ReferenceOptions o = clean();
  o.dropout_probability = 0.3;
  ReferenceSource src(o, 77);
  const ReferenceOutput out = run(src, two_views(), 2000);
  int dropped = 0;
  for (const auto& b : out.point_batches) {
    if (b.status == BatchStatus::kDropout) {
      ++dropped;
      EXPECT_TRUE(b.points.empty());
    } else {
      EXPECT_EQ(b.points.size(), 60u);
    }
  }
  EXPECT_NEAR(dropped / 2000.0, 0.3, 0.04);
  EXPECT_EQ(out.poses.size(), 6000u);
  EXPECT_EQ(src.diagnostics().frames_dropped, static_cast<std::uint64_t>(dropped));
}

TEST(ReferenceSource, LatencyDelaysOutputsExactly) {
  // Latency 0.25 s, a frame every 10 ms call: nothing comes out before 0.25 s; afterwards each call
  // releases exactly the frame stamped now − 0.25 s, stamp unchanged (acquisition time).
  ReferenceOptions o = clean();
  o.latency_s = 0.25;
  ReferenceSource src(o, 3);
  GroundTruth g = two_views();
  for (int k = 0; k < 100; ++k) {
    g.stamp = Time::from_ns(k * 10'000'000LL);
    const ReferenceOutput out = src.sample(g, g.stamp);
    if (k < 25) {
      EXPECT_TRUE(out.point_batches.empty()) << k;
      EXPECT_TRUE(out.poses.empty()) << k;
    } else {
      ASSERT_EQ(out.point_batches.size(), 1u) << k;
      EXPECT_EQ(out.point_batches[0].stamp, g.stamp - seconds_to_duration(0.25));
      ASSERT_EQ(out.poses.size(), 3u);
      EXPECT_EQ(out.poses[0].stamp, g.stamp - seconds_to_duration(0.25));
    }
  }
  EXPECT_EQ(src.diagnostics().pending_frames, 25u);
}

TEST(ReferenceSource, FramePeriodKeepsItsMeanRate) {
  // 1/30 s period, called every 10 ms for 3 s (stamps 0 … 2.99): frames are due at k/30 s,
  // k = 0 … 89, each acquired at the first call at or after it: exactly 90 frames.
  ReferenceOptions o = clean();
  o.frame_period_s = 1.0 / 30.0;
  ReferenceSource src(o, 3);
  const ReferenceOutput out = run(src, two_views(), 300);
  EXPECT_EQ(out.point_batches.size(), 90u);
}

TEST(ReferenceSource, TruthThatIsNotNewerIsNotAcquiredAgain) {
  ReferenceSource src(clean(), 3);
  const GroundTruth g = two_views();
  EXPECT_EQ(src.sample(g, g.stamp).point_batches.size(), 1u);
  EXPECT_EQ(src.sample(g, g.stamp).point_batches.size(), 0u);
  EXPECT_EQ(src.diagnostics().truth_not_newer, 1u);
}

TEST(ReferenceSource, ScaleDriftScalesPosesAndPointsConsistently) {
  // s(t) = 1 + 0.01·t about o = (1, −1, 0): at t = 10 s, s = 1.1. Every reported position is
  // o + 1.1·(truth − o), so distances between reported things are 1.1 × the true ones.
  ReferenceOptions o = clean();
  o.scale_drift_per_s = 0.01;
  o.scale_drift_origin = {1.0, -1.0, 0.0};
  ReferenceSource src(o, 3);
  GroundTruth g = two_views();
  g.stamp = at_s(10.0);
  const ReferenceOutput out = src.sample(g, g.stamp);
  ASSERT_EQ(out.point_batches.size(), 1u);
  const auto& b = out.point_batches[0];
  EXPECT_NEAR(b.scale, 1.1, kTol);
  EXPECT_NEAR(src.scale_at(at_s(10.0)), 1.1, kTol);
  const Eigen::Vector3d origin(1.0, -1.0, 0.0);
  for (std::size_t i = 0; i < g.robots.size(); ++i) {
    const auto& t = g.robots[i];
    const auto& p = out.poses[i];
    EXPECT_NEAR(p.pose.x_m, 1.0 + 1.1 * (t.pose.x_m - 1.0), kTol);
    EXPECT_NEAR(p.pose.y_m, -1.0 + 1.1 * (t.pose.y_m + 1.0), kTol);
    EXPECT_NEAR(p.pose.yaw_rad, t.pose.yaw_rad, kTol);  // scale does not rotate
    const Eigen::Vector3d c = origin + 1.1 * (t.T_world_camera.translation() - origin);
    EXPECT_TRUE(p.T_world_camera.translation().isApprox(c, kTol));
    EXPECT_NEAR(p.T_world_camera.translation().z(), 1.1 * 0.45, kTol);
  }
  ASSERT_FALSE(b.points.empty());
  for (const auto& p : b.points) {
    EXPECT_TRUE(p.p_in_world.isApprox(origin + 1.1 * (p.p_true_in_world - origin), kTol));
    const double measured = (p.p_in_world - out.poses[0].T_world_camera.translation()).norm();
    const double truth = (p.p_true_in_world - g.robots[0].T_world_camera.translation()).norm();
    EXPECT_NEAR(measured / truth, 1.1, 1e-9);
  }
}

TEST(ReferenceSource, NoDriftBeforeItsStart) {
  ReferenceOptions o = clean();
  o.scale_drift_per_s = 0.01;
  o.scale_drift_start_s = 5.0;
  const ReferenceSource src(o, 1);
  EXPECT_EQ(src.scale_at(at_s(4.0)), 1.0);
  EXPECT_NEAR(src.scale_at(at_s(15.0)), 1.1, kTol);
}

// Everything on: noise, outliers, dropouts, latency, drift, a moving target.
ReferenceOutput full_run(std::uint64_t seed) {
  ReferenceOptions o;
  o.outlier_fraction = 0.1;
  o.dropout_probability = 0.1;
  o.scale_drift_per_s = 0.001;
  ReferenceSource src(o, seed);
  World w(WorldOptions{});
  ReferenceOutput all;
  for (int k = 0; k <= 1000; ++k) {
    w.step_to(Time::from_ns(k * 10'000'000LL));
    ReferenceOutput out = src.sample(w.truth(), w.now());
    all.poses.insert(all.poses.end(), out.poses.begin(), out.poses.end());
    all.point_batches.insert(all.point_batches.end(), out.point_batches.begin(), out.point_batches.end());
  }
  return all;
}

TEST(ReferenceSource, SameSeedGivesIdenticalOutputs) {
  const ReferenceOutput a = full_run(42), b = full_run(42);
  ASSERT_EQ(a.poses.size(), b.poses.size());
  ASSERT_EQ(a.point_batches.size(), b.point_batches.size());
  for (std::size_t i = 0; i < a.poses.size(); ++i) {
    EXPECT_EQ(a.poses[i].stamp, b.poses[i].stamp);
    EXPECT_EQ(a.poses[i].pose.x_m, b.poses[i].pose.x_m);
    EXPECT_EQ(a.poses[i].pose.yaw_rad, b.poses[i].pose.yaw_rad);
  }
  std::size_t points = 0;
  for (std::size_t i = 0; i < a.point_batches.size(); ++i) {
    ASSERT_EQ(a.point_batches[i].points.size(), b.point_batches[i].points.size());
    EXPECT_EQ(a.point_batches[i].status, b.point_batches[i].status);
    for (std::size_t j = 0; j < a.point_batches[i].points.size(); ++j) {
      EXPECT_EQ(a.point_batches[i].points[j].id, b.point_batches[i].points[j].id);
      EXPECT_EQ(a.point_batches[i].points[j].p_in_world, b.point_batches[i].points[j].p_in_world);
      EXPECT_EQ(a.point_batches[i].points[j].is_outlier, b.point_batches[i].points[j].is_outlier);
    }
    points += a.point_batches[i].points.size();
  }
  EXPECT_GT(points, 1000u);  // the run produced data to compare
}

TEST(ReferenceSource, DifferentSeedsGiveDifferentOutputs) {
  const ReferenceOutput a = full_run(42), b = full_run(43);
  ASSERT_EQ(a.poses.size(), b.poses.size());  // the schedule does not depend on the seed
  int differing = 0;
  for (std::size_t i = 0; i < a.poses.size(); ++i) differing += a.poses[i].pose.x_m != b.poses[i].pose.x_m;
  EXPECT_GT(differing, static_cast<int>(a.poses.size()) / 2);
}

TEST(ReferenceSource, PointIdsAreUniqueAndIncreasing) {
  ReferenceSource src(clean(), 1);
  const ReferenceOutput out = run(src, two_views(), 20);
  std::uint64_t last = 0;
  for (const auto& b : out.point_batches) {
    for (const auto& p : b.points) {
      EXPECT_GT(p.id, last);
      last = p.id;
    }
  }
  EXPECT_EQ(last, 20u * 60u);
}

TEST(ReferenceSource, DefaultWorldStartSeenAfterLatency) {
  // Default world and source (latency 0.1 s): the frame acquired at t = 0 comes out at t = 0.1 s
  // with points, because the initial placement puts the target start in every camera's view.
  ReferenceSource src(ReferenceOptions{}, 1);
  World w(WorldOptions{});
  EXPECT_TRUE(src.sample(w.truth(), w.now()).point_batches.empty());
  w.step_to(at_s(0.1));
  const ReferenceOutput out = src.sample(w.truth(), w.now());
  ASSERT_GE(out.point_batches.size(), 1u);
  EXPECT_EQ(out.point_batches[0].stamp, at_s(0.0));
  EXPECT_EQ(out.point_batches[0].status, BatchStatus::kOk);
  EXPECT_FALSE(out.point_batches[0].points.empty());
  EXPECT_EQ(out.point_batches[0].num_cameras_seeing_target, 3);
}

TEST(ReferenceOptions, ValidateNamesTheField) {
  ReferenceOptions o;
  o.outlier_fraction = 1.0;
  try {
    ReferenceSource src(o, 1);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("world_sim.reference.outlier_fraction"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace encircle::world_sim
