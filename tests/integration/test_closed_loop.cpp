// Closed-loop simulation tests (seed 000 §IV): the real deployment, a process per host, on the
// lockstep clock, judged by the metrics component's summary.json against the paper's success
// criteria; deterministic for a seed.
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <signal.h>

#include "encircle/core/angles.hpp"
#include "encircle/metrics/criteria.hpp"
#include "encircle/metrics/files.hpp"
#include "encircle/metrics/summary.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/test/dds_test.hpp"
#include "encircle/test/status.hpp"

extern char** environ;

namespace fs = std::filesystem;
using namespace encircle;

namespace {

const std::string kDeploy = std::string(ENCIRCLE_SOURCE_DIR) + "/deployment/";

/// The domain of the current test's next launch: every launch of a test gets one of its own.
int next_launch_domain() {
  static std::string test_name;
  static int launches = 0;
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string name = std::string(info->test_suite_name()) + "." + info->name();
  if (name != test_name) test_name = name, launches = 0;
  return test::unique_domain(launches++);
}

/// Runs `encircle launch MANIFEST --all` on a domain of its own; returns the run directory.
std::string launch(const std::string& manifest, const std::string& tag, const std::vector<std::string>& extra = {}) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path dir = fs::path(::testing::TempDir()) / (std::string(info->name()) + "_" + tag);
  fs::remove_all(dir);
  std::vector<std::string> args = {ENCIRCLE_EXE, "--log-level", "warn", "launch", manifest, "--all", "--run-dir",
                                   dir.string(), "--domain", std::to_string(next_launch_domain())};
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

/// Writes a copy of a manifest with text replacements (e.g. another target path).
std::string variant(const std::string& manifest, const std::vector<std::pair<std::string, std::string>>& subs,
                    const std::string& name) {
  std::ifstream in(kDeploy + manifest);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  for (const auto& [from, to] : subs) {
    const auto pos = text.find(from);
    EXPECT_NE(pos, std::string::npos) << from;
    if (pos != std::string::npos) text.replace(pos, from.size(), to);
  }
  const fs::path out = fs::path(::testing::TempDir()) / name;
  std::ofstream(out) << text;
  return out.string();
}

void expect_paper_criteria(const metrics::Summary& s) {
  const auto results = metrics::evaluate_success(s, metrics::SuccessCriteria{});
  for (const auto& r : results) EXPECT_TRUE(r.pass) << r.name << ": " << r.measured_text << " (" << r.rule << ")";
}

std::string strip_volatile(std::string json) {
  // realtime_factor depends on the machine; everything else must be identical for a seed.
  return std::regex_replace(json, std::regex("\"realtime_factor\": [^,\\n]*"), "\"realtime_factor\": X");
}

std::string read_file(const std::string& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

// SIGTERM to `launch --all` reaches every host: each deactivates its components first (the
// controllers publish a zero command, metrics writes its files) and exits 0.
TEST(LaunchAll, SigtermStopsEveryHostCleanly) {
  const auto m = variant("sim-two-robots.yaml", {{"rate: 0 ", "rate: 1 "}}, "realtime.yaml");
  const fs::path dir = fs::path(::testing::TempDir()) / "sigterm_run";
  fs::remove_all(dir);
  const int domain = test::unique_domain();
  dds::Participant observer(test::loopback(domain));
  test::StatusMonitor metrics_status(observer, "metrics");
  std::vector<std::string> args = {ENCIRCLE_EXE, "--log-level", "warn", "launch", m, "--all", "--run-dir", dir.string(),
                                   "--domain", std::to_string(domain)};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, ENCIRCLE_EXE, nullptr, nullptr, argv.data(), environ), 0);
  // Let the run get going in real time (rate 1): metrics has judged 2 s of it (ground truth at
  // 20 Hz: 40 samples); then terminate the launcher. The bound covers start-up and discovery of
  // four processes on a loaded machine.
  const bool going = metrics_status.wait_for_counter("samples", 40, std::chrono::seconds(60));
  kill(pid, SIGTERM);
  int st = 0;
  waitpid(pid, &st, 0);
  ASSERT_TRUE(going);
  ASSERT_TRUE(WIFEXITED(st)) << "launcher killed by a signal";
  EXPECT_EQ(WEXITSTATUS(st), 0);
  const std::string launch = read_file((dir / "launch.json").string());
  for (const char* h : {"\"sim\": 0", "\"base\": 0", "\"r1\": 0", "\"r2\": 0"}) {
    EXPECT_NE(launch.find(h), std::string::npos) << h << " in " << launch;
  }
  // launch.json's "cpu": each host process's CPU seconds and peak resident set (wait4's rusage).
  const auto j = nlohmann::json::parse(launch);
  for (const char* h : {"sim", "base", "r1", "r2"}) {
    ASSERT_TRUE(j.contains("cpu") && j["cpu"].contains(h)) << h << " in " << launch;
    const auto& c = j["cpu"][h];
    EXPECT_GT(c.at("user_s").get<double>() + c.at("system_s").get<double>(), 0.0) << h;
    EXPECT_GT(c.at("max_rss_kb").get<long>(), 1000) << h;  // a DDS participant alone is more
  }
  // metrics wrote its outputs on deactivation, and covered a few seconds of the run.
  const auto s = metrics::read_summary_json((dir / "summary.json").string());
  EXPECT_GT(s.duration_s, 1.0);
  EXPECT_LT(s.duration_s, 30.0);
}

