#pragma once
/// @file
/// Plays a FaultPlan on a Testbed: sets every link's rules for the state at the start, then
/// switches them at each change (burst on/off, cut start/end) on the wall clock from start().
#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "encircle/testbed/faults.hpp"
#include "encircle/testbed/testbed.hpp"

namespace encircle::testbed {

/// One state change of one link, as applied.
struct FaultEvent {
  std::string host;
  LinkState state;
  double t_s = 0;          ///< seconds after start()
  double unix_time_s = 0;  ///< system clock when it was applied (wall-clock runs' time base)
};

class FaultRunner {
 public:
  /// One line per change ("r1: cut", "r1: loss 10.0 %"), from the runner's thread.
  using Log = std::function<void(const std::string&)>;

  /// Applies the state at t = 0 now (throws TestbedError if nft refuses) and starts the thread.
  FaultRunner(Testbed& testbed, FaultPlan plan, Log log = {});
  ~FaultRunner();
  FaultRunner(const FaultRunner&) = delete;
  FaultRunner& operator=(const FaultRunner&) = delete;

  /// Stops switching (the links keep their current rules). Safe to call twice.
  void stop();
  /// t = 0 of the plan's times.
  std::chrono::steady_clock::time_point started() const { return t0_; }
  /// Changes applied so far, and the errors of changes that failed (empty when all went well).
  int changes() const;
  std::vector<std::string> errors() const;
  /// Every state applied, the initial ones (t = 0) included, in order.
  std::vector<FaultEvent> events() const;

 private:
  void run();
  void apply(const std::string& host, const LinkFaults& f, const LinkState& s, Duration t);

  Testbed& tb_;
  FaultPlan plan_;
  Log log_;
  std::chrono::steady_clock::time_point t0_;
  std::vector<std::pair<std::string, LinkState>> current_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
  int changes_ = 0;
  std::vector<std::string> errors_;
  std::vector<FaultEvent> events_;
  std::thread thread_;
};

/// "cut", "loss 10.0 %", "clean": a link state for logs.
std::string describe(const LinkState& s);

}  // namespace encircle::testbed
