// Target paths (encircle/world_sim/target_path.hpp): seed 000 §IV-B rectangle, figure eight,
// random walk.
#include <gtest/gtest.h>

#include <cmath>

#include "encircle/core/check.hpp"
#include "encircle/world_sim/target_path.hpp"

namespace encircle::world_sim {
namespace {

constexpr double kTol = 1e-9;  // closed-form positions on a polyline

TEST(RectanglePath, LengthAndCompletionTime) {
  // 2·(3 + 1) = 8 m at 0.06 m/s: completed after 8 / 0.06 = 133.333 s.
  const TargetPath path({}, geometry::Room{});
  EXPECT_NEAR(path.length_m(), 8.0, kTol);
  EXPECT_NEAR(path.completion_time_s(), 8.0 / 0.06, kTol);
}

TEST(RectanglePath, CompletesAt133sAndStops) {
  const TargetPath path({}, geometry::Room{});
  // t = 133.3 s: s = 7.998 m, on the last side (0, 1) → (0, 0), at (0, 0.002), still moving.
  const TargetState before = path.at(133.3);
  EXPECT_FALSE(before.completed);
  EXPECT_TRUE(before.moving);
  EXPECT_NEAR(before.progress, 7.998 / 8.0, kTol);
  EXPECT_NEAR(before.pose.y_m, 0.002, kTol);
  // t = 133.34 s: s would be 8.0004 m > 8: completed, standing at the start corner, velocity 0.
  for (double t : {133.34, 200.0, 1e4}) {
    const TargetState after = path.at(t);
    EXPECT_TRUE(after.completed);
    EXPECT_FALSE(after.moving);
    EXPECT_DOUBLE_EQ(after.progress, 1.0);
    EXPECT_NEAR(after.pose.x_m, 0.0, kTol);
    EXPECT_NEAR(after.pose.y_m, 0.0, kTol);
    EXPECT_EQ(after.velocity_mps.norm(), 0.0);
  }
}

TEST(RectanglePath, CornersAndSidesInTheDocumentedOrder) {
  // Counter-clockwise (0,0) → (3,0) → (3,1) → (0,1) → (0,0) at 0.06 m/s.
  const TargetPath path({}, geometry::Room{});
  struct Case {
    double s_m, x, y, yaw;
  };
  for (const Case& c : {Case{1.5, 1.5, 0.0, 0.0}, Case{3.5, 3.0, 0.5, kPi / 2}, Case{5.5, 1.5, 1.0, kPi},
                        Case{7.5, 0.0, 0.5, -kPi / 2}}) {
    const TargetState st = path.at(c.s_m / 0.06);
    EXPECT_NEAR(st.pose.x_m, c.x, kTol) << c.s_m;
    EXPECT_NEAR(st.pose.y_m, c.y, kTol) << c.s_m;
    EXPECT_NEAR(std::abs(angle_diff(st.pose.yaw_rad, c.yaw)), 0.0, kTol) << c.s_m;
    EXPECT_NEAR(st.velocity_mps.x(), 0.06 * std::cos(c.yaw), kTol) << c.s_m;
    EXPECT_NEAR(st.velocity_mps.y(), 0.06 * std::sin(c.yaw), kTol) << c.s_m;
    EXPECT_NEAR(st.progress, c.s_m / 8.0, kTol);
  }
  const TargetState corner = path.at(3.0 / 0.06);  // exactly at (3, 0): on the next side already
  EXPECT_NEAR(corner.pose.x_m, 3.0, kTol);
  EXPECT_NEAR(corner.pose.y_m, 0.0, kTol);
}

TEST(RectanglePath, ClockwiseTurnsRight) {
  // Clockwise: (0,0) → (3,0) → (3,−1); at s = 3.5 m the target is at (3, −0.5) heading −y.
  TargetPathOptions o;
  o.rectangle_counter_clockwise = false;
  const TargetState st = TargetPath(o, geometry::Room{}).at(3.5 / 0.06);
  EXPECT_NEAR(st.pose.x_m, 3.0, kTol);
  EXPECT_NEAR(st.pose.y_m, -0.5, kTol);
  EXPECT_NEAR(st.pose.yaw_rad, -kPi / 2, kTol);
}

TEST(RectanglePath, StartPoseIsConfigurable) {
  // Start (1, 1) heading +y: first side to (1, 4), then left (CCW) to (0, 4).
  TargetPathOptions o;
  o.start = {1.0, 1.0, kPi / 2};
  const TargetPath path(o, geometry::Room{});
  const TargetState st = path.at(3.5 / 0.06);
  EXPECT_NEAR(st.pose.x_m, 0.5, kTol);
  EXPECT_NEAR(st.pose.y_m, 4.0, kTol);
}

TEST(RectanglePath, StartDelayHoldsTheTargetStill) {
  // Delay 10 s: at 5 s still at the start, not moving; at 35 s it has driven 25 s: s = 1.5 m.
  TargetPathOptions o;
  o.start_delay_s = 10.0;
  const TargetPath path(o, geometry::Room{});
  const TargetState early = path.at(5.0);
  EXPECT_FALSE(early.moving);
  EXPECT_FALSE(early.completed);
  EXPECT_EQ(early.progress, 0.0);
  EXPECT_EQ(early.velocity_mps.norm(), 0.0);
  EXPECT_NEAR(early.pose.x_m, 0.0, kTol);
  EXPECT_NEAR(path.at(35.0).pose.x_m, 1.5, kTol);
  EXPECT_NEAR(path.completion_time_s(), 10.0 + 8.0 / 0.06, kTol);
}

TEST(RectanglePath, LapsRepeatThePath) {
  // Two laps: 16 m, completed at 266.67 s; halfway (8 m) the target is back at the start, moving.
  TargetPathOptions o;
  o.laps = 2;
  const TargetPath path(o, geometry::Room{});
  EXPECT_NEAR(path.length_m(), 16.0, kTol);
  const TargetState half = path.at(8.0 / 0.06 + 1e-6);
  EXPECT_TRUE(half.moving);
  EXPECT_NEAR(half.progress, 0.5, 1e-6);
  EXPECT_NEAR(half.pose.x_m, 0.0, 1e-6);
}

TEST(RectanglePath, PathOutsideTheRoomIsRejected) {
  TargetPathOptions o;
  o.rectangle_length_m = 20.0;  // (20, 0) is beyond x_max = 6.5
  EXPECT_THROW(TargetPath(o, geometry::Room{}), InvalidArgument);
}

TEST(TargetPathOptions, ValidateNamesTheField) {
  TargetPathOptions o;
  o.speed_mps = 0.0;
  try {
    o.validate();
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("world_sim.target.speed_mps"), std::string::npos) << e.what();
  }
}

TEST(FigureEightPath, StaysInItsFootprintAndTheRoom) {
  // x = 1.5 + 1.5 sin φ ∈ [0, 3], y = 0.5 + 0.5 sin 2φ ∈ [0, 1].
  TargetPathOptions o;
  o.kind = TargetPathKind::kFigureEight;
  const geometry::Room room;
  const TargetPath path(o, room);
  const double t_end = path.completion_time_s();
  for (double t = 0.0; t <= t_end + 1.0; t += 0.1) {
    const TargetState st = path.at(t);
    EXPECT_GE(st.pose.x_m, -kTol);
    EXPECT_LE(st.pose.x_m, 3.0 + kTol);
    EXPECT_GE(st.pose.y_m, -kTol);
    EXPECT_LE(st.pose.y_m, 1.0 + kTol);
    EXPECT_TRUE(room.contains(st.pose.x_m, st.pose.y_m));
  }
  EXPECT_TRUE(path.at(t_end + 1.0).completed);
}

TEST(FigureEightPath, ConstantSpeedAndCrossesTheCentreAtHalfLap) {
  // Arc-length parameterised: every 1 s the target advances 0.06 m of arc (chord ≤ arc, close).
  // The two lobes are mirror images, so half the length brings it back to the centre (1.5, 0.5).
  TargetPathOptions o;
  o.kind = TargetPathKind::kFigureEight;
  const TargetPath path(o, geometry::Room{});
  for (double t = 0.0; t + 1.0 < path.completion_time_s(); t += 1.0) {
    const TargetState a = path.at(t), b = path.at(t + 1.0);
    const double chord = std::hypot(b.pose.x_m - a.pose.x_m, b.pose.y_m - a.pose.y_m);
    EXPECT_LE(chord, 0.06 + kTol);
    // Peak curvature 2.66 1/m (near the lobe ends): chord/arc ≥ 1 − (κs)²/24 = 0.99894.
    EXPECT_GE(chord, 0.06 * 0.998);
    EXPECT_NEAR(a.velocity_mps.norm(), 0.06, kTol);
  }
  const TargetState half = path.at(0.5 * path.completion_time_s());
  EXPECT_NEAR(half.pose.x_m, 1.5, 1e-6);
  EXPECT_NEAR(half.pose.y_m, 0.5, 1e-6);
}

TEST(RandomWalkPath, StaysInsideTheWallMarginForManySeeds) {
  // Room x ∈ [−3.5, 6.5], y ∈ [−3.5, 4.5], margin 2.5 → walk in x ∈ [−1, 4], y ∈ [−1, 2]. A long
  // walk (100 m) bounces many times.
  const geometry::Room room;
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    TargetPathOptions o;
    o.kind = TargetPathKind::kRandomWalk;
    o.random_walk_seed = seed;
    o.random_walk_length_m = 100.0;
    const TargetPath path(o, room);
    EXPECT_NEAR(path.length_m(), 100.0, 1e-9);
    for (const auto& v : path.vertices()) {
      ASSERT_GE(v.x(), -1.0 - kTol) << seed;
      ASSERT_LE(v.x(), 4.0 + kTol) << seed;
      ASSERT_GE(v.y(), -1.0 - kTol) << seed;
      ASSERT_LE(v.y(), 2.0 + kTol) << seed;
    }
    EXPECT_TRUE(path.at(path.completion_time_s() + 0.1).completed);
  }
}

