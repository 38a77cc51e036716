// encircle experiment (tools/experiment): the spec (what it says, what it refuses with
// file:line), the sweep's points, the files of a run (faults, derived manifest and profiles), and
// results.csv / index.html from run folders.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "encircle/dds/qos_profiles.hpp"
#include "encircle/experiment/results.hpp"
#include "encircle/experiment/run.hpp"
#include "encircle/experiment/spec.hpp"
#include "encircle/metrics/files.hpp"
#include "encircle/metrics/summary.hpp"
#include "encircle/runtime/diagnostic.hpp"
#include "encircle/runtime/manifest.hpp"
#include "encircle/testbed/faults.hpp"

using namespace encircle;
using namespace encircle::experiment;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

const std::string kDeploy = std::string(ENCIRCLE_SOURCE_DIR) + "/deployment/";
// A spec "in" deployment/experiments/, so that ../sim-two-robots.yaml is the shipped manifest.
const std::string kOrigin = kDeploy + "experiments/test.yaml";

std::string errors_of(const std::string& text) {
  try {
    load_spec_string(text, kOrigin);
  } catch (const runtime::ConfigurationError& e) {
    std::string s;
    for (const auto& d : e.diagnostics()) s += d.str() + "\n";
    return s;
  }
  return "";
}

fs::path scratch(const std::string& name) {
  const fs::path d =
      fs::path(::testing::TempDir()) / ("encircle-experiment-" + std::to_string(getpid())) / name;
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

const char* kFull = R"(experiment: full
manifest: ../sim-two-robots.yaml
network: netns
clock: wall
duration: 60s
loss_percent: [0, 10, 20]
links: [r1, r2]
bursts:
  - none
  - {name: fade, loss_percent: 90, on: 300ms, off: 5s, start: 2s}
bandwidth_mbit: [0, 2]
profiles:
  shipped: {}
  reliable-state:
    set: {state: {reliability: reliable, depth: 2}}
    dds_extra: "<Internal><NackDelay>10ms</NackDelay></Internal>"
seeds: [1, 2]
seed_param: sim.world.seed
set: [base.metrics.settle_delay_s=5]
require_path_completed: false
repeats: 1
)";

}  // namespace

TEST(ExperimentSpec, ParsesEveryKey) {
  const auto s = load_spec_string(kFull, kOrigin);
  EXPECT_EQ(s.name, "full");
  EXPECT_EQ(s.manifest, fs::path(kDeploy + "sim-two-robots.yaml").lexically_normal().string());
  EXPECT_EQ(s.network, Network::kNetns);
  EXPECT_EQ(s.clock, ClockChoice::kWall);
  EXPECT_EQ(s.duration, 60s);
  EXPECT_EQ(s.loss_percent, (std::vector<double>{0, 10, 20}));
  EXPECT_EQ(s.links, (std::vector<std::string>{"r1", "r2"}));
  ASSERT_EQ(s.bursts.size(), 2u);
  EXPECT_EQ(s.bursts[0].name, "none");
  EXPECT_FALSE(s.bursts[0].burst);
  ASSERT_TRUE(s.bursts[1].burst);
  EXPECT_DOUBLE_EQ(s.bursts[1].burst->loss, 0.9);
  EXPECT_EQ(s.bursts[1].burst->on, 300ms);
  EXPECT_EQ(s.bursts[1].burst->off, 5s);
  EXPECT_EQ(s.bursts[1].burst->start, 2s);
  EXPECT_EQ(s.bandwidth_mbit, (std::vector<double>{0, 2}));
  ASSERT_EQ(s.profiles.size(), 2u);
  EXPECT_EQ(s.profiles[0].name, "shipped");
  EXPECT_TRUE(s.profiles[0].overrides.empty());
  EXPECT_EQ(s.profiles[1].name, "reliable-state");
  ASSERT_EQ(s.profiles[1].overrides.size(), 1u);
  EXPECT_EQ(s.profiles[1].overrides[0].first, "state");
  EXPECT_EQ(s.profiles[1].overrides[0].second.size(), 2u);
  EXPECT_EQ(s.profiles[1].dds_extra, "<Internal><NackDelay>10ms</NackDelay></Internal>");
  EXPECT_EQ(s.seeds, (std::vector<std::int64_t>{1, 2}));
  EXPECT_EQ(s.seed_param, "sim.world.seed");
  EXPECT_EQ(s.sets, (std::vector<std::string>{"base.metrics.settle_delay_s=5"}));
  EXPECT_FALSE(s.require_path_completed);
  EXPECT_EQ(s.runs(), 3u * 2 * 2 * 2 * 2);
}

