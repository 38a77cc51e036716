// The lockstep protocol's pieces on their own: the visibility rule of held samples, the clock
// master's ack ledger, and a clock master driving two clients whose executors are fakes (no
// components, no container), over DDS on a domain of the test's own.
#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <regex>
#include <set>
#include <thread>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/runtime/clock_master.hpp"
#include "encircle/runtime/lockstep_client.hpp"
#include "encircle/test/dds_test.hpp"

using namespace encircle;
using namespace encircle::runtime;
using namespace encircle::runtime::lockstep;
using namespace std::chrono_literals;

namespace {

constexpr std::int64_t kMs = 1'000'000;

dds::OwnedSample header(std::uint32_t seq) {
  dds::Sample<msg::Header> h;
  h->seq = seq;
  return dds::OwnedSample(dds::TypeSupport<msg::Header>::descriptor(), &h.get());
}

std::uint32_t seq_of(const HeldSamples::Held& h) {
  return static_cast<const msg::Header*>(h.sample.get())->seq;
}

}  // namespace

// Samples stamped 10, 20, 20, 30 ms. At t = 20 ms only the one written before 20 ms is visible;
// at t = 30 ms the two stamped 20 ms (in arrival order); the one stamped 30 ms stays held.
TEST(HeldSamples, ASampleBecomesVisibleAtTheFirstTickAfterItsTimestamp) {
  HeldSamples h;
  h.push(header(3), Time{30 * kMs});
  h.push(header(1), Time{20 * kMs});
  h.push(header(0), Time{10 * kMs});
  h.push(header(2), Time{20 * kMs});
  auto a = h.release(Time{20 * kMs}, std::nullopt);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(seq_of(a[0]), 0u);
  auto b = h.release(Time{30 * kMs}, std::nullopt);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(seq_of(b[0]), 1u);  // same timestamp: arrival order kept
  EXPECT_EQ(seq_of(b[1]), 2u);
  EXPECT_EQ(h.size(), 1u);
  EXPECT_EQ(h.superseded(), 0u);
}

// Five samples visible at once with keep_last 2: the newest two are delivered, three superseded.
TEST(HeldSamples, KeepLastDepthDeliversOnlyTheNewest) {
  HeldSamples h;
  for (std::uint32_t i = 0; i < 5; ++i) h.push(header(i), Time{static_cast<std::int64_t>(i) * kMs});
  const auto out = h.release(Time{10 * kMs}, std::size_t{2});
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(seq_of(out[0]), 3u);
  EXPECT_EQ(seq_of(out[1]), 4u);
  EXPECT_EQ(h.superseded(), 3u);
  EXPECT_TRUE(h.empty());
}

// The queue is bounded: samples stamped ahead of a clock that never reaches them are refused at
// kMaxHeldSamples with the numbers, not held without end; once released it takes samples again.
TEST(HeldSamples, TheQueueIsBounded) {
  HeldSamples h;
  for (std::size_t i = 0; i < HeldSamples::kMaxHeldSamples; ++i)
    h.push(header(static_cast<std::uint32_t>(i)),
           Time{(1000 + static_cast<std::int64_t>(i)) * kMs});
  try {
    h.push(header(0), Time{5000 * kMs});
    FAIL() << "sample " << HeldSamples::kMaxHeldSamples + 1 << " was held";
  } catch (const HeldSamples::HeldSamplesFull& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("10000 samples held"), std::string::npos) << what;
    EXPECT_NE(what.find("oldest stamped 1.000000 s, this one 5.000000 s"), std::string::npos)
        << what;
  }
  EXPECT_EQ(h.size(), HeldSamples::kMaxHeldSamples);
  EXPECT_EQ(h.release(Time{2000 * kMs}, std::nullopt).size(), 1000u);
  EXPECT_NO_THROW(h.push(header(1), Time{5000 * kMs}));
}

