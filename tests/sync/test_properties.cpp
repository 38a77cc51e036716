// Property tests over seeded random arrivals: random rates, jitter, frame drops, outages,
// delivery delays and interleavings (each stream in order unless stated).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "encircle/sync/approximate_time_sync.hpp"
#include "sync_test_util.hpp"

namespace encircle::sync::test {
namespace {

constexpr int kNumTrials = 400;

struct Msg {
  std::size_t stream;
  Time stamp;
  Time arrival;
  std::int64_t id;  // payload: unique over the trial
};

struct Scenario {
  std::size_t num_streams = 0;
  std::vector<std::vector<Time>> stamps;  // per stream, strictly increasing
};

// Cameras with random rate (5..60 Hz), phase, jitter (up to 30 % of the period, so each stream
// stays in stamp order), frame drops, and optionally one outage of one stream.
Scenario random_scenario(std::mt19937_64& rng, std::size_t num_streams, double duration_s,
                         bool outage) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Scenario sc;
  sc.num_streams = num_streams;
  sc.stamps.resize(num_streams);
  const std::size_t outage_stream = rng() % num_streams;
  const double outage_start = u(rng) * duration_s;
  const double outage_end = outage_start + 0.3 + 1.2 * u(rng);
  for (std::size_t s = 0; s < num_streams; ++s) {
    const double period = 1.0 / (5.0 + 55.0 * u(rng));
    const double jitter = 0.3 * period * u(rng);
    const double drop_p = 0.2 * u(rng);
    for (double t = period * u(rng); t < duration_s; t += period) {
      if (u(rng) < drop_p) continue;
      if (outage && s == outage_stream && t >= outage_start && t < outage_end) continue;
      sc.stamps[s].push_back(Time::from_seconds(t + jitter * (2.0 * u(rng) - 1.0)));
    }
  }
  return sc;
}

// Arrival = stamp + a random delay (0..max_delay), kept in order within each stream; merged by
// arrival time (ties by stream index).
std::vector<Msg> deliver(const Scenario& sc, std::mt19937_64& rng, double max_delay_s) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Msg> out;
  std::int64_t id = 0;
  for (std::size_t s = 0; s < sc.num_streams; ++s) {
    Time last{std::numeric_limits<std::int64_t>::min()};
    for (Time t : sc.stamps[s]) {
      Time a = t + seconds_to_duration(max_delay_s * u(rng));
      a = std::max(a, last);
      last = a;
      out.push_back({s, t, a, id++});
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const Msg& x, const Msg& y) {
    return x.arrival < y.arrival || (x.arrival == y.arrival && x.stream < y.stream);
  });
  return out;
}

// A random interleaving of the streams that keeps each stream in order (arrival = index).
std::vector<Msg> random_interleaving(const Scenario& sc, std::mt19937_64& rng) {
  std::vector<std::size_t> order;
  for (std::size_t s = 0; s < sc.num_streams; ++s)
    order.insert(order.end(), sc.stamps[s].size(), s);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<std::size_t> next(sc.num_streams, 0);
  std::vector<Msg> out;
  std::int64_t k = 0;
  for (std::size_t s : order) {
    out.push_back({s, sc.stamps[s][next[s]], Time{k}, k});
    ++next[s];
    ++k;
  }
  return out;
}

using IdSync = ApproximateTimeSync<std::int64_t>;

struct RunResult {
  std::vector<SyncedSet<std::int64_t>> sets;
  SyncStats stats;
  std::vector<SyncEvent> events;
};

RunResult run(IdSync& sync, const std::vector<Msg>& msgs, Duration tick_every = Duration::max()) {
  RunResult r;
  Time next_tick{std::numeric_limits<std::int64_t>::min()};
  for (const Msg& m : msgs) {
    if (tick_every != Duration::max()) {
      if (next_tick.ns == std::numeric_limits<std::int64_t>::min()) next_tick = m.arrival;
      while (next_tick < m.arrival) {
        sync.tick(next_tick);
        next_tick += tick_every;
      }
    }
    sync.add(m.stream, m.stamp, m.id, m.arrival);
    for (auto& s : sync.poll()) r.sets.push_back(std::move(s));
    for (auto& e : sync.poll_events()) r.events.push_back(e);
  }
  r.stats = sync.stats();
  return r;
}

