// The stereo run metrics (issue 11's summary keys) on hand-made runs whose figures are worked out
// in the comments.
#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "encircle/core/check.hpp"
#include "encircle/io/json.hpp"
#include "encircle/stereo_metrics/stereo_metrics.hpp"

using namespace encircle;
using namespace encircle::stereo_metrics;

namespace {

/// A level rig at c looking along +x: x right = (0, −1, 0), y down = (0, 0, −1), z = (1, 0, 0).
Eigen::Isometry3d rig_at(const Eigen::Vector3d& c) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  T.translation() = c;
  return T;
}

const Eigen::Vector3d kA(3.0, 0.0, 0.5);
const Eigen::Vector3d kB(3.0, 0.5, 0.5);

StereoRunMetrics two_targets() {
  return StereoRunMetrics({{"a", kA}, {"b", kB}}, RigGeometry{});
}

}  // namespace

// Three iterations. Views (seq 1, 2, 3) of a: errors 10, 6, 2 mm; of b: 4, 4, 4 mm. Fused errors
// of a: 10, 3, 0.5 mm; of b: 4, 2, 0.8 mm. Worst per iteration: 10, 3, 0.8 mm → final 0.8 mm,
// under 1 mm from iteration 3. Ratios (iterations ≥ 2): a 3/8 = 0.375, 0.5/6 = 0.083; b 2/4 =
// 0.5, 0.8/4 = 0.2 → max 0.5. P = (1 mm)² I: NEES = (e/1 mm)², mean of 100, 9, 0.25, 16, 4, 0.64
// = 129.89/6 = 21.648. Rig 3 m from a, √(9 + 0.25) = 3.041 m from b: all six views count for
// the 3 m figure: (10 + 6 + 2 + 4·3)/6 = 5 mm.
TEST(StereoRunMetrics, HandWorkedRun) {
  StereoRunMetrics m = two_targets();
  const Eigen::Isometry3d T = rig_at({0.0, 0.0, 0.5});
  const double a_view[] = {10e-3, 6e-3, 2e-3}, a_fused[] = {10e-3, 3e-3, 0.5e-3};
  const double b_fused[] = {4e-3, 2e-3, 0.8e-3};
  const Eigen::Matrix3d P = 1e-6 * Eigen::Matrix3d::Identity();
  for (int i = 0; i < 3; ++i) {
    const auto seq = static_cast<std::uint32_t>(i + 1);
    m.add_measurement(seq, "a", kA + Eigen::Vector3d(0, 0, a_view[i]), T);
    m.add_measurement(seq, "b", kB + Eigen::Vector3d(0, 4e-3, 0), T);
    m.add_measurement(seq, "c", kB, T);  // no truth: ignored
    m.add_iteration(i + 1, seq,
                    {{"a", kA + Eigen::Vector3d(a_fused[i], 0, 0), P},
                     {"b", kB - Eigen::Vector3d(0, 0, b_fused[i]), P}});
  }
  const StereoSummary s = m.summary();
  EXPECT_EQ(s.nbv_iterations, 3);
  EXPECT_NEAR(*s.target_error_final_m, 0.8e-3, 1e-12);
  EXPECT_EQ(*s.iterations_to_sub_mm, 3);
  EXPECT_NEAR(*s.fused_over_mean_measurement_max, 0.5, 1e-9);
  EXPECT_NEAR(*s.fused_nees_mean, 129.89 / 6, 1e-6);
  EXPECT_EQ(s.fused_nees_samples, 6);
  EXPECT_NEAR(*s.single_view_error_at_3m_m, 5e-3, 1e-12);
  EXPECT_EQ(s.single_views_at_3m, 6);
  ASSERT_EQ(m.rows().size(), 6u);
  EXPECT_NEAR(m.rows()[2].mean_measurement_error_m, 8e-3, 1e-12);  // a at iteration 2
}

// A run that dips under 1 mm and comes back above it: iterations_to_sub_mm counts from the last
// time it went under; never under: null.
TEST(StereoRunMetrics, SubMillimetreMustLast) {
  StereoRunMetrics m({{"a", kA}}, RigGeometry{});
  const double fused[] = {5e-3, 0.5e-3, 2e-3, 0.9e-3, 0.7e-3};
  for (int i = 0; i < 5; ++i) {
    m.add_iteration(i + 1, 0,
                    {{"a", kA + Eigen::Vector3d(fused[i], 0, 0), Eigen::Matrix3d::Identity()}});
  }
  EXPECT_EQ(*m.summary().iterations_to_sub_mm, 4);
  StereoRunMetrics never({{"a", kA}}, RigGeometry{});
  never.add_iteration(1, 0, {{"a", kA + Eigen::Vector3d(2e-3, 0, 0), Eigen::Matrix3d::Identity()}});
  EXPECT_FALSE(never.summary().iterations_to_sub_mm);
  EXPECT_FALSE(never.summary().single_view_error_at_3m_m);
}

