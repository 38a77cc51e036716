#pragma once
// Helpers shared by the sync tests: millisecond times, labelled payloads ("a33" = stream a,
// stamp 33 ms) and a feeder that records which sets each add() released.
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/sync/approximate_time_sync.hpp"

namespace encircle::sync::test {

inline Time ms(double v) {
  return Time::from_ns(static_cast<std::int64_t>(v * 1e6 + 0.5));
}
inline Duration dur_ms(double v) {
  return Duration{static_cast<std::int64_t>(v * 1e6 + 0.5)};
}

/// One arrival: stream index, stamp and caller clock in ms.
struct Arrival {
  std::size_t stream;
  double stamp_ms;
  double now_ms;
};

/// "a33" for stream 0 stamped 33 ms, "b50" for stream 1, ...
inline std::string label(std::size_t stream, double stamp_ms) {
  std::string s(1, static_cast<char>('a' + stream));
  const auto whole = static_cast<long long>(stamp_ms);
  if (static_cast<double>(whole) == stamp_ms) return s + std::to_string(whole);
  return s + std::to_string(stamp_ms);
}

using LabelSet = std::vector<std::string>;  // one label per stream, "-" when missing

inline LabelSet labels(const SyncedSet<std::string>& set) {
  LabelSet out;
  for (const auto& m : set.messages) out.push_back(m ? m->payload : "-");
  return out;
}

/// Feeds arrivals into a string-payload synchronizer; returns the sets, as labels, in order.
inline std::vector<LabelSet> feed(ApproximateTimeSync<std::string>& sync,
                                  const std::vector<Arrival>& arrivals) {
  std::vector<LabelSet> out;
  for (const auto& a : arrivals) {
    sync.add(a.stream, ms(a.stamp_ms), label(a.stream, a.stamp_ms), ms(a.now_ms));
    for (const auto& s : sync.poll()) out.push_back(labels(s));
  }
  return out;
}

/// Arrivals with now = stamp, merged by stamp (ties: lower stream index first).
inline std::vector<Arrival> in_stamp_order(const std::vector<std::vector<double>>& stamps_ms) {
  std::vector<Arrival> out;
  for (std::size_t s = 0; s < stamps_ms.size(); ++s) {
    for (double t : stamps_ms[s]) out.push_back({s, t, t});
  }
  std::stable_sort(out.begin(), out.end(), [](const Arrival& x, const Arrival& y) {
    return x.stamp_ms < y.stamp_ms || (x.stamp_ms == y.stamp_ms && x.stream < y.stream);
  });
  return out;
}

}  // namespace encircle::sync::test