// Stamps of each set, per stream (min() where missing): comparable across runs.
std::vector<std::vector<std::int64_t>> stamp_table(const RunResult& r) {
  std::vector<std::vector<std::int64_t>> out;
  for (const auto& s : r.sets) {
    std::vector<std::int64_t> row;
    for (const auto& m : s.messages)
      row.push_back(m ? m->stamp.ns : std::numeric_limits<std::int64_t>::min());
    out.push_back(row);
  }
  return out;
}

SyncOptions random_options(std::mt19937_64& rng, std::size_t num_streams) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  SyncOptions o;
  o.queue_size = 2 + rng() % 14;
  o.age_penalty = u(rng) < 0.3 ? 0.0 : 0.5 * u(rng);
  if (u(rng) < 0.5) o.max_interval_duration = seconds_to_duration(0.01 + 0.09 * u(rng));
  o.silence_timeout = u(rng) < 0.3 ? Duration::max() : seconds_to_duration(0.1 + 0.4 * u(rng));
  if (u(rng) < 0.5) {
    for (std::size_t s = 0; s < num_streams; ++s) {
      o.inter_message_lower_bounds.push_back(seconds_to_duration(0.02 * u(rng)));
    }
  }
  return o;
}

std::vector<std::string> names(std::size_t n) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(std::string(1, static_cast<char>('a' + i)));
  return out;
}

TEST(SyncProperty, RandomArrivalsKeepTheGuarantees) {
  // Everything random, including queue overflows, outages, timeouts, ticks and a few
  // out-of-order duplicates. Checked per trial:
  //  - every message is used at most once and is routed with its own stamp and stream;
  //  - per stream, stamps strictly increase from set to set (sets never cross);
  //  - min/max/spread match the members, spread <= max_interval_duration;
  //  - a stream present in a set after being absent lies after every earlier set (rejoin);
  //  - without a timeout every set is complete;
  //  - received == emitted + drops + pending, and drop events match the counters.
  for (int trial = 0; trial < kNumTrials; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    std::mt19937_64 rng(1000 + static_cast<std::uint64_t>(trial));
    const std::size_t n = 2 + rng() % 3;
    const Scenario sc = random_scenario(rng, n, 3.0, rng() % 3 == 0);
    std::vector<Msg> msgs = deliver(sc, rng, 0.04);
    std::map<std::int64_t, const Msg*> by_id;
    // A few repeated (out-of-order or duplicate) stamps, re-sent later.
    const std::size_t base = msgs.size();
    for (std::size_t k = 0; k < base / 50; ++k) {
      Msg dup = msgs[rng() % base];
      dup.id = static_cast<std::int64_t>(base + k);
      std::size_t pos = rng() % msgs.size();
      while (pos < msgs.size() && msgs[pos].arrival < dup.arrival) ++pos;
      if (pos > 0) dup.arrival = std::max(dup.arrival, msgs[pos - 1].arrival);
      msgs.insert(msgs.begin() + static_cast<std::ptrdiff_t>(pos), dup);
    }
    for (const Msg& m : msgs) by_id[m.id] = &m;
    const SyncOptions o = random_options(rng, n);
    IdSync sync(o, names(n));
    const RunResult r = run(sync, msgs, std::chrono::milliseconds(20));

    std::set<std::int64_t> used;
    std::vector<Time> last(n, Time{std::numeric_limits<std::int64_t>::min()});
    Time horizon{std::numeric_limits<std::int64_t>::min()};
    std::vector<bool> present_before(n, true);
    for (std::size_t k = 0; k < r.sets.size(); ++k) {
      const auto& set = r.sets[k];
      ASSERT_EQ(set.messages.size(), n);
      EXPECT_EQ(set.index, k);
      Time lo{std::numeric_limits<std::int64_t>::max()};
      Time hi{std::numeric_limits<std::int64_t>::min()};
      std::size_t present = 0;
      for (std::size_t s = 0; s < n; ++s) {
        const auto& m = set.messages[s];
        if (!m) {
          present_before[s] = false;
          continue;
        }
        ++present;
        EXPECT_TRUE(used.insert(m->payload).second) << "message used twice";
        const Msg* orig = by_id.at(m->payload);
        EXPECT_EQ(orig->stream, s);
        EXPECT_EQ(orig->stamp, m->stamp);
        EXPECT_GT(m->stamp, last[s]) << "sets cross on stream " << s;
        last[s] = m->stamp;
        if (!present_before[s] && k > 0) {
          EXPECT_GT(m->stamp, horizon) << "rejoined stream " << s << " overlaps earlier sets";
        }
        present_before[s] = true;
        lo = std::min(lo, m->stamp);
        hi = std::max(hi, m->stamp);
      }
      ASSERT_GT(present, 0u);
      EXPECT_EQ(set.min_stamp, lo);
      EXPECT_EQ(set.max_stamp, hi);
      EXPECT_LE(set.spread(), o.max_interval_duration);
      if (o.silence_timeout == Duration::max()) {
        EXPECT_TRUE(set.complete());
      }
      horizon = std::max(horizon, hi);
    }
    std::map<std::pair<std::size_t, DropReason>, std::uint64_t> drops;
    for (const auto& e : r.events) {
      if (e.kind == SyncEventKind::kMessageDropped) ++drops[std::make_pair(e.stream, e.reason)];
    }
    for (std::size_t s = 0; s < n; ++s) {
      const StreamStats& st = r.stats.streams[s];
      EXPECT_EQ(st.received, st.emitted + st.dropped_queue_overflow + st.dropped_unmatched +
                                 st.rejected_out_of_order + st.dropped_late + st.dropped_on_reset +
                                 st.pending);
      EXPECT_EQ(st.dropped_queue_overflow, drops[std::make_pair(s, DropReason::kQueueOverflow)]);
      EXPECT_EQ(st.dropped_unmatched, drops[std::make_pair(s, DropReason::kUnmatched)]);
      EXPECT_EQ(st.rejected_out_of_order, drops[std::make_pair(s, DropReason::kOutOfOrder)]);
      EXPECT_EQ(st.dropped_late, drops[std::make_pair(s, DropReason::kLate)]);
    }
    if (::testing::Test::HasFailure()) return;
  }
}

