// QoS profiles: the shipped file, a corpus of bad files, the compatibility rules, and what
// Cyclone really applies.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "encircle/dds/endpoint.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/qos_profiles.hpp"
#include "encircle/test/dds_test.hpp"

using namespace encircle;
using namespace encircle::dds;
using namespace std::chrono_literals;

namespace {
const std::string kProfiles = std::string(ENCIRCLE_SOURCE_DIR) + "/qos/profiles.yaml";
const std::string kBadDir = std::string(ENCIRCLE_SOURCE_DIR) + "/tests/dds/bad_profiles";
}  // namespace

TEST(QosProfiles, ShippedFileLoadsWithTheDesignProfiles) {
  const auto set = QosProfileSet::load_file(kProfiles);
  for (const char* n : {"sensor_stream", "state", "command", "latched", "event"}) {
    ASSERT_TRUE(set.contains(n)) << n;
    EXPECT_FALSE(set.get(n).doc.empty()) << n << " has no doc";
  }
  // The design's intent, checked value by value.
  EXPECT_EQ(set.get("sensor_stream").reliability, Reliability::kReliable);  // measured: docs/qos.md
  EXPECT_EQ(set.get("sensor_stream").history, HistoryKind::kKeepLast);
  EXPECT_EQ(set.get("sensor_stream").durability, Durability::kVolatile);
  EXPECT_TRUE(set.get("state").deadline.has_value());
  EXPECT_TRUE(set.get("command").lifespan.has_value());
  EXPECT_TRUE(set.get("command").deadline.has_value());
  EXPECT_EQ(set.get("latched").durability, Durability::kTransientLocal);
  EXPECT_EQ(set.get("latched").reliability, Reliability::kReliable);
  EXPECT_EQ(set.get("event").history, HistoryKind::kKeepAll);
  EXPECT_TRUE(set.get("event").max_samples.has_value());
  // Every profile is compatible with itself (writer and reader with the same profile match).
  for (const auto& n : set.names()) EXPECT_TRUE(check_compatibility(set.get(n), set.get(n)).empty()) << n;
}

// Each file in tests/dds/bad_profiles starts with "# expect: LINE: TEXT"; loading must fail with
// exactly that line and a message containing TEXT.
TEST(QosProfiles, BadFilesGiveTheirSpecificErrorWithLine) {
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kBadDir)) {
    std::ifstream in(entry.path());
    std::string first;
    std::getline(in, first);
    std::smatch m;
    ASSERT_TRUE(std::regex_match(first, m, std::regex(R"(# expect: (\d+): (.*))"))) << entry.path();
    const int line = std::stoi(m[1]);
    const std::string text = m[2];
    try {
      QosProfileSet::load_file(entry.path().string());
      ADD_FAILURE() << entry.path() << " loaded but should fail with: " << text;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.line(), line) << entry.path() << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << entry.path() << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find(entry.path().filename().string()), std::string::npos);
    }
    ++files;
  }
  EXPECT_GE(files, 10);
}

TEST(QosProfiles, MissingFileIsAClearError) {
  EXPECT_THROW(QosProfileSet::load_file("/nonexistent/profiles.yaml"), ConfigError);
}

TEST(QosProfiles, InheritanceOverridesOnlyWhatIsGiven) {
  const auto set = QosProfileSet::load_string(R"(profiles:
  base_one: {reliability: reliable, history: keep_last, depth: 5, deadline: 100ms}
  child: {base: base_one, depth: 2}
)", "inline.yaml");
  const auto& c = set.get("child");
  EXPECT_EQ(c.reliability, Reliability::kReliable);
  EXPECT_EQ(c.depth, 2);
  ASSERT_TRUE(c.deadline);
  EXPECT_EQ(*c.deadline, 100ms);
  EXPECT_EQ(c.name, "child");
}

TEST(QosDurations, ParseUnitsAndRejectBareNumbers) {
  EXPECT_EQ(*parse_duration("100ms"), 100ms);
  EXPECT_EQ(*parse_duration("0.5s"), 500ms);
  EXPECT_EQ(*parse_duration("20us"), 20us);
  EXPECT_EQ(*parse_duration("15ns"), 15ns);
  EXPECT_EQ(*parse_duration("2min"), 120s);
  EXPECT_FALSE(parse_duration("infinite").has_value());
  EXPECT_THROW(parse_duration("100"), std::invalid_argument);
  EXPECT_THROW(parse_duration("10 parsecs"), std::invalid_argument);
  EXPECT_THROW(parse_duration("-1s"), std::invalid_argument);
  EXPECT_THROW(parse_duration("fast"), std::invalid_argument);
}