TEST(AckLedger, TracksJoinTicksAndWrittenTotals) {
  AckLedger l({"a", "b"});
  EXPECT_EQ(l.not_ready(), "a, b");
  l.record(Ack{"a", Ack::State::kReady, 0, Time{0}, "", {}});
  l.record(Ack{"intruder", Ack::State::kReady, 0, Time{0}, "", {}});  // not a host: ignored
  EXPECT_EQ(l.not_ready(), "b");
  l.record(Ack{"b", Ack::State::kReady, 0, Time{0}, "", {}});
  EXPECT_EQ(l.not_ready(), "");
  EXPECT_EQ(l.not_done(Time{0}), "a, b");
  l.record(Ack{"a", Ack::State::kTickDone, 1, Time{0}, "", {{"rt/x", 2}, {"rt/y", 1}}});
  l.record(Ack{"b", Ack::State::kTickDone, 1, Time{0}, "", {{"rt/x", 3}}});
  EXPECT_EQ(l.not_done(Time{0}), "");
  EXPECT_EQ(l.not_done(Time{10 * kMs}), "a, b");
  // Counts are cumulative per host: a later ack replaces the host's count, totals add hosts.
  l.record(Ack{"a", Ack::State::kTickDone, 2, Time{10 * kMs}, "", {{"rt/x", 4}}});
  EXPECT_EQ(l.totals(), (TopicCounts{{"rt/x", 7}, {"rt/y", 1}}));
  EXPECT_EQ(l.not_done(Time{10 * kMs}), "b");
  EXPECT_EQ(l.leaving_reason(), "");
  l.record(Ack{"b", Ack::State::kLeaving, 2, Time{10 * kMs}, "done", {}});
  l.record(Ack{"a", Ack::State::kLeaving, 3, Time{20 * kMs}, "later", {}});
  EXPECT_EQ(l.leaving_reason(), "b left: done");  // the first one to leave
}

// A host of may_leave that leaves is dropped: no longer waited for, not the run's end, its
// cumulative counts kept in the totals; a host outside may_leave still ends the run.
TEST(AckLedger, AHostThatMayLeaveIsDroppedNotTheEndOfTheRun) {
  AckLedger l({"a", "b", "c"}, {"b"});
  for (const char* h : {"a", "b", "c"}) l.record(Ack{h, Ack::State::kReady, 0, Time{0}, "", {}});
  l.record(Ack{"a", Ack::State::kTickDone, 1, Time{0}, "", {{"rt/x", 1}}});
  l.record(Ack{"b", Ack::State::kTickDone, 1, Time{0}, "", {{"rt/y", 5}}});
  l.record(Ack{"c", Ack::State::kTickDone, 1, Time{0}, "", {}});
  l.record(Ack{"b",
               Ack::State::kLeaving,
               2,
               Time{10 * kMs},
               "clock.leave_at 0.01 s reached",
               {{"rt/y", 6}}});
  EXPECT_EQ(l.leaving_reason(), "");
  EXPECT_EQ(l.hosts(), (std::set<std::string>{"a", "c"}));
  EXPECT_EQ(l.not_done(Time{10 * kMs}), "a, c");
  ASSERT_EQ(l.dropped().size(), 1u);
  EXPECT_EQ(l.dropped()[0].host, "b");
  EXPECT_EQ(l.dropped()[0].time, Time{10 * kMs});
  EXPECT_EQ(l.totals(), (TopicCounts{{"rt/x", 1}, {"rt/y", 6}}));  // what b wrote is awaited
  l.record(Ack{"b", Ack::State::kTickDone, 3, Time{20 * kMs}, "", {{"rt/y", 9}}});  // gone: ignored
  EXPECT_EQ(l.not_done(Time{10 * kMs}), "a, c");
  EXPECT_EQ(l.totals(), (TopicCounts{{"rt/x", 1}, {"rt/y", 6}}));
  l.record(Ack{"c", Ack::State::kLeaving, 2, Time{10 * kMs}, "failed", {}});
  EXPECT_EQ(l.leaving_reason(), "c left: failed");
}

// Peer mode is announced in READY: the master stops ticking after the first tick only when every
// host (of those still in the run) is in peer mode.
TEST(AckLedger, AllPeerOnlyWhenEveryHostSaidSoInItsReady) {
  AckLedger l({"a", "b"});
  EXPECT_FALSE(l.all_peer());
  Ack ready_a{"a", Ack::State::kReady, 0, Time{0}, "", {}};
  ready_a.peer = true;
  l.record(ready_a);
  EXPECT_FALSE(l.all_peer());  // b has not said it
  l.record(Ack{"b", Ack::State::kReady, 0, Time{0}, "", {}});
  EXPECT_FALSE(l.all_peer());  // b is ready, not in peer mode
  Ack ready_b = ready_a;
  ready_b.client = "b";
  l.record(ready_b);  // a READY again (re-sent until the first tick) may carry it
  EXPECT_TRUE(l.all_peer());
  Ack ready_x = ready_a;
  ready_x.client = "intruder";
  l.record(ready_x);
  EXPECT_TRUE(l.all_peer());  // not a host: ignored
}

namespace {

/// An executor without components: writes one sample per tick on rt/x (host "w"), or reads rt/x
/// and reports as received whatever `received` says (host "r").
struct FakeHost : LockstepHost {
  std::string name;
  std::atomic<std::uint64_t>* shared = nullptr;  // w: written so far; r: what arrived
  bool writes = false;
  bool starve = false;  // r: never report anything as received
  Time end_at{INT64_MAX};
  std::vector<std::int64_t> ticks_ms;