TEST(SyncProperty, OutputDependsOnlyOnStamps) {
  // Same stamps, four arrival interleavings (by stamp, with random delays, random, and one
  // stream after the other), queues large enough, no timeout, true lower bounds or none:
  // identical sets and identical counters.
  for (int trial = 0; trial < kNumTrials; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    std::mt19937_64 rng(5000 + static_cast<std::uint64_t>(trial));
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const std::size_t n = 2 + rng() % 3;
    const Scenario sc = random_scenario(rng, n, 2.0, false);
    std::size_t total = 0;
    for (const auto& s : sc.stamps) total += s.size();
    SyncOptions o;
    o.queue_size = total + 1;
    o.silence_timeout = Duration::max();
    o.age_penalty = u(rng) < 0.3 ? 0.0 : 0.5 * u(rng);
    if (u(rng) < 0.5) o.max_interval_duration = seconds_to_duration(0.005 + 0.05 * u(rng));
    if (u(rng) < 0.7) {
      for (const auto& st : sc.stamps) {
        Duration min_gap = std::chrono::hours(1);
        for (std::size_t i = 1; i < st.size(); ++i) min_gap = std::min(min_gap, st[i] - st[i - 1]);
        o.inter_message_lower_bounds.push_back(
            Duration{static_cast<std::int64_t>(static_cast<double>(min_gap.count()) * u(rng))});
      }
    }
    std::vector<std::vector<Msg>> orders;
    orders.push_back(deliver(sc, rng, 0.0));
    orders.push_back(deliver(sc, rng, 0.3));
    orders.push_back(random_interleaving(sc, rng));
    std::vector<Msg> serial;
    std::int64_t k = 0;
    for (std::size_t s = n; s-- > 0;) {
      for (Time t : sc.stamps[s]) {
        serial.push_back({s, t, Time{k}, k});
        ++k;
      }
    }
    orders.push_back(serial);

    std::vector<std::vector<std::vector<std::int64_t>>> tables;
    std::vector<SyncStats> stats;
    for (const auto& msgs : orders) {
      IdSync sync(o, names(n));
      const RunResult r = run(sync, msgs);
      tables.push_back(stamp_table(r));
      stats.push_back(r.stats);
    }
    for (std::size_t i = 1; i < tables.size(); ++i) {
      EXPECT_EQ(tables[i], tables[0]) << "interleaving " << i;
      for (std::size_t s = 0; s < n; ++s) {
        EXPECT_EQ(stats[i].streams[s].emitted, stats[0].streams[s].emitted);
        EXPECT_EQ(stats[i].streams[s].dropped_unmatched, stats[0].streams[s].dropped_unmatched);
      }
    }
    if (::testing::Test::HasFailure()) return;
  }
}

