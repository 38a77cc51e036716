// The faults file of the netns testbed: what it says, what it refuses (with file:line), and
// the schedule it makes of bursts and cuts.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "encircle/runtime/diagnostic.hpp"
#include "encircle/testbed/faults.hpp"

using namespace encircle;
using namespace encircle::testbed;
using namespace std::chrono_literals;

namespace {

const std::vector<std::string> kHosts = {"sim", "base", "r1", "r2"};

/// Every diagnostic of a file that must be refused, one per line.
std::string errors_of(const std::string& text) {
  try {
    load_faults_string(text, "f.yaml", kHosts);
  } catch (const runtime::ConfigurationError& e) {
    std::string s;
    for (const auto& d : e.diagnostics()) s += d.str() + "\n";
    return s;
  }
  return "";
}

}  // namespace

TEST(FaultsFile, ParsesEveryKind) {
  const auto p = load_faults_string(R"(links:
  "*":
    loss_percent: 10
  r1:
    loss_percent: 20
    direction: egress
    bandwidth_mbit: 2
    bandwidth_burst_kbytes: 16
    burst: {loss_percent: 90, on: 300ms, off: 2s, start: 1s}
    cuts:
      - {at: 10s, for: 5s}
      - {at: 20s, for: 500ms}
)",
                                    "f.yaml", kHosts);
  ASSERT_EQ(p.links.size(), 2u);
  const auto* r1 = p.link("r1");
  ASSERT_NE(r1, nullptr);
  EXPECT_DOUBLE_EQ(r1->loss, 0.2);
  EXPECT_EQ(r1->direction, Direction::kEgress);
  EXPECT_DOUBLE_EQ(r1->bandwidth_mbit, 2);
  EXPECT_DOUBLE_EQ(r1->bandwidth_burst_kbytes, 16);
  ASSERT_TRUE(r1->burst);
  EXPECT_DOUBLE_EQ(r1->burst->loss, 0.9);
  EXPECT_EQ(r1->burst->on, 300ms);
  EXPECT_EQ(r1->burst->off, 2s);
  EXPECT_EQ(r1->burst->start, 1s);
  ASSERT_EQ(r1->cuts.size(), 2u);
  EXPECT_EQ(r1->cuts[1].at, 20s);
  EXPECT_EQ(r1->cuts[1].duration, 500ms);
  EXPECT_EQ(r1->line, 5);
  // Hosts without an entry of their own take "*"'s.
  ASSERT_EQ(p.link("r2"), p.link("sim"));
  EXPECT_DOUBLE_EQ(p.link("r2")->loss, 0.1);
  EXPECT_EQ(p.link("r2")->direction, Direction::kBoth);
  EXPECT_FALSE(p.link("r2")->burst);
}

TEST(FaultsFile, HostsWithoutEntryAreClean) {
  const auto p = load_faults_string("links:\n  r1: {loss_percent: 5}\n", "f.yaml", kHosts);
  EXPECT_EQ(p.link("r2"), nullptr);
  EXPECT_NE(p.link("r1"), nullptr);
}

