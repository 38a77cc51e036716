// Classification support and camera grouping (src/classification.hpp) on hand-made points:
// the current views collected from the cameras' tracks, camera groups as connected components
// of cameras sharing points (threshold, transitivity, cameras absent or lost), and the
// re-triangulation of an imprecise static point from its samples.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "classification.hpp"
#include "encircle/core/check.hpp"
#include "test_support.hpp"

namespace encircle::coslam {
namespace {

// Cameras at x = 0, 1, 2 m looking along +z; points 2 m ahead.
Eigen::Isometry3d cam_at(double x) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(-x, 0, 0);
  return T;
}

struct Rig {
  std::vector<CameraRuntime> cams;
  Map map{3};
  std::uint64_t next_track = 1;

  Rig() {
    cams.resize(3);
    for (int c = 0; c < 3; ++c) {
      CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
      cr.camera = cr.ideal = testing::kCamera;
      cr.present = true;
      cr.state = CameraState::kTracking;
      cr.T_cw = cam_at(c);
    }
  }
  // A point seen by the given cameras: one new track per camera, linked.
  std::uint64_t point_seen_by(std::vector<int> cameras, double x = 1.0) {
    const Eigen::Vector3d X(x, 0.1 * static_cast<double>(next_track % 7), 2.0);
    std::vector<CurrentView> views;
    for (int c : cameras) {
      CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
      const std::uint64_t tid = next_track++;
      cr.tracks[tid].uv_px = cr.ideal.project_ideal(cr.T_cw * X);
      cr.order.push_back(tid);
      views.push_back(CurrentView{c, tid, cr.view_of(cr.tracks[tid].uv_px)});
    }
    return map.add_point(X, Eigen::Matrix3d::Identity() * 1e-6, views, 0, PointClass::kStatic);
  }
  std::vector<int> groups(int min_shared = 5) {
    ViewsByPoint v;
    collect_views(cams, map, v);
    return camera_groups(v, map, cams, min_shared);
  }
};

TEST(CollectViews, OneViewPerLinkedTrackOfAUsableCamera) {
  Rig rig;
  const std::uint64_t a = rig.point_seen_by({0, 1, 2});
  const std::uint64_t b = rig.point_seen_by({1});
  // An unlinked track: no view.
  rig.cams[0].tracks[999].uv_px = Eigen::Vector2d(10, 10);
  rig.cams[0].order.push_back(999);
  ViewsByPoint v;
  v[12345];  // refilled: what was there goes
  collect_views(rig.cams, rig.map, v);
  ASSERT_EQ(v.size(), 2u);
  ASSERT_EQ(v.at(a).size(), 3u);
  EXPECT_EQ(v.at(a)[2].camera, 2);
  EXPECT_EQ(v.at(a)[2].track_id, rig.map.find(a)->track_id[2]);
  EXPECT_TRUE(v.at(a)[1].view.T_camera_world.isApprox(cam_at(1), 0.0));
  EXPECT_EQ(v.at(a)[1].view.uv_px, rig.cams[1].tracks.at(v.at(a)[1].track_id).uv_px);
  ASSERT_EQ(v.at(b).size(), 1u);
  // Camera 1 without a frame, camera 2 lost: only camera 0's view of a remains.
  rig.cams[1].present = false;
  rig.cams[2].state = CameraState::kLost;
  collect_views(rig.cams, rig.map, v);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v.at(a).size(), 1u);
}

TEST(CameraGroups, CamerasSharingEnoughPointsAreOneGroup) {
  Rig rig;
  for (int i = 0; i < 5; ++i) rig.point_seen_by({0, 1});
  for (int i = 0; i < 4; ++i) rig.point_seen_by({1, 2});
  for (int i = 0; i < 20; ++i) rig.point_seen_by({2});  // seen alone: shares nothing
  EXPECT_EQ(rig.groups(), (std::vector<int>{0, 0, 2}));
  // 4 < 5 shared points with camera 1; a lower threshold joins camera 2.
  EXPECT_EQ(rig.groups(4), (std::vector<int>{0, 0, 0}));
  // The fifth shared point joins it, through camera 1 (camera 0 and 2 share none).
  rig.point_seen_by({1, 2});
  EXPECT_EQ(rig.groups(), (std::vector<int>{0, 0, 0}));
}

TEST(CameraGroups, AbsentCamerasStandAloneAndLostOnesHaveNoGroup) {
  Rig rig;
  for (int i = 0; i < 6; ++i) rig.point_seen_by({0, 1, 2});
  EXPECT_EQ(rig.groups(), (std::vector<int>{0, 0, 0}));
  // Camera 0 has no frame in this set: it keeps tracking, alone; 1 and 2 are group 1.
  rig.cams[0].present = false;
  EXPECT_EQ(rig.groups(), (std::vector<int>{0, 1, 1}));
  rig.cams[0].present = true;
  rig.cams[1].state = CameraState::kLost;
  EXPECT_EQ(rig.groups(), (std::vector<int>{0, -1, 0}));
  // A point unlinked from camera 2 no longer counts for it.
  Rig two;
  for (int i = 0; i < 5; ++i) two.point_seen_by({0, 2});
  EXPECT_EQ(two.groups(), (std::vector<int>{0, 1, 0}));
  const std::uint64_t first = two.map.point_of_track(0, 1)->id;
  two.map.unlink(first, 2);
  EXPECT_EQ(two.groups(), (std::vector<int>{0, 1, 2}));
}

