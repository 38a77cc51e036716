// Seed 000 §III-A.2, Figs. 2–3 on rendered simulation frames: a robot orbiting the moving target
// (0.3 m/s on the 1.92 m orbit, target 0.06 m/s; seed 000 §IV-B) and a static camera with the
// target crossing its view. Without the BRIEF re-check, background tracks that the target covers
// are dragged along its boundary; with it they are dropped. Each track is checked against the
// renderer's ground truth (tracker_eval::RenderedTruth) by feature_tracker::TrackEvaluator and
// tracker_eval::TrackOutcomeClassifier; 90 frames (3 s) per scenario, deterministic.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <string>

#include "encircle/core/check.hpp"
#include "encircle/feature_tracker/evaluation.hpp"
#include "encircle/feature_tracker/tracker.hpp"
#include "encircle/tracker_eval/rendered_truth.hpp"
#include "encircle/tracker_eval/scenario.hpp"
#include "encircle/tracker_eval/track_outcomes.hpp"

namespace encircle::tracker_eval {
namespace {

constexpr int kFrames = 90;

const sim_camera::Scene& scene() {
  static const sim_camera::Scene s(scenario_scene_options());
  return s;
}

struct Result {
  feature_tracker::TrackEvaluation eval;
  OutcomeSummary outcomes;
  std::uint64_t false_near_boundary_born_static = 0;  // evaluator, observations
};

// One scenario rendered once, tracked with the re-check off and with the defaults.
struct ScenarioRuns {
  Result off, on;
  int frames_whole_target_in_view = 0;
  double min_range_m = 1e9, max_range_m = 0.0;
};

constexpr int kDefaultInterval = 10;  // TrackerOptions default: every 10 frames, Hamming > 30 drops

void report(ScenarioKind kind, const char* name, const Result& r) {
  std::printf(
      "[tracker_eval] %s %s: false %.4f | false near boundary born static %.1f/frame | static "
      "tracks: correct %.3f lost at occlusion %.3f drifted %.3f false near boundary %.3f | on "
      "target %.1f/frame | median err static %.3f px\n",
      to_string(kind), name, r.eval.false_fraction,
      static_cast<double>(r.false_near_boundary_born_static) / kFrames,
      r.outcomes.born_static.fraction(TrackOutcome::kCorrect),
      r.outcomes.born_static.fraction(TrackOutcome::kLostAtOcclusion),
      r.outcomes.born_static.fraction(TrackOutcome::kDrifted),
      r.outcomes.born_static.fraction(TrackOutcome::kFalseNearBoundary),
      r.outcomes.mean_correct_on_target_per_frame, r.outcomes.median_error_static_px);
}

ScenarioRuns run(ScenarioKind kind) {
  ScenarioOptions so;
  so.kind = kind;
  so.frames = kFrames;
  RenderedScenario scenario(scene(), so);
  feature_tracker::TrackerOptions off_options;
  off_options.recheck_interval_frames = 0;
  feature_tracker::TrackerOptions on_options;
  on_options.recheck_interval_frames = kDefaultInterval;
  struct Config {
    explicit Config(const feature_tracker::TrackerOptions& o, Result* r) : tracker(o), out(r) {}
    feature_tracker::FeatureTracker tracker;
    feature_tracker::TrackEvaluator evaluator;
    TrackOutcomeClassifier classifier;
    Result* out;
  };
  ScenarioRuns runs;
  Config configs[] = {Config(off_options, &runs.off), Config(on_options, &runs.on)};
  ScenarioFrame sf;
  while (scenario.next(sf)) {
    const RenderedTruth truth(scenario.renderer(), sf.frame, sf.inputs);
    const auto frame_truth = truth.frame_truth();
    for (auto& c : configs) {
      const auto f = c.tracker.process(sf.frame.image, sf.time);
      c.evaluator.add_frame(f, frame_truth);
      c.classifier.add_frame(f, truth);
    }
    const auto& robot = sf.truth.robots.front();
    if (robot.sees_whole_target) ++runs.frames_whole_target_in_view;
    runs.min_range_m = std::min(runs.min_range_m, robot.distance_to_target_m);
    runs.max_range_m = std::max(runs.max_range_m, robot.distance_to_target_m);
  }
  for (auto& c : configs) {
    c.out->eval = c.evaluator.result();
    c.out->outcomes = c.classifier.result();
    for (const auto& [surface, n] : c.out->eval.false_near_boundary_by_birth_surface) {
      if (!is_dynamic_surface(surface)) c.out->false_near_boundary_born_static += n;
    }
  }
  report(kind, "recheck off", runs.off);
  report(kind, "recheck 10/30", runs.on);
  return runs;
}

// Each scenario runs once per test process (ctest runs every test in its own process, so the
// tests below are grouped by scenario: each renders one scenario, 2.5–3 s).
const ScenarioRuns& cached(ScenarioKind kind) {
  static std::map<int, ScenarioRuns> runs;
  auto it = runs.find(static_cast<int>(kind));
  if (it == runs.end()) it = runs.emplace(static_cast<int>(kind), run(kind)).first;
  return it->second;
}

// Measured (90 frames, texture / noise seeds 1, 2, 3) — false observations of background-born
// tracks within 6 px of the target, per frame, off -> on:
//   orbit  91.4 -> 9.8, 81.7 -> 7.6, 84.6 -> 6.0   (ratio 0.107, 0.093, 0.071)
//   static 43.6 -> 14.1, 44.8 -> 12.9, 41.0 -> 10.7 (ratio 0.32, 0.29, 0.26; the ratio falls
//          with the run length, 0.16 at 240 frames: the pile-up grows without the re-check)
// The failure must show at all without the re-check (measured 82–91 orbit, 41–45 static).
// Fig. 2: LK alone never loses a background track as the target covers it (measured 0 of ~1020
// orbit and 0 of 803 static tracks); the re-check drops 2.6–4.9 % of them right there.
struct FalseTrackBounds {
  double max_on_off_ratio;
  double min_false_near_per_frame_off;
};
constexpr FalseTrackBounds kOrbitBounds{0.2, 40.0};
constexpr FalseTrackBounds kStaticBounds{0.5, 20.0};
constexpr double kMaxLostAtOcclusionOff = 0.005;
constexpr double kMinLostAtOcclusionOn = 0.015;

void expect_recheck_removes_boundary_tracks(ScenarioKind kind, const FalseTrackBounds& b) {
  const ScenarioRuns& r = cached(kind);
  EXPECT_GT(static_cast<double>(r.off.false_near_boundary_born_static) / kFrames,
            b.min_false_near_per_frame_off);
  EXPECT_LT(static_cast<double>(r.on.false_near_boundary_born_static),
            b.max_on_off_ratio * static_cast<double>(r.off.false_near_boundary_born_static));
  EXPECT_LT(r.on.eval.false_fraction, r.off.eval.false_fraction);
  const auto& off = r.off.outcomes.born_static;
  const auto& on = r.on.outcomes.born_static;
  EXPECT_LE(off.fraction(TrackOutcome::kLostAtOcclusion), kMaxLostAtOcclusionOff);
  EXPECT_GE(on.fraction(TrackOutcome::kLostAtOcclusion), kMinLostAtOcclusionOn);
  EXPECT_LT(on.fraction(TrackOutcome::kFalseNearBoundary),
            off.fraction(TrackOutcome::kFalseNearBoundary));
}

// Median image error of correct background observations (measured, seeds 1–3: static 0.021 px
// with and without the re-check; orbit 0.130–0.142 px, where LK's translation-only window
// slowly slides under the perspective change of the floor and walls). CoSLAM needs tracks on
// the target to see its dynamic points: the re-check must not strip them (measured per frame,
// off -> on: orbit 175.5 -> 174.7, static 188.9 -> 193.3), nor the spread of the tracks.
constexpr double kMaxMedianErrorStaticCameraPx = 0.06;
constexpr double kMaxMedianErrorOrbitPx = 0.3;

void expect_precision(ScenarioKind kind, double max_median_error_px) {
  const ScenarioRuns& r = cached(kind);
  for (const Result* x : {&r.off, &r.on}) {
    EXPECT_LT(x->outcomes.median_error_static_px, max_median_error_px);
    EXPECT_GT(x->outcomes.median_error_static_px, 0.0);
  }
}

void expect_target_tracks_and_coverage_kept(ScenarioKind kind) {
  const ScenarioRuns& r = cached(kind);
  EXPECT_GT(r.on.outcomes.mean_correct_on_target_per_frame,
            0.9 * r.off.outcomes.mean_correct_on_target_per_frame);
  EXPECT_EQ(r.on.outcomes.frames_with_target_tracks_fraction, 1.0);
  EXPECT_GE(r.on.eval.mean_coverage, r.off.eval.mean_coverage - 0.01);
}

// The classifier applies the evaluator's rule to the same truth: same false count; the room is
// closed, so every birth pixel lifts; the scripted camera keeps the whole target in view at about
// the orbit radius (measured 1.88–1.92 m over 90 frames of the orbit).
void expect_consistent_evaluation(ScenarioKind kind) {
  const ScenarioRuns& r = cached(kind);
  for (const Result* x : {&r.off, &r.on}) {
    EXPECT_EQ(x->outcomes.false_observations, x->eval.false_observations);
    EXPECT_GT(x->eval.false_observations, 0u);
    EXPECT_EQ(x->eval.unevaluated_observations, 0u);
  }
  EXPECT_EQ(r.frames_whole_target_in_view, kFrames);
  EXPECT_GT(r.min_range_m, 1.75);
  EXPECT_LT(r.max_range_m, 2.05);
}

TEST(RenderedOrbit, RecheckRemovesBoundaryTracksAndKeepsTheTargetsTracks) {
  expect_recheck_removes_boundary_tracks(ScenarioKind::kOrbit, kOrbitBounds);
  expect_target_tracks_and_coverage_kept(ScenarioKind::kOrbit);
}
TEST(RenderedOrbit, CorrectTracksStayOnTheirPoints) {
  expect_precision(ScenarioKind::kOrbit, kMaxMedianErrorOrbitPx);
  expect_consistent_evaluation(ScenarioKind::kOrbit);
}

TEST(RenderedStaticCamera, RecheckRemovesBoundaryTracksAndKeepsTheTargetsTracks) {
  expect_recheck_removes_boundary_tracks(ScenarioKind::kStaticCrossing, kStaticBounds);
  expect_target_tracks_and_coverage_kept(ScenarioKind::kStaticCrossing);
}
TEST(RenderedStaticCamera, CorrectTracksStayOnTheirPoints) {
  expect_precision(ScenarioKind::kStaticCrossing, kMaxMedianErrorStaticCameraPx);
  expect_consistent_evaluation(ScenarioKind::kStaticCrossing);
}

TEST(OrbitCommand, OnTheCircleDrivesTheFeedForwardArc) {
  // Robot at (0, -1.92) heading +x, target standing at the origin: on the counter-clockwise
  // tangent with no radial error, so v = 0.3 m/s and ω = v / R = 0.3 / 1.92 = 0.15625 rad/s.
  world_sim::TargetTruth target;
  const auto c = orbit_command({0.0, -1.92, 0.0}, target, 1.92, 0.3);
  EXPECT_DOUBLE_EQ(c.v_mps, 0.3);
  EXPECT_NEAR(c.omega_rad_s, 0.15625, 1e-12);
}

TEST(OrbitCommand, TooFarTurnsInwardsAndKeepsUpWithTheTarget) {
  // 0.1 m too far: heading wanted atan(1.5 · 0.1) = 0.14889 rad inwards (left), ω = v / R +
  // 2 · 0.14889. The target moves +x at 0.06 m/s, along the robot's heading: v = 0.36 m/s.
  world_sim::TargetTruth target;
  target.velocity_mps = {0.06, 0.0};
  const auto c = orbit_command({0.0, -2.02, 0.0}, target, 1.92, 0.3);
  EXPECT_NEAR(c.v_mps, 0.36, 1e-12);
  EXPECT_NEAR(c.omega_rad_s, 0.36 / 1.92 + 2.0 * std::atan(0.15), 1e-12);
}

TEST(ScenarioOptions, NamesTheBrokenField) {
  ScenarioOptions o;
  o.frames = 0;
  try {
    o.validate();
    FAIL() << "frames = 0 accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("tracker_eval.scenario.frames"), std::string::npos)
        << e.what();
  }
  o = ScenarioOptions{};
  o.fps = std::nan("");
  EXPECT_THROW(o.validate(), InvalidArgument);
}

TEST(ScenarioNames, RoundTrip) {
  for (const auto k :
       {ScenarioKind::kOrbit, ScenarioKind::kStaticCrossing, ScenarioKind::kTwoRobots}) {
    EXPECT_EQ(parse_scenario(to_string(k)), k);
  }
  EXPECT_FALSE(parse_scenario("spiral"));
}

}  // namespace
}  // namespace encircle::tracker_eval
