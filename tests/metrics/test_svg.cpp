// The SVG plotting helper: ticks, decimation, rendering.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"
#include "encircle/metrics/svg.hpp"

namespace encircle::metrics::svg {
namespace {

std::size_t count_of(const std::string& text, const std::string& word) {
  std::size_t n = 0;
  for (auto p = text.find(word); p != std::string::npos; p = text.find(word, p + 1)) ++n;
  return n;
}

TEST(NiceTicks, RoundStepsCoverTheRange) {
  // [0, 10] in at most 6 ticks: raw step 2 → 0 2 4 6 8 10.
  EXPECT_EQ(nice_ticks(0.0, 10.0, 6), (std::vector<double>{0, 2, 4, 6, 8, 10}));
  // [−26.5, 26.5] in at most 5: raw 13.25 → step 20 → −20 0 20.
  EXPECT_EQ(nice_ticks(-26.5, 26.5, 5), (std::vector<double>{-20, 0, 20}));
  // [0.13, 0.61] in at most 6: raw 0.096 → step 0.1 → 0.2 ... 0.6.
  const auto t = nice_ticks(0.13, 0.61, 6);
  ASSERT_EQ(t.size(), 5u);
  EXPECT_NEAR(t.front(), 0.2, 1e-12);
  EXPECT_NEAR(t.back(), 0.6, 1e-12);
}

TEST(NiceTicks, DegenerateRangesGiveNoTicks) {
  EXPECT_TRUE(nice_ticks(1.0, 1.0, 5).empty());
  EXPECT_TRUE(nice_ticks(0.0, std::nan(""), 5).empty());
}

TEST(Decimate, KeepsExtremesAndEndsWithinTheBudget) {
  // 10000 noisy samples into 100 buckets: at most 4 per bucket, and the global min / max, the
  // first and the last sample survive.
  constexpr std::size_t kN = 10000, kBuckets = 100;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<double> x(kN), y(kN);
  for (std::size_t i = 0; i < kN; ++i)
    x[i] = 0.01 * i, y[i] = std::sin(0.001 * i) + 0.1 * noise(rng);
  const auto idx = decimate_indices(x, y, kBuckets);
  EXPECT_LE(idx.size(), 4 * kBuckets);
  EXPECT_TRUE(std::is_sorted(idx.begin(), idx.end()));
  const auto lo = static_cast<std::size_t>(std::min_element(y.begin(), y.end()) - y.begin());
  const auto hi = static_cast<std::size_t>(std::max_element(y.begin(), y.end()) - y.begin());
  EXPECT_NE(std::find(idx.begin(), idx.end(), lo), idx.end());
  EXPECT_NE(std::find(idx.begin(), idx.end(), hi), idx.end());
  EXPECT_EQ(idx.front(), 0u);
  EXPECT_EQ(idx.back(), kN - 1);
}

TEST(Decimate, ShortSeriesAreKeptAndNaNIsDropped) {
  const std::vector<double> x = {0, 1, 2, 3, 4}, y = {1, std::nan(""), 2, 3, 4};
  EXPECT_EQ(decimate_indices(x, y, 10), (std::vector<std::size_t>{0, 2, 3, 4}));
}

TEST(Plot, RendersTitleLabelsAndLegendEscaped) {
  Plot p("Yaw <r1> & co", "time (s)", "error (deg)");
  p.add({"ground truth", {0, 1, 2}, {0, 1, 0}, Style{}});
  p.hline(26.5, "FOV limit", Style{"#d62728"});
  const std::string s = p.render();
  EXPECT_EQ(s.rfind("<svg", 0), 0u);
  EXPECT_NE(s.find("Yaw &lt;r1&gt; &amp; co"), std::string::npos);
  EXPECT_NE(s.find(">time (s)<"), std::string::npos);
  EXPECT_NE(s.find(">error (deg)<"), std::string::npos);
  EXPECT_NE(s.find(">ground truth<"), std::string::npos);
  EXPECT_NE(s.find(">FOV limit<"), std::string::npos);
  EXPECT_EQ(s.find("<script"), std::string::npos);
}

TEST(Plot, NaNBreaksALineIntoTwo) {
  Plot p("t", "x", "y");
  p.add({"s", {0, 1, 2, 3, 4, 5}, {0, 1, std::nan(""), 1, 2, 3}, Style{}});
  EXPECT_EQ(count_of(p.render(), "<polyline"), 2u);
}

TEST(Plot, PathsAreDecimatedBySpacing) {
  // A circle of 20000 points, radius ~263 px (547 px plot height / 2.08 units): the polyline keeps
  // points >= 0.75 px apart, about 2π·263 / 0.75 ≈ 2200 of them (< 3000), but far more than 500.
  Plot p("path", "x", "y");
  p.size(640, 640).equal_aspect();
  std::vector<double> x, y;
  for (int i = 0; i < 20000; ++i)
    x.push_back(std::cos(i * 1e-4 * encircle::kPi)),
        y.push_back(std::sin(i * 1e-4 * encircle::kPi));
  p.add({"circle", x, y, Style{}});
  const std::string s = p.render();
  const auto a = s.find("<polyline points=\""), b = s.find('"', a + 18);
  const std::string pts = s.substr(a + 18, b - a - 18);
  const auto n = static_cast<std::size_t>(std::count(pts.begin(), pts.end(), ','));
  EXPECT_GT(n, 500u);
  EXPECT_LT(n, 3000u);
}

TEST(Plot, IsDeterministic) {
  Plot p("d", "x", "y");
  p.add({"a", {0, 1, 2}, {3, 1, 2}, Style{}})
      .vline(1.0, "surround", Style{})
      .band(-1, 1, "band", "#0f0", 0.2);
  EXPECT_EQ(p.render(), p.render());
}

TEST(Plot, MismatchedSeriesIsRejected) {
  Plot p("m", "x", "y");
  EXPECT_THROW(p.add({"bad", {0, 1}, {0}, Style{}}), InvalidArgument);
}

}  // namespace
}  // namespace encircle::metrics::svg