TEST(ClosedLoop, TwoRobotsPaperRunMeetsTheSuccessCriteria) {
  const auto dir = launch(kDeploy + "sim-two-robots.yaml", "a");
  const auto s = metrics::read_summary_json(dir + "/summary.json");
  EXPECT_TRUE(s.target_path_completed);
  EXPECT_GE(s.frac_time_target_seen_by_2plus, 1.0);
  EXPECT_GE(s.min_robot_robot_distance_m, 0.5);
  EXPECT_GE(s.min_robot_target_distance_m, 0.5);
  EXPECT_LT(s.errors.ratio.mean, 0.05);
  expect_paper_criteria(s);
  EXPECT_TRUE(fs::exists(dir + "/report.html"));
  EXPECT_TRUE(fs::exists(dir + "/metrics.csv"));
}

TEST(ClosedLoop, SameSeedGivesTheSameSummary) {
  const auto a = launch(kDeploy + "sim-two-robots.yaml", "a");
  const auto b = launch(kDeploy + "sim-two-robots.yaml", "bb");
  EXPECT_EQ(strip_volatile(read_file(a + "/summary.json")), strip_volatile(read_file(b + "/summary.json")));
  EXPECT_EQ(read_file(a + "/metrics.csv"), read_file(b + "/metrics.csv"));
}

TEST(ClosedLoop, ThreeRobotsMeetTheSuccessCriteria) {
  const auto dir = launch(kDeploy + "sim-three-robots.yaml", "a");
  expect_paper_criteria(metrics::read_summary_json(dir + "/summary.json"));
}

// Dropout (issue 13), deterministic in lockstep: r3's host leaves at 40 s and its base stops where
// it is. Before the re-pairing, r1 and r2 kept pairing with the parked r3 and drove into it
// (0.06 m). Now, read from their own rt/<r>/orbit/state: within 0.9 s both have dropped r3 from
// the team, neither pairs with it again, and r2 is paired with r1; the metrics mark the dropout
// (r3, host r3, 40 s) and no robot comes within 0.5 m of another, r3's parked base included.
TEST(ClosedLoop, ThreeRobotsRePairAndKeepOffARobotThatDropsOut) {
  const fs::path dir = fs::path(::testing::TempDir()) / "dropout_run";
  fs::remove_all(dir);
  const int domain = test::unique_domain();
  dds::Participant observer(test::loopback(domain));
  dds::QosProfile q;
  q.reliability = dds::Reliability::kReliable;
  q.history = dds::HistoryKind::kKeepAll;
  dds::Reader<msg::OrbitState> r1_state(observer, "rt/r1/orbit/state", q);
  dds::Reader<msg::OrbitState> r2_state(observer, "rt/r2/orbit/state", q);
  std::vector<std::string> args = {ENCIRCLE_EXE, "--log-level", "warn", "launch",
                                   kDeploy + "sim-three-robots-dropout.yaml", "--all", "--run-dir", dir.string(),
                                   "--domain", std::to_string(domain)};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, ENCIRCLE_EXE, nullptr, nullptr, argv.data(), environ), 0);
  struct Said {
    double t;
    std::string neighbour;
    std::vector<std::string> dropped;
    double v_mps;
  };
  std::map<std::string, std::vector<Said>> said;
  auto drain = [&](dds::Reader<msg::OrbitState>& rd, const std::string& robot) {
    for (bool more = true; more;) {
      const auto taken = rd.take();
      more = taken.raw_count() == static_cast<std::int32_t>(dds::LoanedSamples<msg::OrbitState>::kMax);
      for (const auto& smp : taken) {
        if (dds::view(smp.data.reason) == "deactivated") continue;  // the run's end, not a step
        Said x{dds::from_msg_time(smp.data.header.stamp).seconds(), std::string(dds::view(smp.data.neighbour)), {},
               smp.data.v_mps};
        for (const char* d : dds::as_span(smp.data.dropped)) x.dropped.emplace_back(dds::view(d));
        said[robot].push_back(std::move(x));
      }
    }
  };
  int st = 0;
  while (waitpid(pid, &st, WNOHANG) == 0) {
    r1_state.wait_for_data(std::chrono::milliseconds(50));
    drain(r1_state, "r1");
    drain(r2_state, "r2");
  }
  drain(r1_state, "r1");
  drain(r2_state, "r2");
  ASSERT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << "launch exit status " << st;

  for (const std::string robot : {"r1", "r2"}) {
    const auto& v = said[robot];
    ASSERT_GT(v.size(), 2000u) << robot;  // 20 Hz over the 135 s run
    int before = 0, after = 0;
    for (const auto& x : v) {
      const bool r3_dropped = std::find(x.dropped.begin(), x.dropped.end(), "r3") != x.dropped.end();
      if (x.t < 40.0) {
        EXPECT_FALSE(r3_dropped) << robot << " at " << x.t;
        ++before;
      } else if (x.t > 40.9) {  // neighbour_timeout_s 0.8 s and a control step: 40.85 s
        EXPECT_TRUE(r3_dropped) << robot << " at " << x.t;
        EXPECT_NE(x.neighbour, "r3") << robot << " at " << x.t;
        if (robot == "r2") {
          EXPECT_EQ(x.neighbour, "r1") << "at " << x.t;
        }
        ++after;
      }
    }
    EXPECT_GT(before, 700) << robot;
    EXPECT_GT(after, 1800) << robot;
  }
  // r2, blocked 0.6 m behind the parked r3, backs up (orbit_controller backup_speed_mps), and r1
  // behind it with it; neither drove backwards before the dropout.
  for (const std::string robot : {"r1", "r2"}) {
    double min_v_before = 0.0, min_v_after = 0.0;
    for (const auto& x : said[robot]) {
      double& min_v = x.t < 40.0 ? min_v_before : min_v_after;
      min_v = std::min(min_v, x.v_mps);
    }
    EXPECT_GE(min_v_before, 0.0) << robot;
    EXPECT_LT(min_v_after, -0.1) << robot;
  }

  const auto s = metrics::read_summary_json((dir / "summary.json").string());
  ASSERT_EQ(s.dropouts.size(), 1u);
  EXPECT_EQ(s.dropouts[0].robot, "r3");
  EXPECT_EQ(s.dropouts[0].host, "r3");
  EXPECT_NEAR(s.dropouts[0].time_s, 40.0, 0.06);
  // Detected when the controllers drop it (their neighbour_timeout_s, 0.8 s): 40.85 s.
  EXPECT_NEAR(s.dropouts[0].detected_s, 40.85, 0.03);
  EXPECT_TRUE(std::isnan(s.dropouts[0].rejoined_s));
  ASSERT_TRUE(s.team);
  EXPECT_GE(s.min_robot_robot_distance_m, 0.5);  // whole team: r3's parked base included
  EXPECT_GE(s.min_robot_target_distance_m, 0.5);
  EXPECT_TRUE(s.target_path_completed);
  // The remaining team (r1 + r2 from 40 s on), as the criteria judge it: the target seen by both
  // cameras throughout, no collision, the spacing within the criterion's 10°, and the mean ratio
  // error within the criterion's 0.05 (docs/results.md, "Pace while passing": 0.043; 0.062 before
  // the pass speed, 0.143 before backing up).
  const metrics::Summary& team = *s.team;
  EXPECT_GE(team.frac_time_target_seen_by_2plus, 1.0);
  EXPECT_GE(team.min_robot_robot_distance_m, 0.5);
  EXPECT_GE(team.min_robot_target_distance_m, 0.5);
  EXPECT_TRUE(team.target_path_completed);
  EXPECT_LE(team.errors.neighbour_rad.max, deg_to_rad(10.0));
  EXPECT_LT(team.errors.ratio.mean, 0.05);
}

