// BagWriter / BagReader: round trips, MCAP conformance (checked by an independent walker with
// zlib's CRC), crash and truncation recovery, corruption reports, self-describing schemas.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>
#ifdef ENCIRCLE_TEST_HAVE_ZSTD
#include <zstd.h>
#endif

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <thread>

#include "encircle/bag/bag_reader.hpp"
#include "encircle/bag/bag_writer.hpp"
#include "encircle/core/check.hpp"
#include "encircle/introspection/cdr.hpp"
#include "encircle/introspection/type_registry.hpp"
#include "mcap_walk.hpp"

namespace encircle::bag {
namespace {

namespace fs = std::filesystem;
using testing::walk_mcap;

constexpr std::int64_t kMs = 1'000'000;
const std::span<const std::uint8_t> kEmpty;

const introspection::TypeRegistry& registry() {
  static const auto r = introspection::TypeRegistry::from_paths({ENCIRCLE_SOURCE_DIR "/idl"});
  return r;
}

std::string idl(const std::string& type) {
  return registry().schema_idl(type);
}

/// A fresh file path per test, removed afterwards.
class BagTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("encircle_bag_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path file(const std::string& name = "rec.mcap") const { return dir_ / name; }
  fs::path dir_;
};

std::vector<std::uint8_t> read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in),
                                   std::istreambuf_iterator<char>());
}
void write_file(const fs::path& p, const std::vector<std::uint8_t>& b, std::size_t n) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(n));
}

std::vector<BagMessage> read_all(BagReader& r, const MessageFilter& f = {}) {
  std::vector<BagMessage> out;
  auto c = r.messages(f);
  while (auto m = c.next()) out.push_back(std::move(*m));
  return out;
}

bool same(const BagMessage& a, const BagMessage& b) {
  return a.channel_id == b.channel_id && a.sequence == b.sequence && a.log_time == b.log_time &&
         a.publish_time == b.publish_time && a.data == b.data;
}

/// Writes `n` messages over three topics with distinct, slightly out-of-order log times and
/// random payloads; returns what was written, sorted by log time (the order the reader must give).
struct Recording {
  std::vector<BagMessage> written;  // in write order
  std::vector<BagMessage> by_time() const {
    auto v = written;
    std::stable_sort(v.begin(), v.end(),
                     [](const auto& a, const auto& b) { return a.log_time < b.log_time; });
    return v;
  }
};

Recording record(BagWriter& w, int n, std::uint32_t seed, std::size_t max_payload = 3000) {
  const ChannelId image =
      w.add_channel("rt/r1/camera/image/compressed", "sensor_msgs::msg::dds_::CompressedImage_",
                    idl("sensor_msgs::msg::dds_::CompressedImage_"),
                    QosDescription{"sensor_stream", {{"reliability", "best_effort"}}});
  const ChannelId pose =
      w.add_channel("rt/r1/pose", "geometry_msgs::msg::dds_::PoseStamped_",
                    idl("geometry_msgs::msg::dds_::PoseStamped_"), QosDescription{"state", {}});
  const ChannelId pose2 =
      w.add_channel("rt/r2/pose", "geometry_msgs::msg::dds_::PoseStamped_",
                    idl("geometry_msgs::msg::dds_::PoseStamped_"), QosDescription{"state", {}});
  const ChannelId ids[3] = {image, pose, pose2};
  std::mt19937 rng(seed);
  std::uniform_int_distribution<std::size_t> size(0, max_payload);
  std::map<ChannelId, std::uint32_t> seq;
  Recording rec;
  for (int i = 0; i < n; ++i) {
    BagMessage m;
    m.channel_id = ids[rng() % 3];
    m.sequence = seq[m.channel_id]++;
    // Every 5th message arrives 3 slots late: log times are unique but not monotonic.
    const std::int64_t slot = (i % 5 == 4) ? i - 3 : i;
    m.log_time = Time::from_ns(1'000 * kMs + slot * kMs + (i % 5 == 4 ? 500 : 0));
    m.publish_time = m.log_time - Duration(std::int64_t(rng() % 5000));
    m.data.resize(size(rng));
    for (auto& b : m.data) b = static_cast<std::uint8_t>(rng());
    w.write(m.channel_id, m.log_time, m.publish_time, m.data);
    rec.written.push_back(std::move(m));
  }
  return rec;
}

BagWriterOptions small_chunks() {
  BagWriterOptions o;
  o.chunk_size_bytes = 16 * 1024;
  return o;
}

TEST_F(BagTest, RoundTripIsSampleForSampleIdentical) {
  Recording rec;
  {
    BagWriter w(file(), small_chunks());
    rec = record(w, 2000, 1);
    w.close();
    EXPECT_GT(w.stats().chunks, 50u);  // ~1500 B per message avg, 16 KiB chunks
  }
  BagReader r(file());
  EXPECT_TRUE(r.has_summary());
  EXPECT_TRUE(r.damage().empty());
  const auto got = read_all(r);
  const auto want = rec.by_time();
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i)
    ASSERT_TRUE(same(got[i], want[i])) << "message " << i;
}

