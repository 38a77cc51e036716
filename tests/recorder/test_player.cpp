// Player: the replay schedule (exact, with a fake pacing clock), damaged and invalid recordings,
// errors before anything is played, and the timing on a real clock with generous bounds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <mutex>
#include <thread>

#include "encircle/bag/bag_reader.hpp"
#include "encircle/core/check.hpp"
#include "encircle/dds/serialized.hpp"
#include "encircle/recorder/player.hpp"
#include "encircle/test/dds_test.hpp"
#include "recorder_test_util.hpp"

using namespace encircle;
using namespace encircle::test;
using namespace std::chrono_literals;

namespace {

constexpr Duration kWait = 15s;  // bound of every wait for DDS delivery

// Records every sleep target; time jumps to the target. Optionally requests a stop at the n-th
// sleep (that sleep then returns false).
class FakeClock final : public recorder::PacingClock {
 public:
  static constexpr Time kStart{1'000'000'000'000};
  Time now() override {
    std::lock_guard lock(mu_);
    return now_;
  }
  bool sleep_until(Time t, std::stop_token stop) override {
    std::lock_guard lock(mu_);
    sleeps_.push_back(t);
    now_ = std::max(now_, t);
    if (stop_at_ > 0 && sleeps_.size() == stop_at_) source_->request_stop();
    return !stop.stop_requested();
  }
  void stop_at(std::size_t n, std::stop_source* s) {
    stop_at_ = n;
    source_ = s;
  }
  std::vector<Duration> offsets() const {  // sleep targets relative to kStart
    std::lock_guard lock(mu_);
    std::vector<Duration> out;
    for (const auto& t : sleeps_) out.push_back(t - kStart);
    return out;
  }

 private:
  mutable std::mutex mu_;
  Time now_ = kStart;
  std::vector<Time> sleeps_;
  std::size_t stop_at_ = 0;
  std::stop_source* source_ = nullptr;
};

// Two topics; log times 5 s + {0, 100, 300, 350, 1000} ms alternating between them; publish
// times 0, 1, 1.5, 1.2, 2 s (one out of order, as a slow writer's sample would be).
std::filesystem::path schedule_bag() {
  const auto path = temp_bag("schedule");
  const std::int64_t log_ms[] = {0, 100, 300, 350, 1000};
  const std::int64_t pub_ms[] = {0, 1000, 1500, 1200, 2000};
  std::vector<BagMessageSpec> msgs;
  for (std::uint32_t i = 0; i < 5; ++i) {
    msgs.push_back({i % 2, Time{5'000'000'000LL + log_ms[i] * 1'000'000},
                    Time{pub_ms[i] * 1'000'000}, i % 2 ? truth_bytes(i) : estimate_bytes(i)});
  }
  write_bag(path, {{"rt/a", kEstimateType, ""}, {"rt/b", kTruthType, ""}}, msgs);
  return path;
}

std::vector<Duration> ms(std::initializer_list<std::int64_t> v) {
  std::vector<Duration> out;
  for (auto x : v) out.push_back(std::chrono::milliseconds(x));
  return out;
}

recorder::PlayerOptions options_for(const std::filesystem::path& path,
                                    std::shared_ptr<recorder::PacingClock> clock) {
  recorder::PlayerOptions o;
  o.input = path;
  o.clock = std::move(clock);
  o.drain_timeout = 0s;
  return o;
}

// 20 TargetEstimates 100 ms apart on rt/e, in chunks of 5; returns the end offsets of the chunks.
std::vector<std::uint64_t> chunked_bag(const std::filesystem::path& path,
                                       const std::string& topic) {
  std::vector<BagMessageSpec> msgs;
  for (std::uint32_t i = 0; i < 20; ++i) {
    msgs.push_back({0, Time{1'000'000'000LL + 100'000'000LL * i}, Time{7'000'000'000LL + i},
                    estimate_bytes(i)});
  }
  return write_bag(path, {{topic, kEstimateType, ""}}, msgs, 5);
}

// Plays `path` as fast as possible to one reader of `topic`; returns what the reader got.
std::vector<dds::SerializedSample> play_to_reader(const std::filesystem::path& path,
                                                  const std::string& topic,
                                                  recorder::PlaybackReport& report,
                                                  std::size_t expect) {
  dds::Participant p(loopback(unique_domain()));
  dds::SerializedReader r(p, topic, kEstimateType, reliable_keep_all());
  recorder::PlayerOptions o;
  o.input = path;
  o.as_fast_as_possible = true;
  o.wait_for_readers = 1;
  recorder::Player player(p, o);
  report = player.run();
  auto got = take_n(r, expect, kWait);
  for (auto& extra : take_n(r, 1, 200ms)) got.push_back(std::move(extra));  // nothing more may come
  return got;
}

void flip_byte(const std::filesystem::path& path, std::uint64_t offset) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(static_cast<std::streamoff>(offset));
  char c = 0;
  f.read(&c, 1);
  c = static_cast<char>(c ^ 0x5a);
  f.seekp(static_cast<std::streamoff>(offset));
  f.write(&c, 1);
}

}  // namespace

