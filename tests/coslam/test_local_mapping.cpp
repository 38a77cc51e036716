// Local mapping (src/local_mapping.hpp): the bundle adjustment job's lifecycle (start, take,
// stale, cancel, destruction with a solve in flight), the solver's cancel flag, and the key-frame
// window on a hand-made two-camera scene (first key frame, the interval, motion, the BA once the
// window holds more than the fixed key frames, a rescale making a BA in flight stale).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <random>
#include <stdexcept>
#include <thread>
#include <vector>

#include "encircle/coslam/bundle_adjustment.hpp"
#include "local_mapping.hpp"
#include "test_support.hpp"

namespace encircle::coslam {
namespace {

using testing::look_at;

// Three cameras 0.5 m apart looking at a cloud of points 3 m away; the first camera fixed,
// the others and the points perturbed (a few cm): a problem the solver converges on.
BaProblem small_problem(int num_points = 60, unsigned seed = 7) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, 0.02);
  BaProblem p;
  std::vector<Eigen::Isometry3d> truth;
  for (int c = 0; c < 3; ++c) truth.push_back(look_at({0.5 * c, -3.0, 1.0}, {0.5, 0.0, 1.0}));
  std::vector<Eigen::Vector3d> X;
  for (int i = 0; i < num_points; ++i) X.emplace_back(0.5 + u(rng), u(rng), 1.0 + u(rng));
  for (int c = 0; c < 3; ++c) {
    Eigen::Isometry3d T = truth[static_cast<std::size_t>(c)];
    if (c > 0) T.translation() += Eigen::Vector3d(n(rng), n(rng), n(rng));
    p.cameras.push_back(BaCamera{T, testing::kCamera, c == 0});
  }
  for (int i = 0; i < num_points; ++i) {
    p.points.push_back(
        BaPoint{X[static_cast<std::size_t>(i)] + Eigen::Vector3d(n(rng), n(rng), n(rng)), false});
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector2d uv = testing::kCamera.project_ideal(truth[static_cast<std::size_t>(c)] *
                                                                X[static_cast<std::size_t>(i)]);
      p.observations.push_back(BaObservation{c, i, uv});
    }
  }
  return p;
}

BaSnapshot snapshot_of(const BaProblem& p) {
  BaSnapshot s;
  for (std::size_t c = 0; c < p.cameras.size(); ++c)
    s.camera_of.emplace_back(7, static_cast<int>(c));
  for (std::size_t i = 0; i < p.points.size(); ++i) s.point_of.push_back(1000 + i);
  return s;
}

TEST(SolveBundleAdjustment, ACancelFlagAlreadySetStopsTheSolveUnusable) {
  const BaProblem p = small_problem();
  std::atomic<bool> stop{true};
  const BaResult r = solve_bundle_adjustment(p, BaOptions{}, &stop);
  EXPECT_FALSE(r.usable);
  EXPECT_NE(r.termination.find("USER_FAILURE"), std::string::npos) << r.termination;
  // Unusable: the snapshot is returned as it was.
  EXPECT_TRUE(r.T_camera_world[1].isApprox(p.cameras[1].T_camera_world, 0.0));
  std::atomic<bool> go{false};
  const BaResult ok = solve_bundle_adjustment(p, BaOptions{}, &go);
  EXPECT_TRUE(ok.usable) << ok.termination;
  EXPECT_LT(ok.final_rms_px, 0.01);
  EXPECT_GT(ok.initial_rms_px, 1.0);
}

TEST(BaJob, IdleStartTakeIdleAgain) {
  BaJob job;
  EXPECT_FALSE(job.running());
  EXPECT_FALSE(job.ready());
  EXPECT_FALSE(job.take(false).has_value());
  EXPECT_FALSE(job.take(true).has_value());  // nothing to wait for: returns at once
  const BaProblem p = small_problem();
  job.start(p, BaOptions{}, snapshot_of(p));
  EXPECT_TRUE(job.running());
  const std::optional<BaOutcome> out = job.take(true);
  ASSERT_TRUE(out.has_value());
  EXPECT_FALSE(job.running());
  EXPECT_FALSE(out->stale);
  EXPECT_TRUE(out->result.usable) << out->result.termination;
  EXPECT_LT(out->result.final_rms_px, 0.01);
  ASSERT_EQ(out->snapshot.camera_of.size(), 3u);
  EXPECT_EQ(out->snapshot.camera_of[2], (std::pair<std::uint64_t, int>{7, 2}));
  ASSERT_EQ(out->snapshot.point_of.size(), p.points.size());
  EXPECT_EQ(out->snapshot.point_of.back(), 1000 + p.points.size() - 1);
  EXPECT_FALSE(job.take(true).has_value());
  // And again: the job is reusable.
  job.start(p, BaOptions{}, snapshot_of(p));
  while (!job.ready()) std::this_thread::yield();
  EXPECT_TRUE(job.take(false).has_value());
}

