// TrackEvaluator on hand-made frames with a trivial ground truth, and the helpers it uses.
#include <gtest/gtest.h>

#include <cmath>

#include "encircle/core/check.hpp"
#include "encircle/feature_tracker/evaluation.hpp"
#include "encircle/feature_tracker/occlusion_scene.hpp"

namespace encircle::feature_tracker {
namespace {

constexpr double kTol = 1e-9;

// Truth of a static 100 × 100 scene: a pixel sees surface 0 at its own coordinates; the right
// half x >= 50 is surface 1 (label boundary between columns 49 and 50). Every point visible.
FrameTruth static_truth() {
  FrameTruth t;
  t.lift = [](cv::Point2d p) -> std::optional<SurfacePoint> {
    if (p.x < 0 || p.y < 0) return std::nullopt;
    return SurfacePoint{p.x >= 49.5 ? 1 : 0, p.x, p.y, 0.0};
  };
  t.project = [](const SurfacePoint& s) -> std::optional<Projection> {
    return Projection{cv::Point2d(s.u, s.v), true};
  };
  t.labels = cv::Mat(100, 100, CV_8UC1, cv::Scalar(0));
  t.labels(cv::Rect(50, 0, 50, 100)).setTo(1);
  return t;
}

TrackerFrame frame_with(std::uint64_t k, std::vector<Track> tracks) {
  TrackerFrame f;
  f.frame_index = k;
  f.width_px = 100;
  f.height_px = 100;
  f.tracks = std::move(tracks);
  return f;
}

Track track(std::uint64_t id, float x, float y, TrackStatus s = TrackStatus::kTracked) {
  return Track{id, x, y, 0, s};
}

TEST(LabelBoundaryDistance, IsTheDistanceToTheNearestLabelChange) {
  // Columns 49 | 50 differ: both are boundary pixels (0); column 40 is 9 px from column 49,
  // column 60 is 10 px from column 50.
  const cv::Mat d = label_boundary_distance(static_truth().labels);
  EXPECT_NEAR(d.at<float>(10, 49), 0.0, kTol);
  EXPECT_NEAR(d.at<float>(10, 50), 0.0, kTol);
  EXPECT_NEAR(d.at<float>(10, 40), 9.0, 1e-3);
  EXPECT_NEAR(d.at<float>(10, 60), 10.0, 1e-3);
  // One label only: no boundary anywhere.
  EXPECT_TRUE(
      std::isinf(label_boundary_distance(cv::Mat(5, 5, CV_8UC1, cv::Scalar(3))).at<float>(2, 2)));
  EXPECT_THROW(label_boundary_distance(cv::Mat(5, 5, CV_32FC1)), InvalidArgument);
}

TEST(TrackCoverage, CountsOccupiedCells) {
  // 2 × 2 cells of 50 × 50: tracks at (10, 10) and (20, 30) share the top-left cell; (80, 80)
  // is bottom-right → 2 of 4 cells.
  const std::vector<Track> t{track(1, 10, 10), track(2, 20, 30), track(3, 80, 80)};
  EXPECT_NEAR(track_coverage(t, {100, 100}, 2, 2), 0.5, kTol);
  EXPECT_NEAR(track_coverage({}, {100, 100}, 2, 2), 0.0, kTol);
}

TEST(TrackEvaluator, CountsFalseTracksNearBoundariesAndLifetimes) {
  EvaluationOptions o;
  o.false_error_px = 2.0;
  o.boundary_band_px = 3.0;
  o.coverage_cols = 2;
  o.coverage_rows = 2;
  TrackEvaluator ev(o);
  // Frame 0: three tracks are born on their points.
  ev.add_frame(
      frame_with(0, {track(1, 10, 10, TrackStatus::kNew), track(2, 45, 40, TrackStatus::kNew),
                     track(3, 80, 80, TrackStatus::kNew)}),
      static_truth());
  // Frame 1: track 1 stays (error 0); track 2 drifted 3 px right to x = 48 — false, 1 px from
  // the boundary column 49 → near; track 3 drifted 1.5 px (within 2 px → correct), far from
  // the boundary.
  ev.add_frame(frame_with(1, {track(1, 10, 10), track(2, 48, 40), track(3, 81.5f, 80)}),
               static_truth());
  // Frame 2: only track 2 remains, still false and near.
  ev.add_frame(frame_with(2, {track(2, 48, 40)}), static_truth());
  const TrackEvaluation r = ev.result();
  // Observations 3 + 3 + 1 = 7; false: track 2 in frames 1 and 2 = 2, both near the boundary
  // (1 px from column 49 <= 3 px); track 2 in frame 0 at x = 45 is 4 px away → not near.
  EXPECT_EQ(r.frames, 3u);
  EXPECT_EQ(r.observations, 7u);
  EXPECT_EQ(r.unevaluated_observations, 0u);
  EXPECT_EQ(r.false_observations, 2u);
  EXPECT_EQ(r.false_near_boundary_observations, 2u);
  EXPECT_EQ(r.near_boundary_observations, 2u);
  EXPECT_NEAR(r.false_fraction, 2.0 / 7.0, kTol);
  EXPECT_NEAR(r.mean_false_near_boundary_per_frame, 2.0 / 3.0, kTol);
  EXPECT_NEAR(r.mean_live_per_frame, 7.0 / 3.0, kTol);
  EXPECT_EQ(r.tracks, 3u);
  EXPECT_EQ(r.tracks_ever_false, 1u);
  EXPECT_EQ(r.tracks_ever_false_near_boundary, 1u);
  // Lifetimes 2, 3, 2 frames: mean 7/3, median 2.
  EXPECT_NEAR(r.mean_lifetime_frames, 7.0 / 3.0, kTol);
  EXPECT_NEAR(r.median_lifetime_frames, 2.0, kTol);
  // Correct observations: five, errors 0, 0, 0, 0, 1.5 → mean 0.3 px.
  EXPECT_NEAR(r.mean_error_px, 0.3, 1e-6);
  // Coverage on 2 × 2 cells: frames 0 and 1 use cells {0, 3} = 0.5, frame 2 cell {0} = 0.25.
  EXPECT_NEAR(r.mean_coverage, (0.5 + 0.5 + 0.25) / 3.0, kTol);
  ASSERT_EQ(r.per_frame.size(), 3u);
  EXPECT_EQ(r.per_frame[1].false_tracks, 1);
  EXPECT_EQ(r.per_frame[1].false_near_boundary, 1);
}

TEST(TrackEvaluator, HiddenPointIsFalseAndUnliftedTrackIsUnevaluated) {
  FrameTruth hidden = static_truth();
  hidden.project = [](const SurfacePoint& s) -> std::optional<Projection> {
    return Projection{cv::Point2d(s.u, s.v), false};  // exactly where it should be, but occluded
  };
  TrackEvaluator ev;
  ev.add_frame(
      frame_with(0, {track(1, 10, 10, TrackStatus::kNew), track(2, -0.4f, 5, TrackStatus::kNew)}),
      hidden);
  const auto r = ev.result();
  EXPECT_EQ(r.observations, 1u);
  EXPECT_EQ(r.unevaluated_observations, 1u);
  EXPECT_EQ(r.false_observations, 1u);
}

TEST(TrackEvaluator, RejectsIncompleteTruth) {
  TrackEvaluator ev;
  FrameTruth t = static_truth();
  t.project = nullptr;
  EXPECT_THROW(ev.add_frame(frame_with(0, {}), t), InvalidArgument);
  FrameTruth small = static_truth();
  small.labels = cv::Mat(10, 10, CV_8UC1, cv::Scalar(0));
  EXPECT_THROW(ev.add_frame(frame_with(0, {}), small), InvalidArgument);
}

TEST(OcclusionSceneTruth, BackgroundAndOccluderPointsMoveAsScripted) {
  OcclusionSceneOptions o;
  o.max_frames = 20;
  const OcclusionScene scene(o);
  const FrameTruth t0 = scene.truth(0);
  const FrameTruth t10 = scene.truth(10);
  // A background point far from the occluder (x = 500 > 60 + 150 + 15 · 1.5): moves with the
  // background offset d(10) - d(0).
  const cv::Point2d p(500.25, 200.5);
  const auto bg = t0.lift(p);
  ASSERT_TRUE(bg);
  EXPECT_EQ(bg->surface, OcclusionScene::kBackground);
  const auto pb = t10.project(*bg);
  ASSERT_TRUE(pb);
  const cv::Point2d d = scene.background_offset(10) - scene.background_offset(0);
  EXPECT_NEAR(pb->pixel.x, p.x + d.x, 1e-9);
  EXPECT_NEAR(pb->pixel.y, p.y + d.y, 1e-9);
  EXPECT_TRUE(pb->visible);
  // A point on the occluder moves with it: 10 frames × 1.5 px = 15 px right.
  const cv::Point2d q(100.0, 200.0);
  const auto oc = t0.lift(q);
  ASSERT_TRUE(oc);
  EXPECT_EQ(oc->surface, OcclusionScene::kOccluder);
  const auto po = t10.project(*oc);
  ASSERT_TRUE(po);
  EXPECT_NEAR(po->pixel.x, 115.0, 1e-9);
  EXPECT_NEAR(po->pixel.y, 200.0, 1e-9);
  // A background point just right of the occluder in frame 0 (x = 215, edge at 210) is
  // covered by frame 10 (edge at 225): hidden.
  const auto covered = t0.lift({215.0, 200.0});
  ASSERT_TRUE(covered);
  EXPECT_EQ(covered->surface, OcclusionScene::kBackground);
  EXPECT_FALSE(t10.project(*covered)->visible);
  // Labels agree with on_occluder.
  EXPECT_EQ(t10.labels.at<std::uint8_t>(200, 220), OcclusionScene::kOccluder);
  EXPECT_EQ(t10.labels.at<std::uint8_t>(200, 230), OcclusionScene::kBackground);
}

TEST(OcclusionScene, RenderingIsDeterministicAndShowsTheOccluder) {
  OcclusionSceneOptions o;
  o.max_frames = 5;
  const OcclusionScene a(o), b(o);
  const cv::Mat fa = a.render(3), fb = b.render(3);
  ASSERT_EQ(fa.type(), CV_8UC1);
  EXPECT_EQ(cv::norm(fa, fb, cv::NORM_INF), 0.0);
  // The occluder's palette is darker (0–150) than the background's (60–230).
  const cv::Rect occ(80, 100, 100, 200), bg(400, 100, 100, 200);
  EXPECT_LT(cv::mean(fa(occ))[0] + 20.0, cv::mean(fa(bg))[0]);
  EXPECT_THROW(a.render(6), InvalidArgument);
}

}  // namespace
}  // namespace encircle::feature_tracker