TEST_F(BagTest, FileIsConformingMcap) {
  {
    BagWriter w(file(), small_chunks());
    record(w, 500, 2);
  }  // the destructor closes
  const auto bytes = read_file(file());
  const auto walk = walk_mcap(bytes);
  for (const auto& p : walk.problems) ADD_FAILURE() << p;
  EXPECT_EQ(walk.statistics_message_count, 500u);
  EXPECT_EQ(walk.channel_topics.at(1), "rt/r1/camera/image/compressed");
  EXPECT_EQ(walk.schema_encodings.at(1), "omgidl");
  // Schema and Channel records come before any chunk, straight in the data section.
  EXPECT_EQ(walk.opcodes[0], 0x01);
  EXPECT_EQ(walk.opcodes[1], 0x03);
  EXPECT_EQ(walk.opcodes[2], 0x04);
}

TEST_F(BagTest, EmptyBagHasTheSmallestSummary) {
  { BagWriter w(file()); }
  const auto bytes = read_file(file());
  EXPECT_TRUE(walk_mcap(bytes).problems.empty());
  // magic 8 | Header 9 + (4 + 0) + (4 + 12 "encircle bag") = 29 | Data End 9 + 4 = 13 |
  // Statistics 9 + 8+2+4+4+4+4+8+8+4 = 55 | Summary Offset 9 + 17 = 26 | Footer 29 | magic 8.
  EXPECT_EQ(bytes.size(), 8u + 29 + 13 + 55 + 26 + 29 + 8);
  BagReader r(file());
  EXPECT_TRUE(r.has_summary());
  EXPECT_TRUE(r.damage().empty());
  EXPECT_TRUE(read_all(r).empty());
  const BagInfo info = r.info();
  EXPECT_EQ(info.message_count, 0u);
  EXPECT_EQ(info.duration.count(), 0);
  EXPECT_EQ(info.library, "encircle bag");
}

TEST_F(BagTest, InfoFromTheSummaryCountsEveryTopic) {
  // 3 topics, messages at 1 ms steps from t = 1 s: each topic's count comes from the index.
  Recording rec;
  {
    BagWriter w(file(), small_chunks());
    rec = record(w, 600, 3);
  }
  BagReader r(file());
  const BagInfo info = r.info();
  ASSERT_EQ(info.topics.size(), 3u);
  std::map<std::string, std::uint64_t> count;
  std::map<std::string, std::pair<std::int64_t, std::int64_t>> range;
  for (const auto& m : rec.written) {
    const std::string topic = r.channel(m.channel_id)->topic;
    ++count[topic];
    auto& rg = range.try_emplace(topic, m.log_time.ns, m.log_time.ns).first->second;
    rg.first = std::min(rg.first, m.log_time.ns);
    rg.second = std::max(rg.second, m.log_time.ns);
  }
  for (const auto& t : info.topics) {
    EXPECT_EQ(t.message_count, count[t.topic]) << t.topic;
    EXPECT_EQ(t.first_log_time.ns, range[t.topic].first) << t.topic;
    EXPECT_EQ(t.last_log_time.ns, range[t.topic].second) << t.topic;
    const double expected_rate =
        static_cast<double>(count[t.topic] - 1) /
        (static_cast<double>(range[t.topic].second - range[t.topic].first) * 1e-9);
    EXPECT_NEAR(t.rate_hz, expected_rate, 1e-9 * expected_rate) << t.topic;
  }
  EXPECT_EQ(info.message_count, 600u);
  EXPECT_EQ(info.topics[0].dds_type_name, "sensor_msgs::msg::dds_::CompressedImage_");
  EXPECT_EQ(info.topics[0].qos_profile, "sensor_stream");
  // Log times run from 1 s to 1 s + 598 ms (message 599 arrives late, in slot 596).
  EXPECT_EQ(info.duration.count(), 598 * kMs);
}

// The info of a cut recording (its text form is recorder::format_bag_info, tests/recorder).
TEST_F(BagTest, InfoOfACutFileListsTopicsAndDamage) {
  // 3 messages on "a" at 0, 0.5, 1 s: 2 intervals in 1 s = 2 Hz.
  {
    BagWriter w(file());
    const ChannelId c =
        w.add_channel("a", "builtin_interfaces::msg::dds_::Time_",
                      idl("builtin_interfaces::msg::dds_::Time_"), QosDescription{"state", {}});
    for (int i = 0; i < 3; ++i)
      w.write(c, Time::from_ns(i * 500 * kMs), Time::from_ns(i * 500 * kMs), kEmpty);
  }
  const auto bytes = read_file(file());
  write_file(file("cut.mcap"), bytes, bytes.size() - 1);
  const BagInfo info = BagReader(file("cut.mcap")).info();
  EXPECT_FALSE(info.has_summary);  // read by linear scan
  EXPECT_EQ(info.duration, Duration(1000 * kMs));
  EXPECT_EQ(info.message_count, 3u);
  ASSERT_EQ(info.topics.size(), 1u);
  EXPECT_EQ(info.topics[0].message_count, 3u);
  EXPECT_DOUBLE_EQ(info.topics[0].rate_hz, 2.0);
  EXPECT_EQ(info.topics[0].dds_type_name, "builtin_interfaces::msg::dds_::Time_");
  EXPECT_EQ(info.topics[0].qos_profile, "state");
  EXPECT_FALSE(info.damage.empty());
}

