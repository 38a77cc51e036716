// QoS at the edges of a recording: metadata round trips, the recorder's reader QoS against every
// writer mix, profile naming. No participant.
#include <gtest/gtest.h>

#include <map>
#include <random>

#include "encircle/core/check.hpp"
#include "encircle/dds/qos_profiles.hpp"
#include "encircle/recorder/qos_metadata.hpp"

using namespace encircle;
using namespace encircle::recorder;

namespace {

dds::QosProfileSet shipped_profiles() {
  return dds::QosProfileSet::load_file(std::string(ENCIRCLE_SOURCE_DIR) + "/qos/profiles.yaml");
}

bag::ChannelInfo channel_of(const bag::QosDescription& d) {
  bag::ChannelInfo c;
  c.topic = "rt/test";
  if (!d.profile.empty()) c.metadata["qos_profile"] = d.profile;
  for (const auto& [k, v] : d.values) c.metadata["qos." + k] = v;
  return c;
}

dds::QosProfile random_writer(std::mt19937& rng) {
  auto pick = [&](int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng); };
  dds::QosProfile q;
  q.reliability = pick(2) ? dds::Reliability::kReliable : dds::Reliability::kBestEffort;
  q.durability = pick(2) ? dds::Durability::kTransientLocal : dds::Durability::kVolatile;
  q.history = pick(4) == 0 ? dds::HistoryKind::kKeepAll : dds::HistoryKind::kKeepLast;
  q.depth = 1 + pick(500);
  if (pick(2)) q.deadline = std::chrono::milliseconds(1 + pick(1000));
  if (pick(3) == 0) q.latency_budget = std::chrono::milliseconds(pick(50));
  if (pick(2)) q.lifespan = std::chrono::milliseconds(1 + pick(1000));
  q.liveliness = static_cast<dds::LivelinessKind>(pick(3));
  if (pick(2)) q.liveliness_lease = std::chrono::milliseconds(100 + pick(5000));
  return q;
}

}  // namespace

// Every shipped profile survives describe_qos -> channel metadata -> qos_from_metadata unchanged
// (except the one-line doc, which is not stored).
TEST(QosMetadata, ShippedProfilesRoundTripThroughChannelMetadata) {
  const auto set = shipped_profiles();
  ASSERT_FALSE(set.names().empty());
  for (const auto& name : set.names()) {
    dds::QosProfile expected = set.get(name);
    const auto back =
        qos_from_metadata(channel_of(describe_qos(expected, name)), dds::QosProfile{});
    expected.doc.clear();
    EXPECT_EQ(back, expected) << name << ": " << dds::describe(back) << " vs "
                              << dds::describe(expected);
  }
}

// The documented value spellings (docs/bag-format.md), for a best-effort, volatile, keep_last 2
// stream with a 500 ms deadline and an exclusive ownership of strength 3.
TEST(QosMetadata, ValuesUseTheDocumentedSpelling) {
  dds::QosProfile q;
  q.reliability = dds::Reliability::kBestEffort;
  q.max_blocking_time = std::chrono::milliseconds(30);
  q.history = dds::HistoryKind::kKeepLast;
  q.depth = 2;
  q.deadline = std::chrono::milliseconds(500);
  q.ownership = dds::OwnershipKind::kExclusive;
  q.ownership_strength = 3;
  const auto d = describe_qos(q, "stream");
  EXPECT_EQ(d.profile, "stream");
  const std::map<std::string, std::string> v(d.values.begin(), d.values.end());
  const std::map<std::string, std::string> expected = {
      {"reliability", "best_effort"},   {"max_blocking_time", "30ms"}, {"durability", "volatile"},
      {"history", "keep_last 2"},       {"max_samples", "unlimited"},  {"deadline", "500ms"},
      {"lifespan", "infinite"},         {"latency_budget", "0ns"},     {"liveliness", "automatic"},
      {"liveliness_lease", "infinite"}, {"ownership", "exclusive"},    {"ownership_strength", "3"}};
  EXPECT_EQ(v, expected);
}

TEST(QosMetadata, DurationsKeepTheirLargestExactUnit) {
  EXPECT_EQ(format_duration(std::nullopt), "infinite");
  EXPECT_EQ(format_duration(std::chrono::seconds(2)), "2s");
  EXPECT_EQ(format_duration(std::chrono::milliseconds(1500)), "1500ms");
  EXPECT_EQ(format_duration(std::chrono::microseconds(15)), "15us");
  EXPECT_EQ(format_duration(Duration{7}), "7ns");
  EXPECT_EQ(format_duration(Duration{0}), "0ns");
}

