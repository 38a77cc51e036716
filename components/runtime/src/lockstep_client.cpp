#include "encircle/runtime/lockstep_client.hpp"

#include <sstream>
#include <thread>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/waitset.hpp"
#include "encircle/dds/writer.hpp"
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

const Logger& log() {
  static const Logger l("container");
  return l;
}

}  // namespace

struct LockstepClient::Endpoints {
  dds::Reader<msg::LockstepTick> ticks;
  dds::Writer<msg::ClockAck> acks;
  explicit Endpoints(dds::Participant& p)
      : ticks(p, kTickTopic, protocol_qos()), acks(p, kAckTopic, protocol_qos()) {}
};

LockstepClient::LockstepClient(dds::Participant& participant, std::string host,
                               const ClockSpec& spec)
    : host_(std::move(host)),
      spec_(spec),
      participant_(participant),
      ep_(std::make_unique<Endpoints>(participant)) {}

LockstepClient::~LockstepClient() = default;

std::string LockstepClient::unmatched(LockstepHost& host) const {
  std::string out = host.unmatched_ports();
  if (ep_->ticks.matched().current_count < 1)
    out += std::string(out.empty() ? "" : "; ") + "clock master";
  if (ep_->acks.matched().current_count < 1)
    out += std::string(out.empty() ? "" : "; ") + "clock master (acks)";
  return out;
}

void LockstepClient::ack(Ack::State state, std::uint64_t tick, Time t, const std::string& detail,
                         LockstepHost& host) {
  dds::Sample<msg::ClockAck> a;
  to_msg(Ack{host_, state, tick, t, detail, host.written()}, *a);
  ep_->acks.write(*a);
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
  log().info("{}: all endpoints matched; ready for the clock", host_);
  ack(Ack::State::kReady, 0, Time{0}, "", host);

  // 2. Ticks.
  dds::WaitSet tick_ws(participant_);
  tick_ws.attach(ep_->ticks.read_condition(), 1);
  dds::WaitSet data_ws(participant_);
  dds_attach_t token = 0;
  for (const auto* r : host.readers()) data_ws.attach(r->read_condition(), token++);
  Time last_tick_wall = steady_now();
  Time t{0};
  bool leaving = false;
  while (!leaving) {
    if (stop.requested()) {
      ack(Ack::State::kLeaving, result.ticks, t, stop.reason(), host);
      break;
    }
    tick_ws.wait(kTickWait);
    std::vector<Tick> pending;
    for (const auto& s : ep_->ticks.take()) pending.push_back(from_msg(s.data));
    if (pending.empty()) {
      if (ep_->ticks.matched().current_count == 0) {
        stop.request("clock master left");
        break;
      }
      if (steady_now() - last_tick_wall > spec_.tick_timeout + spec_.join_timeout) {
        result.failed = true;
        stop.request("no clock tick for " +
                     std::to_string(to_seconds(steady_now() - last_tick_wall)) + " s");
        break;
      }
      continue;
    }
    last_tick_wall = steady_now();
    for (const auto& tk : pending) {
      std::string missing;
      if (!await_inputs(tk.written, host, data_ws, stop, missing)) {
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
      host.run_tick(t);
      ++result.ticks;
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
    }
    host.idle();
  }
  result.last = t;
  return result;
}

}  // namespace encircle::runtime::lockstep