TEST_F(BagTest, ChannelMetadataAndSchemasMakeTheFileSelfDescribing) {
  {
    BagWriter w(file());
    const ChannelId c = w.add_channel(
        "rt/clock", "rosgraph_msgs::msg::dds_::Clock_", idl("rosgraph_msgs::msg::dds_::Clock_"),
        QosDescription{"latched", {{"durability", "transient_local"}, {"history", "keep_last 1"}}});
    // Clock_ { Time_ clock { int32 sec = 5; uint32 nanosec = 250 } }, CDR_LE by hand.
    const std::vector<std::uint8_t> cdr = {0x00, 0x01, 0x00, 0x00, 5, 0, 0, 0, 250, 0, 0, 0};
    w.write(c, Time::from_ns(7), Time::from_ns(6), cdr);
  }
  BagReader r(file());
  const ChannelInfo* ch = r.channel_for("rt/clock");
  ASSERT_NE(ch, nullptr);
  EXPECT_EQ(ch->message_encoding, "cdr");
  EXPECT_EQ(ch->dds_type_name(), "rosgraph_msgs::msg::dds_::Clock_");
  EXPECT_EQ(ch->metadata.at("qos_profile"), "latched");
  EXPECT_EQ(ch->metadata.at("qos.durability"), "transient_local");
  EXPECT_EQ(ch->metadata.at("qos.history"), "keep_last 1");
  const SchemaInfo* s = r.schema_of(*ch);
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->encoding, "omgidl");
  EXPECT_EQ(s->name, "rosgraph_msgs::msg::dds_::Clock_");
  // Decoding needs nothing but the file.
  const auto reg = introspection::TypeRegistry::from_text(s->data, "<schema>");
  const auto msgs = read_all(r);
  ASSERT_EQ(msgs.size(), 1u);
  EXPECT_EQ(introspection::CdrDecoder(reg, s->name).to_yaml(msgs[0].data),
            "clock:\n  sec: 5\n  nanosec: 250\n");
  EXPECT_EQ(msgs[0].publish_time.ns, 6);
}

TEST_F(BagTest, TopicsOfOneTypeShareASchema) {
  {
    BagWriter w(file());
    w.add_channel("rt/r1/pose", "geometry_msgs::msg::dds_::PoseStamped_",
                  idl("geometry_msgs::msg::dds_::PoseStamped_"));
    w.add_channel("rt/r2/pose", "geometry_msgs::msg::dds_::PoseStamped_",
                  idl("geometry_msgs::msg::dds_::PoseStamped_"));
  }
  BagReader r(file());
  EXPECT_EQ(r.schemas().size(), 1u);
  EXPECT_EQ(r.channels().size(), 2u);
}

TEST_F(BagTest, LargeMessagesRoundTrip) {
  // 1 MiB images exceed the 768 KiB chunk target: each goes in its own chunk.
  std::vector<BagMessage> want;
  {
    BagWriter w(file());
    const ChannelId c = w.add_channel("rt/img", "sensor_msgs::msg::dds_::CompressedImage_",
                                      idl("sensor_msgs::msg::dds_::CompressedImage_"));
    std::mt19937 rng(5);
    for (int i = 0; i < 6; ++i) {
      BagMessage m;
      m.channel_id = c;
      m.sequence = static_cast<std::uint32_t>(i);
      m.log_time = m.publish_time = Time::from_ns(i * 100 * kMs);
      m.data.resize(i % 2 ? 1 << 20 : 100);
      for (auto& b : m.data) b = static_cast<std::uint8_t>(rng());
      w.write(c, m.log_time, m.publish_time, m.data);
      want.push_back(std::move(m));
    }
  }
  BagReader r(file());
  const auto got = read_all(r);
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_TRUE(same(got[i], want[i])) << i;
}

TEST_F(BagTest, EqualLogTimesComeOutInWriteOrder) {
  {
    BagWriter w(file());
    const ChannelId a = w.add_channel("a", "builtin_interfaces::msg::dds_::Time_",
                                      idl("builtin_interfaces::msg::dds_::Time_"));
    const ChannelId b = w.add_channel("b", "builtin_interfaces::msg::dds_::Time_",
                                      idl("builtin_interfaces::msg::dds_::Time_"));
    for (std::uint8_t i = 0; i < 10; ++i)
      w.write(i % 2 ? a : b, Time::from_ns(42), Time::from_ns(42), std::vector<std::uint8_t>{i});
  }
  BagReader r(file());
  const auto got = read_all(r);
  ASSERT_EQ(got.size(), 10u);
  for (std::uint8_t i = 0; i < 10; ++i) EXPECT_EQ(got[i].data[0], i);
}

