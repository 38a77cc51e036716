// Overhead of ApproximateTimeSync per published set and per message (seed 000 §III-A.1: the base
// station groups the robots' frames before CoSLAM). Workload: N cameras at 30 Hz, capture jitter
// uniform in ±3 ms, independent phases, delivery delay 2..20 ms (each stream in order), one hour
// of frames. Payload: a 64-bit handle (what the binding would carry: a loaned-sample index or a
// shared_ptr). Baselines printed beside it: the same messages pushed through bare per-stream
// std::deque FIFOs (the queueing any synchronizer needs), and the 33.3 ms frame period. Also
// printed (untimed pass): how long a set waits after its last member arrived, on the caller
// clock. Without inter_message_lower_bounds a set is only proved optimal by the next frame.
//
// Google Benchmark: BM_Sync/<cameras>/<lower bound ms> (0 = none) and BM_Fifo_Baseline with the
// same messages; CPU time per message and per set are the counters per_msg / per_set (the share
// of the 33.3 ms frame period is per_set / 33.3 ms). Run: bench_sync [--benchmark_repetitions=5].
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <deque>
#include <random>
#include <string>
#include <vector>

#include "encircle/core/quantile.hpp"
#include "encircle/sync/approximate_time_sync.hpp"

namespace {

using encircle::Duration;
using encircle::Time;
using encircle::sync::ApproximateTimeSync;
using encircle::sync::SyncOptions;

struct Msg {
  std::size_t stream;
  Time stamp;
  Time arrival;
};

std::vector<Msg> workload(std::size_t n, double rate_hz, double seconds, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Msg> out;
  const double period = 1.0 / rate_hz;
  for (std::size_t s = 0; s < n; ++s) {
    const double phase = period * u(rng);
    Time last{0};
    for (double t = phase; t < seconds; t += period) {
      const Time stamp = Time::from_seconds(t + 0.003 * (2.0 * u(rng) - 1.0) + 0.01);
      Time arrival = stamp + encircle::seconds_to_duration(0.002 + 0.018 * u(rng));
      arrival = std::max(arrival, last);
      last = arrival;
      out.push_back({s, stamp, arrival});
    }
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const Msg& a, const Msg& b) { return a.arrival < b.arrival; });
  return out;
}

/// The workload of one benchmark configuration, built once per process (1 h of frames).
const std::vector<Msg>& messages(std::size_t n) {
  static std::vector<std::vector<Msg>> cache(16);
  if (cache.at(n).empty()) cache[n] = workload(n, 30.0, 3600.0, 7);
  return cache[n];
}

std::vector<std::string> stream_names(std::size_t n) {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < n; ++i) names.push_back("cam" + std::to_string(i));
  return names;
}

SyncOptions options_for(std::size_t n, int lower_bound_ms) {
  SyncOptions o;
  if (lower_bound_ms > 0)
    o.inter_message_lower_bounds.assign(n, std::chrono::milliseconds(lower_bound_ms));
  return o;
}

/// Untimed: how long a complete set waits in the synchronizer after its last member arrived
/// (payload = message index, caller clock). Returns {mean, p95} in ms.
std::pair<double, double> set_waits_ms(const std::vector<Msg>& msgs, std::size_t n,
                                       const SyncOptions& o) {
  ApproximateTimeSync<std::uint64_t> sync(o, stream_names(n));
  std::vector<double> waits;
  for (std::size_t k = 0; k < msgs.size(); ++k) {
    sync.add(msgs[k].stream, msgs[k].stamp, k, msgs[k].arrival);
    for (const auto& s : sync.poll()) {
      Time last{0};
      for (const auto& member : s.messages) {
        if (member) last = std::max(last, msgs[member->payload].arrival);
      }
      waits.push_back(encircle::to_seconds(msgs[k].arrival - last) * 1e3);
    }
  }
  if (waits.empty()) return {0.0, 0.0};
  double sum = 0;
  for (double w : waits) sum += w;
  const double mean = sum / static_cast<double>(waits.size());
  return {mean, encircle::quantile(std::move(waits), 0.95, encircle::QuantileRule::kSample)};
}

void BM_Sync(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto& msgs = messages(n);
  const SyncOptions o = options_for(n, static_cast<int>(state.range(1)));
  std::uint64_t sets = 0;
  for (auto _ : state) {
    ApproximateTimeSync<std::uint64_t> sync(o, stream_names(n));
    std::uint64_t id = 0;
    sets = 0;
    for (const Msg& m : msgs) {
      sync.add(m.stream, m.stamp, id++, m.arrival);
      for (const auto& s : sync.poll()) {
        ++sets;
        benchmark::DoNotOptimize(s.messages[0]);
      }
      sync.poll_events();
    }
  }
  const double runs = static_cast<double>(state.iterations());
  state.counters["sets"] = static_cast<double>(sets);
  state.counters["msgs"] = static_cast<double>(msgs.size());
  // Inverted rates: CPU time per message and per set (printed in seconds with an SI prefix).
  state.counters["per_msg"] =
      benchmark::Counter(runs * static_cast<double>(msgs.size()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["per_set"] = benchmark::Counter(
      runs * static_cast<double>(sets), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  const auto [mean, p95] = set_waits_ms(msgs, n, o);
  state.counters["set_wait_mean_ms"] = mean;
  state.counters["set_wait_p95_ms"] = p95;
}
BENCHMARK(BM_Sync)
    ->ArgNames({"cams", "lower_bound_ms"})
    ->Args({3, 0})
    ->Args({3, 27})
    ->Args({8, 27})
    ->Unit(benchmark::kMillisecond);

/// Baseline: the same messages through bare per-stream FIFOs (the queueing any synchronizer
/// needs), a set whenever every stream holds one.
void BM_Fifo_Baseline(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto& msgs = messages(n);
  for (auto _ : state) {
    std::vector<std::deque<std::pair<Time, std::uint64_t>>> q(n);
    std::uint64_t id = 0;
    for (const Msg& m : msgs) {
      q[m.stream].emplace_back(m.stamp, id++);
      bool all = true;
      for (const auto& d : q) all = all && !d.empty();
      if (all) {
        for (auto& d : q) {
          benchmark::DoNotOptimize(d.front().second);
          d.pop_front();
        }
      }
    }
  }
  state.counters["per_msg"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * static_cast<double>(msgs.size()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Fifo_Baseline)->ArgName("cams")->Arg(3)->Arg(8)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