// Hand-worked request-vs-offered cases (DDS 1.4 §2.2.3; ROS 2 QoS compatibility tables).
TEST(QosCompatibility, HandWorkedCases) {
  QosProfile be, rel;
  rel.reliability = Reliability::kReliable;
  // Reliability: best-effort writer, reliable reader -> incompatible; the reverse is fine.
  auto r = check_compatibility(be, rel);
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].policy, "RELIABILITY");
  EXPECT_TRUE(check_compatibility(rel, be).empty());

  // Durability: volatile writer, transient-local reader -> incompatible.
  QosProfile vol, tl;
  tl.durability = Durability::kTransientLocal;
  ASSERT_EQ(check_compatibility(vol, tl).size(), 1u);
  EXPECT_EQ(check_compatibility(vol, tl)[0].policy, "DURABILITY");
  EXPECT_TRUE(check_compatibility(tl, vol).empty());

  // Deadline: writer period must be <= reader period; infinite writer vs finite reader fails.
  QosProfile w100, r50, r200, winf;
  w100.deadline = 100ms;
  r50.deadline = 50ms;
  r200.deadline = 200ms;
  EXPECT_EQ(check_compatibility(w100, r50).at(0).policy, "DEADLINE");
  EXPECT_TRUE(check_compatibility(w100, r200).empty());
  EXPECT_EQ(check_compatibility(winf, r200).at(0).policy, "DEADLINE");
  EXPECT_TRUE(check_compatibility(w100, winf).empty());

  // Liveliness: kind order automatic < manual_by_participant < manual_by_topic; lease w <= r.
  QosProfile la, lt, l1, l2;
  lt.liveliness = LivelinessKind::kManualByTopic;
  EXPECT_EQ(check_compatibility(la, lt).at(0).policy, "LIVELINESS");
  EXPECT_TRUE(check_compatibility(lt, la).empty());
  l1.liveliness_lease = 1s;
  l2.liveliness_lease = 2s;
  EXPECT_TRUE(check_compatibility(l1, l2).empty());
  EXPECT_EQ(check_compatibility(l2, l1).at(0).policy, "LIVELINESS");

  // Ownership must be equal.
  QosProfile ex;
  ex.ownership = OwnershipKind::kExclusive;
  EXPECT_EQ(check_compatibility(ex, be).at(0).policy, "OWNERSHIP");
  EXPECT_EQ(check_compatibility(be, ex).at(0).policy, "OWNERSHIP");

  // Several problems are all reported.
  QosProfile many_w, many_r;
  many_r.reliability = Reliability::kReliable;
  many_r.durability = Durability::kTransientLocal;
  many_r.deadline = 10ms;
  EXPECT_EQ(check_compatibility(many_w, many_r).size(), 3u);
}

// The profile values reach Cyclone: create endpoints and read the QoS back.
TEST(QosApplied, EveryShippedProfileIsWhatCycloneApplies) {
  const auto set = QosProfileSet::load_file(kProfiles);
  Participant p(test::loopback(test::unique_domain()));
  for (const auto& name : set.names()) {
    const auto& prof = set.get(name);
    WriterCore w(p, &encircle_msg_Header_desc, test::unique_topic(name), prof);
    const auto back = read_back(w.handle());
    EXPECT_EQ(back.reliability, prof.reliability) << name;
    EXPECT_EQ(back.durability, prof.durability) << name;
    EXPECT_EQ(back.history, prof.history) << name;
    if (prof.history == HistoryKind::kKeepLast) {
      EXPECT_EQ(back.depth, prof.depth) << name;
    }
    EXPECT_EQ(back.deadline, prof.deadline) << name;
    EXPECT_EQ(back.lifespan, prof.lifespan) << name;
    EXPECT_EQ(back.max_samples, prof.max_samples) << name;
  }
}

TEST(QosPolicyNames, CycloneIdsMapToDdsNames) {
  EXPECT_EQ(policy_name(DDS_RELIABILITY_QOS_POLICY_ID), "RELIABILITY");
  EXPECT_EQ(policy_name(DDS_DURABILITY_QOS_POLICY_ID), "DURABILITY");
  EXPECT_EQ(policy_name(DDS_DEADLINE_QOS_POLICY_ID), "DEADLINE");
  EXPECT_EQ(policy_name(DDS_DATA_REPRESENTATION_QOS_POLICY_ID), "DATA_REPRESENTATION");
}