/// What each robot's orbit controller said on rt/<r>/orbit/state while a launch ran.
struct Said {
  double t;
  std::string mode_reason;
  std::string neighbour;
  std::vector<std::string> dropped;
  double v_mps = 0;  ///< the command sent
  bool has(const std::string& r) const { return std::find(dropped.begin(), dropped.end(), r) != dropped.end(); }
};

/// Runs `encircle launch MANIFEST --all ARGS` and collects r1-r3's orbit states meanwhile.
struct ObservedLaunch {
  int status = -1;
  std::map<std::string, std::vector<Said>> said;
};
ObservedLaunch launch_observing(const std::string& manifest, const fs::path& dir, const std::vector<std::string>& extra,
                                const std::vector<std::string>& robots) {
  fs::remove_all(dir);
  const int domain = test::unique_domain();
  dds::Participant observer(test::loopback(domain));
  dds::QosProfile q;  // best effort: on the wall clock `state` topics are (lockstep makes them reliable)
  q.reliability = dds::Reliability::kBestEffort;
  q.history = dds::HistoryKind::kKeepAll;
  std::map<std::string, std::unique_ptr<dds::Reader<msg::OrbitState>>> readers;
  for (const auto& r : robots)
    readers[r] = std::make_unique<dds::Reader<msg::OrbitState>>(observer, "rt/" + r + "/orbit/state", q);
  std::vector<std::string> args = {ENCIRCLE_EXE, "--log-level", "info",        "launch", manifest, "--all",
                                   "--run-dir",  dir.string(),  "--domain", std::to_string(domain)};
  args.insert(args.end(), extra.begin(), extra.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  ObservedLaunch out;
  pid_t pid = 0;
  if (posix_spawn(&pid, ENCIRCLE_EXE, nullptr, nullptr, argv.data(), environ) != 0) return out;
  auto drain = [&] {
    for (auto& [robot, rd] : readers) {
      for (bool more = true; more;) {
        const auto taken = rd->take();
        more = taken.raw_count() == static_cast<std::int32_t>(dds::LoanedSamples<msg::OrbitState>::kMax);
        for (const auto& smp : taken) {
          Said x{dds::from_msg_time(smp.data.header.stamp).seconds(), std::string(dds::view(smp.data.reason)),
                 std::string(dds::view(smp.data.neighbour)), {}};
          for (const char* d : dds::as_span(smp.data.dropped)) x.dropped.emplace_back(dds::view(d));
          x.v_mps = smp.data.v_mps;
          out.said[robot].push_back(std::move(x));
        }
      }
    }
  };
  int st = 0;
  while (waitpid(pid, &st, WNOHANG) == 0) {
    readers.begin()->second->wait_for_data(std::chrono::milliseconds(50));
    drain();
  }
  drain();
  out.status = st;
  return out;
}

/// launch.json's process_faults event `what` ("killed", "restarted") of `host`: its Unix time.
double process_event_time(const std::string& launch_json, const std::string& host, const std::string& what) {
  const std::regex re("\"host\": \"" + host + "\",\\s*\"event\": \"" + what +
                      "\",\\s*\"pid\": \\d+,\\s*\"t_s\": [-0-9.e+]+,\\s*\"unix_time_s\": ([-0-9.e+]+)");
  std::smatch m;
  if (!std::regex_search(launch_json, m, re)) return std::nan("");
  return std::stod(m[1].str());
}

/// sim-three-robots.yaml on the wall clock (the reference source, loopback).
std::string wall_clock_three_robots() {
  std::string text = read_file(kDeploy + "sim-three-robots.yaml");
  const auto a = text.find("clock:\n"), b = text.find("hosts:\n");
  EXPECT_TRUE(a != std::string::npos && b != std::string::npos && a < b);
  text.replace(a, b - a, "clock:\n  mode: wall\n");
  const fs::path out = fs::path(::testing::TempDir()) / "sim-three-robots-wall.yaml";
  std::ofstream(out) << text;
  return out.string();
}

/// metrics.csv as numbers: the header's column names and one row per sample.
struct Csv {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  std::size_t col(const std::string& name) const {
    const auto it = std::find(columns.begin(), columns.end(), name);
    if (it == columns.end()) throw std::runtime_error("metrics.csv has no column " + name);
    return static_cast<std::size_t>(it - columns.begin());
  }
};
Csv read_csv(const std::string& path) {
  std::ifstream in(path);
  Csv out;
  std::string line;
  auto split = [](const std::string& l) {
    std::vector<std::string> v;
    std::stringstream ss(l);
    std::string c;
    while (std::getline(ss, c, ',')) v.push_back(c);
    return v;
  };
  if (!std::getline(in, line)) throw std::runtime_error("no header in " + path);
  out.columns = split(line);
  while (std::getline(in, line)) {
    std::vector<double> row;
    for (const auto& c : split(line)) row.push_back(c.empty() ? std::nan("") : std::atof(c.c_str()));
    row.resize(out.columns.size(), std::nan(""));
    out.rows.push_back(std::move(row));
  }
  return out;
}

// The base station down for 20 s with the target out of view when it comes back (issue 13,
// "restarted: they resume"), on the wall clock over loopback: the two-robot orbit with the robots
// starting west of the target (world_sim initial_poses), so that at the kill (about 12 s of
// simulated time) both stand south of it while it drives on east along the rectangle's long
// side, past their cameras and 1.9-2.7 m from them (it never comes near the parked robots, whose
// cameras it then fills: the old 10 s test flaked there). metrics runs on the sim host, so
// metrics.csv covers the whole run. Measured (load 7): at the restart no camera sees the target
// (yaw errors 32-38 deg, half the field of view is 26.5), and with search_timeout_s=0 neither robot
// moved again (target_never_seen to the end). With the search, a robot that had tracked the target
// and hears the new estimator's fresh NEVER_SEEN turns in place toward its last tracked position
// moved on at its estimated velocity, then sweeps (RECOVERING, target_search), until the cameras
// see it; then it orbits again. Asserted: what the search guarantees (only after the restart, never
// a drive: v = 0 and the base does not move while searching) and that it finds the target.
TEST(BaseOutage, TheTargetOutOfViewAfterTheRestartTheRobotsSearchInPlaceAndResume) {
  const fs::path faults = fs::path(::testing::TempDir()) / "kill_base_20s.yaml";
  std::ofstream(faults) << "hosts:\n  base: {kill_at: 14s, restart_after: 20s}\n";
  const fs::path dir = fs::path(::testing::TempDir()) / "base_outage_run";
  std::string text = read_file(kDeploy + "sim-two-robots.yaml");
  const auto a = text.find("clock:\n"), b = text.find("hosts:\n");
  ASSERT_TRUE(a != std::string::npos && b != std::string::npos && a < b);
  text.replace(a, b - a, "clock:\n  mode: wall\n");
  const auto m0 = text.find("      - type: metrics\n"), m1 = text.find("  r1:\n"), seed = text.find("          seed: 1\n");
  ASSERT_TRUE(m0 != std::string::npos && m1 != std::string::npos && m0 < m1 && seed < m0);
  const std::string metrics_block = text.substr(m0, m1 - m0);
  text.erase(m0, m1 - m0);
  text.insert(text.find("  base:\n"), metrics_block);
  // d̂_T = 1.92 m at bearings 165° and 195° from the target's start, cameras (90° left) on it.
  text.insert(seed + std::string("          seed: 1\n").size(),
              "          initial_poses: [[-1.855, 0.497, -105], [-1.855, -0.497, -75]]\n");
  const fs::path manifest = fs::path(::testing::TempDir()) / "sim-two-robots-wall-base-outage.yaml";
  std::ofstream(manifest) << text;
  const auto run = launch_observing(manifest.string(), dir, {"--faults", faults.string(), "--duration", "50"},
                                    {"r1", "r2"});
  ASSERT_TRUE(WIFEXITED(run.status) && WEXITSTATUS(run.status) == 0) << "launch exit status " << run.status;
  const std::string launch_json = read_file((dir / "launch.json").string());
  const double killed = process_event_time(launch_json, "base", "killed");
  const double restarted = process_event_time(launch_json, "base", "restarted");
  ASSERT_FALSE(std::isnan(killed)) << launch_json;
  ASSERT_FALSE(std::isnan(restarted)) << launch_json;
  EXPECT_NEAR(restarted - killed, 20.0, 0.5);

  // The ground truth (metrics on the sim host; wall clock: time_s is Unix time).
  const Csv csv = read_csv((dir / "metrics.csv").string());
  const std::size_t t_c = csv.col("time_s"), seeing_c = csv.col("cameras_seeing_target");
  ASSERT_GT(csv.rows.size(), 500u);
  ASSERT_GT(csv.rows.back()[t_c], restarted + 10.0) << "metrics ended too soon after the restart";
  // The scenario: when the base comes back, fewer than two cameras see the target, so the new
  // estimator cannot acquire it (it needs two views) unless the robots look for it.
  const auto at_restart = std::find_if(csv.rows.begin(), csv.rows.end(),
                                       [&](const std::vector<double>& r) { return r[t_c] >= restarted; });
  ASSERT_NE(at_restart, csv.rows.end());
  ASSERT_LT((*at_restart)[seeing_c], 2.0) << "the target is still in view at the restart: the scenario needs a search";

  for (const std::string robot : {"r1", "r2"}) {
    const auto& v = run.said.at(robot);
    ASSERT_GT(v.size(), 500u) << robot;
    int orbiting_before = 0, before = 0, searching = 0;
    double first_search = 0, resumed = 0;
    for (const auto& x : v) {
      if (x.t > killed - 3.0 && x.t < killed) {
        ++before;
        if (x.mode_reason == "orbiting") ++orbiting_before;
      }
      // Down: stopped on the stale estimate, never searching (nothing says where to look yet).
      if (x.t > killed + 1.0 && x.t < restarted) {
        EXPECT_EQ(x.mode_reason, "target_stale") << robot << " at " << x.t - killed << " s from the kill";
        EXPECT_EQ(x.v_mps, 0.0) << robot << " at " << x.t - killed << " s from the kill";
      }
      if (x.mode_reason == "target_search") {
        EXPECT_GT(x.t, restarted) << robot << " searched before the base came back";
        EXPECT_EQ(x.v_mps, 0.0) << robot << " drove while searching, at " << x.t - restarted << " s after the restart";
        if (resumed > 0) ADD_FAILURE() << robot << " searched again at " << x.t - restarted << " s after the restart";
        ++searching;
        if (first_search == 0) first_search = x.t;
      }
      if (x.t > restarted && x.mode_reason == "orbiting" && resumed == 0) resumed = x.t;
    }
    EXPECT_GT(orbiting_before, before * 9 / 10) << robot << ": " << orbiting_before << " of " << before;
    ASSERT_GT(searching, 0) << robot << " never searched after the restart";
    ASSERT_GT(resumed, 0) << robot << " never orbited again after the restart (" << searching << " search steps)";
    std::cout << robot << ": " << searching << " search steps from " << first_search - restarted
              << " s after the restart, orbiting again " << resumed - restarted << " s after the restart\n";
    // A new process, discovery, the search (bounded by search_timeout_s, 30 s after the target was
    // last tracked: about 10 s after this restart), acquisition.
    EXPECT_LT(resumed - restarted, 10.0) << robot;
    // The search turns in place: the robot's true base position stays put from the restart until it
    // orbits again.
    const std::size_t x_c = csv.col("x_m_" + robot), y_c = csv.col("y_m_" + robot);
    std::optional<std::pair<double, double>> from;
    double moved_m = 0;
    for (const auto& r : csv.rows) {
      if (r[t_c] < restarted || r[t_c] > resumed - 0.1) continue;
      if (!from) from = {r[x_c], r[y_c]};
      moved_m = std::max(moved_m, std::hypot(r[x_c] - from->first, r[y_c] - from->second));
    }
    ASSERT_TRUE(from) << robot;
    EXPECT_LT(moved_m, 0.005) << robot << " moved while searching";
    // From then on it keeps orbiting (the target in view, tracked).
    int late = 0, orbiting_late = 0;
    for (const auto& x : v) {
      if (x.t < resumed + 3.0) continue;
      ++late;
      if (x.mode_reason == "orbiting") ++orbiting_late;
    }
    EXPECT_GT(late, 40) << robot;
    EXPECT_GT(orbiting_late, late * 9 / 10) << robot << ": " << orbiting_late << " of " << late;
  }
  const auto s = metrics::read_summary_json((dir / "summary.json").string());
  EXPECT_GE(s.min_robot_robot_distance_m, 0.5);
  EXPECT_GE(s.min_robot_target_distance_m, 0.5);
}

// Kill and rejoin (issue 13), on the wall clock with the reference source, over loopback: the
// fault plan SIGKILLs r3's host (its orbit controller) at 12 s and starts it again 6 s later;
// the launcher does not end the run for it. r1 and r2 notice from r3's silence on
// rt/r3/orbit/state (neighbour_timeout_s 0.8 s) and stop pairing with it; the restarted r3 is heard
// again, is back in their team and orbits again with a neighbour; metrics marks the dropout (the
// same 0.8 s timeout) and the rejoin. Detection bounds: the 0.8 s timeout + one 50 ms step + 0.15 s of
// slack for a loaded machine — within a second of r3's last state, as issue 13 asks.
TEST(KillAndRejoin, AKilledRobotHostIsDroppedAndRejoinsWhenRestarted) {
  const fs::path faults = fs::path(::testing::TempDir()) / "kill_r3.yaml";
  std::ofstream(faults) << "hosts:\n  r3: {kill_at: 12s, restart_after: 6s}\n";
  const fs::path dir = fs::path(::testing::TempDir()) / "kill_rejoin_run";
  const auto run = launch_observing(wall_clock_three_robots(), dir,
                                    {"--faults", faults.string(), "--duration", "32"}, {"r1", "r2", "r3"});
  ASSERT_TRUE(WIFEXITED(run.status) && WEXITSTATUS(run.status) == 0) << "launch exit status " << run.status;
  const std::string launch_json = read_file((dir / "launch.json").string());
  const double killed = process_event_time(launch_json, "r3", "killed");
  const double restarted = process_event_time(launch_json, "r3", "restarted");
  ASSERT_FALSE(std::isnan(killed)) << launch_json;
  ASSERT_FALSE(std::isnan(restarted)) << launch_json;
  EXPECT_NEAR(restarted - killed, 6.0, 0.5);
  EXPECT_NE(launch_json.find("\"r3\": 0"), std::string::npos) << launch_json;  // the restarted one ended cleanly

  // r3's last state before the kill, and its first from the new process.
  const auto& r3 = run.said.at("r3");
  double r3_last = 0, r3_back = 0;
  for (const auto& x : r3) {
    if (x.t <= killed + 0.1) r3_last = std::max(r3_last, x.t);
    if (x.t > killed + 1.0 && r3_back == 0) r3_back = x.t;
  }
  ASSERT_GT(r3_last, 0);
  ASSERT_GT(r3_back, restarted - 0.1);
  EXPECT_LT(r3_back, restarted + 3.0);  // a new process: DDS discovery and activation

  for (const std::string robot : {"r1", "r2"}) {
    const auto& v = run.said.at(robot);
    ASSERT_GT(v.size(), 300u) << robot;
    double first_dropped = 0, rejoined = 0;
    for (const auto& x : v) {
      if (x.t < killed - 0.1) {
        EXPECT_FALSE(x.has("r3")) << robot << " at " << x.t - killed << " s from the kill";
      }
      if (x.t > killed && x.has("r3") && first_dropped == 0) first_dropped = x.t;
      // Between the detection and the restart: r3 out of the team and nobody's neighbour.
      if (x.t > r3_last + 1.3 && x.t < restarted) {
        EXPECT_TRUE(x.has("r3")) << robot << " at " << x.t - killed << " s from the kill";
        EXPECT_NE(x.neighbour, "r3") << robot << " at " << x.t - killed << " s from the kill";
      }
      if (x.t > restarted && !x.has("r3") && rejoined == 0) rejoined = x.t;
    }
    ASSERT_GT(first_dropped, 0) << robot << " never dropped r3";
    EXPECT_GT(first_dropped - r3_last, 0.8) << robot;  // not before the timeout
    EXPECT_LT(first_dropped - r3_last, 1.0) << robot;  // the timeout, a step and slack: within a second
    ASSERT_GT(rejoined, 0) << robot << " never took r3 back";
    std::cout << robot << ": dropped r3 " << first_dropped - r3_last << " s after its last state, took it back "
              << rejoined - r3_back << " s after its first state from the new process (" << r3_back - restarted
              << " s after the restart)\n";
    EXPECT_LT(rejoined - r3_back, 8.0) << robot;
    // From then on r3 stays in the team.
    for (const auto& x : v) {
      if (x.t > rejoined + 1.0) {
        EXPECT_FALSE(x.has("r3")) << robot << " at " << x.t - restarted << " s after the restart";
      }
    }
  }
  // The restarted r3 orbits again with a neighbour (it takes a slot in the team).
  int orbiting_late = 0, late = 0;
  for (const auto& x : r3) {
    if (x.t < restarted + 8.0) continue;
    ++late;
    if (x.mode_reason == "orbiting" && (x.neighbour == "r1" || x.neighbour == "r2")) ++orbiting_late;
  }
  EXPECT_GT(late, 40);
  EXPECT_GT(orbiting_late, late * 9 / 10) << orbiting_late << " of " << late;

  const auto s = metrics::read_summary_json((dir / "summary.json").string());
  ASSERT_EQ(s.dropouts.size(), 1u);
  EXPECT_EQ(s.dropouts[0].robot, "r3");
  EXPECT_EQ(s.dropouts[0].host, "r3");
  EXPECT_NEAR(s.dropouts[0].time_s, r3_last, 0.1);
  // The metrics' dropout_timeout_s is the controllers' neighbour_timeout_s (0.8 s), checked at
  // each 20 Hz ground-truth sample, with slack for a loaded machine.
  EXPECT_GT(s.dropouts[0].detected_s - s.dropouts[0].time_s, 0.8);
  EXPECT_LT(s.dropouts[0].detected_s - s.dropouts[0].time_s, 1.1);
  EXPECT_EQ(s.dropout_timeout_s, 0.8);
  EXPECT_NEAR(s.dropouts[0].rejoined_s, r3_back, 0.2);
  EXPECT_GE(s.min_robot_robot_distance_m, 0.5);
}

TEST(ClosedLoop, FigureEightPathMeetsTheSuccessCriteria) {
  const auto m = variant("sim-two-robots.yaml", {{"target_path: rectangle", "target_path: figure_eight"}}, "fig8.yaml");
  const auto dir = launch(m, "a");
  expect_paper_criteria(metrics::read_summary_json(dir + "/summary.json"));
}

// Without poses (no reference source, nothing else publishing them) every controller must keep
// its robot still: the robots end where they started.
TEST(ClosedLoop, WithoutPosesTheRobotsNeverMove) {
  const auto m = variant("sim-two-robots.yaml", {{"seed: 1", "seed: 1\n          reference: false"}}, "nopose.yaml");
  const auto dir = launch(m, "a", {"--duration", "20"});
  std::ifstream csv(dir + "/metrics.csv");
  std::string header, first, line, last;
  std::getline(csv, header);
  std::getline(csv, first);
  while (std::getline(csv, line)) last = line;
  ASSERT_FALSE(last.empty());
  // Columns of the robots' true base positions (x_m_<r>, y_m_<r>): the first row equals the last.
  std::vector<std::string> cols, a, b;
  auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string c;
    while (std::getline(ss, c, ',')) out.push_back(c);
    return out;
  };
  cols = split(header);
  a = split(first);
  b = split(last);
  int checked = 0;
  for (std::size_t i = 0; i < cols.size(); ++i) {
    if (cols[i].rfind("x_m_", 0) == 0 || cols[i].rfind("y_m_", 0) == 0) {
      EXPECT_EQ(a[i], b[i]) << cols[i];
      ++checked;
    }
  }
  EXPECT_GE(checked, 4);
}