// Rate 2 halves every gap: log offsets {0, 100, 300, 350, 1000} ms -> sleeps at {0, 50, 150,
// 175, 500} ms after the first write; rate 0.5 doubles them: {0, 200, 600, 700, 2000} ms.
TEST(PlayerSchedule, FollowsLogTimesScaledByTheRate) {
  const auto path = schedule_bag();
  dds::Participant p(loopback(unique_domain()));
  for (const auto& [rate, expected] :
       {std::pair{2.0, ms({0, 50, 150, 175, 500})}, std::pair{0.5, ms({0, 200, 600, 700, 2000})}}) {
    auto clock = std::make_shared<FakeClock>();
    auto o = options_for(path, clock);
    o.rate = rate;
    recorder::Player player(p, o);
    const auto report = player.run();
    EXPECT_EQ(clock->offsets(), expected) << "rate " << rate;
    EXPECT_EQ(report.messages, 5u);
    EXPECT_EQ(report.loops, 1u);
    EXPECT_EQ(report.recording_span, 1000ms);
    EXPECT_EQ(report.max_lateness, 0ns);
    EXPECT_TRUE(report.clean());
  }
  std::filesystem::remove(path);
}

// Publish-time pacing follows the source timestamps {0, 1000, 1500, 1200, 2000} ms; the sample
// stamped 1.2 s comes after the one stamped 1.5 s in log order, so it is written at once, 0.3 s
// late by its own stamp.
TEST(PlayerSchedule, PublishTimePacingFollowsSourceTimestamps) {
  const auto path = schedule_bag();
  dds::Participant p(loopback(unique_domain()));
  auto clock = std::make_shared<FakeClock>();
  auto o = options_for(path, clock);
  o.pacing = recorder::PacingTime::kPublishTime;
  recorder::Player player(p, o);
  const auto report = player.run();
  EXPECT_EQ(clock->offsets(), ms({0, 1000, 1500, 1200, 2000}));
  EXPECT_EQ(report.max_lateness, 300ms);
  std::filesystem::remove(path);
}