TEST(ExperimentSpec, DefaultsAreOneRunOfTheManifest) {
  const auto s = load_spec_string(
      "experiment: one\nmanifest: ../sim-two-robots.yaml\nduration: 5s\n", kOrigin);
  EXPECT_EQ(s.network, Network::kNetns);
  EXPECT_EQ(s.clock, ClockChoice::kManifest);
  EXPECT_EQ(s.runs(), 1u);
  const auto pts = expand(s);
  ASSERT_EQ(pts.size(), 1u);
  EXPECT_EQ(pts[0].slug(), "0000-loss0-none-bw0-manifest");
  EXPECT_TRUE(faults_yaml(s, pts[0]).empty());  // a clean point has no faults file
}

TEST(ExperimentSpec, RefusesWithFileAndLine) {
  const std::string e = errors_of(R"(experiment: bad
manifest: ../sim-two-robots.yaml
duration: 0s
loss_percent: [0, 100]
bandwidth_mbit: -1
links: [r1, r9]
colour: blue
bursts:
  - {loss_percent: 50, on: 1s}
profiles:
  v1: {set: {nosuch: {depth: 1}}, extra: 1}
seeds: [1.5]
repeats: 0
)");
  const std::string f = kOrigin;
  EXPECT_NE(e.find(f + ":3: duration = 0s: must be > 0"), std::string::npos) << e;
  EXPECT_NE(e.find(f + ":4: loss_percent[1] = 100: must be in [0, 100)"), std::string::npos) << e;
  EXPECT_NE(e.find(f + ":5: bandwidth_mbit = -1: must be in [0, 10000]"), std::string::npos) << e;
  EXPECT_NE(
      e.find(f + ":6: links[1] = 'r9': not a host of the manifest (hosts: sim, base, r1, r2)"),
      std::string::npos)
      << e;
  EXPECT_NE(e.find(f + ":7: unknown key 'colour' in experiment spec (allowed: "), std::string::npos)
      << e;
  EXPECT_NE(e.find(f + ":9: bursts[0]: 'name' is required"), std::string::npos) << e;
  EXPECT_NE(e.find(f + ":9: bursts[0]: 'off' is required"), std::string::npos) << e;
  EXPECT_NE(e.find(f + ":11: unknown key 'extra' in profiles.v1"), std::string::npos) << e;
  EXPECT_NE(e.find(f + ":11: profiles.v1.set: 'nosuch' is not a profile of"), std::string::npos)
      << e;
  EXPECT_NE(e.find(f + ":12: seeds: 1.5 is not an integer"), std::string::npos) << e;
  EXPECT_NE(e.find(f + ":12: seeds need seed_param"), std::string::npos) << e;
  EXPECT_NE(e.find(f + ":13: repeats = 0: must be an integer in [1, 100]"), std::string::npos) << e;
}

