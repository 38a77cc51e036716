// The SLAM against ground truth (slam.hpp): hand-worked figures on synthetic snapshots.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "encircle/core/check.hpp"
#include "encircle/metrics/files.hpp"
#include "encircle/metrics/recorder.hpp"
#include "encircle/metrics/report.hpp"
#include "encircle/metrics/slam.hpp"

namespace encircle::metrics {
namespace {

constexpr double kTol = 1e-9;

/// Two robots and the target at time t: r1 moves along +x at v1_mps from (0, 0), r2 stands at
/// (1, 0) unless moved, the target drives +x at target_mps from (2, 1).
struct World {
  double v1_mps = 0.0;
  double target_mps = 0.06;
  geometry::Pose2D r1(double t) const { return {v1_mps * t, 0.0, 0.0}; }
  geometry::Pose2D r2(double) const { return {1.0, 0.0, 0.0}; }
  geometry::Pose2D target(double t) const { return {2.0 + target_mps * t, 1.0, 0.0}; }
  Snapshot at(double t) const {
    Snapshot s;
    s.stamp = Time::from_seconds(t);
    RobotSnapshot a, b;
    a.name = "r1";
    a.base_truth = r1(t);
    b.name = "r2";
    b.base_truth = r2(t);
    s.robots = {a, b};
    s.target_truth = target(t);
    return s;
  }
};

Time at_s(double t) {
  return Time::from_seconds(t);
}

/// A point at radius `radial_m` from the target axis (towards +x) and height z.
Eigen::Vector3d around(const geometry::Pose2D& target, double radial_m, double z_m) {
  return {target.x_m + radial_m, target.y_m, z_m};
}

TEST(SlamDistance, ToTheTargetCylinderByHand) {
  // Target at (1, 2), r = 0.2, H = 0.86.
  const geometry::TargetModel m;
  const geometry::Pose2D tgt{1.0, 2.0, 0.3};
  EXPECT_NEAR(distance_to_target_m({1.5, 2.0, 0.4}, tgt, m), 0.3, kTol);   // 0.5 − 0.2 sideways
  EXPECT_NEAR(distance_to_target_m({1.0, 2.0, 1.0}, tgt, m), 0.14, kTol);  // 1.0 − 0.86 above
  EXPECT_NEAR(distance_to_target_m({1.5, 2.0, 1.26}, tgt, m), 0.5, kTol);  // hypot(0.3, 0.4)
  EXPECT_NEAR(distance_to_target_m({1.0, 2.0, -0.1}, tgt, m), 0.1, kTol);  // below the floor
  EXPECT_EQ(distance_to_target_m({1.1, 2.05, 0.2}, tgt, m), 0.0);          // inside
}

TEST(TruthHistory, InterpolatesPositionsYawAndSpeed) {
  TruthHistory h(std::chrono::seconds(5), std::chrono::milliseconds(250));
  World w;
  w.v1_mps = 0.3;
  Snapshot a = w.at(0.0), b = w.at(0.1);
  a.robots[1].base_truth.yaw_rad = 3.1;
  b.robots[1].base_truth.yaw_rad = -3.1;  // across ±π: the short way is through π
  ASSERT_TRUE(h.add(a));
  ASSERT_TRUE(h.add(b));
  EXPECT_FALSE(h.add(b));  // not after the last
  const auto t = h.at(at_s(0.05));
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(t->robot("r1")->x_m, 0.015, kTol);  // 0.3 m/s · 0.05 s
  EXPECT_NEAR(std::abs(t->robot("r2")->yaw_rad), kPi, 1e-9);
  EXPECT_NEAR(t->target.x_m, 2.003, kTol);
  EXPECT_NEAR(t->target_speed_mps, 0.06, 1e-9);  // 0.006 m in 0.1 s
  EXPECT_FALSE(h.at(at_s(0.11)).has_value());    // after the latest
  EXPECT_FALSE(h.at(at_s(-0.01)).has_value());   // before the oldest
  ASSERT_TRUE(h.add(w.at(0.5)));                 // a 0.4 s gap > 0.25 s
  EXPECT_FALSE(h.at(at_s(0.3)).has_value());
  EXPECT_TRUE(h.at(at_s(0.5)).has_value());  // exact sample
}

/// Truth every 10 ms over [0, T).
void add_truth(SlamEvaluator& e, const World& w, double from_s, double to_s) {
  for (int k = static_cast<int>(std::lround(from_s * 100)); k < std::lround(to_s * 100); ++k) {
    e.add_truth(w.at(k * 0.01));
  }
}

// Estimates that are the truth moved by one rigid motion of the floor (0.3 rad about the origin,
// then (0.5, −0.2) m) plus known residuals: the unaligned ATE sees the motion, the aligned one only
// the residuals, and the alignment recovers the motion.
TEST(SlamEvaluator, AlignedAteRemovesOneRigidMotionOfTheWholeTeam) {
  World w;
  w.v1_mps = 0.5;  // r1 drives along x, r2 stands at (1, 0): a non-degenerate pair of tracks
  SlamEvaluator e({}, geometry::TargetModel{});
  add_truth(e, w, 0.0, 2.0);
  const double yaw = 0.3, tx = 0.5, ty = -0.2;
  const auto moved = [&](double x, double y) {
    return geometry::Pose2D{std::cos(yaw) * x - std::sin(yaw) * y + tx,
                            std::sin(yaw) * x + std::cos(yaw) * y + ty, yaw};
  };
  // Residuals ±0.01 m across the tracks (centred and uncorrelated with the positions, so the
  // minimising motion is exactly the one applied): RMS 0.01 m.
  const double res[4] = {0.01, -0.01, -0.01, 0.01};
  for (int i = 0; i < 4; ++i) {
    const double t = 0.2 + 0.4 * i;
    const auto a = moved(w.r1(t).x_m, res[i]);
    const auto b = moved(1.0, -res[i]);
    e.add_pose("r1", at_s(t), a);
    e.add_pose("r2", at_s(t), b);
  }
  e.add_dynamic_points(at_s(1.8), {});
  const SlamSummary s = summarize_slam(e, {"r1", "r2"}, 0.0);
  ASSERT_TRUE(s.evaluated);
  EXPECT_GT(s.ate_m, 0.3);  // the motion itself
  EXPECT_NEAR(s.ate_aligned_m, 0.01, 1e-9);
  EXPECT_NEAR(s.alignment_yaw_rad, -yaw, 1e-9);  // estimates → truth undoes the motion
  EXPECT_GT(s.alignment_offset_m, 0.3);
  // Already aligned: nothing to remove.
  SlamEvaluator same({}, geometry::TargetModel{});
  add_truth(same, w, 0.0, 2.0);
  same.add_pose("r1", at_s(0.2), {0.1 + 0.03, 0.0, 0.0});
  same.add_pose("r1", at_s(0.6), {0.3 - 0.03, 0.0, 0.0});
  same.add_pose("r2", at_s(0.2), {1.0, 0.0, 0.0});
  same.add_dynamic_points(at_s(0.6), {});
  const SlamSummary t = summarize_slam(same, {"r1", "r2"}, 0.0);
  EXPECT_LE(t.ate_aligned_m, t.ate_m + 1e-12);  // never more than the unaligned ATE
}

TEST(SlamEvaluator, AteIsTheRmsOfKnownOffsets) {
  // r1 errors 0.03 (x) and 0.04 (y): ATE = √((0.03² + 0.04²)/2) = √0.00125 = 0.035355;
  // r2 0.05 twice: ATE 0.05; pooled √((0.0009 + 0.0016 + 0.0025 + 0.0025)/4) = √0.001875.
  World w;
  SlamEvaluator e({}, geometry::TargetModel{});
  add_truth(e, w, 0.0, 1.0);
  e.add_pose("r1", at_s(0.2), {0.03, 0.0, 0.0});
  e.add_pose("r1", at_s(0.4), {0.0, 0.04, 0.0});
  e.add_pose("r2", at_s(0.2), {1.05, 0.0, 0.0});
  e.add_pose("r2", at_s(0.4), {1.0, -0.05, 0.0});
  e.add_dynamic_points(at_s(0.4), {});
  const SlamSummary s = summarize_slam(e, {"r1", "r2"}, 0.0);
  ASSERT_TRUE(s.evaluated);
  ASSERT_EQ(s.per_robot.size(), 2u);
  EXPECT_NEAR(s.per_robot[0].ate_m, std::sqrt(0.00125), kTol);
  EXPECT_NEAR(s.per_robot[1].ate_m, 0.05, kTol);
  EXPECT_NEAR(s.ate_m, std::sqrt(0.001875), kTol);
  EXPECT_NEAR(s.max_position_error_m, 0.05, kTol);
  EXPECT_EQ(s.poses_evaluated, 4.0);
  EXPECT_EQ(s.per_robot[0].poses, 2.0);
}

TEST(SlamEvaluator, PoseIsJudgedAtItsOwnStampNotOnArrival) {
  // r1 drives at 0.3 m/s; a perfect pose of t = 0.035 s arrives after the truth of 0.1 s (SLAM
  // latency): against the truth at its stamp the error is 0, against the latest truth it would be
  // 0.3 · 0.065 = 0.0195 m.
  World w;
  w.v1_mps = 0.3;
  SlamEvaluator e({}, geometry::TargetModel{});
  add_truth(e, w, 0.0, 0.11);
  e.add_pose("r1", at_s(0.035), w.r1(0.035));
  ASSERT_EQ(e.poses().size(), 1u);
  EXPECT_NEAR(e.poses()[0].position_error_m, 0.0, 1e-12);
}

TEST(SlamEvaluator, PoseAheadOfTheTruthWaitsAndTooOldIsUnmatched) {
  World w;
  SlamEvalOptions o;
  o.truth_history_s = 1.0;
  SlamEvaluator e(o, geometry::TargetModel{});
  add_truth(e, w, 0.0, 2.0);                     // keeps [≈0.99, 1.99]
  e.add_pose("r1", at_s(2.5), {0.1, 0.0, 0.0});  // no truth yet: waits
  EXPECT_EQ(e.poses().size(), 0u);
  EXPECT_EQ(e.pending(), 1u);
  e.add_pose("r1", at_s(0.5), {0.1, 0.0, 0.0});  // older than the kept truth
  EXPECT_EQ(e.unmatched(), 1u);
  add_truth(e, w, 2.0, 2.6);
  ASSERT_EQ(e.poses().size(), 1u);
  EXPECT_NEAR(e.poses()[0].position_error_m, 0.1, kTol);
  EXPECT_EQ(e.pending(), 0u);
  e.add_pose("r9", at_s(2.55), {0.0, 0.0, 0.0});  // not in the team
  EXPECT_EQ(e.unmatched(), 2u);
}

TEST(SlamEvaluator, ScaleRatioOfAKnownScaleError) {
  // Robots 1 m apart; estimates 1.10 m apart before settling (t = 1 s) and 1.02 m after:
  // ratios 1.10 and 1.02, max |ratio − 1| after settling = 0.02, final ratio 1.02.
  World w;
  SlamEvaluator e({}, geometry::TargetModel{});
  add_truth(e, w, 0.0, 2.0);
  e.add_pose("r1", at_s(0.5), {0.0, 0.0, 0.0});
  e.add_pose("r2", at_s(0.51), {1.10, 0.0, 0.0});
  e.add_pose("r1", at_s(1.5), {-0.01, 0.0, 0.0});
  e.add_pose("r2", at_s(1.5), {1.01, 0.0, 0.0});
  e.add_pose("r2", at_s(1.7), {1.3, 0.0, 0.0});  // r1's pose of 1.5 s is used already: no pair
  e.add_static_map(at_s(0.1), {});
  ASSERT_EQ(e.scale().size(), 2u);
  EXPECT_NEAR(e.scale()[0].ratio, 1.10, kTol);
  EXPECT_NEAR(e.scale()[1].ratio, 1.02, kTol);
  const SlamSummary s = summarize_slam(e, {"r1", "r2"}, 1.0);
  EXPECT_NEAR(s.scale_error_max, 0.02, kTol);
  EXPECT_NEAR(s.scale_error_mean, 0.02, kTol);  // the one sample after settling
  EXPECT_NEAR(s.scale_ratio_final, 1.02, kTol);
  EXPECT_EQ(s.scale_samples, 1.0);
  EXPECT_NEAR(summarize_slam(e, {"r1", "r2"}, 0.0).scale_error_max, 0.10, kTol);
  EXPECT_NEAR(summarize_slam(e, {"r1", "r2"}, 0.0).scale_error_mean, 0.06, kTol);  // (0.1 + 0.02)/2
}

TEST(SlamEvaluator, PosesTooFarApartInTimeGiveNoScaleSample) {
  World w;
  SlamEvaluator e({}, geometry::TargetModel{});  // pair tolerance 0.05 s
  add_truth(e, w, 0.0, 1.0);
  e.add_pose("r1", at_s(0.2), {0.0, 0.0, 0.0});
  e.add_pose("r2", at_s(0.3), {1.0, 0.0, 0.0});
  EXPECT_TRUE(e.scale().empty());
}

TEST(SlamEvaluator, PrecisionCountsPointsNearThePrism) {
  // Target moving at 0.06 m/s. Six dynamic points: three on its side (radial 0.2 m), one 0.05 m
  // outside (radial 0.25: within the 0.1 m margin), one 0.15 m outside (radial 0.35), one 0.14 m
  // above its top (z = 1.0): 4 of 6 near the target, precision 2/3.
  World w;
  SlamEvaluator e({}, geometry::TargetModel{});
  add_truth(e, w, 0.0, 1.0);
  const geometry::Pose2D tgt = w.target(0.5);
  e.add_dynamic_points(at_s(0.5),
                       {around(tgt, 0.2, 0.2), around(tgt, 0.2, 0.4), around(tgt, 0.2, 0.8),
                        around(tgt, 0.25, 0.4), around(tgt, 0.35, 0.4), around(tgt, 0.0, 1.0)});
  ASSERT_EQ(e.points().size(), 1u);
  EXPECT_TRUE(e.points()[0].target_moving);
  EXPECT_EQ(e.points()[0].reported, 6);
  EXPECT_EQ(e.points()[0].near_target, 4);
  const SlamSummary s = summarize_slam(e, {"r1", "r2"}, 0.0);
  EXPECT_NEAR(s.dynamic_precision, 4.0 / 6.0, kTol);
  EXPECT_NEAR(s.dynamic_points_per_frame, 6.0, kTol);
  EXPECT_TRUE(std::isnan(s.dynamic_recall));  // no static map
  EXPECT_TRUE(std::isnan(s.ate_m));           // no pose
}

TEST(SlamEvaluator, PointsWhileTheTargetStandsAreNotCounted) {
  World w;
  w.target_mps = 0.0;
  SlamEvaluator e({}, geometry::TargetModel{});
  add_truth(e, w, 0.0, 1.0);
  e.add_dynamic_points(at_s(0.5), {around(w.target(0.5), 1.0, 0.4)});
  ASSERT_EQ(e.points().size(), 1u);
  EXPECT_FALSE(e.points()[0].target_moving);
  const SlamSummary s = summarize_slam(e, {"r1", "r2"}, 0.0);
  EXPECT_EQ(s.point_frames, 0.0);
  EXPECT_TRUE(std::isnan(s.dynamic_precision));
}

TEST(SlamEvaluator, RecallAndTargetLeftStaticFromTheStaticMap) {
  // Dynamic points at t = 0.7 s in the surface band (above 0.05 m, within 0.1 m of the target
  // then): radial 0.2 at z 0.4 and 0.6, radial 0.25 at z 0.3 → D = 3; one at z = 0.02 is floor
  // (not in D, but near the target for precision). Latest static map (t = 0.6 s, the target
  // moving since 0 — more than the 0.5 s grace): two points on the target's side where it was at
  // 0.6 s (S = 2), one floor point beside its base (z 0.01, excluded), one far away.
  // recall = 3/5 = 0.6, target left static = 2/5 = 0.4. A newer map (t = 0.9 s) is not used.
  World w;
  SlamEvaluator e({}, geometry::TargetModel{});
  add_truth(e, w, 0.0, 1.0);
  const geometry::Pose2D at_map = w.target(0.6), now = w.target(0.7);
  e.add_static_map(at_s(0.6), {around(at_map, 0.2, 0.5), around(at_map, 0.18, 0.7),
                               around(at_map, 0.25, 0.01), around(at_map, 3.0, 0.5)});
  e.add_static_map(at_s(0.9), {around(now, 0.2, 0.5)});
  e.add_dynamic_points(at_s(0.7), {around(now, 0.2, 0.4), around(now, 0.2, 0.6),
                                   around(now, 0.25, 0.3), around(now, 0.2, 0.02)});
  ASSERT_EQ(e.points().size(), 1u);
  const SlamPointsRecord& r = e.points()[0];
  EXPECT_TRUE(r.have_static_map);
  EXPECT_EQ(r.static_map_points, 4u);
  EXPECT_EQ(r.dynamic_on_surface, 3);
  EXPECT_EQ(r.static_on_surface, 2);
  EXPECT_EQ(r.near_target, 4);
  const SlamSummary s = summarize_slam(e, {"r1", "r2"}, 0.0);
  EXPECT_NEAR(s.dynamic_recall, 0.6, kTol);
  EXPECT_NEAR(s.target_static_share, 0.4, kTol);
}

TEST(SlamEvaluator, MapTakenAsTheTargetStartsIsNotCountedAsLeftStatic) {
  // The target parks until 1 s, then drives. A map at 1.2 s still holds the parked target's
  // points (correct a moment ago): moving for 0.2 s < 0.5 s grace, so the frame at 1.3 s has no
  // usable map and stays out of the recall; the map at 1.6 s (moving 0.6 s) counts.
  World parked;
  parked.target_mps = 0.0;
  World driving;  // from (2, 1) at 1 s
  SlamEvaluator e({}, geometry::TargetModel{});
  for (int k = 0; k < 200; ++k) {
    const double t = k * 0.01;
    Snapshot s = parked.at(t);
    if (t > 1.0) s.target_truth = driving.target(t - 1.0);
    e.add_truth(s);
  }
  const geometry::Pose2D parked_at = parked.target(0.0);
  e.add_static_map(at_s(1.2), {around(parked_at, 0.2, 0.5)});
  e.add_dynamic_points(at_s(1.3), {around(driving.target(0.3), 0.2, 0.5)});
  e.add_static_map(at_s(1.6), {around(driving.target(0.6), 0.2, 0.5)});
  e.add_dynamic_points(at_s(1.7), {around(driving.target(0.7), 0.2, 0.5)});
  ASSERT_EQ(e.points().size(), 2u);
  EXPECT_FALSE(e.points()[0].have_static_map);
  EXPECT_TRUE(e.points()[1].have_static_map);
  EXPECT_EQ(e.points()[1].static_on_surface, 1);
  const SlamSummary s = summarize_slam(e, {"r1", "r2"}, 0.0);
  EXPECT_NEAR(s.dynamic_recall, 0.5, kTol);  // D = 1, S = 1 at 1.7 s only
}

TEST(SlamEvaluator, NoSlamTopicsIsNotEvaluated) {
  World w;
  SlamEvaluator e({}, geometry::TargetModel{});
  add_truth(e, w, 0.0, 1.0);
  e.add_pose("r1", at_s(0.5), {0.0, 0.0, 0.0});  // poses alone (e.g. mocap) are not a SLAM
  EXPECT_FALSE(e.active());
  EXPECT_FALSE(summarize_slam(e, {"r1", "r2"}, 0.0).evaluated);
}

TEST(SlamEvalOptions, ValidationNamesTheField) {
  SlamEvalOptions o;
  o.target_margin_m = -1.0;
  o.max_truth_gap_s = std::nan("");
  try {
    o.validate();
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& ex) {
    const std::string what = ex.what();
    EXPECT_NE(what.find("target_margin_m"), std::string::npos) << what;
    EXPECT_NE(what.find("max_truth_gap_s"), std::string::npos) << what;
  }
}

/// A 3 s run at 100 Hz with a SLAM at 30 Hz: r1 estimated 0.02 m off in x, r2 exact, dynamic
/// points on the target, a static map at 1 Hz with one point on the target.
MetricsRecorder recorded_run() {
  World w;
  w.v1_mps = 0.1;
  MetricsRecorder rec;
  int frame = 0;
  for (int k = 0; k < 300; ++k) {
    const double t = k * 0.01;
    rec.add(w.at(t));
    const double tf = frame / 30.0;
    if (tf <= t) {  // a frame set captured at tf, published now
      geometry::Pose2D p1 = w.r1(tf);
      p1.x_m += 0.02;
      rec.add_slam_pose("r1", at_s(tf), p1);
      rec.add_slam_pose("r2", at_s(tf), w.r2(tf));
      const geometry::Pose2D tgt = w.target(tf);
      rec.add_dynamic_points(at_s(tf),
                             {around(tgt, 0.2, 0.4), around(tgt, 0.2, 0.6), around(tgt, 1.0, 0.4)});
      ++frame;
    }
    if (k % 100 == 50) rec.add_static_map(at_s(t), {around(w.target(t), 0.2, 0.5)});  // 1 Hz
  }
  return rec;
}

TEST(MetricsRecorderSlam, TableGetsSlamColumnsHeldBetweenFrames) {
  const MetricsRecorder rec = recorded_run();
  const MetricsTable t = rec.table();
  for (const auto& c : slam_global_columns()) EXPECT_TRUE(t.has(c)) << c;
  ASSERT_TRUE(t.has("slam_position_error_m_r1"));
  const auto& e1 = t.column("slam_position_error_m_r1");
  const auto& ratio = t.column("slam_scale_ratio");
  const auto& prec = t.column("slam_dynamic_precision");
  // Row 1 (t = 0.01 s) holds the frame of t = 0: error 0.02; ratio (1 − 0.02)/1 = 0.98;
  // precision 2 of 3.
  EXPECT_NEAR(e1[1], 0.02, kTol);
  EXPECT_NEAR(ratio[1], 0.98, kTol);
  EXPECT_NEAR(prec[1], 2.0 / 3.0, kTol);
  // Before the first static map (t = 0.5 s) the static column is NaN, after it 1 point.
  const auto& stat = t.column("slam_static_on_surface");
  EXPECT_TRUE(std::isnan(stat[10]));
  EXPECT_EQ(stat[60], 1.0);
}

TEST(MetricsRecorderSlam, HeldValuesExpireAfterPlotHold) {
  World w;
  SlamEvalOptions o;
  o.plot_hold_s = 0.1;
  MetricsRecorder rec({}, {}, o);
  for (int k = 0; k < 50; ++k) {
    rec.add(w.at(k * 0.01));
    if (k == 5) {
      rec.add_slam_pose("r1", at_s(0.05), w.r1(0.05));
      rec.add_dynamic_points(at_s(0.05), {});
    }
  }
  const auto& e1 = rec.table().column("slam_position_error_m_r1");
  EXPECT_TRUE(std::isnan(e1[4]));  // before the pose
  EXPECT_EQ(e1[5], 0.0);
  EXPECT_EQ(e1[15], 0.0);           // 0.10 s old: still shown
  EXPECT_TRUE(std::isnan(e1[16]));  // 0.11 s old: gone (the SLAM stopped)
}

TEST(MetricsRecorderSlam, SummaryJsonHasTheSlamKeysAndRoundTrips) {
  const MetricsRecorder rec = recorded_run();
  const Summary s = rec.summary(1.0);
  ASSERT_TRUE(s.slam.evaluated);
  // r1: 0.02 m at every frame, r2: 0 → pooled ATE √(0.02²/2) = 0.014142.
  EXPECT_NEAR(s.slam.per_robot[0].ate_m, 0.02, 1e-12);
  EXPECT_NEAR(s.slam.per_robot[1].ate_m, 0.0, 1e-12);
  EXPECT_NEAR(s.slam.ate_m, 0.02 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(s.slam.dynamic_precision, 2.0 / 3.0, kTol);
  // Frames after the first map: D = 2, S = 1 each → recall 2/3.
  EXPECT_NEAR(s.slam.dynamic_recall, 2.0 / 3.0, kTol);
  // Estimated distance = true − 0.02 (r1 drives towards r2): |ratio − 1| = 0.02 / d, largest at the
  // last frame (t = 89/30 s, d = 1 − 0.1·89/30 = 0.70333 m): 0.028436. Never surrounded: the
  // settle time is the first sample, every frame counts.
  EXPECT_NEAR(s.slam.scale_error_max, 0.02 / (1.0 - 0.1 * 89.0 / 30.0), kTol);  // ns stamps
  const std::string text = summary_to_json(s);
  for (const char* key :
       {"\"slam_ate_m\"", "\"slam_scale_error_max\"", "\"dynamic_precision\"", "\"dynamic_recall\"",
        "\"target_static_share\"", "\"target_error_mean_m\"", "\"slam_rule\""}) {
    EXPECT_NE(text.find(key), std::string::npos) << key;
  }
  const Summary back = parse_summary_json(text, "<test>");
  ASSERT_TRUE(back.slam.evaluated);
  EXPECT_EQ(summary_to_json(back), text);
  ASSERT_EQ(back.slam.per_robot.size(), 2u);
  EXPECT_EQ(back.slam.per_robot[0].ate_m, s.slam.per_robot[0].ate_m);
}

TEST(MetricsRecorderSlam, WithoutSlamTopicsTheKeysAndColumnsAreAbsent) {
  World w;
  MetricsRecorder rec;
  for (int k = 0; k < 20; ++k) {
    Snapshot s = w.at(k * 0.01);
    s.robots[0].base_estimate = s.robots[0].base_truth;
    rec.add(s);
    rec.add_slam_pose("r1", s.stamp, s.robots[0].base_truth);  // a reference pose source only
  }
  const Summary s = rec.summary(1.0);
  EXPECT_FALSE(s.slam.evaluated);
  const std::string text = summary_to_json(s);
  EXPECT_EQ(text.find("slam_"), std::string::npos);
  EXPECT_EQ(text.find("dynamic_precision"), std::string::npos);
  EXPECT_NE(text.find("\"target_error_mean_m\""), std::string::npos);
  EXPECT_FALSE(parse_summary_json(text, "<test>").slam.evaluated);
  const MetricsTable t = rec.table();
  EXPECT_EQ(t.columns().size(), global_columns().size() + 2 * robot_column_stems().size());
}

TEST(MetricsRecorderSlam, ReportPlotsTheSlam) {
  const std::string dir =
      (std::filesystem::temp_directory_path() / "encircle_test_metrics_slam").string();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const MetricsRecorder rec = recorded_run();
  rec.write(dir, 1.0);
  const std::string path = write_report(dir);
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string h = ss.str();
  EXPECT_NE(h.find("SLAM against ground truth"), std::string::npos);
  EXPECT_NE(h.find("id=\"slam_ate"), std::string::npos);
  EXPECT_NE(h.find("id=\"slam_scale"), std::string::npos);
  EXPECT_NE(h.find("id=\"slam_points"), std::string::npos);
  EXPECT_NE(h.find("id=\"slam_precision"), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace encircle::metrics
