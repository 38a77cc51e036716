// Geometric median (Weiszfeld with the Vardi–Zhang modification): hand-worked medians, data points
// that are the median, iterates landing on data points, outliers, and properties over random sets.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "encircle/core/check.hpp"
#include "encircle/target_estimator/geometric_median.hpp"

namespace encircle::target_estimator {
namespace {

constexpr double kTolM = 1e-6;  // the iteration stops at 1e-7 m steps; linear convergence -> ~1e-7

using Points = std::vector<Eigen::Vector3d>;

TEST(GeometricMedian, ThreeCollinearPointsIsTheMiddleOne) {
  // x = {0, 1, 5}: on a line the geometric median is the 1D median, x = 1 (a data point).
  // The centroid start is x = 2; Vardi–Zhang stops exactly on the data point: at y = 1 the pull of
  // the others is |−1 + 1| = 0 <= η = 1.
  const Points p{{0, 0, 0}, {1, 0, 0}, {5, 0, 0}};
  const auto r = geometric_median(p);
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.median.x(), 1.0, kTolM);
  EXPECT_NEAR(r.median.y(), 0.0, kTolM);
  EXPECT_NEAR(r.median.z(), 0.0, kTolM);
}

TEST(GeometricMedian, SquareCornersIsTheCentre) {
  // (±1, ±1, 0): by symmetry the median is the centre (and the centroid start is already there).
  const Points p{{1, 1, 0}, {-1, 1, 0}, {-1, -1, 0}, {1, -1, 0}};
  const auto r = geometric_median(p);
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.median.norm(), 0.0, kTolM);
  EXPECT_NEAR(r.sum_of_distances, 4.0 * std::sqrt(2.0), kTolM);
}

TEST(GeometricMedian, RightTriangleIsTheFermatPoint) {
  // A=(0,0), B=(1,0), C=(0,1): all angles < 120°, so the median is the Fermat point, where each side
  // subtends 120°. By symmetry it is (t, t); cos∠BPC = −2t(1−t)/((1−t)² + t²) = −1/2
  // → 6t² − 6t + 1 = 0 → t = (3 − √3)/6 ≈ 0.211325.
  const Points p{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const double t = (3.0 - std::sqrt(3.0)) / 6.0;
  const auto r = geometric_median(p);
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.median.x(), t, kTolM);
  EXPECT_NEAR(r.median.y(), t, kTolM);
  EXPECT_NEAR(r.median.z(), 0.0, kTolM);
}

TEST(GeometricMedian, ObtuseVertexOver120DegreesIsTheMedian) {
  // A=(0,0), B=(1,0), C=(−1,0.5): the angle at A is acos(−1/√1.25) ≈ 153° >= 120°, so the median is
  // A itself. At A the pull of B and C is |(1,0) + (−0.894, 0.447)| ≈ 0.459 <= η = 1.
  const Points p{{0, 0, 0}, {1, 0, 0}, {-1, 0.5, 0}};
  const auto r = geometric_median(p);
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.median.norm(), 0.0, kTolM);
}

TEST(GeometricMedian, AllPointsEqualGivesThatPointWithoutNaN) {
  // 20 copies of (1, 2, 3): the centroid start coincides with every point (η = 20, no others):
  // a plain Weiszfeld step would be 0/0.
  const Points p(20, Eigen::Vector3d(1, 2, 3));
  const auto r = geometric_median(p);
  ASSERT_TRUE(r.median.allFinite());
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.median, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(r.iterations, 1);
}

TEST(GeometricMedian, ManyCopiesOfOneDataPointWinOverTheRest) {
  // 10 copies of (1,2,3) and 5 other points: the other 5 can pull with at most |Σ unit vectors| <= 5
  // < η = 10, so the median is exactly (1,2,3). Iterates approach it with 1/‖x − y‖ weights that blow
  // up; the result must stay finite.
  Points p(10, Eigen::Vector3d(1, 2, 3));
  p.insert(p.end(), {{5, 0, 0}, {-4, 1, 2}, {0, 9, 1}, {2, 2, -6}, {1, -3, 3}});
  const auto r = geometric_median(p);
  ASSERT_TRUE(r.median.allFinite());
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR((r.median - Eigen::Vector3d(1, 2, 3)).norm(), 0.0, kTolM);
}

TEST(GeometricMedian, IterateOnANonMedianDataPointMovesOn) {
  // x = {−3, 0, 1, 1, 1}: the centroid start is (−3 + 0 + 3)/5 = 0, exactly the data point x = 0,
  // which is not the median (the 1D median is 1). At y = 0: η = 1, pull = −1 + 3 = 2 > η, so
  // Vardi–Zhang steps to (1 − 1/2)·T(0) + (1/2)·0 with T(0) = (−3/3 + 3)/(1/3 + 3) = 0.6, i.e. 0.3,
  // and goes on to 1, where the pull of the others, |−1 − 1| = 2, is <= η = 3.
  const Points p{{-3, 0, 0}, {0, 0, 0}, {1, 0, 0}, {1, 0, 0}, {1, 0, 0}};
  const auto r = geometric_median(p);
  ASSERT_TRUE(r.median.allFinite());
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR(r.median.x(), 1.0, kTolM);
  EXPECT_NEAR(r.median.y(), 0.0, kTolM);
}