TEST(ExperimentSpec, RefusesMissingAndMismatchedKeys) {
  std::string e = errors_of("experiment: x\n");
  EXPECT_NE(e.find(":1: missing 'manifest'"), std::string::npos) << e;
  EXPECT_NE(e.find(":1: missing 'duration'"), std::string::npos) << e;
  e = errors_of("experiment: x\nmanifest: ../nosuch.yaml\nduration: 1s\n");
  EXPECT_NE(e.find(":2: manifest '"), std::string::npos) << e;
  EXPECT_NE(e.find("' does not exist"), std::string::npos) << e;
  // Loopback has only XmitLossiness: no per-link faults, caps or bursts.
  e = errors_of(R"(experiment: x
manifest: ../sim-two-robots.yaml
duration: 1s
network: loopback
bandwidth_mbit: [0, 2]
links: [r1]
bursts: [{name: f, on: 1s, off: 1s}]
)");
  EXPECT_NE(e.find(":5: bandwidth_mbit: a cap needs network: netns"), std::string::npos) << e;
  EXPECT_NE(e.find(":6: links: per-link faults need network: netns"), std::string::npos) << e;
  EXPECT_NE(e.find(":7: bursts: loss bursts need network: netns"), std::string::npos) << e;
  e = errors_of(R"(experiment: x
manifest: ../sim-two-robots.yaml
duration: 1s
network: wifi
clock: fast
seeds: [1]
seed_param: sim.nosuch.seed
loss_percent: [10, 10]
)");
  EXPECT_NE(e.find(":4: network = 'wifi': must be netns or loopback"), std::string::npos) << e;
  EXPECT_NE(e.find(":5: clock = 'fast': must be manifest, wall or lockstep"), std::string::npos)
      << e;
  EXPECT_NE(e.find(":7: seed_param 'sim.nosuch.seed': host sim has no component 'nosuch' "
                   "(components: world)"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find(":8: loss_percent[1] = 10: given twice"), std::string::npos) << e;
  e = errors_of("experiment: a/b\nmanifest: ../sim-two-robots.yaml\nduration: 1s\n");
  EXPECT_NE(e.find(":1: experiment 'a/b': use 1-40 letters"), std::string::npos) << e;
  e = errors_of("[1, 2]\n");
  EXPECT_NE(e.find(":1: an experiment spec is a map"), std::string::npos) << e;
  e = errors_of("experiment: [\n");
  EXPECT_NE(e.find("YAML syntax"), std::string::npos) << e;
}

TEST(ExperimentSpec, PointsVaryLossFastest) {
  const auto s = load_spec_string(kFull, kOrigin);
  const auto pts = expand(s);
  ASSERT_EQ(pts.size(), s.runs());
  EXPECT_EQ(pts[0].loss_percent, 0);
  EXPECT_EQ(pts[1].loss_percent, 10);
  EXPECT_EQ(pts[2].loss_percent, 20);
  EXPECT_EQ(*pts[3].seed, 2);  // then the seed
  EXPECT_EQ(pts[3].loss_percent, 0);
  EXPECT_EQ(pts[6].burst->name, "fade");  // then the burst, the cap, the profile
  EXPECT_EQ(pts[12].bandwidth_mbit, 2);
  EXPECT_EQ(pts[24].profile->name, "reliable-state");
  EXPECT_EQ(pts.back().index, pts.size() - 1);
  EXPECT_EQ(pts[1].slug(), "0001-loss10-none-bw0-shipped-s1");
  EXPECT_EQ(pts[30].slug(), "0030-loss0-fade-bw0-reliable-state-s1");
  EXPECT_EQ(pts[23].slug(), "0023-loss20-fade-bw2-shipped-s2");
  std::set<std::string> slugs;
  for (const auto& p : pts) slugs.insert(p.slug());
  EXPECT_EQ(slugs.size(), pts.size());
}

TEST(ExperimentSpec, FaultsFileOfAPointIsAValidFaultsFile) {
  const auto s = load_spec_string(kFull, kOrigin);
  const auto pts = expand(s);
  const Point& p = pts[19];  // 10 %, fade, 2 Mbit/s
  ASSERT_EQ(p.loss_percent, 10);
  ASSERT_EQ(p.burst->name, "fade");
  ASSERT_EQ(p.bandwidth_mbit, 2);
  const auto plan =
      testbed::load_faults_string(faults_yaml(s, p), "faults.yaml", {"sim", "base", "r1", "r2"});
  ASSERT_EQ(plan.links.size(), 2u);
  for (const char* h : {"r1", "r2"}) {
    const auto* l = plan.link(h);
    ASSERT_NE(l, nullptr) << h;
    EXPECT_DOUBLE_EQ(l->loss, 0.1);
    EXPECT_DOUBLE_EQ(l->bandwidth_mbit, 2);
    ASSERT_TRUE(l->burst);
    EXPECT_DOUBLE_EQ(l->burst->loss, 0.9);
    EXPECT_EQ(l->burst->on, 300ms);
    EXPECT_EQ(l->burst->off, 5s);
    EXPECT_EQ(l->burst->start, 2s);
  }
  EXPECT_EQ(plan.link("sim"), nullptr);  // only the listed links
}

TEST(ExperimentSpec, LoopbackLossIsXmitLossinessPerMille) {
  Point p;
  p.loss_percent = 12.5;
  EXPECT_EQ(loopback_loss_xml(p),
            "<Internal><Test><XmitLossiness>125</XmitLossiness></Test></Internal>");
  p.loss_percent = 0;
  EXPECT_EQ(loopback_loss_xml(p), "");
}

TEST(ExperimentRun, DerivedManifestAndProfilesLoad) {
  const auto s = load_spec_string(kFull, kOrigin);
  const auto pts = expand(s);
  const auto dir = scratch("plan");
  const Point& p = pts[25];  // reliable-state, 10 %, seed 1
  const auto plan = plan_run(s, p, dir.string(), "/bin/encircle", 42, "warn");
  EXPECT_EQ(plan.dir, (dir / "runs" / p.slug()).string());
  // The copy elsewhere loads: absolute paths, the wall clock, the variant's profiles and XML.
  const auto m = runtime::load_manifest(plan.manifest);
  EXPECT_EQ(m.clock.mode, runtime::ClockMode::kWall);
  EXPECT_EQ(m.qos_profiles, plan.dir + "/profiles.yaml");
  EXPECT_EQ(m.extra_dds_config, "<Internal><NackDelay>10ms</NackDelay></Internal>");
  ASSERT_EQ(m.hosts.size(), 4u);
  const auto profiles = read_text(m.qos_profiles);
  EXPECT_NE(profiles.find("reliability: reliable"), std::string::npos);
  // The derived profiles file is the shipped one with state's two keys replaced.
  const auto set = dds::QosProfileSet::load_file(m.qos_profiles);
  EXPECT_EQ(set.get("state").reliability, dds::Reliability::kReliable);
  EXPECT_EQ(set.get("state").depth, 2);
  EXPECT_EQ(set.get("command").reliability, dds::Reliability::kBestEffort);
  const std::vector<std::string> want = {"/bin/encircle", "--log-level", "warn",      "launch",
                                         plan.manifest,   "--all",       "--run-dir", plan.dir};
  ASSERT_GE(plan.argv.size(), want.size());
  EXPECT_TRUE(std::equal(want.begin(), want.end(), plan.argv.begin()));
  const std::string args = [&] {
    std::string a;
    for (const auto& x : plan.argv) a += x + " ";
    return a;
  }();
  EXPECT_NE(args.find("--duration 60"), std::string::npos) << args;
  EXPECT_NE(args.find("--netns --faults " + plan.dir + "/faults.yaml"), std::string::npos) << args;
  EXPECT_NE(args.find("--domain 42"), std::string::npos) << args;
  EXPECT_NE(args.find("--set sim.world.seed=1"), std::string::npos) << args;
  EXPECT_NE(args.find("--set base.metrics.settle_delay_s=5"), std::string::npos) << args;
  // The shipped variant keeps the manifest's profiles file.
  const auto plan0 = plan_run(s, pts[0], dir.string(), "/bin/encircle", -1, "info");
  EXPECT_FALSE(fs::exists(plan0.dir + "/profiles.yaml"));
  EXPECT_FALSE(fs::exists(plan0.dir + "/faults.yaml"));  // 0 %, no burst, no cap
  EXPECT_EQ(runtime::load_manifest(plan0.manifest).qos_profiles,
            runtime::load_manifest(s.manifest).qos_profiles);
}

TEST(ExperimentRun, LoopbackPointAppendsXmitLossiness) {
  const auto s = load_spec_string(R"(experiment: lb
manifest: ../sim-two-robots.yaml
network: loopback
clock: lockstep
duration: 2s
loss_percent: [20]
)",
                                  kOrigin);
  const auto dir = scratch("loopback");
  const auto plan = plan_run(s, expand(s)[0], dir.string(), "/bin/encircle", -1, "info");
  const auto m = runtime::load_manifest(plan.manifest);
  EXPECT_EQ(m.clock.mode, runtime::ClockMode::kLockstep);
  EXPECT_EQ(m.clock.master, "sim");
  EXPECT_EQ(m.extra_dds_config,
            "<Internal><Test><XmitLossiness>200</XmitLossiness></Test></Internal>");
  for (const auto& a : plan.argv) EXPECT_NE(a, "--netns");
}

