// Typed pub/sub: in one process, across processes (an echo peer), loans, acks, status, the
// incompatible-QoS report by policy name, serialized round trips.
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/decode_sample.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/serialized.hpp"
#include "encircle/dds/waitset.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/test/dds_test.hpp"
#include "encircle/test/wait.hpp"

extern char** environ;

using namespace encircle;
using namespace encircle::dds;
using namespace std::chrono_literals;
using test::reliable_keep_all;

namespace {

const std::string kConfig = std::string(ENCIRCLE_SOURCE_DIR) + "/qos/cyclonedds-loopback.xml";

/// Runs the peer program with arguments; returns its pid.
pid_t spawn_peer(std::vector<std::string> args) {
  args.insert(args.begin(), DDS_TEST_PEER);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  EXPECT_EQ(posix_spawn(&pid, DDS_TEST_PEER, nullptr, nullptr, argv.data(), environ), 0);
  return pid;
}

int wait_peer(pid_t pid) {
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

Sample<ros_msg::CompressedImage> make_image(std::uint32_t n, std::size_t bytes) {
  Sample<ros_msg::CompressedImage> s;
  fill_header(s->header, Time{1'000'000'000LL * n + 5}, "r1/camera");
  set_string(s->format, "jpeg");
  std::vector<std::uint8_t> data(bytes);
  for (std::size_t i = 0; i < bytes; ++i) data[i] = static_cast<std::uint8_t>((i * 31 + n) & 0xff);
  assign_sequence(s->data, std::span<const std::uint8_t>(data));
  return s;
}

}  // namespace

TEST(TypedPubSub, InProcessDeliversEveryFieldAndReturnsLoans) {
  Participant p(test::loopback(test::unique_domain()));
  const auto topic = test::unique_topic("image");
  Writer<ros_msg::CompressedImage> w(p, topic, reliable_keep_all());
  Reader<ros_msg::CompressedImage> r(p, topic, reliable_keep_all());
  ASSERT_TRUE(w.wait_for_readers(1, 5s));
  for (std::uint32_t i = 0; i < 5; ++i) w.write(*make_image(i, 40'000));
  std::vector<std::uint32_t> secs;
  ASSERT_TRUE(test::take_until(
      r, 5,
      [&](const auto& s) {
        EXPECT_EQ(view(s.data.format), "jpeg");
        EXPECT_EQ(view(s.data.header.frame_id), "r1/camera");
        const auto data = as_span(s.data.data);
        ASSERT_EQ(data.size(), 40'000u);
        const std::uint32_t n = static_cast<std::uint32_t>(s.data.header.stamp.sec);
        EXPECT_EQ(data[123], static_cast<std::uint8_t>((123 * 31 + n) & 0xff));
        EXPECT_EQ(s.data.header.stamp.nanosec, 5u);
        secs.push_back(n);
      },
      "images", 5s));
  EXPECT_EQ(secs, (std::vector<std::uint32_t>{0, 1, 2, 3, 4}));
  // Every loan went back: the reader is empty, and read() after take() sees nothing.
  EXPECT_EQ(r.read().raw_count(), 0);
}

TEST(TypedPubSub, SourceTimestampIsCarried) {
  Participant p(test::loopback(test::unique_domain()));
  const auto topic = test::unique_topic("clock");
  Writer<msg::Header> w(p, topic, reliable_keep_all());
  Reader<msg::Header> r(p, topic, reliable_keep_all());
  ASSERT_TRUE(w.wait_for_readers(1, 5s));
  Sample<msg::Header> h;
  fill_header(*h, Time{42}, 7, "world");
  w.write(*h, Time{123'456'789});
  ASSERT_TRUE(r.wait_for_data(5s));
  auto s = r.take();
  ASSERT_EQ(s.size(), 1);
  for (const auto& x : s) {
    EXPECT_EQ(x.info.source_timestamp.ns, 123'456'789);
    EXPECT_EQ(x.data.seq, 7u);
    EXPECT_EQ(from_msg_time(x.data.stamp).ns, 42);
  }
}

TEST(TypedPubSub, WaitForAcksReturnsOnceReliableReadersHaveEverything) {
  Participant a(test::loopback(test::unique_domain()));
  const auto topic = test::unique_topic("acks");
  Writer<msg::Header> w(a, topic, reliable_keep_all());
  Reader<msg::Header> r(a, topic, reliable_keep_all());
  ASSERT_TRUE(w.wait_for_readers(1, 5s));
  Sample<msg::Header> h;
  for (std::uint32_t i = 0; i < 100; ++i) {
    h->seq = i;
    w.write(*h);
  }
  EXPECT_TRUE(w.wait_for_acks(5s));
  int n = 0;
  for (int k = 0; k < 3; ++k) n += r.take().size();
  EXPECT_EQ(n, 100);
}

// A deployment tags its port endpoints (USER_DATA) so that a host's join counts only the
// deployment's matches: an observer's untagged reader, or one tagged otherwise, must not count.
TEST(TypedPubSub, MatchedEndpointsAreCountedByTheirUserDataPrefix) {
  const int domain = test::unique_domain();
  Participant a(test::loopback(domain));
  Participant b(test::loopback(domain));
  const auto topic = test::unique_topic("tagged");
  const auto* desc = TypeSupport<msg::Header>::descriptor();
  WriterCore w(a, desc, topic, reliable_keep_all(), "encircle:port;host=a;src");
  ReaderCore tagged(b, desc, topic, reliable_keep_all(), "encircle:port;host=b;dst");
  ReaderCore observer(b, desc, topic, reliable_keep_all());
  ReaderCore other(b, desc, topic, reliable_keep_all(), "encircle:other");
  ReaderCore short_tag(b, desc, topic, reliable_keep_all(), "encircle:");
  ASSERT_TRUE(test::wait_until([&] { return w.matched().current_count == 4; }, "4 readers matched"));
  EXPECT_EQ(w.matched_with_user_data("encircle:port;"), 1);
  EXPECT_EQ(w.matched_with_user_data("encircle:"), 4 - 1);  // all but the untagged observer
  EXPECT_EQ(w.matched_with_user_data(""), 3);               // an empty prefix: any USER_DATA
  EXPECT_EQ(w.matched_with_user_data("encircle:port;host=b;dst-and-more"), 0);
  ASSERT_TRUE(test::wait_until([&] { return tagged.matched().current_count == 1; }, "writer matched"));
  EXPECT_EQ(tagged.matched_with_user_data("encircle:port;host=a"), 1);
  EXPECT_EQ(tagged.matched_with_user_data("encircle:port;host=c"), 0);
  WriterCore untagged(b, desc, topic, reliable_keep_all());
  ASSERT_TRUE(test::wait_until([&] { return tagged.matched().current_count == 2; }, "2 writers matched"));
  EXPECT_EQ(tagged.matched_with_user_data("encircle:port;"), 1);
}

TEST(Serialization, RoundTripIsByteIdenticalAndRejectsTruncation) {
  auto img = make_image(3, 1000);
  const auto bytes = serialize(&sensor_msgs_msg_dds__CompressedImage__desc, &*img);
  ASSERT_GE(bytes.size(), 4u + 1000u);
  EXPECT_EQ(bytes.size() % 4, 0u);
  Sample<ros_msg::CompressedImage> back;
  deserialize(&sensor_msgs_msg_dds__CompressedImage__desc, bytes, &*back);
  EXPECT_EQ(serialize(&sensor_msgs_msg_dds__CompressedImage__desc, &*back), bytes);
  // Every truncation point gives a clear error, never a read out of bounds.
  for (std::size_t cut : {std::size_t{0}, std::size_t{3}, std::size_t{4}, std::size_t{10}, bytes.size() / 2,
                          bytes.size() - 8}) {
    Sample<ros_msg::CompressedImage> t;
    EXPECT_THROW(deserialize(&sensor_msgs_msg_dds__CompressedImage__desc,
                             std::span<const std::uint8_t>(bytes.data(), cut), &*t),
                 std::invalid_argument)
        << "cut at " << cut;
  }
}

// try_decode (what the recording tools use to skip a damaged sample): a whole sample decodes to
// the same bytes, a truncated one is refused, and a refused decode leaves the next one intact.
TEST(Serialization, TryDecodeAcceptsWholeSamplesAndRefusesTruncatedOnes) {
  auto img = make_image(5, 300);
  const auto bytes = serialize(&sensor_msgs_msg_dds__CompressedImage__desc, &*img);
  Sample<ros_msg::CompressedImage> s;
  EXPECT_FALSE(try_decode(std::span<const std::uint8_t>(bytes.data(), bytes.size() / 2), s));
  EXPECT_FALSE(try_decode(std::span<const std::uint8_t>(bytes.data(), 3), s));
  ASSERT_TRUE(try_decode(bytes, s));
  EXPECT_EQ(serialize(&sensor_msgs_msg_dds__CompressedImage__desc, &*s), bytes);
}

// The serialized bytes the recorder takes are exactly what serialize() produces for the sample.
TEST(Serialization, TakenCdrEqualsLocalSerialization) {
  Participant p(test::loopback(test::unique_domain()));
  const auto topic = test::unique_topic("cdr");
  Writer<ros_msg::CompressedImage> w(p, topic, reliable_keep_all());
  SerializedReader r(p, topic, "sensor_msgs::msg::dds_::CompressedImage_", reliable_keep_all());
  ASSERT_TRUE(w.wait_for_readers(1, 5s));
  auto img = make_image(9, 777);
  w.write(*img);
  ASSERT_TRUE(r.core().wait_for_data(5s));
  const auto got = r.take();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].bytes, serialize(&sensor_msgs_msg_dds__CompressedImage__desc, &*img));
}

TEST(CrossProcess, EchoPeerReturnsSamplesUnchanged) {
  const int domain = test::unique_domain();
  Participant p(test::loopback(domain));
  const auto out = test::unique_topic("to_peer");
  const auto back = test::unique_topic("from_peer");
  const std::string type = "sensor_msgs::msg::dds_::CompressedImage_";
  constexpr int kCount = 20;
  const pid_t peer = spawn_peer({"echo", std::to_string(domain), kConfig, type, out, back, std::to_string(kCount)});
  Writer<ros_msg::CompressedImage> w(p, out, reliable_keep_all());
  Reader<ros_msg::CompressedImage> r(p, back, reliable_keep_all());
  ASSERT_TRUE(w.wait_for_readers(1, 20s)) << "peer did not match";
  ASSERT_TRUE(r.wait_for_writers(1, 20s));
  std::vector<std::vector<std::uint8_t>> sent;
  for (std::uint32_t i = 0; i < kCount; ++i) {
    auto s = make_image(i, 40'000);  // image-sized: fragmented over loopback
    sent.push_back(serialize(&sensor_msgs_msg_dds__CompressedImage__desc, &*s));
    w.write(*s);
  }
  std::vector<std::vector<std::uint8_t>> got;
  EXPECT_TRUE(test::take_until(
      r, sent.size(),
      [&](const auto& s) { got.push_back(serialize(&sensor_msgs_msg_dds__CompressedImage__desc, &s.data)); },
      "images from the peer", 20s));
  EXPECT_EQ(wait_peer(peer), 0);
  EXPECT_EQ(got, sent);
}

TEST(CrossProcess, IncompatibleQosIsReportedWithThePolicyName) {
  const int domain = test::unique_domain();
  Participant p(test::loopback(domain));
  const auto topic = test::unique_topic("incompatible");
  QosProfile rel;
  rel.reliability = Reliability::kReliable;
  Reader<msg::Header> r(p, topic, rel);
  const pid_t peer = spawn_peer({"offer", std::to_string(domain), kConfig, "encircle::msg::Header", topic,
                                 "best_effort", "3"});
  ASSERT_TRUE(test::wait_until([&] { return r.incompatible_qos().total_count > 0; },
                               "the requested-incompatible-QoS status", 20s));
  EXPECT_EQ(r.incompatible_qos().last_policy, "RELIABILITY");
  EXPECT_EQ(r.matched().current_count, 0);
  bool reported = false;
  for (const auto& e : p.take_events()) {
    if (e.kind == EndpointEventKind::kRequestedIncompatibleQos) {
      reported = true;
      EXPECT_EQ(e.policy, "RELIABILITY");
      EXPECT_EQ(e.topic, topic);
      EXPECT_NE(e.describe().find("RELIABILITY"), std::string::npos);
    }
  }
  EXPECT_TRUE(reported);
  EXPECT_EQ(wait_peer(peer), 0);
}

TEST(WaitSets, WakeAndGuardConditionsTrigger) {
  Participant p(test::loopback(test::unique_domain()));
  WaitSet ws(p);
  GuardCondition g(p);
  ws.attach(g.handle(), 7);
  EXPECT_TRUE(ws.wait(10ms).empty());
  g.set();
  EXPECT_EQ(ws.wait(1s), std::vector<dds_attach_t>{7});
  g.set(false);
  std::thread t([&] {
    std::this_thread::sleep_for(50ms);
    ws.wake();
  });
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_TRUE(ws.wait(10s).empty());  // woken, no token
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 5s);
  t.join();
}

TEST(Errors, FailedCallsNameTheCallAndTheEntity) {
  Participant p(test::loopback(test::unique_domain()));
  try {
    // An invalid topic name.
    Writer<msg::Header> w(p, "bad topic name with spaces ?*", QosProfile{});
    FAIL() << "expected DdsError";
  } catch (const DdsError& e) {
    EXPECT_EQ(e.call(), "dds_create_topic");
    EXPECT_NE(std::string(e.what()).find("bad topic name"), std::string::npos);
  }
}

TEST(Participants, MissingCycloneConfigIsAClearError) {
  ParticipantOptions o;
  o.domain_id = static_cast<dds_domainid_t>(test::unique_domain());
  o.cyclone_config = "/nonexistent/cyclone.xml";
  try {
    Participant p(o);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/cyclone.xml"), std::string::npos);
  }
}

TEST(Conversions, TimeAndPoses) {
  EXPECT_EQ(to_msg_time(Time{-1}).sec, -1);
  EXPECT_EQ(to_msg_time(Time{-1}).nanosec, 999'999'999u);
  EXPECT_EQ(from_msg_time(to_msg_time(Time{-1})).ns, -1);
  EXPECT_EQ(from_msg_time(to_msg_time(Time{1'500'000'000})).ns, 1'500'000'000);
  const auto pose = planar_pose(1.0, 2.0, 2.5);
  EXPECT_NEAR(yaw_of(pose.orientation), 2.5, 1e-12);
  const Eigen::Isometry3d T = to_eigen(pose);
  EXPECT_NEAR(T.translation().x(), 1.0, 1e-12);
  const auto back = to_pose(T);
  EXPECT_NEAR(yaw_of(back.orientation), 2.5, 1e-12);
}

// qos/cyclonedds-*.xml cap a serialised sample at 16 MiB (Internal/MaxSampleSize): a local writer
// cannot send a bigger one (dds_write fails, named), and one from a peer that has no such cap is
// dropped on arrival (Cyclone logs "dropping oversize") while the samples around it are
// delivered. Without the cap a peer can make every reader reassemble up to 2 GiB (issue 14).
TEST(DdsLimits, OversizeSamplesAreNeitherSentNorAccepted) {
  const int domain = test::unique_domain();
  Participant p(test::loopback(domain));
  const auto topic = test::unique_topic("big");
  Writer<ros_msg::CompressedImage> w(p, topic + "/local", reliable_keep_all());
  Reader<ros_msg::CompressedImage> local(p, topic + "/local", reliable_keep_all());
  ASSERT_TRUE(w.wait_for_readers(1, 5s));
  constexpr std::size_t kOver = (16u << 20) + 1024, kUnder = 1u << 20;
  try {
    w.write(*make_image(1, kOver));
    ADD_FAILURE() << "a 16 MiB + 1 KiB sample was written";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("dds_write"), std::string::npos) << e.what();
  }
  w.write(*make_image(2, kUnder));
  std::size_t got = 0;
  ASSERT_TRUE(test::take_until(
      local, 1, [&](const auto& s) { got = as_span(s.data.data).size(); }, "the 1 MiB sample"));
  EXPECT_EQ(got, kUnder);

  // A peer process whose config has no cap (the loopback config without the MaxSampleSize line).
  const std::string uncapped = (std::filesystem::temp_directory_path() /
                                ("encircle-uncapped-" + std::to_string(getpid()) + ".xml"))
                                   .string();
  {
    std::ifstream in(kConfig);
    std::ofstream out(uncapped);
    std::string line;
    bool dropped = false;
    while (std::getline(in, line)) {
      if (line.find("<MaxSampleSize>") != std::string::npos) {
        dropped = true;
        continue;
      }
      out << line << "\n";
    }
    ASSERT_TRUE(dropped) << kConfig << " has no MaxSampleSize";
  }
  Reader<ros_msg::CompressedImage> remote(p, topic + "/remote", reliable_keep_all());
  const pid_t peer = spawn_peer({"images", std::to_string(domain), uncapped, topic + "/remote",
                                 std::to_string(kUnder), std::to_string(kOver),
                                 std::to_string(kUnder + 1)});
  std::vector<std::size_t> sizes;
  EXPECT_TRUE(test::take_until(
      remote, 2, [&](const auto& s) { sizes.push_back(as_span(s.data.data).size()); },
      "the samples under the cap", 20s));
  EXPECT_EQ(wait_peer(peer), 0);
  test::drain(remote, [&](const auto& s) { sizes.push_back(as_span(s.data.data).size()); });
  EXPECT_EQ(sizes, (std::vector<std::size_t>{kUnder, kUnder + 1}));
  std::filesystem::remove(uncapped);
}

