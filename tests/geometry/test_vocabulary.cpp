// The shared vocabulary: poses, the camera mount, the target's image measures (seed 000 eq. 3,
// Fig. 8), AR tags and their manifest rows, the room. Expected values worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "encircle/core/check.hpp"
#include "encircle/geometry/ar_tag.hpp"
#include "encircle/geometry/camera_mount.hpp"
#include "encircle/geometry/pose.hpp"
#include "encircle/geometry/room.hpp"
#include "encircle/geometry/target.hpp"
#include "encircle/geometry/transform.hpp"

using namespace encircle;
using namespace encircle::geometry;

namespace {

constexpr double kTol = 1e-12;  // exact arithmetic up to rounding

std::string error_of_rows(const std::vector<std::vector<double>>& rows) {
  try {
    ar_tags_from_rows(rows);
  } catch (const InvalidArgument& e) {
    return e.what();
  }
  return "(no error)";
}

}  // namespace

TEST(Pose, DefaultsAreTheOrigin) {
  const Pose2D p;
  EXPECT_EQ(p.x_m, 0.0);
  EXPECT_EQ(p.y_m, 0.0);
  EXPECT_EQ(p.yaw_rad, 0.0);
  const Twist2D t;
  EXPECT_EQ(t.v_mps, 0.0);
  EXPECT_EQ(t.omega_rad_s, 0.0);
}

// Robot at (1, 2) heading +x, default mount (left-looking, 0.45 m): the optical centre is at
// (1, 2, 0.45); the optical axis (z) points to the robot's left, world +y; image right (x) is
// world +x; image down (y) is z × x = (0, 1, 0) × (1, 0, 0) = (0, 0, −1).
TEST(CameraMount, DefaultMountLooksLeftWithImageDownBeingWorldDown) {
  const Eigen::Isometry3d T = camera_pose_in_world({1.0, 2.0, 0.0}, CameraMount{});
  EXPECT_TRUE(T.translation().isApprox(Eigen::Vector3d(1.0, 2.0, 0.45), kTol));
  EXPECT_TRUE(T.linear().col(0).isApprox(Eigen::Vector3d(1, 0, 0), kTol));
  EXPECT_TRUE(T.linear().col(1).isApprox(Eigen::Vector3d(0, 0, -1), kTol));
  EXPECT_TRUE(T.linear().col(2).isApprox(Eigen::Vector3d(0, 1, 0), kTol));
}

// Heading +y (yaw π/2), optical centre 0.1 m ahead and 0.05 m left: ahead is +y, left is −x, so
// the centre is at (−0.05, 0.1); the camera looks to the left, world −x.
TEST(CameraMount, OffsetsAreInTheRobotFrame) {
  CameraMount m;
  m.forward_m = 0.1;
  m.left_m = 0.05;
  const Eigen::Isometry3d T = camera_pose_in_world({0.0, 0.0, kPi / 2}, m);
  EXPECT_NEAR(T.translation().x(), -0.05, kTol);
  EXPECT_NEAR(T.translation().y(), 0.1, kTol);
  EXPECT_NEAR(T.translation().z(), 0.45, kTol);
  EXPECT_TRUE(T.linear().col(2).isApprox(Eigen::Vector3d(-1, 0, 0), kTol));
  EXPECT_TRUE(camera_pose_in_base(m).isApprox(camera_pose_in_world({}, m), kTol));
}

// Property: for any pose and mount the optical frame is a rotation, its axis points along
// yaw + offset tilted up by the pitch, and image x stays horizontal.
TEST(CameraMount, OpticalFrameIsARotationAlongTheMountDirection) {
  constexpr int kNumTrials = 1000;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int t = 0; t < kNumTrials; ++t) {
    const Pose2D base{5 * u(rng), 5 * u(rng), kPi * u(rng)};
    CameraMount m;
    m.yaw_offset_rad = kPi * u(rng);
    m.pitch_up_rad = 0.5 * u(rng);
    m.height_m = 1 + u(rng);
    const Eigen::Matrix3d R = camera_pose_in_world(base, m).linear();
    ASSERT_TRUE((R * R.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-12)) << t;
    ASSERT_NEAR(R.determinant(), 1.0, 1e-12) << t;
    const Eigen::Vector3d z = R.col(2);
    EXPECT_NEAR(std::asin(z.z()), m.pitch_up_rad, 1e-9) << t;
    EXPECT_NEAR(angle_diff(std::atan2(z.y(), z.x()), base.yaw_rad + m.yaw_offset_rad), 0.0, 1e-9)
        << t;
    EXPECT_NEAR(R.col(0).z(), 0.0, 1e-12) << t;
  }
}