  std::string unmatched_ports() override { return ""; }
  std::vector<const dds::ReaderCore*> readers() override { return {}; }
  TopicCounts take_inputs() override {
    if (writes) return {};
    return {{"rt/x", starve ? 0 : shared->load()}};
  }
  void run_tick(Time t) override {
    ticks_ms.push_back(t.ns / kMs);
    if (writes) ++*shared;
  }
  TopicCounts written() override {
    if (!writes) return {};
    return {{"rt/x", shared->load()}};
  }
  std::string end_of_run(Time t) override { return t >= end_at ? "duration reached" : ""; }
};

// The protocol without lookahead (the Lookahead tests below set it).
ClockSpec spec(Duration tick_timeout) {
  ClockSpec s;
  s.mode = ClockMode::kLockstep;
  s.step = 10ms;
  s.master = "w";
  s.join_timeout = 20s;
  s.tick_timeout = tick_timeout;
  s.lookahead = false;
  return s;
}

struct Outcome {
  ClientResult w, r;
  StopRequest stop_w, stop_r, stop_master;
  std::string master_error;
};

/// Which clients get the deployment's hosts (and so may go into peer mode).
struct Peers {
  bool w = false, r = false;
};

void run(Outcome& out, FakeHost& w, FakeHost& r, const ClockSpec& s, int domain, Peers peers = {}) {
  dds::Participant pm(test::loopback(domain)), pw(test::loopback(domain)),
      pr(test::loopback(domain));
  const std::set<std::string> hosts = {"w", "r"};
  LockstepClient cw(pw, "w", s, peers.w ? hosts : std::set<std::string>{}),
      cr(pr, "r", s, peers.r ? hosts : std::set<std::string>{});
  std::thread tw([&] { out.w = cw.run(w, out.stop_w); });
  std::thread tr([&] { out.r = cr.run(r, out.stop_r); });
  {
    ClockMaster m(pm, s, {"w", "r"});
    try {
      m.run(out.stop_master);
    } catch (const std::exception& e) {
      out.master_error = e.what();
    }
  }  // the master's writers go: a client still waiting sees "clock master left"
  tw.join();
  tr.join();
}

}  // namespace

// The writer ends the run after the tick at 100 ms: both hosts ran ticks 0, 10, ..., 100 ms, in
// order, the reader never lacked an input the ticks announced, and the master ended cleanly.
TEST(ClockMaster, DrivesTwoClientsTickByTickUntilOneLeaves) {
  std::atomic<std::uint64_t> written{0};
  FakeHost w, r;
  w.name = "w", w.shared = &written, w.writes = true, w.end_at = Time{100 * kMs};
  r.name = "r", r.shared = &written;
  Outcome out;
  run(out, w, r, spec(20s), test::unique_domain());
  EXPECT_EQ(out.master_error, "");
  EXPECT_FALSE(out.w.failed);
  EXPECT_FALSE(out.r.failed);
  std::vector<std::int64_t> expected;
  for (int k = 0; k <= 10; ++k) expected.push_back(10 * k);
  EXPECT_EQ(w.ticks_ms, expected);
  EXPECT_EQ(r.ticks_ms, expected);
  EXPECT_EQ(out.w.ticks, 11u);
  EXPECT_EQ(out.stop_w.reason(), "duration reached");
  EXPECT_EQ(written.load(), 11u);
}

// The reader's inputs never arrive: the tick after the writer's first sample announces rt/x = 1,
// the reader gives up after the tick timeout naming the topic and the counts, and leaves.
TEST(ClockMaster, AClientWhoseInputsDoNotArriveFailsNamingTheTopic) {
  std::atomic<std::uint64_t> written{0};
  FakeHost w, r;
  w.name = "w", w.shared = &written, w.writes = true;
  r.name = "r", r.shared = &written, r.starve = true;
  Outcome out;
  run(out, w, r, spec(1s), test::unique_domain());
  EXPECT_TRUE(out.r.failed);
  EXPECT_NE(out.stop_r.reason().find("tick 1: inputs written at the previous tick did not arrive"),
            std::string::npos)
      << out.stop_r.reason();
  EXPECT_NE(out.stop_r.reason().find("rt/x 0/1"), std::string::npos) << out.stop_r.reason();
  EXPECT_EQ(r.ticks_ms, std::vector<std::int64_t>{0});
}

