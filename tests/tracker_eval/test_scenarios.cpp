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
  int frames_whole_target_in_view = 0;
  double min_range_m = 1e9, max_range_m = 0.0;
};

Result run(ScenarioKind kind, int recheck_interval) {
  ScenarioOptions so;
  so.kind = kind;
  so.frames = kFrames;
  RenderedScenario scenario(scene(), so);
  feature_tracker::TrackerOptions to;
  to.recheck_interval_frames = recheck_interval;
  feature_tracker::FeatureTracker tracker(to);
  feature_tracker::TrackEvaluator evaluator;
  TrackOutcomeClassifier classifier;
  Result r;
  ScenarioFrame sf;
  while (scenario.next(sf)) {
    const RenderedTruth truth(scenario.renderer(), sf.frame, sf.inputs);
    const auto f = tracker.process(sf.frame.image, sf.time);
    evaluator.add_frame(f, truth.frame_truth());
    classifier.add_frame(f, truth);
    const auto& robot = sf.truth.robots.front();
    if (robot.sees_whole_target) ++r.frames_whole_target_in_view;
    r.min_range_m = std::min(r.min_range_m, robot.distance_to_target_m);
    r.max_range_m = std::max(r.max_range_m, robot.distance_to_target_m);
  }
  r.eval = evaluator.result();
  r.outcomes = classifier.result();
  for (const auto& [surface, n] : r.eval.false_near_boundary_by_birth_surface) {
    if (!is_dynamic_surface(surface)) r.false_near_boundary_born_static += n;
  }
  return r;
}

// Each (scenario, interval) runs once per test binary.
const Result& cached(ScenarioKind kind, int recheck_interval) {
  static std::map<std::pair<int, int>, Result> runs;
  const auto key = std::make_pair(static_cast<int>(kind), recheck_interval);
  auto it = runs.find(key);
  if (it == runs.end()) {
    it = runs.emplace(key, run(kind, recheck_interval)).first;
    const Result& r = it->second;
    std::printf(
        "[tracker_eval] %s recheck %d: false %.4f | false near boundary born static %.1f/frame | "
        "static tracks: correct %.3f lost at occlusion %.3f drifted %.3f false near boundary "
        "%.3f | on target %.1f/frame | median err static %.3f px\n",
        to_string(kind), recheck_interval, r.eval.false_fraction,
        static_cast<double>(r.false_near_boundary_born_static) / kFrames,
        r.outcomes.born_static.fraction(TrackOutcome::kCorrect),
        r.outcomes.born_static.fraction(TrackOutcome::kLostAtOcclusion),
        r.outcomes.born_static.fraction(TrackOutcome::kDrifted),
        r.outcomes.born_static.fraction(TrackOutcome::kFalseNearBoundary),
        r.outcomes.mean_correct_on_target_per_frame, r.outcomes.median_error_static_px);
  }
  return it->second;
}

constexpr int kOff = 0;
constexpr int kDefault = 10;  // TrackerOptions default: every 10 frames, Hamming > 30 drops

// Measured (90 frames, texture / noise seeds 1, 2, 3) — false observations of background-born
// tracks within 6 px of the target, per frame, off -> on:
//   orbit  91.4 -> 9.8, 81.7 -> 7.6, 84.6 -> 6.0   (ratio 0.107, 0.093, 0.071)
//   static 43.6 -> 14.1, 44.8 -> 12.9, 41.0 -> 10.7 (ratio 0.32, 0.29, 0.26; the ratio falls
//          with the run length, 0.12 at 300 frames: the pile-up grows without the re-check)
constexpr double kMaxOrbitOnOffRatio = 0.2;
constexpr double kMaxStaticOnOffRatio = 0.5;
// The failure must show at all without the re-check (measured 82–91 orbit, 41–45 static).
constexpr double kMinOrbitFalseNearPerFrameOff = 40.0;
constexpr double kMinStaticFalseNearPerFrameOff = 20.0;

TEST(RenderedScenarios, OrbitRecheckRemovesFalseTracksAtTheTargetBoundary) {
  const Result& off = cached(ScenarioKind::kOrbit, kOff);
  const Result& on = cached(ScenarioKind::kOrbit, kDefault);
  EXPECT_GT(static_cast<double>(off.false_near_boundary_born_static) / kFrames,
            kMinOrbitFalseNearPerFrameOff);
  EXPECT_LT(static_cast<double>(on.false_near_boundary_born_static),
            kMaxOrbitOnOffRatio * static_cast<double>(off.false_near_boundary_born_static));
  EXPECT_LT(on.eval.false_fraction, off.eval.false_fraction);
}

