// Camera tracking (src/tracking.hpp) on synthetic frames: a camera's tracks at the projections
// of a known map, ingested (lost and vanished tracks unlinked), its pose by PnP after a move,
// held when the tracks stand still, lost with too few static points, and relocalised by
// descriptor matching on a textured image (and not with descriptors of another image).
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "test_support.hpp"
#include "tracking.hpp"

namespace encircle::coslam {
namespace {

using testing::look_at;

const Eigen::Isometry3d kT0 = look_at({0.0, 0.0, 1.0}, {0.0, 3.0, 1.0});

// T0 moved 5 cm sideways and turned by 1°.
Eigen::Isometry3d moved() {
  Eigen::Isometry3d T_wc = kT0.inverse();
  T_wc.translation() += Eigen::Vector3d(0.05, 0.01, 0.0);
  T_wc.linear() =
      Eigen::AngleAxisd(0.0175, Eigen::Vector3d::UnitZ()).toRotationMatrix() * T_wc.linear();
  return T_wc.inverse();
}

std::vector<Eigen::Vector3d> wall(int n, unsigned seed = 5) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> pts;
  // 2.5-3.5 m ahead, within the image from both poses (half-width 1.24 m at 2.5 m).
  for (int i = 0; i < n; ++i) pts.emplace_back(u(rng), 3.0 + 0.5 * u(rng), 1.0 + 0.7 * u(rng));
  return pts;
}

// The tracker's output: track i + 1 at the projection of point i (float pixels, as trackers give).
TrackedCameraInput frame_at(const Eigen::Isometry3d& T, const std::vector<Eigen::Vector3d>& pts,
                            std::uint32_t age) {
  TrackedCameraInput in;
  in.present = true;
  in.stamp = Time::from_seconds(age / 30.0);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector2d uv = testing::kCamera.project_ideal(T * pts[i]);
    EXPECT_TRUE(testing::kCamera.contains(uv, 0.0)) << "point " << i << " at " << uv.transpose();
    in.tracks.push_back(feature_tracker::Track{i + 1, static_cast<float>(uv.x()),
                                               static_cast<float>(uv.y()), age,
                                               feature_tracker::TrackStatus::kTracked});
  }
  return in;
}

CameraRuntime camera_at(const Eigen::Isometry3d& T) {
  CameraRuntime cr;
  cr.name = "r1";
  cr.camera = cr.ideal = testing::kCamera;
  cr.state = CameraState::kTracking;
  cr.T_cw = cr.T_cw_prev = T;
  return cr;
}

// Points of the map linked to the tracks of camera 0 (static, precise).
void add_linked(Map& map, const CameraRuntime& cr, const std::vector<Eigen::Vector3d>& pts) {
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const CurrentView v{0, i + 1, cr.view_of(cr.tracks.at(i + 1).uv_px)};
    map.add_point(pts[i], Eigen::Matrix3d::Identity() * 1e-6, std::span(&v, 1), 0,
                  PointClass::kStatic);
  }
}

double angle_between(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear() * b.linear().transpose()).angle();
}

TEST(Tracking, IngestUndistortsAndUnlinksEndedTracks) {
  const auto pts = wall(30);
  Map map(1);
  CameraRuntime cr = camera_at(kT0);
  ingest_tracks(cr, 0, frame_at(kT0, pts, 0), map);
  ASSERT_EQ(cr.order.size(), pts.size());
  EXPECT_FALSE(cr.tracks.at(1).has_prev_uv);
  add_linked(map, cr, pts);
  TrackedCameraInput next = frame_at(kT0, pts, 1);
  // Track 1 ended with a loss record; track 2 vanished without one (another tracker).
  next.lost.push_back(feature_tracker::LostTrack{1});
  next.tracks.erase(next.tracks.begin(), next.tracks.begin() + 2);
  ingest_tracks(cr, 0, next, map);
  EXPECT_EQ(cr.order.size(), pts.size() - 2);
  EXPECT_EQ(cr.tracks.count(1), 0u);
  EXPECT_EQ(cr.tracks.count(2), 0u);
  EXPECT_EQ(map.point_of_track(0, 1), nullptr);
  EXPECT_EQ(map.point_of_track(0, 2), nullptr);
  EXPECT_NE(map.point_of_track(0, 3), nullptr);
  EXPECT_TRUE(cr.tracks.at(3).has_prev_uv);
  EXPECT_EQ(cr.tracks.at(3).age, 1u);
  // No frame: the state stays, the camera is not present.
  ingest_tracks(cr, 0, TrackedCameraInput{}, map);
  EXPECT_FALSE(cr.present);
  EXPECT_EQ(cr.order.size(), pts.size() - 2);
}