TEST(SyncProperty, EachSetHasMinimalSizeAmongContiguousSets) {
  // Small cases, age_penalty 0, no interval bound, no timeout, queues large enough. For set k
  // with previous set P (indices p_s, -1 before the first): every member is after P on its
  // stream, at least one stream has no dropped message in between (index p_s + 1), and its size
  // equals the minimum over ALL such contiguous sets formed from the messages received, found by
  // brute force (message_filters wiki properties 3-5).
  for (int trial = 0; trial < 2 * kNumTrials; ++trial) {
    SCOPED_TRACE("trial " + std::to_string(trial));
    std::mt19937_64 rng(9000 + static_cast<std::uint64_t>(trial));
    const std::size_t n = 2 + rng() % 2;
    Scenario sc;
    sc.num_streams = n;
    sc.stamps.resize(n);
    for (std::size_t s = 0; s < n; ++s) {
      const std::size_t count = 2 + rng() % 6;
      std::int64_t t = static_cast<std::int64_t>(rng() % 20);
      for (std::size_t i = 0; i < count; ++i) {
        sc.stamps[s].push_back(ms(static_cast<double>(t)));
        t += 1 + static_cast<std::int64_t>(rng() % 30);
      }
    }
    SyncOptions o;
    o.age_penalty = 0.0;
    o.queue_size = 64;
    o.silence_timeout = Duration::max();
    if (rng() % 2 == 0) {
      for (std::size_t s = 0; s < n; ++s) o.inter_message_lower_bounds.push_back(dur_ms(1));
    }
    IdSync sync(o, names(n));
    const RunResult r = run(sync, random_interleaving(sc, rng));

    std::vector<long> prev(n, -1);
    for (const auto& set : r.sets) {
      std::vector<long> idx(n);
      for (std::size_t s = 0; s < n; ++s) {
        ASSERT_TRUE(set.messages[s].has_value());
        const auto& st = sc.stamps[s];
        idx[s] = std::lower_bound(st.begin(), st.end(), set.messages[s]->stamp) - st.begin();
        EXPECT_GT(idx[s], prev[s]);
      }
      bool contiguous = false;
      for (std::size_t s = 0; s < n; ++s) contiguous = contiguous || idx[s] == prev[s] + 1;
      EXPECT_TRUE(contiguous);
      // Brute force over every combination after prev, keeping the contiguous ones.
      Duration best = Duration::max();
      std::vector<long> c(n);
      for (std::size_t s = 0; s < n; ++s) c[s] = prev[s] + 1;
      bool exhausted = false;
      for (std::size_t s = 0; s < n; ++s) {
        if (c[s] >= static_cast<long>(sc.stamps[s].size())) exhausted = true;
      }
      while (!exhausted) {
        bool contig = false;
        Time lo{std::numeric_limits<std::int64_t>::max()};
        Time hi{std::numeric_limits<std::int64_t>::min()};
        for (std::size_t s = 0; s < n; ++s) {
          contig = contig || c[s] == prev[s] + 1;
          lo = std::min(lo, sc.stamps[s][static_cast<std::size_t>(c[s])]);
          hi = std::max(hi, sc.stamps[s][static_cast<std::size_t>(c[s])]);
        }
        if (contig) best = std::min(best, hi - lo);
        std::size_t s = 0;
        for (; s < n; ++s) {
          if (++c[s] < static_cast<long>(sc.stamps[s].size())) break;
          c[s] = prev[s] + 1;
        }
        exhausted = s == n;
      }
      EXPECT_EQ(set.spread(), best);
      prev = idx;
    }
    if (::testing::Test::HasFailure()) return;
  }
}

}  // namespace
}  // namespace encircle::sync::test
