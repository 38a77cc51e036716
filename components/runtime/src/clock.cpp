#include "encircle/runtime/clock.hpp"

#include <chrono>

namespace encircle::runtime {

Time wall_now() {
  return Time{std::chrono::duration_cast<std::chrono::nanoseconds>(
                  std::chrono::system_clock::now().time_since_epoch())
                  .count()};
}

Time steady_now() {
  return Time{std::chrono::duration_cast<std::chrono::nanoseconds>(
                  std::chrono::steady_clock::now().time_since_epoch())
                  .count()};
}

Time Clock::now() const {
  if (mode_ == ClockMode::kLockstep) return Time{sim_ns_.load(std::memory_order_acquire)};
  return wall_now() + offset_;
}

}  // namespace encircle::runtime