TEST_F(BagTest, SequenceDefaultsToAPerChannelCounterAndKeepsGivenValues) {
  {
    BagWriter w(file());
    const ChannelId a = w.add_channel("a", "builtin_interfaces::msg::dds_::Time_",
                                      idl("builtin_interfaces::msg::dds_::Time_"));
    const ChannelId b = w.add_channel("b", "builtin_interfaces::msg::dds_::Time_",
                                      idl("builtin_interfaces::msg::dds_::Time_"));
    w.write(a, Time::from_ns(1), Time::from_ns(1), kEmpty);
    w.write(b, Time::from_ns(2), Time::from_ns(2), kEmpty);
    w.write(a, Time::from_ns(3), Time::from_ns(3), kEmpty);
    w.write(b, Time::from_ns(4), Time::from_ns(4), kEmpty, 77u);
  }
  BagReader r(file());
  const auto got = read_all(r);
  ASSERT_EQ(got.size(), 4u);
  EXPECT_EQ(got[0].sequence, 0u);   // a
  EXPECT_EQ(got[1].sequence, 0u);   // b
  EXPECT_EQ(got[2].sequence, 1u);   // a
  EXPECT_EQ(got[3].sequence, 77u);  // b, given
}

TEST_F(BagTest, ChunksCloseByLogTimeSpan) {
  // 101 messages 10 ms apart, 100 ms per chunk: a chunk closes when it spans 100 ms, i.e. after
  // 11 messages (0..100 ms); 9 such chunks hold 99 messages, the last 2 close with the file.
  {
    BagWriterOptions o;
    o.chunk_max_duration = std::chrono::milliseconds(100);
    BagWriter w(file(), o);
    const ChannelId c = w.add_channel("a", "builtin_interfaces::msg::dds_::Time_",
                                      idl("builtin_interfaces::msg::dds_::Time_"));
    for (int i = 0; i <= 100; ++i)
      w.write(c, Time::from_ns(i * 10 * kMs), Time::from_ns(i * 10 * kMs),
              std::vector<std::uint8_t>{1, 2, 3});
  }
  BagReader r(file());
  EXPECT_EQ(r.info().chunk_count, 10u);
  EXPECT_EQ(read_all(r).size(), 101u);
}

TEST_F(BagTest, FilterByTopicAndTime) {
  Recording rec;
  {
    BagWriter w(file(), small_chunks());
    rec = record(w, 300, 4);
  }
  BagReader r(file());
  MessageFilter f;
  f.topics = {"rt/r1/pose"};
  f.start = Time::from_ns(1'100 * kMs);
  f.end = Time::from_ns(1'200 * kMs);
  std::vector<BagMessage> want;
  const ChannelId pose = r.channel_for("rt/r1/pose")->id;
  for (const auto& m : rec.by_time()) {
    if (m.channel_id == pose && m.log_time >= *f.start && m.log_time < *f.end) want.push_back(m);
  }
  const auto got = read_all(r, f);
  ASSERT_EQ(got.size(), want.size());
  ASSERT_FALSE(got.empty());
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_TRUE(same(got[i], want[i]));
  MessageFilter none;
  none.topics = {"rt/nothing"};
  EXPECT_TRUE(read_all(r, none).empty());
}

TEST_F(BagTest, ConcurrentWritersLoseNothing) {
  constexpr int kThreads = 4;
  constexpr int kPerThread = 500;
  {
    BagWriter w(file(), small_chunks());
    std::vector<ChannelId> ids;
    for (int t = 0; t < kThreads; ++t) {
      ids.push_back(w.add_channel("t" + std::to_string(t), "builtin_interfaces::msg::dds_::Time_",
                                  idl("builtin_interfaces::msg::dds_::Time_")));
    }
    std::vector<std::thread> threads;
    for (int t = 0; t < kThreads; ++t) {
      threads.emplace_back([&, t] {
        for (int i = 0; i < kPerThread; ++i) {
          w.write(ids[static_cast<std::size_t>(t)], Time::from_ns(i * kMs), Time::from_ns(i * kMs),
                  std::vector<std::uint8_t>(100, static_cast<std::uint8_t>(t)));
        }
      });
    }
    for (auto& th : threads) th.join();
  }
  BagReader r(file());
  std::map<ChannelId, std::vector<std::uint32_t>> seqs;
  for (const auto& m : read_all(r)) seqs[m.channel_id].push_back(m.sequence);
  ASSERT_EQ(seqs.size(), static_cast<std::size_t>(kThreads));
  for (auto& [ch, s] : seqs) {
    ASSERT_EQ(s.size(), static_cast<std::size_t>(kPerThread));
    std::sort(s.begin(), s.end());
    for (int i = 0; i < kPerThread; ++i)
      EXPECT_EQ(s[static_cast<std::size_t>(i)], static_cast<std::uint32_t>(i));
  }
}

// ---- misuse ------------------------------------------------------------------------------

TEST_F(BagTest, AddChannelRefusesASchemaThatDoesNotDefineTheType) {
  BagWriter w(file());
  EXPECT_THROW(w.add_channel("a", "geometry_msgs::msg::dds_::Pose_",
                             idl("builtin_interfaces::msg::dds_::Time_")),
               InvalidArgument);
  EXPECT_THROW(w.add_channel("a", "x::Y", "module x { struct Y { long v; }; };"),
               InvalidArgument);  // no @final
  EXPECT_THROW(w.add_channel("", "x", "y"), InvalidArgument);
  w.add_channel("a", "builtin_interfaces::msg::dds_::Time_",
                idl("builtin_interfaces::msg::dds_::Time_"));
  EXPECT_THROW(w.add_channel("a", "builtin_interfaces::msg::dds_::Time_",
                             idl("builtin_interfaces::msg::dds_::Time_")),
               InvalidArgument);
}

TEST_F(BagTest, WriteRefusesUnknownChannelsAndNegativeTimes) {
  BagWriter w(file());
  const ChannelId c = w.add_channel("a", "builtin_interfaces::msg::dds_::Time_",
                                    idl("builtin_interfaces::msg::dds_::Time_"));
  EXPECT_THROW(w.write(static_cast<ChannelId>(c + 1), Time::from_ns(0), Time::from_ns(0), kEmpty),
               InvalidArgument);
  EXPECT_THROW(w.write(c, Time::from_ns(-1), Time::from_ns(0), kEmpty), InvalidArgument);
  w.close();
  EXPECT_THROW(w.write(c, Time::from_ns(1), Time::from_ns(1), kEmpty), InvalidArgument);
}

TEST_F(BagTest, OptionsAreValidated) {
  BagWriterOptions o;
  o.chunk_size_bytes = 0;
  o.chunk_max_duration = Duration(0);
  try {
    BagWriter w(file(), o);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("bag_writer.chunk_size_bytes"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("bag_writer.chunk_max_duration_ns"), std::string::npos);
  }
}

TEST_F(BagTest, NotAnMcapFileIsAnError) {
  write_file(file(), std::vector<std::uint8_t>(100, 'x'), 100);
  EXPECT_THROW(BagReader{file()}, BagError);
  EXPECT_THROW(BagReader{file("missing.mcap")}, BagError);
}

// ---- crash, truncation, corruption ---------------------------------------------------------

TEST_F(BagTest, ProcessDeathLeavesEveryFlushedChunkReadable) {
  // A child records 600 messages, flushes, records 50 more into an open chunk and dies without
  // closing: the file has no summary; the 600 come back, the 50 are lost.
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    BagWriterOptions o;
    o.chunk_size_bytes = 64 * 1024;
    o.chunk_max_duration = std::chrono::hours(1);
    auto* w = new BagWriter(file(), o);  // never destroyed: the process dies with it
    const ChannelId c = w->add_channel("a", "builtin_interfaces::msg::dds_::Time_",
                                       idl("builtin_interfaces::msg::dds_::Time_"));
    for (int i = 0; i < 650; ++i) {
      w->write(c, Time::from_ns(i * kMs), Time::from_ns(i * kMs),
               std::vector<std::uint8_t>(200, static_cast<std::uint8_t>(i)));
      if (i == 599) w->flush();
    }
    ::_exit(0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  BagReader r(file());
  EXPECT_FALSE(r.has_summary());
  ASSERT_EQ(r.damage().size(), 1u);
  EXPECT_NE(r.damage()[0].what.find("the recording was interrupted"), std::string::npos)
      << r.damage()[0].what;
  const auto got = read_all(r);
  ASSERT_EQ(got.size(), 600u);
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].log_time.ns, static_cast<std::int64_t>(i) * kMs);
    EXPECT_EQ(got[i].data, std::vector<std::uint8_t>(200, static_cast<std::uint8_t>(i)));
  }
  EXPECT_EQ(r.info().message_count, 600u);
  EXPECT_EQ(r.info().topics.at(0).message_count, 600u);
}

