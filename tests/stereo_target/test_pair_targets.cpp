// One pair's observations to targets in world (seed 001 §9): a hand-worked pair, the
// quantization-only term against seed 001's σ²JJᵀ, the full covariance against its terms, and
// every rejection reason.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "encircle/core/check.hpp"
#include "encircle/stereo_target/pair_targets.hpp"

namespace encircle::stereo_target {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kF = 700.0, kCx = 319.5, kCy = 239.5, kB = 0.2;
constexpr double kSigmaQ = 0.28867513459481287;  // √(1/12)

// The rig 1 m above the world origin looking along world +x: rig z -> world x, rig x -> world −y,
// rig y -> world −z.
Eigen::Isometry3d rig_pose() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  T.translation() = Eigen::Vector3d(0, 0, 1);
  return T;
}

// q = (0.1, −0.05, 2) m in the rig frame: x_L = 700·0.2/2 = 70, x_R = 0, y = −17.5 px (about the
// principal point) -> absolute (389.5, 222), (319.5, 222). World: (2, −0.1, 1.05).
PairObservation hand_worked() {
  PairObservation o;
  o.id = "ball/red";
  o.left_px = Eigen::Vector2d(389.5, 222.0);
  o.right_px = Eigen::Vector2d(319.5, 222.0);
  o.detection_sigma_px = 0.2;
  return o;
}

TEST(PairTargets, HandWorkedPairInWorld) {
  const std::vector<PairObservation> obs{hand_worked()};
  TriangulationOptions opt;
  const auto r = triangulate_pair(obs, kF, kCx, kCy, kB, kSigmaQ, opt, rig_pose(),
                                  stereo::PoseCovariance::Zero());
  ASSERT_EQ(r.targets.size(), 1u);
  EXPECT_TRUE(r.rejected.empty());
  const auto& t = r.targets[0];
  EXPECT_EQ(t.id, "ball/red");
  EXPECT_NEAR((t.target.p_rig_m - Eigen::Vector3d(0.1, -0.05, 2.0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((t.target.p_world_m - Eigen::Vector3d(2.0, -0.1, 1.05)).norm(), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(t.disparity_px, 70.0);
  EXPECT_EQ(t.observation, &obs[0]);
  // Seed 001's model alone: (1/12) J Jᵀ in world. Depth variance: J's z row is (z/(b f))(−z, z, 0)
  // -> Σzz = (1/12)·2·(z²/(b f))² = (1/6)(4/140)² = 1.3605e-4 m², along world x.
  EXPECT_NEAR(t.quantization_world_m2(0, 0), (1.0 / 6.0) * std::pow(4.0 / 140.0, 2), 1e-12);
  // The full model (σ_q and detection σ = 0.2 px, uncorrelated) exceeds it by the detection term:
  // Σzz_full = (1/12 + 0.04)/(1/12) · Σzz_q.
  EXPECT_NEAR(t.target.covariance_world_m2(0, 0),
              (1.0 / 12 + 0.04) * 12 * t.quantization_world_m2(0, 0), 1e-12);
}

TEST(PairTargets, SubPixelSourceHasNoQuantizationTermButKeepsSeedsModelForComparison) {
  const std::vector<PairObservation> obs{hand_worked()};
  const auto r =
      triangulate_pair(obs, kF, kCx, kCy, kB, 0.0, {}, rig_pose(), stereo::PoseCovariance::Zero());
  ASSERT_EQ(r.targets.size(), 1u);
  const auto& t = r.targets[0];
  EXPECT_TRUE(t.target.terms.quantization.isZero(0.0));
  EXPECT_NEAR(t.target.covariance_world_m2(0, 0), 0.04 * 12 * t.quantization_world_m2(0, 0), 1e-12);
}

TEST(PairTargets, EveryBadObservationIsRejectedByName) {
  std::vector<PairObservation> obs(5, hand_worked());
  obs[0].id = "zero_disparity";
  obs[0].right_px.x() = obs[0].left_px.x();
  obs[1].id = "negative_disparity";
  obs[1].right_px.x() = obs[1].left_px.x() + 3;
  obs[2].id = "nan";
  obs[2].left_px.x() = kNaN;
  obs[3].id = "rows";
  obs[3].right_px.y() += 5.0;
  obs[4].id = "good";
  // Every σ zero: the covariance is singular (no noise source at all).
  const auto r = triangulate_pair(obs, kF, kCx, kCy, kB, kSigmaQ, {}, rig_pose(),
                                  stereo::PoseCovariance::Zero());
  ASSERT_EQ(r.targets.size(), 1u);
  EXPECT_EQ(r.targets[0].id, "good");
  EXPECT_EQ(r.rejected, (std::vector<std::string>{"zero_disparity: non_positive_disparity",
                                                  "negative_disparity: non_positive_disparity",
                                                  "nan: non_finite", "rows: row_mismatch"}));
  EXPECT_EQ(r.rejected_by_reason.at("non_positive_disparity"), 2);
  std::vector<PairObservation> silent{hand_worked()};
  silent[0].detection_sigma_px = 0.0;
  const auto s = triangulate_pair(silent, kF, kCx, kCy, kB, 0.0, {}, rig_pose(),
                                  stereo::PoseCovariance::Zero());
  EXPECT_TRUE(s.targets.empty());
  EXPECT_EQ(s.rejected, (std::vector<std::string>{"ball/red: singular_covariance"}));
  // Bad intrinsics, a non-finite principal point and a non-rigid pose reject everything.
  const std::vector<PairObservation> one{hand_worked()};
  EXPECT_EQ(triangulate_pair(one, 0.0, kCx, kCy, kB, kSigmaQ, {}, rig_pose(), {}).rejected,
            (std::vector<std::string>{"ball/red: bad_intrinsics"}));
  EXPECT_EQ(triangulate_pair(one, kF, kNaN, kCy, kB, kSigmaQ, {}, rig_pose(), {}).rejected,
            (std::vector<std::string>{"ball/red: non_finite"}));
  Eigen::Isometry3d squashed = rig_pose();
  squashed.linear() *= 2.0;
  EXPECT_EQ(
      triangulate_pair(one, kF, kCx, kCy, kB, kSigmaQ, {}, squashed, stereo::PoseCovariance::Zero())
          .rejected,
      (std::vector<std::string>{"ball/red: bad_pose"}));
}

TEST(PairTargets, OptionsAreValidated) {
  TriangulationOptions o;
  o.row_tolerance_px = -1;
  o.covariance.pose_position_sigma_m = kNaN;
  try {
    o.validate();
    FAIL();
  } catch (const InvalidArgument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("stereo_target.covariance.pose_position_sigma_m"), std::string::npos) << m;
  }
  TriangulationOptions p;
  p.row_tolerance_px = -1;
  EXPECT_THROW(p.validate(), InvalidArgument);
}

}  // namespace
}  // namespace encircle::stereo_target