TEST(RefinePoints, AnImpreciseStaticPointIsReTriangulatedFromItsSamples) {
  const geometry::CameraModel& K = testing::kCamera;
  const Eigen::Vector3d X(0.5, 0.2, 2.0);
  auto view = [&](double x) { return View{cam_at(x), &K, K.project_ideal(cam_at(x) * X)}; };
  Map map(2);
  const std::vector<CurrentView> first{CurrentView{0, 11, view(0.0)},
                                       CurrentView{1, 12, view(1.0)}};
  // Stored 5 cm off with a large covariance (as a young two-view point may be).
  const std::uint64_t id =
      map.add_point(X + Eigen::Vector3d(0.0, 0.0, 0.05), Eigen::Matrix3d::Identity() * 1e-2, first,
                    0, PointClass::kStatic);
  const ViewsByPoint now{{id, {CurrentView{0, 11, view(0.5)}}}};
  const double gate = chi2_quantile(2, 0.999);
  MappingOptions mo;  // every 10 frames
  // Frame 5: too early (refine_interval_frames = 10); the view is sampled (5 frames and 0.5 m
  // after camera 0's first sample).
  refine_and_sample_points(map, now, 5, mo, 1.0, gate);
  EXPECT_NEAR((map.find(id)->p_world - X).norm(), 0.05, 1e-12);
  EXPECT_EQ(map.find(id)->samples.size(), 3u);
  // Refinement off: unchanged at frame 10 too.
  MappingOptions off;
  off.refine_interval_frames = 0;
  refine_and_sample_points(map, now, 10, off, 1.0, gate);
  EXPECT_NEAR((map.find(id)->p_world - X).norm(), 0.05, 1e-12);
  // Frame 10: re-triangulated from the samples and the current view: exact, and more precise.
  refine_and_sample_points(map, now, 10, mo, 1.0, gate);
  const MapPoint& p = *map.find(id);
  EXPECT_LT((p.p_world - X).norm(), 1e-9);
  EXPECT_LT(p.covariance_m2.trace(), 1e-3);
  EXPECT_EQ(p.refined_frame, 10u);
}

TEST(RefinePoints, APointWhoseFitFailedOrThatIsDynamicIsLeftAlone) {
  const geometry::CameraModel& K = testing::kCamera;
  const Eigen::Vector3d X(0.5, 0.2, 2.0);
  auto view = [&](double x) { return View{cam_at(x), &K, K.project_ideal(cam_at(x) * X)}; };
  const std::vector<CurrentView> first{CurrentView{0, 11, view(0.0)},
                                       CurrentView{1, 12, view(1.0)}};
  const double gate = chi2_quantile(2, 0.999);
  for (int k = 0; k < 2; ++k) {
    Map map(2);
    const std::uint64_t id =
        map.add_point(X + Eigen::Vector3d(0.0, 0.0, 0.05), Eigen::Matrix3d::Identity() * 1e-2,
                      first, 0, k == 0 ? PointClass::kStatic : PointClass::kDynamic);
    if (k == 0) map.find(id)->last_decision = "fit failed";
    const ViewsByPoint now{{id, {CurrentView{0, 11, view(0.5)}}}};
    refine_and_sample_points(map, now, 10, MappingOptions{}, 1.0, gate);
    EXPECT_NEAR((map.find(id)->p_world - X).norm(), 0.05, 1e-12) << k;
  }
}

// The motion check (check_dynamic_motion, DynamicMotionOptions): dynamic points fitted every
// frame at 30 Hz. Eight move with the target at (0.06, 0) m/s; two slide at (0.15, 0.10) m/s —
// a wrong two-camera match at the silhouette moving along the background camera's ray.
struct MotionScene {
  Map map{2};
  MovingRegion region{MovingObjectOptions{}};
  std::vector<std::uint64_t> target, sliding;
  ViewsByPoint views;
  std::uint64_t frame = 0;