// Deterministic dropout (issue 13): the reader host may leave and leaves by clock.leave_at after
// its tick at 50 ms; the master drops it and goes on ticking the writer until the writer ends the
// run at 100 ms, without an error and without waiting for the departed host.
TEST(ClockMaster, AHostThatMayLeaveLeavesAtItsTimeAndTheRunGoesOn) {
  std::atomic<std::uint64_t> written{0};
  FakeHost w, r;
  w.name = "w", w.shared = &written, w.writes = true, w.end_at = Time{100 * kMs};
  r.name = "r", r.shared = &written;
  ClockSpec s = spec(20s);
  s.may_leave = {"r"};
  s.leave_at = {{"r", 50ms}};
  Outcome out;
  run(out, w, r, s, test::unique_domain());
  EXPECT_EQ(out.master_error, "");
  EXPECT_FALSE(out.w.failed);
  EXPECT_FALSE(out.r.failed);
  std::vector<std::int64_t> to50, to100;
  for (int k = 0; k <= 10; ++k) (k <= 5 ? to50 : to100).push_back(10 * k);
  to100.insert(to100.begin(), to50.begin(), to50.end());
  EXPECT_EQ(r.ticks_ms, to50);
  EXPECT_EQ(w.ticks_ms, to100);
  EXPECT_EQ(out.stop_r.reason(), "clock.leave_at 0.05 s reached");
  EXPECT_EQ(out.stop_w.reason(), "duration reached");
}

// Peer mode (both hosts read each other's acks): the same ticks in the same order as with the
// master's ticks, every tick after the first started from the acks (the master, seeing both hosts
// in peer mode, sent only the first), the reader never lacking an input, and the reader ending
// at the writer's last tick because it read the writer's LEAVING ack.
TEST(PeerMode, BothHostsTickEachOtherFromTheirAcks) {
  std::atomic<std::uint64_t> written{0};
  FakeHost w, r;
  w.name = "w", w.shared = &written, w.writes = true, w.end_at = Time{100 * kMs};
  r.name = "r", r.shared = &written;
  ClockSpec s = spec(20s);
  s.peer_acks = true;  // two hosts: off by default
  Outcome out;
  run(out, w, r, s, test::unique_domain(), Peers{true, true});
  EXPECT_EQ(out.master_error, "");
  EXPECT_FALSE(out.w.failed);
  EXPECT_FALSE(out.r.failed);
  EXPECT_TRUE(out.w.peer_mode);
  EXPECT_TRUE(out.r.peer_mode);
  std::vector<std::int64_t> expected;
  for (int k = 0; k <= 10; ++k) expected.push_back(10 * k);
  EXPECT_EQ(w.ticks_ms, expected);
  EXPECT_EQ(r.ticks_ms, expected);
  EXPECT_EQ(out.w.peer_ticks, 10u);  // ticks 10 ... 100 ms
  EXPECT_EQ(out.r.peer_ticks, 10u);
  EXPECT_EQ(out.stop_w.reason(), "duration reached");
  EXPECT_EQ(out.stop_r.reason(), "w left: duration reached");
  EXPECT_EQ(written.load(), 11u);
}

// A host whose acks cannot reach every host (here w reads none: e.g. a secured deployment that
// grants it no subscription to the acks) keeps r out of peer mode too (r's writer does not match
// every host's reader within the wait): both follow the master's ticks and run the same ticks.
TEST(PeerMode, AHostWhoseAcksCannotReachEveryHostFallsBackToTheMastersTicks) {
  std::atomic<std::uint64_t> written{0};
  FakeHost w, r;
  w.name = "w", w.shared = &written, w.writes = true, w.end_at = Time{100 * kMs};
  r.name = "r", r.shared = &written;
  ClockSpec s = spec(20s);
  s.peer_acks = true;
  Outcome out;
  run(out, w, r, s, test::unique_domain(), Peers{false, true});
  EXPECT_EQ(out.master_error, "");
  EXPECT_FALSE(out.w.failed);
  EXPECT_FALSE(out.r.failed);
  EXPECT_FALSE(out.w.peer_mode);
  EXPECT_FALSE(out.r.peer_mode);
  EXPECT_EQ(out.r.peer_ticks, 0u);
  std::vector<std::int64_t> expected;
  for (int k = 0; k <= 10; ++k) expected.push_back(10 * k);
  EXPECT_EQ(w.ticks_ms, expected);
  EXPECT_EQ(r.ticks_ms, expected);
  EXPECT_EQ(out.stop_r.reason(), "clock master left");
}

