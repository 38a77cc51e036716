#pragma once
/// @file
/// A container's side of the lockstep protocol (docs/architecture.md, "Time"): join once every
/// endpoint matched its peers, then for each tick wait until every sample written up to the
/// previous tick has arrived, run the tick, and ack with this host's written counts.
#include <atomic>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "encircle/dds/endpoint.hpp"
#include "encircle/dds/participant.hpp"
#include "encircle/dds/waitset.hpp"
#include "encircle/runtime/lockstep.hpp"
#include "encircle/runtime/manifest.hpp"

namespace encircle::runtime::lockstep {

/// What the lockstep client drives: one host's executor (the container, or a fake in tests).
/// Called on the client's thread only.
class LockstepHost {
 public:
  virtual ~LockstepHost() = default;
  /// Endpoints that have fewer peers than the deployment says ("" when all are matched).
  virtual std::string unmatched_ports() = 0;
  /// The readers whose samples the ticks count (attached to the client's waitset).
  virtual std::vector<const dds::ReaderCore*> readers() = 0;
  /// Takes everything the readers hold into the executor's queues; returns the samples received
  /// so far, per topic.
  virtual TopicCounts take_inputs() = 0;
  /// Runs the tick at simulation time t: delivers the samples written before t, runs due timers.
  virtual void run_tick(Time t) = 0;
  /// Samples this host has written so far, per topic.
  virtual TopicCounts written() = 0;
  /// Non-empty when the run must end after the tick at time t (a component's request, duration).
  virtual std::string end_of_run(Time t) = 0;
  /// Between ticks (status publishing).
  virtual void idle() {}
};

/// Where a client's wall time went over its ticks (seconds, summed over the ticks; the
/// benchmarks' profile of the protocol, RUN_DIR/ports/<host>.json "lockstep").
struct TickProfile {
  double wait_tick_s = 0;    ///< from the previous ack until the next tick was taken
  double wait_inputs_s = 0;  ///< until the samples the tick announces had arrived (and were taken)
  double run_tick_s = 0;     ///< the host's tick: delivery, callbacks, timers
  double ack_s = 0;          ///< writing the ack
};

/// How a lockstep client's run ended.
struct ClientResult {
  bool failed = false;           ///< join timeout, missing inputs, or the master silent too long
  std::uint64_t ticks = 0;       ///< ticks run
  Time last{0};                  ///< simulation time of the last tick run
  TickProfile profile;           ///< wall time per phase over the ticks run
  bool peer_mode = false;        ///< ticks also started from the other hosts' acks
  std::uint64_t peer_ticks = 0;  ///< ticks started from the acks before the master's tick came
};

/// Owns the tick reader and the ack writer of one host.
class LockstepClient {
 public:
  /// `hosts`: every host of the deployment (this one among them) enables peer mode — the client
  /// also reads the acks and starts a tick once every host acked the previous one, without waiting
  /// for the master's tick; empty: ticks from the master only.
  LockstepClient(dds::Participant& participant, std::string host, const ClockSpec& spec,
                 std::set<std::string> hosts = {});
  ~LockstepClient();
  LockstepClient(const LockstepClient&) = delete;
  LockstepClient& operator=(const LockstepClient&) = delete;

  /// Whom the client still waits for before joining: the host's unmatched endpoints and the
  /// clock master's ("" when matched).
  std::string unmatched(LockstepHost& host) const;
  /// Joins and follows the master's ticks until the run ends. Every reason to end goes through
  /// `stop` (the first one wins); the master learns it from a LEAVING ack.
  ClientResult run(LockstepHost& host, StopRequest& stop);
  /// True once the client has joined in peer mode (any thread): the run then ends for this host
  /// by the acks it reads, not by the master ending.
  bool peer_mode() const { return peer_mode_.load(); }

 private:
  struct Endpoints;
  void ack(Ack::State state, std::uint64_t tick, Time t, const std::string& detail,
           LockstepHost& host, bool peer = false);
  bool await_inputs(const TopicCounts& expected, LockstepHost& host, dds::WaitSet& ws,
                    const StopRequest& stop, std::string& missing);
  std::string host_;
  ClockSpec spec_;
  std::set<std::string> hosts_;
  std::atomic<bool> peer_mode_{false};
  dds::Participant& participant_;
  std::unique_ptr<Endpoints> ep_;
};

}  // namespace encircle::runtime::lockstep