  MotionScene() {
    for (int i = 0; i < 8; ++i)
      target.push_back(add(Eigen::Vector3d(1.0 + 0.05 * (i % 4), 0.05 * (i / 4), 0.2 + 0.08 * i)));
    for (int i = 0; i < 2; ++i) sliding.push_back(add(Eigen::Vector3d(1.1, -0.1 - 0.05 * i, 0.5)));
  }
  std::uint64_t add(const Eigen::Vector3d& p) {
    const std::uint64_t id =
        map.add_point(p, Eigen::Matrix3d::Identity() * 1e-4, {}, 0, PointClass::kDynamic);
    views[id];
    return id;
  }
  /// One frame: every point moved by its velocity and fitted now; the region updated from them.
  DynamicMotionStats step(const DynamicMotionOptions& o = {}) {
    ++frame;
    const double dt = 1.0 / 30.0;
    std::vector<Eigen::Vector3d> pts;
    for (const auto& [id, v] : views) {
      MapPoint* p = map.find(id);
      if (p == nullptr) continue;
      const bool slides = std::find(sliding.begin(), sliding.end(), id) != sliding.end();
      p->p_world +=
          dt * (slides ? Eigen::Vector3d(0.15, 0.10, 0.0) : Eigen::Vector3d(0.06, 0.0, 0.0));
      p->dynamic_stamp_frame = frame;
      pts.push_back(p->p_world);
    }
    const Time t = Time::from_seconds(static_cast<double>(frame) * dt);
    region.update(t, pts);
    return check_dynamic_motion(map, views, frame, t, region, o);
  }
};

TEST(DynamicMotion, PointsMovingAgainstTheConsensusAreNotReportedThenDiscarded) {
  MotionScene s;
  // Frames 1-9: no point has 10 fits yet; the region (0.35 m about their median) is the prior:
  // every point is within it at first.
  for (int k = 1; k < 10; ++k) {
    const DynamicMotionStats st = s.step();
    EXPECT_FALSE(st.consensus);
    EXPECT_EQ(st.young_in_region + st.young_outside_region, 10);
  }
  // Frame 10: ten fits each; the consensus is the target's velocity (8 of 10 points).
  const DynamicMotionStats st = s.step();
  ASSERT_TRUE(st.consensus);
  EXPECT_NEAR(st.consensus_velocity_mps.x(), 0.06, 1e-9);
  EXPECT_NEAR(st.consensus_velocity_mps.y(), 0.0, 1e-9);
  EXPECT_EQ(st.with_velocity, 10);
  EXPECT_EQ(st.consistent, 8);
  EXPECT_EQ(st.inconsistent, 2);
  for (std::uint64_t id : s.target) EXPECT_TRUE(s.map.find(id)->motion_consistent);
  for (std::uint64_t id : s.sliding) {
    EXPECT_FALSE(s.map.find(id)->motion_consistent);
    EXPECT_EQ(s.map.find(id)->inconsistent_frames, 1);
  }
  // 30 consecutive inconsistent fits (frames 10-39): false, erased from the map.
  int discarded = 0;
  for (int k = 11; k <= 39; ++k) discarded += s.step().discarded;
  EXPECT_EQ(discarded, 2);
  for (std::uint64_t id : s.sliding) EXPECT_EQ(s.map.find(id), nullptr);
  for (std::uint64_t id : s.target) EXPECT_TRUE(s.map.find(id)->motion_consistent);
}

TEST(DynamicMotion, YoungPointsAreJudgedByTheRegionAndADisabledCheckReportsAll) {
  MotionScene s;
  for (int k = 0; k < 12; ++k) s.step();
  // A new dynamic point far from the region (1.5 m away): young, outside, not reported; one
  // inside: reported.
  const std::uint64_t far = s.add(Eigen::Vector3d(2.9, 0.0, 0.5));
  const std::uint64_t near =
      s.add(s.map.find(s.target[0])->p_world + Eigen::Vector3d(0.05, 0.05, 0.0));
  s.target.push_back(near);
  // The far point is beyond the region's 3-radius gate, so it does not move the region.
  const DynamicMotionStats st = s.step();
  EXPECT_EQ(st.young_outside_region, 1);
  EXPECT_EQ(st.young_in_region, 1);
  EXPECT_FALSE(s.map.find(far)->motion_consistent);
  EXPECT_TRUE(s.map.find(near)->motion_consistent);
  // Disabled: every fitted point is reported, nothing judged.
  DynamicMotionOptions off;
  off.enabled = false;
  const DynamicMotionStats none = s.step(off);
  EXPECT_EQ(none.consistent + none.inconsistent + none.young_in_region + none.young_outside_region,
            0);
  EXPECT_TRUE(s.map.find(far)->motion_consistent);
  for (std::uint64_t id : s.sliding) EXPECT_TRUE(s.map.find(id)->motion_consistent);
  // A point that is no longer dynamic loses its history.
  s.map.find(far)->point_class = PointClass::kStatic;
  s.step();
  EXPECT_TRUE(s.map.find(far)->dynamic_fixes.empty());
  EXPECT_FALSE(s.map.find(far)->motion_consistent);
}

TEST(DynamicMotion, BadOptionsNameTheField) {
  DynamicMotionOptions o;
  o.window_fixes = 2;
  o.max_velocity_difference_mps = 0.0;
  try {
    o.validate();
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("coslam.dynamic_motion.window_fixes = 2"), std::string::npos) << what;
    EXPECT_NE(what.find("coslam.dynamic_motion.max_velocity_difference_mps = 0"), std::string::npos)
        << what;
  }
}

}  // namespace
}  // namespace encircle::coslam
