// Containers: lifecycle with error injection (a failing component does not take the others
// down), stop requests, and lockstep simulation time: deterministic one-tick visibility across
// containers.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "encircle/dds/reader.hpp"
#include "encircle/runtime/container.hpp"
#include "encircle/test/harness.hpp"
#include "encircle/test/scratch_dir.hpp"
#include "test_components.hpp"

using namespace encircle;
using namespace encircle::runtime;
using namespace std::chrono_literals;

namespace {

std::string header(int domain) {
  return "system: t\ndomain: " + std::to_string(domain) + "\ndds_config: " + std::string(ENCIRCLE_SOURCE_DIR) +
         "/qos/cyclonedds-loopback.xml\n";
}

Deployment deploy(const std::string& text) {
  static const auto reg = test::test_registry();
  return validate(load_manifest_string(text, "inline.yaml"), reg);
}

RunOptions quiet(double seconds) { return test::test_run_options(seconds_to_duration(seconds)); }

struct Seen {
  std::uint32_t seq;
  std::int64_t source_ns;
  std::int64_t stamp_ns;
  bool operator==(const Seen&) const = default;
};

std::vector<Seen> drain(dds::Reader<msg::Header>& r) {
  std::vector<Seen> out;
  test::drain(r, [&](const auto& x) {
    out.push_back({x.data.seq, x.info.source_timestamp.ns, dds::from_msg_time(x.data.stamp).ns});
  });
  return out;
}

}  // namespace

TEST(Lifecycle, FailingComponentIsReportedAndOthersKeepRunning) {
  for (const std::string where : {"construct", "configure", "activate", "timer"}) {
    SCOPED_TRACE(where);
    const int domain = test::unique_domain();
    const auto topic = test::unique_topic("ticks_" + where);
    auto d = deploy(header(domain) + "hosts:\n  a:\n    components:\n      - {type: faulty, params: {fail_in: " + where +
                    "}}\n      - {type: ticker, params: {topic: " + topic + "}}\n");
    dds::Participant obs(test::loopback(domain));
    dds::Reader<msg::Header> r(obs, topic, test::keep_all(dds::Reliability::kBestEffort));  // "state" is best effort
    test::g_faulty_on_error = 0;
    Container c(d, "a", quiet(0.4));
    const auto res = c.run();
    EXPECT_EQ(res.exit_code, 1) << res.reason;  // a component ended in ERROR
    const auto seen = drain(r);
    EXPECT_GT(seen.size(), 10u) << "the healthy ticker kept running";
    if (where != "construct") {
      EXPECT_EQ(test::g_faulty_on_error.load(), 1);  // on_error ran once
    }
  }
}

TEST(Lifecycle, HealthyRunExitsZeroAtDuration) {
  const int domain = test::unique_domain();
  auto d = deploy(header(domain) + "hosts:\n  a:\n    components:\n      - {type: ticker}\n");
  Container c(d, "a", quiet(0.2));
  const auto res = c.run();
  EXPECT_EQ(res.exit_code, 0);
  EXPECT_EQ(res.reason, "duration reached");
}

TEST(Lifecycle, ComponentStopRequestEndsTheRun) {
  const int domain = test::unique_domain();
  auto d = deploy(header(domain) + "hosts:\n  a:\n    components:\n      - {type: ticker, params: {stop_after: 5}}\n");
  Container c(d, "a", quiet(30));
  const auto res = c.run();
  EXPECT_EQ(res.exit_code, 0);
  EXPECT_NE(res.reason.find("ticked enough"), std::string::npos) << res.reason;
  EXPECT_LT(res.wall_seconds, 10.0);
}

