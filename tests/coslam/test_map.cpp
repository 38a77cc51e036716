// Map-point classification (seed 000 §III-A): static test, re-triangulation at one instant →
// dynamic or false, worst-view removal, single-view handling, uncertain → static confirmation,
// dynamic → static when still; the gates' values; error rates under the noise model; links.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "encircle/core/check.hpp"
#include "encircle/coslam/map.hpp"
#include "test_support.hpp"

namespace encircle::coslam {
namespace {

using Action = ClassifierDecision::Action;

// Rig: cameras at x = 0, 1 (and 2) m, all looking along +z (rectified, baseline along x);
// the point at (0.5, 0, 2) m. f = 643 px: a 5 cm vertical move shifts v by 643·0.05/2 = 16 px.
Eigen::Isometry3d cam_at(double x) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(-x, 0, 0);
  return T;
}

CurrentView see(int camera, const Eigen::Vector3d& p,
                Eigen::Vector2d shift = Eigen::Vector2d::Zero()) {
  const geometry::CameraModel& K = testing::kCamera;
  const Eigen::Isometry3d T = cam_at(camera);
  return CurrentView{camera, static_cast<std::uint64_t>(100 + camera),
                     View{T, &K, K.project_ideal(T * p) + shift}};
}

MapPoint point_at(const Eigen::Vector3d& p, PointClass c, int cameras = 3) {
  MapPoint m;
  m.id = 1;
  m.p_world = p;
  m.covariance_m2 = Eigen::Matrix3d::Identity() * 1e-8;  // 0.1 mm: a well-known point
  m.point_class = c;
  m.track_id.assign(static_cast<std::size_t>(cameras), 0);
  m.anchor_world = p;
  m.anchor_covariance_m2 = m.covariance_m2;
  return m;
}

const Eigen::Vector3d kP(0.5, 0.0, 2.0);

TEST(ClassifierOptions, GatesFollowTheNoiseModel) {
  // α = 10⁻³: χ²₂ = −2 ln α = 13.816; χ²₁(0.999) = 10.828; χ²₃(0.999) = 16.266.
  ClassifierOptions o;
  EXPECT_NEAR(o.view_gate_chi2(), 13.8155, 1e-3);
  EXPECT_NEAR(o.fit_gate_chi2(2), 10.828, 1e-3);
  EXPECT_NEAR(o.still_gate_chi2(), 16.266, 1e-3);
  o.false_alarm_probability = 0.01;
  EXPECT_NEAR(o.view_gate_chi2(), 9.2103, 1e-3);
}

TEST(ClassifierOptions, ValidateNamesTheField) {
  ClassifierOptions o;
  o.false_alarm_probability = 0.0;
  try {
    o.validate();
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("coslam.classifier.false_alarm_probability"),
              std::string::npos);
  }
}

TEST(Classify, ExactStaticViewsKeepTheClass) {
  const std::vector<CurrentView> v{see(0, kP), see(1, kP)};
  const ClassifierDecision d =
      classify_point(point_at(kP, PointClass::kStatic), v, ClassifierOptions{});
  EXPECT_EQ(d.action, Action::kKeep);
  EXPECT_EQ(d.point_class, PointClass::kStatic);
  EXPECT_LT(d.max_view_chi2, 1e-6);
}

TEST(Classify, StaticGateBoundaryIsAtTheChi2Quantile) {
  // σ = 1 px, negligible point covariance: the gate is |e| ≤ √13.8155 = 3.717 px.
  // 3.70 px passes; 3.75 px fails (a single view: the static point's view is unlinked).
  const ClassifierOptions o;
  const MapPoint m = point_at(kP, PointClass::kStatic);
  const std::vector<CurrentView> pass{see(0, kP, Eigen::Vector2d(0, 3.70))};
  const std::vector<CurrentView> fail{see(0, kP, Eigen::Vector2d(0, 3.75))};
  EXPECT_EQ(classify_point(m, pass, o).action, Action::kKeep);
  EXPECT_EQ(classify_point(m, fail, o).action, Action::kUnlinkView);
}

TEST(Classify, PointMovedForEveryCameraBecomesDynamic) {
  // Stored at kP; both cameras see it 5 cm higher (16 px in v): static fails in both, the
  // re-triangulation from this instant fits exactly at kP + (0, −0.05, 0) (y is down).
  const Eigen::Vector3d moved = kP + Eigen::Vector3d(0, -0.05, 0);
  const std::vector<CurrentView> v{see(0, moved), see(1, moved)};
  const ClassifierDecision d =
      classify_point(point_at(kP, PointClass::kStatic), v, ClassifierOptions{});
  EXPECT_EQ(d.action, Action::kUpdate);
  EXPECT_EQ(d.point_class, PointClass::kDynamic);
  EXPECT_TRUE(d.retriangulated);
  EXPECT_LT((d.p_world - moved).norm(), 1e-6);
}

