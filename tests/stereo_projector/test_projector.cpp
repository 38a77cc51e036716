// Seed 001 §11's projected observations: hand-worked rounding, the rounding error bounded by half
// a pixel and triangulating back into the quantization cell, visibility, Gaussian noise.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "encircle/core/check.hpp"
#include "encircle/stereo_projector/projector.hpp"

namespace encircle::stereo_projector {
namespace {

constexpr int kNumTrials = 1000;

ProjectorOptions centred() {
  ProjectorOptions o;
  o.cx_px = 320.0;
  o.cy_px = 240.0;
  return o;
}

// Rig at the world origin, axes aligned (rig z = world z).
// q = (0.1, −0.05, 2.3): x_L = 700·0.2/2.3 = 60.87 -> 380.87 -> 381; x_R = 0 -> 320;
// y = 700·(−0.05)/2.3 = −15.22 -> 224.78 -> 225.
TEST(Projector, HandWorkedRounding) {
  std::mt19937_64 rng(1);
  const std::vector<TrueTarget> t{
      {"ball/red", stereo::TargetKind::kBall, Eigen::Vector3d(0.1, -0.05, 2.3)}};
  const auto p = project_targets(t, Eigen::Isometry3d::Identity(), centred(), rng);
  ASSERT_EQ(p.seen.size(), 1u);
  EXPECT_TRUE(p.not_seen.empty());
  EXPECT_EQ(p.seen[0].left_px, Eigen::Vector2d(381, 225));
  EXPECT_EQ(p.seen[0].right_px, Eigen::Vector2d(320, 225));
  EXPECT_NEAR(centred().quantization_sigma_px(), std::sqrt(1.0 / 12.0), 1e-15);
}

// Every rounded projection is within half a pixel of the exact one, so triangulating it lands in
// the point's quantization cell: |Δd| ≤ 1 px -> |Δz| ≤ z²/(b f − z) (from z = b f / d).
TEST(Projector, RoundingStaysWithinHalfAPixel) {
  std::mt19937_64 rng(2);
  std::mt19937 pts(3);
  std::uniform_real_distribution<double> depth(0.5, 8.0), lat(-0.3, 0.3);
  const ProjectorOptions o;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(1.0, -2.0, 0.5);
  T.linear() =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
  for (int i = 0; i < kNumTrials; ++i) {
    const double z = depth(pts);
    const Eigen::Vector3d q(z * lat(pts), z * lat(pts), z);
    const std::vector<TrueTarget> t{{"t", stereo::TargetKind::kBall, T * q}};
    const auto p = project_targets(t, T, o, rng);
    ASSERT_EQ(p.seen.size(), 1u) << i;
    const auto exact = stereo::project(q, o.f_px, o.baseline_m).value;
    const auto& s = p.seen[0];
    EXPECT_LE(std::abs(s.left_px.x() - (exact.x_left_px + o.cx_px)), 0.5 + 1e-9);
    EXPECT_LE(std::abs(s.right_px.x() - (exact.x_right_px + o.cx_px)), 0.5 + 1e-9);
    EXPECT_LE(std::abs(s.left_px.y() - (exact.y_px + o.cy_px)), 0.5 + 1e-9);
    EXPECT_EQ(s.left_px.x(), std::round(s.left_px.x()));
    EXPECT_EQ(s.left_px.y(), s.right_px.y());
    const stereo::StereoPixels back{s.left_px.x() - o.cx_px, s.right_px.x() - o.cx_px,
                                    s.left_px.y() - o.cy_px};
    const auto r = stereo::triangulate(back, o.f_px, o.baseline_m);
    ASSERT_TRUE(r.ok());
    const double bf = o.baseline_m * o.f_px;
    EXPECT_LE(std::abs(r.value.z() - z), z * z / (bf - z) + 1e-9) << "z " << z;
  }
}

TEST(Projector, TargetsOutOfViewAreNotSeen) {
  std::mt19937_64 rng(4);
  ProjectorOptions o = centred();
  o.max_depth_m = 20.0;
  const double kNaN = std::numeric_limits<double>::quiet_NaN();
  const std::vector<TrueTarget> t{
      {"behind", stereo::TargetKind::kBall, Eigen::Vector3d(0, 0, -2)},
      {"left_only", stereo::TargetKind::kBall, Eigen::Vector3d(-1.0, 0, 2)},
      {"below", stereo::TargetKind::kBall, Eigen::Vector3d(0, 1.0, 2)},
      {"far", stereo::TargetKind::kBall, Eigen::Vector3d(0, 0, 30)},
      {"nan", stereo::TargetKind::kBall, Eigen::Vector3d(kNaN, 0, 2)},
      {"aruco/1", stereo::TargetKind::kMarker, Eigen::Vector3d(0, 0, 2)}};
  const auto p = project_targets(t, Eigen::Isometry3d::Identity(), o, rng);
  ASSERT_EQ(p.seen.size(), 1u);
  EXPECT_EQ(p.seen[0].id, "aruco/1");
  EXPECT_EQ(p.seen[0].kind, stereo::TargetKind::kMarker);
  EXPECT_EQ(p.not_seen, (std::vector<std::string>{"behind", "left_only", "below", "far", "nan"}));
}

// Without rounding, the noise has the configured σ per coordinate (1000 draws: the sample σ of
// N(0, 0.5²) is within 10 % with probability > 0.998).
TEST(Projector, DetectionNoiseHasItsSigma) {
  std::mt19937_64 rng(5);
  ProjectorOptions o = centred();
  o.round_to_pixel = false;
  o.detection_sigma_px = 0.5;
  EXPECT_EQ(o.quantization_sigma_px(), 0.0);
  const std::vector<TrueTarget> t{{"t", stereo::TargetKind::kBall, Eigen::Vector3d(0, 0, 2)}};
  double s2 = 0;
  for (int i = 0; i < kNumTrials; ++i) {
    const auto p = project_targets(t, Eigen::Isometry3d::Identity(), o, rng);
    ASSERT_EQ(p.seen.size(), 1u);
    s2 += std::pow(p.seen[0].left_px.x() - (320.0 + 35.0), 2);  // x_L = 700·0.1/2 = 35
  }
  EXPECT_NEAR(std::sqrt(s2 / kNumTrials), 0.5, 0.05);
}

TEST(Projector, OptionsNameTheBrokenRule) {
  ProjectorOptions o;
  o.f_px = 0;
  o.max_depth_m = 0.01;
  try {
    o.validate();
    FAIL();
  } catch (const InvalidArgument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("stereo_projector.f_px"), std::string::npos) << m;
    EXPECT_NE(m.find("stereo_projector.max_depth_m"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace encircle::stereo_projector