// A square prism (4 faces) of circumradius 1 at the origin, yaw 0: corners on the axes.
TEST(Target, CornersAreBottomRingThenTopRing) {
  TargetModel m;
  m.faces = 4;
  m.radius_m = 1.0;
  m.height_m = 0.5;
  const auto c = target_corners({}, m);
  ASSERT_EQ(c.size(), 8u);
  const Eigen::Vector3d expected[] = {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR((c[static_cast<std::size_t>(i)] - expected[i]).norm(), 0.0, kTol) << i;
    EXPECT_NEAR((c[static_cast<std::size_t>(i) + 4] - expected[i]).head<2>().norm(), 0.0, kTol);
    EXPECT_EQ(c[static_cast<std::size_t>(i) + 4].z(), 0.5);
  }
}

// Seed 000 eq. 3 with the default camera (f = 643 px, 480 px high), H_T = 0.86 m, ratio 0.6:
// d̂_T = 643 · 0.86 / (0.6 · 480) = 552.98 / 288 = 1.920069 m.
TEST(Target, DesiredDistanceIsEquationThree) {
  EXPECT_NEAR(desired_target_distance_m(CameraModel{}, 0.86, 0.6), 552.98 / 288.0, 1e-12);
}

// A robot at the origin heading +x looks along +y; the target 2 m away at (0, 2): its axis runs
// from 0.45 m below the optical centre (y_cam = +0.45) to 0.41 m above (y_cam = −0.41), at depth
// 2 m: height = 643 · (0.45 + 0.41) / 2 = 276.49 px (seed 000 Fig. 8's measure).
TEST(Target, ImageHeightIsTheProjectedAxis) {
  const CameraModel cam;
  const Eigen::Isometry3d T = camera_pose_in_world({}, CameraMount{});
  EXPECT_NEAR(target_image_height_px(cam, T, {0.0, 2.0, 0.0}, TargetModel{}), 276.49, 1e-9);
  EXPECT_EQ(target_image_height_px(cam, T, {0.0, -2.0, 0.0}, TargetModel{}), 0.0);  // behind
}

TEST(Target, WholeTargetVisibleOnlyWhenEveryCornerIsInTheImage) {
  const CameraModel cam;
  const Eigen::Isometry3d T = camera_pose_in_world({}, CameraMount{});
  EXPECT_TRUE(sees_whole_target(cam, T, {0.0, 2.0, 0.0}, TargetModel{}));
  EXPECT_FALSE(sees_whole_target(cam, T, {0.0, -2.0, 0.0}, TargetModel{}));  // behind
  // 0.6 m away the 0.86 m target spans 643·(0.45 + 0.41)/0.4 px at its near face: too tall.
  EXPECT_FALSE(sees_whole_target(cam, T, {0.0, 0.6, 0.0}, TargetModel{}));
  // 2 m away but 1.5 m to the side: 1.5/2 = 0.75 > tan(26.4°) = 0.497, out of the FOV.
  EXPECT_FALSE(sees_whole_target(cam, T, {1.5, 2.0, 0.0}, TargetModel{}));
}

// Default room x ∈ [−3.5, 6.5], y ∈ [−3.5, 4.5]: from the origin the nearest walls are 3.5 m away.
TEST(Room, SignedDistanceToTheWalls) {
  const Room r;
  EXPECT_DOUBLE_EQ(r.distance_to_walls_m(0, 0), 3.5);
  EXPECT_DOUBLE_EQ(r.distance_to_walls_m(6.0, 4.0), 0.5);
  EXPECT_DOUBLE_EQ(r.distance_to_walls_m(7.0, 0.0), -0.5);
  EXPECT_TRUE(r.contains(6.5, 0.0));
  EXPECT_FALSE(r.contains(7.0, 0.0));
}

// A tag at (0, 0) centred 1 m up, facing −y (yaw −π/2), side 0.2: seen from the front (a viewer
// on −y looking +y) right is +x, so top-left is (−0.1, 0, 1.1), then clockwise.
TEST(ArTag, CornersAreInArucoOrderSeenFromTheFront) {
  ArTag t;
  t.centre_height_m = 1.0;
  const auto c = ar_tag_corners_in_world(t);
  EXPECT_TRUE(c[0].isApprox(Eigen::Vector3d(-0.1, 0, 1.1), kTol));
  EXPECT_TRUE(c[1].isApprox(Eigen::Vector3d(0.1, 0, 1.1), kTol));
  EXPECT_TRUE(c[2].isApprox(Eigen::Vector3d(0.1, 0, 0.9), kTol));
  EXPECT_TRUE(c[3].isApprox(Eigen::Vector3d(-0.1, 0, 0.9), kTol));
}