// A view at which a target's observation was refused (gated: the planner publishes only the
// fused ones) keeps that target's estimate in the worst error: a at 5 mm, b at 0.5 mm; at
// iteration 2 only b is fused (0.4 mm) — the worst is still a's 5 mm, not 0.4 mm; at iteration 3
// nothing is fused: still 5 mm, and the run is never under 1 mm. Three iterations count.
TEST(StereoRunMetrics, RefusedTargetsKeepTheirEstimateInTheWorstError) {
  StereoRunMetrics m = two_targets();
  const Eigen::Matrix3d P = 1e-6 * Eigen::Matrix3d::Identity();
  m.add_iteration(
      1, 0,
      {{"a", kA + Eigen::Vector3d(5e-3, 0, 0), P}, {"b", kB + Eigen::Vector3d(0, 0.5e-3, 0), P}});
  m.add_iteration(2, 0, {{"b", kB + Eigen::Vector3d(0, 0.4e-3, 0), P}});
  m.add_iteration(3, 0, {});
  const StereoSummary s = m.summary();
  EXPECT_EQ(s.nbv_iterations, 3);
  EXPECT_NEAR(*s.target_error_final_m, 5e-3, 1e-12);
  EXPECT_FALSE(s.iterations_to_sub_mm);
  // Nothing estimated yet: no error figure at all.
  StereoRunMetrics none = two_targets();
  none.add_iteration(1, 0, {});
  EXPECT_EQ(none.summary().nbv_iterations, 1);
  EXPECT_FALSE(none.summary().target_error_final_m);
}

// In view: from (0, 0, 0.5) looking along +x both targets are in both images (b: x = −0.5 m at
// 3 m: x_L = 700·(−0.4)/3 + 319.5 = 226.2 px), and from (1, 0, 0.5) too (b: x_R = 700·(−0.6)/2 +
// 319.5 = 109.5 px). Turned 90° (looking along +y) neither is. Min distance: a from (1, 0, 0.5),
// 2 m. Fraction 2 of 3 samples.
TEST(StereoRunMetrics, TargetsInViewAndDistance) {
  StereoRunMetrics m = two_targets();
  m.add_truth_pose(rig_at({0.0, 0.0, 0.5}));
  m.add_truth_pose(rig_at({1.0, 0.0, 0.5}));
  Eigen::Isometry3d turned = rig_at({0.0, 0.0, 0.5});
  turned.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()) * turned.linear();
  m.add_truth_pose(turned);
  const StereoSummary s = m.summary();
  EXPECT_EQ(s.truth_samples, 3);
  EXPECT_NEAR(*s.targets_in_view_fraction, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(*s.min_distance_to_target_m, 2.0, 1e-12);
}

TEST(StereoRunMetrics, Chi2BandAndBadInput) {
  const auto [lo, hi] = chi2_band_95(600);  // 3 ± 1.96·√(6/600) = 3 ± 0.196
  EXPECT_NEAR(lo, 2.804, 1e-9);
  EXPECT_NEAR(hi, 3.196, 1e-9);
  EXPECT_THROW(StereoRunMetrics({}, RigGeometry{}), InvalidArgument);
  EXPECT_THROW(StereoRunMetrics({{"a", Eigen::Vector3d(NAN, 0, 0)}}, RigGeometry{}),
               InvalidArgument);
  RigGeometry bad;
  bad.f_px = 0;
  EXPECT_THROW(StereoRunMetrics({{"a", kA}}, bad), InvalidArgument);
  // A NaN measurement or a NaN truth pose is ignored, not a NaN figure.
  StereoRunMetrics m = two_targets();
  m.add_measurement(1, "a", Eigen::Vector3d(NAN, 0, 0), rig_at({0, 0, 0.5}));
  Eigen::Isometry3d nan_pose = rig_at({0, 0, 0.5});
  nan_pose.translation().x() = NAN;
  m.add_truth_pose(nan_pose);
  EXPECT_EQ(m.summary().truth_samples, 0);
  EXPECT_EQ(m.summary().single_views_at_3m, 0);
}