// A component reporting a non-fatal condition (Context::set_degraded) is DEGRADED on the status
// with the reason as last_error, published at once (ticks 20-40 of a 10 ms ticker last 0.2 s:
// the once-a-second status alone would miss them), keeps running, returns to ACTIVE by itself,
// and the run still exits 0.
TEST(Lifecycle, DegradedIsPublishedAtOnceAndClearsWithoutStopping) {
  const int domain = test::unique_domain();
  auto d = deploy(header(domain) +
                  "hosts:\n  a:\n    components:\n      - {type: ticker, name: dev, params: {degraded_from: 20, "
                  "degraded_until: 40}}\n");
  dds::Participant obs(test::loopback(domain));
  test::StatusMonitor status(obs, "dev");
  Container c(d, "a", quiet(30));
  RunResult res;
  std::thread host([&] { res = c.run(); });
  ASSERT_TRUE(status.wait_until([](const test::ComponentStatusView& v) { return v.state == encircle_msg_STATE_DEGRADED; },
                                "to report DEGRADED"));
  EXPECT_EQ(status.last().last_error, "device unplugged since tick 20");
  EXPECT_EQ(status.last().counter("ticks"), 20.0);  // published in the executor pass of tick 20
  ASSERT_TRUE(status.wait_until([](const test::ComponentStatusView& v) { return v.state == encircle_msg_STATE_ACTIVE; },
                                "to report ACTIVE again"));
  EXPECT_EQ(status.last().last_error, "");
  EXPECT_EQ(status.last().counter("ticks"), 40.0);  // at once, not at the next once-a-second status
  c.stop("test done");
  host.join();
  EXPECT_EQ(res.exit_code, 0) << res.reason;
}

// Two containers (as two hosts) in lockstep: the ticker on the master writes at t = k·10 ms; the
// relay on the other host sees each sample exactly one tick later and re-publishes it then, so
// the relayed source timestamps are stamp + 10 ms, every time, with nothing lost.
TEST(Lockstep, OneTickVisibilityAcrossContainersIsDeterministic) {
  auto run_once = [](int domain) {
    const auto in = test::unique_topic("in");
    const auto out = test::unique_topic("out");
    auto d = deploy(header(domain) + "clock: {mode: lockstep, step: 10ms, master: sim, join_timeout: 20s}\n" +
                    "hosts:\n  sim:\n    components:\n      - {type: ticker, params: {period_s: 0.01, topic: " + in +
                    "}}\n  b:\n    components:\n      - {type: relay, params: {in: " + in + ", out: " + out + "}}\n");
    dds::Participant obs(test::loopback(domain));
    dds::Reader<msg::Header> r(obs, out, test::keep_all());
    test::StatusMonitor relay(obs, "relay");
    Container master(d, "sim", quiet(0.5));
    Container client(d, "b", quiet(0.5));
    RunResult rm, rc;
    std::thread tc([&] { rc = client.run(); });
    rm = master.run();
    tc.join();
    EXPECT_EQ(rm.exit_code, 0) << rm.reason;
    EXPECT_EQ(rc.exit_code, 0) << rc.reason;
    // Everything the relay published (its final out.out count) is taken.
    std::vector<Seen> seen;
    EXPECT_TRUE(relay.wait_for_state(encircle_msg_STATE_FINALIZED));
    EXPECT_TRUE(test::take_until(
        r, static_cast<std::size_t>(relay.last().counter("out.out")),
        [&](const auto& x) {
          seen.push_back({x.data.seq, x.info.source_timestamp.ns, dds::from_msg_time(x.data.stamp).ns});
        },
        "relayed headers"));
    return seen;
  };
  const auto a = run_once(test::unique_domain(0));
  ASSERT_GE(a.size(), 45u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].seq, i);
    EXPECT_EQ(a[i].stamp_ns, static_cast<std::int64_t>(i) * 10'000'000);
    EXPECT_EQ(a[i].source_ns, a[i].stamp_ns + 10'000'000) << "sample " << i;
  }
  const auto b = run_once(test::unique_domain(1));
  EXPECT_EQ(a, b);
}

