// The FrameTruth of rendered frames (tracker_eval::RenderedTruth): a pixel lifted to its surface
// point projects back onto itself, static points stay put under a static camera, target points
// move with the target, and the moving-object band marks the target and nothing far from it.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "encircle/core/check.hpp"
#include "encircle/tracker_eval/rendered_truth.hpp"
#include "encircle/tracker_eval/scenario.hpp"

namespace encircle::tracker_eval {
namespace {

const sim_camera::Scene& scene() {
  static const sim_camera::Scene s(scenario_scene_options());
  return s;
}

// Frames 0 and 30 (1 s later) of the static-crossing scenario.
struct TwoFrames {
  std::unique_ptr<RenderedScenario> scenario;
  ScenarioFrame first, later;
};
const TwoFrames& static_frames() {
  static const TwoFrames f = [] {
    TwoFrames t;
    ScenarioOptions o;
    o.kind = ScenarioKind::kStaticCrossing;
    o.frames = 31;
    t.scenario = std::make_unique<RenderedScenario>(scene(), o);
    ScenarioFrame sf;
    while (t.scenario->next(sf)) {
      if (sf.index == 0) t.first = sf;
      if (sf.index == 30) t.later = sf;
    }
    return t;
  }();
  return f;
}

// Lifting and projecting use the same pinhole model; only floating-point rounding separates them.
constexpr double kRoundTripTolPx = 1e-6;

TEST(RenderedTruth, LiftedPixelsProjectBackOntoThemselvesAndAreVisible) {
  const auto& f = static_frames();
  const RenderedTruth truth(f.scenario->renderer(), f.first.frame, f.first.inputs);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(0.0, 639.0), uy(0.0, 479.0);
  int lifted = 0, on_target = 0;
  for (int i = 0; i < 500; ++i) {
    const cv::Point2d px(ux(rng), uy(rng));
    const auto p = truth.lift(px);
    ASSERT_TRUE(p) << "the room is closed: every pixel sees a surface (" << px << ")";
    ++lifted;
    if (p->surface == kSurfaceTarget) ++on_target;
    const auto q = truth.project(*p);
    ASSERT_TRUE(q);
    EXPECT_NEAR(q->pixel.x, px.x, kRoundTripTolPx);
    EXPECT_NEAR(q->pixel.y, px.y, kRoundTripTolPx);
    EXPECT_TRUE(q->visible) << "the front-most surface passes its own depth test at " << px;
  }
  EXPECT_EQ(lifted, 500);
  // The target covers about 135 × 290 px of 640 × 480 (13 %): some samples land on it.
  EXPECT_GT(on_target, 20);
}

TEST(RenderedTruth, StaticPointsStayPutForAStaticCamera) {
  const auto& f = static_frames();
  const RenderedTruth t0(f.scenario->renderer(), f.first.frame, f.first.inputs);
  const RenderedTruth t30(f.scenario->renderer(), f.later.frame, f.later.inputs);
  // Right part of the image: the target (x ≈ 152–287 px at frame 0, 20 px further at 30) never
  // gets there, so these background points stay visible at the same pixel.
  for (const cv::Point2d px :
       {cv::Point2d(500.3, 100.7), cv::Point2d(600.0, 400.0), cv::Point2d(450.5, 250.25)}) {
    const auto p = t0.lift(px);
    ASSERT_TRUE(p);
    EXPECT_EQ(p->surface, kSurfaceStatic);
    const auto q = t30.project(*p);
    ASSERT_TRUE(q);
    EXPECT_NEAR(q->pixel.x, px.x, kRoundTripTolPx);
    EXPECT_NEAR(q->pixel.y, px.y, kRoundTripTolPx);
    EXPECT_TRUE(q->visible);
  }
}

TEST(RenderedTruth, TargetPointsMoveWithTheTarget) {
  const auto& f = static_frames();
  const RenderedTruth t0(f.scenario->renderer(), f.first.frame, f.first.inputs);
  const RenderedTruth t30(f.scenario->renderer(), f.later.frame, f.later.inputs);
  // The target starts at x = -0.3 m, 1.92 m in front of the camera (which looks +y, image
  // right = world +x): its centre is at u = 319.5 + 643 · (-0.3) / 1.92 ≈ 219 px.
  const cv::Point2d px(219.0, 240.0);
  const auto p = t0.lift(px);
  ASSERT_TRUE(p);
  ASSERT_EQ(p->surface, kSurfaceTarget);
  const auto w0 = t0.to_world(*p);
  ASSERT_TRUE(w0);
  const double depth_m = w0->y() - (-1.92);  // along the optical axis (+y)
  // In 1 s the target drives 0.06 m along +x at constant y and heading: the point moves
  // Δu = 643 · 0.06 / depth to the right (depth ≈ 1.74 m on the front face: Δu ≈ 22 px), Δv = 0.
  // World time after 300 steps of round(1e9 / 300) ns is 1 s - 100 ns: 4e-7 px short.
  const double expected_du = 643.0 * 0.06 / depth_m;
  const auto q = t30.project(*p);
  ASSERT_TRUE(q);
  EXPECT_NEAR(q->pixel.x - px.x, expected_du, 1e-3);
  EXPECT_NEAR(q->pixel.y, px.y, 1e-6);
  EXPECT_TRUE(q->visible);
}

TEST(RenderedTruth, MovingObjectBandMarksTheTargetAndItsEdgeOnly) {
  const auto& f = static_frames();
  const RenderedTruth t(f.scenario->renderer(), f.first.frame, f.first.inputs);
  const double band = 6.0;
  EXPECT_TRUE(t.near_moving_object({219.0, 240.0}, band)) << "on the target";
  // The target's right edge at frame 0: the first non-target pixel right of the centre row.
  int edge = 219;
  while (edge < 639 && t.moving_labels().at<std::uint8_t>(240, edge + 1) != 0) ++edge;
  ASSERT_LT(edge, 400);
  EXPECT_TRUE(t.near_moving_object({edge + 5.0, 240.0}, band)) << "5 px right of the edge";
  EXPECT_FALSE(t.near_moving_object({edge + 12.0, 240.0}, band)) << "12 px right of the edge";
  EXPECT_FALSE(t.near_moving_object({600.0, 100.0}, band));
  EXPECT_GT(t.target_pixel_count(), 20000);  // ≈ 135 × 290 px
}

TEST(RenderedTruth, RefusesADroppedFrame) {
  const auto& f = static_frames();
  sim_camera::RenderedFrame dropped;
  dropped.dropped = true;
  EXPECT_THROW(RenderedTruth(f.scenario->renderer(), dropped, f.first.inputs), InvalidArgument);
}

}  // namespace
}  // namespace encircle::tracker_eval
