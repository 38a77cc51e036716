// FAST in stripes equals one FAST call; bucketed selection keeps quota, distance, border and
// serves the emptiest cells first.
#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/core/utility.hpp>
#include <opencv2/features2d.hpp>

#include "encircle/feature_tracker/detection.hpp"
#include "test_util.hpp"

namespace encircle::feature_tracker {
namespace {

void expect_same(const std::vector<cv::KeyPoint>& a, const std::vector<cv::KeyPoint>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].pt, b[i].pt) << i;
    ASSERT_EQ(a[i].response, b[i].response) << i;
  }
}

TEST(Detection, StripedFastEqualsOneFastCallOverTheRegion) {
  const cv::Mat img = test::view_of(test::corner_texture(), {50, 50}, {0, 0});
  for (const cv::Rect region :
       {cv::Rect(20, 20, 600, 440), cv::Rect(0, 0, 640, 480), cv::Rect(33, 7, 301, 123)}) {
    std::vector<cv::KeyPoint> whole, filtered, striped;
    cv::FAST(img, whole, 20, true);
    for (const auto& k : whole) {
      const int x = cvRound(k.pt.x), y = cvRound(k.pt.y);
      if (region.contains(cv::Point(x, y))) filtered.push_back(k);
    }
    detect_fast(img, region, 20, true, striped);
    ASSERT_GT(striped.size(), 100u);
    expect_same(striped, filtered);
  }
}

TEST(Detection, StripedFastDoesNotDependOnThreadCount) {
  const cv::Mat img = test::view_of(test::corner_texture(5), {50, 50}, {0.3, 0.7});
  const int saved = cv::getNumThreads();
  std::vector<cv::KeyPoint> one, two;
  cv::setNumThreads(1);
  detect_fast(img, {20, 20, 600, 440}, 20, true, one);
  cv::setNumThreads(2);
  detect_fast(img, {20, 20, 600, 440}, 20, true, two);
  cv::setNumThreads(saved);
  expect_same(one, two);
}

cv::KeyPoint kp(float x, float y, float response) {
  return cv::KeyPoint(cv::Point2f(x, y), 7.f, -1, response);
}

SelectionParams params_2x2(int quota, double min_distance) {
  // 100 × 100 image, 2 × 2 cells of 50 × 50 px.
  SelectionParams p;
  p.grid = BucketGrid{2, 2, cv::Size(100, 100)};
  p.max_per_cell = quota;
  p.border_px = 5;
  p.min_distance_px = min_distance;
  return p;
}

TEST(Detection, EmptiestCellIsServedFirst) {
  // Cell 0 (top-left) already holds 2 points; a strong candidate there, a weak one in cell 1
  // (top-right). Asking for one corner: cell 1 holds 0 < 2, so its weak candidate wins.
  cv::Mat mask;
  const std::vector<cv::Point2f> existing{{10, 10}, {30, 30}};
  const std::vector<cv::KeyPoint> cand{kp(20, 40, 100.f), kp(70, 20, 5.f)};
  const auto got = select_corners(cand, existing, params_2x2(4, 3.0), 1, mask);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], cv::Point2f(70, 20));
}

TEST(Detection, StrongestCandidateOfACellFirst) {
  cv::Mat mask;
  const std::vector<cv::KeyPoint> cand{kp(10, 10, 5.f), kp(30, 30, 50.f), kp(20, 40, 20.f)};
  const auto got = select_corners(cand, {}, params_2x2(4, 3.0), 2, mask);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0], cv::Point2f(30, 30));
  EXPECT_EQ(got[1], cv::Point2f(20, 40));
}

TEST(Detection, QuotaDistanceAndBorderHoldOverRandomCandidates) {
  constexpr int kTrials = 50;
  constexpr int kQuota = 3;
  constexpr double kMinDistance = 6.0;
  // The disc is rasterised with radius ceil(d) - 1 = 5: accepted points are >= 5 px apart
  // from each other after rounding to pixels.
  constexpr double kRasterisedDistance = 5.0;
  cv::RNG rng(42);
  for (int trial = 0; trial < kTrials; ++trial) {
    std::vector<cv::KeyPoint> cand;
    for (int i = 0; i < 200; ++i) {
      cand.push_back(kp(static_cast<float>(rng.uniform(0, 100)),
                        static_cast<float>(rng.uniform(0, 100)),
                        static_cast<float>(rng.uniform(1, 100))));
    }
    std::vector<cv::Point2f> existing;
    for (int i = 0; i < 3; ++i) {
      existing.emplace_back(static_cast<float>(rng.uniform(0.0, 100.0)),
                            static_cast<float>(rng.uniform(0.0, 100.0)));
    }
    cv::Mat mask;
    const SelectionParams p = params_2x2(kQuota, kMinDistance);
    const auto got = select_corners(cand, existing, p, 1000, mask);
    std::vector<int> per_cell(4, 0);
    for (const auto& e : existing) ++per_cell[static_cast<std::size_t>(p.grid.cell_of(e))];
    const std::vector<int> before = per_cell;
    for (const auto& g : got) {
      EXPECT_GE(g.x, 5);
      EXPECT_GE(g.y, 5);
      EXPECT_LT(g.x, 95);
      EXPECT_LT(g.y, 95);
      ++per_cell[static_cast<std::size_t>(p.grid.cell_of(g))];
    }
    for (int c = 0; c < 4; ++c)
      EXPECT_LE(per_cell[static_cast<std::size_t>(c)],
                std::max(kQuota, before[static_cast<std::size_t>(c)]));
    std::vector<cv::Point2f> all = existing;
    for (const auto& g : got) {
      for (const auto& a : all) {
        const double d = std::hypot(std::round(a.x) - g.x, std::round(a.y) - g.y);
        EXPECT_GE(d, kRasterisedDistance) << "trial " << trial;
      }
      all.push_back(g);
    }
  }
}

}  // namespace
}  // namespace encircle::feature_tracker