namespace {

/// A run folder as a finished run leaves it.
void fake_run(const fs::path& dir, double seen, double min_rr, bool with_network) {
  fs::create_directories(dir / "ports");
  metrics::Summary s;
  s.robots = {"r1", "r2"};
  for (const char* r : {"r1", "r2"}) {
    metrics::RobotSummary rs;
    rs.name = r;
    rs.neighbour = r[1] == '1' ? "r2" : "r1";
    s.per_robot.push_back(rs);
  }
  s.num_samples = 100;
  s.start_time_s = 0;
  s.end_time_s = 10;
  s.duration_s = 10;
  s.surround_time_s = 0;
  s.settle_time_s = 5;
  s.frac_time_target_seen_by_2plus = seen;
  s.min_robot_robot_distance_m = min_rr;
  s.min_robot_target_distance_m = 1.5;
  s.errors.ratio.mean = 0.02;
  s.errors.ratio.max = 0.05;
  s.errors.neighbour_rad.mean = 0.02;
  s.errors.neighbour_rad.max = 0.05;
  s.errors.yaw_rad.mean = 0.1;
  s.errors.yaw_rad.max = 0.2;
  s.realtime_factor = 1;
  s.config.desired_ratio = 0.6;
  s.config.desired_target_distance_m = 1.92;
  s.config.desired_neighbour_angle_rad = 0.52;
  s.config.horizontal_fov_rad = 0.92;
  metrics::write_summary_json((dir / "summary.json").string(), s);
  std::ofstream(dir / "ports" / "sim.json") << R"({"format": "encircle.runtime.ports/1",
 "host": "sim", "components": {"world": {"type": "world_sim", "counters": {"steps": 3}}},
 "ports": [{"component": "world", "port": "pose_r1", "topic": "rt/r1/pose", "direction": "out",
            "written": 100, "deadline_missed": 0}]})";
  std::ofstream(dir / "ports" / "base.json") << R"({"host": "base",
 "components": {"metrics": {"counters": {}}},
 "ports": [{"component": "metrics", "port": "pose_r1", "topic": "rt/r1/pose", "direction": "in",
            "received": 80, "delivered": 80, "deadline_missed": 2, "age_mean_s": 0.01,
            "age_max_s": 0.05}]})";
  std::ofstream(dir / "ports" / "r1.json") << R"({"host": "r1",
 "components": {"r1_controller": {"counters": {"steps_orbit": 90, "steps_stopped": 10,
   "stopped_target_stale": 7, "stopped_own_pose_stale": 3}}},
 "ports": [{"component": "r1_controller", "port": "pose", "topic": "rt/r1/pose",
            "direction": "in", "received": 60, "delivered": 60, "deadline_missed": 1,
            "age_mean_s": 0.02, "age_max_s": 0.5}]})";
  std::ofstream(dir / "launch.json") << (with_network ? R"({"hosts": {}, "network": {"hosts": {
   "r1": {"tx_packets": 900, "dropped_loss": 90, "dropped_cut": 5, "dropped_rate": 5},
   "r2": {"tx_packets": 100, "dropped_loss": 10, "dropped_cut": 0, "dropped_rate": 0}}}})"
                                                      : R"({"hosts": {}})");
}

}  // namespace