TEST(Classify, InconsistentViewsMakeAFalsePoint) {
  // Camera 0 sees the point 16 px up, camera 1 16 px down: 32 px of vertical disparity in a
  // rectified pair (epipolar lines are rows) → no 3D point explains both: false.
  const std::vector<CurrentView> v{see(0, kP, Eigen::Vector2d(0, -16)),
                                   see(1, kP, Eigen::Vector2d(0, 16))};
  const ClassifierDecision d =
      classify_point(point_at(kP, PointClass::kStatic), v, ClassifierOptions{});
  EXPECT_EQ(d.action, Action::kDiscard);
  EXPECT_EQ(d.point_class, PointClass::kFalse);
}

TEST(Classify, OneSlippedTrackOfThreeIsDropped) {
  // Cameras 0 and 1 agree with the stored position; camera 2's track slipped 10 px vertically.
  const std::vector<CurrentView> v{see(0, kP), see(1, kP), see(2, kP, Eigen::Vector2d(0, 10))};
  const ClassifierDecision d =
      classify_point(point_at(kP, PointClass::kStatic), v, ClassifierOptions{});
  EXPECT_EQ(d.action, Action::kUnlinkView);
  EXPECT_EQ(d.unlink_camera, 2);
  EXPECT_EQ(d.point_class, PointClass::kStatic);
}

TEST(Classify, SingleViewFailuresUnlinkThenDiscard) {
  // max_static_failures = 2: the first single-view failure unlinks, the second discards.
  const ClassifierOptions o;
  MapPoint m = point_at(kP, PointClass::kStatic);
  const std::vector<CurrentView> v{see(0, kP, Eigen::Vector2d(0, 10))};
  EXPECT_EQ(classify_point(m, v, o).action, Action::kUnlinkView);
  m.static_failures = 1;
  EXPECT_EQ(classify_point(m, v, o).action, Action::kDiscard);
  // An uncertain (new) point is discarded at once.
  EXPECT_EQ(classify_point(point_at(kP, PointClass::kUncertain), v, o).action, Action::kDiscard);
}

TEST(Classify, DynamicPointFollowsTheTarget) {
  MapPoint m = point_at(kP, PointClass::kDynamic);
  const Eigen::Vector3d moved = kP + Eigen::Vector3d(0.02, 0, 0.01);
  const std::vector<CurrentView> v{see(0, moved), see(1, moved)};
  const ClassifierDecision d = classify_point(m, v, ClassifierOptions{});
  EXPECT_EQ(d.point_class, PointClass::kDynamic);
  EXPECT_LT((d.p_world - moved).norm(), 1e-6);
}

TEST(Classify, DynamicWithOneViewWaitsThenIsDiscarded) {
  ClassifierOptions o;
  o.max_single_view_frames = 3;
  MapPoint m = point_at(kP, PointClass::kDynamic);
  const std::vector<CurrentView> v{see(0, kP)};
  m.single_view_frames = 2;  // this is the third frame with one view: still kept
  EXPECT_EQ(classify_point(m, v, o).action, Action::kKeep);
  m.single_view_frames = 3;  // the fourth: discarded
  EXPECT_EQ(classify_point(m, v, o).action, Action::kDiscard);
}

TEST(MapClassify, UncertainPointIsConfirmedAfterFramesToConfirm) {
  // frames_to_confirm = 5 (no baseline required): uncertain for frames 1–4, static from frame 5.
  ClassifierOptions o;
  o.frames_to_confirm = 5;
  o.confirm_baseline_m = 0.0;
  Map map(2, o);
  const std::vector<CurrentView> v{see(0, kP), see(1, kP)};
  const std::uint64_t id = map.add_point(kP, Eigen::Matrix3d::Identity() * 1e-8, v, 0);
  for (std::uint64_t f = 1; f <= 5; ++f) {
    map.classify({{id, v}}, f);
    EXPECT_EQ(map.find(id)->point_class, f < 5 ? PointClass::kUncertain : PointClass::kStatic)
        << "frame " << f;
  }
}