TEST(ArTag, DefaultLayoutIsFourTagsAtDifferentHeights) {
  const auto tags = default_ar_tags();
  ASSERT_EQ(tags.size(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(tags[static_cast<std::size_t>(i)].id, i);
  EXPECT_DOUBLE_EQ(tags[1].centre_height_m, 0.65);
  EXPECT_DOUBLE_EQ(tags[3].centre_height_m, 0.14);
  EXPECT_EQ(ar_tags_from_rows({}).size(), 4u);  // no rows: the defaults
}

TEST(ArTag, RowsGiveTagsWithYawInDegrees) {
  const auto tags = ar_tags_from_rows({{7, 1.0, 2.0, 0.5, 90.0, 0.15}, {3, -1, 0, 0.3, -45, 0.2}});
  ASSERT_EQ(tags.size(), 2u);
  EXPECT_EQ(tags[0].id, 7);
  EXPECT_DOUBLE_EQ(tags[0].x_m, 1.0);
  EXPECT_DOUBLE_EQ(tags[0].y_m, 2.0);
  EXPECT_DOUBLE_EQ(tags[0].centre_height_m, 0.5);
  EXPECT_DOUBLE_EQ(tags[0].yaw_rad, kPi / 2);
  EXPECT_DOUBLE_EQ(tags[0].side_m, 0.15);
  EXPECT_DOUBLE_EQ(tags[1].yaw_rad, -kPi / 4);
}

TEST(ArTag, BadRowsNameTheRowAndTheRule) {
  const double nan = std::nan("");
  EXPECT_EQ(error_of_rows({{0, 1, 2, 0.5, 0, 0.2}, {1, 1, 2, 0.5, 0}}),
            "tag row 1: expected 6 numbers [id, x_m, y_m, centre_height_m, yaw_deg, side_m], "
            "found 5");
  EXPECT_EQ(error_of_rows({{0, nan, 2, 0.5, 0, 0.2}}), "tag row 0: x_m = nan: must be finite");
  EXPECT_EQ(error_of_rows({{0, 1, 2, 0.5, 0, 0}}), "tag row 0: side_m = 0: must be > 0");
  EXPECT_EQ(error_of_rows({{1.5, 1, 2, 0.5, 0, 0.2}}),
            "tag row 0: id = 1.5: must be a whole number >= 0");
  EXPECT_EQ(error_of_rows({{-1, 1, 2, 0.5, 0, 0.2}}),
            "tag row 0: id = -1: must be a whole number >= 0");
  EXPECT_EQ(error_of_rows({{3, 1, 2, 0.5, 0, 0.2}, {4, 1, 2, 0.5, 0, 0.2}, {3, 0, 0, 1, 0, 0.2}}),
            "tag rows 0 and 2: both have id 3");
}

TEST(Transform, XyzRpyIsFixedAxisRollPitchYaw) {
  EXPECT_TRUE(isometry_from_xyz_rpy({}).isApprox(Eigen::Isometry3d::Identity(), kTol));
  // yaw 90°: x -> y; then the translation.
  const std::vector<double> yaw{1.0, 2.0, 0.5, 0.0, 0.0, M_PI / 2};
  const Eigen::Vector3d p = isometry_from_xyz_rpy(yaw) * Eigen::Vector3d(1, 0, 0);
  EXPECT_NEAR(p.x(), 1.0, kTol);
  EXPECT_NEAR(p.y(), 3.0, kTol);
  EXPECT_NEAR(p.z(), 0.5, kTol);
  // roll then pitch then yaw about the fixed axes: R = Rz(yaw) Ry(pitch) Rx(roll). With roll 90°
  // and pitch 90°, y -> z (roll), then z -> x (pitch).
  const std::vector<double> rp{0, 0, 0, M_PI / 2, M_PI / 2, 0.0};
  const Eigen::Vector3d q = isometry_from_xyz_rpy(rp).linear() * Eigen::Vector3d(0, 1, 0);
  EXPECT_NEAR(q.x(), 1.0, kTol);
  EXPECT_NEAR(q.y(), 0.0, kTol);
  EXPECT_NEAR(q.z(), 0.0, kTol);
}

TEST(Transform, WrongLengthNamesTheOption) {
  const std::vector<double> five{0, 0, 0, 0, 0};
  try {
    isometry_from_xyz_rpy(five, "pose_offset");
    FAIL() << "no error";
  } catch (const InvalidArgument& e) {
    EXPECT_STREQ(e.what(), "pose_offset: [x, y, z, roll, pitch, yaw] has 6 values, got 5");
  }
}
