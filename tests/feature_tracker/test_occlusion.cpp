// Seed 000 §III-A.2, Figs. 2–3 on the scripted occlusion scene: a textured occluder slides
// at 1.5 px/frame over a textured background seen by a slowly drifting camera. Without the
// BRIEF re-check, background tracks that the occluder covers are dragged along its leading
// edge (they "snap to the object's boundary"); with it they are dropped.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <string>

#include "encircle/feature_tracker/evaluation.hpp"
#include "encircle/feature_tracker/occlusion_scene.hpp"
#include "encircle/feature_tracker/tracker.hpp"

namespace encircle::feature_tracker {
namespace {

constexpr int kFrames = 200;  // the occluder crosses 300 px of background

struct SceneRun {
  TrackEvaluation eval;
  TrackCounters totals;
};

SceneRun run_scene(const TrackerOptions& o) {
  OcclusionSceneOptions s;
  s.max_frames = kFrames;
  const OcclusionScene scene(s);
  FeatureTracker tracker(o);
  TrackEvaluator ev;
  for (int k = 0; k <= kFrames; ++k) {
    const TrackerFrame f = tracker.process(scene.render(k), Time::from_seconds(k / 30.0));
    ev.add_frame(f, scene.truth(k));
  }
  return {ev.result(), tracker.totals()};
}

// Each configuration runs once per test binary (the scene and tracker are deterministic).
const SceneRun& cached(const std::string& name, const TrackerOptions& o) {
  static std::map<std::string, SceneRun> runs;
  auto it = runs.find(name);
  if (it == runs.end()) it = runs.emplace(name, run_scene(o)).first;
  return it->second;
}

TrackerOptions recheck_off() {
  TrackerOptions o;
  o.recheck_interval_frames = 0;
  return o;
}

void report(const char* name, const SceneRun& r) {
  const auto& e = r.eval;
  std::printf(
      "[occlusion] %-22s false %.4f of %llu obs | false near boundary %6llu obs (%.2f/frame), "
      "tracks ever false "
      "near boundary %llu (born on background %llu) | lifetime mean %.1f median %.1f | coverage "
      "%.3f | mean err %.3f px | lost brief %llu "
      "lk %llu gate %llu fb %llu out %llu\n",
      name, e.false_fraction, static_cast<unsigned long long>(e.observations),
      static_cast<unsigned long long>(e.false_near_boundary_observations),
      e.mean_false_near_boundary_per_frame,
      static_cast<unsigned long long>(e.tracks_ever_false_near_boundary),
      static_cast<unsigned long long>(
          e.false_near_boundary_by_birth_surface.count(OcclusionScene::kBackground)
              ? e.false_near_boundary_by_birth_surface.at(OcclusionScene::kBackground)
              : 0),
      e.mean_lifetime_frames, e.median_lifetime_frames, e.mean_coverage, e.mean_error_px,
      static_cast<unsigned long long>(r.totals.lost_brief),
      static_cast<unsigned long long>(r.totals.lost_lk),
      static_cast<unsigned long long>(r.totals.lost_gate),
      static_cast<unsigned long long>(r.totals.lost_forward_backward),
      static_cast<unsigned long long>(r.totals.out_of_image));
}

// Measured on this scene (200 frames, defaults otherwise): false observations near the
// occluder boundary 34548 without the re-check (172 per frame; 89 % from tracks born on the
// background), 2919 with it (ratio 0.084), 2428 comparing with the birth descriptor (0.070).
// The residue is the up-to-10-frame delay before a drifting track's next check.
constexpr double kMaxOnOffRatio = 0.15;
// Without the re-check the scene must show the failure at all (measured 171.9 per frame).
constexpr double kMinFalseNearBoundaryPerFrameWithoutRecheck = 50.0;

TEST(Occlusion, RecheckRemovesFalseTracksAtTheOccluderBoundary) {
  const SceneRun& r_off = cached("off", recheck_off());
  const SceneRun& r_on =
      cached("on", TrackerOptions{});  // defaults: every 10 frames, Hamming > 30 drops
  report("recheck off", r_off);
  report("recheck 10, refresh", r_on);
  EXPECT_GT(r_off.eval.mean_false_near_boundary_per_frame,
            kMinFalseNearBoundaryPerFrameWithoutRecheck);
  EXPECT_LT(static_cast<double>(r_on.eval.false_near_boundary_observations),
            kMaxOnOffRatio * static_cast<double>(r_off.eval.false_near_boundary_observations));
  EXPECT_LT(r_on.eval.false_fraction, r_off.eval.false_fraction);
  EXPECT_GT(r_on.totals.lost_brief, 0u);
}

TEST(Occlusion, RecheckAgainstTheBirthDescriptorAlsoWorks) {
  TrackerOptions birth;
  birth.brief_refresh_on_pass = false;
  const SceneRun& r_off = cached("off", recheck_off());
  const SceneRun& r_birth = cached("birth", birth);
  report("recheck 10, birth ref", r_birth);
  EXPECT_LT(static_cast<double>(r_birth.eval.false_near_boundary_observations),
            kMaxOnOffRatio * static_cast<double>(r_off.eval.false_near_boundary_observations));
}

TEST(Occlusion, RecheckKeepsCoverageAndTheCount) {
  const SceneRun& r_off = cached("off", recheck_off());
  const SceneRun& r_on = cached("on", TrackerOptions{});
  // Dropped tracks are replaced: the count and the spread stay (coverage within 2 points).
  EXPECT_GT(r_on.eval.mean_live_per_frame, 0.99 * 1000);
  EXPECT_GT(r_on.eval.mean_coverage, r_off.eval.mean_coverage - 0.02);
}

}  // namespace
}  // namespace encircle::feature_tracker
