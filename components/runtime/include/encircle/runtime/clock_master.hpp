#pragma once
/// @file
/// The lockstep clock master (docs/architecture.md, "Time"): waits until every host of the
/// deployment is ready, then publishes tick k with the written counts of tick k-1 and waits for
/// every host's ack before tick k+1; a host leaving, a stop request or a timeout ends the run —
/// except a host of clock.may_leave, which is dropped (its written counts stay in the totals, so
/// what it wrote before leaving is still awaited and delivered) and the run goes on.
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
  explicit AckLedger(std::set<std::string> hosts, std::set<std::string> may_leave = {});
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

 private:
  std::string missing(std::int64_t at_least_ns) const;
  std::set<std::string> hosts_;
  std::set<std::string> may_leave_;
  std::vector<Dropped> dropped_;
  std::map<std::string, std::int64_t> done_;    // host -> last finished tick time (ns), -1 = ready
  std::map<std::string, TopicCounts> written_;  // host -> topic -> count
  std::set<std::string> peer_;                  // hosts whose READY said peer mode
  std::string leaving_reason_;
  Time leaving_time_{0};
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