// clock.peer_acks unset with two hosts, or false: the master's ticks only, even with the hosts
// given.
TEST(PeerMode, PeerAcksFalseTurnsItOff) {
  std::atomic<std::uint64_t> written{0};
  FakeHost w, r;
  w.name = "w", w.shared = &written, w.writes = true, w.end_at = Time{50 * kMs};
  r.name = "r", r.shared = &written;
  for (const std::optional<bool> setting : {std::optional<bool>{}, std::optional<bool>{false}}) {
    written = 0;
    w.ticks_ms.clear(), r.ticks_ms.clear();
    ClockSpec s = spec(20s);
    s.peer_acks = setting;
    Outcome out;
    run(out, w, r, s, test::unique_domain(), Peers{true, true});
    EXPECT_FALSE(out.w.peer_mode);
    EXPECT_FALSE(out.r.peer_mode);
    EXPECT_EQ(out.r.peer_ticks, 0u);
    EXPECT_EQ(r.ticks_ms, (std::vector<std::int64_t>{0, 10, 20, 30, 40, 50}));
    EXPECT_EQ(out.stop_r.reason(), "clock master left");
  }
}

// One host (a deployment merged into one process): peer mode by default, the host's own ack
// starts its next tick; the master, seeing it in peer mode, sends only the first tick.
TEST(PeerMode, IsTheDefaultForADeploymentOfOneHost) {
  std::atomic<std::uint64_t> written{0};
  FakeHost w;
  w.name = "w", w.shared = &written, w.writes = true, w.end_at = Time{100 * kMs};
  const int domain = test::unique_domain();
  dds::Participant pm(test::loopback(domain)), pw(test::loopback(domain));
  const ClockSpec s = spec(20s);
  LockstepClient cw(pw, "w", s, {"w"});
  ClientResult res;
  StopRequest stop_w, stop_m;
  std::thread tw([&] { res = cw.run(w, stop_w); });
  std::string master_error;
  {
    ClockMaster m(pm, s, {"w"});
    try {
      m.run(stop_m);
    } catch (const std::exception& e) {
      master_error = e.what();
    }
  }
  tw.join();
  EXPECT_EQ(master_error, "");
  EXPECT_FALSE(res.failed);
  EXPECT_TRUE(res.peer_mode);
  EXPECT_EQ(res.peer_ticks, 10u);
  std::vector<std::int64_t> expected;
  for (int k = 0; k <= 10; ++k) expected.push_back(10 * k);
  EXPECT_EQ(w.ticks_ms, expected);
  EXPECT_EQ(stop_w.reason(), "duration reached");
}

// In peer mode a starved input is still named, and the other host learns of the failure from the
// LEAVING ack.
TEST(PeerMode, InputsThatDoNotArriveAreNamed) {
  std::atomic<std::uint64_t> written{0};
  FakeHost w, r;
  w.name = "w", w.shared = &written, w.writes = true;
  r.name = "r", r.shared = &written, r.starve = true;
  ClockSpec s = spec(1s);
  s.peer_acks = true;
  Outcome out;
  run(out, w, r, s, test::unique_domain(), Peers{true, true});
  EXPECT_TRUE(out.r.failed);
  EXPECT_NE(out.stop_r.reason().find("tick 1: inputs written at the previous tick did not arrive"),
            std::string::npos)
      << out.stop_r.reason();
  // 0/1, or 0/2 when w's ack of tick 1 (it had r's ack of tick 0) was in first: a count may
  // include what was written during the tick itself, held back by its timestamp anyway.
  EXPECT_TRUE(std::regex_search(out.stop_r.reason(), std::regex("rt/x 0/[12]$")))
      << out.stop_r.reason();
  EXPECT_EQ(r.ticks_ms, std::vector<std::int64_t>{0});
  // w had r's ack of tick 0, so it ran tick 1; r's LEAVING (instead of its ack of tick 1) ended
  // w's run there.
  EXPECT_EQ(w.ticks_ms, (std::vector<std::int64_t>{0, 10}));
  EXPECT_EQ(out.stop_w.reason().rfind("r left: tick 1: inputs", 0), 0u) << out.stop_w.reason();
}

