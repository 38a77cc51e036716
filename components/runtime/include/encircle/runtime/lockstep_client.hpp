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
#include "encircle/runtime/clock_master.hpp"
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

  // ---- lookahead (docs/architecture.md, "Time"); the defaults allow none ----
  /// After the tick at time t: the first time at which this host may write a sample, and at
  /// which it may end the run, by itself — its components' next due timers (for the end: of
  /// those that may request a stop) and its duration; not counting samples it has not delivered
  /// yet (writing_inputs() covers those). Time{INT64_MAX}: never.
  struct Upcoming {
    Time write{INT64_MAX};
    Time stop{INT64_MAX};
  };
  virtual Upcoming upcoming(Time t) { return {t + Duration{1}, t + Duration{1}}; }
  /// The topics whose delivery may make this host write (a callback not declared
  /// Delivery::kNoWrite), and the subset that may make it end the run (such a callback of a
  /// component that may request a stop). The default: every topic it reads.
  virtual std::set<std::string> writing_inputs() { return read_topics(); }
  virtual std::set<std::string> stopping_inputs() { return read_topics(); }
  /// The topics this host reads (the keys of take_inputs()).
  std::set<std::string> read_topics() {
    std::set<std::string> out;
    for (const auto& [topic, n] : take_inputs()) out.insert(topic);
    return out;
  }
};

/// Where a client's wall time went over its ticks (seconds, summed over the ticks; the
/// benchmarks' profile of the protocol, RUN_DIR/ports/<host>.json "lockstep").
struct TickProfile {
  double wait_tick_s = 0;    ///< from the previous ack until the next tick was taken
  double wait_inputs_s = 0;  ///< until the samples the tick announces had arrived (and were taken)
  double run_tick_s = 0;     ///< the host's tick: delivery, callbacks, timers
  double ack_s = 0;          ///< writing the ack
  std::uint64_t acks = 0;    ///< acks written (lookahead: only those that let another host on)
};

/// How a lockstep client's run ended.
struct ClientResult {
  bool failed = false;           ///< join timeout, missing inputs, or the master silent too long
  std::uint64_t ticks = 0;       ///< ticks run
  Time last{0};                  ///< simulation time of the last tick run
  TickProfile profile;           ///< wall time per phase over the ticks run
  bool peer_mode = false;        ///< ticks also started from the other hosts' acks
  std::uint64_t peer_ticks = 0;  ///< ticks started from the acks before the master's tick came
  bool lookahead = false;        ///< every host ran lookahead (ClockSpec::lookahead)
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
  void send(const Ack& a);
  bool await_inputs(const TopicCounts& expected, LockstepHost& host, dds::WaitSet& ws,
                    const StopRequest& stop, std::string& missing);
  // The ticks under lookahead, from tick 0 (once every host said READY with lookahead).
  void run_lookahead(LockstepHost& host, StopRequest& stop, AckLedger& peers, dds::WaitSet& data_ws,
                     ClientResult& result);
  std::string host_;
  ClockSpec spec_;
  std::set<std::string> hosts_;
  std::atomic<bool> peer_mode_{false};
  std::uint64_t acks_sent_ = 0;
  dds::Participant& participant_;
  std::unique_ptr<Endpoints> ep_;
};

}  // namespace encircle::runtime::lockstep
