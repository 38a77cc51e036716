#include "encircle/runtime/clock_master.hpp"

#include <stdexcept>
#include <thread>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/runtime/log.hpp"
#include "lockstep_msg.hpp"

namespace encircle::runtime::lockstep {
namespace {

// While joining the master polls for acks at this period (joins take seconds: discovery).
constexpr Duration kJoinPoll = std::chrono::milliseconds(50);
// While a tick runs the master waits for acks in slices this long, to notice a stop request or a
// host leaving without waiting for the whole tick timeout.
constexpr Duration kTickPoll = std::chrono::milliseconds(20);
// When every host is in peer mode the master only follows the acks (for rt/clock, a host leaving,
// the tick timeout): it takes them at this period instead of waking for each one.
constexpr Duration kPeerFollowPoll = std::chrono::milliseconds(5);
// After the last tick: time for the clients to receive it before the master's writer goes away.
constexpr Duration kLastTickDelivery = std::chrono::seconds(1);

const Logger& log() {
  static const Logger l("container");
  return l;
}

}  // namespace

AckLedger::AckLedger(std::set<std::string> hosts, std::set<std::string> may_leave)
    : hosts_(std::move(hosts)), may_leave_(std::move(may_leave)) {}

void AckLedger::record(const Ack& a) {
  if (!hosts_.count(a.client)) return;
  if (a.state == Ack::State::kReady) {
    done_.emplace(a.client, -1);
    if (a.peer) peer_.insert(a.client);
    return;
  }
  done_[a.client] = a.time.ns;
  auto& w = written_[a.client];
  for (const auto& [topic, n] : a.written) w[topic] = n;
  if (a.state == Ack::State::kLeaving && may_leave_.count(a.client)) {
    // Its cumulative counts stay in written_: the samples it wrote are still awaited.
    hosts_.erase(a.client);
    done_.erase(a.client);
    dropped_.push_back({a.client, a.time, a.detail});
    return;
  }
  if (a.state == Ack::State::kLeaving && leaving_reason_.empty()) {
    leaving_reason_ = a.client + " left: " + a.detail;
    leaving_time_ = a.time;
  }
}

std::string AckLedger::missing(std::int64_t at_least) const {
  std::string m;
  for (const auto& h : hosts_) {
    auto it = done_.find(h);
    if (it == done_.end() || it->second < at_least) m += (m.empty() ? "" : ", ") + h;
  }
  return m;
}

std::string AckLedger::not_ready() const {
  return missing(-1);
}
bool AckLedger::all_peer() const {
  for (const auto& h : hosts_) {
    if (!peer_.count(h)) return false;
  }
  return true;
}
std::string AckLedger::not_done(Time t) const {
  return missing(t.ns);
}

TopicCounts AckLedger::totals() const {
  TopicCounts totals;
  for (const auto& [h, w] : written_) {
    for (const auto& [topic, n] : w) totals[topic] += n;
  }
  return totals;
}

struct ClockMaster::Endpoints {
  dds::Writer<msg::LockstepTick> ticks;
  dds::Writer<ros_msg::Clock> ros_clock;
  dds::Reader<msg::ClockAck> acks;
  explicit Endpoints(dds::Participant& p)
      : ticks(p, kTickTopic, protocol_qos()),
        ros_clock(p, kClockTopic,
                  dds::QosProfile{}),  // best effort keep last 1: ROS 2 tools (use_sim_time)
        acks(p, kAckTopic, protocol_qos()) {}
};

ClockMaster::ClockMaster(dds::Participant& participant, const ClockSpec& spec,
                         std::set<std::string> hosts)
    : spec_(spec),
      ledger_(std::move(hosts), spec.may_leave),
      ep_(std::make_unique<Endpoints>(participant)) {}

ClockMaster::~ClockMaster() = default;

void ClockMaster::pump() {
  for (const auto& s : ep_->acks.take()) ledger_.record(from_msg(s.data));
  for (; reported_drops_ < ledger_.dropped().size(); ++reported_drops_) {
    const auto& d = ledger_.dropped()[reported_drops_];
    log().info("clock master: {} left after t = {:.3f} s ({}); dropped, the run goes on without it",
               d.host, d.time.seconds(), d.detail);
  }
}

void ClockMaster::run(const StopRequest& stop) {
  const auto& hosts = ledger_.hosts();
  // Join.
  const Time join_start = steady_now();
  Time last_report = join_start;
  while (!ledger_.not_ready().empty()) {
    if (stop.requested()) return;
    if (!ledger_.leaving_reason().empty())
      throw std::runtime_error("while joining, " + ledger_.leaving_reason());
    if (steady_now() - join_start > spec_.join_timeout) {
      throw std::runtime_error("hosts did not join within " +
                               std::to_string(to_seconds(spec_.join_timeout)) +
                               " s: " + ledger_.not_ready());
    }
    if (steady_now() - last_report > kProgressReportPeriod) {
      log().info("clock master waiting for hosts: {}", ledger_.not_ready());
      last_report = steady_now();
    }
    ep_->acks.wait_for_data(kJoinPoll);
    pump();
  }
  if (!ep_->ticks.wait_for_readers(static_cast<int>(hosts.size()), spec_.join_timeout)) {
    throw std::runtime_error("not every host's tick reader matched");
  }
  // Every host in peer mode: after the first tick they tick each other (their acks); the master
  // follows the acks only.
  const bool follow = ledger_.all_peer();
  log().info("clock master: {} hosts joined; step {} ms, rate {}{}", hosts.size(),
             to_seconds(spec_.step) * 1e3,
             spec_.rate == 0 ? std::string("max") : std::to_string(spec_.rate),
             follow ? "; every host in peer mode, the acks drive the ticks" : "");
  // Ticks.
  std::string leaving_reason;
  const Time wall_start = steady_now();
  for (std::int64_t k = 0;; ++k) {
    const Time t{k * spec_.step.count()};
    if (spec_.rate > 0) {
      const Time due = wall_start + seconds_to_duration(t.seconds() / spec_.rate);
      const Duration wait = due - steady_now();
      if (wait.count() > 0) std::this_thread::sleep_for(wait);
    }
    const Time tick_start = steady_now();
    dds::Sample<msg::LockstepTick> tick;
    to_msg(Tick{static_cast<std::uint64_t>(k), t, ledger_.totals()}, *tick);
    if (k == 0 || !follow) ep_->ticks.write(*tick);
    ep_->ros_clock.write(ros_msg::Clock{dds::to_msg_time(t)});
    ++ticks_;
    while (!ledger_.not_done(t).empty()) {
      if (stop.requested() && leaving_reason.empty()) leaving_reason = stop.reason();
      if (steady_now() - tick_start > spec_.tick_timeout) {
        throw std::runtime_error(
            "tick at t = " + std::to_string(t.seconds()) + " s: no answer within " +
            std::to_string(to_seconds(spec_.tick_timeout)) + " s from " + ledger_.not_done(t));
      }
      if (follow) {
        std::this_thread::sleep_for(kPeerFollowPoll);
      } else {
        ep_->acks.wait_for_data(kTickPoll);
      }
      pump();
      if (leaving_reason.empty()) leaving_reason = ledger_.leaving_reason();
      if (!leaving_reason.empty() &&
          ep_->acks.matched().current_count < static_cast<int>(ledger_.hosts().size()))
        break;
    }
    tick_seconds_ += to_seconds(steady_now() - tick_start);
    if (leaving_reason.empty()) leaving_reason = ledger_.leaving_reason();
    if (!leaving_reason.empty()) {
      log().info("clock master: ending the run at t = {:.3f} s ({})", t.seconds(), leaving_reason);
      break;
    }
  }
  ep_->ticks.wait_for_acks(kLastTickDelivery);
}

}  // namespace encircle::runtime::lockstep