TEST(MapClassify, ConfirmationNeedsCameraMotion) {
  // confirm_baseline_m = 0.05: views from where the point was first seen never confirm it
  // (a wrong depth would not show); after camera 0 moved 6 cm sideways it is confirmed.
  ClassifierOptions o;
  o.frames_to_confirm = 3;
  o.confirm_baseline_m = 0.05;
  Map map(2, o);
  const std::vector<CurrentView> v{see(0, kP), see(1, kP)};
  const std::uint64_t id = map.add_point(kP, Eigen::Matrix3d::Identity() * 1e-8, v, 0);
  for (std::uint64_t f = 1; f <= 10; ++f) map.classify({{id, v}}, f);
  EXPECT_EQ(map.find(id)->point_class, PointClass::kUncertain);
  Eigen::Isometry3d moved = cam_at(0.06);
  const geometry::CameraModel& K = testing::kCamera;
  const std::vector<CurrentView> v2{
      CurrentView{0, 100, View{moved, &K, K.project_ideal(moved * kP)}}, see(1, kP)};
  map.classify({{id, v2}}, 11);
  EXPECT_EQ(map.find(id)->point_class, PointClass::kStatic);
}

TEST(MapClassify, StoppedDynamicPointReturnsToStatic) {
  // frames_still_to_static = 10: a dynamic point re-triangulated at the same place becomes static
  // at the 11th frame (the first dynamic frame sets the anchor, then 10 still frames).
  ClassifierOptions o;
  o.frames_still_to_static = 10;
  Map map(2, o);
  const Eigen::Vector3d moved = kP + Eigen::Vector3d(0, -0.05, 0);
  const std::vector<CurrentView> at_p{see(0, kP), see(1, kP)};
  const std::vector<CurrentView> at_moved{see(0, moved), see(1, moved)};
  const std::uint64_t id =
      map.add_point(kP, Eigen::Matrix3d::Identity() * 1e-8, at_p, 0, PointClass::kStatic);
  map.classify({{id, at_moved}}, 1);
  ASSERT_EQ(map.find(id)->point_class, PointClass::kDynamic);
  int frame_static = -1;
  for (int f = 2; f < 20 && frame_static < 0; ++f) {
    map.classify({{id, at_moved}}, static_cast<std::uint64_t>(f));
    if (map.find(id)->point_class == PointClass::kStatic) frame_static = f;
  }
  EXPECT_EQ(frame_static, 11);
}

TEST(MapClassify, StoppedPointOnTheMovingObjectStaysDynamic) {
  // As above, but the point is inside the moving object's region (the predicate): it never
  // returns to static; a predicate that rejects its position leaves the rule as it was.
  ClassifierOptions o;
  o.frames_still_to_static = 10;
  const Eigen::Vector3d moved = kP + Eigen::Vector3d(0, -0.05, 0);
  const std::vector<CurrentView> at_p{see(0, kP), see(1, kP)};
  const std::vector<CurrentView> at_moved{see(0, moved), see(1, moved)};
  for (const bool inside : {true, false}) {
    Map map(2, o);
    const std::uint64_t id =
        map.add_point(kP, Eigen::Matrix3d::Identity() * 1e-8, at_p, 0, PointClass::kStatic);
    int calls = 0;
    const auto on_object = [&](const Eigen::Vector3d& p) {
      ++calls;
      EXPECT_NEAR((p - moved).norm(), 0.0, 1e-3);
      return inside;
    };
    map.classify({{id, at_moved}}, 1, on_object);
    ASSERT_EQ(map.find(id)->point_class, PointClass::kDynamic);
    for (int f = 2; f < 30; ++f) map.classify({{id, at_moved}}, static_cast<std::uint64_t>(f), on_object);
    EXPECT_EQ(map.find(id)->point_class, inside ? PointClass::kDynamic : PointClass::kStatic)
        << "inside " << inside;
    EXPECT_GE(calls, 1);
  }
}

TEST(MapClassify, FalsePointsAreErasedWithTheirLinks) {
  Map map(2);
  const std::vector<CurrentView> v{see(0, kP), see(1, kP)};
  const std::uint64_t id =
      map.add_point(kP, Eigen::Matrix3d::Identity() * 1e-8, v, 0, PointClass::kStatic);
  const std::vector<CurrentView> bad{see(0, kP, Eigen::Vector2d(0, -16)),
                                     see(1, kP, Eigen::Vector2d(0, 16))};
  const ClassCounts c = map.classify({{id, bad}}, 1);
  EXPECT_EQ(c.num_false, 1);
  EXPECT_EQ(map.find(id), nullptr);
  EXPECT_EQ(map.point_of_track(0, 100), nullptr);
  EXPECT_EQ(map.counts().num_false, 1);
}

