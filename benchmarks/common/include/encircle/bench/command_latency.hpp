#pragma once
/// @file
/// Command-to-device latency, shared by bench_create_base and bench_pan_servo: a command written
/// on DDS until the device fake reads its bytes on the pseudo-terminal (the fake's listener logs
/// each arrival), and the machine line every benchmark prints with its figures.
#include <chrono>
#include <cstddef>
#include <cstdio>
#include <fstream>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "encircle/core/quantile.hpp"

namespace encircle::bench {

/// "AMD EPYC 7B13, 2 hardware threads (shared), load average 19.66 19.87 17.09 14/302 29227".
inline std::string machine_line() {
  std::string cpu = "unknown CPU", load = "unknown";
  std::ifstream ci("/proc/cpuinfo");
  for (std::string line; std::getline(ci, line);) {
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  }
  std::ifstream la("/proc/loadavg");
  std::getline(la, load);
  return cpu + ", " + std::to_string(std::thread::hardware_concurrency()) +
         " hardware threads (shared), load average " + load;
}

/// Arrival times a device fake's listener logs (on the fake's thread); read by the bench's.
class ArrivalLog {
 public:
  using Clock = std::chrono::steady_clock;
  void add(Clock::time_point t) {
    std::lock_guard lk(mu_);
    t_.push_back(t);
  }
  std::size_t size() const {
    std::lock_guard lk(mu_);
    return t_.size();
  }
  /// The first arrival with index >= `from` that is later than `after`, if any yet.
  bool first_after(std::size_t from, Clock::time_point after, Clock::time_point& out) const {
    std::lock_guard lk(mu_);
    for (std::size_t i = from; i < t_.size(); ++i) {
      if (t_[i] > after) {
        out = t_[i];
        return true;
      }
    }
    return false;
  }

 private:
  mutable std::mutex mu_;
  std::vector<Clock::time_point> t_;
};

/// Writes `n` commands (`write(i)`; each must change what the device is told, so that it is sent)
/// `gap` apart; for each, the time until its bytes reach the fake, in ms. A command not seen
/// within `timeout` is left out (the count delivered is the result's size).
inline std::vector<double> command_latencies_ms(
    int n, const std::function<void(int)>& write, const ArrivalLog& log,
    std::chrono::milliseconds gap = std::chrono::milliseconds(20),
    std::chrono::milliseconds timeout = std::chrono::milliseconds(200)) {
  using Clock = ArrivalLog::Clock;
  std::vector<double> ms;
  for (int i = 0; i < n; ++i) {
    const std::size_t before = log.size();
    const auto sent = Clock::now();
    write(i);
    Clock::time_point got{};
    while (Clock::now() - sent < timeout && !log.first_after(before, sent, got))
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    if (got != Clock::time_point{})
      ms.push_back(std::chrono::duration<double, std::milli>(got - sent).count());
    std::this_thread::sleep_for(gap);
  }
  return ms;
}

/// "commands 400, delivered 400, p50 0.135 ms, p99 23.779 ms, max 75.262 ms" (order statistics,
/// QuantileRule::kSample).
inline void print_latencies(int n, const std::vector<double>& ms) {
  const auto q = [&](double f) {
    return ms.empty() ? 0.0 : quantile(ms, f, QuantileRule::kSample);
  };
  std::printf("commands %d, delivered %zu, p50 %.3f ms, p99 %.3f ms, max %.3f ms\n", n, ms.size(),
              q(0.5), q(0.99), q(1.0));
}

}  // namespace encircle::bench