// The join counts only the deployment's own endpoints (their USER_DATA tag). Host b (the relay,
// the only reader of the ticker's topic) never starts; an observer's reader on that topic matches
// the ticker's writer instead. Counted by number, the observer stood in for b: the master's
// writer looked matched and, in a full run, wrote tick 0 before b's reader had matched it, so b
// waited for a volatile sample that was never sent to it (seen once in CI). Now the join still
// names the ticker's port as unmatched, 0 of 1 readers, when it times out.
TEST(Lockstep, AnObserversReaderDoesNotStandInForAHostThatHasNotJoined) {
  const int domain = test::unique_domain();
  const auto in = test::unique_topic("in");
  const auto out = test::unique_topic("out");
  auto d = deploy(header(domain) + "clock: {mode: lockstep, step: 10ms, master: sim, join_timeout: 3s}\n" +
                  "hosts:\n  sim:\n    components:\n      - {type: ticker, params: {period_s: 0.01, topic: " + in +
                  "}}\n  b:\n    components:\n      - {type: relay, params: {in: " + in + ", out: " + out + "}}\n");
  dds::Participant obs(test::loopback(domain));
  dds::Reader<msg::Header> observer(obs, in, test::keep_all());
  Container master(d, "sim", quiet(0.5));
  RunResult r;
  std::thread run([&] { r = master.run(); });
  // The ports exist once the run has set up; the join waits 3 s for b.
  const bool matched = static_cast<bool>(test::wait_until(
      [&] { return observer.matched().current_count == 1; }, "the observer matched the ticker's writer"));
  run.join();
  ASSERT_TRUE(matched) << "the join's outcome says nothing if the observer never matched";
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.reason.find("join timeout"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("(" + in + "): 0/1 readers"), std::string::npos) << r.reason;
}

namespace {

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  return nlohmann::json::parse(in);
}

struct Sampled {
  std::vector<Seen> seen;
  nlohmann::json lockstep_b;  // RUN_DIR/ports/b.json "lockstep"
};

// The ticker on the master writes seq k at tick k (10 ms); the sampler on host b caches it (a
// callback declared Delivery::kNoWrite) and writes the newest seq it was delivered every 50 ms.
Sampled run_sampler(int domain, const std::string& lookahead) {
  const auto in = test::unique_topic("in");
  const auto out = test::unique_topic("out");
  auto d = deploy(header(domain) + "clock: {mode: lockstep, step: 10ms, master: sim, join_timeout: 20s" + lookahead +
                  "}\nhosts:\n  sim:\n    components:\n      - {type: ticker, params: {period_s: 0.01, topic: " + in +
                  "}}\n  b:\n    components:\n      - {type: sampler, params: {in: " + in + ", out: " + out +
                  ", period_s: 0.05}}\n");
  dds::Participant obs(test::loopback(domain));
  dds::Reader<msg::Header> r(obs, out, test::keep_all());
  test::StatusMonitor sampler(obs, "sampler");
  test::ScratchDir dir("encircle_lookahead");
  Container master(d, "sim", test::test_run_options(500ms, dir.str()));
  Container client(d, "b", test::test_run_options(500ms, dir.str()));
  RunResult rm, rc;
  std::thread tc([&] { rc = client.run(); });
  rm = master.run();
  tc.join();
  EXPECT_EQ(rm.exit_code, 0) << rm.reason;
  EXPECT_EQ(rc.exit_code, 0) << rc.reason;
  Sampled s;
  EXPECT_TRUE(sampler.wait_for_state(encircle_msg_STATE_FINALIZED));
  EXPECT_TRUE(test::take_until(
      r, static_cast<std::size_t>(sampler.last().counter("out.out")),
      [&](const auto& x) {
        s.seen.push_back({x.data.seq, x.info.source_timestamp.ns, dds::from_msg_time(x.data.stamp).ns});
      },
      "sampled headers"));
  s.lockstep_b = read_json(dir.str("ports/b.json"))["lockstep"];
  return s;
}

}  // namespace