// A host of may_leave leaving at its time is dropped by the other host's own ledger: it goes on
// alone, from its own acks, until its own end.
TEST(PeerMode, AHostThatMayLeaveIsDroppedByThePeers) {
  std::atomic<std::uint64_t> written{0};
  FakeHost w, r;
  w.name = "w", w.shared = &written, w.writes = true, w.end_at = Time{100 * kMs};
  r.name = "r", r.shared = &written;
  ClockSpec s = spec(20s);
  s.peer_acks = true;
  s.may_leave = {"r"};
  s.leave_at = {{"r", 50ms}};
  Outcome out;
  run(out, w, r, s, test::unique_domain(), Peers{true, true});
  EXPECT_EQ(out.master_error, "");
  EXPECT_FALSE(out.w.failed);
  EXPECT_FALSE(out.r.failed);
  EXPECT_TRUE(out.w.peer_mode);
  std::vector<std::int64_t> all;
  for (int k = 0; k <= 10; ++k) all.push_back(10 * k);
  EXPECT_EQ(r.ticks_ms, (std::vector<std::int64_t>{0, 10, 20, 30, 40, 50}));
  EXPECT_EQ(w.ticks_ms, all);
  EXPECT_EQ(out.w.peer_ticks, 10u);
  EXPECT_EQ(out.stop_r.reason(), "clock.leave_at 0.05 s reached");
  EXPECT_EQ(out.stop_w.reason(), "duration reached");
}

// ------------------------------------------------------------------------------- lookahead

namespace {

Ack ready(const std::string& host, TopicCounts written, std::set<std::string> reads,
          std::set<std::string> writing = {}, std::set<std::string> stopping = {}) {
  Ack a{host, Ack::State::kReady, 0, Time{0}, "", std::move(written)};
  a.peer = true;
  a.lookahead = true;
  a.reads = std::move(reads);
  a.writing_inputs = std::move(writing);
  a.stopping_inputs = std::move(stopping);
  return a;
}

Ack done(const std::string& host, std::int64_t tick, TopicCounts written, std::int64_t next_write,
         std::int64_t next_stop = kNever) {
  Ack a{host, Ack::State::kTickDone, static_cast<std::uint64_t>(tick + 1), Time{tick * 10 * kMs},
        "",   std::move(written)};
  a.next_write = next_write;
  a.next_stop = next_stop;
  return a;
}

}  // namespace

// The grants, by hand. a writes rt/x at every tick; b relays it (a callback that may write) to
// rt/z, which c reads. A tick j needs every sample written up to j-1 (visible at the tick after).
TEST(Lookahead, GrantsFollowTheWritersNextWritesAndTheCallbacksThatMayWrite) {
  AckLedger l({"a", "b", "c"}, {}, 10ms);
  l.record(ready("a", {{"rt/x", 0}}, {}));
  l.record(ready("b", {{"rt/z", 0}}, {"rt/x"}, {"rt/x"}));
  l.record(ready("c", {}, {"rt/z"}));
  ASSERT_TRUE(l.all_lookahead());
  // READY: every timer starts at tick 0, so nobody runs past tick 0 on its own.
  EXPECT_EQ(l.grant("b"), 0);
  EXPECT_EQ(l.grant("c"), 0);
  l.record(done("a", 3, {{"rt/x", 4}}, 4));
  l.record(done("b", 0, {{"rt/z", 1}}, kNever));
  l.record(done("c", 0, {}, kNever));
  // b: a finished 3 and writes next at 4, so b has everything for ticks up to 4.
  EXPECT_EQ(l.grant("b"), 4);
  // c: b may still receive a's samples of ticks 0-3 and relay them from tick 1 on: c may run 1.
  EXPECT_EQ(l.grant("c"), 1);
  // Nobody can end the run (no stop anywhere) and a reads nothing: a runs freely.
  EXPECT_EQ(l.grant("a"), kNever);
  // b's ack of tick 4 lets c on (the ack is worth sending); c's lets nobody on.
  AckLedger::HostState b4 = l.state_of("b");
  b4.done = 4;
  b4.horizon = {kNever, kNever};
  EXPECT_TRUE(l.ack_unblocks("b", b4));
  AckLedger::HostState c1 = l.state_of("c");
  c1.done = 1;
  EXPECT_FALSE(l.ack_unblocks("c", c1));
  l.record(done("b", 4, {{"rt/z", 5}}, kNever));
  // b is past a (a finished 3): b relays next when a writes at 4, delivered at 5.
  EXPECT_EQ(l.grant("c"), 5);
  EXPECT_EQ(l.holding_back("c"), "b (finished tick 4)");
}

// The same deployment with b's callback declared Delivery::kNoWrite: b writes only from its
// timers (none here), so c never waits for it; and a host that may end the run holds everyone
// back at its next stop, unless it is of may_leave.
TEST(Lookahead, NoWriteCallbacksAndStopsBoundTheGrants) {
  for (const bool c_may_leave : {false, true}) {
    SCOPED_TRACE(c_may_leave);
    AckLedger l({"a", "b", "c"}, c_may_leave ? std::set<std::string>{"c"} : std::set<std::string>{},
                10ms);
    l.record(ready("a", {{"rt/x", 0}}, {}));
    l.record(ready("b", {{"rt/z", 0}}, {"rt/x"}));  // no writing inputs
    l.record(ready("c", {}, {"rt/z"}));
    l.record(done("a", 3, {{"rt/x", 4}}, 4));
    l.record(done("b", 0, {{"rt/z", 1}}, kNever));
    l.record(done("c", 0, {}, kNever, 7));  // c may end the run at tick 7 (a timer, its duration)
    EXPECT_EQ(l.grant("c"), kNever);
    EXPECT_EQ(l.grant("a"), c_may_leave ? kNever : 7);
    EXPECT_EQ(l.grant("b"), c_may_leave ? 4 : 4);
  }
}

