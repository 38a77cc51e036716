// Silence timeout, resume and the sets formed over the live streams (encircle extension; see
// approximate_time_policy.hpp). Times in ms; cameras a, b, c.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "encircle/sync/approximate_time_sync.hpp"
#include "sync_test_util.hpp"

namespace encircle::sync::test {
namespace {

using Sync = ApproximateTimeSync<std::string>;

SyncOptions silence_after_ms(double timeout_ms) {
  SyncOptions o;
  o.silence_timeout = dur_ms(timeout_ms);
  return o;
}

std::vector<SyncEvent> of_kind(const std::vector<SyncEvent>& events, SyncEventKind kind) {
  std::vector<SyncEvent> out;
  for (const auto& e : events) {
    if (e.kind == kind) out.push_back(e);
  }
  return out;
}

// Three 10 Hz cameras, frame t arrives at t + 5 ms in the order a, b, c. Camera c delivers
// frames 0 and 100, then nothing until 700; timeout 250 ms.
class SilentCamera : public ::testing::Test {
 protected:
  Sync sync_{silence_after_ms(250), {"a", "b", "c"}};
  std::vector<LabelSet> sets_;
  std::vector<SyncEvent> events_;

  void frame(std::size_t stream, double t) {
    sync_.add(stream, ms(t), label(stream, t), ms(t + 5));
    for (const auto& s : sync_.poll()) sets_.push_back(labels(s));
    for (const auto& e : sync_.poll_events()) events_.push_back(e);
  }
};

TEST_F(SilentCamera, SetsKeepComingForTheLiveCameras) {
  // t = 0, 100: complete sets. At 205 and 305, a and b wait for c (heard last at 105).
  // At 405 (a400): 405 - 105 = 300 >= 250 and c's queue is empty -> c silent; the policy now
  // runs over {a, b}: {a200,b200} and {a300,b300} come out at once, then {a400,b400} at b400.
  for (double t : {0.0, 100.0}) {
    for (std::size_t s = 0; s < 3; ++s) frame(s, t);
  }
  ASSERT_EQ(sets_.size(), 2u);
  for (double t : {200.0, 300.0}) {
    frame(0, t);
    frame(1, t);
  }
  EXPECT_EQ(sets_.size(), 2u) << "before the timeout a and b wait for c";
  frame(0, 400);
  const std::vector<LabelSet> expected = {
      {"a0", "b0", "c0"}, {"a100", "b100", "c100"}, {"a200", "b200", "-"}, {"a300", "b300", "-"}};
  EXPECT_EQ(sets_, expected);
  frame(1, 400);
  ASSERT_EQ(sets_.size(), 5u);
  EXPECT_EQ(sets_.back(), (LabelSet{"a400", "b400", "-"}));
}

TEST_F(SilentCamera, SilentCameraIsReportedByEventQueryAndCounters) {
  for (double t : {0.0, 100.0}) {
    for (std::size_t s = 0; s < 3; ++s) frame(s, t);
  }
  for (double t : {200.0, 300.0, 400.0}) {
    frame(0, t);
    frame(1, t);
  }
  const auto silent = of_kind(events_, SyncEventKind::kStreamSilent);
  ASSERT_EQ(silent.size(), 1u);
  EXPECT_EQ(silent[0].stream, 2u);
  EXPECT_EQ(silent[0].now, ms(405));  // declared at the first call after 105 + 250
  EXPECT_EQ(sync_.state(2), StreamState::kSilent);
  EXPECT_EQ(sync_.missing_streams(), (std::vector<std::size_t>{2}));
  const SyncStats st = sync_.stats();
  EXPECT_EQ(st.streams[2].silent_episodes, 1u);
  EXPECT_EQ(st.incomplete_sets, 3u);  // {a200,b200} {a300,b300} {a400,b400}
}

TEST_F(SilentCamera, CameraRejoinsWhenItResumes) {
  // Up to t = 700 the sets lack c; {a700,b700} is published at b700 (705), before c700 arrives.
  // c700 (700 <= latest published stamp 700) is dropped as late, but it proves c is alive:
  // c rejoins at once (no candidate pending) and the next set waits for it: {a800,b800,c800}.
  for (double t = 0; t <= 900; t += 100) {
    frame(0, t);
    frame(1, t);
    if (t <= 100 || t >= 700) frame(2, t);
  }
  const std::vector<LabelSet> expected = {{"a0", "b0", "c0"},       {"a100", "b100", "c100"},
                                          {"a200", "b200", "-"},    {"a300", "b300", "-"},
                                          {"a400", "b400", "-"},    {"a500", "b500", "-"},
                                          {"a600", "b600", "-"},    {"a700", "b700", "-"},
                                          {"a800", "b800", "c800"}, {"a900", "b900", "c900"}};
  EXPECT_EQ(sets_, expected);
  const auto resumed = of_kind(events_, SyncEventKind::kStreamResumed);
  ASSERT_EQ(resumed.size(), 1u);
  EXPECT_EQ(resumed[0].stream, 2u);
  EXPECT_EQ(resumed[0].now, ms(705));
  EXPECT_EQ(sync_.state(2), StreamState::kLive);
  const SyncStats st = sync_.stats();
  EXPECT_EQ(st.streams[2].dropped_late, 1u);  // c700
  EXPECT_EQ(st.streams[2].emitted, 4u);       // c0 c100 c800 c900
  EXPECT_EQ(st.streams[2].received, 5u);
}

TEST_F(SilentCamera, ResumedFrameArrivingFirstJoinsTheSameSet) {
  // At t = 700 c arrives first: 700 > latest published stamp 600, so it is queued (joining).
  // It enters the policy when a700 and b700 are there and its head 700 <= latest live head 700.
  for (double t = 0; t <= 800; t += 100) {
    if (t == 700) frame(2, t);
    frame(0, t);
    frame(1, t);
    if (t <= 100 || t == 800) frame(2, t);
  }
  ASSERT_EQ(sets_.size(), 9u);
  EXPECT_EQ(sets_[6], (LabelSet{"a600", "b600", "-"}));
  EXPECT_EQ(sets_[7], (LabelSet{"a700", "b700", "c700"}));
  EXPECT_EQ(sets_[8], (LabelSet{"a800", "b800", "c800"}));
  EXPECT_EQ(sync_.stats().streams[2].dropped_late, 0u);
}

TEST(Silence, ResumingCameraWaitsUntilTheLiveSetsBeforeItsFirstFrameAreOut) {
  // 10 Hz; a and c arrive at t + 5, b lags at t + 150; timeout 250. c stops after c100 and is
  // declared silent at a400 (405 - 105 >= 250). c700 arrives at 705: 700 > latest published
  // stamp 500, so it is queued (joining), but the live heads are a600 and (b600 still on its way)
  // -> it waits. b600 (750): latest live head 600 < 700 -> {a600,b600,-} is published without
  // it. b700 (850): 700 <= 700 -> c enters: {a700,b700,c700}. Admitting c at once would have
  // made {a600,b600} lose to the later set and be dropped.
  Sync sync(silence_after_ms(250), {"a", "b", "c"});
  struct F {
    std::size_t s;
    double t;
    double now;
  };
  std::vector<F> frames;
  for (double t = 0; t <= 800; t += 100) {
    frames.push_back({0, t, t + 5});
    frames.push_back({1, t, t + 150});
    if (t <= 100 || t >= 700) frames.push_back({2, t, t + 5});
  }
  std::stable_sort(frames.begin(), frames.end(),
                   [](const F& x, const F& y) { return x.now < y.now; });
  std::vector<LabelSet> sets;
  for (const F& f : frames) {
    sync.add(f.s, ms(f.t), label(f.s, f.t), ms(f.now));
    for (const auto& set : sync.poll()) sets.push_back(labels(set));
  }
  const std::vector<LabelSet> expected = {
      {"a0", "b0", "c0"},    {"a100", "b100", "c100"}, {"a200", "b200", "-"},
      {"a300", "b300", "-"}, {"a400", "b400", "-"},    {"a500", "b500", "-"},
      {"a600", "b600", "-"}, {"a700", "b700", "c700"}, {"a800", "b800", "c800"}};
  EXPECT_EQ(sets, expected);
  EXPECT_EQ(sync.stats().streams[0].dropped_unmatched, 0u);
}

TEST(Silence, PendingCandidateIsPublishedWhenItsCameraFallsSilent) {
  // b0 at now 5, a10 at now 10: candidate {a10,b0}, pivot a; b0 moved to past, the set waits
  // for b's next frame (b8 would be better). Timeout 250: at tick(255), 255 - 5 >= 250 -> b's
  // next stamp is taken as +inf, the candidate is optimal and published; then b goes silent.
  // a alone then forms single-camera sets: a100 at now 300 -> {a100,-}.
  Sync sync(silence_after_ms(250), {"a", "b"});
  sync.add(1, ms(0), "b0", ms(5));
  sync.add(0, ms(10), "a10", ms(10));
  sync.tick(ms(254));
  EXPECT_TRUE(sync.poll().empty());
  sync.tick(ms(255));
  auto sets = sync.poll();
  ASSERT_EQ(sets.size(), 1u);
  EXPECT_EQ(labels(sets[0]), (LabelSet{"a10", "b0"}));
  EXPECT_EQ(sync.state(1), StreamState::kSilent);
  EXPECT_EQ(sync.state(0), StreamState::kLive);  // heard at 10: 245 < 250
  sync.add(0, ms(100), "a100", ms(300));
  sets = sync.poll();
  ASSERT_EQ(sets.size(), 1u);
  EXPECT_EQ(labels(sets[0]), (LabelSet{"a100", "-"}));
  EXPECT_EQ(sets[0].missing(), (std::vector<std::size_t>{1}));
  EXPECT_EQ(sets[0].spread(), Duration::zero());
}

TEST(Silence, TickDeclaresSilenceWithoutNewMessages) {
  // a, b at 10 Hz arriving at t + 5; c never delivers (timed from the first call, now 5).
  // tick(254): 249 < 250, nothing. tick(255): c silent; the three queued a/b pairs come out.
  Sync sync(silence_after_ms(250), {"a", "b", "c"});
  for (double t : {0.0, 100.0, 200.0}) {
    sync.add(0, ms(t), label(0, t), ms(t + 5));
    sync.add(1, ms(t), label(1, t), ms(t + 5));
  }
  sync.tick(ms(254));
  EXPECT_TRUE(sync.poll().empty());
  sync.tick(ms(255));
  std::vector<LabelSet> sets;
  for (const auto& s : sync.poll()) sets.push_back(labels(s));
  const std::vector<LabelSet> expected = {
      {"a0", "b0", "-"}, {"a100", "b100", "-"}, {"a200", "b200", "-"}};
  EXPECT_EQ(sets, expected);
  EXPECT_EQ(sync.missing_streams(), (std::vector<std::size_t>{2}));
  EXPECT_EQ(sync.state(0), StreamState::kLive);  // heard at 205
}

TEST(Silence, DisabledTimeoutWaitsForever) {
  // silence_timeout = Duration::max(): message_filters behaviour, no set without c.
  SyncOptions o;
  o.silence_timeout = Duration::max();
  Sync sync(o, {"a", "b", "c"});
  sync.add(0, ms(0), "a0", ms(0));
  sync.add(1, ms(0), "b0", ms(0));
  sync.tick(ms(1e9));
  EXPECT_TRUE(sync.poll().empty());
  EXPECT_TRUE(sync.missing_streams().empty());
}

TEST(Silence, QueuedCamerasAreDrainedBeforeBeingDeclaredSilent) {
  // a0 and c0 arrive at now 5, b never. tick(300): b (empty queue, 295 >= 250) goes silent;
  // a and c are not waited on (they hold a frame), so {a0,-,c0} is published; then their queues
  // are empty and they were heard at 5, so they go silent too: b first, then a and c.
  Sync sync(silence_after_ms(250), {"a", "b", "c"});
  sync.add(0, ms(0), "a0", ms(5));
  sync.add(2, ms(0), "c0", ms(5));
  sync.tick(ms(300));
  const auto sets = sync.poll();
  ASSERT_EQ(sets.size(), 1u);
  EXPECT_EQ(labels(sets[0]), (LabelSet{"a0", "-", "c0"}));
  const auto silent = of_kind(sync.poll_events(), SyncEventKind::kStreamSilent);
  ASSERT_EQ(silent.size(), 3u);
  EXPECT_EQ(silent[0].stream, 1u);
  EXPECT_EQ(silent[1].stream, 0u);
  EXPECT_EQ(silent[2].stream, 2u);
}

TEST(Silence, RejoiningFramesNotAfterPublishedSetsAreLate) {
  // b never delivers; a at 10 Hz arriving at t + 5, ticks at t + 50. At a300 (now 305)
  // b has been quiet since the first call (5) for 300 >= 250 ms: silent; a's queue drains as
  // {a0,-} {a100,-} {a200,-} {a300,-}. Latest published stamp: 300.
  // b250 at now 360: 250 <= 300 -> late, but b is alive: it rejoins (empty queue), and a400
  // (now 405) waits for it. b260 at 410: still <= 300 and b has not been in a set -> late.
  // b400 at 420 -> {a400,b400}: the rejoined frame lies after every earlier set.
  Sync sync(silence_after_ms(250), {"a", "b"});
  for (double t : {0.0, 100.0, 200.0, 300.0}) {
    sync.add(0, ms(t), label(0, t), ms(t + 5));
    sync.tick(ms(t + 50));
  }
  EXPECT_EQ(sync.poll().size(), 4u);
  EXPECT_FALSE(sync.add(1, ms(250), "b250", ms(360)));
  EXPECT_EQ(sync.state(1), StreamState::kLive);
  sync.add(0, ms(400), "a400", ms(405));
  EXPECT_FALSE(sync.add(1, ms(260), "b260", ms(410)));
  EXPECT_TRUE(sync.poll().empty()) << "a400 waits for the rejoined camera";
  EXPECT_TRUE(sync.add(1, ms(400), "b400", ms(420)));
  const auto sets = sync.poll();
  ASSERT_EQ(sets.size(), 1u);
  EXPECT_EQ(labels(sets[0]), (LabelSet{"a400", "b400"}));
  EXPECT_EQ(sync.stats().streams[1].dropped_late, 2u);
}

TEST(Silence, RejoinedCameraIsOrdinaryOnceItIsInASet) {
  // The kLate rule only holds until the resumed camera is part of a set. c never delivers at
  // first: silent at a300 (305 - 5 >= 250); {a0,b0,-} .. {a300,b300,-}. c400 arrives first at
  // 405 (400 > 300: queued) and joins {a400,b400,c400}. Then a500 b502 c501: candidate pivot b
  // (502); a600 makes it provably optimal ((600-502)*1.1 >= 502-500): {a500,b502,c501}, latest
  // stamp 502. c501.5 is earlier than 502 but c is an ordinary live camera now: kept.
  Sync sync(silence_after_ms(250), {"a", "b", "c"});
  for (double t : {0.0, 100.0, 200.0, 300.0}) {
    sync.add(0, ms(t), label(0, t), ms(t + 5));
    sync.add(1, ms(t), label(1, t), ms(t + 5));
  }
  EXPECT_EQ(sync.poll().size(), 4u);
  sync.add(2, ms(400), "c400", ms(405));
  sync.add(0, ms(400), "a400", ms(405));
  sync.add(1, ms(400), "b400", ms(405));
  sync.add(0, ms(500), "a500", ms(505));
  sync.add(2, ms(501), "c501", ms(506));
  sync.add(1, ms(502), "b502", ms(507));
  sync.add(0, ms(600), "a600", ms(605));
  std::vector<LabelSet> sets;
  for (const auto& set : sync.poll()) sets.push_back(labels(set));
  const std::vector<LabelSet> expected = {{"a400", "b400", "c400"}, {"a500", "b502", "c501"}};
  EXPECT_EQ(sets, expected);
  EXPECT_TRUE(sync.add(2, ms(501.5), "c501.5", ms(606)));
  EXPECT_EQ(sync.stats().streams[2].dropped_late, 0u);
}

TEST(Silence, CameraThatStaysQuietAfterRejoiningTimesOutAgain) {
  // As above up to b250 (late, rejoins at 360). Nothing more from b: a400 (405) waits; at
  // tick(610), 610 - 360 >= 250 -> silent again (second episode) and {a400,-} comes out.
  Sync sync(silence_after_ms(250), {"a", "b"});
  for (double t : {0.0, 100.0, 200.0, 300.0}) {
    sync.add(0, ms(t), label(0, t), ms(t + 5));
    sync.tick(ms(t + 50));
  }
  sync.poll();
  sync.add(1, ms(250), "b250", ms(360));
  sync.add(0, ms(400), "a400", ms(405));
  sync.tick(ms(609));
  EXPECT_TRUE(sync.poll().empty());
  sync.tick(ms(610));
  const auto sets = sync.poll();
  ASSERT_EQ(sets.size(), 1u);
  EXPECT_EQ(labels(sets[0]), (LabelSet{"a400", "-"}));
  EXPECT_EQ(sync.stats().streams[1].silent_episodes, 2u);
}

}  // namespace
}  // namespace encircle::sync::test