// Lookahead (docs/architecture.md, "Time"): host b's only callback caches (Delivery::kNoWrite)
// and its component never ends the run, so the master's host runs ahead of b up to the run's
// end while b follows. What b wrote is the same as without lookahead, sample for sample: at
// t = 50·i ms the seq of the ticker's sample of the tick before (a window one tick too wide and b
// would have written an older one; the test fails). And b acked far less than once a tick.
TEST(Lockstep, LookaheadWritesWhatTheMastersTicksWriteWithFewerAcks) {
  const Sampled ahead = run_sampler(test::unique_domain(0), "");
  const Sampled ticks = run_sampler(test::unique_domain(1), ", lookahead: false");
  ASSERT_EQ(ahead.seen.size(), 11u);  // t = 0, 50, ..., 500 ms
  for (std::size_t i = 0; i < ahead.seen.size(); ++i) {
    const std::int64_t t = static_cast<std::int64_t>(i) * 50'000'000;
    EXPECT_EQ(ahead.seen[i].source_ns, t);
    EXPECT_EQ(ahead.seen[i].seq, i == 0 ? UINT32_MAX : static_cast<std::uint32_t>(5 * i - 1)) << "at " << t;
  }
  EXPECT_EQ(ahead.seen, ticks.seen);
  EXPECT_TRUE(ahead.lockstep_b.value("lookahead", false));
  EXPECT_FALSE(ticks.lockstep_b.value("lookahead", true));
  EXPECT_EQ(ahead.lockstep_b.value("ticks", 0), 51);
  EXPECT_LT(ahead.lockstep_b.value("acks", 100), 25) << ahead.lockstep_b.dump();
  EXPECT_GE(ticks.lockstep_b.value("acks", 0), 51) << ticks.lockstep_b.dump();
}

// A callback declared Delivery::kNoWrite that writes (or requests a stop, or adds a timer) is
// refused: the component goes to ERROR naming itself, the port and what it tried; nothing is
// written from the callback. The healthy ticker beside it keeps running.
TEST(Lifecycle, ANoWriteCallbackThatWritesIsAnErrorNamingComponentAndPort) {
  for (const std::string what : {"publish", "stop", "timer"}) {
    SCOPED_TRACE(what);
    const int domain = test::unique_domain();
    const auto in = test::unique_topic("in_" + what);
    const auto out = test::unique_topic("out_" + what);
    auto d = deploy(header(domain) + "hosts:\n  a:\n    components:\n      - {type: ticker, params: {topic: " + in +
                    "}}\n      - {type: sampler, name: cache, params: {in: " + in + ", out: " + out +
                    ", period_s: 10, misbehave: " + what + "}}\n");
    dds::Participant obs(test::loopback(domain));
    test::StatusMonitor cache(obs, "cache");
    dds::Reader<msg::Header> r(obs, out, test::keep_all(dds::Reliability::kBestEffort));
    Container c(d, "a", quiet(0.5));
    const auto res = c.run();
    EXPECT_EQ(res.exit_code, 1) << res.reason;
    ASSERT_TRUE(cache.wait_until([](const test::ComponentStatusView& v) { return v.state == encircle_msg_STATE_ERROR; },
                                 "to report ERROR"));
    const std::string err = cache.last().last_error;
    EXPECT_NE(err.find("cache: "), std::string::npos) << err;
    EXPECT_NE(err.find("from the callback on port 'in', which is declared Delivery::kNoWrite"), std::string::npos)
        << err;
    const char* tried = what == "publish" ? "a write on " : what == "stop" ? "request_stop" : "adding the timer";
    EXPECT_NE(err.find(tried), std::string::npos) << err;
    // Only the timer's sample at t = 0 (before any input) was written, none from the callback.
    const auto seen = drain(r);
    for (const auto& s : seen) EXPECT_EQ(s.seq, UINT32_MAX);
  }
}

// A component that declared never_requests_stop() and requests one anyway is refused.
TEST(Lifecycle, RequestStopAfterNeverRequestsStopIsRefused) {
  Clock clock(ClockMode::kWall, Duration{0});
  dds::Participant participant(test::loopback(test::unique_domain()));
  Context ctx("h", "quiet_one", "sampler", std::any(test::SamplerOptions{}), clock, participant, "");
  ctx.never_requests_stop();
  try {
    ctx.request_stop("done");
    FAIL() << "request_stop was accepted";
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("quiet_one: request_stop(\"done\") though the component declared "
                                         "never_requests_stop()"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(ctx.stop_requested());
}