// A lockstep recording holds simulation-stamped topics and wall-stamped status messages. Publish
// pacing follows the clock that is not the (wall) log clock: rt/sim, stamps 0, 1, 2 s -> sleeps at
// 0, 1000, 2000 ms. rt/status, stamped with its log time (~1.7e9 s), is on the log clock: it is
// written in log order without a sleep, and the report says so.
TEST(PlayerSchedule, PublishTimePacingWritesTopicsOnAnotherClockUnpaced) {
  const auto path = temp_bag("clocks");
  constexpr std::int64_t kWall = 1'700'000'000'000'000'000LL;
  auto wall = [&](std::int64_t ms) { return Time{kWall + ms * 1'000'000}; };
  write_bag(path, {{"rt/sim", kEstimateType, ""}, {"rt/status", kTruthType, ""}},
            {{0, wall(0), Time{0}, estimate_bytes(0)},
             {1, wall(100), wall(100), truth_bytes(0)},
             {0, wall(300), Time{1'000'000'000}, estimate_bytes(1)},
             {1, wall(400), wall(400), truth_bytes(1)},
             {0, wall(600), Time{2'000'000'000}, estimate_bytes(2)}});
  dds::Participant p(loopback(unique_domain()));
  auto clock = std::make_shared<FakeClock>();
  auto o = options_for(path, clock);
  o.pacing = recorder::PacingTime::kPublishTime;
  recorder::Player player(p, o);
  ASSERT_EQ(player.plan().warnings.size(), 1u);
  EXPECT_NE(player.plan().warnings[0].find("rt/status"), std::string::npos)
      << player.plan().warnings[0];
  const auto report = player.run();
  EXPECT_EQ(clock->offsets(), ms({0, 1000, 2000}));
  EXPECT_EQ(report.messages, 5u);
  EXPECT_EQ(report.recording_span, 2s);
  std::filesystem::remove(path);
}

TEST(PlayerSchedule, AsFastAsPossibleNeverSleeps) {
  const auto path = schedule_bag();
  dds::Participant p(loopback(unique_domain()));
  auto clock = std::make_shared<FakeClock>();
  auto o = options_for(path, clock);
  o.as_fast_as_possible = true;
  recorder::Player player(p, o);
  const auto report = player.run();
  EXPECT_TRUE(clock->offsets().empty());
  EXPECT_EQ(report.messages, 5u);
  std::filesystem::remove(path);
}

// Loop at rate 2: pass 1 sleeps at {0, 50, 150, 175, 500} ms; pass 2 starts where pass 1 ended
// (500 ms): {500, 550, 650, 675, 1000}; the 11th sleep (pass 3's first, at 1000 ms) writes, the
// 12th is stopped: 2 complete loops, 11 messages.
TEST(PlayerSchedule, LoopStartsOverWhereThePreviousPassEnded) {
  const auto path = schedule_bag();
  dds::Participant p(loopback(unique_domain()));
  auto clock = std::make_shared<FakeClock>();
  std::stop_source stop;
  clock->stop_at(12, &stop);
  auto o = options_for(path, clock);
  o.rate = 2.0;
  o.loop = true;
  recorder::Player player(p, o);
  const auto report = player.run(stop.get_token());
  const auto got = clock->offsets();
  ASSERT_EQ(got.size(), 12u);
  EXPECT_EQ(std::vector<Duration>(got.begin(), got.begin() + 11),
            ms({0, 50, 150, 175, 500, 500, 550, 650, 675, 1000, 1000}));
  EXPECT_EQ(report.loops, 2u);
  EXPECT_EQ(report.messages, 11u);
  EXPECT_TRUE(report.stopped);
  std::filesystem::remove(path);
}

// A recording cut inside its third chunk: the two complete chunks (messages 0..9) play, the cut
// is reported as damage.
TEST(PlayerDamage, TruncatedRecordingPlaysEveryCompleteChunk) {
  const auto path = temp_bag("cut");
  const auto topic = unique_topic("estimate");
  const auto ends = chunked_bag(path, topic);
  ASSERT_EQ(ends.size(), 4u);
  std::filesystem::resize_file(path, (ends[1] + ends[2]) / 2);
  recorder::PlaybackReport report;
  const auto got = play_to_reader(path, topic, report, 10);
  ASSERT_EQ(got.size(), 10u);
  for (std::uint32_t i = 0; i < 10; ++i) {
    EXPECT_EQ(got[i].bytes, estimate_bytes(i)) << i;
    EXPECT_EQ(got[i].source_timestamp, Time{7'000'000'000LL + i}) << i;
  }
  EXPECT_EQ(report.messages, 10u);
  ASSERT_FALSE(report.damage.empty());
  EXPECT_FALSE(report.clean());
  for (const auto& d : report.damage)
    std::cout << "damage at byte " << d.offset << ": " << d.what << "\n";
  std::filesystem::remove(path);
}

// One byte flipped inside the second chunk: its CRC fails, it is skipped, and the chunks before
// and after it play: messages 0..4 and 10..19.
TEST(PlayerDamage, CorruptChunkIsSkippedAndTheRestPlays) {
  const auto path = temp_bag("crc");
  const auto topic = unique_topic("estimate");
  const auto ends = chunked_bag(path, topic);
  flip_byte(path, (ends[0] + ends[1]) / 2);
  recorder::PlaybackReport report;
  const auto got = play_to_reader(path, topic, report, 15);
  ASSERT_EQ(got.size(), 15u);
  std::vector<std::uint32_t> expected;
  for (std::uint32_t i = 0; i < 20; ++i) {
    if (i < 5 || i >= 10) expected.push_back(i);
  }
  for (std::size_t k = 0; k < got.size(); ++k)
    EXPECT_EQ(got[k].bytes, estimate_bytes(expected[k])) << k;
  ASSERT_EQ(report.damage.size(), 1u);
  EXPECT_NE(report.damage[0].what.find("CRC"), std::string::npos) << report.damage[0].what;
  std::filesystem::remove(path);
}

// A sample that does not decode as its type is skipped and reported with its topic; the rest plays.
TEST(PlayerDamage, InvalidSampleIsSkippedAndReported) {
  const auto path = temp_bag("invalid");
  const auto topic = unique_topic("estimate");
  auto garbage = estimate_bytes(1);
  garbage.resize(12);
  write_bag(path, {{topic, kEstimateType, ""}},
            {{0, Time{1'000}, Time{1}, estimate_bytes(0)},
             {0, Time{2'000}, Time{2}, garbage},
             {0, Time{3'000}, Time{3}, estimate_bytes(2)}});
  recorder::PlaybackReport report;
  const auto got = play_to_reader(path, topic, report, 2);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].bytes, estimate_bytes(0));
  EXPECT_EQ(got[1].bytes, estimate_bytes(2));
  ASSERT_EQ(report.topics.size(), 1u);
  EXPECT_EQ(report.topics[0].messages, 2u);
  EXPECT_EQ(report.topics[0].invalid, 1u);
  ASSERT_EQ(report.errors.size(), 1u);
  EXPECT_NE(report.errors[0].find(topic), std::string::npos) << report.errors[0];
  EXPECT_FALSE(report.clean());
  std::filesystem::remove(path);
}

TEST(PlayerErrors, NotAnMcapFileIsAClearErrorNamingTheFile) {
  const auto path = temp_bag("text");
  std::ofstream(path) << "this is not a recording\n";
  dds::Participant p(loopback(unique_domain()));
  recorder::PlayerOptions o;
  o.input = path;
  try {
    recorder::Player player(p, o);
    FAIL() << "no error";
  } catch (const bag::BagError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

TEST(PlayerErrors, TopicNotInTheRecordingIsAnErrorListingWhatIs) {
  const auto path = schedule_bag();
  dds::Participant p(loopback(unique_domain()));
  recorder::PlayerOptions o;
  o.input = path;
  o.topics = {"rt/a", "rt/nope"};
  try {
    recorder::Player player(p, o);
    FAIL() << "no error";
  } catch (const InvalidArgument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("rt/nope"), std::string::npos) << what;
    EXPECT_NE(what.find("recorded: rt/a rt/b"), std::string::npos) << what;
  }
  std::filesystem::remove(path);
}

TEST(PlayerErrors, BadOptionsNameTheField) {
  recorder::PlayerOptions o;
  o.input = "x.mcap";
  o.rate = 0.0;
  try {
    o.validate();
    FAIL() << "no error";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("player.rate"), std::string::npos) << e.what();
  }
  o.rate = std::nan("");
  EXPECT_THROW(o.validate(), InvalidArgument);
}

// On the real clock: 9 samples 120 ms apart (0.96 s) replayed at rate 1 and rate 4 to a reader
// that notes when each arrives. The bounds are generous (a loaded 2-core machine delays single
// deliveries by tens of ms): the arrival span is 0.96 s and 0.24 s within [0.75, 1.6]x, the median
// gap 120 ms and 30 ms within [0.6, 1.5]x, so rate 4 is between 2.5 and 6.5 times faster.
TEST(PlayerTiming, RealClockGapsMatchTheRecordingAtRate1And4) {
  const auto path = temp_bag("timing");
  const auto topic = unique_topic("estimate");
  constexpr int kN = 9;
  constexpr std::int64_t kGapNs = 120'000'000;
  std::vector<BagMessageSpec> msgs;
  for (std::uint32_t i = 0; i < kN; ++i)
    msgs.push_back({0, Time{kGapNs * i + 1}, Time{i}, estimate_bytes(i)});
  write_bag(path, {{topic, kEstimateType, ""}}, msgs);

  auto measure = [&](double rate) {
    dds::Participant p(loopback(unique_domain()));
    dds::SerializedReader r(p, topic, kEstimateType, reliable_keep_all());
    std::vector<std::chrono::steady_clock::time_point> arrivals;
    std::jthread listener([&](std::stop_token st) {
      const auto deadline = std::chrono::steady_clock::now() + kWait;
      while (!st.stop_requested() && arrivals.size() < kN &&
             std::chrono::steady_clock::now() < deadline) {
        r.core().wait_for_data(5ms);
        for (std::size_t k = 0, n = r.take().size(); k < n; ++k)
          arrivals.push_back(std::chrono::steady_clock::now());
      }
    });
    recorder::PlayerOptions o;
    o.input = path;
    o.rate = rate;
    o.wait_for_readers = 1;
    recorder::Player player(p, o);
    const auto report = player.run();
    listener.join();
    EXPECT_EQ(report.messages, static_cast<std::uint64_t>(kN));
    std::cout << "rate " << rate << ": max lateness " << to_seconds(report.max_lateness) * 1e3
              << " ms\n";
    return arrivals;
  };
  auto check = [&](const std::vector<std::chrono::steady_clock::time_point>& a, double rate) {
    const double expected_gap = static_cast<double>(kGapNs) * 1e-9 / rate;
    const double expected_span = expected_gap * (kN - 1);
    const double span = std::chrono::duration<double>(a.back() - a.front()).count();
    std::vector<double> gaps;
    for (std::size_t i = 1; i < a.size(); ++i)
      gaps.push_back(std::chrono::duration<double>(a[i] - a[i - 1]).count());
    std::nth_element(gaps.begin(), gaps.begin() + gaps.size() / 2, gaps.end());
    const double median = gaps[gaps.size() / 2];
    std::cout << "rate " << rate << ": span " << span << " s (expected " << expected_span
              << "), median gap " << median << " s (expected " << expected_gap << ")\n";
    EXPECT_GE(span, 0.75 * expected_span);
    EXPECT_LE(span, 1.6 * expected_span);
    EXPECT_GE(median, 0.6 * expected_gap);
    EXPECT_LE(median, 1.5 * expected_gap);
    return span;
  };
  const auto a1 = measure(1.0);
  ASSERT_EQ(a1.size(), static_cast<std::size_t>(kN));
  const auto a4 = measure(4.0);
  ASSERT_EQ(a4.size(), static_cast<std::size_t>(kN));
  const double s1 = check(a1, 1.0);
  const double s4 = check(a4, 4.0);
  EXPECT_GT(s1 / s4, 2.5);
  EXPECT_LT(s1 / s4, 6.5);
  std::filesystem::remove(path);
}