// summary.json carries every key issue 11 names (null where unknown) and stereo_metrics.csv a row
// per target and iteration.
TEST(StereoRunMetrics, WritesTheFiles) {
  StereoRunMetrics m = two_targets();
  m.add_measurement(1, "a", kA, rig_at({0, 0, 0.5}));
  m.add_iteration(1, 1, {{"a", kA, Eigen::Matrix3d::Identity()}});
  const auto dir = std::filesystem::temp_directory_path() /
                   ("stereo_metrics_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  m.write(dir);
  const io::Json j = io::read_json_file(dir / "summary.json");
  for (const char* k :
       {"nbv_iterations", "target_error_final_m", "iterations_to_sub_mm",
        "fused_over_mean_measurement_max", "fused_nees_mean", "single_view_error_at_3m_m",
        "targets_in_view_fraction", "min_distance_to_target_m"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  EXPECT_EQ(j["nbv_iterations"], 1);
  EXPECT_TRUE(j["fused_over_mean_measurement_max"].is_null());  // one iteration only
  std::ifstream csv(dir / "stereo_metrics.csv");
  std::stringstream text;
  text << csv.rdbuf();
  EXPECT_EQ(text.str().substr(0, 10), "iteration,");
  EXPECT_NE(text.str().find("\n1,a,0,0,0,0,"), std::string::npos) << text.str();
  std::filesystem::remove_all(dir);
}

// The goals `encircle report --check` judges a stereo run by: a realistic run must meet the five
// of issue 11's realistic run (the hand-worked run below meets the single view, NEES-free ones
// and in view, misses the final error and NEES), a quantization run sub-mm within 20 views and in
// view; a goal not measured is not met. summary.json reads back to the same summary, and a file
// that is not a stereo summary or has a key of the wrong type is a named error.
TEST(StereoRunMetrics, GoalsPerGoalSetAndTheSummaryReadsBack) {
  StereoSummary s;
  s.nbv_iterations = 12;
  s.target_error_final_m = 2.0e-3;
  s.iterations_to_sub_mm = 9;
  s.fused_over_mean_measurement_max = 0.8;
  s.fused_nees_mean = 3.1;
  s.fused_nees_samples = 60;  // band 3 ± 1.96·√(6/60) = 2.38-3.62
  s.single_view_error_at_3m_m = 8e-3;
  s.single_views_at_3m = 40;
  s.targets_in_view_fraction = 1.0;
  s.min_distance_to_target_m = 1.2;
  EXPECT_TRUE(stereo_goals_pass(stereo_goals(s)));
  int required = 0;
  for (const auto& g : stereo_goals(s)) required += g.required ? 1 : 0;
  EXPECT_EQ(required, 5);
  StereoSummary far = s;
  far.target_error_final_m = 3.5e-3;
  EXPECT_FALSE(stereo_goals_pass(stereo_goals(far)));
  StereoSummary overconfident = s;
  overconfident.fused_nees_mean = 13.5;
  EXPECT_FALSE(stereo_goals_pass(stereo_goals(overconfident)));
  StereoSummary unmeasured = s;
  unmeasured.single_view_error_at_3m_m.reset();
  EXPECT_FALSE(stereo_goals_pass(stereo_goals(unmeasured)));
  // The quantization set: the final error and NEES do not count, sub-mm within 20 does.
  StereoSummary q = overconfident;
  q.goals = "quantization";
  q.target_error_final_m = 0.4e-3;
  EXPECT_TRUE(stereo_goals_pass(stereo_goals(q)));
  q.iterations_to_sub_mm = 25;
  EXPECT_FALSE(stereo_goals_pass(stereo_goals(q)));
  q.iterations_to_sub_mm.reset();
  EXPECT_FALSE(stereo_goals_pass(stereo_goals(q)));
  const std::string table = format_stereo_goals(stereo_goals(far), far.goals);
  EXPECT_NE(table.find("final fused error, worst target"), std::string::npos) << table;
  EXPECT_NE(table.find("NOT MET"), std::string::npos) << table;

  // Round trip through summary.json.
  StereoRunMetrics m = two_targets();
  m.set_goals("quantization");
  m.add_measurement(1, "a", kA + Eigen::Vector3d(0, 0, 2e-3), rig_at({0, 0, 0.5}));
  m.add_iteration(1, 1, {{"a", kA + Eigen::Vector3d(0.5e-3, 0, 0), Eigen::Matrix3d::Identity()}});
  const auto dir =
      std::filesystem::temp_directory_path() / ("stereo_goals_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  m.write(dir);
  const StereoSummary back = read_stereo_summary(dir / "summary.json");
  EXPECT_EQ(back.goals, "quantization");
  EXPECT_EQ(back.nbv_iterations, 1);
  EXPECT_NEAR(*back.target_error_final_m, 0.5e-3, 1e-12);
  EXPECT_EQ(*back.iterations_to_sub_mm, 1);
  EXPECT_FALSE(back.fused_over_mean_measurement_max);
  EXPECT_THROW(m.set_goals("orbit"), InvalidArgument);
  {
    std::ofstream(dir / "orbit.json") << R"({"duration_s": 3})";
    std::ofstream(dir / "typed.json") << R"({"nbv_iterations": 2, "fused_nees_mean": "3"})";
    std::ofstream(dir / "goalset.json") << R"({"nbv_iterations": 2, "goals": "all"})";
  }
  const auto error_of = [](const std::filesystem::path& p) {
    try {
      read_stereo_summary(p);
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of(dir / "orbit.json").find("not a stereo NBV summary"), std::string::npos);
  EXPECT_NE(error_of(dir / "typed.json").find("fused_nees_mean must be a number"),
            std::string::npos);
  EXPECT_NE(error_of(dir / "goalset.json").find("goals = \"all\""), std::string::npos);
  EXPECT_THROW(read_stereo_summary(dir / "missing.json"), std::exception);
  std::filesystem::remove_all(dir);
}

// The report: one page with the goals table (met / not met from the summary) and the four
// figures of issue 11 (error per view, fused vs single view with the ratio, the path with the
// final ellipses, error vs distance with the model), written next to summary.json.
TEST(StereoRunMetrics, ReportHasTheGoalsAndTheFigures) {
  StereoRunMetrics m = two_targets();
  const Eigen::Matrix3d P = 1e-6 * Eigen::Matrix3d::Identity();
  for (int i = 0; i < 3; ++i) {
    const auto seq = static_cast<std::uint32_t>(i + 1);
    const Eigen::Isometry3d T = rig_at({0.1 * i, 0.0, 0.5});
    m.add_truth_pose(T);
    m.add_measurement(seq, "a", kA + Eigen::Vector3d(0, 0, 4e-3), T);
    m.add_measurement(seq, "b", kB + Eigen::Vector3d(0, 4e-3, 0), T);
    m.add_iteration(i + 1, seq,
                    {{"a", kA + Eigen::Vector3d(2e-3 / (i + 1), 0, 0), P}, {"b", kB, P}});
  }
  ASSERT_EQ(m.rig_path().size(), 3u);
  ASSERT_EQ(m.single_views().size(), 6u);
  EXPECT_NEAR(m.single_views()[0].first, 3.0, 1e-12);
  EXPECT_NEAR(m.single_views()[0].second, 4e-3, 1e-12);
  ASSERT_EQ(m.final_fused().size(), 2u);
  const std::string h = render_stereo_report_html(m, "run<1>");
  EXPECT_NE(h.find("run&lt;1&gt;"), std::string::npos);  // escaped
  std::size_t svgs = 0;
  for (std::size_t at = h.find("<svg"); at != std::string::npos; at = h.find("<svg", at + 1)) {
    ++svgs;
  }
  EXPECT_EQ(svgs, 5u);  // error, fused vs single, ratio, path, distance
  for (const char* s : {"Goals (issue 11)", "seed 001 Fig. 12", "seed 001 Fig. 9", "Camera path",
                        "4.00 mm", "0.67 mm"}) {
    EXPECT_NE(h.find(s), std::string::npos) << s;
  }
  // Single view 4 mm < 10 mm: met; final 0.67 mm < 3 mm: met; ratio (iteration 2: a 1 / 4 mm):
  // 0.25 ≤ 1: met; in view (targets 3 m ahead): met; sub-mm from view 3 ≤ 20: met; NEES (a: 4,
  // 1, 0.44; b: 0, 0, 0) = 0.91 outside 3 ± 1.96·√(6/6): the one not met.
  const auto count = [&](const std::string& s) {
    std::size_t n = 0;
    for (std::size_t at = h.find(s); at != std::string::npos; at = h.find(s, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("class=\"fail\">not met"), 1u);
  EXPECT_EQ(count("class=\"pass\">met"), 5u);
  const auto dir =
      std::filesystem::temp_directory_path() / ("stereo_report_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  m.write(dir);
  EXPECT_TRUE(std::filesystem::file_size(dir / "report.html") > 1000);
  std::filesystem::remove_all(dir);
}