TEST_F(BagTest, TruncationAtAnyOffsetKeepsEveryCompleteChunk) {
  Recording rec;
  {
    BagWriter w(file(), small_chunks());
    rec = record(w, 400, 6, 1500);
  }
  const auto full = read_file(file());
  const auto walk = walk_mcap(full);
  ASSERT_TRUE(walk.problems.empty());
  ASSERT_GT(walk.chunks.size(), 10u);
  // Cut points: every chunk boundary and its neighbours, plus ~400 evenly spread offsets.
  std::set<std::size_t> cuts;
  for (const auto& c : walk.chunks) {
    for (std::int64_t d = -2; d <= 2; ++d)
      cuts.insert(static_cast<std::size_t>(static_cast<std::int64_t>(c.end) + d));
  }
  for (std::size_t k = 0; k < 400; ++k) cuts.insert(full.size() * k / 400);
  for (std::size_t d = 1; d <= 40; ++d)
    cuts.insert(full.size() - d);  // inside the summary / footer
  for (const std::size_t cut : cuts) {
    write_file(file("cut.mcap"), full, cut);
    if (cut < 8) {
      EXPECT_THROW(BagReader{file("cut.mcap")}, BagError) << cut;
      continue;
    }
    BagReader r(file("cut.mcap"));
    // Expected: the messages of every chunk that ends at or before the cut.
    std::vector<testing::WalkMessage> want;
    for (const auto& c : walk.chunks) {
      if (c.end <= cut) want.insert(want.end(), c.messages.begin(), c.messages.end());
    }
    std::stable_sort(want.begin(), want.end(),
                     [](const auto& a, const auto& b) { return a.log_time < b.log_time; });
    const auto got = read_all(r);
    ASSERT_EQ(got.size(), want.size()) << "cut at " << cut << " of " << full.size();
    for (std::size_t i = 0; i < got.size(); ++i) {
      ASSERT_EQ(got[i].log_time.ns, static_cast<std::int64_t>(want[i].log_time)) << cut;
      ASSERT_EQ(got[i].data, want[i].data) << cut;
    }
    ASSERT_FALSE(r.damage().empty()) << "cut at " << cut << " was not reported";
    EXPECT_LE(r.damage()[0].offset, cut) << r.damage()[0].what;
    EXPECT_FALSE(r.has_summary());
  }
}