TEST(Tracking, PoseAfterAMoveThenHeldWhenStandingStill) {
  const auto pts = wall(150);
  Map map(1);
  CameraRuntime cr = camera_at(kT0);
  ingest_tracks(cr, 0, frame_at(kT0, pts, 0), map);
  add_linked(map, cr, pts);
  const MovingRegion region{MovingObjectOptions{}};
  const Eigen::Isometry3d T1 = moved();
  ingest_tracks(cr, 0, frame_at(T1, pts, 1), map);
  update_pose(cr, 0, map, region, PoseOptions{}, PnpOptions{}, 1.0);
  ASSERT_EQ(cr.state, CameraState::kTracking);
  EXPECT_FALSE(cr.stationary);
  // (The 5 cm step and the 1° turn shift the image in opposite directions: ~1.5 px net.)
  EXPECT_GT(cr.median_motion_px, 1.0);
  // Float pixels (≈ 1e-5 px) on exact points: sub-millimetre, sub-milliradian.
  EXPECT_LT((cr.T_cw.inverse().translation() - T1.inverse().translation()).norm(), 1e-3);
  EXPECT_LT(angle_between(cr.T_cw, T1), 1e-3);
  EXPECT_GE(cr.num_registered, 100);  // ≤ 2 per block of the 16 × 12 grid
  EXPECT_TRUE(cr.T_cw_prev.isApprox(kT0, 1e-12));
  // The same pixels again: the camera stands still, its pose is held, its velocity zero.
  const Eigen::Isometry3d held = cr.T_cw;
  ingest_tracks(cr, 0, frame_at(T1, pts, 2), map);
  update_pose(cr, 0, map, region, PoseOptions{}, PnpOptions{}, 1.0);
  EXPECT_TRUE(cr.stationary);
  EXPECT_EQ(cr.median_motion_px, 0.0);
  EXPECT_TRUE(cr.T_cw.isApprox(held, 0.0));
  EXPECT_TRUE(cr.T_cw_prev.isApprox(held, 0.0));
  // With the hold disabled the pose is estimated again.
  PoseOptions no_hold;
  no_hold.stationary_median_px = 0.0;
  update_pose(cr, 0, map, region, no_hold, PnpOptions{}, 1.0);
  EXPECT_FALSE(cr.stationary);
  EXPECT_LT((cr.T_cw.inverse().translation() - T1.inverse().translation()).norm(), 1e-3);
}

TEST(Tracking, FewerStaticPointsThanTheInlierMinimumLosesTheCamera) {
  const auto pts = wall(150);
  Map map(1);
  CameraRuntime cr = camera_at(kT0);
  ingest_tracks(cr, 0, frame_at(kT0, pts, 0), map);
  // Only 20 of the 150 tracks are linked to map points (< min_inliers = 25).
  add_linked(map, cr, std::vector<Eigen::Vector3d>(pts.begin(), pts.begin() + 20));
  ingest_tracks(cr, 0, frame_at(moved(), pts, 1), map);
  update_pose(cr, 0, map, MovingRegion{MovingObjectOptions{}}, PoseOptions{}, PnpOptions{}, 1.0);
  EXPECT_EQ(cr.state, CameraState::kLost);
  EXPECT_EQ(cr.lost_frames, 1);
  EXPECT_LE(cr.num_registered, 20);
  EXPECT_TRUE(cr.T_cw.isApprox(kT0, 0.0));  // not moved by a pose it does not trust
}

cv::Mat texture(unsigned seed) {
  cv::Mat grey(480, 640, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(grey, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(grey, grey, cv::Size(5, 5), 1.5);
  return grey;
}

TEST(Tracking, RelocalisesByDescriptorsThenPnp) {
  const auto pts = wall(120);
  const Eigen::Isometry3d T1 = moved();
  const cv::Mat image = texture(3);
  feature_tracker::BriefExtractor brief;
  brief.set_image(image);
  // The map: the points with the descriptors the camera will see, not linked to it.
  Map map(1);
  CameraRuntime cr = camera_at(kT0);  // last pose: 5 cm and 1° off
  cr.brief = std::make_unique<feature_tracker::BriefExtractor>();
  TrackedCameraInput in = frame_at(T1, pts, 40);
  in.grey = image;
  ingest_tracks(cr, 0, in, map);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const std::uint64_t id =
        map.add_point(pts[i], Eigen::Matrix3d::Identity() * 1e-6, {}, 0, PointClass::kStatic);
    MapPoint* p = map.find(id);
    p->descriptor = brief.compute(cr.tracks.at(i + 1).raw_px);
    p->has_descriptor = true;
  }
  cr.state = CameraState::kLost;
  cr.lost_frames = 3;
  ASSERT_TRUE(relocalize(cr, 0, map, 40, RelocalizationOptions{}, 60, 30, PnpOptions{}));
  EXPECT_EQ(cr.state, CameraState::kTracking);
  EXPECT_EQ(cr.lost_frames, 0);
  EXPECT_LT((cr.T_cw.inverse().translation() - T1.inverse().translation()).norm(), 1e-3);
  EXPECT_LT(angle_between(cr.T_cw, T1), 1e-3);
  EXPECT_GE(cr.num_registered, 100);
  int linked = 0;
  for (std::uint64_t id : cr.order) linked += map.point_of_track(0, id) != nullptr;
  EXPECT_EQ(linked, cr.num_registered);
}

TEST(Tracking, NoRelocalisationOnDescriptorsOfAnotherScene) {
  const auto pts = wall(120);
  const cv::Mat other = texture(4);
  feature_tracker::BriefExtractor brief;
  brief.set_image(other);
  Map map(1);
  CameraRuntime cr = camera_at(kT0);
  cr.brief = std::make_unique<feature_tracker::BriefExtractor>();
  TrackedCameraInput in = frame_at(moved(), pts, 40);
  in.grey = texture(3);
  ingest_tracks(cr, 0, in, map);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const std::uint64_t id =
        map.add_point(pts[i], Eigen::Matrix3d::Identity() * 1e-6, {}, 0, PointClass::kStatic);
    map.find(id)->descriptor = brief.compute(cr.tracks.at(i + 1).raw_px);
    map.find(id)->has_descriptor = true;
  }
  cr.state = CameraState::kLost;
  cr.lost_frames = 3;
  EXPECT_FALSE(relocalize(cr, 0, map, 40, RelocalizationOptions{}, 60, 30, PnpOptions{}));
  EXPECT_EQ(cr.state, CameraState::kLost);
  EXPECT_EQ(cr.lost_frames, 4);
  // Points not seen for longer than recent_frames are not candidates at all.
  RelocalizationOptions ro;
  ro.recent_frames = 10;
  EXPECT_FALSE(relocalize(cr, 0, map, 40, ro, 256, 6, PnpOptions{}));
}

