#pragma once
/// @file
/// Watches rt/encircle/status, the framework's per-component status (state, last error,
/// counters), for one component: component tests assert what a component counted (bad input
/// skipped, frames published) and wait on it instead of sleeping.
#include <gtest/gtest.h>

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <string_view>

#include "encircle/dds/msg.hpp"
#include "encircle/dds/participant.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/test/wait.hpp"

namespace encircle::test {

/// "UNCONFIGURED", "INACTIVE", "ACTIVE", "FINALIZED", "ERROR", "DEGRADED", or the number.
std::string state_name(int state);

/// The latest status of one component.
struct ComponentStatusView {
  int state = -1;  ///< encircle_msg_STATE_*; -1 until a status arrived
  std::string last_error;
  std::map<std::string, double> counters;
  std::uint64_t updates = 0;    ///< statuses of this component received so far
  Time stamp{0};                ///< header stamp of the latest (the component's clock)
  std::map<int, Time> entered;  ///< header stamp of the first status received in each state

  bool seen() const { return updates > 0; }
  bool has(const std::string& name) const { return counters.count(name) != 0; }
  /// The counter's value, `absent` if the component has not created it (counters appear on first
  /// use).
  double counter(const std::string& name, double absent = 0.0) const;
  /// "state ACTIVE, error '', counters {a=1, b=2}" for failure messages.
  std::string describe() const;
};

/// A reliable keep-all reader of rt/encircle/status that keeps the latest status of `component`.
/// Create it before the host starts: statuses are volatile (a late reader misses the early ones).
class StatusMonitor {
 public:
  StatusMonitor(dds::Participant& participant, std::string component);

  /// Takes every status that arrived; returns the latest of the component.
  const ComponentStatusView& poll();
  /// The latest without polling.
  const ComponentStatusView& last() const { return last_; }

  /// Waits until `ok(latest)`; on timeout the failure names `what` and the last status seen.
  ::testing::AssertionResult wait_until(const std::function<bool(const ComponentStatusView&)>& ok,
                                        std::string_view what, Duration timeout = kWaitTimeout);
  /// Waits until the component reports `state` (encircle_msg_STATE_*).
  ::testing::AssertionResult wait_for_state(int state, Duration timeout = kWaitTimeout);
  /// Waits until counter `name` >= `at_least`.
  ::testing::AssertionResult wait_for_counter(const std::string& name, double at_least,
                                              Duration timeout = kWaitTimeout);

 private:
  std::string component_;
  dds::Reader<msg::ComponentStatus> reader_;
  ComponentStatusView last_;
};

}  // namespace encircle::test
