// The CoSlam pipeline on rendered frames (sim_camera + world_sim, no DDS): option and input
// validation, initialisation from the tags at the first frame set, the external-tracks path
// agreeing with the internal one, the track-set path (distributed CoSLAM, issue 16: no image at
// the base) following the image path and taking lost sets as gaps, lens distortion handled at
// the input.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <memory>
#include <vector>

#include "encircle/core/check.hpp"
#include "encircle/coslam/coslam.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/feature_tracker/marker_corners.hpp"
#include "encircle/feature_tracker/track_set.hpp"
#include "encircle/sim_camera/renderer.hpp"
#include "encircle/sim_camera/scene.hpp"
#include "encircle/test/errors.hpp"
#include "encircle/world_sim/world.hpp"

namespace encircle::coslam {
namespace {

// Two robots as in the evaluation sequence: 0.99 m apart, 2 m from (0.5, 0.3), aimed at it;
// the tags stand until `tags_removed_s`; the target stands at the origin.
struct Rig {
  world_sim::WorldOptions wo;
  std::unique_ptr<world_sim::World> world;
  std::unique_ptr<sim_camera::Scene> scene;
  std::vector<std::unique_ptr<sim_camera::Renderer>> renderers;

  explicit Rig(double tags_removed_s = 100.0, std::vector<double> distortion = {}, int robots = 2) {
    wo.robot_names.clear();
    for (int r = 0; r < robots; ++r) wo.robot_names.push_back("r" + std::to_string(r + 1));
    wo.placement.look_at = Eigen::Vector2d(0.5, 0.3);
    wo.placement.standoff_m = 2.0;
    wo.placement.spacing_m = 0.99;
    wo.target.start_delay_s = 1000.0;
    world = std::make_unique<world_sim::World>(wo);
    sim_camera::SceneOptions so;
    for (auto& m : so.markers) {
      if (tags_removed_s > 0.0) {
        m.removed_at = Time::from_seconds(tags_removed_s);
      } else {
        m.visible_from = Time::from_seconds(1000.0);  // never up during the test
      }
    }
    scene = std::make_unique<sim_camera::Scene>(so);
    for (int r = 0; r < robots; ++r) {
      sim_camera::RendererOptions ro;
      ro.colour = false;
      ro.seed = 100 + static_cast<std::uint64_t>(r);
      ro.camera.set_distortion(geometry::DistortionModel::kPlumbBob, distortion);
      renderers.push_back(std::make_unique<sim_camera::Renderer>(*scene, ro));
    }
  }

  CoSlamOptions options(std::vector<double> distortion = {}) const {
    CoSlamOptions o;
    o.camera_names = wo.robot_names;
    for (std::size_t r = 0; r < wo.robot_names.size(); ++r) {
      geometry::CameraModel cal = wo.camera;
      cal.set_distortion(geometry::DistortionModel::kPlumbBob, distortion);
      o.calibrations.push_back(cal);
    }
    for (const auto& m : scene->options().markers)
      o.init.markers.push_back(KnownMarker{m.id, sim_camera::marker_corners_in_world(m)});
    o.synchronous_ba = true;
    return o;
  }

  FrameSetInput frame_set(double t_s) {
    world->step_to(Time::from_seconds(t_s));
    const world_sim::GroundTruth gt = world->truth();
    FrameSetInput set;
    set.stamp = Time::from_seconds(t_s);
    for (int r = 0; r < static_cast<int>(wo.robot_names.size()); ++r) {
      sim_camera::FrameInputs in;
      in.target = gt.target.pose;
      const auto f = renderers[static_cast<std::size_t>(r)]->render(
          gt.robots[static_cast<std::size_t>(r)].T_world_camera, in, set.stamp);
      set.cameras.push_back(CameraFrameInput{f.image, set.stamp});
    }
    return set;
  }

