// The moving object's region (moving_region.hpp) on hand-worked cases: it grows from dynamic
// points, follows them with a low-passed velocity, is carried on and then dropped without them,
// masks world points and image pixels; bad options and bad points.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "encircle/core/check.hpp"
#include "encircle/coslam/moving_region.hpp"

namespace encircle::coslam {
namespace {

Time at(double s) {
  return Time::from_seconds(s);
}

// Eight points on a circle of 0.1 m about (cx, cy) at heights 0, 0.2, …, 1.4 m: the median of
// x is the upper middle of the eight values (kSample rule), and so is that of y.
std::vector<Eigen::Vector3d> blob(double cx, double cy) {
  std::vector<Eigen::Vector3d> pts;
  for (int k = 0; k < 8; ++k) {
    const double a = 2.0 * std::numbers::pi * k / 8.0;
    pts.emplace_back(cx + 0.1 * std::cos(a), cy + 0.1 * std::sin(a), 0.2 * k);
  }
  return pts;
}

TEST(MovingRegion, GrowsFromEnoughDynamicPoints) {
  MovingRegion r{MovingObjectOptions{}};
  EXPECT_FALSE(r.valid());
  auto pts = blob(1.0, 2.0);
  // 7 < min_points = 8: nothing.
  EXPECT_EQ(r.update(at(1.0), std::span(pts).first(7)), 0);
  EXPECT_FALSE(r.valid());
  EXPECT_EQ(r.update(at(1.1), pts), 8);
  ASSERT_TRUE(r.valid());
  // x values 1 + 0.1·cos(k·45°) sorted: {0.9, 0.929, 0.929, 1, 1, 1.071, 1.071, 1.1}; the
  // upper middle (index 4) is 1.0. Same for y about 2.
  EXPECT_NEAR(r.centre().x(), 1.0, 1e-12);
  EXPECT_NEAR(r.centre().y(), 2.0, 1e-12);
  // Top: index min(7, ⌊0.95·8⌋ = 7) of the heights: 1.4 m.
  EXPECT_NEAR(r.z_top(), 1.4, 1e-12);
  EXPECT_EQ(r.velocity(), Eigen::Vector2d::Zero());
  EXPECT_EQ(r.updated(), at(1.1));
  // Cylinder: radius 0.35, from −0.2 to 1.4 + 0.2.
  EXPECT_TRUE(r.contains({1.34, 2.0, 0.5}));
  EXPECT_FALSE(r.contains({1.36, 2.0, 0.5}));
  EXPECT_TRUE(r.contains({1.0, 2.0, 1.59}));
  EXPECT_FALSE(r.contains({1.0, 2.0, 1.61}));
  EXPECT_TRUE(r.contains({1.0, 2.0, -0.19}));
  EXPECT_FALSE(r.contains({1.0, 2.0, -0.21}));
}

TEST(MovingRegion, FollowsWithALowPassedVelocityThenIsCarriedOnAndDropped) {
  MovingRegion r{MovingObjectOptions{}};  // velocity_time_constant_s 1, hold_s 5
  r.update(at(0.0), blob(0.0, 0.0));
  // 0.5 s later the points moved 0.1 m in x: a = min(1, 0.5 / 1) = 0.5,
  // v = 0.5·0 + 0.5·(0.1, 0) / max(0.5, 0.5 + 0.001) = 0.05 / 0.501 m/s.
  EXPECT_EQ(r.update(at(0.5), blob(0.1, 0.0)), 8);
  EXPECT_NEAR(r.centre().x(), 0.1, 1e-12);
  EXPECT_NEAR(r.velocity().x(), 0.05 / 0.501, 1e-12);
  EXPECT_NEAR(r.velocity().y(), 0.0, 1e-12);
  // No points: the centre goes on at that velocity (2 s: + 2·v), the last update stays.
  EXPECT_EQ(r.update(at(2.5), {}), 0);
  ASSERT_TRUE(r.valid());
  EXPECT_NEAR(r.centre().x(), 0.1 + 2.0 * 0.05 / 0.501, 1e-12);
  EXPECT_EQ(r.stamp(), at(2.5));
  EXPECT_EQ(r.updated(), at(0.5));
  // Still held at 5.5 s (5 s after the update), dropped just after.
  r.update(at(5.5), {});
  EXPECT_TRUE(r.valid());
  r.update(at(5.6), {});
  EXPECT_FALSE(r.valid());
  EXPECT_FALSE(r.contains({r.centre().x(), 0.0, 0.5}));
}

TEST(MovingRegion, IgnoresDynamicPointsFarFromAHeldRegion) {
  MovingRegion r{MovingObjectOptions{}};
  r.update(at(0.0), blob(0.0, 0.0));
  // 3 radii = 1.05 m: a blob 1.2 m away is something else; the region is carried on.
  EXPECT_EQ(r.update(at(0.1), blob(1.2, 0.0)), 0);
  EXPECT_NEAR(r.centre().x(), 0.0, 1e-12);
  // Near ones plus far ones: only the near eight make the update.
  auto pts = blob(0.05, 0.0);
  for (const auto& p : blob(3.0, 3.0)) pts.push_back(p);
  EXPECT_EQ(r.update(at(0.2), pts), 8);
  EXPECT_NEAR(r.centre().x(), 0.05, 1e-12);
}

// A camera at (0, 0, 0.5) looking along world +x (optical z = world x, optical x = −world y,
// optical y = −(world z − 0.5)), fx = fy = 500, centre (320, 240).
Eigen::Isometry3d camera_looking_along_x() {
  Eigen::Matrix3d R_cw;
  R_cw << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R_cw;
  T.translation() = -R_cw * Eigen::Vector3d(0.0, 0.0, 0.5);
  return T;
}

TEST(MovingRegion, ImageBoxIsTheHullOfTheProjectedRims) {
  MovingRegion r{MovingObjectOptions{}};
  const auto ideal = geometry::CameraModel::pinhole(640, 480, 500.0, 500.0, 320.0, 240.0);
  const Eigen::Isometry3d T_cw = camera_looking_along_x();
  EXPECT_TRUE(r.image_box(T_cw, ideal).empty());  // no region yet
  std::vector<Eigen::Vector3d> pts;
  for (int k = 0; k < 8; ++k) pts.emplace_back(3.0, 0.0, k < 7 ? 0.5 : 1.0);  // top: 1.0
  ASSERT_EQ(r.update(at(0.0), pts), 8);
  ASSERT_NEAR(r.z_top(), 1.0, 1e-12);
  // Rims of radius 0.35 about (3, 0) at z = −0.2 and 1.2, 8 points each. u = 320 − 500·y/x:
  // widest at (3, ∓0.35): 320 ± 500·0.35/3. v = 240 − 500·(z − 0.5)/x: extreme at the nearest
  // point x = 2.65: 240 ∓ 500·0.7/2.65.
  const RegionImageBox box = r.image_box(T_cw, ideal);
  ASSERT_FALSE(box.empty());
  EXPECT_NEAR(box.u0, 320.0 - 500.0 * 0.35 / 3.0, 1e-9);
  EXPECT_NEAR(box.u1, 320.0 + 500.0 * 0.35 / 3.0, 1e-9);
  EXPECT_NEAR(box.v0, 240.0 - 500.0 * 0.7 / 2.65, 1e-9);
  EXPECT_NEAR(box.v1, 240.0 + 500.0 * 0.7 / 2.65, 1e-9);
  EXPECT_TRUE(box.contains({320.0, 240.0}));
  EXPECT_FALSE(box.contains({380.0, 240.0}));
  EXPECT_FALSE(box.contains({320.0, 100.0}));
  // The same camera turned to look along world −x: the region is behind it, an empty box
  // that masks nothing.
  Eigen::Matrix3d R_back;
  R_back << 0, 1, 0, 0, 0, -1, -1, 0, 0;
  Eigen::Isometry3d T_back = Eigen::Isometry3d::Identity();
  T_back.linear() = R_back;
  T_back.translation() = -R_back * Eigen::Vector3d(0.0, 0.0, 0.5);
  const RegionImageBox behind = r.image_box(T_back, ideal);
  EXPECT_TRUE(behind.empty());
  EXPECT_FALSE(behind.contains({320.0, 240.0}));
  EXPECT_FALSE(RegionImageBox{}.contains({0.0, 0.0}));
}

TEST(MovingRegion, IgnoresNonFinitePoints) {
  MovingRegion r{MovingObjectOptions{}};
  auto pts = blob(0.0, 0.0);
  pts.pop_back();  // seven good ones
  const double nan = std::numeric_limits<double>::quiet_NaN();
  pts.emplace_back(nan, 0.0, 0.0);
  pts.emplace_back(0.0, std::numeric_limits<double>::infinity(), 0.0);
  EXPECT_EQ(r.update(at(0.0), pts), 0);
  EXPECT_FALSE(r.valid());
  pts.emplace_back(0.0, 0.05, 0.3);
  EXPECT_EQ(r.update(at(0.1), pts), 8);
  EXPECT_TRUE(r.valid());
  EXPECT_TRUE(r.centre().allFinite());
}

TEST(MovingRegion, AClockGoingBackDropsTheHeldRegion) {
  MovingRegion r{MovingObjectOptions{}};
  r.update(at(10.0), blob(0.0, 0.0));
  r.update(at(10.5), blob(0.1, 0.0));
  ASSERT_GT(r.velocity().x(), 0.0);
  // A replay restarted at 0 s with the object elsewhere (beyond the gate): a fresh region, no
  // velocity carried over from the other run.
  EXPECT_EQ(r.update(at(0.0), blob(2.0, 0.0)), 8);
  EXPECT_NEAR(r.centre().x(), 2.0, 1e-12);
  EXPECT_EQ(r.velocity(), Eigen::Vector2d::Zero());
  // Without points, a clock going back just drops it.
  r.update(at(-1.0), {});
  EXPECT_FALSE(r.valid());
}

TEST(MovingRegion, DisabledIsNeverValid) {
  MovingObjectOptions o;
  o.enabled = false;
  MovingRegion r{o};
  EXPECT_EQ(r.update(at(0.0), blob(0.0, 0.0)), 0);
  EXPECT_FALSE(r.valid());
  EXPECT_FALSE(r.contains({0.0, 0.0, 0.5}));
}

TEST(MovingRegion, BadOptionsNameTheField) {
  auto message = [](MovingObjectOptions o) -> std::string {
    try {
      MovingRegion r{o};
    } catch (const InvalidArgument& e) {
      return e.what();
    }
    return "";
  };
  MovingObjectOptions o;
  o.radius_m = 0.0;
  EXPECT_NE(message(o).find("coslam.moving_object.radius_m"), std::string::npos) << message(o);
  o = {};
  o.radius_m = std::numeric_limits<double>::infinity();
  EXPECT_NE(message(o).find("coslam.moving_object.radius_m"), std::string::npos) << message(o);
  o = {};
  o.min_points = 2;
  EXPECT_NE(message(o).find("coslam.moving_object.min_points"), std::string::npos);
  o = {};
  o.height_margin_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(o).find("coslam.moving_object.height_margin_m"), std::string::npos);
  o = {};
  o.velocity_time_constant_s = 0.0;
  EXPECT_NE(message(o).find("coslam.moving_object.velocity_time_constant_s"), std::string::npos);
  o = {};
  o.hold_s = -1.0;
  EXPECT_NE(message(o).find("coslam.moving_object.hold_s"), std::string::npos);
  EXPECT_EQ(message(MovingObjectOptions{}), "");
}

}  // namespace
}  // namespace encircle::coslam