TEST(GeometricMedian, FortyPercentFarOutliersMoveItLittle) {
  // 60 inliers ~ N((2, 1, 0.4), σ² I), σ = 0.05 m, and 40 outliers uniform in a box 5–10 m away on one
  // side (the worst case: their pulls add up; the resultant of their unit vectors is ≈ 0.98·40).
  // At the median the pulls balance: 60·g(δ/σ) = 39.3, g(k) = E[cos] of the inliers' unit vectors
  // seen from k·σ off their centre (numerically g(1.5) ≈ 0.654, g(2) ≈ 0.77, g(3) ≈ 0.89), so the
  // median sits δ ≈ 1.5σ = 0.075 m off the inliers — bounded, not dragged toward the outliers.
  constexpr int kTrials = 200;
  constexpr double kSigmaM = 0.05;
  constexpr double kTolMeanM = 2.0 * kSigmaM;   // the mean shift, expected ≈ 1.5σ
  constexpr double kTolWorstM = 3.0 * kSigmaM;  // sampling noise of 60 inliers on top
  std::mt19937 rng(1234);
  std::normal_distribution<double> noise(0.0, kSigmaM);
  std::uniform_real_distribution<double> box(5.0, 10.0);
  const Eigen::Vector3d centre(2, 1, 0.4);
  double worst = 0.0, sum = 0.0;
  for (int trial = 0; trial < kTrials; ++trial) {
    Points p;
    for (int i = 0; i < 60; ++i) p.push_back(centre + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    for (int i = 0; i < 40; ++i) p.push_back(centre + Eigen::Vector3d(box(rng), box(rng), box(rng) - 5.0));
    const auto r = geometric_median(p);
    const double err = (r.median - centre).norm();
    worst = std::max(worst, err);
    sum += err;
  }
  EXPECT_LT(sum / kTrials, kTolMeanM) << "mean median error: " << sum / kTrials << " m";
  EXPECT_GT(sum / kTrials, 1.0 * kSigmaM) << "the median should feel the outliers (≈ 1.5σ)";
  EXPECT_LT(worst, kTolWorstM) << "worst median error over " << kTrials << " trials: " << worst << " m";
}

TEST(GeometricMedian, SlowWeiszfeldCaseOnADuplicatedPointIsExact) {
  // From the random property trials: a point appearing twice (η = 2) whose other three points pull
  // with r close to 2, so plain Weiszfeld creeps toward it at a ratio ≈ r/η per step and had not
  // arrived after 200 iterations (0.03 m short). The nearest-point optimality test returns it exactly.
  const Eigen::Vector3d a(2.72318, 0.203077, 1.71573);
  const Points p{a, a, {-0.965171, 3.76654, 0.60938}, {2.55137, -4.71217, -3.65985}, {-2.87036, 2.0408, 1.2031}};
  const auto r = geometric_median(p);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.median, a);
  EXPECT_LT(r.iterations, 20);
}

// Σ‖x_i − y‖ is convex, so the median is the global minimiser: no data point (the medoid included),
// no centroid and no nearby point does better. Checked over many random sets, including sets with
// duplicated points.
TEST(GeometricMedianProperty, MinimisesTheSumOfDistances) {
  constexpr int kTrials = 1000;
  constexpr double kSlack = 1e-9;  // relative: the median is found to ~1e-7 m, the objective is flat there
  std::mt19937 rng(42);
  std::uniform_int_distribution<int> count(1, 40);
  std::uniform_real_distribution<double> coord(-5.0, 5.0);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < kTrials; ++trial) {
    Points p(static_cast<std::size_t>(count(rng)));
    for (auto& x : p) x = Eigen::Vector3d(coord(rng), coord(rng), coord(rng));
    if (trial % 3 == 0 && p.size() > 2) p[1] = p[0];  // a duplicate
    const auto r = geometric_median(p);
    ASSERT_TRUE(r.median.allFinite()) << "trial " << trial;
    const double f = r.sum_of_distances;
    const double slack = kSlack * (1.0 + f);
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const auto& x : p) {
      EXPECT_LE(f, sum_of_distances(p, x) + slack) << "trial " << trial << ": a data point is better";
      centroid += x;
    }
    centroid /= static_cast<double>(p.size());
    EXPECT_LE(f, sum_of_distances(p, centroid) + slack) << "trial " << trial;
    for (int k = 0; k < 6; ++k) {
      const Eigen::Vector3d y = r.median + 1e-3 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
      EXPECT_LE(f, sum_of_distances(p, y) + slack) << "trial " << trial << ": a nearby point is better";
    }
  }
}

TEST(GeometricMedianProperty, IsEquivariantUnderRigidMotion) {
  // median(R·x + t) = R·median(x) + t.
  constexpr int kTrials = 300;
  constexpr double kTolEquivM = 1e-5;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> coord(-3.0, 3.0);
  for (int trial = 0; trial < kTrials; ++trial) {
    Points p(12);
    for (auto& x : p) x = Eigen::Vector3d(coord(rng), coord(rng), coord(rng));
    const Eigen::Quaterniond q =
        Eigen::Quaterniond(coord(rng), coord(rng), coord(rng), coord(rng)).normalized();
    const Eigen::Vector3d t(coord(rng), coord(rng), coord(rng));
    Points moved;
    for (const auto& x : p) moved.push_back(q * x + t);
    const auto a = geometric_median(p);
    const auto b = geometric_median(moved);
    EXPECT_NEAR((q * a.median + t - b.median).norm(), 0.0, kTolEquivM) << "trial " << trial;
  }
}

TEST(GeometricMedian, RejectsEmptyAndNonFiniteInput) {
  EXPECT_THROW(geometric_median(Points{}), InvalidArgument);
  const Points p{{0, 0, 0}, {1, std::numeric_limits<double>::quiet_NaN(), 0}};
  try {
    geometric_median(p);
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("points[1]"), std::string::npos) << e.what();
  }
}

TEST(GeometricMedian, RejectsBadOptions) {
  GeometricMedianOptions o;
  o.tolerance_m = 0.0;
  try {
    o.validate();
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("geometric_median.tolerance_m"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace encircle::target_estimator