// The start-up race (issue 15), made deterministic: the target waits until 15 s, the AR tags are
// removed at 8 s while the cameras stand. The tags' tracks then give a batch of false dynamic
// points at the tags, about 1 m from the parked target. Measured with the point-count rule alone
// (main at a3cf9bd): the estimator acquired them at 8.09 s, 1.09 m from the target, and the
// robots drove off at 8.35 s before the target had moved (this test fails there: acquired before
// the target moved, 1.09 m away). With acquisition waiting for a
// separated, consistently moving cluster (target_estimator acquire_window_s, as shipped) the robots
// must stand until the target moves and has been acquired where it is, then surround it.
TEST(ClosedLoopOnSlam, RobotsWaitForTheMovingTargetNotFalsePointsAtStartUp) {
  const auto m = variant("sim-two-robots-coslam.yaml",
                         {{"target_start_delay_s: 5 ", "target_start_delay_s: 15 "}}, "late_target.yaml");
  const auto dir = launch(m, "late", {"--duration", "26"});
  std::ifstream csv(dir + "/metrics.csv");
  std::string line;
  ASSERT_TRUE(std::getline(csv, line)) << "no metrics.csv in " << dir;
  auto split = [](const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string c;
    while (std::getline(ss, c, ',')) out.push_back(c);
    return out;
  };
  const auto cols = split(line);
  auto col = [&](const std::string& name) {
    const auto it = std::find(cols.begin(), cols.end(), name);
    EXPECT_NE(it, cols.end()) << name;
    return static_cast<std::size_t>(it - cols.begin());
  };
  const std::size_t t_c = col("time_s"), tx = col("target_x_m"), ty = col("target_y_m"),
                    state_c = col("est_target_state"), err_c = col("target_position_error_m");
  const std::size_t rx[2] = {col("x_m_r1"), col("x_m_r2")}, ry[2] = {col("y_m_r1"), col("y_m_r2")};
  std::vector<double> first;
  double target_moved_at = -1.0, acquired_at = -1.0, robots_moved_at = -1.0, error_at_acquisition = -1.0;
  double last_t = 0.0;
  while (std::getline(csv, line)) {
    const auto v = split(line);
    std::vector<double> x(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) x[i] = std::atof(v[i].c_str());
    if (first.empty()) first = x;
    const double t = x[t_c];
    last_t = t;
    if (target_moved_at < 0 && std::hypot(x[tx] - first[tx], x[ty] - first[ty]) > 0.005) target_moved_at = t;
    if (acquired_at < 0 && x[state_c] != 0.0) acquired_at = t, error_at_acquisition = x[err_c];
    for (int r = 0; r < 2; ++r) {
      if (robots_moved_at < 0 && std::hypot(x[rx[r]] - first[rx[r]], x[ry[r]] - first[ry[r]]) > 0.01) robots_moved_at = t;
    }
  }
  EXPECT_GE(last_t, 25.0);
  ASSERT_GT(target_moved_at, 14.0) << "the target started early";
  ASSERT_GT(acquired_at, 0.0) << "the target was never acquired";
  EXPECT_GT(acquired_at, target_moved_at) << "acquired before the target moved";
  EXPECT_LT(error_at_acquisition, 0.3) << "acquired at " << acquired_at << " s away from the target";
  ASSERT_GT(robots_moved_at, 0.0) << "the robots never moved";
  EXPECT_GE(robots_moved_at, acquired_at) << "the robots moved before the target was acquired";
  // Measured: target moving from 15.09 s, robots from 20.30 s (its points become dynamic, are
  // reported once their motion agrees, then followed for the 1.5 s window).
  EXPECT_LT(robots_moved_at, target_moved_at + 7.0) << "acquisition took too long";
}