namespace encircle::sync::test {
namespace {

// Two 30 Hz cameras; b stops. Until b is declared silent (300 ms) a's queue overflows (10 held),
// which flags a as "has dropped" (message_filters: cannot be pivot until another stream is the
// latest head). Once a is the only live stream no other stream can ever be the latest head, so
// the flag must clear: every later frame of a is published as a set of its own (b missing).
TEST(Silence, LoneLiveCameraAfterQueueOverflowStillPublishes) {
  SyncOptions o;
  o.silence_timeout = dur_ms(300);
  ApproximateTimeSync<int> sync(o, {"a", "b"});
  int complete = 0, alone = 0;
  auto drain = [&] {
    for (const auto& s : sync.poll()) (s.complete() ? complete : alone)++;
  };
  double now = 1000;
  for (int k = 0; k < 20; ++k) {  // paired frames, b 4 ms after a
    sync.add(0, ms(33.0 * k), 0, ms(now += 5));
    sync.add(1, ms(33.0 * k + 4), 0, ms(now += 5));
    drain();
  }
  EXPECT_EQ(complete, 19);  // the last pair waits for a later frame to prove it optimal
  for (int k = 20; k < 60; ++k) {  // only a, every 20 ms of arrival time
    sync.add(0, ms(33.0 * k), 0, ms(now += 20));
    sync.tick(ms(now));
    drain();
  }
  EXPECT_EQ(sync.state(1), StreamState::kSilent);
  // a's frames from the overflow window are lost (queue overflow), the rest come out alone.
  EXPECT_GE(alone, 30);
  const auto st = sync.stats();
  EXPECT_GT(st.streams[0].dropped_queue_overflow, 0u);
  EXPECT_EQ(st.streams[0].received, st.streams[0].emitted + st.streams[0].dropped_queue_overflow +
                                        st.streams[0].dropped_unmatched + st.streams[0].pending);
}

}  // namespace
}  // namespace encircle::sync::test