TEST(RandomWalkPath, SeedDeterminesThePath) {
  TargetPathOptions o;
  o.kind = TargetPathKind::kRandomWalk;
  const TargetPath a(o, geometry::Room{}), b(o, geometry::Room{});
  o.random_walk_seed = 2;
  const TargetPath c(o, geometry::Room{});
  ASSERT_EQ(a.vertices().size(), b.vertices().size());
  for (std::size_t i = 0; i < a.vertices().size(); ++i) EXPECT_EQ(a.vertices()[i], b.vertices()[i]);
  EXPECT_NE(a.at(60.0).pose.x_m, c.at(60.0).pose.x_m);
}

TEST(RandomWalkPath, StartTooCloseToAWallIsRejected) {
  TargetPathOptions o;
  o.kind = TargetPathKind::kRandomWalk;
  o.start = {5.0, 0.0, 0.0};  // walk region ends at x = 4
  EXPECT_THROW(TargetPath(o, geometry::Room{}), InvalidArgument);
}

TEST(StationaryPath, NeverMovesNorCompletes) {
  TargetPathOptions o;
  o.kind = TargetPathKind::kStationary;
  o.start = {1.0, 2.0, 0.3};
  const TargetPath path(o, geometry::Room{});
  const TargetState st = path.at(1e5);
  EXPECT_FALSE(st.moving);
  EXPECT_FALSE(st.completed);
  EXPECT_EQ(st.pose.x_m, 1.0);
  EXPECT_EQ(st.pose.y_m, 2.0);
  EXPECT_EQ(st.pose.yaw_rad, 0.3);
  EXPECT_TRUE(std::isinf(path.completion_time_s()));
}

}  // namespace
}  // namespace encircle::world_sim
