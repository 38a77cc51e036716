// Renders the report of a synthetic run with headless chromium (scripts/check-report) and checks
// that the screenshot shows a page with plots. Skipped when chromium is not installed.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <sys/wait.h>
#include <unistd.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "encircle/metrics/recorder.hpp"
#include "encircle/metrics/report.hpp"
#include "synthetic_run.hpp"

namespace encircle::metrics {
namespace {

constexpr int kWindowWidthPx = 1400;  // scripts/check-report's default window
constexpr int kWindowHeightPx = 2400;
constexpr double kMinNonBackground = 0.03;  // fraction of pixels that differ from the page colour
constexpr int kMinCurvePixels = 200;        // pixels of the truth-green and estimate-blue curves

std::string chromium() {
  const char* env = std::getenv("CHROMIUM");
  return env ? env : "/usr/bin/chromium";
}

std::filesystem::path temp_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("encircle_render_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// Runs scripts/check-report; returns its exit status and output.
std::pair<int, std::string> check_report(const std::filesystem::path& html,
                                         const std::filesystem::path& png) {
  const auto log = png.string() + ".log";
  const std::string cmd = std::string("'") + ENCIRCLE_CHECK_REPORT + "' '" + html.string() + "' '" +
                          png.string() + "' > '" + log + "' 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream f(log);
  std::ostringstream ss;
  ss << f.rdbuf();
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, ss.str()};
}

int count_near(const cv::Mat& bgr, cv::Vec3b colour, int tol) {
  int n = 0;
  for (int y = 0; y < bgr.rows; ++y) {
    for (int x = 0; x < bgr.cols; ++x) {
      const cv::Vec3b p = bgr.at<cv::Vec3b>(y, x);
      if (std::abs(p[0] - colour[0]) <= tol && std::abs(p[1] - colour[1]) <= tol &&
          std::abs(p[2] - colour[2]) <= tol) {
        ++n;
      }
    }
  }
  return n;
}

TEST(ReportRender, ChromiumShowsAPageWithPlots) {
  if (::access(chromium().c_str(), X_OK) != 0) {
    GTEST_SKIP() << chromium() << " not installed (Debian package chromium): render check skipped";
  }
  const auto dir = temp_dir("plots");
  MetricsOptions o;
  o.room = geometry::Room{};  // world_sim's default room
  o.neighbour_of = {{"r1", "r2"}, {"r2", "r1"}, {"r3", "r2"}};
  MetricsRecorder rec(o);
  for (const auto& s : testing::synthetic_run(testing::SyntheticRunOptions{}, o)) rec.add(s);
  rec.write(dir.string(), 3.2);
  const auto html = write_report(dir.string());
  const auto png = dir / "report.png";
  const auto [rc, log] = check_report(html, png);
  ASSERT_EQ(rc, 0) << log;
  std::cout << "report screenshot: " << png.string() << "\n";

  const cv::Mat img = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty()) << png;
  EXPECT_EQ(img.cols, kWindowWidthPx);
  EXPECT_EQ(img.rows, kWindowHeightPx);
  // Page background #fafafa: enough pixels differ from it (text, plot frames, curves).
  const int background = count_near(img, cv::Vec3b(0xfa, 0xfa, 0xfa), 3);
  const double non_background = 1.0 - static_cast<double>(background) / (img.rows * img.cols);
  EXPECT_GT(non_background, kMinNonBackground);
  // Curves in seed 000's colours are drawn: ground truth green #2ca02c, estimate blue #1f77b4
  // (BGR).
  EXPECT_GT(count_near(img, cv::Vec3b(0x2c, 0xa0, 0x2c), 40), kMinCurvePixels);
  EXPECT_GT(count_near(img, cv::Vec3b(0xb4, 0x77, 0x1f), 40), kMinCurvePixels);
}

TEST(ReportRender, BlankPageFailsTheCheck) {
  if (::access(chromium().c_str(), X_OK) != 0) {
    GTEST_SKIP() << chromium() << " not installed (Debian package chromium): render check skipped";
  }
  const auto dir = temp_dir("blank");
  std::ofstream(dir / "blank.html")
      << "<!DOCTYPE html><html><body style=\"background:#fff\"></body></html>\n";
  const auto [rc, log] = check_report(dir / "blank.html", dir / "blank.png");
  EXPECT_EQ(rc, 1) << log;
  EXPECT_NE(log.find("looks blank"), std::string::npos) << log;
}

TEST(ReportRender, MissingReportIsAUsageError) {
  const auto dir = temp_dir("missing");
  const auto [rc, log] = check_report(dir / "nope.html", dir / "nope.png");
  // 2 either way: no such report, or no chromium.
  EXPECT_EQ(rc, 2) << log;
}

}  // namespace
}  // namespace encircle::metrics
