// The CoSlam pipeline on rendered frames (sim_camera + world_sim, no DDS): option and input
// validation, initialisation from the tags at the first frame set, the external-tracks path
// agreeing with the internal one, lens distortion handled at the input.
#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <vector>

#include "encircle/core/check.hpp"
#include "encircle/coslam/coslam.hpp"
#include "encircle/sim_camera/renderer.hpp"
#include "encircle/sim_camera/scene.hpp"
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

void expect_throws_naming(const std::function<void()>& f, const std::string& what) {
  try {
    f();
    FAIL() << "expected InvalidArgument mentioning " << what;
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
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
      in[static_cast<std::size_t>(c)] = TrackedCameraInput{
          true, set.stamp, tf.tracks, tf.lost, set.cameras[static_cast<std::size_t>(c)].image};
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
