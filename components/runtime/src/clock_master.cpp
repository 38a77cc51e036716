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

AckLedger::AckLedger(std::set<std::string> hosts, std::set<std::string> may_leave, Duration step)
    : hosts_(std::move(hosts)), may_leave_(std::move(may_leave)), step_(step) {}

void AckLedger::record(const Ack& a) {
  if (!hosts_.count(a.client)) return;
  if (a.state == Ack::State::kReady) {
    done_.emplace(a.client, -1);
    if (a.peer) peer_.insert(a.client);
    auto& st = la_[a.client];
    if (st.done < 0) {
      st.lookahead = a.lookahead;
      st.reads = a.reads;
      st.writing_inputs = a.writing_inputs;
      st.stopping_inputs = a.stopping_inputs;
      for (const auto& [topic, n] : a.written) st.writes.insert(topic);
    }
    return;
  }
  const std::int64_t tick = a.time.ns / std::max<std::int64_t>(1, step_.count());
  auto& st = la_[a.client];
  if (tick < st.done) return;  // an older ack (a host records its own acks as it sends them)
  st.done = tick;
  for (const auto& [topic, n] : a.written) st.writes.insert(topic);
  if (a.state == Ack::State::kLeaving) {
    st.horizon = {kNever, kNever};
    st.left = tick;
  } else if (a.next_write >= 0) {
    st.horizon = {a.next_write, std::max<std::int64_t>(0, a.next_stop)};
  } else {
    st.horizon = {tick + 1, tick + 1};  // no lookahead: anything at the next tick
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

bool AckLedger::all_lookahead() const {
  for (const auto& h : hosts_) {
    auto it = la_.find(h);
    if (it == la_.end() || !it->second.lookahead) return false;
  }
  return true;
}

AckLedger::HostState AckLedger::state_of(const std::string& h) const {
  auto it = la_.find(h);
  return it == la_.end() ? HostState{} : it->second;
}

// Every host's state by pointer (no copies: grants are computed whenever a host waits), with
// one host's replaced.
AckLedger::StateView AckLedger::states(const std::string& override_host,
                                       const HostState* override_state) const {
  static const HostState kNotReady{};  // may do anything from tick 0 on
  StateView st;
  for (const auto& [h, s] : la_) st.emplace(h, &s);
  for (const auto& h : hosts_) st.emplace(h, &kNotReady);
  if (override_state) st[override_host] = override_state;
  return st;
}

namespace {
bool intersects(const std::set<std::string>& a, const std::set<std::string>& b) {
  for (const auto& x : a) {
    if (b.count(x)) return true;
  }
  return false;
}
std::int64_t after(std::int64_t tick) {
  return tick >= kNever ? kNever : tick + 1;
}
}  // namespace

// A sample written at tick i is delivered at tick i+1 (HeldSamples). Host x, having finished
// tick d_x, has delivered everything written up to d_x - 1; from a host y that finished d_y >= d_x
// it may still receive samples written at d_x (so it may write at d_x + 1), from one behind it
// only what y writes from its next write on (delivered a tick later).
std::map<std::string, std::int64_t> AckLedger::next_writes(const StateView& st) const {
  std::map<std::string, std::int64_t> ew;
  for (const auto& [h, s] : st) ew[h] = std::max(s->done + 1, s->horizon.write);
  for (bool changed = true; changed;) {
    changed = false;
    for (const auto& [x, px] : st) {
      const HostState& sx = *px;
      if (sx.left) continue;  // writes no more
      for (const auto& topic : sx.writing_inputs) {
        for (const auto& [y, py] : st) {
          const HostState& sy = *py;
          if (!sy.writes.count(topic)) continue;
          const std::int64_t trig = sy.done >= sx.done ? sx.done + 1 : after(ew[y]);
          if (trig < ew[x]) {
            ew[x] = trig;
            changed = true;
          }
        }
      }
    }
  }
  return ew;
}

// How long host x lets host h run: the last tick h may run as far as x is concerned.
std::int64_t AckLedger::term(const std::string& x, const std::string& h, const StateView& st,
                             const std::map<std::string, std::int64_t>& ew) const {
  const HostState& sx = *st.at(x);
  if (sx.left) return *sx.left;  // it ends the run (a host of may_leave is no longer in hosts_)
  std::int64_t g = kNever;
  // Tick j needs x's samples written up to j-1: x finished j-1, or x writes nothing before j.
  if (intersects(sx.writes, st.at(h)->reads)) g = std::min(g, std::max(sx.done + 1, ew.at(x)));
  if (!may_leave_.count(x)) {
    // ... and no host that ends the run when it leaves may leave before j.
    std::int64_t es = std::max(sx.done + 1, sx.horizon.stop);
    for (const auto& topic : sx.stopping_inputs) {
      for (const auto& [y, sy] : st) {
        if (sy->writes.count(topic))
          es = std::min(es, sy->done >= sx.done ? sx.done + 1 : after(ew.at(y)));
      }
    }
    g = std::min(g, es);
  }
  return g;
}

std::int64_t AckLedger::grant(const std::string& h, const std::string& override_host,
                              const HostState* override_state) const {
  const auto st = states(override_host, override_state);
  const auto ew = next_writes(st);
  std::int64_t g = kNever;
  for (const auto& x : hosts_) {
    if (x != h) g = std::min(g, term(x, h, st, ew));
  }
  return g;
}

// Its ack is worth sending when it raises what this host lets some other host run, whatever the
// others let it: were each host to wait until its ack alone let another on, hosts holding each
// other back would wait for ever.
bool AckLedger::ack_unblocks(const std::string& self, const HostState& now) const {
  const auto st = states({}, nullptr);
  const auto ew = next_writes(st);
  const auto st_now = states(self, &now);
  const auto ew_now = next_writes(st_now);
  for (const auto& o : hosts_) {
    if (o == self) continue;
    if (term(self, o, st_now, ew_now) > term(self, o, st, ew)) return true;
  }
  return false;
}

std::string AckLedger::holding_back(const std::string& h) const {
  const auto st = states({}, nullptr);
  const auto ew = next_writes(st);
  const std::int64_t g = grant(h);
  std::string out;
  for (const auto& x : hosts_) {
    if (x == h || term(x, h, st, ew) != g) continue;
    const HostState& sx = *st.at(x);
    out += (out.empty() ? "" : ", ") + x +
           (sx.left ? " (left after tick " + std::to_string(*sx.left) + ")"
                    : " (finished tick " + std::to_string(sx.done) + ")");
  }
  return out;
}

std::int64_t AckLedger::end_tick() const {
  std::int64_t e = kNever;
  for (const auto& h : hosts_) {
    auto it = la_.find(h);
    if (it != la_.end() && it->second.left && !may_leave_.count(h))
      e = std::min(e, *it->second.left);
  }
  return e;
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
      ledger_(std::move(hosts), spec.may_leave, spec.step),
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