// Absent keys keep the defaults given: a bag from another tool records no QoS at all.
TEST(QosMetadata, AbsentPoliciesKeepTheDefaults) {
  bag::ChannelInfo c;
  c.topic = "rt/foreign";
  dds::QosProfile defaults;
  defaults.reliability = dds::Reliability::kReliable;
  defaults.depth = 16;
  EXPECT_FALSE(has_recorded_qos(c));
  EXPECT_EQ(qos_from_metadata(c, defaults), defaults);
}

TEST(QosMetadata, BadValueNamesTopicKeyAndValue) {
  bag::ChannelInfo c;
  c.topic = "rt/r1/pose";
  c.metadata["qos.history"] = "keep_last two";
  try {
    qos_from_metadata(c, {});
    FAIL() << "no error";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("rt/r1/pose"), std::string::npos) << what;
    EXPECT_NE(what.find("qos.history"), std::string::npos) << what;
    EXPECT_NE(what.find("two"), std::string::npos) << what;
  }
  c.metadata["qos.history"] = "keep_last 2";
  c.metadata["qos.deadline"] = "500";  // no unit
  EXPECT_THROW(qos_from_metadata(c, {}), InvalidArgument);
  c.metadata["qos.deadline"] = "500ms";
  c.metadata["qos.reliability"] = "mostly";
  EXPECT_THROW(qos_from_metadata(c, {}), InvalidArgument);
}

// One best-effort writer among reliable ones makes the reader best effort; one volatile writer
// makes it volatile; the depth is the largest keep_last depth, at least min_depth.
TEST(ReaderQos, WeakestWriterDecidesReliabilityAndDurability) {
  dds::QosProfile latched;
  latched.reliability = dds::Reliability::kReliable;
  latched.durability = dds::Durability::kTransientLocal;
  latched.depth = 1;
  dds::QosProfile stream;  // best effort, volatile
  stream.depth = 300;

  const auto only_latched = reader_qos_for({latched}, 64);
  EXPECT_EQ(only_latched.reliability, dds::Reliability::kReliable);
  EXPECT_EQ(only_latched.durability, dds::Durability::kTransientLocal);
  EXPECT_EQ(only_latched.history, dds::HistoryKind::kKeepLast);
  EXPECT_EQ(only_latched.depth, 64);

  const auto mixed = reader_qos_for({latched, stream}, 64);
  EXPECT_EQ(mixed.reliability, dds::Reliability::kBestEffort);
  EXPECT_EQ(mixed.durability, dds::Durability::kVolatile);
  EXPECT_EQ(mixed.depth, 300);
  EXPECT_FALSE(mixed.deadline.has_value());

  EXPECT_THROW(reader_qos_for({}, 64), InvalidArgument);
  EXPECT_THROW(reader_qos_for({latched}, 0), InvalidArgument);
}

// Property: for any mix of writers with one ownership kind, the reader QoS is compatible with
// every writer (DDS request-vs-offered, dds::check_compatibility).
TEST(ReaderQos, CompatibleWithEveryWriterOverRandomMixes) {
  constexpr int kTrials = 2000;
  std::mt19937 rng(7);
  for (int trial = 0; trial < kTrials; ++trial) {
    std::vector<dds::QosProfile> writers(1 + trial % 4);
    const auto ownership =
        trial % 5 == 0 ? dds::OwnershipKind::kExclusive : dds::OwnershipKind::kShared;
    for (auto& w : writers) {
      w = random_writer(rng);
      w.ownership = ownership;
    }
    const auto r = reader_qos_for(writers, 32);
    for (const auto& w : writers) {
      const auto bad = dds::check_compatibility(w, r);
      ASSERT_TRUE(bad.empty()) << "trial " << trial << ": " << bad.front().policy << ": "
                               << bad.front().detail;
      if (w.history == dds::HistoryKind::kKeepLast) {
        ASSERT_GE(r.depth, w.depth);
      }
    }
    ASSERT_GE(r.depth, 32);
  }
}

TEST(ProfileMatch, EveryShippedProfileIsRecognisedAndAChangedOneIsNot) {
  const auto set = shipped_profiles();
  std::vector<dds::QosProfile> known;
  for (const auto& n : set.names()) known.push_back(set.get(n));
  for (const auto& n : set.names()) {
    dds::QosProfile q = set.get(n);
    q.name.clear();  // as discovered: no name
    q.doc.clear();
    // Two shipped profiles could share policies; then the first of that value is named.
    const std::string got = match_profile(q, known);
    EXPECT_FALSE(got.empty()) << n;
    EXPECT_EQ(set.get(got).reliability, q.reliability);
  }
  dds::QosProfile changed = set.get("latched");
  changed.depth = 7;
  EXPECT_EQ(match_profile(changed, known), "");
}