TEST_F(BagTest, FlippedByteInAChunkIsACrcErrorNamingTheChunk) {
  Recording rec;
  {
    BagWriter w(file(), small_chunks());
    rec = record(w, 400, 7, 1500);
  }
  auto bytes = read_file(file());
  const auto walk = walk_mcap(bytes);
  const std::size_t k = walk.chunks.size() / 2;
  const auto& bad = walk.chunks[k];
  bytes[bad.records_start + bad.records_size / 2] ^= 0x40;
  write_file(file("flip.mcap"), bytes, bytes.size());
  std::vector<BagMessage> want;  // every message outside the damaged chunk
  std::set<std::uint64_t> lost;
  for (const auto& m : bad.messages) lost.insert(m.log_time);
  for (const auto& m : rec.by_time()) {
    if (!lost.count(static_cast<std::uint64_t>(m.log_time.ns))) want.push_back(m);
  }
  const std::string name =
      "chunk #" + std::to_string(k) + " at byte " + std::to_string(bad.offset) + ": CRC mismatch";
  {
    BagReader r(file("flip.mcap"));
    EXPECT_TRUE(r.has_summary());  // the summary is intact; the chunk is checked when read
    const auto got = read_all(r);
    ASSERT_EQ(got.size(), want.size());
    for (std::size_t i = 0; i < got.size(); ++i) EXPECT_TRUE(same(got[i], want[i])) << i;
    ASSERT_EQ(r.damage().size(), 1u);
    EXPECT_EQ(r.damage()[0].offset, bad.offset);
    EXPECT_NE(r.damage()[0].what.find(name), std::string::npos) << r.damage()[0].what;
  }
  {
    // Strict: every message before the damaged chunk comes out, then the error.
    BagReader r(file("flip.mcap"), BagReaderOptions{true});
    auto c = r.messages();
    std::size_t n = 0;
    try {
      while (c.next()) ++n;
      FAIL() << "no error in strict mode";
    } catch (const BagError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
      EXPECT_EQ(e.offset(), bad.offset);
    }
    // Chunks are read in order of their first log time; before chunk k is needed, every message
    // of the earlier chunks that is older than chunk k's first message has come out.
    std::size_t before = 0;
    for (std::size_t i = 0; i < k; ++i) {
      for (const auto& m : walk.chunks[i].messages) before += m.log_time < bad.start_time ? 1 : 0;
    }
    EXPECT_EQ(n, before);
    EXPECT_GT(n, 0u);
  }
  {
    BagReader r(file("flip.mcap"));
    const auto damage = r.verify();
    ASSERT_EQ(damage.size(), 2u);  // the chunk, and the data section CRC in Data End
    EXPECT_NE(damage[1].what.find("data section CRC mismatch"), std::string::npos)
        << damage[1].what;
  }
}

TEST_F(BagTest, FlippedByteWithoutSummaryIsFoundByTheScan) {
  Recording rec;
  {
    BagWriter w(file(), small_chunks());
    rec = record(w, 400, 8, 1500);
  }
  auto bytes = read_file(file());
  const auto walk = walk_mcap(bytes);
  const auto& bad = walk.chunks[3];
  bytes[bad.records_start + 10] ^= 0x01;
  write_file(file("flip.mcap"), bytes, walk.data_end_offset);  // also cut before Data End
  BagReader r(file("flip.mcap"));
  EXPECT_FALSE(r.has_summary());
  ASSERT_EQ(r.damage().size(), 2u);
  EXPECT_NE(
      r.damage()[0].what.find("chunk #3 at byte " + std::to_string(bad.offset) + ": CRC mismatch"),
      std::string::npos)
      << r.damage()[0].what;
  EXPECT_NE(r.damage()[1].what.find("interrupted"), std::string::npos);
  EXPECT_EQ(read_all(r).size(), 400u - bad.messages.size());
  EXPECT_THROW(BagReader(file("flip.mcap"), BagReaderOptions{true}), BagError);
}

TEST_F(BagTest, DamagedSummaryFallsBackToTheScan) {
  Recording rec;
  {
    BagWriter w(file(), small_chunks());
    rec = record(w, 300, 9);
  }
  auto bytes = read_file(file());
  const auto walk = walk_mcap(bytes);
  bytes[walk.summary_start + 20] ^= 0xff;
  write_file(file("sum.mcap"), bytes, bytes.size());
  BagReader r(file("sum.mcap"));
  EXPECT_FALSE(r.has_summary());
  ASSERT_FALSE(r.damage().empty());
  EXPECT_NE(r.damage()[0].what.find("summary CRC mismatch"), std::string::npos)
      << r.damage()[0].what;
  EXPECT_EQ(r.damage()[0].offset, walk.summary_start);
  const auto got = read_all(r);
  const auto want = rec.by_time();
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_TRUE(same(got[i], want[i]));
}