TEST(BaJob, OneSolveAtATime) {
  BaJob job;
  const BaProblem p = small_problem();
  job.start(p, BaOptions{}, snapshot_of(p));
  EXPECT_THROW(job.start(p, BaOptions{}, snapshot_of(p)), std::logic_error);
  EXPECT_TRUE(job.take(true).has_value());
}

TEST(BaJob, MarkStaleFlagsTheRunningSolveOnly) {
  BaJob job;
  job.mark_stale();  // idle: nothing to mark
  const BaProblem p = small_problem();
  job.start(p, BaOptions{}, snapshot_of(p));
  job.mark_stale();
  const auto out = job.take(true);
  ASSERT_TRUE(out.has_value());
  EXPECT_TRUE(out->stale);
  job.start(p, BaOptions{}, snapshot_of(p));
  const auto next = job.take(true);
  ASSERT_TRUE(next.has_value());
  EXPECT_FALSE(next->stale);
}

TEST(BaJob, CancelDropsTheSolveAndLeavesTheJobReusable) {
  BaJob job;
  job.cancel();  // idle: no-op
  const BaProblem big = small_problem(3000, 11);
  BaOptions o;
  o.max_iterations = 200;
  job.start(big, o, snapshot_of(big));
  job.cancel();
  EXPECT_FALSE(job.running());
  EXPECT_FALSE(job.take(true).has_value());
  const BaProblem p = small_problem();
  job.start(p, BaOptions{}, snapshot_of(p));
  const auto out = job.take(true);
  ASSERT_TRUE(out.has_value());
  EXPECT_TRUE(out->result.usable);  // the cancel flag was reset by start()
  EXPECT_FALSE(out->stale);
}

TEST(BaJob, DestroyedWithASolveInFlight) {
  // The destructor cancels and joins the worker; under a sanitizer a worker outliving the job
  // (its cancel flag) would be a use after free.
  for (int i = 0; i < 3; ++i) {
    BaJob job;
    const BaProblem big = small_problem(2000, 13 + static_cast<unsigned>(i));
    job.start(big, BaOptions{}, snapshot_of(big));
  }
  SUCCEED();
}

// ---- LocalMapping on a hand-made scene -------------------------------------------------------

struct Scene {
  std::vector<Eigen::Vector3d> points;
  std::vector<CameraRuntime> cams;
  Map map{2};

  Scene() {
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < 80; ++i) points.emplace_back(u(rng), 3.0 + 0.5 * u(rng), 1.0 + u(rng));
    cams.resize(2);
    for (int c = 0; c < 2; ++c) {
      CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
      cr.name = "r" + std::to_string(c + 1);
      cr.camera = cr.ideal = testing::kCamera;
      cr.present = true;
      cr.state = CameraState::kTracking;
    }
    place(0.0);
    for (std::size_t i = 0; i < points.size(); ++i) {
      std::vector<CurrentView> views;
      for (int c = 0; c < 2; ++c) {
        const std::uint64_t tid = 1 + i + 1000 * static_cast<std::uint64_t>(c);
        views.push_back(CurrentView{c, tid,
                                    cams[static_cast<std::size_t>(c)].view_of(
                                        cams[static_cast<std::size_t>(c)].tracks[tid].uv_px)});
      }
      map.add_point(points[i], Eigen::Matrix3d::Identity() * 1e-6, views, 0, PointClass::kStatic);
    }
  }
  // Both cameras at x = dx (and 0.4 m apart), looking at the points; tracks at the exact
  // projections.
  void place(double dx) {
    for (int c = 0; c < 2; ++c) {
      CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
      cr.T_cw = look_at({dx + 0.4 * c - 0.2, 0.0, 1.0}, {dx, 3.0, 1.0});
      cr.order.clear();
      for (std::size_t i = 0; i < points.size(); ++i) {
        const std::uint64_t tid = 1 + i + 1000 * static_cast<std::uint64_t>(c);
        cr.tracks[tid].uv_px = cr.ideal.project_ideal(cr.T_cw * points[i]);
        cr.order.push_back(tid);
      }
    }
  }
};