// Hosts holding each other back: after tick 0 each one's READY still bounds the others at 0.
// No single ack lets another host on while the rest still say READY, yet each ack raises what
// its host lets the others run — so each is sent (were they judged by the grants alone, every
// host would wait for the others' acks for ever; seen in the paper's run).
TEST(Lookahead, HostsHoldingEachOtherBackStillAck) {
  AckLedger l({"a", "b", "c"}, {}, 10ms);
  l.record(ready("a", {{"rt/x", 0}}, {"rt/y"}));
  l.record(ready("b", {{"rt/y", 0}}, {"rt/x"}));
  l.record(ready("c", {}, {"rt/x", "rt/y"}));
  for (const char* h : {"a", "b", "c"}) {
    AckLedger::HostState now = l.state_of(h);
    now.done = 0;
    now.horizon = {1, 1};
    EXPECT_TRUE(l.ack_unblocks(h, now)) << h;
    // Nothing changed since its last ack: nothing to send.
    EXPECT_FALSE(l.ack_unblocks(h, l.state_of(h))) << h;
  }
  EXPECT_EQ(l.grant("c"), 0);
  EXPECT_EQ(l.holding_back("c"), "a (finished tick -1), b (finished tick -1)");
}

// A host that ends the run (not of may_leave) left after tick 6: nobody runs past 6.
TEST(Lookahead, AHostThatEndsTheRunCapsEveryGrantAtItsLastTick) {
  AckLedger l({"a", "b"}, {}, 10ms);
  l.record(ready("a", {{"rt/x", 0}}, {}));
  l.record(ready("b", {}, {}));
  l.record(done("b", 2, {}, kNever));
  EXPECT_EQ(l.grant("b"), 0);  // a: READY, its timers start at 0
  Ack leaving{"a", Ack::State::kLeaving, 7, Time{60 * kMs}, "duration reached", {{"rt/x", 7}}};
  l.record(leaving);
  EXPECT_EQ(l.grant("b"), 6);
  EXPECT_EQ(l.end_tick(), 6);
  EXPECT_EQ(l.leaving_reason(), "a left: duration reached");
}

namespace {

/// Two executors sharing a log of the ticks at which each wrote (the fakes' "samples"; every
/// sample arrives at once). "w" writes rt/x at every tick, slowly; "r" writes rt/y from a timer
/// every 5 ticks (slowly too) and never ends the run. At every tick each records how many of the
/// other's samples were visible (written at an earlier tick): lookahead that lets a host run a
/// tick before every sample it should see was written shows here as a smaller count.
struct Shared {
  std::mutex mu;
  std::vector<std::int64_t> x, y;  // ticks at which w / r wrote
};

struct LogHost : LockstepHost {
  Shared* shared = nullptr;
  bool is_w = false;
  std::int64_t end_tick = 10;
  std::vector<std::int64_t> seen;  // per tick: the other's samples visible
  std::vector<std::int64_t> ticks;

  std::string unmatched_ports() override { return ""; }
  std::vector<const dds::ReaderCore*> readers() override { return {}; }
  TopicCounts take_inputs() override {
    std::lock_guard lk(shared->mu);
    return is_w ? TopicCounts{{"rt/y", shared->y.size()}} : TopicCounts{{"rt/x", shared->x.size()}};
  }
  void run_tick(Time t) override {
    const std::int64_t k = t.ns / (10 * kMs);
    ticks.push_back(k);
    {
      std::lock_guard lk(shared->mu);
      const auto& other = is_w ? shared->y : shared->x;
      seen.push_back(
          std::count_if(other.begin(), other.end(), [k](std::int64_t i) { return i < k; }));
    }
    if (!is_w && k % 5 != 0) return;
    std::this_thread::sleep_for(is_w ? 2ms : 20ms);  // the work before the write
    std::lock_guard lk(shared->mu);
    (is_w ? shared->x : shared->y).push_back(k);
  }
  TopicCounts written() override {
    std::lock_guard lk(shared->mu);
    return is_w ? TopicCounts{{"rt/x", shared->x.size()}} : TopicCounts{{"rt/y", shared->y.size()}};
  }
  std::string end_of_run(Time t) override {
    return is_w && t.ns >= end_tick * 10 * kMs ? "duration reached" : "";
  }
  Upcoming upcoming(Time t) override {
    const std::int64_t k = t.ns / (10 * kMs);
    if (is_w) return {Time{(k + 1) * 10 * kMs}, Time{(k + 1) * 10 * kMs}};
    return {Time{(k / 5 + 1) * 50 * kMs}, Time{INT64_MAX}};
  }
  std::set<std::string> writing_inputs() override { return {}; }
  std::set<std::string> stopping_inputs() override { return {}; }
};

}  // namespace