TEST(FaultsFile, RefusesWithFileAndLine) {
  EXPECT_NE(errors_of("links:\n  r1:\n    los_percent: 5\n")
                .find("f.yaml:3: unknown key 'los_percent' in links.r1"),
            std::string::npos);
  EXPECT_NE(errors_of("link:\n  r1: {}\n")
                .find("f.yaml:1: unknown key 'link' in faults file (allowed: hosts, links)"),
            std::string::npos);
  EXPECT_NE(errors_of("links:\n  r9: {loss_percent: 5}\n")
                .find("f.yaml:2: links: 'r9' is not a host of the manifest"),
            std::string::npos);
  EXPECT_NE(errors_of("links:\n  r1: {loss_percent: 100}\n")
                .find("f.yaml:2: links.r1.loss_percent = 100: must be in [0, 100)"),
            std::string::npos);
  EXPECT_NE(errors_of("links:\n  r1: {loss_percent: ten}\n")
                .find("links.r1.loss_percent: expected a number"),
            std::string::npos);
  EXPECT_NE(errors_of("links:\n  r1: {direction: up}\n").find("must be both, egress or ingress"),
            std::string::npos);
  EXPECT_NE(errors_of("links:\n  r1: {bandwidth_mbit: 0}\n")
                .find("links.r1.bandwidth_mbit = 0: must be in (0, 10000]"),
            std::string::npos);
  EXPECT_NE(errors_of("links:\n  r1: {bandwidth_burst_kbytes: 8}\n").find("without bandwidth_mbit"),
            std::string::npos);
  EXPECT_NE(errors_of("links:\n  r1:\n    burst: {on: 1s}\n")
                .find("f.yaml:3: links.r1.burst: 'off' is required"),
            std::string::npos);
  EXPECT_NE(errors_of("links:\n  r1:\n    burst: {on: 0s, off: 1s}\n")
                .find("links.r1.burst.on = 0s: must be > 0"),
            std::string::npos);
  EXPECT_NE(
      errors_of("links:\n  r1:\n    burst: {on: 1, off: 1s}\n").find("links.r1.burst.on = '1'"),
      std::string::npos);
  EXPECT_NE(errors_of("links:\n  r1:\n    cuts:\n      - {at: 5s}\n")
                .find("f.yaml:4: links.r1.cuts[0]: 'for' is required"),
            std::string::npos);
  EXPECT_NE(
      errors_of("links:\n  r1:\n    cuts:\n      - {at: 5s, for: 2s}\n      - {at: 6s, for: 1s}\n")
          .find("f.yaml:5: links.r1.cuts[1]: starts before the previous cut ends"),
      std::string::npos);
  EXPECT_NE(errors_of("links: [r1]\n").find("links: expected a map"), std::string::npos);
  EXPECT_NE(errors_of("links:\n  r1: {loss_percent: [1\n").find("YAML syntax"), std::string::npos);
  // Every problem at once.
  const auto all = errors_of("links:\n  r1: {loss_percent: 200, direction: x}\n  r7: {}\n");
  EXPECT_NE(all.find("loss_percent"), std::string::npos) << all;
  EXPECT_NE(all.find("direction"), std::string::npos) << all;
  EXPECT_NE(all.find("'r7'"), std::string::npos) << all;
  EXPECT_THROW(load_faults("/nonexistent/faults.yaml", kHosts), runtime::ConfigurationError);
}

TEST(FaultsSchedule, BurstSwitchesOnAndOff) {
  LinkFaults f;
  f.loss = 0.05;
  f.burst = Burst{0.8, 300ms, 700ms, 2s};
  EXPECT_EQ(state_at(f, 0s).loss_permille, 50);
  EXPECT_EQ(state_at(f, 1999ms).loss_permille, 50);
  EXPECT_EQ(state_at(f, 2s).loss_permille, 800);
  EXPECT_EQ(state_at(f, 2299ms).loss_permille, 800);
  EXPECT_EQ(state_at(f, 2300ms).loss_permille, 50);
  EXPECT_EQ(state_at(f, 3s).loss_permille, 800);
  EXPECT_EQ(state_at(f, 3500ms).loss_permille, 50);
  EXPECT_EQ(next_change(f, 0s), 2s);
  EXPECT_EQ(next_change(f, 2s), 2300ms);
  EXPECT_EQ(next_change(f, 2300ms), 3s);
  EXPECT_EQ(next_change(f, 3100ms), 3300ms);
}

TEST(FaultsSchedule, CutsStartAndEnd) {
  LinkFaults f;
  f.cuts = {{1s, 2s}, {5s, 500ms}};
  EXPECT_FALSE(state_at(f, 999ms).cut);
  EXPECT_TRUE(state_at(f, 1s).cut);
  EXPECT_TRUE(state_at(f, 2999ms).cut);
  EXPECT_FALSE(state_at(f, 3s).cut);
  EXPECT_TRUE(state_at(f, 5200ms).cut);
  EXPECT_EQ(next_change(f, 0s), 1s);
  EXPECT_EQ(next_change(f, 1s), 3s);
  EXPECT_EQ(next_change(f, 3s), 5s);
  EXPECT_EQ(next_change(f, 5s), 5500ms);
  EXPECT_EQ(next_change(f, 5500ms), std::nullopt);
  EXPECT_EQ(state_at(f, 1500ms).loss_permille, 0);
}

