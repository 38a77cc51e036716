// Upright BRIEF-256: bit layout against a direct box-sum implementation, invariance to a small
// shift and to brightness changes, and a large distance between different patches.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <numeric>

#include <opencv2/imgproc.hpp>

#include "encircle/core/check.hpp"
#include "encircle/feature_tracker/brief.hpp"
#include "test_util.hpp"

namespace encircle::feature_tracker {
namespace {

// Sample points well inside a 640 × 480 view, on a fixed grid (deterministic, many patches).
std::vector<cv::Point2f> interior_grid() {
  std::vector<cv::Point2f> pts;
  for (int y = 40; y < 440; y += 23) {
    for (int x = 40; x < 600; x += 29)
      pts.emplace_back(static_cast<float>(x), static_cast<float>(y));
  }
  return pts;
}

double mean_distance(const BriefExtractor& a, const BriefExtractor& b,
                     const std::vector<cv::Point2f>& pa, const std::vector<cv::Point2f>& pb) {
  double sum = 0.0;
  for (std::size_t i = 0; i < pa.size(); ++i)
    sum += hamming_distance(a.compute(pa[i]), b.compute(pb[i]));
  return sum / static_cast<double>(pa.size());
}

TEST(Brief, HammingDistanceCountsDifferingBits) {
  // a = 0…0; b has byte 0 = 0b1011 (3 bits), byte 31 = 0xFF (8 bits) → 11 bits differ.
  BriefDescriptor a{}, b{};
  b[0] = 0x0B;
  b[31] = 0xFF;
  EXPECT_EQ(hamming_distance(a, b), 11);
  EXPECT_EQ(hamming_distance(b, a), 11);
  EXPECT_EQ(hamming_distance(b, b), 0);
  BriefDescriptor ones;
  ones.fill(0xFF);
  EXPECT_EQ(hamming_distance(a, ones), 256);
}

TEST(Brief, PatternHas256DistinctPairsInsideThePatch) {
  for (int patch : {16, 32, 48}) {
    const auto pat = make_brief_pattern(patch);
    ASSERT_EQ(pat.size(), 256u);
    const int half = (patch - 1) / 2;
    for (const auto& t : pat) {
      for (int k = 0; k < 4; ++k) EXPECT_LE(std::abs(static_cast<int>(t[k])), half);
      EXPECT_FALSE(t[0] == t[2] && t[1] == t[3]);
    }
    // Fixed seed: the same pattern every time.
    EXPECT_EQ(pat, make_brief_pattern(patch));
  }
}

TEST(Brief, BitsMatchDirectBoxSumComparisons) {
  // Bit i = [sum of the 9×9 box at p + (x1, y1) < sum of the box at p + (x2, y2)], computed
  // here directly from the image (no filter), at interior points.
  const cv::Mat img = test::view_of(test::corner_texture(), {50, 50}, {0, 0});
  BriefExtractor ex;
  ex.set_image(img);
  auto box = [&](int cx, int cy) {
    int s = 0;
    for (int y = cy - 4; y <= cy + 4; ++y) {
      for (int x = cx - 4; x <= cx + 4; ++x) s += img.at<std::uint8_t>(y, x);
    }
    return s;
  };
  for (const cv::Point2f p :
       {cv::Point2f(100, 100), cv::Point2f(320.4f, 239.6f), cv::Point2f(500, 400)}) {
    const BriefDescriptor d = ex.compute(p);
    const int px = cvRound(p.x), py = cvRound(p.y);
    for (int i = 0; i < 256; ++i) {
      const auto& t = ex.pattern()[static_cast<std::size_t>(i)];
      const bool expected = box(px + t[0], py + t[1]) < box(px + t[2], py + t[3]);
      const bool bit = ((d[static_cast<std::size_t>(i / 8)] >> (i % 8)) & 1) != 0;
      ASSERT_EQ(bit, expected) << "bit " << i << " at " << p;
    }
  }
}

TEST(Brief, BorderBitsMatchClampedCentresOnAReflectedImage) {
  // Near the edge: sample centres are clamped into the image and each 9×9 box reads the image
  // reflected (reflect-101) beyond its edge; computed here from an explicitly padded copy.
  const cv::Mat img = test::view_of(test::corner_texture(), {50, 50}, {0, 0});
  cv::Mat pad;
  cv::copyMakeBorder(img, pad, 4, 4, 4, 4, cv::BORDER_REFLECT_101);
  BriefExtractor ex;
  ex.set_image(img);
  auto box = [&](int cx, int cy) {
    cx = std::clamp(cx, 0, img.cols - 1);
    cy = std::clamp(cy, 0, img.rows - 1);
    int s = 0;
    for (int y = cy; y <= cy + 8; ++y) {
      for (int x = cx; x <= cx + 8; ++x) s += pad.at<std::uint8_t>(y, x);
    }
    return s;
  };
  for (const cv::Point2f p :
       {cv::Point2f(0, 0), cv::Point2f(3, 250), cv::Point2f(639, 479), cv::Point2f(630, 5)}) {
    const BriefDescriptor d = ex.compute(p);
    const int px = cvRound(p.x), py = cvRound(p.y);
    for (int i = 0; i < 256; ++i) {
      const auto& t = ex.pattern()[static_cast<std::size_t>(i)];
      const bool expected = box(px + t[0], py + t[1]) < box(px + t[2], py + t[3]);
      const bool bit = ((d[static_cast<std::size_t>(i / 8)] >> (i % 8)) & 1) != 0;
      ASSERT_EQ(bit, expected) << "bit " << i << " at " << p;
    }
  }
}

// Measured on this texture: mean 6.9 bits for a (0.4, -0.3) px shift (rounding to the nearest
// pixel moves the whole pattern by one pixel for some points); bound with margin.
constexpr double kShiftMeanHamming = 15.0;
// Same content, brightness changes: measured 0.0 bits for +20 levels (no clipping here), 0.3
// bits for ×0.8 (rounding ties).
constexpr double kBrightnessMeanHamming = 5.0;
// Unrelated patches: expectation 128 bits; measured 126.3.
constexpr double kDifferentMeanHammingMin = 100.0;

TEST(Brief, SmallShiftKeepsTheDescriptorClose) {
  // Content moves by (0.4, -0.3) px; the same scene point is compared.
  const cv::Mat tex = test::corner_texture();
  const cv::Point2d shift(0.4, -0.3);
  BriefExtractor a, b;
  a.set_image(test::view_of(tex, {50, 50}, {0, 0}));
  b.set_image(test::view_of(tex, {50, 50}, shift));
  const auto pa = interior_grid();
  std::vector<cv::Point2f> pb;
  for (const auto& p : pa)
    pb.push_back(p + cv::Point2f(static_cast<float>(shift.x), static_cast<float>(shift.y)));
  const double mean = mean_distance(a, b, pa, pb);
  std::printf("[brief] shift (0.4, -0.3) px: mean Hamming %.2f bits over %zu points\n", mean,
              pa.size());
  EXPECT_LT(mean, kShiftMeanHamming);
  // And the SFU threshold (Hamming < 30) keeps nearly all of them.
  int kept = 0;
  for (std::size_t i = 0; i < pa.size(); ++i)
    kept += hamming_distance(a.compute(pa[i]), b.compute(pb[i])) <= 30;
  EXPECT_GT(kept, static_cast<int>(0.95 * static_cast<double>(pa.size())));
}

TEST(Brief, BrightnessChangeKeepsTheDescriptorClose) {
  const cv::Mat img = test::view_of(test::corner_texture(), {50, 50}, {0, 0});
  cv::Mat brighter, darker;
  img.convertTo(brighter, CV_8U, 1.0, 20.0);  // +20 levels, saturating
  img.convertTo(darker, CV_8U, 0.8, 0.0);     // ×0.8
  BriefExtractor a, b, c;
  a.set_image(img);
  b.set_image(brighter);
  c.set_image(darker);
  const auto pts = interior_grid();
  const double db = mean_distance(a, b, pts, pts), dc = mean_distance(a, c, pts, pts);
  std::printf("[brief] +20 levels: mean Hamming %.2f bits; x0.8: %.2f bits\n", db, dc);
  EXPECT_LT(db, kBrightnessMeanHamming);
  EXPECT_LT(dc, kBrightnessMeanHamming);
}

TEST(Brief, DifferentPatchesAreFarApart) {
  // Same image, points 60 px apart (beyond the 48 px patch): unrelated content.
  const cv::Mat img = test::view_of(test::corner_texture(), {50, 50}, {0, 0});
  BriefExtractor a;
  a.set_image(img);
  std::vector<cv::Point2f> pa, pb;
  for (const auto& p : interior_grid()) {
    if (p.x + 60 < 600) {
      pa.push_back(p);
      pb.push_back(p + cv::Point2f(60, 0));
    }
  }
  ASSERT_GT(pa.size(), 100u);
  const double d_far = mean_distance(a, a, pa, pb);
  std::printf("[brief] points 60 px apart: mean Hamming %.2f bits\n", d_far);
  EXPECT_GT(d_far, kDifferentMeanHammingMin);
  // A different texture altogether, same positions.
  BriefExtractor b;
  b.set_image(test::view_of(test::corner_texture(99), {50, 50}, {0, 0}));
  EXPECT_GT(mean_distance(a, b, pa, pa), kDifferentMeanHammingMin);
}

TEST(Brief, BorderPointsHaveDescriptorsAndOutsidePointsAreRejected) {
  const cv::Mat img = test::view_of(test::corner_texture(), {50, 50}, {0, 0});
  BriefExtractor ex;
  ex.set_image(img);
  // Corner pixels: clamped reads, deterministic.
  EXPECT_EQ(ex.compute({0, 0}), ex.compute({0, 0}));
  EXPECT_EQ(ex.compute({639, 479}), ex.compute({639.2f, 479.3f}));
  EXPECT_THROW(ex.compute({-1.0f, 10.0f}), InvalidArgument);
  EXPECT_THROW(ex.compute({10.0f, 480.0f}), InvalidArgument);
  BriefExtractor empty;
  EXPECT_THROW(empty.compute({10, 10}), InvalidArgument);
  EXPECT_THROW(empty.set_image(cv::Mat(10, 10, CV_8UC3)), InvalidArgument);
}

}  // namespace
}  // namespace encircle::feature_tracker