  Eigen::Isometry3d true_pose(int r) const {
    return world->truth().robots[static_cast<std::size_t>(r)].T_world_camera;
  }
};

/// The message of the InvalidArgument `f` throws must name `what` (tests/support's error_of).
void expect_throws_naming(const std::function<void()>& f, const std::string& what) {
  EXPECT_THAT(test::error_of<InvalidArgument>(f), ::testing::HasSubstr(what));
}

TEST(CoSlamOptions, ValidationNamesTheField) {
  Rig rig;
  CoSlamOptions o = rig.options();
  o.camera_names.clear();
  expect_throws_naming([&] { CoSlam s(o); }, "coslam.camera_names");
  o = rig.options();
  o.calibrations.pop_back();
  expect_throws_naming([&] { CoSlam s(o); }, "coslam.calibrations");
  o = rig.options();
  o.calibrations[1].k[2] = 700.0;  // principal point outside the 640-pixel-wide image
  expect_throws_naming([&] { CoSlam s(o); }, "coslam.calibrations[1].k: cx = k[2] = 700");
  o = rig.options();
  o.init.markers.clear();
  expect_throws_naming([&] { CoSlam s(o); }, "coslam.init.markers");
  o = rig.options();
  o.pixel_sigma_px = -1.0;
  expect_throws_naming([&] { CoSlam s(o); }, "coslam.pixel_sigma_px");
  // max_features: the tracker's range (one owner), and CoSLAM's own need on top of it.
  o = rig.options();
  o.tracker.max_features = 0;
  expect_throws_naming([&] { CoSlam s(o); }, "feature_tracker.max_features");
  o.tracker.max_features = 29;  // < relocalize_min_inliers = 30
  expect_throws_naming([&] { CoSlam s(o); }, "coslam.tracker.max_features = 29: must be >= 30");
  o.tracker.max_features = 30;
  EXPECT_NO_THROW(CoSlam s(o));
  // The new named options are checked too.
  o = rig.options();
  o.relocalization.ratio = 1.5;
  expect_throws_naming([&] { CoSlam s(o); }, "coslam.relocalization.ratio");
  o = rig.options();
  o.mapping.forget_interval_frames = 0;
  expect_throws_naming([&] { CoSlam s(o); }, "coslam.mapping.forget_interval_frames");
  o = rig.options();
  o.pose.stationary_min_tracks = 0;
  expect_throws_naming([&] { CoSlam s(o); }, "coslam.pose.stationary_min_tracks");
}

TEST(CoSlam, RejectsBadFrameSets) {
  Rig rig;
  CoSlam slam(rig.options());
  FrameSetInput set = rig.frame_set(0.0);
  FrameSetInput one = set;
  one.cameras.pop_back();
  expect_throws_naming([&] { slam.process(one); }, "frame set has 1 cameras, configured 2");
  FrameSetInput small = set;
  small.cameras[1].image = cv::Mat(240, 320, CV_8UC1, cv::Scalar(0));
  expect_throws_naming([&] { slam.process(small); }, "320x240");
  FrameSetInput wrong_type = set;
  wrong_type.cameras[0].image = cv::Mat(480, 640, CV_32FC1, cv::Scalar(0));
  expect_throws_naming([&] { slam.process(wrong_type); }, "must be CV_8UC1 or CV_8UC3");
  FrameSetInput none = set;
  for (auto& c : none.cameras) c.image = cv::Mat();
  expect_throws_naming([&] { slam.process(none); }, "without any image");
}

TEST(CoSlam, WithoutTagsThereIsNoWorldFrame) {
  // No tags up: the map may be built but there is no scale / world frame → not initialised.
  Rig rig(-1.0);
  CoSlam slam(rig.options());
  for (int k = 0; k < 3; ++k) {
    const FrameResult r = slam.process(rig.frame_set(k / 30.0));
    EXPECT_FALSE(r.initialized);
    EXPECT_NE(r.init_failure.find("too few tags"), std::string::npos) << r.init_failure;
    EXPECT_TRUE(r.dynamic_points.empty());
  }
  EXPECT_FALSE(slam.initialized());
}

TEST(CoSlam, InitialisesFromTheTagsAtTheFirstFrameSet) {
  // Expected accuracy from the initialiser tests: ~1 cm at the cameras. Bound 3 cm, 0.5°.
  Rig rig;
  CoSlam slam(rig.options());
  const FrameResult r = slam.process(rig.frame_set(0.0));
  ASSERT_TRUE(r.initialized) << r.init_failure;
  EXPECT_TRUE(r.initialized_now);
  for (int c = 0; c < 2; ++c) {
    const CameraOutput& co = r.cameras[static_cast<std::size_t>(c)];
    EXPECT_EQ(co.state, CameraState::kTracking);
    EXPECT_LT((co.T_world_camera.translation() - rig.true_pose(c).translation()).norm(), 0.03)
        << "camera " << c;
    EXPECT_LT(Eigen::AngleAxisd(co.T_world_camera.linear().transpose() * rig.true_pose(c).linear())
                  .angle(),
              deg_to_rad(0.5));
  }
  const auto pts = slam.map_points(PointClass::kStatic);
  EXPECT_GT(pts.size(), 100u);
  // The map is in the world frame: its points lie inside the room (x ∈ [−3.5, 6.5], y ∈
  // [−3.5, 4.5], z ∈ [0, 2.5]).
  int inside = 0;
  for (const PointOutput& p : pts) {
    inside += p.p_world.x() > -3.6 && p.p_world.x() < 6.6 && p.p_world.y() > -3.6 &&
              p.p_world.y() < 4.6 && p.p_world.z() > -0.1 && p.p_world.z() < 2.6;
  }
  EXPECT_GT(inside, static_cast<int>(0.95 * static_cast<double>(pts.size())));
}

TEST(CoSlam, ExternalTracksGiveTheSameResult) {
  // process_tracked with the same tracker on the same images must reproduce process().
  Rig rig;
  CoSlam a(rig.options()), b(rig.options());
  std::vector<std::unique_ptr<feature_tracker::FeatureTracker>> trackers;
  for (int c = 0; c < 2; ++c)
    trackers.push_back(std::make_unique<feature_tracker::FeatureTracker>(rig.options().tracker));
  for (int k = 0; k < 8; ++k) {
    const FrameSetInput set = rig.frame_set(k / 30.0);
    const FrameResult ra = a.process(set);
    std::vector<TrackedCameraInput> in(2);
    for (int c = 0; c < 2; ++c) {
      auto tf = trackers[static_cast<std::size_t>(c)]->process(
          set.cameras[static_cast<std::size_t>(c)].image, set.stamp);
      TrackedCameraInput& tc = in[static_cast<std::size_t>(c)];
      tc.present = true;
      tc.stamp = set.stamp;
      tc.tracks = tf.tracks;
      tc.lost = tf.lost;
      tc.grey = set.cameras[static_cast<std::size_t>(c)].image;
    }
    const FrameResult rb = b.process_tracked(set.stamp, in);
    ASSERT_EQ(ra.initialized, rb.initialized);
    for (int c = 0; c < 2; ++c) {
      EXPECT_EQ(ra.cameras[static_cast<std::size_t>(c)].T_world_camera.matrix(),
                rb.cameras[static_cast<std::size_t>(c)].T_world_camera.matrix())
          << "frame " << k << " camera " << c;
    }
    EXPECT_EQ(ra.counts.num_static, rb.counts.num_static);
  }
}

// The robots' half of distributed CoSLAM (issue 16): per camera the tracker, the AR tags
// detected on the robot, the set packed into a TrackSet and decoded as the base receives it.
// The base gets no image.
struct RobotFrontEnds {
  std::vector<std::unique_ptr<feature_tracker::FeatureTracker>> trackers;
  std::vector<std::string> names;
  std::uint32_t seq = 0;
  explicit RobotFrontEnds(const CoSlamOptions& o) : names(o.camera_names) {
    for (std::size_t c = 0; c < names.size(); ++c)
      trackers.push_back(std::make_unique<feature_tracker::FeatureTracker>(o.tracker));
  }
  std::vector<TrackedCameraInput> sets(const FrameSetInput& set, bool markers) {
    std::vector<TrackedCameraInput> in(names.size());
    for (std::size_t c = 0; c < names.size(); ++c) {
      const cv::Mat& img = set.cameras[c].image;
      feature_tracker::TrackSetData d = feature_tracker::make_track_set(
          trackers[c]->process(img, set.stamp), names[c], names[c] + "/camera");
      d.markers_detected = markers;
      if (markers) {
        feature_tracker::append_markers(detect_markers(img), d);
      }
      dds::Sample<msg::TrackSet> s;
      feature_tracker::to_msg(d, seq++, *s);
      feature_tracker::TrackSetData r = feature_tracker::from_msg(*s, "test");
      TrackedCameraInput& t = in[c];
      t.present = true;
      t.stamp = r.stamp;
      t.tracks = std::move(r.tracks);
      t.descriptors = std::move(r.descriptors);
      if (r.markers_detected) {
        t.markers.emplace();
        for (const auto& mc : r.markers) {
          MarkerObservation m;
          m.id = mc.id;
          for (std::size_t k = 0; k < 4; ++k)
            m.corners_px[k] = Eigen::Vector2d(mc.corners[2 * k], mc.corners[2 * k + 1]);
          t.markers->push_back(m);
        }
      }
    }
    return in;
  }
};

// The robots drive (r1 forward at 0.1 m/s, r2 turning at 0.1 rad/s) so that both paths map.
void drive(Rig& rig) {
  rig.world->set_command("r1", 0.1, 0.0, rig.world->now());
  rig.world->set_command("r2", 0.0, 0.1, rig.world->now());
}

TEST(CoSlam, TrackSetsWithoutImagesFollowTheImagePath) {
  // 3 s, both robots moving: the base fed packed track sets (positions at 1/64 px, descriptors
  // from births and re-checks only, tags detected on the robots) against the base tracking the
  // images itself. Both initialise at the first set at the same pose; then they differ only by
  // the quantisation and the descriptors' age (at most one re-check interval, 10 frames).
  Rig rig;
  CoSlam a(rig.options()), b(rig.options());
  RobotFrontEnds robots(rig.options());
  double worst_between = 0.0, worst_a = 0.0, worst_b = 0.0;
  int static_a = 0, static_b = 0, new_a = 0, new_b = 0, reg_a = 0, reg_b = 0;
  for (int k = 0; k < 90; ++k) {
    drive(rig);
    const FrameSetInput set = rig.frame_set(k / 30.0);
    const FrameResult ra = a.process(set);
    const FrameResult rb = b.process_tracked(set.stamp, robots.sets(set, !b.initialized()));
    ASSERT_TRUE(ra.initialized);
    ASSERT_TRUE(rb.initialized) << rb.init_failure;
    for (int c = 0; c < 2; ++c) {
      const auto& ca = ra.cameras[static_cast<std::size_t>(c)];
      const auto& cb = rb.cameras[static_cast<std::size_t>(c)];
      ASSERT_EQ(cb.state, CameraState::kTracking) << "set " << k << " camera " << c;
      const Eigen::Vector3d truth = rig.true_pose(c).translation();
      worst_between =
          std::max(worst_between,
                   (ca.T_world_camera.translation() - cb.T_world_camera.translation()).norm());
      worst_a = std::max(worst_a, (ca.T_world_camera.translation() - truth).norm());
      worst_b = std::max(worst_b, (cb.T_world_camera.translation() - truth).norm());
      if (k == 0) {
        EXPECT_LT((ca.T_world_camera.translation() - cb.T_world_camera.translation()).norm(), 1e-3);
      }
    }
    static_a = ra.counts.num_static;
    static_b = rb.counts.num_static;
    new_a += ra.new_points;
    new_b += rb.new_points;
    reg_a += ra.registered_points;
    reg_b += rb.registered_points;
  }
  std::printf(
      "track sets vs images over 3 s: |Δp| max %.4f m; error max %.4f (images) %.4f (sets) m;"
      " static %d / %d; new points %d / %d; registered %d / %d\n",
      worst_between, worst_a, worst_b, static_a, static_b, new_a, new_b, reg_a, reg_b);
  // Measured: |Δp| max 1.9 mm; error max 6.9 (images) / 7.0 (sets) mm; static 541 / 535; new
  // points 666 / 607; registered 140 / 113 (a descriptor up to 10 frames old matches a little
  // less often than one computed on the frame). Bounds with margin.
  EXPECT_LT(worst_b, 1.1 * worst_a + 0.005);
  EXPECT_LT(worst_between, 0.01);
  EXPECT_NEAR(static_b, static_a, 0.1 * static_a);
  EXPECT_NEAR(new_b, new_a, 0.15 * new_a);
  EXPECT_GT(reg_b, reg_a / 2);
}

TEST(CoSlam, ALostTrackSetIsAGapInATrackNotALostMap) {
  // Track-set path, robots moving: r2's sets are lost for 5 frames (30-34; tracks born in them
  // arrive without their birth descriptor) and r1's set at 45. Each camera keeps its tracks and
  // map links through the gap, tracks again in the first set after it, and the map is not lost:
  // the run stays within a few mm of the same run without losses.
  Rig rig_full, rig_gap;
  CoSlam full(rig_full.options()), gap(rig_gap.options());
  RobotFrontEnds robots_full(rig_full.options()), robots_gap(rig_gap.options());
  int static_before = 0;
  double worst_vs_full = 0.0;
  for (int k = 0; k < 75; ++k) {
    drive(rig_full);
    drive(rig_gap);
    const FrameSetInput sf = rig_full.frame_set(k / 30.0), sg = rig_gap.frame_set(k / 30.0);
    const FrameResult rf =
        full.process_tracked(sf.stamp, robots_full.sets(sf, !full.initialized()));
    // The robot tracks every frame; the network loses some of its sets.
    std::vector<TrackedCameraInput> in = robots_gap.sets(sg, !gap.initialized());
    const bool r2_lost = k >= 30 && k < 35, r1_lost = k == 45;
    if (r2_lost) in[1] = TrackedCameraInput{};
    if (r1_lost) in[0] = TrackedCameraInput{};
    const FrameResult rg = gap.process_tracked(sg.stamp, in);
    ASSERT_TRUE(rg.initialized);
    if (k == 29) static_before = rg.counts.num_static;
    for (int c = 0; c < 2; ++c) {
      const CameraOutput& co = rg.cameras[static_cast<std::size_t>(c)];
      const bool lost_now = c == 1 ? r2_lost : r1_lost;
      EXPECT_EQ(co.has_frame, !lost_now) << "set " << k << " camera " << c;
      EXPECT_EQ(co.state, CameraState::kTracking) << "set " << k << " camera " << c;
      if (lost_now) continue;
      worst_vs_full = std::max(
          worst_vs_full, (co.T_world_camera.translation() -
                          rf.cameras[static_cast<std::size_t>(c)].T_world_camera.translation())
                             .norm());
      EXPECT_LT((co.T_world_camera.translation() - rig_gap.true_pose(c).translation()).norm(), 0.05)
          << "set " << k << " camera " << c;
    }
    if (k == 35) {
      // r2's first set after the gap: most of its tracks are the ones it had (a gap, not a reset).
      EXPECT_GT(rg.cameras[1].num_registered, 25);
      EXPECT_GE(rg.counts.num_static, static_before * 9 / 10);
    }
  }
  std::printf("lost sets: max |p(gap) - p(no loss)| %.4f m; static points before the gap %d\n",
              worst_vs_full, static_before);
  // Measured: 1.1 mm.
  EXPECT_LT(worst_vs_full, 0.01);
}

TEST(CoSlam, AWiFiOutageWhileMovingResumesAtTheFirstSetAfterIt) {
  // Issue 16, per-robot pose tracking through an outage: is it needed for the map to survive?
  // r2's link is down for 1 s and for 3 s (30 / 90 sets lost) while both robots keep moving —
  // the worst case: the orbit controller stops a robot whose pose is 0.5 s old
  // (pose_deadline_s), so a robot moves at most 0.5 s into an outage. The robot tracks every
  // frame through it (its tracker runs on board); the base maps from r1 alone meanwhile. At the
  // first set after the outage r2's surviving tracks still link to their map points: r2 is
  // tracking again in that set, posed by PnP on them, within a centimetre of the truth.
  for (const int outage : {30, 90}) {
    Rig rig;
    CoSlam slam(rig.options());
    RobotFrontEnds robots(rig.options());
    const int from = 20, to = from + outage, frames = to + 10;
    int registered_after = -1;
    double error_after = 0.0, worst_after = 0.0;
    for (int k = 0; k < frames; ++k) {
      drive(rig);
      const FrameSetInput set = rig.frame_set(k / 30.0);
      std::vector<TrackedCameraInput> in = robots.sets(set, !slam.initialized());
      if (k >= from && k < to) in[1] = TrackedCameraInput{};
      const FrameResult r = slam.process_tracked(set.stamp, in);
      ASSERT_TRUE(r.initialized);
      ASSERT_EQ(r.cameras[0].state, CameraState::kTracking) << "set " << k;
      if (k < to) continue;
      const CameraOutput& c2 = r.cameras[1];
      ASSERT_EQ(c2.state, CameraState::kTracking) << outage << "-set outage, set " << k;
      const double e = (c2.T_world_camera.translation() - rig.true_pose(1).translation()).norm();
      if (k == to) {
        registered_after = c2.num_registered;
        error_after = e;
      }
      worst_after = std::max(worst_after, e);
    }
    std::printf(
        "outage of %d sets (%.1f s) while moving: first set after it: %d tracks posed by PnP, "
        "position error %.4f m; worst of the next 10 sets %.4f m\n",
        outage, outage / 30.0, registered_after, error_after, worst_after);
    // Measured: 1 s: 139 tracks posed, 5.6 mm (worst 7.1 mm); 3 s: 83 tracks, 7.1 mm (8.0 mm).
    EXPECT_GT(registered_after, 25) << outage;
    EXPECT_LT(worst_after, 0.05) << outage;
  }
}

TEST(CoSlam, AMissingFrameLeavesThatCameraAsItWas) {
  // Camera 2 has no image in sets 3–5: it is reported without a frame and keeps its pose;
  // camera 1 goes on; when camera 2's frames return it tracks again.
  Rig rig;
  CoSlam slam(rig.options());
  Eigen::Isometry3d before = Eigen::Isometry3d::Identity();
  for (int k = 0; k < 10; ++k) {
    FrameSetInput set = rig.frame_set(k / 30.0);
    if (k >= 3 && k <= 5) set.cameras[1].image = cv::Mat();
    const FrameResult r = slam.process(set);
    ASSERT_TRUE(r.initialized);
    if (k == 2) before = r.cameras[1].T_world_camera;
    if (k >= 3 && k <= 5) {
      EXPECT_FALSE(r.cameras[1].has_frame);
      EXPECT_EQ(r.cameras[1].T_world_camera.matrix(), before.matrix());
      EXPECT_TRUE(r.cameras[0].has_frame);
      EXPECT_EQ(r.cameras[0].state, CameraState::kTracking);
    }
    if (k >= 6) {
      EXPECT_TRUE(r.cameras[1].has_frame);
      EXPECT_EQ(r.cameras[1].state, CameraState::kTracking) << "set " << k;
      EXPECT_LT((r.cameras[1].T_world_camera.translation() - rig.true_pose(1).translation()).norm(),
                0.03);
    }
  }
}

TEST(CoSlam, ALostCameraRelocalisesAgainstTheMap) {
  // Camera 1 sees black frames for a while (every track dies, no pose: lost); when the scene
  // returns its new tracks are matched to the map by descriptor and PnP puts it back within
  // 3 cm of the truth.
  Rig rig;
  CoSlam slam(rig.options());
  bool was_lost = false, back = false;
  for (int k = 0; k < 20; ++k) {
    FrameSetInput set = rig.frame_set(k / 30.0);
    if (k >= 5 && k < 10) set.cameras[0].image = cv::Mat(480, 640, CV_8UC1, cv::Scalar(0));
    const FrameResult r = slam.process(set);
    ASSERT_TRUE(r.initialized);
    if (k >= 6 && k < 10) {
      EXPECT_EQ(r.cameras[0].state, CameraState::kLost) << "set " << k;
      was_lost = was_lost || r.cameras[0].state == CameraState::kLost;
    }
    if (k >= 10 && r.cameras[0].state == CameraState::kTracking) {
      back = true;
      EXPECT_LT((r.cameras[0].T_world_camera.translation() - rig.true_pose(0).translation()).norm(),
                0.03)
          << "set " << k;
    }
  }
  EXPECT_TRUE(was_lost);
  EXPECT_TRUE(back);
}

TEST(CoSlam, ACameraThatTurnsAwayLeavesTheGroupAndRejoins) {
  // Three robots; after initialisation robot 3 turns in place 100° away from the others (1 rad/s
  // for 1.75 s) and back. Turning in place into unmapped space gives no parallax for new points,
  // so it is lost there (measured at ≈ 2.3 s, when its PnP inliers drop below
  // PoseOptions::min_inliers; the frame before, its error reached 7 cm); cameras 1
  // and 2 keep tracking in group 0 throughout; when robot 3 looks back it relocalises against
  // the map and rejoins group 0, within 5 cm of the truth.
  Rig rig(100.0, {}, 3);
  CoSlam slam(rig.options());
  bool left = false, rejoined = false;
  for (int k = 0; k < 180; ++k) {
    const double t = k / 30.0;
    if (t >= 0.5 && t < 2.25) rig.world->set_command("r3", 0.0, -1.0, rig.world->now());
    if (t >= 2.5 && t < 4.25) rig.world->set_command("r3", 0.0, 1.0, rig.world->now());
    const FrameResult r = slam.process(rig.frame_set(t));
    ASSERT_TRUE(r.initialized) << r.init_failure;
    for (int c = 0; c < 2; ++c) {
      EXPECT_EQ(r.cameras[static_cast<std::size_t>(c)].state, CameraState::kTracking) << "t " << t;
      EXPECT_EQ(r.cameras[static_cast<std::size_t>(c)].group, 0) << "t " << t;
    }
    const CameraOutput& c3 = r.cameras[2];
    if (c3.state != CameraState::kTracking || c3.group != 0) left = true;
    // A camera reported as tracking in the group is never far off (measured worst: 7 cm before
    // being lost, 11 cm in the first relocalised frames).
    if (c3.state == CameraState::kTracking && c3.group == 0) {
      EXPECT_LT((c3.T_world_camera.translation() - rig.true_pose(2).translation()).norm(), 0.15)
          << "t " << t;
    }
    if (t > 5.0 && c3.state == CameraState::kTracking && c3.group == 0) {
      rejoined = true;
      EXPECT_LT((c3.T_world_camera.translation() - rig.true_pose(2).translation()).norm(), 0.05)
          << "t " << t;
    }
  }
  EXPECT_TRUE(left);
  EXPECT_TRUE(rejoined);
}

TEST(CoSlam, LensDistortionIsRemovedAtTheInput) {
  // Rendered through plumb_bob k1 = −0.2, k2 = 0.05 (≈ 9 px at the image corners); with the
  // calibration's coefficients the tags and tracks are undistorted and the initial poses are
  // as accurate as without distortion (3 cm); without them the tag fit is visibly worse.
  const std::vector<double> d{-0.2, 0.05, 0.0, 0.0, 0.0};
  Rig rig(100.0, d);
  CoSlam slam(rig.options(d));
  const FrameResult r = slam.process(rig.frame_set(0.0));
  ASSERT_TRUE(r.initialized) << r.init_failure;
  for (int c = 0; c < 2; ++c) {
    EXPECT_LT((r.cameras[static_cast<std::size_t>(c)].T_world_camera.translation() -
               rig.true_pose(c).translation())
                  .norm(),
              0.03);
  }
}

}  // namespace
}  // namespace encircle::coslam