// The closed loop on SLAM alone (issue 6): rendered cameras -> sync -> coslam ->
// target_estimator -> controllers, no ground truth in the loop, over the first 40 s of the paper
// run (initialisation on the tags, tags removed at 8 s, the robots surround the moving target at
// about 11 s, settled from about 21 s), scale corrected from the camera height as shipped.
// Bounds from the measured run (seed 1; 2 vCPU, Release): ATE 0.065 m, scale error max 0.041,
// dynamic precision 0.73 and recall 0.97, target error 0.095 m, mean |ratio error| 0.033 —
// identical on a second run (lockstep clock, synchronous BA). The bounds (about twice the
// errors) catch a SLAM that loses the map or the target, not a change in the third decimal.
TEST(ClosedLoopOnSlam, TwoRobotsFirst40sMeetTheCriteriaAndAccuracyBounds) {
  const auto dir = launch(kDeploy + "sim-two-robots-coslam.yaml", "slam", {"--duration", "40"});
  const auto s = metrics::read_summary_json(dir + "/summary.json");
  ASSERT_TRUE(s.slam.evaluated) << "no SLAM topics in the run";
  EXPECT_GE(s.duration_s, 39.0);
  // The paper's criteria that apply to a partial run.
  ASSERT_FALSE(std::isnan(s.surround_time_s)) << "the robots never surrounded the target";
  EXPECT_LT(s.surround_time_s, 20.0);
  EXPECT_GE(s.frac_time_target_seen_by_2plus, 1.0);
  EXPECT_GE(s.min_robot_robot_distance_m, 0.5);
  EXPECT_GE(s.min_robot_target_distance_m, 0.5);
  EXPECT_LT(s.errors.ratio.mean, 0.05);
  // SLAM accuracy against ground truth (no re-alignment after the tags fixed the world frame).
  EXPECT_LT(s.slam.ate_m, 0.13);
  EXPECT_LT(s.slam.scale_error_max, 0.10);
  EXPECT_GT(s.slam.dynamic_precision, 0.5);
  EXPECT_GT(s.slam.dynamic_recall, 0.85);
  EXPECT_LT(s.target_position_m.mean, 0.20);
  for (const auto& r : s.slam.per_robot) EXPECT_GT(r.poses, 1000.0) << r.name << ": poses published";
}