// Lookahead end to end over DDS: w runs up to r's next write (r's timer) without waiting for r,
// r follows w tick by tick; both run ticks 0-10 and each saw at every tick exactly the other's
// samples written before it — r: k of w's, w: those of r's ticks 0, 5, 10 before k. Far fewer
// acks than ticks.
TEST(Lookahead, HostsRunAheadOnlyWhereNoSampleCanBeMissed) {
  Shared shared;
  LogHost w, r;
  w.shared = &shared, w.is_w = true;
  r.shared = &shared;
  ClockSpec s = spec(20s);
  s.lookahead = std::nullopt;  // the default: on
  const int domain = test::unique_domain();
  dds::Participant pm(test::loopback(domain)), pw(test::loopback(domain)),
      pr(test::loopback(domain));
  const std::set<std::string> hosts = {"w", "r"};
  LockstepClient cw(pw, "w", s, hosts), cr(pr, "r", s, hosts);
  ClientResult rw, rr;
  StopRequest sw, sr, sm;
  std::thread tw([&] { rw = cw.run(w, sw); });
  std::thread tr([&] { rr = cr.run(r, sr); });
  std::string master_error;
  {
    ClockMaster m(pm, s, hosts);
    try {
      m.run(sm);
    } catch (const std::exception& e) {
      master_error = e.what();
    }
  }
  tw.join();
  tr.join();
  EXPECT_EQ(master_error, "");
  EXPECT_FALSE(rw.failed);
  EXPECT_FALSE(rr.failed);
  EXPECT_TRUE(rw.lookahead);
  EXPECT_TRUE(rr.lookahead);
  const std::vector<std::int64_t> all = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  EXPECT_EQ(w.ticks, all);
  EXPECT_EQ(r.ticks, all);
  std::vector<std::int64_t> r_sees, w_sees;
  for (std::int64_t k = 0; k <= 10; ++k) {
    r_sees.push_back(k);
    w_sees.push_back((k + 4) / 5);
  }
  EXPECT_EQ(r.seen, r_sees);
  EXPECT_EQ(w.seen, w_sees);
  EXPECT_EQ(sw.reason(), "duration reached");
  EXPECT_EQ(sr.reason(), "w left: duration reached");
  EXPECT_LT(rw.profile.acks, 11u);
  EXPECT_LT(rr.profile.acks, 11u);
}

// Lookahead off (clock.lookahead: false), or not every host declaring it: the peer protocol.
TEST(Lookahead, OffWhenAHostDoesNotRunIt) {
  Shared shared;
  LogHost w, r;
  w.shared = &shared, w.is_w = true;
  r.shared = &shared;
  ClockSpec sw_spec = spec(20s), sr_spec = spec(20s);
  sw_spec.lookahead = std::nullopt;
  sw_spec.peer_acks = true;
  sr_spec.peer_acks = true;  // r: lookahead false (spec()), peer mode
  const int domain = test::unique_domain();
  dds::Participant pm(test::loopback(domain)), pw(test::loopback(domain)),
      pr(test::loopback(domain));
  const std::set<std::string> hosts = {"w", "r"};
  LockstepClient cw(pw, "w", sw_spec, hosts), cr(pr, "r", sr_spec, hosts);
  ClientResult rw, rr;
  StopRequest sw, sr, sm;
  std::thread tw([&] { rw = cw.run(w, sw); });
  std::thread tr([&] { rr = cr.run(r, sr); });
  {
    ClockMaster m(pm, sw_spec, hosts);
    try {
      m.run(sm);
    } catch (const std::exception&) {
    }
  }
  tw.join();
  tr.join();
  EXPECT_FALSE(rw.lookahead);
  EXPECT_FALSE(rr.lookahead);
  EXPECT_TRUE(rw.peer_mode);
  std::vector<std::int64_t> r_sees;
  for (std::int64_t k = 0; k <= 10; ++k) r_sees.push_back(k);
  EXPECT_EQ(r.seen, r_sees);
}