TEST(MapClassify, NoiseFalseAlarmRateIsAboutAlphaPerView) {
  // Static points seen by two cameras with N(0, σ²) pixel noise: a point fails when either
  // view exceeds the χ²₂ gate: ≈ 2α = 0.2 %. Over 20000 points: under 0.4 %, and the failures
  // that happen must be re-triangulated as dynamic or discarded, never kept static.
  constexpr double kSigma = 1.0;
  std::mt19937_64 rng(71);
  std::normal_distribution<double> n(0.0, kSigma);
  ClassifierOptions o;
  o.pixel_sigma_px = kSigma;
  int failed = 0;
  constexpr int kPoints = 20000;
  for (int i = 0; i < kPoints; ++i) {
    const Eigen::Vector3d p = kP + testing::random_point(rng, 0.3);
    const std::vector<CurrentView> v{see(0, p, Eigen::Vector2d(n(rng), n(rng))),
                                     see(1, p, Eigen::Vector2d(n(rng), n(rng)))};
    const ClassifierDecision d = classify_point(point_at(p, PointClass::kStatic, 2), v, o);
    if (d.action != Action::kKeep) ++failed;
  }
  EXPECT_LT(static_cast<double>(failed) / kPoints, 0.004);
  EXPECT_GT(failed, 0);  // the gate is not infinitely wide
}

TEST(MapClassify, MovedPointsAreDetectedAsDynamic) {
  // A 5 cm move in a random direction at ~2 m (≈ 16 px unless along a viewing ray), σ = 1 px
  // noise: at least 95 % are dynamic (moves nearly along both rays are undetectable by design).
  constexpr double kSigma = 1.0;
  std::mt19937_64 rng(72);
  std::normal_distribution<double> n(0.0, kSigma);
  ClassifierOptions o;
  o.pixel_sigma_px = kSigma;
  int dynamic = 0;
  constexpr int kPoints = 5000;
  for (int i = 0; i < kPoints; ++i) {
    const Eigen::Vector3d p = kP + testing::random_point(rng, 0.3);
    const Eigen::Vector3d moved = p + 0.05 * testing::random_unit(rng);
    const std::vector<CurrentView> v{see(0, moved, Eigen::Vector2d(n(rng), n(rng))),
                                     see(1, moved, Eigen::Vector2d(n(rng), n(rng)))};
    const ClassifierDecision d = classify_point(point_at(p, PointClass::kStatic, 2), v, o);
    dynamic += d.point_class == PointClass::kDynamic;
  }
  EXPECT_GT(static_cast<double>(dynamic) / kPoints, 0.95);
}

TEST(MapLinks, TrackLinksMoveAndAreForgotten) {
  Map map(2);
  const std::vector<CurrentView> v{see(0, kP)};
  const std::uint64_t a = map.add_point(kP, Eigen::Matrix3d::Identity() * 1e-8, v, 0);
  const std::uint64_t b = map.add_point(kP, Eigen::Matrix3d::Identity() * 1e-8, {}, 0);
  ASSERT_NE(map.point_of_track(0, 100), nullptr);
  EXPECT_EQ(map.point_of_track(0, 100)->id, a);
  map.link(b, 0, 100);  // the track moves from a to b
  EXPECT_EQ(map.point_of_track(0, 100)->id, b);
  EXPECT_EQ(map.find(a)->track_id[0], 0u);
  map.on_track_lost(0, 100);
  EXPECT_EQ(map.point_of_track(0, 100), nullptr);
  EXPECT_EQ(map.find(b)->track_id[0], 0u);
  EXPECT_THROW(map.link(b, 2, 5), InvalidArgument);
  EXPECT_THROW(Map(0), InvalidArgument);
}

TEST(MapSamples, FirstSampleIsKeptAndIntervalRespected) {
  Map map(1);
  const std::uint64_t id = map.add_point(kP, Eigen::Matrix3d::Identity() * 1e-8,
                                         std::vector<CurrentView>{see(0, kP)}, 0);
  MapPoint& p = *map.find(id);
  for (std::uint64_t f = 1; f <= 100; ++f) map.add_sample(p, 0, f, see(0, kP).view, 5, 4);
  // Samples at frames 0 (creation, kept), then every 5th: the newest three are 90, 95, 100.
  ASSERT_EQ(p.samples.size(), 4u);
  EXPECT_EQ(p.samples[0].frame, 0u);
  EXPECT_EQ(p.samples[1].frame, 90u);
  EXPECT_EQ(p.samples[3].frame, 100u);
}

}  // namespace
}  // namespace encircle::coslam
