#pragma once
/// @file
/// A container runs one host's components in one process: one participant, one clock, one
/// executor thread (components need no locks), the lifecycle, status publishing, signals.
#include <atomic>
#include <memory>
#include <optional>
#include <string>

#include "encircle/runtime/manifest.hpp"

namespace encircle::runtime {

struct RunOptions {
  std::string run_dir = ".";                 ///< outputs and logs
  std::optional<Duration> duration;          ///< end after this much system time
  bool install_signal_handlers = true;       ///< SIGINT/SIGTERM shut down cleanly
};

struct RunResult {
  int exit_code = 0;        ///< 0 clean, 1 component error(s), 2 setup failure
  std::string reason;       ///< why the run ended
  double sim_seconds = 0;   ///< system time covered
  double wall_seconds = 0;
  std::uint64_t ticks = 0;  ///< lockstep ticks
};

class Container {
 public:
  Container(const Deployment& deployment, std::string host, RunOptions options);
  ~Container();
  /// Runs until duration, a stop request, a signal, or (lockstep client) the clock master leaving.
  RunResult run();
  /// Asks a running container to stop (thread-safe, async-signal-unsafe).
  void stop(const std::string& reason);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace encircle::runtime