TEST(RenderedScenarios, StaticCameraRecheckRemovesFalseTracksAtTheTargetBoundary) {
  const Result& off = cached(ScenarioKind::kStaticCrossing, kOff);
  const Result& on = cached(ScenarioKind::kStaticCrossing, kDefault);
  EXPECT_GT(static_cast<double>(off.false_near_boundary_born_static) / kFrames,
            kMinStaticFalseNearPerFrameOff);
  EXPECT_LT(static_cast<double>(on.false_near_boundary_born_static),
            kMaxStaticOnOffRatio * static_cast<double>(off.false_near_boundary_born_static));
}

// Fig. 2: LK alone never loses a background track as the target covers it (measured 0 of ~1020
// orbit and 0 of 803 static tracks); the re-check drops 2.6–4.9 % of them right there.
constexpr double kMaxLostAtOcclusionOff = 0.005;
constexpr double kMinLostAtOcclusionOn = 0.015;

TEST(RenderedScenarios, WithoutTheRecheckOccludedTracksAreKeptWithItTheyAreDropped) {
  for (const auto kind : {ScenarioKind::kOrbit, ScenarioKind::kStaticCrossing}) {
    const auto& off = cached(kind, kOff).outcomes.born_static;
    const auto& on = cached(kind, kDefault).outcomes.born_static;
    EXPECT_LE(off.fraction(TrackOutcome::kLostAtOcclusion), kMaxLostAtOcclusionOff)
        << to_string(kind);
    EXPECT_GE(on.fraction(TrackOutcome::kLostAtOcclusion), kMinLostAtOcclusionOn)
        << to_string(kind);
    EXPECT_LT(on.fraction(TrackOutcome::kFalseNearBoundary),
              off.fraction(TrackOutcome::kFalseNearBoundary))
        << to_string(kind);
  }
}

// Median image error of correct background observations (measured, seeds 1–3: static 0.021 px
// with and without the re-check; orbit 0.130–0.142 px, where LK's translation-only window
// slowly slides under the perspective change of the floor and walls).
constexpr double kMaxMedianErrorStaticPx = 0.06;
constexpr double kMaxMedianErrorOrbitPx = 0.3;

TEST(RenderedScenarios, CorrectBackgroundTracksStayOnTheirPoints) {
  for (const int interval : {kOff, kDefault}) {
    EXPECT_LT(cached(ScenarioKind::kStaticCrossing, interval).outcomes.median_error_static_px,
              kMaxMedianErrorStaticPx);
    EXPECT_LT(cached(ScenarioKind::kOrbit, interval).outcomes.median_error_static_px,
              kMaxMedianErrorOrbitPx);
    EXPECT_GT(cached(ScenarioKind::kOrbit, interval).outcomes.median_error_static_px, 0.0);
  }
}

// CoSLAM needs tracks on the target to see its dynamic points: the re-check must not strip them
// (measured per frame, off -> on: orbit 175.5 -> 174.7, static 188.9 -> 193.3).
TEST(RenderedScenarios, RecheckKeepsTracksOnTheTargetAndTheCoverage) {
  for (const auto kind : {ScenarioKind::kOrbit, ScenarioKind::kStaticCrossing}) {
    const Result& off = cached(kind, kOff);
    const Result& on = cached(kind, kDefault);
    EXPECT_GT(on.outcomes.mean_correct_on_target_per_frame,
              0.9 * off.outcomes.mean_correct_on_target_per_frame)
        << to_string(kind);
    EXPECT_EQ(on.outcomes.frames_with_target_tracks_fraction, 1.0) << to_string(kind);
    EXPECT_GE(on.eval.mean_coverage, off.eval.mean_coverage - 0.01) << to_string(kind);
  }
}

TEST(RenderedScenarios, ClassifierCountsTheSameFalseObservationsAsTheEvaluator) {
  for (const auto kind : {ScenarioKind::kOrbit, ScenarioKind::kStaticCrossing}) {
    for (const int interval : {kOff, kDefault}) {
      const Result& r = cached(kind, interval);
      EXPECT_EQ(r.outcomes.false_observations, r.eval.false_observations) << to_string(kind);
      EXPECT_GT(r.eval.false_observations, 0u);
      EXPECT_EQ(r.eval.unevaluated_observations, 0u) << "the closed room: every pixel lifts";
    }
  }
}

// The scripted orbit keeps the whole target in view at about the orbit radius (measured
// 1.88–1.92 m over 90 frames).
TEST(RenderedScenarios, ScriptedOrbitKeepsTheTargetInView) {
  const Result& r = cached(ScenarioKind::kOrbit, kOff);
  EXPECT_EQ(r.frames_whole_target_in_view, kFrames);
  EXPECT_GT(r.min_range_m, 1.75);
  EXPECT_LT(r.max_range_m, 2.05);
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
