// FeatureTracker behaviour: translation accuracy, bucketing, replenishment, ids and ages,
// counters, gates, the BRIEF re-check mechanism, determinism, and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "encircle/core/check.hpp"
#include "encircle/feature_tracker/detection.hpp"
#include "encircle/feature_tracker/occlusion_scene.hpp"
#include "encircle/feature_tracker/tracker.hpp"
#include "test_util.hpp"

namespace encircle::feature_tracker {
namespace {

Time stamp_of(int k) {
  return Time::from_seconds(k / 30.0);
}

// --- pure translation ----------------------------------------------------------------------

// Sub-pixel accuracy of LK on the band-limited texture (bilinear resampling, no noise):
// measured median 0.011–0.031 px, 99th percentile 0.041–0.111 px, max 0.21 px over the trials
// below (part of it is the bilinear resampling of the test texture); bounds with margin.
constexpr double kMedianShiftErrorPx = 0.05;
constexpr double kP99ShiftErrorPx = 0.15;
// Of the tracks of frame 0, at least this fraction must survive a pure shift of <= 8 px.
constexpr double kMinSurvivalFraction = 0.95;

TEST(FeatureTracker, PureTranslationMovesEveryTrackByTheShift) {
  constexpr int kTrials = 12;
  const cv::Mat tex = test::corner_texture();
  cv::RNG rng(7);
  for (int trial = 0; trial < kTrials; ++trial) {
    const cv::Point2d shift(rng.uniform(-8.0, 8.0), rng.uniform(-8.0, 8.0));
    TrackerOptions o;
    o.recheck_interval_frames = 0;
    FeatureTracker tr(o);
    const TrackerFrame f0 = tr.process(test::view_of(tex, {80, 80}, {0, 0}), stamp_of(0));
    const TrackerFrame f1 = tr.process(test::view_of(tex, {80, 80}, shift), stamp_of(1));
    ASSERT_GT(f0.tracks.size(), 900u);
    std::map<std::uint64_t, cv::Point2f> start;
    for (const auto& t : f0.tracks) start[t.id] = {t.x_px, t.y_px};
    std::vector<double> err;
    for (const auto& t : f1.tracks) {
      if (t.status != TrackStatus::kTracked) continue;
      const cv::Point2f s = start.at(t.id);
      err.push_back(std::hypot(t.x_px - s.x - shift.x, t.y_px - s.y - shift.y));
    }
    // Tracks lost: only those whose window left the image.
    EXPECT_GT(static_cast<double>(err.size()),
              kMinSurvivalFraction * static_cast<double>(f0.tracks.size()))
        << "shift " << shift;
    std::sort(err.begin(), err.end());
    std::printf(
        "[translation] shift (%.2f, %.2f): %zu tracked, median %.4f px, p99 %.4f px, max %.4f px\n",
        shift.x, shift.y, err.size(), err[err.size() / 2],
        err[static_cast<std::size_t>(0.99 * static_cast<double>(err.size() - 1))], err.back());
    const double median = err[err.size() / 2];
    const double p99 = err[static_cast<std::size_t>(0.99 * static_cast<double>(err.size() - 1))];
    EXPECT_LT(median, kMedianShiftErrorPx) << "shift " << shift;
    EXPECT_LT(p99, kP99ShiftErrorPx) << "shift " << shift;
  }
}

// --- detection and bucketing ---------------------------------------------------------------

// Share of tracks on the weak right two thirds (2/3 of the area), 400 of ~820 admissible
// corners: measured bucketed 0.59 vs unbucketed 0.33.
constexpr double kMinShareGain = 0.15;
constexpr double kMinRightShare = 0.5;

// Image whose left third has strong corners and whose right two thirds have the same texture
// at reduced contrast (weaker FAST responses).
cv::Mat strong_left_weak_right(double right_contrast) {
  cv::Mat img = test::view_of(test::corner_texture(), {50, 50}, {0, 0});
  cv::Mat right = img(cv::Rect(214, 0, 426, 480));
  right.convertTo(right, CV_8U, right_contrast, 128.0 * (1.0 - right_contrast));
  return img;
}

int count_right(const TrackerFrame& f) {
  int n = 0;
  for (const auto& t : f.tracks) n += t.x_px >= 214;
  return n;
}

TEST(FeatureTracker, BucketingCapsEveryCellAndSpreadsFeatures) {
  // Without bucketing (one cell, no cap) the strongest corners are taken, mostly on the left;
  // with it, no cell exceeds its quota and the weak right side gets its share of the tracks.
  const cv::Mat img = strong_left_weak_right(0.6);
  TrackerOptions o;
  o.max_features = 400;  // fewer than the ~820 admissible corners: the selection must choose
  TrackerOptions flat = o;
  flat.bucket_cols = flat.bucket_rows = 1;
  flat.max_per_cell = 100000;
  FeatureTracker bucketed(o), unbucketed(flat);
  const TrackerFrame f = bucketed.process(img, stamp_of(0));
  const TrackerFrame g = unbucketed.process(img, stamp_of(0));
  const int quota = o.effective_max_per_cell();
  BucketGrid grid{o.bucket_cols, o.bucket_rows, img.size()};
  std::vector<int> per_cell(static_cast<std::size_t>(grid.num_cells()), 0);
  for (const auto& t : f.tracks)
    ++per_cell[static_cast<std::size_t>(grid.cell_of({t.x_px, t.y_px}))];
  EXPECT_LE(*std::max_element(per_cell.begin(), per_cell.end()), quota);
  const double right_bucketed =
      static_cast<double>(count_right(f)) / static_cast<double>(f.tracks.size());
  const double right_flat =
      static_cast<double>(count_right(g)) / static_cast<double>(g.tracks.size());
  std::printf(
      "[bucketing] right-side share: bucketed %.3f (%zu tracks), unbucketed %.3f (%zu tracks)\n",
      right_bucketed, f.tracks.size(), right_flat, g.tracks.size());
  EXPECT_GT(right_bucketed, right_flat + kMinShareGain);
  EXPECT_GT(right_bucketed, kMinRightShare);
}

TEST(FeatureTracker, DetectionKeepsBorderAndMinimumDistance) {
  TrackerOptions o;
  FeatureTracker tr(o);
  const TrackerFrame f =
      tr.process(test::view_of(test::corner_texture(), {50, 50}, {0, 0}), stamp_of(0));
  ASSERT_EQ(f.tracks.size(), 1000u);
  // Rasterised disc of radius ceil(8) - 1 = 7 around every accepted corner.
  constexpr double kRasterisedDistancePx = 7.0;
  for (std::size_t i = 0; i < f.tracks.size(); ++i) {
    const auto& a = f.tracks[i];
    EXPECT_GE(a.x_px, 20);
    EXPECT_GE(a.y_px, 20);
    EXPECT_LT(a.x_px, 620);
    EXPECT_LT(a.y_px, 460);
    for (std::size_t j = 0; j < i; ++j) {
      const auto& b = f.tracks[j];
      ASSERT_GE(std::hypot(a.x_px - b.x_px, a.y_px - b.y_px), kRasterisedDistancePx)
          << a.id << " " << b.id;
    }
  }
}

TEST(FeatureTracker, ReplenishmentKeepsTheCountAtTargetAsTracksLeave) {
  // Background slides 3 px/frame to the right: tracks leave at the right edge, others die
  // under the occluder; detection refills to max_features, and runs again once
  // detect_min_lost (10) tracks are lost, so the count stays in (990, 1000].
  OcclusionSceneOptions so;
  so.max_frames = 60;
  so.background_velocity_px = {3.0, 0.5};
  const OcclusionScene scene(so);
  TrackerOptions o;
  FeatureTracker tr(o);
  std::uint64_t lost = 0;
  int detections = 0;
  for (int k = 0; k <= 60; ++k) {
    const TrackerFrame f = tr.process(scene.render(k), stamp_of(k));
    lost += f.counters.lost();
    EXPECT_GT(static_cast<int>(f.tracks.size()), o.max_features - o.detect_min_lost)
        << "frame " << k;
    if (f.detected) {
      ++detections;
      EXPECT_EQ(f.tracks.size(), static_cast<std::size_t>(o.max_features)) << "frame " << k;
    }
  }
  EXPECT_GT(lost, 300u);  // the test exercised replacement: about 3 px/frame × 60 frames of edge
  EXPECT_GT(detections, 10);
}

TEST(FeatureTracker, WithMinLostOneEveryFrameIsRefilledToTarget) {
  // SFU's behaviour: any loss triggers detection, the count is max_features in every frame.
  OcclusionSceneOptions so;
  so.max_frames = 30;
  so.background_velocity_px = {3.0, 0.5};
  const OcclusionScene scene(so);
  TrackerOptions o;
  o.detect_min_lost = 1;
  FeatureTracker tr(o);
  for (int k = 0; k <= 30; ++k) {
    EXPECT_EQ(tr.process(scene.render(k), stamp_of(k)).tracks.size(), 1000u) << "frame " << k;
  }
}

TEST(FeatureTracker, LargerDetectMinLostSkipsDetectionButStaysNearTarget) {
  OcclusionSceneOptions so;
  so.max_frames = 40;
  const OcclusionScene scene(so);
  TrackerOptions o;
  o.detect_min_lost = 50;
  o.detect_max_interval_frames = 0;
  FeatureTracker tr(o);
  int skipped = 0;
  for (int k = 0; k <= 40; ++k) {
    const TrackerFrame f = tr.process(scene.render(k), stamp_of(k));
    skipped += !f.detected;
    // Every detection refills to 1000 on this texture, and the next one comes once 50 tracks
    // are lost: the count never falls by 50 or more.
    EXPECT_GT(static_cast<int>(f.tracks.size()), o.max_features - o.detect_min_lost)
        << "frame " << k;
  }
  EXPECT_GT(skipped, 20);
}

TEST(FeatureTracker, DetectionWaitsWhileTheSceneCannotFillTheDeficit) {
  // A static image whose only texture is a 200 × 200 patch: frame 0 finds far fewer than 1000
  // corners. Nothing is lost afterwards, so FAST is not rerun until the 10-frame interval.
  cv::Mat img(480, 640, CV_8UC1, cv::Scalar(128));
  test::view_of(test::corner_texture(), {50, 50}, {0, 0})(cv::Rect(200, 140, 200, 200))
      .copyTo(img(cv::Rect(200, 140, 200, 200)));
  TrackerOptions o;  // defaults: detect_min_lost 10, detect_max_interval_frames 10
  FeatureTracker tr(o);
  std::vector<int> detected_frames;
  std::size_t first_count = 0;
  for (int k = 0; k <= 21; ++k) {
    const TrackerFrame f = tr.process(img, stamp_of(k));
    if (k == 0) first_count = f.tracks.size();
    if (f.detected) detected_frames.push_back(k);
  }
  ASSERT_GT(first_count, 50u);
  ASSERT_LT(first_count, 500u);
  EXPECT_EQ(detected_frames, (std::vector<int>{0, 10, 20}));
}

TEST(FeatureTracker, TextureAppearingAfterBlankFramesIsDetectedAtOnce) {
  // No tracks at all: detection runs every frame (there is nothing else to do).
  FeatureTracker tr;
  const cv::Mat blank(480, 640, CV_8UC1, cv::Scalar(128));
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(tr.process(blank, stamp_of(k)).tracks.empty());
  const auto f = tr.process(test::view_of(test::corner_texture(), {50, 50}, {0, 0}), stamp_of(3));
  EXPECT_EQ(f.tracks.size(), 1000u);
}

// --- ids, ages, status, counters -----------------------------------------------------------

TEST(FeatureTracker, IdsAreUniqueIncreasingAndAgesCount) {
  OcclusionSceneOptions so;
  so.max_frames = 80;
  const OcclusionScene scene(so);
  FeatureTracker tr;
  std::map<std::uint64_t, std::uint32_t> last_age;  // id → age in the previous frame
  std::set<std::uint64_t> ended;
  std::uint64_t max_id = 0;
  std::size_t prev_live = 0;
  TrackCounters sum;
  for (int k = 0; k <= 80; ++k) {
    const TrackerFrame f = tr.process(scene.render(k), stamp_of(k));
    EXPECT_EQ(f.frame_index, static_cast<std::uint64_t>(k));
    std::map<std::uint64_t, std::uint32_t> now;
    std::uint64_t frame_max_survivor = 0;
    for (const auto& t : f.tracks) {
      ASSERT_TRUE(now.emplace(t.id, t.age_frames).second) << "duplicate id " << t.id;
      if (t.status == TrackStatus::kNew) {
        EXPECT_EQ(t.age_frames, 0u);
        EXPECT_GT(t.id, max_id) << "a new id must exceed every earlier id";
        EXPECT_GT(t.id, frame_max_survivor);
        EXPECT_EQ(ended.count(t.id), 0u);
        max_id = t.id;
      } else {
        ASSERT_EQ(last_age.count(t.id), 1u) << "tracked id " << t.id << " was not live before";
        EXPECT_EQ(t.age_frames, last_age[t.id] + 1);
        frame_max_survivor = std::max(frame_max_survivor, t.id);
      }
    }
    for (const auto& l : f.lost) {
      EXPECT_EQ(last_age.count(l.id), 1u);
      EXPECT_EQ(now.count(l.id), 0u);
      ended.insert(l.id);
    }
    // Conservation: previous live - lost + born = live.
    EXPECT_EQ(prev_live - f.counters.lost() + f.counters.born, f.tracks.size());
    EXPECT_EQ(f.lost.size(), f.counters.lost());
    sum += f.counters;
    prev_live = f.tracks.size();
    last_age = std::move(now);
  }
  EXPECT_EQ(sum.born, tr.totals().born);
  EXPECT_EQ(sum.lost(), tr.totals().lost());
  EXPECT_GT(tr.totals().lost(), 0u);
}

TEST(FeatureTracker, ResetForgetsTracksButIdsKeepIncreasing) {
  const cv::Mat img = test::view_of(test::corner_texture(), {50, 50}, {0, 0});
  FeatureTracker tr;
  const auto a = tr.process(img, stamp_of(0));
  tr.reset();
  EXPECT_EQ(tr.num_tracks(), 0u);
  const auto b =
      tr.process(cv::Mat(img, cv::Rect(0, 0, 320, 240)).clone(), stamp_of(1));  // new size is fine
  EXPECT_EQ(b.frame_index, 0u);
  ASSERT_FALSE(b.tracks.empty());
  EXPECT_GT(b.tracks.front().id, a.tracks.back().id);
  for (const auto& t : b.tracks) EXPECT_EQ(t.status, TrackStatus::kNew);
}

// --- gates and checks ----------------------------------------------------------------------

TEST(FeatureTracker, MotionGateDropsTracksThatJumpTooFar) {
  // Content jumps 15 px; the 3-level pyramid tracks it, but the gate is 10 px.
  const cv::Mat tex = test::corner_texture();
  TrackerOptions o;
  o.max_displacement_px = 10.0;
  o.recheck_interval_frames = 0;
  FeatureTracker tr(o);
  const auto f0 = tr.process(test::view_of(tex, {80, 80}, {0, 0}), stamp_of(0));
  const auto f1 = tr.process(test::view_of(tex, {80, 80}, {15, 0}), stamp_of(1));
  EXPECT_GT(f1.counters.lost_gate,
            static_cast<std::uint64_t>(0.9 * static_cast<double>(f0.tracks.size())));
  std::map<std::uint64_t, cv::Point2f> start;
  for (const auto& t : f0.tracks) start[t.id] = {t.x_px, t.y_px};
  for (const auto& t : f1.tracks) {
    if (t.status == TrackStatus::kTracked) {
      const cv::Point2f s = start.at(t.id);
      EXPECT_LE(std::hypot(t.x_px - s.x, t.y_px - s.y), 10.0);
    }
  }
}

// Frame 1 = frame 0 with the right half replaced by another texture: every track there has
// lost its point. Returns (tracker frame 0, tracker frame 1).
std::pair<TrackerFrame, TrackerFrame> run_replaced_half(const TrackerOptions& o) {
  const cv::Mat a = test::view_of(test::corner_texture(), {80, 80}, {0, 0});
  cv::Mat b = a.clone();
  test::view_of(test::corner_texture(77), {80, 80}, {0, 0})(cv::Rect(320, 0, 320, 480))
      .copyTo(b(cv::Rect(320, 0, 320, 480)));
  FeatureTracker tr(o);
  auto f0 = tr.process(a, stamp_of(0));
  auto f1 = tr.process(b, stamp_of(1));
  return {f0, f1};
}

// Tracks of frame 1 that were born in frame 0 well inside the replaced half.
int survivors_in_replaced_half(const std::pair<TrackerFrame, TrackerFrame>& f) {
  std::set<std::uint64_t> right;
  for (const auto& t : f.first.tracks) {
    if (t.x_px > 340) right.insert(t.id);
  }
  int n = 0;
  for (const auto& t : f.second.tracks)
    n += t.status == TrackStatus::kTracked && right.count(t.id) > 0;
  return n;
}

TEST(FeatureTracker, BriefRecheckDropsTracksWhosePatchChanged) {
  TrackerOptions off;
  off.recheck_interval_frames = 0;
  TrackerOptions on;
  on.recheck_interval_frames = 1;  // check at age 1, i.e. in frame 1
  const auto f_off = run_replaced_half(off);
  const auto f_on = run_replaced_half(on);
  // Without checks LK "tracks" many of them into unrelated content (measured ~40 %).
  EXPECT_GT(survivors_in_replaced_half(f_off), 50);
  // The re-check drops them: unrelated patches are ~128 bits apart, far above 30.
  EXPECT_LE(survivors_in_replaced_half(f_on), 2);
  EXPECT_GT(f_on.second.counters.lost_brief, 50u);
  // Tracks in the unchanged left half are untouched by the check.
  int left_lost_brief = 0;
  std::map<std::uint64_t, float> x0;
  for (const auto& t : f_on.first.tracks) x0[t.id] = t.x_px;
  for (const auto& l : f_on.second.lost)
    left_lost_brief += l.reason == LossReason::kBrief && x0.at(l.id) < 280;
  EXPECT_EQ(left_lost_brief, 0);
}

TEST(FeatureTracker, ForwardBackwardCheckDropsTracksThatDoNotReturn) {
  TrackerOptions off;
  off.recheck_interval_frames = 0;
  TrackerOptions on = off;
  on.forward_backward_check = true;
  on.forward_backward_max_px = 1.0;
  const auto f_off = run_replaced_half(off);
  const auto f_on = run_replaced_half(on);
  EXPECT_GT(f_on.second.counters.lost_forward_backward, 20u);
  EXPECT_LT(survivors_in_replaced_half(f_on), survivors_in_replaced_half(f_off) / 2);
  EXPECT_EQ(f_off.second.counters.lost_forward_backward, 0u);
}

TEST(FeatureTracker, LkErrorThresholdDropsBadMatches) {
  TrackerOptions off;
  off.recheck_interval_frames = 0;
  TrackerOptions on = off;
  on.lk_max_error = 8.0;  // intensity levels, mean absolute difference per window pixel
  const auto f_off = run_replaced_half(off);
  const auto f_on = run_replaced_half(on);
  EXPECT_GT(f_on.second.counters.lost_lk_error, 20u);
  EXPECT_LT(survivors_in_replaced_half(f_on), survivors_in_replaced_half(f_off) / 2);
}

// --- degenerate input ----------------------------------------------------------------------

TEST(FeatureTracker, BlankImageGivesNoTracks) {
  FeatureTracker tr;
  const cv::Mat blank(480, 640, CV_8UC1, cv::Scalar(128));
  for (int k = 0; k < 3; ++k) {
    const auto f = tr.process(blank, stamp_of(k));
    EXPECT_TRUE(f.tracks.empty());
    EXPECT_EQ(f.counters.born, 0u);
  }
  // Texture after blank frames: tracks appear.
  EXPECT_FALSE(tr.process(test::view_of(test::corner_texture(), {50, 50}, {0, 0}), stamp_of(3))
                   .tracks.empty());
  // And back to blank: every track is lost, none is born.
  const auto f = tr.process(blank, stamp_of(4));
  EXPECT_TRUE(f.tracks.empty() || f.counters.born == 0u);
}

TEST(FeatureTracker, TinyImagesDoNotCrash) {
  for (const cv::Size s : {cv::Size(1, 1), cv::Size(8, 8), cv::Size(41, 41), cv::Size(64, 48)}) {
    FeatureTracker tr;
    cv::Mat img(s, CV_8UC1);
    cv::randu(img, 0, 255);
    for (int k = 0; k < 3; ++k) EXPECT_NO_THROW(tr.process(img, stamp_of(k))) << s;
  }
}

TEST(FeatureTracker, ColourInputIsConvertedToGrey) {
  const cv::Mat grey = test::view_of(test::corner_texture(), {50, 50}, {0, 0});
  cv::Mat bgr;
  cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);
  FeatureTracker a, b;
  const auto fa = a.process(grey, stamp_of(0));
  const auto fb = b.process(bgr, stamp_of(0));
  ASSERT_EQ(fa.tracks.size(), fb.tracks.size());
  for (std::size_t i = 0; i < fa.tracks.size(); ++i)
    EXPECT_EQ(fa.tracks[i].x_px, fb.tracks[i].x_px);
}

TEST(FeatureTracker, BadInputIsRejectedWithAClearError) {
  FeatureTracker tr;
  EXPECT_THROW(tr.process(cv::Mat(), stamp_of(0)), InvalidArgument);
  EXPECT_THROW(tr.process(cv::Mat(48, 64, CV_32FC1, cv::Scalar(0)), stamp_of(0)), InvalidArgument);
  EXPECT_THROW(tr.process(cv::Mat(48, 64, CV_8UC2, cv::Scalar(0)), stamp_of(0)), InvalidArgument);
  tr.process(cv::Mat(48, 64, CV_8UC1, cv::Scalar(0)), stamp_of(0));
  try {
    tr.process(cv::Mat(50, 64, CV_8UC1, cv::Scalar(0)), stamp_of(1));
    FAIL() << "size change accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("64x50"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("64x48"), std::string::npos) << e.what();
  }
}

// --- determinism ---------------------------------------------------------------------------

std::vector<TrackerFrame> run_scene(int frames, int threads, const TrackerOptions& o) {
  OcclusionSceneOptions so;
  so.max_frames = frames;
  const OcclusionScene scene(so);
  const int saved = cv::getNumThreads();
  cv::setNumThreads(threads);
  FeatureTracker tr(o);
  std::vector<TrackerFrame> out;
  for (int k = 0; k <= frames; ++k) out.push_back(tr.process(scene.render(k), stamp_of(k)));
  cv::setNumThreads(saved);
  return out;
}

TEST(FeatureTracker, ResultsDoNotDependOnTheThreadCount) {
  TrackerOptions o;
  o.forward_backward_check = true;
  const auto one = run_scene(30, 1, o);
  const auto two = run_scene(30, 2, o);
  for (std::size_t k = 0; k < one.size(); ++k) {
    for (const auto* other : {&two}) {
      const auto& a = one[k].tracks;
      const auto& b = (*other)[k].tracks;
      ASSERT_EQ(a.size(), b.size()) << "frame " << k;
      for (std::size_t i = 0; i < a.size(); ++i) {
        ASSERT_EQ(a[i].id, b[i].id);
        ASSERT_EQ(a[i].x_px, b[i].x_px);  // bitwise identical
        ASSERT_EQ(a[i].y_px, b[i].y_px);
        ASSERT_EQ(a[i].age_frames, b[i].age_frames);
      }
    }
  }
}

}  // namespace
}  // namespace encircle::feature_tracker