TEST(LocalMapping, KeyFramesOnMotionAndTheWindowedBundleAdjustment) {
  Scene s;
  KeyFrameOptions ko;  // every 5 frames at most, 0.15 m, window 5, 2 fixed
  LocalMapping lm(ko, /*synchronous=*/true, 2);
  FrameResult r0;
  lm.update(0, s.cams, s.map, r0);  // the first key frame, whatever the motion
  ASSERT_EQ(lm.key_frames().size(), 1u);
  EXPECT_TRUE(lm.key_frame_now(0));
  EXPECT_TRUE(lm.key_frame_now(1));
  EXPECT_FALSE(r0.ba_started);
  ASSERT_TRUE(lm.key_frames()[0].T_cw[1].has_value());
  EXPECT_EQ(lm.key_frames()[0].observations[1].size(), s.points.size());

  // Moved 0.2 m but only 3 frames later: too soon.
  lm.begin_frame();
  EXPECT_FALSE(lm.key_frame_now(0));
  s.place(0.2);
  FrameResult r3;
  lm.update(3, s.cams, s.map, r3);
  EXPECT_EQ(lm.key_frames().size(), 1u);
  // At frame 5: moved ≥ 0.15 m → a key frame; 2 key frames = the fixed ones: no BA yet.
  FrameResult r5;
  lm.update(5, s.cams, s.map, r5);
  ASSERT_EQ(lm.key_frames().size(), 2u);
  EXPECT_FALSE(r5.ba_started);
  // Standing still: none.
  FrameResult r10;
  lm.begin_frame();
  lm.update(10, s.cams, s.map, r10);
  EXPECT_EQ(lm.key_frames().size(), 2u);
  EXPECT_FALSE(lm.key_frame_now(0));
  // Moved again: the third key frame starts a BA, solved and applied inline (exact
  // observations: the poses stay where they are).
  s.place(0.4);
  const Eigen::Isometry3d before = s.cams[1].T_cw;
  FrameResult r15;
  lm.update(15, s.cams, s.map, r15);
  ASSERT_EQ(lm.key_frames().size(), 3u);
  EXPECT_TRUE(r15.ba_started);
  EXPECT_TRUE(r15.ba_applied);
  EXPECT_FALSE(lm.ba_running());
  EXPECT_EQ(r15.ba_cameras, 6);
  EXPECT_EQ(r15.ba_points, static_cast<int>(s.points.size()));
  EXPECT_LT(r15.ba_rms_px, 1e-3);
  EXPECT_LT((s.cams[1].T_cw.translation() - before.translation()).norm(), 1e-6);
}

TEST(LocalMapping, AMergedPointsKeyFrameObservationsBecomeTheKeptPoints) {
  Scene s;
  LocalMapping lm(KeyFrameOptions{}, /*synchronous=*/true, 2);
  FrameResult r0;
  lm.update(0, s.cams, s.map, r0);
  ASSERT_EQ(lm.key_frames().size(), 1u);
  const auto count = [&](std::uint64_t id, int c) {
    const auto& obs = lm.key_frames()[0].observations[static_cast<std::size_t>(c)];
    return std::count_if(obs.begin(), obs.end(), [&](const auto& o) { return o.first == id; });
  };
  ASSERT_EQ(count(1, 0), 1);
  ASSERT_EQ(count(2, 0), 1);
  // Into a point the key frame also observes: the duplicate's observations are dropped.
  lm.rename_point(1, 2);
  EXPECT_EQ(count(1, 0), 0);
  EXPECT_EQ(count(1, 1), 0);
  EXPECT_EQ(count(2, 0), 1);
  EXPECT_EQ(count(2, 1), 1);
  EXPECT_EQ(lm.key_frames()[0].observations[0].size(), s.points.size() - 1);
  // Into a point it does not observe: renamed, pixel kept.
  const Eigen::Vector2d uv3 = [&] {
    for (const auto& o : lm.key_frames()[0].observations[1]) {
      if (o.first == 3) return o.second;
    }
    return Eigen::Vector2d(-1, -1);
  }();
  lm.rename_point(3, 999);
  EXPECT_EQ(count(3, 1), 0);
  ASSERT_EQ(count(999, 1), 1);
  for (const auto& o : lm.key_frames()[0].observations[1]) {
    if (o.first == 999) {
      EXPECT_EQ(o.second, uv3);
    }
  }
}

TEST(LocalMapping, ARescaleMakesTheBundleAdjustmentInFlightStale) {
  Scene s;
  LocalMapping lm(KeyFrameOptions{}, /*synchronous=*/false, 2);
  for (int k = 0; k < 3; ++k) {
    s.place(0.2 * k);
    FrameResult r;
    lm.update(static_cast<std::uint64_t>(5 * k), s.cams, s.map, r);
    EXPECT_EQ(r.ba_started, k == 2);
  }
  ASSERT_TRUE(lm.ba_running());
  const Eigen::Isometry3d kf0 = *lm.key_frames()[0].T_cw[0];
  lm.rescale([](const Eigen::Isometry3d& T) {
    Eigen::Isometry3d out = T;
    out.translation() *= 2.0;
    return out;
  });
  EXPECT_TRUE(lm.key_frames()[0].T_cw[0]->translation().isApprox(2.0 * kf0.translation()));
  FrameResult r;
  lm.poll(s.cams, s.map, r, /*wait=*/true);
  EXPECT_FALSE(r.ba_applied);  // solved on the old scale: dropped
  EXPECT_EQ(r.ba_cameras, 6);  // but reported
  EXPECT_FALSE(lm.ba_running());
}

}  // namespace
}  // namespace encircle::coslam