TEST(ExperimentResults, CollectsCriteriaDeliveryAndStops) {
  const auto s = load_spec_string(kFull, kOrigin);
  const auto pts = expand(s);
  const auto dir = scratch("collect");
  fake_run(dir / "a", 1.0, 0.9, true);
  const auto r = collect_run((dir / "a").string(), s, pts[1], 0, 12.5);
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_TRUE(r.criteria_pass);  // path completion not required by this spec
  ASSERT_EQ(r.criteria.size(), 5u);
  EXPECT_EQ(r.criteria[0].key, "target_seen_by_2_cameras_after_surround");
  EXPECT_EQ(r.criteria[1].key, "min_robot_robot_distance_no_collision");
  EXPECT_DOUBLE_EQ(r.criteria[1].measured, 0.9);
  ASSERT_EQ(r.topics.count("rt/r1/pose"), 1u);
  const auto& t = r.topics.at("rt/r1/pose");
  EXPECT_EQ(t.readers, 2);
  EXPECT_DOUBLE_EQ(t.written, 100);
  EXPECT_DOUBLE_EQ(t.delivery, (0.8 + 0.6) / 2);
  EXPECT_DOUBLE_EQ(t.age_mean_s, (0.01 * 80 + 0.02 * 60) / 140);
  EXPECT_DOUBLE_EQ(t.age_max_s, 0.5);
  EXPECT_EQ(t.deadline_missed, 3);
  EXPECT_EQ(r.deadline_misses, 3);
  EXPECT_DOUBLE_EQ(r.controller_steps, 100);
  EXPECT_DOUBLE_EQ(r.stopped_steps, 10);
  EXPECT_EQ(r.stop_reasons, "r1_controller.own_pose_stale=3;r1_controller.target_stale=7");
  EXPECT_EQ(r.packets_offered, 1000u);
  EXPECT_EQ(r.packets_dropped, 110u);

  // A collision fails the run; a run without its files has a row that says why.
  fake_run(dir / "b", 1.0, 0.3, false);
  const auto rb = collect_run((dir / "b").string(), s, pts[2], 0, 11);
  EXPECT_FALSE(rb.criteria_pass);
  EXPECT_FALSE(rb.criteria[1].pass);
  fs::create_directories(dir / "c");
  const auto rc = collect_run((dir / "c").string(), s, pts[3], 2, 3);
  EXPECT_FALSE(rc.criteria_pass);
  EXPECT_TRUE(rc.criteria.empty());
  EXPECT_NE(rc.error.find("no summary.json"), std::string::npos) << rc.error;
  EXPECT_NE(rc.error.find("launch exited 2"), std::string::npos) << rc.error;

  const std::string csv = results_csv({r, rb, rc});
  std::istringstream in(csv);
  std::string header, l1, l2, l3, extra;
  std::getline(in, header);
  std::getline(in, l1);
  std::getline(in, l2);
  std::getline(in, l3);
  EXPECT_FALSE(std::getline(in, extra));
  EXPECT_EQ(header.rfind("manifest,profile,seed,loss,burst,bandwidth_mbit,repeat,network,exit_code,"
                         "wall_s,criteria_pass,target_seen_by_2_cameras_after_surround,"
                         "target_seen_by_2_cameras_after_surround_pass,",
                         0),
            0u)
      << header;
  EXPECT_NE(header.find(",delivery:rt/r1/pose,age_mean_s:rt/r1/pose,age_max_s:rt/r1/pose,"
                        "deadline_missed:rt/r1/pose,deadline_misses,controller_steps,"
                        "stopped_steps,stop_reasons,packets_offered,packets_dropped,error,run_dir"),
            std::string::npos)
      << header;
  auto count = [](const std::string& line) { return std::count(line.begin(), line.end(), ','); };
  EXPECT_EQ(count(l1), count(header)) << l1;
  EXPECT_EQ(count(l2), count(header)) << l2;
  EXPECT_EQ(l1.rfind(s.manifest + ",shipped,1,10,none,0,0,netns,0,12.5,true,1,true,0.9,true,", 0),
            0u)
      << l1;
  EXPECT_NE(l1.find(",0.7,"), std::string::npos) << l1;  // delivery
  EXPECT_NE(l2.find(",false,1,true,0.3,false,"), std::string::npos) << l2;
  // The unjudged run: empty criterion cells, its error quoted (it holds a ';' and spaces only,
  // no comma: unquoted).
  EXPECT_NE(l3.find(",false,,,,,"), std::string::npos) << l3;
  EXPECT_NE(l3.find("no summary.json"), std::string::npos) << l3;

  const std::string html = index_html(s, {r, rb, rc});
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_NE(html.find("delivery rt/r1/pose"), std::string::npos);
  EXPECT_NE(html.find("runs passing every criterion"), std::string::npos);
  EXPECT_NE(html.find("min robot-robot distance (no collision)"), std::string::npos);
  EXPECT_NE(html.find("3 run(s), 1 passing every criterion"), std::string::npos);
}