namespace {

std::string write_manifest(const std::string& name, const std::string& text) {
  const auto dir =
      std::filesystem::path(::testing::TempDir()) / ("encircle-faults-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const auto path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

const char* kManifestHead = R"(system: t
domain: 11
hosts:
  sim: {components: []}
  r1: {components: []}
)";

}  // namespace

// A manifest's own network: section is a faults file's links, with the manifest's lines.
TEST(ManifestNetwork, ParsesWithTheManifestsLines) {
  const auto path = write_manifest("net.yaml", std::string(kManifestHead) + R"(network:
  links:
    "*": {loss_percent: 10}
    r1:
      loss_percent: 20
      cuts: [{at: 5s, for: 1s}]
)");
  const auto plan = load_manifest_faults(path, {"sim", "r1"});
  EXPECT_EQ(plan.file, path);
  ASSERT_EQ(plan.links.size(), 2u);
  EXPECT_DOUBLE_EQ(plan.link("sim")->loss, 0.1);
  EXPECT_DOUBLE_EQ(plan.link("r1")->loss, 0.2);
  EXPECT_EQ(plan.link("r1")->line, 10);
  ASSERT_EQ(plan.link("r1")->cuts.size(), 1u);
  // No section: no faults.
  EXPECT_TRUE(
      load_manifest_faults(write_manifest("clean.yaml", kManifestHead), {"sim", "r1"}).empty());
}

TEST(ManifestNetwork, RefusesWithTheManifestsFileAndLine) {
  const auto path = write_manifest("bad.yaml", std::string(kManifestHead) + R"(network:
  links:
    r9: {loss_percent: 10}
    r1: {loss_percent: 120, colour: red}
  extra: 1
)");
  std::string e;
  try {
    load_manifest_faults(path, {"sim", "r1"});
  } catch (const runtime::ConfigurationError& x) {
    for (const auto& d : x.diagnostics()) e += d.str() + "\n";
  }
  EXPECT_NE(e.find(path + ":8: links: 'r9' is not a host of the manifest (hosts: sim, r1"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find(path + ":9: links.r1.loss_percent = 120: must be in [0, 100)"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find(path + ":9: unknown key 'colour' in links.r1"), std::string::npos) << e;
  EXPECT_NE(e.find(path + ":10: unknown key 'extra' in network (allowed: hosts, links)"),
            std::string::npos)
      << e;
  const auto scalar =
      write_manifest("scalar.yaml", std::string(kManifestHead) + "network: lossy\n");
  e.clear();
  try {
    load_manifest_faults(scalar, {"sim", "r1"});
  } catch (const runtime::ConfigurationError& x) {
    for (const auto& d : x.diagnostics()) e += d.str() + "\n";
  }
  EXPECT_NE(e.find(scalar + ":6: network: expected a map with 'links'"), std::string::npos) << e;
}

// Process faults (`hosts:`): a host killed at kill_at and, with restart_after, started again.
TEST(FaultsFile, HostsAreKilledAndRestarted) {
  const auto p = load_faults_string(
      "hosts:\n  r1: {kill_at: 40s, restart_after: 10s}\n  base: {kill_at: 1500ms}\n", "f.yaml",
      kHosts);
  EXPECT_TRUE(p.links.empty());  // links may be left out with process faults
  EXPECT_FALSE(p.empty());
  ASSERT_EQ(p.processes.size(), 2u);
  EXPECT_EQ(p.processes.at("r1").kill_at, 40s);
  ASSERT_TRUE(p.processes.at("r1").restart_after);
  EXPECT_EQ(*p.processes.at("r1").restart_after, 10s);
  EXPECT_EQ(p.processes.at("r1").line, 2);
  EXPECT_EQ(p.processes.at("base").kill_at, 1500ms);
  EXPECT_FALSE(p.processes.at("base").restart_after);
  // With links too.
  const auto q = load_faults_string(
      "links:\n  r2: {loss_percent: 5}\nhosts:\n  r1: {kill_at: 3s}\n", "f.yaml", kHosts);
  EXPECT_EQ(q.links.size(), 1u);
  EXPECT_EQ(q.processes.size(), 1u);
}

TEST(FaultsFile, BadHostFaultsAreRefusedWithFileAndLine) {
  const std::string e = errors_of(
      "hosts:\n"
      "  r9: {kill_at: 1s}\n"
      "  r1: {restart_after: 2s}\n"
      "  r2: {kill_at: 0s, restart_after: -1s, after: 3s}\n"
      "  base: 5\n");
  EXPECT_NE(
      e.find("f.yaml:2: hosts: 'r9' is not a host of the manifest (hosts: sim, base, r1, r2)"),
      std::string::npos)
      << e;
  EXPECT_NE(e.find("f.yaml:3: hosts.r1: 'kill_at' is required"), std::string::npos) << e;
  EXPECT_NE(e.find("hosts.r2.kill_at"), std::string::npos) << e;
  EXPECT_NE(e.find("hosts.r2.restart_after"), std::string::npos) << e;
  EXPECT_NE(e.find("'after'"), std::string::npos) << e;
  EXPECT_NE(e.find("f.yaml:5: hosts.base: expected a map (kill_at, restart_after)"),
            std::string::npos)
      << e;
  EXPECT_NE(errors_of("hosts: [r1]\n")
                .find("hosts: expected a map of host name -> {kill_at, restart_after}"),
            std::string::npos);
  // "*" names no host here: every robot killed at once is not a fault plan.
  EXPECT_NE(errors_of("hosts:\n  \"*\": {kill_at: 1s}\n").find("'*' is not a host"),
            std::string::npos);
}
