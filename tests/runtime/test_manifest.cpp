// Manifests: a corpus of bad files, each with the errors it must produce (file:line), and the
// deployment graph (expected matches, lockstep QoS).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "encircle/runtime/manifest.hpp"
#include "test_components.hpp"

using namespace encircle;
using namespace encircle::runtime;

namespace {
const std::string kBad = std::string(ENCIRCLE_SOURCE_DIR) + "/tests/runtime/bad_manifests";
}

// Every "# expect: LINE: TEXT" at the top of a file must match one reported diagnostic.
TEST(Manifests, BadCorpusReportsEveryExpectedErrorWithItsLine) {
  const auto reg = test::test_registry();
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kBad)) {
    std::ifstream in(entry.path());
    std::vector<std::pair<int, std::string>> expects;
    std::string line;
    while (std::getline(in, line)) {
      std::smatch m;
      if (!std::regex_match(line, m, std::regex(R"(# expect: (\d+): (.*))"))) break;
      expects.emplace_back(std::stoi(m[1]), m[2]);
    }
    ASSERT_FALSE(expects.empty()) << entry.path();
    std::vector<Diagnostic> got;
    try {
      validate(load_manifest(entry.path().string()), reg);
    } catch (const ConfigurationError& e) {
      got = e.diagnostics();
    }
    ASSERT_FALSE(got.empty()) << entry.path() << " validated but should not";
    for (const auto& [ln, text] : expects) {
      bool found = false;
      for (const auto& g : got) {
        found = found || (g.line == ln && g.message.find(text) != std::string::npos &&
                          g.file == entry.path().string());
      }
      std::string all;
      for (const auto& g : got) all += "\n  " + g.str();
      EXPECT_TRUE(found) << entry.path().filename() << ": expected line " << ln << ": " << text << "\ngot:" << all;
    }
    ++files;
  }
  EXPECT_GE(files, 15);
}

// clock.peer_acks: unset unless the manifest says true or false (docs/architecture.md, "Time").
TEST(Manifests, PeerAcksIsUnsetTrueOrFalse) {
  const std::string base = "system: t\ndomain: 3\nclock:\n  mode: lockstep\n  master: a\n";
  const std::string hosts = "hosts:\n  a:\n    components: []\n";
  EXPECT_EQ(load_manifest_string(base + hosts, "unset.yaml").clock.peer_acks, std::nullopt);
  EXPECT_EQ(load_manifest_string(base + "  peer_acks: false\n" + hosts, "off.yaml").clock.peer_acks,
            std::optional<bool>(false));
  EXPECT_EQ(load_manifest_string(base + "  peer_acks: true\n" + hosts, "on.yaml").clock.peer_acks,
            std::optional<bool>(true));
}

TEST(Manifests, LookaheadIsUnsetTrueOrFalse) {
  const std::string base = "system: t\ndomain: 3\nclock:\n  mode: lockstep\n  master: a\n";
  const std::string hosts = "hosts:\n  a:\n    components: []\n";
  EXPECT_EQ(load_manifest_string(base + hosts, "unset.yaml").clock.lookahead, std::nullopt);
  EXPECT_EQ(load_manifest_string(base + "  lookahead: false\n" + hosts, "off.yaml").clock.lookahead,
            std::optional<bool>(false));
  EXPECT_EQ(load_manifest_string(base + "  lookahead: true\n" + hosts, "on.yaml").clock.lookahead,
            std::optional<bool>(true));
}

TEST(Manifests, ValidDeploymentResolvesPortsAndExpectedMatches) {
  const auto reg = test::test_registry();
  auto d = validate(load_manifest_string(R"(system: t
domain: 3
hosts:
  a:
    components:
      - {type: ticker}
  b:
    components:
      - {type: relay}
      - {type: relay, name: relay2, remap: {out: rt/test/other}}
)", "ok.yaml"),
                    reg);
  ASSERT_EQ(d.components.at("b").size(), 2u);
  const auto& ticker_out = d.components.at("a")[0].ports[0];
  EXPECT_EQ(ticker_out.topic, "rt/test/ticks");
  EXPECT_EQ(d.expected_matches(ticker_out), 2);  // two relays read it
  const auto& relay_in = d.components.at("b")[0].ports[0];
  EXPECT_EQ(d.expected_matches(relay_in), 1);
  const auto& relay2_out = d.components.at("b")[1].ports[1];
  EXPECT_EQ(relay2_out.topic, "rt/test/other");
  EXPECT_EQ(d.expected_matches(relay2_out), 0);
  // relay's output has no reader but that is fine; relay2's has none either; no warnings for writers.
  EXPECT_TRUE(d.warnings.empty());
}

TEST(Manifests, ReaderWithoutWriterIsAWarningNotAnError) {
  const auto reg = test::test_registry();
  auto d = validate(load_manifest_string("system: t\ndomain: 3\nhosts:\n  b:\n    components:\n      - {type: relay}\n",
                                         "w.yaml"),
                    reg);
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_NE(d.warnings[0].message.find("no writer of 'rt/test/ticks'"), std::string::npos);
}

// YAML allows any node as a map key; a manifest has only names. Found by fuzz_manifest: yaml-cpp's
// TypedBadConversion escaped without a file or line.
TEST(Manifests, NonScalarMapKeysAreErrorsWithTheirLine) {
  for (const char* text : {"system: t\ndomain: 3\nhosts:\n  a:\n    components:\n      - {type: relay, params: {robot: r1, [r2]: x}}\n",
                           "system: t\ndomain: 3\nhosts:\n  ? [a, b]\n  : {components: []}\n",
                           "system: t\n{x: 1}: 2\nhosts: {a: {components: []}}\n"}) {
    try {
      (void)load_manifest_string(text, "k.yaml");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const ConfigurationError& e) {
      ASSERT_EQ(e.diagnostics().size(), 1u) << e.what();
      EXPECT_EQ(e.diagnostics()[0].file, "k.yaml");
      EXPECT_GT(e.diagnostics()[0].line, 1);
      EXPECT_NE(e.diagnostics()[0].message.find("a map key must be a plain name"), std::string::npos)
          << e.what();
    }
  }
}

TEST(Manifests, LockstepQosIsReliableKeepAllWithoutWallClockPolicies) {
  dds::QosProfile cmd;
  cmd.lifespan = std::chrono::milliseconds(300);
  cmd.deadline = std::chrono::milliseconds(500);
  const auto q = lockstep_qos(cmd);
  EXPECT_EQ(q.reliability, dds::Reliability::kReliable);
  EXPECT_EQ(q.history, dds::HistoryKind::kKeepAll);
  EXPECT_FALSE(q.lifespan);
  EXPECT_FALSE(q.deadline);
  // Transformed alike on both sides, so pairs that matched still match.
  EXPECT_TRUE(dds::check_compatibility(lockstep_qos(cmd), lockstep_qos(cmd)).empty());
}