// The three-robot start on SLAM alone (issue 15): the target is acquired at 9.30 s (the
// acquisition window), when it has walked to the edge of r1's view (true bearing 0.27 rad off the
// optical axis; the whole target needs less than about 0.29 at 1.45 m). r1 stands inside d̂_T, so
// it drives outward with the target held at the FOV clamp's edge; with the 10° margin (the
// target's half-width at 1.9 m plus tracking error) there was no room left for the target's
// half-width at 1.45 m and the estimate's 0.1 m error: from 9.53 to 10.90 s only r3 saw the whole
// target and the 140 s run failed "seen by >= 2 cameras" (98.9 %). The manifest's 14° margin keeps
// it: the first 16 s, deterministic (lockstep, synchronous BA), must hold two cameras on the
// whole target from the surround on. Fails with the 10° margin (--set rN.rN_controller.
// fov_margin_deg=10: 0.79 of the time after the surround at 9.48 s; 12°: 0.95).
TEST(ClosedLoopOnSlam, ThreeRobotsKeepTwoCamerasOnTheTargetThroughTheStart) {
  const auto dir = launch(kDeploy + "sim-three-robots-coslam.yaml", "start", {"--duration", "16"});
  const auto s = metrics::read_summary_json(dir + "/summary.json");
  ASSERT_TRUE(s.slam.evaluated) << "no SLAM topics in the run";
  EXPECT_GE(s.duration_s, 15.0);
  ASSERT_FALSE(std::isnan(s.surround_time_s)) << "the robots never surrounded the target";
  EXPECT_LT(s.surround_time_s, 12.0);
  EXPECT_GE(s.frac_time_target_seen_by_2plus, 1.0) << "surround at " << s.surround_time_s << " s";
  EXPECT_GE(s.min_robot_robot_distance_m, 0.5);
  EXPECT_GE(s.min_robot_target_distance_m, 0.5);
}
