#include "encircle/runtime/lockstep_client.hpp"

#include <optional>
#include <sstream>
#include <thread>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/waitset.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/runtime/clock_master.hpp"
#include "encircle/runtime/log.hpp"
#include "lockstep_msg.hpp"

namespace encircle::runtime::lockstep {
namespace {

// Discovery takes seconds; the join loop checks the matched counts at this period.
constexpr Duration kJoinPoll = std::chrono::milliseconds(5);
// Longest wait for the next tick before checking whether the master is still there.
constexpr Duration kTickWait = std::chrono::milliseconds(200);
// While inputs of a tick are still in flight the client waits for data in slices this long.
constexpr Duration kInputPoll = std::chrono::milliseconds(5);
// After joining, how long a host waits for its ack reader to match every host's ack writer
// before it follows the master's ticks only (peer mode off).
constexpr Duration kPeerMatchWait = std::chrono::seconds(1);
// Lookahead: a host that lets nobody on still acks at least this often (wall time), for the
// master's tick timeout and rt/clock.
constexpr Duration kLookaheadProgressAck = std::chrono::milliseconds(100);

bool wants_lookahead(const ClockSpec& spec) {
  return spec.lookahead.value_or(spec.peer_acks != false) && spec.rate == 0;
}

const Logger& log() {
  static const Logger l("container");
  return l;
}

}  // namespace

struct LockstepClient::Endpoints {
  dds::Reader<msg::LockstepTick> ticks;
  dds::Writer<msg::ClockAck> acks;
  std::unique_ptr<dds::Reader<msg::ClockAck>> peer_acks;  // peer mode; null when not permitted
  Endpoints(dds::Participant& p, bool peer, const std::string& host)
      : ticks(p, kTickTopic, protocol_qos()), acks(p, kAckTopic, protocol_qos()) {
    if (!peer) return;
    try {
      peer_acks = std::make_unique<dds::Reader<msg::ClockAck>>(p, kAckTopic, protocol_qos());
    } catch (const std::exception& e) {
      // E.g. DDS Security's access control grants this host no subscription to the acks.
      log().info("{}: cannot read the other hosts' acks ({}): ticks from the master only", host,
                 e.what());
    }
  }
};

LockstepClient::LockstepClient(dds::Participant& participant, std::string host,
                               const ClockSpec& spec, std::set<std::string> hosts)
    : host_(std::move(host)),
      spec_(spec),
      hosts_(std::move(hosts)),
      participant_(participant),
      ep_(std::make_unique<Endpoints>(
          participant,
          (spec_.peer_acks.value_or(hosts_.size() == 1) || wants_lookahead(spec_)) &&
              hosts_.count(host_) > 0,
          host_)) {}

LockstepClient::~LockstepClient() = default;

std::string LockstepClient::unmatched(LockstepHost& host) const {
  std::string out = host.unmatched_ports();
  if (ep_->ticks.matched().current_count < 1)
    out += std::string(out.empty() ? "" : "; ") + "clock master";
  // The ack writer matches the master's reader, and this host's own peer reader when it has one.
  if (ep_->acks.matched().current_count < (ep_->peer_acks ? 2 : 1))
    out += std::string(out.empty() ? "" : "; ") + "clock master (acks)";
  return out;
}

void LockstepClient::ack(Ack::State state, std::uint64_t tick, Time t, const std::string& detail,
                         LockstepHost& host, bool peer) {
  Ack x{host_, state, tick, t, detail, host.written()};
  x.peer = peer;
  if (state == Ack::State::kReady && peer && wants_lookahead(spec_)) {
    x.lookahead = true;
    x.reads = host.read_topics();
    x.writing_inputs = host.writing_inputs();
    x.stopping_inputs = host.stopping_inputs();
  }
  send(x);
}

void LockstepClient::send(const Ack& x) {
  dds::Sample<msg::ClockAck> a;
  to_msg(x, *a);
  ep_->acks.write(*a);
  ++acks_sent_;
}

bool LockstepClient::await_inputs(const TopicCounts& expected, LockstepHost& host, dds::WaitSet& ws,
                                  const StopRequest& stop, std::string& missing) {
  const Time start = steady_now();
  for (;;) {
    missing.clear();
    const TopicCounts received = host.take_inputs();
    for (const auto& [topic, have] : received) {
      auto it = expected.find(topic);
      if (it != expected.end() && have < it->second) {
        missing += (missing.empty() ? "" : "; ") + topic + " " + std::to_string(have) + "/" +
                   std::to_string(it->second);
      }
    }
    if (missing.empty()) return true;
    if (steady_now() - start > spec_.tick_timeout || stop.requested()) return false;
    ws.wait(kInputPoll);
  }
}

ClientResult LockstepClient::run(LockstepHost& host, StopRequest& stop) {
  ClientResult result;
  // 1. Join: every endpoint matched with its peers in the deployment.
  const Time join_start = steady_now();
  Time last_report = join_start;
  for (;;) {
    if (stop.requested()) return result;
    const std::string missing = unmatched(host);
    if (missing.empty()) break;
    const Time now = steady_now();
    if (now - join_start > spec_.join_timeout) {
      result.failed = true;
      stop.request("join timeout after " + std::to_string(to_seconds(spec_.join_timeout)) +
                   " s, unmatched: " + missing);
      log().error("{}", stop.reason());
      return result;
    }
    if (now - last_report > kProgressReportPeriod) {
      log().info("waiting for peers: {}", missing);
      last_report = now;
    }
    std::this_thread::sleep_for(kJoinPoll);
  }
  // Peer mode: this host also reads every host's acks, so it starts a tick as soon as the last
  // ack of the previous one is in — one message after the slowest host instead of two (its ack
  // to the master, the master's tick). Only when every host's ack writer matched this host's
  // reader and this host's writer matched every host's reader and the master's (so no ack from
  // tick 0 on can miss a host; a secured deployment may not grant the readers), and when the run
  // is not paced (rate 0). The READY ack tells the master, which stops ticking once every host is
  // in peer mode.
  std::optional<AckLedger> peers;
  if (ep_->peer_acks && spec_.rate == 0) {
    const int n = static_cast<int>(hosts_.size());
    auto all_matched = [&] {
      return ep_->peer_acks->matched().current_count >= n &&
             ep_->acks.matched().current_count >= n + 1;
    };
    const Time until = steady_now() + kPeerMatchWait;
    while (!all_matched() && steady_now() < until && !stop.requested())
      std::this_thread::sleep_for(kJoinPoll);
    if (all_matched()) {
      peers.emplace(hosts_, spec_.may_leave, spec_.step);
    } else {
      log().info(
          "{}: the other hosts' acks do not all reach this host (readers {}/{}, writer {}/{}): "
          "ticks from the master only",
          host_, ep_->peer_acks->matched().current_count, n, ep_->acks.matched().current_count,
          n + 1);
      ep_->peer_acks.reset();  // unread, it would hold every ack of the run
    }
  }
  log().info("{}: all endpoints matched; ready for the clock{}", host_,
             peers ? " (peer mode)" : "");
  ack(Ack::State::kReady, 0, Time{0}, "", host, peers.has_value());

  // 2. Ticks.
  dds::WaitSet tick_ws(participant_);
  tick_ws.attach(ep_->ticks.read_condition(), 1);
  if (peers) tick_ws.attach(ep_->peer_acks->read_condition(), 2);
  dds::WaitSet data_ws(participant_);
  dds_attach_t token = 0;
  for (const auto* r : host.readers()) data_ws.attach(r->read_condition(), token++);
  result.peer_mode = peers.has_value();
  peer_mode_ = result.peer_mode;
  std::uint64_t next_k = 0;  // the tick to run next
  Time last_ready = steady_now();
  Time last_tick_wall = steady_now();
  Time t{0};
  bool leaving = false;
  TickProfile& prof = result.profile;
  Time mark = steady_now();  // start of the phase being timed
  auto lap = [&mark](double& into) {
    const Time now = steady_now();
    into += to_seconds(now - mark);
    mark = now;
  };
  while (!leaving) {
    if (stop.requested()) {
      ack(Ack::State::kLeaving, result.ticks, t, stop.reason(), host);
      break;
    }
    tick_ws.wait(kTickWait);
    // The next tick: the master's, or (peer mode) as soon as every host's ack of the previous
    // tick is in, whichever comes first. Both announce the same tick at the same time; the
    // written counts may differ only by samples written during the tick itself (a host ahead by
    // a tick), which are held back by their timestamps anyway (HeldSamples).
    std::vector<Tick> pending;
    for (const auto& s : ep_->ticks.take()) {
      Tick tk = from_msg(s.data);
      if (tk.k >= next_k) pending.push_back(std::move(tk));  // else run already, from peers
    }
    std::string peer_leaving;
    if (peers && pending.empty()) {
      for (const auto& s : ep_->peer_acks->take()) peers->record(from_msg(s.data));
      // A host that left after its tick at time L: every other host still runs the ticks up to
      // L (as the master's ticks would have it), then ends.
      const bool left = !peers->leaving_reason().empty();
      if (left && t >= peers->leaving_time()) {
        peer_leaving = peers->leaving_reason();
      } else if (next_k > 0 && peers->not_done(t).empty()) {
        pending.push_back(Tick{next_k, Time{static_cast<std::int64_t>(next_k) * spec_.step.count()},
                               peers->totals()});
        ++result.peer_ticks;
      }
    }
    lap(prof.wait_tick_s);
    if (peers && next_k == 0 && !pending.empty() && pending.front().k == 0 &&
        wants_lookahead(spec_)) {
      // Every host is ready (the master ticked): lookahead when every READY says so. The READYs
      // were written after every reader matched, so they all arrive.
      const Time until = steady_now() + spec_.tick_timeout;
      while (!peers->not_ready().empty() && steady_now() < until && !stop.requested()) {
        tick_ws.wait(kInputPoll);
        for (const auto& s : ep_->peer_acks->take()) peers->record(from_msg(s.data));
      }
      if (peers->all_lookahead()) {
        log().info("{}: lookahead (every host declared what its callbacks write)", host_);
        run_lookahead(host, stop, *peers, data_ws, result);
        result.profile.acks = acks_sent_;
        return result;
      }
      log().info("{}: not every host runs lookahead ({}): ticks from the acks", host_,
                 peers->not_ready().empty() ? "a host's READY did not say so"
                                            : "no READY from " + peers->not_ready());
    }
    if (pending.empty()) {
      if (!peer_leaving.empty()) {
        stop.request(peer_leaving);
        break;
      }
      // In peer mode the master may end its run a little before this host has seen the last
      // acks (it ends when it sees a host leave): the acks decide, unless a host is gone without
      // a word (its writer unmatched, no LEAVING ack).
      if (ep_->ticks.matched().current_count == 0 &&
          (!peers || next_k == 0 ||
           ep_->peer_acks->matched().current_count < static_cast<int>(peers->hosts().size()))) {
        stop.request("clock master left");
        break;
      }
      if (steady_now() - last_tick_wall > spec_.tick_timeout + spec_.join_timeout) {
        result.failed = true;
        stop.request("no clock tick for " +
                     std::to_string(to_seconds(steady_now() - last_tick_wall)) + " s");
        break;
      }
      if (next_k == 0 && steady_now() - last_ready >= kTickWait) {
        // Until the first tick, READY again: the first one may have gone out before the master's
        // reader matched this writer (the match count also counts the other hosts' readers).
        ack(Ack::State::kReady, 0, Time{0}, "", host, peers.has_value());
        last_ready = steady_now();
      }
      continue;
    }
    last_tick_wall = steady_now();
    for (const auto& tk : pending) {
      std::string missing;
      const bool arrived = await_inputs(tk.written, host, data_ws, stop, missing);
      lap(prof.wait_inputs_s);
      if (!arrived) {
        result.failed = true;
        stop.request("tick " + std::to_string(tk.k) +
                     ": inputs written at the previous tick did not arrive within " +
                     std::to_string(to_seconds(spec_.tick_timeout)) + " s: " + missing);
        log().error("{}", stop.reason());
        ack(Ack::State::kLeaving, result.ticks, tk.time, stop.reason(), host);
        leaving = true;
        break;
      }
      t = tk.time;
      next_k = tk.k + 1;
      host.run_tick(t);
      ++result.ticks;
      lap(prof.run_tick_s);
      std::string reason = host.end_of_run(t);
      if (reason.empty() && stop.requested()) reason = stop.reason();
      if (const auto at = spec_.leave_at.find(host_);
          reason.empty() && at != spec_.leave_at.end() && t.ns >= at->second.count()) {
        std::ostringstream text;
        text << "clock.leave_at " << to_seconds(at->second) << " s reached";
        reason = text.str();
      }
      if (!reason.empty()) {
        stop.request(reason);
        ack(Ack::State::kLeaving, result.ticks, t, reason, host);
        leaving = true;
        break;
      }
      ack(Ack::State::kTickDone, result.ticks, t, "", host);
      lap(prof.ack_s);
    }
    host.idle();
    mark = steady_now();
  }
  result.last = t;
  result.profile.acks = acks_sent_;
  return result;
}

void LockstepClient::run_lookahead(LockstepHost& host, StopRequest& stop, AckLedger& peers,
                                   dds::WaitSet& data_ws, ClientResult& result) {
  result.lookahead = true;
  dds::WaitSet ack_ws(participant_);
  ack_ws.attach(ep_->peer_acks->read_condition(), 1);
  const std::int64_t step = spec_.step.count();
  std::optional<std::int64_t> leave_tick;
  if (const auto at = spec_.leave_at.find(host_); at != spec_.leave_at.end())
    leave_tick = tick_at_or_after(Time{at->second.count()}, spec_.step);
  TickProfile& prof = result.profile;
  Time mark = steady_now();
  auto lap = [&mark](double& into) {
    const Time now = steady_now();
    into += to_seconds(now - mark);
    mark = now;
  };
  auto take_acks = [&] {
    for (const auto& s : ep_->peer_acks->take()) peers.record(from_msg(s.data));
  };
  std::int64_t next = 0;  // the tick to run next
  Time t{0};              // the last tick run
  Time last_ack_wall = steady_now();
  Time last_progress = steady_now();
  // This host's state after its last tick, as its next ack would tell it.
  auto current = [&](std::int64_t done) {
    AckLedger::HostState st = peers.state_of(host_);
    st.done = done;
    const auto up = host.upcoming(t);
    st.horizon = {tick_at_or_after(up.write, spec_.step), tick_at_or_after(up.stop, spec_.step)};
    if (leave_tick) st.horizon.stop = std::min(st.horizon.stop, *leave_tick);
    return st;
  };
  auto ack_done = [&](const AckLedger::HostState& st) {
    Ack x{host_, Ack::State::kTickDone, result.ticks, t, "", host.written()};
    x.next_write = st.horizon.write;
    x.next_stop = st.horizon.stop;
    send(x);
    peers.record(x);  // its own view at once (its reader gets it too)
    last_ack_wall = steady_now();
  };
  auto leave = [&](const std::string& reason) {
    stop.request(reason);
    send(Ack{host_, Ack::State::kLeaving, result.ticks, t, reason, host.written()});
  };
  for (;;) {
    if (stop.requested()) {
      leave(stop.reason());
      break;
    }
    take_acks();
    const std::int64_t end = peers.end_tick();
    if (next > end) {
      // A host that ends the run left after tick `end`, which this host has run: the run ends
      // here, as with the master's ticks.
      stop.request(peers.leaving_reason());
      break;
    }
    const std::int64_t g = std::min(peers.grant(host_), end);
    lap(prof.wait_tick_s);
    if (next <= g) {
      const TopicCounts expected = peers.totals();
      bool ended = false;
      for (; next <= g; ++next) {
        std::string missing;
        const bool arrived = await_inputs(expected, host, data_ws, stop, missing);
        lap(prof.wait_inputs_s);
        if (!arrived) {
          result.failed = true;
          const std::string reason =
              "tick " + std::to_string(next) + ": inputs written before it did not arrive within " +
              std::to_string(to_seconds(spec_.tick_timeout)) + " s: " + missing;
          log().error("{}", reason);
          leave(reason);
          ended = true;
          break;
        }
        t = Time{next * step};
        host.run_tick(t);
        ++result.ticks;
        lap(prof.run_tick_s);
        std::string reason = host.end_of_run(t);
        if (reason.empty() && stop.requested()) reason = stop.reason();
        if (reason.empty() && leave_tick && next >= *leave_tick) {
          std::ostringstream text;
          text << "clock.leave_at " << to_seconds(spec_.leave_at.at(host_)) << " s reached";
          reason = text.str();
        }
        if (!reason.empty()) {
          leave(reason);
          ended = true;
          break;
        }
        host.idle();
        if (steady_now() - last_ack_wall > kLookaheadProgressAck) ack_done(current(next));
        lap(prof.ack_s);
      }
      if (ended) break;
      last_progress = steady_now();
      continue;  // the acks that came meanwhile may let it run further
    }
    // Held back: ack if that lets another host run further (it may be what they wait for).
    if (const auto st = current(next - 1); peers.ack_unblocks(host_, st)) ack_done(st);
    host.idle();
    lap(prof.ack_s);
    ack_ws.wait(kTickWait);
    if (ep_->peer_acks->matched().current_count < static_cast<int>(peers.hosts().size()) &&
        ep_->ticks.matched().current_count == 0) {
      stop.request("clock master left");
      break;
    }
    if (steady_now() - last_progress > spec_.tick_timeout) {
      result.failed = true;
      const std::string reason = "lookahead: no tick after " + std::to_string(next - 1) +
                                 " could run within " +
                                 std::to_string(to_seconds(spec_.tick_timeout)) +
                                 " s, waiting for " + peers.holding_back(host_);
      log().error("{}", reason);
      leave(reason);
      break;
    }
  }
  result.last = t;
}

}  // namespace encircle::runtime::lockstep
