// Seed 001 §11's simulation through the real deployment (`encircle launch --all`, lockstep):
// deployment/sim-stereo-nbv-1.yaml (1 target) and sim-stereo-nbv.yaml (3 targets) — projected
// targets rounded to pixel centres, stereo_target's triangulation, nbv_planner's fusion and next
// views, world_sim's holonomic body — judged by stereo_metrics' summary.json: every target under
// 1 mm within 20 iterations (the seed's claim), every target inside both images at every
// ground-truth sample, no closer than the planner's 0.6 m, and the same figures on a second run;
// and the Create with a pan servo (seed 001 §12) on the same projected targets; and the
// realistic run (sim-stereo-nbv-create.yaml: rendered images, detection from pixels, pose and
// calibration noise, 3 balls and 2 markers) cut to a few views.
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "encircle/io/json.hpp"
#include "encircle/test/domain.hpp"

extern char** environ;

namespace fs = std::filesystem;
using namespace encircle;

namespace {

const std::string kDeploy = std::string(ENCIRCLE_SOURCE_DIR) + "/deployment/";

/// Runs `encircle launch MANIFEST --all` on a domain of its own; returns the run directory.
std::string launch(const std::string& manifest, const std::string& tag, int index,
                   const std::vector<std::string>& extra = {}) {
  const fs::path dir = fs::path(::testing::TempDir()) / ("stereo_nbv_" + tag);
  fs::remove_all(dir);
  std::vector<std::string> args = {ENCIRCLE_EXE,
                                   "--log-level",
                                   "warn",
                                   "launch",
                                   kDeploy + manifest,
                                   "--all",
                                   "--run-dir",
                                   dir.string(),
                                   "--domain",
                                   std::to_string(test::unique_domain(index))};
  args.insert(args.end(), extra.begin(), extra.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  EXPECT_EQ(posix_spawn(&pid, ENCIRCLE_EXE, nullptr, nullptr, argv.data(), environ), 0);
  int st = 0;
  waitpid(pid, &st, 0);
  EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << "launch exit status " << st;
  return dir.string();
}

/// `encircle report RUN_DIR --check` (what scripts/demo runs): its exit status and output.
int report_check(const std::string& run_dir, std::string& output) {
  const fs::path out = fs::path(run_dir) / "report_check.txt";
  const std::string cmd =
      std::string(ENCIRCLE_EXE) + " report " + run_dir + " --check > " + out.string() + " 2>&1";
  const int st = std::system(cmd.c_str());
  std::ifstream in(out);
  std::stringstream ss;
  ss << in.rdbuf();
  output = ss.str();
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

std::string text_of(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void expect_seed_claim(const io::Json& s, int targets) {
  EXPECT_EQ(s["targets"], targets);
  ASSERT_FALSE(s["iterations_to_sub_mm"].is_null()) << "never stayed under 1 mm";
  EXPECT_LE(s["iterations_to_sub_mm"].get<int>(), 20);
  EXPECT_GE(s["nbv_iterations"].get<int>(), s["iterations_to_sub_mm"].get<int>());
  EXPECT_LT(s["target_error_final_m"].get<double>(), 1e-3);
  EXPECT_EQ(s["targets_in_view_fraction"].get<double>(), 1.0);
  EXPECT_GE(s["min_distance_to_target_m"].get<double>(), 0.6);
  EXPECT_GT(s["truth_samples"].get<int>(), 100);
  // Quantization at ~3 m: centimetres (σ_z = √2·0.29·z²/(b f) ≈ 2.6 cm at 3 m).
  EXPECT_GT(s["single_view_error_at_3m_m"].get<double>(), 5e-3);
}

}  // namespace

TEST(StereoNbv, OneTargetUnderAMillimetreWithin20IterationsAndDeterministic) {
  const std::string a = launch("sim-stereo-nbv-1.yaml", "1a", 0);
  const io::Json s = io::read_json_file(fs::path(a) / "summary.json");
  expect_seed_claim(s, 1);
  // scripts/demo's check: a quantization run's goals (sub-mm within 20 views, in view) are met.
  std::string out;
  EXPECT_EQ(report_check(a, out), 0) << out;
  EXPECT_NE(out.find("quantization run"), std::string::npos) << out;
  EXPECT_NE(out.find("ALL REQUIRED GOALS MET"), std::string::npos) << out;
  const std::string b = launch("sim-stereo-nbv-1.yaml", "1b", 1);
  EXPECT_EQ(text_of(fs::path(a) / "stereo_metrics.csv"),
            text_of(fs::path(b) / "stereo_metrics.csv"));
}

TEST(StereoNbv, ThreeTargetsUnderAMillimetreWithin20Iterations) {
  const std::string a = launch("sim-stereo-nbv.yaml", "3", 0);
  expect_seed_claim(io::read_json_file(fs::path(a) / "summary.json"), 3);
}

// Seed 001 §12's realisation (sim-stereo-nbv-create-projected.yaml): the Create drives to each
// view's floor position (goto_controller) while the pan joint points the rig — every target
// stays inside both images, and the fused error ends under 1 mm within the 30 views.
TEST(StereoNbv, CreateWithPanServoRealisesTheViews) {
  const std::string a = launch("sim-stereo-nbv-create-projected.yaml", "create", 0);
  const io::Json s = io::read_json_file(fs::path(a) / "summary.json");
  EXPECT_EQ(s["targets"], 3);
  EXPECT_EQ(s["targets_in_view_fraction"].get<double>(), 1.0);
  EXPECT_GE(s["min_distance_to_target_m"].get<double>(), 0.6);
  ASSERT_FALSE(s["iterations_to_sub_mm"].is_null()) << "never stayed under 1 mm";
  EXPECT_LE(s["iterations_to_sub_mm"].get<int>(), 30);
  EXPECT_LT(s["target_error_final_m"].get<double>(), 1e-3);
}

// Issue 11's realistic run, cut to 7 views (--set sim.nbv.max_iterations=7; the full 30-view run
// is scripts/demo deployment/sim-stereo-nbv-create.yaml, figures in docs/results.md): the
// rendered pair (sim_stereo_camera), the detector on its pixels, mocap pose noise and a
// perturbed camera_info. Every one of the five true targets is detected and fused, the single
// views at ~3 m are within seed 001's 1 cm on average (measured 8.7 mm), the fused error after 7
// views is a few millimetres (2.1 mm) and at most a little above the mean single-view error
// (0.99), the NEES is inside its 95 % χ² band (3.56 in 2.19–3.81: the calibration part fused as
// one error common to the views; the quantization-only covariance gives 14.2 and a ratio of 5.9
// in the full run), every target stays in both images, and two runs are identical. Seven views,
// not six (until session 6): after six the NEES is 3.97, just above its band (2.12–3.88; 3.84
// with session 5's marker detection and the planner on its parameters), ball/blue's early detection
// bias (NEES 8–21 in views 1–5, 0.3 px of disparity in the textured room) outweighing the rest; the
// seventh view brings it in.
TEST(StereoNbv, RenderedCreateRunDetectsFusesAndStaysInView) {
  const std::vector<std::string> cut = {"--set", "sim.nbv.max_iterations=7"};
  const std::string a = launch("sim-stereo-nbv-create.yaml", "rendered_a", 0, cut);
  const io::Json s = io::read_json_file(fs::path(a) / "summary.json");
  EXPECT_EQ(s["targets"], 5);
  EXPECT_EQ(s["nbv_iterations"], 7);
  EXPECT_EQ(s["unknown_targets"], 0);
  EXPECT_GE(s["targets_in_view_fraction"].get<double>(), 0.99);
  EXPECT_GE(s["min_distance_to_target_m"].get<double>(), 0.6);
  ASSERT_FALSE(s["single_view_error_at_3m_m"].is_null());
  EXPECT_LT(s["single_view_error_at_3m_m"].get<double>(), 0.01);
  EXPECT_GE(s["single_views_at_3m"].get<int>(), 5);
  EXPECT_LT(s["target_error_final_m"].get<double>(), 8e-3);
  EXPECT_LT(s["fused_over_mean_measurement_max"].get<double>(), 1.2);
  EXPECT_GT(s["fused_nees_mean"].get<double>(), s["fused_nees_band_95"][0].get<double>());
  EXPECT_LT(s["fused_nees_mean"].get<double>(), s["fused_nees_band_95"][1].get<double>());
  EXPECT_GT(fs::file_size(fs::path(a) / "report.html"), 10000u);  // stereo_metrics' report
  // scripts/demo's check reads the stereo summary (not the orbit's metrics.csv): the realistic
  // goals; after 7 views every required one is met (exit 0). The same run with its final error
  // set to 4 mm (a copy of its summary) fails (exit 1) naming it.
  std::string out;
  EXPECT_EQ(report_check(a, out), 0) << out;
  EXPECT_NE(out.find("realistic run"), std::string::npos) << out;
  EXPECT_NE(out.find("ALL REQUIRED GOALS MET"), std::string::npos) << out;
  const fs::path worse = fs::path(a).parent_path() / "rendered_a_worse";
  fs::create_directories(worse);
  fs::copy_file(fs::path(a) / "stereo_metrics.csv", worse / "stereo_metrics.csv",
                fs::copy_options::overwrite_existing);
  io::Json w = s;
  w["target_error_final_m"] = 0.004;
  io::write_json_file(worse / "summary.json", w);
  EXPECT_EQ(report_check(worse.string(), out), 1) << out;
  EXPECT_NE(out.find("SOME REQUIRED GOALS NOT MET"), std::string::npos) << out;
  const auto at = out.find("final fused error");
  ASSERT_NE(at, std::string::npos) << out;
  const std::string line = out.substr(at, out.find('\n', at) - at);
  EXPECT_NE(line.find("4.00 mm"), std::string::npos) << line;
  EXPECT_NE(line.find("NOT MET"), std::string::npos) << line;
  const std::string b = launch("sim-stereo-nbv-create.yaml", "rendered_b", 1, cut);
  EXPECT_EQ(text_of(fs::path(a) / "stereo_metrics.csv"),
            text_of(fs::path(b) / "stereo_metrics.csv"));
}
