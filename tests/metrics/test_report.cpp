// The HTML report of a synthetic run: self-contained, with every figure and the criteria table.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include "encircle/metrics/files.hpp"
#include "encircle/metrics/recorder.hpp"
#include "encircle/metrics/report.hpp"
#include "synthetic_run.hpp"

namespace encircle::metrics {
namespace {

std::size_t count_of(const std::string& text, const std::string& word) {
  std::size_t n = 0;
  for (auto p = text.find(word); p != std::string::npos; p = text.find(word, p + 1)) ++n;
  return n;
}

std::string make_run(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("encircle_report_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  MetricsOptions o;
  o.room = geometry::Room{};  // world_sim's default room
  o.neighbour_of = {{"r1", "r2"}, {"r2", "r1"}, {"r3", "r2"}};
  MetricsRecorder rec(o);
  for (const auto& s : testing::synthetic_run(testing::SyntheticRunOptions{}, o)) rec.add(s);
  rec.write(dir.string(), 3.2);
  return dir.string();
}

std::string read(const std::string& path) {
  std::ifstream f(path);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(Report, IsSelfContainedHtmlWithEveryFigure) {
  const std::string dir = make_run("contents");
  const std::string path = write_report(dir);
  EXPECT_EQ(path, dir + "/report.html");
  const std::string h = read(path);
  EXPECT_EQ(h.rfind("<!DOCTYPE html>", 0), 0u);
  // Nothing fetched: no scripts, no external stylesheets, images or fonts; the only URL is the
  // SVG namespace.
  EXPECT_EQ(h.find("<script"), std::string::npos);
  EXPECT_EQ(h.find("<link"), std::string::npos);
  EXPECT_EQ(h.find("<img"), std::string::npos);
  EXPECT_EQ(h.find("url(http"), std::string::npos);
  EXPECT_EQ(count_of(h, "http"), count_of(h, "http://www.w3.org/2000/svg"));
  // Fig. 6, cameras, distances, localisation, then yaw / ratio / neighbour per robot (3 robots).
  EXPECT_EQ(count_of(h, "<svg "), 4u + 3u * 3u);
  EXPECT_NE(h.find("Yaw error — r2"), std::string::npos);
  EXPECT_NE(h.find("Neighbour error — r3"), std::string::npos);
  EXPECT_NE(h.find(">FOV limit<"), std::string::npos);
  EXPECT_NE(h.find(">too close<"), std::string::npos);
  EXPECT_NE(h.find("desired orbit r = 1.92 m"), std::string::npos);
  // Criteria table: six rows with a verdict each.
  EXPECT_EQ(count_of(h, "<td class=\"pass\">") + count_of(h, "<td class=\"fail\">"), 6u);
}

TEST(Report, VerdictMatchesTheCriteria) {
  const std::string dir = make_run("verdict");
  const Summary s = read_summary_json(dir + "/summary.json");
  const bool pass = all_pass(evaluate_success(s));
  const std::string h = read(write_report(dir));
  EXPECT_NE(h.find(pass ? "class=\"verdict pass\"" : "class=\"verdict fail\""), std::string::npos);
}

TEST(Report, MalformedInputsNameTheFile) {
  const std::string dir = make_run("malformed");
  std::ofstream(dir + "/metrics.csv", std::ios::app) << "1,2,3\n";
  try {
    write_report(dir);
    FAIL() << "expected FormatError";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(dir + "/metrics.csv:302: expected"), std::string::npos)
        << e.what();
  }
}

TEST(Report, MissingRunDirectoryIsAFormatError) {
  EXPECT_THROW(write_report("/nonexistent/run"), FormatError);
}

}  // namespace
}  // namespace encircle::metrics