TEST_F(BagTest, ZstdChunksRoundTrip) {
  if (!zstd_available()) GTEST_SKIP() << "built without zstd";
  Recording rec;
  {
    BagWriterOptions o = small_chunks();
    o.compression = Compression::kZstd;
    BagWriter w(file(), o);
    rec = record(w, 500, 10);
    // Compressible payloads too: zeros.
    const ChannelId z = w.add_channel("zeros", "builtin_interfaces::msg::dds_::Time_",
                                      idl("builtin_interfaces::msg::dds_::Time_"));
    for (int i = 0; i < 50; ++i) {
      BagMessage m;
      m.channel_id = z;
      m.sequence = static_cast<std::uint32_t>(i);
      m.log_time = m.publish_time = Time::from_ns(5'000 * kMs + i);
      m.data.assign(10000, 0);
      w.write(z, m.log_time, m.publish_time, m.data);
      rec.written.push_back(m);
    }
  }
  BagReader r(file());
  EXPECT_EQ(r.info().compression, "zstd");
  EXPECT_LT(fs::file_size(file()), r.info().uncompressed_bytes);
  const auto got = read_all(r);
  const auto want = rec.by_time();
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_TRUE(same(got[i], want[i])) << i;
  EXPECT_TRUE(r.verify().empty());
}

// ---- files from other writers --------------------------------------------------------------

/// Minimal MCAP record builder for hand-made files (little-endian fields per the spec).
struct Rec {
  std::vector<std::uint8_t> b;
  Rec& u8(std::uint8_t v) {
    b.push_back(v);
    return *this;
  }
  template <class T>
  Rec& le(T v) {
    for (std::size_t i = 0; i < sizeof(T); ++i)
      b.push_back(static_cast<std::uint8_t>(static_cast<std::uint64_t>(v) >> (8 * i)));
    return *this;
  }
  Rec& str(const std::string& s) {
    le<std::uint32_t>(static_cast<std::uint32_t>(s.size()));
    b.insert(b.end(), s.begin(), s.end());
    return *this;
  }
  Rec& bytes(const std::vector<std::uint8_t>& v) {
    b.insert(b.end(), v.begin(), v.end());
    return *this;
  }
  /// <op><uint64 length><content>
  static std::vector<std::uint8_t> record(std::uint8_t op, const Rec& content) {
    Rec r;
    r.u8(op).le<std::uint64_t>(content.b.size()).bytes(content.b);
    return r.b;
  }
};

std::vector<std::uint8_t> message_record(std::uint16_t ch, std::uint32_t seq, std::uint64_t t,
                                         std::uint8_t payload) {
  return Rec::record(0x05, Rec().le(ch).le(seq).le(t).le(t).u8(payload));
}

/// A Chunk record holding `records`; `payload` (the compressed bytes) and `claimed_size` (its
/// uncompressed_size field) default to the records themselves.
std::vector<std::uint8_t> chunk_record(const std::vector<std::uint8_t>& records,
                                       const std::string& compression, std::uint64_t start,
                                       std::uint64_t end,
                                       const std::vector<std::uint8_t>* payload = nullptr,
                                       std::optional<std::uint64_t> claimed_size = std::nullopt) {
  const auto crc =
      static_cast<std::uint32_t>(::crc32(0L, records.data(), static_cast<uInt>(records.size())));
  const auto& stored = payload ? *payload : records;
  return Rec::record(0x06, Rec()
                               .le(start)
                               .le(end)
                               .le<std::uint64_t>(claimed_size.value_or(records.size()))
                               .le(crc)
                               .str(compression)
                               .le<std::uint64_t>(stored.size())
                               .bytes(stored));
}

/// The records inside foreign_file's chunk: a Schema, a Channel and two messages.
std::vector<std::uint8_t> foreign_chunk_records() {
  const std::string schema = "module t { @final struct A { uint8 v; }; };";
  Rec inner;
  inner.bytes(Rec::record(0x03, Rec().le<std::uint16_t>(1).str("t::A").str("omgidl").str(schema)));
  inner.bytes(Rec::record(
      0x04,
      Rec().le<std::uint16_t>(1).le<std::uint16_t>(1).str("a").str("cdr").le<std::uint32_t>(0)));
  inner.bytes(message_record(1, 0, 10, 0xa));
  inner.bytes(message_record(1, 1, 5, 0x5));
  return inner.b;
}

std::vector<std::uint8_t> foreign_file(const std::string& chunk_compression,
                                       const std::vector<std::uint8_t>* payload = nullptr,
                                       std::optional<std::uint64_t> claimed_size = std::nullopt) {
  Rec inner;
  inner.b = foreign_chunk_records();
  Rec f;
  f.bytes({0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'});
  f.bytes(Rec::record(0x01, Rec().str("ros2").str("another writer")));
  f.bytes(chunk_record(inner.b, chunk_compression, 5, 10, payload,
                       claimed_size));    // Schema and Channel inside the chunk
  f.bytes(message_record(1, 2, 7, 0x7));  // a message outside any chunk
  f.bytes(Rec::record(0x80, Rec().str("application extension record")));  // unknown opcode: skipped
  f.bytes(Rec::record(0x0f, Rec().le<std::uint32_t>(0)));
  f.bytes(Rec::record(
      0x02, Rec().le<std::uint64_t>(0).le<std::uint64_t>(0).le<std::uint32_t>(0)));  // no summary
  f.bytes({0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'});
  return f.b;
}

TEST_F(BagTest, ReadsFilesLaidOutByOtherWriters) {
  // Definitions inside a chunk, a loose message, an extension record, a footer without summary:
  // all valid MCAP, read by the linear scan without any damage.
  const auto bytes = foreign_file("");
  write_file(file(), bytes, bytes.size());
  BagReader r(file());
  EXPECT_FALSE(r.has_summary());
  EXPECT_TRUE(r.damage().empty()) << r.damage()[0].what;
  ASSERT_NE(r.channel_for("a"), nullptr);
  EXPECT_EQ(r.schema_of(*r.channel_for("a"))->name, "t::A");
  const auto got = read_all(r);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].data, std::vector<std::uint8_t>{0x5});  // t = 5
  EXPECT_EQ(got[1].data, std::vector<std::uint8_t>{0x7});  // t = 7, outside the chunk
  EXPECT_EQ(got[2].data, std::vector<std::uint8_t>{0xa});  // t = 10
  EXPECT_EQ(r.info().library, "another writer");
  EXPECT_EQ(r.info().topics.at(0).message_count, 3u);
}

TEST_F(BagTest, UnsupportedCompressionIsReportedNotGuessed) {
  const auto bytes = foreign_file("lz4");
  write_file(file(), bytes, bytes.size());
  BagReader r(file());
  // Header at byte 8: 9 + (4 + 4 "ros2") + (4 + 14 "another writer") = 35 bytes, so the chunk is
  // at byte 43. It held the channel definition, so the loose message's channel is unknown too.
  ASSERT_EQ(r.damage().size(), 2u);
  EXPECT_EQ(r.damage()[0].offset, 43u);
  EXPECT_NE(r.damage()[0].what.find("chunk #0 at byte 43: unsupported chunk compression 'lz4'"),
            std::string::npos)
      << r.damage()[0].what;
  EXPECT_NE(r.damage()[1].what.find("is on unknown channel 1"), std::string::npos)
      << r.damage()[1].what;
  EXPECT_TRUE(read_all(r).empty());
}

#ifdef ENCIRCLE_TEST_HAVE_ZSTD
/// The chunk records of foreign_file("") compressed into a zstd frame whose header leaves the
/// content size out (allowed by RFC 8878: the decoder then learns the size only by decoding).
std::vector<std::uint8_t> zstd_frame_without_size(const std::vector<std::uint8_t>& records) {
  ZSTD_CCtx* c = ZSTD_createCCtx();
  ZSTD_CCtx_setParameter(c, ZSTD_c_contentSizeFlag, 0);
  std::vector<std::uint8_t> out(ZSTD_compressBound(records.size()));
  ZSTD_outBuffer dst{out.data(), out.size(), 0};
  ZSTD_inBuffer src{records.data(), records.size(), 0};
  const std::size_t r = ZSTD_compressStream2(c, &dst, &src, ZSTD_e_end);
  ZSTD_freeCCtx(c);
  EXPECT_EQ(r, 0u);
  out.resize(dst.pos);
  return out;
}

long peak_rss_kib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

TEST_F(BagTest, ClaimedChunkSizeDoesNotDecideTheAllocation) {
  // A chunk of ~100 bytes of records whose header claims 8 GiB, in a zstd frame that states no
  // size: the reader may not allocate what the claim says before decoding (issue 14), so the
  // chunk is reported as damaged and the process's peak memory stays where it was.
  if (!zstd_available()) GTEST_SKIP() << "built without zstd";
  const auto records = foreign_chunk_records();
  const auto frame = zstd_frame_without_size(records);
  ASSERT_EQ(ZSTD_getFrameContentSize(frame.data(), frame.size()), ZSTD_CONTENTSIZE_UNKNOWN);
  {  // the honest claim reads
    const auto bytes = foreign_file("zstd", &frame, records.size());
    write_file(file(), bytes, bytes.size());
    BagReader r(file());
    EXPECT_TRUE(r.damage().empty()) << r.damage()[0].what;
    EXPECT_EQ(read_all(r).size(), 3u);
  }
  const std::uint64_t claim = std::uint64_t{8} << 30;
  const auto bytes = foreign_file("zstd", &frame, claim);
  write_file(file("claim.mcap"), bytes, bytes.size());
  const long before = peak_rss_kib();
  BagReader r(file("claim.mcap"));
  ASSERT_FALSE(r.damage().empty());
  EXPECT_NE(r.damage()[0].what.find("zstd produced " + std::to_string(records.size()) +
                                    " bytes, the chunk says " + std::to_string(claim)),
            std::string::npos)
      << r.damage()[0].what;
  EXPECT_LT(peak_rss_kib() - before, 256 * 1024) << "KiB of peak memory for a 100-byte chunk";
}
#endif

}  // namespace
}  // namespace encircle::bag