TEST(ExperimentResults, CsvQuotesCellsThatNeedIt) {
  RunRecord r;
  r.manifest = "a,b.yaml";
  r.profile = "p";
  r.burst = "none";
  r.network = "netns";
  r.error = "said \"no\"";
  const std::string csv = results_csv({r});
  EXPECT_NE(csv.find("\n\"a,b.yaml\",p,"), std::string::npos) << csv;
  EXPECT_NE(csv.find(",\"said \"\"no\"\"\","), std::string::npos) << csv;
}

TEST(ExperimentResults, SnakeCase) {
  EXPECT_EQ(snake_case("max |neighbour error| after settling"),
            "max_neighbour_error_after_settling");
  EXPECT_EQ(snake_case("target seen by >= 2 cameras after surround"),
            "target_seen_by_2_cameras_after_surround");
}

TEST(ShippedExperiments, EverySpecLoads) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(kDeploy + "experiments")) {
    if (e.path().extension() != ".yaml") continue;
    SCOPED_TRACE(e.path().string());
    try {
      const auto s = load_spec(e.path().string());
      EXPECT_GE(s.runs(), 2u);
      EXPECT_EQ(s.clock, ClockChoice::kWall);  // lockstep runs cannot see loss
      // Each point's derived manifest loads (validated with the components by encircle
      // experiment --dry-run, tests/experiment test_experiment_sweep).
      const auto dir = scratch("shipped-" + s.name);
      for (const auto& p : expand(s)) {
        const auto plan = plan_run(s, p, dir.string(), "/bin/encircle", -1, "info");
        EXPECT_EQ(runtime::load_manifest(plan.manifest).clock.mode, runtime::ClockMode::kWall);
      }
    } catch (const runtime::ConfigurationError& err) {
      ADD_FAILURE() << err.what();
    }
    ++n;
  }
  EXPECT_GE(n, 2);
}
