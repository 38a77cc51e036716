#pragma once
/// @file
/// The system clock seen by components: wall time (UNIX epoch, optional offset for NTP-synced
/// hosts) or simulation time driven by the lockstep clock master.
#include <atomic>
#include <cstdint>

#include "encircle/core/time.hpp"

namespace encircle::runtime {

enum class ClockMode {
  kWall,      ///< real time: now() is the host's wall clock (+ offset)
  kLockstep,  ///< simulation time: now() is the current tick of the clock master
};

/// Thread-safe clock. In lockstep mode the executor advances it tick by tick.
class Clock {
 public:
  explicit Clock(ClockMode mode, Duration wall_offset = Duration{0}) : mode_(mode), offset_(wall_offset) {}
  ClockMode mode() const { return mode_; }
  bool simulated() const { return mode_ == ClockMode::kLockstep; }
  /// Current time on the system clock.
  Time now() const;
  /// Lockstep only: set by the executor at each tick.
  void set_sim_time(Time t) { sim_ns_.store(t.ns, std::memory_order_release); }

 private:
  ClockMode mode_;
  Duration offset_;
  std::atomic<std::int64_t> sim_ns_{0};
};

/// Host wall clock (CLOCK_REALTIME), ns since the UNIX epoch.
Time wall_now();
/// Monotonic clock for measuring durations (not a system time).
Time steady_now();

}  // namespace encircle::runtime
