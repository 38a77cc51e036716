#pragma once
/// @file
/// The lockstep clock master (docs/architecture.md, "Time"): waits until every host of the
/// deployment is ready, then publishes tick k with the written counts of tick k-1 and waits for
/// every host's ack before tick k+1; a host leaving, a stop request or a timeout ends the run —
/// except a host of clock.may_leave, which is dropped (its written counts stay in the totals, so
/// what it wrote before leaving is still awaited and delivered) and the run goes on.
#include <map>
#include <optional>
#include <set>
#include <string>

#include "encircle/dds/participant.hpp"
#include "encircle/runtime/lockstep.hpp"
#include "encircle/runtime/manifest.hpp"

namespace encircle::runtime::lockstep {

/// The master's record of the clients' acks: who is ready, the last tick each finished, what each
/// has written, and why the first one to leave left. Plain data: no DDS.
class AckLedger {
 public:
  /// A host leaving that was dropped: who, the simulation time of its last finished tick, why.
  struct Dropped {
    std::string host;
    Time time{0};
    std::string detail;
  };
  /// `step`: the tick (lookahead computes in ticks: the tick of an ack is its time / step).
  explicit AckLedger(std::set<std::string> hosts, std::set<std::string> may_leave = {},
                     Duration step = std::chrono::milliseconds(10));
  /// Records one ack; acks of clients that are not hosts of the deployment are ignored.
  void record(const Ack& ack);
  /// Hosts not ready yet, comma-separated ("" when every host is ready).
  std::string not_ready() const;
  /// Every host said READY in peer mode (Ack::peer): the hosts start their ticks from each
  /// other's acks and need no tick from the master after the first.
  bool all_peer() const;
  /// Hosts that have not finished the tick at time t ("" when all have).
  std::string not_done(Time t) const;
  /// Samples written by all hosts together, per topic (what the next tick announces).
  TopicCounts totals() const;
  /// "<host> left: <detail>" for the first host that left, "" while none has (hosts of
  /// may_leave are dropped instead: no longer waited for, listed in dropped()).
  const std::string& leaving_reason() const { return leaving_reason_; }
  /// The simulation time of that host's last tick (its LEAVING ack's time).
  Time leaving_time() const { return leaving_time_; }
  const std::set<std::string>& hosts() const { return hosts_; }
  const std::vector<Dropped>& dropped() const { return dropped_; }

  // ---- lookahead (docs/architecture.md, "Time") ----
  /// What a host's acks said, for lookahead: its last finished tick (-1: only READY), its next
  /// write / stop ticks (0 from READY: its timers start at the first tick) and what it declared.
  struct HostState {
    std::int64_t done = -1;
    Horizon horizon{0, 0};
    std::set<std::string> writes;  ///< topics it writes (the keys of its written counts)
    std::set<std::string> reads, writing_inputs, stopping_inputs;
    bool lookahead = false;            ///< its READY said lookahead
    std::optional<std::int64_t> left;  ///< the tick after which it left (LEAVING)
  };
  /// Every host is ready and every READY said lookahead.
  bool all_lookahead() const;
  /// The last tick host h may run now: every host it reads from has finished the tick before or
  /// cannot write before it (its next write, lowered by what its writing callbacks may receive:
  /// a sample written at tick i is delivered at i+1), and no host that can end the run (a host of
  /// may_leave cannot) may do so before it; a host that left caps it at its last tick. kNever:
  /// nothing holds h back. With `override_host`, that host's state is `*override_state` instead.
  std::int64_t grant(const std::string& h, const std::string& override_host = {},
                     const HostState* override_state = nullptr) const;
  /// Whether host `self` in state `now` (instead of what its last ack said) lets another host run
  /// further as far as `self` is concerned: then its ack is worth sending.
  bool ack_unblocks(const std::string& self, const HostState& now) const;
  /// The hosts holding h back at its grant (for the timeout's message).
  std::string holding_back(const std::string& h) const;
  /// The state the acks gave for host h (a default one for an unknown host).
  HostState state_of(const std::string& h) const;
  /// The tick after which the first host that ends the run left (kNever: none).
  std::int64_t end_tick() const;

 private:
  std::string missing(std::int64_t at_least_ns) const;
  using StateView = std::map<std::string, const HostState*>;
  // Next write tick of every host after lowering by the writing callbacks' inputs (fixpoint).
  std::map<std::string, std::int64_t> next_writes(const StateView& st) const;
  StateView states(const std::string& override_host, const HostState* override_state) const;
  std::int64_t term(const std::string& x, const std::string& h, const StateView& st,
                    const std::map<std::string, std::int64_t>& ew) const;
  std::set<std::string> hosts_;
  std::set<std::string> may_leave_;
  std::vector<Dropped> dropped_;
  std::map<std::string, std::int64_t> done_;    // host -> last finished tick time (ns), -1 = ready
  std::map<std::string, TopicCounts> written_;  // host -> topic -> count
  std::set<std::string> peer_;                  // hosts whose READY said peer mode
  std::string leaving_reason_;
  Time leaving_time_{0};
  Duration step_;
  std::map<std::string, HostState> la_;  // host -> lookahead state (dropped hosts kept)
};

/// Drives the simulation clock of one deployment. Owns the tick and ROS clock writers and the ack
/// reader on the given participant.
class ClockMaster {
 public:
  ClockMaster(dds::Participant& participant, const ClockSpec& spec, std::set<std::string> hosts);
  ~ClockMaster();
  ClockMaster(const ClockMaster&) = delete;
  ClockMaster& operator=(const ClockMaster&) = delete;
  /// Joins every host, then ticks until a host leaves or `stop` is requested (the hosts are told
  /// through the next tick's acks: a stopping client acks LEAVING). Throws std::runtime_error when
  /// the hosts do not join or a tick is not answered within the manifest's timeouts.
  void run(const StopRequest& stop);
  /// Ticks published so far.
  std::uint64_t ticks() const { return ticks_; }
  /// Wall time from publishing a tick until every host had answered it, summed over the ticks.
  double tick_seconds() const { return tick_seconds_; }

 private:
  struct Endpoints;
  void pump();
  ClockSpec spec_;
  AckLedger ledger_;
  std::unique_ptr<Endpoints> ep_;
  std::uint64_t ticks_ = 0;
  double tick_seconds_ = 0;
  std::size_t reported_drops_ = 0;
};

}  // namespace encircle::runtime::lockstep
