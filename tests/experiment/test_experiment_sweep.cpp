// `encircle experiment` end to end on loopback: a two-point sweep (0 and 20 % XmitLossiness in
// every process) of the two-robot orbit on the wall clock, short runs. Checks that each point ran
// as its own launch with its own files, that results.csv has a row per run with the criteria and
// the delivery per topic, that loss shows in the delivery, and that a spec error stops the sweep
// before any run with file:line. (The same across network namespaces: tests/netns.)
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "encircle/test/domain.hpp"

namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) /
                     ("encircle-experiment-sweep-" + std::to_string(getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Runs the encircle executable with `args`; stdout+stderr into `log`.
int run_encircle(const std::vector<std::string>& args, const fs::path& log) {
  std::string cmd = std::string(ENCIRCLE_EXE);
  for (const auto& a : args) cmd += " '" + a + "'";
  cmd += " > '" + log.string() + "' 2>&1";
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool q = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (q) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cur += '"';
        ++i;
      } else if (c == '"') {
        q = false;
      } else {
        cur += c;
      }
    } else if (c == '"') {
      q = true;
    } else if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}

}  // namespace

TEST(ExperimentSweep, LoopbackTwoPointsEachAFullRun) {
  const auto dir = scratch("loopback");
  const fs::path spec = dir / "sweep.yaml";
  std::ofstream(spec) << "experiment: loopback-two\nmanifest: " << ENCIRCLE_SOURCE_DIR
                      << "/deployment/sim-two-robots.yaml\nnetwork: loopback\nclock: wall\n"
                         "duration: 8s\nloss_percent: [0, 20]\nrequire_path_completed: false\n";
  const fs::path out = dir / "out";
  const int code =
      run_encircle({"--log-level", "warn", "experiment", spec.string(), "--out", out.string(),
                    "--domain", std::to_string(encircle::test::unique_domain())},
                   dir / "experiment.log");
  const std::string log = read_text(dir / "experiment.log");
  ASSERT_EQ(code, 0) << log;
  EXPECT_NE(log.find("2/2 100%"), std::string::npos) << log;  // the progress bar's last state

  std::istringstream csv(read_text(out / "results.csv"));
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  const auto header = split(line);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(csv, line)) {
    const auto cells = split(line);
    ASSERT_EQ(cells.size(), header.size()) << line;
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < header.size(); ++i) row[header[i]] = cells[i];
    rows.push_back(row);
  }
  ASSERT_EQ(rows.size(), 2u);
  for (const char* col : {"manifest", "seed", "loss", "bandwidth_mbit", "criteria_pass",
                          "min_robot_robot_distance_no_collision", "delivery:rt/r1/pose",
                          "age_mean_s:rt/r1/pose", "deadline_misses", "stopped_steps"}) {
    EXPECT_NE(std::find(header.begin(), header.end(), col), header.end()) << col;
  }
  EXPECT_EQ(rows[0]["loss"], "0");
  EXPECT_EQ(rows[1]["loss"], "20");
  for (auto& r : rows) {
    EXPECT_EQ(r["exit_code"], "0") << r["error"];
    EXPECT_EQ(r["error"], "");
    EXPECT_TRUE(r["criteria_pass"] == "true" || r["criteria_pass"] == "false");
    // Never a collision, lossy or not.
    EXPECT_EQ(r["min_robot_robot_distance_no_collision_pass"], "true") << r["run_dir"];
    EXPECT_TRUE(fs::exists(fs::path(r["run_dir"]) / "summary.json"));
    for (const char* h : {"sim", "base", "r1", "r2"})
      EXPECT_TRUE(fs::exists(fs::path(r["run_dir"]) / "ports" / (std::string(h) + ".json"))) << h;
  }
  // Best-effort poses: nearly all arrive on a clean loopback; 20 % of every process's datagrams
  // dropped shows.
  const double clean = std::stod(rows[0]["delivery:rt/r1/pose"]);
  const double lossy = std::stod(rows[1]["delivery:rt/r1/pose"]);
  EXPECT_GT(clean, 0.9);
  EXPECT_LT(lossy, clean - 0.08);
  EXPECT_GT(lossy, 0.5);
  const std::string html = read_text(out / "index.html");
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_NE(html.find("delivery rt/r1/pose"), std::string::npos);
  // The lossy run's manifest carries the loss.
  const std::string m = read_text(fs::path(rows[1]["run_dir"]) / "manifest.yaml");
  EXPECT_NE(m.find("<XmitLossiness>200</XmitLossiness>"), std::string::npos) << m;
}

TEST(ExperimentSweep, SpecErrorStopsBeforeAnyRun) {
  const auto dir = scratch("bad");
  const fs::path spec = dir / "bad.yaml";
  std::ofstream(spec) << "experiment: bad\nmanifest: " << ENCIRCLE_SOURCE_DIR
                      << "/deployment/sim-two-robots.yaml\nduration: 8s\nloss_percent: [0, 120]\n";
  const fs::path out = dir / "out";
  const int code =
      run_encircle({"experiment", spec.string(), "--out", out.string()}, dir / "experiment.log");
  const std::string log = read_text(dir / "experiment.log");
  EXPECT_EQ(code, 2) << log;
  EXPECT_NE(log.find(spec.string() + ":4: loss_percent[1] = 120: must be in [0, 100)"),
            std::string::npos)
      << log;
  EXPECT_FALSE(fs::exists(out / "runs"));
}

TEST(ExperimentSweep, DryRunValidatesEveryRunsManifest) {
  const auto dir = scratch("dry");
  const fs::path spec = dir / "dry.yaml";
  // A seed set on a parameter world_sim does not have: each run's manifest is validated (with
  // its --set) before anything runs.
  std::ofstream(spec) << "experiment: dry\nmanifest: " << ENCIRCLE_SOURCE_DIR
                      << "/deployment/sim-two-robots.yaml\nnetwork: loopback\nduration: 8s\n"
                         "seeds: [1, 2]\nseed_param: sim.world.no_such_param\n";
  const int code = run_encircle(
      {"experiment", spec.string(), "--out", (dir / "out").string(), "--dry-run"}, dir / "log");
  const std::string log = read_text(dir / "log");
  EXPECT_EQ(code, 2) << log;
  EXPECT_NE(log.find("no_such_param"), std::string::npos) << log;
  // A good one prints every run's command and runs none.
  std::ofstream(spec) << "experiment: dry\nmanifest: " << ENCIRCLE_SOURCE_DIR
                      << "/deployment/sim-two-robots.yaml\nnetwork: loopback\nduration: 8s\n"
                         "seeds: [1, 2]\nseed_param: sim.world.seed\nloss_percent: [0, 5]\n";
  const int ok = run_encircle(
      {"experiment", spec.string(), "--out", (dir / "out2").string(), "--dry-run"}, dir / "log2");
  const std::string log2 = read_text(dir / "log2");
  EXPECT_EQ(ok, 0) << log2;
  EXPECT_NE(log2.find("4 run(s)"), std::string::npos) << log2;
  EXPECT_NE(log2.find("--set sim.world.seed=2"), std::string::npos) << log2;
  EXPECT_FALSE(fs::exists(dir / "out2" / "results.csv"));
}
