// CoSLAM against ground truth on the scripted, rendered sequence (evaluation.hpp). Bounds are
// the measured figures with margin (components/coslam/README.md "Measured"):
//   10 s, 2 robots, seeds 1–3: ATE 0.008–0.016 m, max error ≤ 0.025 m, baseline ratio within
//   1.6 %, travel ratio 0.987–1.007, dynamic precision (labels) 0.74–0.76, recall 0.93–0.94,
//   target points left static ≤ 2.2 %.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "encircle/core/check.hpp"
#include "encircle/coslam_eval/evaluation.hpp"

namespace encircle::coslam {
namespace {

CoSlamOptions deterministic() {
  CoSlamOptions o;
  o.synchronous_ba = true;
  return o;
}

TEST(Evaluation, ShortSequenceMeetsTheMeasuredBounds) {
  SequenceOptions seq;
  seq.duration_s = 10.0;
  const EvaluationReport rep = run_evaluation(seq, deterministic());
  SCOPED_TRACE(rep.summary());
  ASSERT_TRUE(rep.initialized) << rep.init_failure;
  EXPECT_DOUBLE_EQ(rep.init_time_s, 0.0);  // at the first frame set: tags in view of both cameras
  for (std::size_t r = 0; r < rep.ate_rmse_m.size(); ++r) {
    EXPECT_LT(rep.ate_rmse_m[r], 0.03) << "robot " << r + 1;
    EXPECT_LT(rep.max_position_error_m[r], 0.05) << "robot " << r + 1;
    EXPECT_LT(rep.mean_rotation_error_deg[r], 1.0) << "robot " << r + 1;
    EXPECT_EQ(rep.lost_frames[r], 0) << "robot " << r + 1;
  }
  EXPECT_LT(rep.max_baseline_ratio_error, 0.03);
  EXPECT_NEAR(rep.travel_ratio, 1.0, 0.03);
  EXPECT_GT(rep.dynamic_precision_labels, 0.65);
  EXPECT_GT(rep.dynamic_recall_labels, 0.85);
  EXPECT_LT(rep.target_static_share_labels, 0.06);
  EXPECT_GT(rep.dynamic_points_per_frame, 30.0);
}

// The motion check of dynamic points (DynamicMotionOptions, issue 15) against the two-camera
// false matches at the target's silhouette, on the same 10 s sequence with and without it.
// Measured (seed 1): without, 3-D precision 0.78 (labels 0.75); with, see below. The bound of
// 0.90 fails on the behaviour before the check; recall and ATE must not pay for it.
TEST(Evaluation, MotionCheckRaisesDynamicPrecisionAboveNinetyPercent) {
  SequenceOptions seq;
  seq.duration_s = 10.0;
  CoSlamOptions off = deterministic();
  off.dynamic_motion.enabled = false;
  const EvaluationReport with = run_evaluation(seq, deterministic());
  const EvaluationReport without = run_evaluation(seq, off);
  SCOPED_TRACE("with:\n" + with.summary() + "without:\n" + without.summary());
  EXPECT_GT(with.dynamic_precision, 0.90);
  EXPECT_GT(with.dynamic_precision_labels, 0.88);
  EXPECT_LT(without.dynamic_precision, 0.85);
  EXPECT_GT(with.dynamic_recall_labels, 0.90);
  EXPECT_GT(with.dynamic_recall_labels, without.dynamic_recall_labels - 0.02);
  EXPECT_GT(with.dynamic_points_per_frame, 30.0);
  for (std::size_t r = 0; r < with.ate_rmse_m.size(); ++r) {
    EXPECT_LT(with.ate_rmse_m[r], without.ate_rmse_m[r] + 0.005) << "robot " << r + 1;
  }
}

TEST(Evaluation, DuplicatePointsAreMergedWithoutLosingTheBounds) {
  // Duplicate points merged (UnifyOptions, off by default) on the rendered sequence: merges
  // happen — the pipeline's path through unify_points, Map::merge and the key frames' renaming —
  // and the run stays within the bounds of the run without (docs/results.md: on the 20 s
  // sequence 74 merges, ATE and precision unchanged).
  SequenceOptions seq;
  seq.duration_s = 10.0;
  CoSlamOptions on = deterministic();
  on.unify.enabled = true;
  int merged = 0, frames_with_merges = 0;
  const EvaluationReport with =
      run_evaluation(seq, on, [&](const FrameResult& r, const FrameEvaluation&) {
        merged += r.merged_points;
        frames_with_merges += r.merged_points > 0;
        EXPECT_LE(r.merged_revisits, r.merged_points);
      });
  const EvaluationReport without = run_evaluation(seq, deterministic());
  SCOPED_TRACE("with:\n" + with.summary() + "without:\n" + without.summary());
  EXPECT_GT(merged, 0);
  EXPECT_GT(frames_with_merges, 0);
  EXPECT_GT(with.dynamic_precision, 0.90);
  EXPECT_GT(with.dynamic_recall_labels, without.dynamic_recall_labels - 0.02);
  for (std::size_t r = 0; r < with.ate_rmse_m.size(); ++r) {
    EXPECT_LT(with.ate_rmse_m[r], without.ate_rmse_m[r] + 0.005) << "robot " << r + 1;
    EXPECT_EQ(with.lost_frames[r], 0) << "robot " << r + 1;
  }
}

TEST(Evaluation, MovingObjectRegionFollowsTheTarget) {
  // The region (MovingObjectOptions) is the median of the dynamic points: once the target has
  // moved for a second it is held in every frame set and its centre lies within 0.25 m of the
  // target's axis: the points sit on the faces the cameras see, 0.2 m from the axis, so the
  // median is biased towards the cameras (measured: 0.18 m towards them, 0.05 m along the
  // direction of travel).
  SequenceOptions seq;
  seq.duration_s = 8.0;
  int frames = 0, held = 0, close = 0;
  SequenceSimulator sim(seq);
  CoSlamOptions o = deterministic();
  sim.configure(o);
  CoSlam slam(o);
  while (sim.has_next()) {
    const SimulatedFrameSet fs = sim.next();
    const FrameResult r = slam.process(fs.input);
    if (fs.t_s < seq.target_start_s + 1.0) continue;
    ++frames;
    if (!r.moving_region_valid) continue;
    ++held;
    close += (r.moving_region_xy_m - fs.target_xy_m).norm() < 0.25;
  }
  ASSERT_GT(frames, 100);
  EXPECT_EQ(held, frames);
  EXPECT_GT(close, frames * 9 / 10);
}

TEST(Evaluation, StandingCamerasClassifyTheMovingTarget) {
  // Robots never move (held poses): the initialisation error stays (≈ 1 cm), the target's
  // points become dynamic: measured precision 0.88, recall 0.94.
  SequenceOptions seq;
  seq.duration_s = 6.0;
  seq.robots_start_s = 1000.0;
  const EvaluationReport rep = run_evaluation(seq, deterministic());
  ASSERT_TRUE(rep.initialized);
  for (double e : rep.ate_rmse_m) EXPECT_LT(e, 0.02);
  EXPECT_GT(rep.dynamic_precision_labels, 0.8);
  EXPECT_GT(rep.dynamic_recall_labels, 0.85);
}

TEST(Evaluation, CameraHeightCorrectsAnInitialScaleError) {
  // The SLAM is told tags 5 % larger than they are: the map starts 4 % too large (baseline
  // ratio 1.04). Without correction it stays there (measured 1.040–1.047 over 20 s); with the
  // camera-height signal it is back within 1 % after ~9 s (measured 1.008 at 9 s, 0.99 at 18 s).
  SequenceOptions seq;
  seq.duration_s = 12.0;
  seq.tag_scale_error = 0.05;
  CoSlamOptions plain = deterministic();
  const EvaluationReport uncorrected = run_evaluation(seq, plain);
  CoSlamOptions corrected = deterministic();
  corrected.scale.signal = ScaleSignal::kCameraHeight;
  const EvaluationReport rep = run_evaluation(seq, corrected);
  ASSERT_TRUE(uncorrected.initialized);
  ASSERT_TRUE(rep.initialized);
  EXPECT_GT(uncorrected.final_baseline_ratio, 1.03);
  EXPECT_NEAR(rep.final_baseline_ratio, 1.0, 0.02);
  EXPECT_LT(std::abs(rep.travel_ratio - 1.0), std::abs(uncorrected.travel_ratio - 1.0));
}

TEST(Evaluation, SameSeedGivesTheSameRun) {
  SequenceOptions seq;
  seq.duration_s = 2.5;
  seq.target_start_s = 0.5;
  seq.robots_start_s = 1.0;
  const EvaluationReport a = run_evaluation(seq, deterministic());
  const EvaluationReport b = run_evaluation(seq, deterministic());
  ASSERT_EQ(a.per_frame.size(), b.per_frame.size());
  for (std::size_t k = 0; k < a.per_frame.size(); ++k) {
    for (std::size_t r = 0; r < 2; ++r) {
      const double ea = a.per_frame[k].position_error_m[r], eb = b.per_frame[k].position_error_m[r];
      EXPECT_TRUE(ea == eb || (std::isnan(ea) && std::isnan(eb))) << "frame " << k;
    }
    EXPECT_EQ(a.per_frame[k].dynamic_reported, b.per_frame[k].dynamic_reported) << "frame " << k;
    EXPECT_EQ(a.per_frame[k].counts.num_static, b.per_frame[k].counts.num_static) << "frame " << k;
  }
}

TEST(Evaluation, CsvHasAHeaderAndOneRowPerFrame) {
  SequenceOptions seq;
  seq.duration_s = 0.5;
  const EvaluationReport rep = run_evaluation(seq, deterministic());
  const std::string path = ::testing::TempDir() + "coslam_eval.csv";
  rep.write_csv(path);
  std::ifstream f(path);
  std::string line;
  int lines = 0;
  std::getline(f, line);
  EXPECT_EQ(line.rfind("t_s,initialized,pos_err_m_1", 0), 0u) << line;
  while (std::getline(f, line)) ++lines;
  EXPECT_EQ(lines, rep.frames);
  EXPECT_EQ(rep.frames, 15);  // 0.5 s at 30 Hz
  std::remove(path.c_str());
  EXPECT_THROW(rep.write_csv("/nonexistent-dir/x.csv"), std::runtime_error);
}

TEST(SequenceOptions, ValidationNamesTheField) {
  SequenceOptions seq;
  seq.num_robots = 1;
  try {
    seq.validate();
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("coslam.sequence.num_robots"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace encircle::coslam