// Points 2-6 m ahead of kT0 at spread depths, within the image from poses a few cm / degrees
// away.
std::vector<Eigen::Vector3d> deep_scene(int n) {
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) {
    const double depth = 4.0 + 2.0 * u(rng);
    pts.emplace_back(0.3 * depth * u(rng), depth, 1.0 + 0.2 * depth * u(rng));
  }
  return pts;
}

// kT0 moved `side` m along the image's x axis (sideways) and turned by `yaw` rad.
Eigen::Isometry3d sideways(double side, double yaw) {
  Eigen::Isometry3d T_wc = kT0.inverse();
  T_wc.translation() += side * T_wc.linear().col(0);
  T_wc.linear() =
      Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * T_wc.linear();
  return T_wc.inverse();
}

// The parallax check over 30 frames: `estimate` is the pose the camera holds at frame 30, `truth`
// where its tracks were seen from.
CameraRuntime parallax_after(const Eigen::Isometry3d& truth, const Eigen::Isometry3d& estimate,
                             const PoseOptions& po = {}) {
  const auto pts = deep_scene(200);
  Map map(1);
  CameraRuntime cr = camera_at(kT0);
  const MovingRegion region{MovingObjectOptions{}};
  ingest_tracks(cr, 0, frame_at(kT0, pts, 0), map);
  add_linked(map, cr, pts);
  check_parallax(cr, 0, 0, map, region, po);
  EXPECT_TRUE(std::isnan(cr.parallax_share));  // nothing to compare with yet
  ingest_tracks(cr, 0, frame_at(truth, pts, 30), map);
  cr.T_cw = estimate;
  check_parallax(cr, 0, 30, map, region, po);
  return cr;
}

TEST(Tracking, ParallaxCheckFlagsAPoseThatDoesNotTranslate) {
  // 12 cm sideways past points at 2-6 m: one rotation explains few tracks; the translation the
  // parallax needs is close to the true one.
  const Eigen::Isometry3d T1 = sideways(0.12, 0.01);
  const CameraRuntime moving = parallax_after(T1, T1);
  EXPECT_LT(moving.parallax_share, 0.3);
  EXPECT_GT(moving.parallax_translation_m, 0.06);
  EXPECT_LT(moving.parallax_translation_m, 0.24);
  EXPECT_NEAR(moving.parallax_moved_m, 0.12, 1e-9);
  EXPECT_FALSE(moving.translation_suspect);
  // The same tracks with the pose frozen where it stood (a turn instead): flagged.
  Eigen::Isometry3d turned = kT0.inverse();
  turned.linear() = T1.inverse().linear();
  const CameraRuntime frozen = parallax_after(T1, turned.inverse());
  EXPECT_DOUBLE_EQ(frozen.parallax_share, moving.parallax_share);
  EXPECT_LT(frozen.parallax_moved_m, 1e-9);
  EXPECT_TRUE(frozen.translation_suspect);
  // A pure turn needs no translation: every track is explained, nothing is flagged.
  const Eigen::Isometry3d T2 = sideways(0.0, 0.05);
  const CameraRuntime turning = parallax_after(T2, T2);
  EXPECT_GT(turning.parallax_share, 0.99);
  EXPECT_FALSE(turning.translation_suspect);
  // Disabled: not run.
  PoseOptions off;
  off.parallax_window_frames = 0;
  const CameraRuntime unchecked = parallax_after(T1, turned.inverse(), off);
  EXPECT_TRUE(std::isnan(unchecked.parallax_share));
  EXPECT_FALSE(unchecked.translation_suspect);
}

}  // namespace
}  // namespace encircle::coslam
