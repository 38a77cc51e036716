// TargetEstimator acquisition (issue 15; target_estimator.hpp step 3a): a never-seen target is
// acquired only once a compact, separated cluster of dynamic points has been followed for
// acquire_window_s moving consistently, never on a batch of false points with enough of them.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"
#include "encircle/target_estimator/target_estimator.hpp"

namespace encircle::target_estimator {
namespace {

using Points = std::vector<Eigen::Vector3d>;
constexpr double kRate = 30.0;  // CoSLAM's dynamic-point batches, Hz

Time at(double s) {
  return Time::from_seconds(s);
}

// 30 points on the side of a 0.86 m × 0.2 m cylinder standing at (x, y), each moved by up to
// ±jitter_m on x and y (the dynamic points' noise), drawn from `rng`.
Points target(double x, double y, std::mt19937& rng, double jitter_m = 0.02) {
  std::uniform_real_distribution<double> u(-jitter_m, jitter_m);
  Points p;
  for (int j = 0; j < 5; ++j) {
    for (int i = 0; i < 6; ++i) {
      const double a = 2.0 * kPi * i / 6;
      p.emplace_back(x + 0.2 * std::cos(a) + u(rng), y + 0.2 * std::sin(a) + u(rng), 0.86 * j / 4);
    }
  }
  return p;
}

TargetEstimatorOptions acquiring() {
  TargetEstimatorOptions o;
  o.acquire_window_s = 1.5;
  return o;
}

TEST(TargetAcquisition, OffByDefaultTheFirstBatchAcquires) {
  std::mt19937 rng(1);
  TargetEstimator est;
  EXPECT_EQ(est.update(target(1, 2, rng), at(1.0)).state, TargetState::kTracking);
}

// False dynamic points that stand still (the AR tags' tracks while they are removed, a patch of
// the static map not yet separated): compact, separated and with 30 points, but they never move,
// so 10 s of them never acquire. The real target then moving at the paper's 0.06 m/s is acquired
// once it has been followed for the window (1.5 s), and not before.
TEST(TargetAcquisition, StandingFalseClusterNeverAcquiresTheMovingTargetDoes) {
  std::mt19937 rng(2);
  TargetEstimator est(acquiring());
  for (int k = 0; k < 10 * kRate; ++k) {
    const auto& e = est.update(target(2.0, 0.5, rng), at(1.0 + k / kRate));
    ASSERT_EQ(e.state, TargetState::kNeverSeen) << "at " << 1.0 + k / kRate << " s: " << e.reason;
    ASSERT_EQ(e.outcome, BatchOutcome::kAcquiring) << e.reason;
    ASSERT_TRUE(e.stale);
  }
  EXPECT_NE(est.latest().reason.find("travelled"), std::string::npos) << est.latest().reason;
  EXPECT_LT(est.latest().acquire_travel_m, 0.05);
  // The real target appears 1 m away (the candidate starts again there) and moves along +x.
  const double t0 = 11.0;
  double acquired_at = -1.0;
  for (int k = 0; k < 3 * kRate && acquired_at < 0; ++k) {
    const double t = t0 + k / kRate;
    const auto& e = est.update(target(0.5 + 0.06 * (t - t0), -0.5, rng), at(t));
    if (e.state == TargetState::kTracking) {
      acquired_at = t;
      EXPECT_EQ(e.outcome, BatchOutcome::kAccepted) << e.reason;
      EXPECT_NEAR(e.position_world_m.x(), 0.5 + 0.06 * (t - t0), 0.03);
      EXPECT_NEAR(e.position_world_m.y(), -0.5, 0.03);
      EXPECT_NEAR(e.acquire_speed_mps, 0.06, 0.03);
      EXPECT_GE(e.acquire_span_s, 1.5);
    }
  }
  ASSERT_GT(acquired_at, 0.0) << "never acquired: " << est.latest().reason;
  EXPECT_GE(acquired_at - t0, 1.5 - 1e-9);
  EXPECT_LT(acquired_at - t0, 2.0);
}

// Not separated: the cluster holds fewer than half of the batch's dynamic points (30 target points
// and 50 scattered false ones over the room), or it is not compact (points over a 1.4 m disc).
// Either refuses acquisition whatever the motion.
TEST(TargetAcquisition, ClusterAmongFalsePointsOrSpreadOutIsNotSeparated) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> room(-3.0, 3.0);
  TargetEstimator est(acquiring());
  for (int k = 0; k < 3 * kRate; ++k) {
    const double t = 1.0 + k / kRate;
    Points p = target(0.06 * t, 0.0, rng);
    for (int i = 0; i < 50; ++i) p.emplace_back(room(rng), room(rng), 0.5);
    const auto& e = est.update(p, at(t));
    ASSERT_EQ(e.state, TargetState::kNeverSeen) << e.reason;
    // The initial gate (0.75 m about the batch median) keeps the target and a few false points.
    ASSERT_EQ(e.outcome, BatchOutcome::kNotSeparated) << e.reason;
    ASSERT_LT(e.cluster_share, 0.5);
  }
  TargetEstimator wide(acquiring());
  std::uniform_real_distribution<double> disc(-0.7, 0.7);
  for (int k = 0; k < 3 * kRate; ++k) {
    const double t = 1.0 + k / kRate;
    Points p;
    while (p.size() < 40) {
      const Eigen::Vector2d d(disc(rng), disc(rng));
      if (d.norm() <= 0.7) p.emplace_back(0.06 * t + d.x(), d.y(), 0.4);
    }
    const auto& e = wide.update(p, at(t));
    ASSERT_EQ(e.outcome, BatchOutcome::kNotSeparated) << e.reason;
    ASSERT_GT(e.cluster_spread_m, 0.4);
  }
  EXPECT_EQ(wide.state(), TargetState::kNeverSeen);
}

// A cluster that jumps between places (false points flickering at two tags 0.6 m apart) restarts
// its candidate at every jump and never acquires; so does one that moves erratically in place.
TEST(TargetAcquisition, JumpingOrErraticClusterNeverAcquires) {
  std::mt19937 rng(4);
  TargetEstimator jumping(acquiring());
  for (int k = 0; k < 6 * kRate; ++k) {
    const double x = (k / 10) % 2 == 0 ? 1.0 : 1.6;  // a third of a second at each
    const auto& e = jumping.update(target(x, 0.0, rng), at(1.0 + k / kRate));
    ASSERT_EQ(e.state, TargetState::kNeverSeen) << e.reason;
    ASSERT_LE(e.acquire_span_s, 0.34) << e.reason;
  }
  // Erratic: the cluster's centre swings ±0.08 m each batch (within the jump allowance, so the
  // candidate is followed): no travel, and a residual about the fitted line far above 5 cm.
  TargetEstimator erratic(acquiring());
  for (int k = 0; k < 6 * kRate; ++k) {
    const auto& e =
        erratic.update(target(1.0 + (k % 2 == 0 ? 0.08 : -0.08), 0.0, rng), at(1.0 + k / kRate));
    ASSERT_EQ(e.state, TargetState::kNeverSeen) << e.reason;
  }
  EXPECT_GE(erratic.latest().acquire_span_s, 1.5);
  EXPECT_GT(erratic.latest().acquire_residual_m, 0.05);
}

// A gap longer than acquire_max_gap_s without a qualifying batch (batches of too few points)
// starts the candidate again: the window counts from after the gap.
TEST(TargetAcquisition, GapStartsTheCandidateAgain) {
  std::mt19937 rng(5);
  TargetEstimator est(acquiring());
  double t = 1.0;
  for (; t < 2.2; t += 1.0 / kRate)
    ASSERT_EQ(est.update(target(0.06 * t, 0, rng), at(t)).state, TargetState::kNeverSeen);
  for (const double gap_end = t + 0.6; t < gap_end; t += 1.0 / kRate) {
    ASSERT_EQ(est.update(Points(5, Eigen::Vector3d(0.06 * t, 0, 0.4)), at(t)).outcome,
              BatchOutcome::kTooFewFinitePoints);
  }
  const double resumed = t;
  double acquired_at = -1.0;
  for (; t < resumed + 3.0 && acquired_at < 0; t += 1.0 / kRate) {
    if (est.update(target(0.06 * t, 0, rng), at(t)).state == TargetState::kTracking)
      acquired_at = t;
  }
  ASSERT_GT(acquired_at, 0.0) << est.latest().reason;
  EXPECT_GE(acquired_at - resumed, 1.5 - 1e-9);
  // A short gap (0.3 s < 0.5 s) keeps the candidate: acquired 1.5 s after it started, the gap
  // inside.
  TargetEstimator kept(acquiring());
  t = 1.0;
  acquired_at = -1.0;
  for (; acquired_at < 0 && t < 5.0; t += 1.0 / kRate) {
    const bool in_gap = t > 1.6 && t < 1.9;
    const Points p =
        in_gap ? Points(5, Eigen::Vector3d(0.06 * t, 0, 0.4)) : target(0.06 * t, 0, rng);
    if (kept.update(p, at(t)).state == TargetState::kTracking) acquired_at = t;
  }
  EXPECT_NEAR(acquired_at, 2.5, 1.5 / kRate);
}

// Faster than max_target_speed_mps: not the target.
TEST(TargetAcquisition, TooFastIsNotTheTarget) {
  std::mt19937 rng(6);
  TargetEstimatorOptions o = acquiring();
  o.max_target_speed_mps = 0.3;
  o.acquire_max_jump_m = 0.15;  // 0.5 m/s moves 1.7 cm per batch: continuity holds, speed does not
  TargetEstimator est(o);
  for (int k = 0; k < 3 * kRate; ++k) {
    const double t = 1.0 + k / kRate;
    ASSERT_EQ(est.update(target(0.5 * t, 0, rng, 0.005), at(t)).state, TargetState::kNeverSeen);
  }
  EXPECT_NEAR(est.latest().acquire_speed_mps, 0.5, 0.05);
}

// Acquisition applies to a never-seen target only: a LOST one is re-acquired by the point rule.
TEST(TargetAcquisition, LostTargetIsReacquiredByThePointRule) {
  std::mt19937 rng(7);
  TargetEstimator est(acquiring());
  double t = 1.0;
  while (est.state() != TargetState::kTracking && t < 5.0) {
    est.update(target(0.06 * t, 0, rng), at(t));
    t += 1.0 / kRate;
  }
  ASSERT_EQ(est.state(), TargetState::kTracking);
  EXPECT_EQ(est.tick(at(t + 3.0)).state, TargetState::kLost);
  EXPECT_EQ(est.update(target(1.0, 1.0, rng), at(t + 3.1)).state, TargetState::kTracking);
  // reset() forgets everything, the candidate included.
  est.reset();
  EXPECT_EQ(est.update(target(1.0, 1.0, rng), at(t + 4.0)).outcome, BatchOutcome::kAcquiring);
}

TEST(TargetAcquisition, OptionsAreValidatedByName) {
  TargetEstimatorOptions o;
  o.acquire_window_s = -1.0;
  o.acquire_max_residual_m = 0.0;
  o.acquire_min_share = 1.5;
  o.acquire_spread_quantile = -0.1;
  o.acquire_max_gap_s = 0.0;
  try {
    o.validate();
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    for (const char* f :
         {"target_estimator.acquire_window_s = -1", "target_estimator.acquire_max_residual_m = 0",
          "target_estimator.acquire_min_share = 1.5",
          "target_estimator.acquire_spread_quantile = -0.1",
          "target_estimator.acquire_max_gap_s = 0"}) {
      EXPECT_NE(what.find(f), std::string::npos) << f << " in " << what;
    }
  }
}

}  // namespace
}  // namespace encircle::target_estimator
