#include "encircle/runtime/container.hpp"

#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/error.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/serialized.hpp"
#include "encircle/dds/waitset.hpp"
#include "encircle/dds/writer.hpp"
#include "port_runtime.hpp"

namespace encircle::runtime {
namespace {

constexpr const char* kClockTopic = "rt/clock";                 // ROS 2 tools' view of sim time
constexpr const char* kTickTopic = "rt/encircle/lockstep";      // the lockstep protocol's ticks
constexpr const char* kAckTopic = "rt/encircle/clock_ack";
constexpr const char* kStatusTopic = "rt/encircle/status";

// Framework-internal QoS of the lockstep protocol: every tick and every ack must arrive.
dds::QosProfile lockstep_protocol_qos() {
  dds::QosProfile q;
  q.name = "lockstep_protocol";
  q.reliability = dds::Reliability::kReliable;
  q.max_blocking_time = std::chrono::seconds(10);
  q.history = dds::HistoryKind::kKeepAll;
  return q;
}

dds::QosProfile status_qos(const dds::QosProfileSet& profiles) {
  if (profiles.contains("event")) return profiles.get("event");
  dds::QosProfile q;
  q.reliability = dds::Reliability::kReliable;
  q.history = dds::HistoryKind::kKeepLast;
  q.depth = 100;
  return q;
}

std::atomic<Container*> g_signal_target{nullptr};

}  // namespace

struct Container::Impl {
  const Deployment& dep;
  std::string host;
  RunOptions opt;
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<Clock> clock;

  struct Instance {
    const ResolvedComponent* rc = nullptr;
    std::unique_ptr<Context> ctx;
    std::unique_ptr<Component> comp;
    std::uint8_t state = encircle_msg_STATE_UNCONFIGURED;
    std::string last_error;
    std::string degraded_published;  // Context::degraded() as of the last status published
  };
  std::vector<Instance> instances;
  std::unique_ptr<dds::Writer<msg::ComponentStatus>> status_writer;
  std::uint32_t status_seq = 0;
  Time next_status_wall{0};

  std::unique_ptr<dds::WaitSet> waitset;
  std::mutex stop_mu;
  std::atomic<bool> stop_flag{false};
  std::string stop_reason;

  // lockstep
  std::unique_ptr<dds::Reader<msg::LockstepTick>> tick_reader;
  std::unique_ptr<dds::Writer<msg::ClockAck>> ack_writer;
  std::thread coordinator;
  std::atomic<bool> coordinator_failed{false};
  std::string coordinator_error;
  RunResult result;

  Impl(const Deployment& d, std::string h, RunOptions o) : dep(d), host(std::move(h)), opt(std::move(o)) {}

  const Logger& log() const {
    static const Logger l("container");
    return l;
  }

  void request_stop(const std::string& reason) {
    {
      std::lock_guard lk(stop_mu);
      if (stop_reason.empty()) stop_reason = reason;
    }
    stop_flag = true;
    if (waitset) waitset->wake();
  }

  std::string current_stop_reason() {
    std::lock_guard lk(stop_mu);
    return stop_reason;
  }

  // ---------------------------------------------------------------- lifecycle with error capture
  template <class F>
  bool guarded(Instance& in, const char* what, F&& f) {
    try {
      f();
      return true;
    } catch (const std::exception& e) {
      fail(in, std::string(what) + ": " + e.what());
    } catch (...) {
      fail(in, std::string(what) + ": unknown exception");
    }
    return false;
  }

  void fail(Instance& in, const std::string& msg) {
    in.last_error = msg;
    const bool was_error = in.state == encircle_msg_STATE_ERROR;
    in.state = encircle_msg_STATE_ERROR;
    in.ctx->log().error("{}", msg);
    if (!was_error && in.comp) {
      try {
        in.comp->on_error(msg);
      } catch (const std::exception& e) {
        in.ctx->log().error("on_error threw too: {}", e.what());
      } catch (...) {
      }
    }
    publish_status(in);
  }

  void publish_status(Instance& in) {
    if (!status_writer) return;
    // An active component reporting a non-fatal condition (Context::set_degraded) is DEGRADED.
    const bool degraded = in.state == encircle_msg_STATE_ACTIVE && !in.ctx->degraded().empty();
    in.degraded_published = in.ctx->degraded();
    dds::Sample<msg::ComponentStatus> s;
    dds::fill_header(s->header, clock->now(), status_seq++, "");
    dds::set_string(s->host, host);
    dds::set_string(s->component, in.ctx->name());
    dds::set_string(s->type, in.ctx->type());
    s->state = degraded ? encircle_msg_STATE_DEGRADED : in.state;
    dds::set_string(s->last_error, degraded ? in.ctx->degraded() : in.last_error);
    std::vector<std::pair<std::string, double>> counters(in.ctx->counters().begin(), in.ctx->counters().end());
    for (const auto& p : in.ctx->ports()) {
      if (p->reader) counters.emplace_back("in." + p->decl.port, static_cast<double>(p->delivered));
      if (p->writer) counters.emplace_back("out." + p->decl.port, static_cast<double>(p->writer->written()));
    }
    auto* buf = dds::resize_sequence(s->counters, static_cast<std::uint32_t>(counters.size()));
    for (std::size_t i = 0; i < counters.size(); ++i) {
      dds::set_string(buf[i].name, counters[i].first);
      buf[i].value = counters[i].second;
    }
    try {
      status_writer->write(*s);
    } catch (const std::exception& e) {
      log().warn("status publish failed: {}", e.what());
    }
  }

  void publish_status_if_due() {
    const Time now = wall_now();
    if (now < next_status_wall) {
      // A degraded condition that appeared, changed or cleared is published at once.
      for (auto& in : instances) {
        if (in.ctx->degraded() != in.degraded_published) publish_status(in);
      }
      return;
    }
    next_status_wall = now + std::chrono::seconds(1);
    for (auto& in : instances) publish_status(in);
  }

  void drain_events() {
    for (const auto& e : participant->take_events()) {
      switch (e.kind) {
        case dds::EndpointEventKind::kOfferedIncompatibleQos:
        case dds::EndpointEventKind::kRequestedIncompatibleQos:
        case dds::EndpointEventKind::kLivelinessLost:
          log().warn("{}", e.describe());
          break;
        case dds::EndpointEventKind::kOfferedDeadlineMissed:
        case dds::EndpointEventKind::kRequestedDeadlineMissed:
          log().debug("{}", e.describe());
          break;
        default:
          log().debug("{}", e.describe());
      }
    }
  }

  // ---------------------------------------------------------------------------------- setup
  void setup() {
    const Manifest& m = dep.manifest;
    participant = std::make_unique<dds::Participant>(
        dds::ParticipantOptions{static_cast<dds_domainid_t>(m.domain), m.dds_config, m.extra_dds_config});
    clock = std::make_unique<Clock>(m.clock.mode, m.clock.wall_offset);
    waitset = std::make_unique<dds::WaitSet>(*participant);
    status_writer = std::make_unique<dds::Writer<msg::ComponentStatus>>(*participant, kStatusTopic, status_qos(dep.profiles));
    const bool lockstep = m.clock.mode == ClockMode::kLockstep;
    if (lockstep) {
      tick_reader = std::make_unique<dds::Reader<msg::LockstepTick>>(*participant, kTickTopic, lockstep_protocol_qos());
      ack_writer = std::make_unique<dds::Writer<msg::ClockAck>>(*participant, kAckTopic, lockstep_protocol_qos());
    }
    auto it = dep.components.find(host);
    if (it == dep.components.end()) throw std::runtime_error("host '" + host + "' is not in the manifest");
    std::filesystem::create_directories(opt.run_dir);
    for (const auto& rc : it->second) {
      Instance in;
      in.rc = &rc;
      in.ctx = std::make_unique<Context>(host, rc.spec->name, rc.spec->type, rc.options, *clock, *participant, opt.run_dir);
      const auto decls = rc.type->ports(rc.options);
      for (std::size_t i = 0; i < rc.ports.size(); ++i) {
        const auto& rp = rc.ports[i];
        in.ctx->add_port(decls[i], rp.topic, rp.qos);
        auto& pr = *in.ctx->ports().back();
        pr.wire_qos = lockstep ? lockstep_qos(rp.qos) : rp.qos;
        if (rp.direction == PortDirection::kWrite) {
          pr.writer = std::make_unique<dds::WriterCore>(*participant, rp.descriptor, rp.topic, pr.wire_qos);
        } else {
          pr.reader = std::make_unique<dds::ReaderCore>(*participant, rp.descriptor, rp.topic, pr.wire_qos);
        }
      }
      instances.push_back(std::move(in));
    }
    // Construct, configure, activate; a failure affects only that component.
    for (auto& in : instances) {
      if (guarded(in, "construct", [&] { in.comp = in.rc->type->create(*in.ctx); })) {
        in.state = encircle_msg_STATE_UNCONFIGURED;
      }
    }
    for (auto& in : instances) {
      if (!in.comp || in.state == encircle_msg_STATE_ERROR) continue;
      if (guarded(in, "configure", [&] { in.comp->on_configure(); })) in.state = encircle_msg_STATE_INACTIVE;
    }
    for (auto& in : instances) {
      if (in.state != encircle_msg_STATE_INACTIVE) continue;
      if (guarded(in, "activate", [&] { in.comp->on_activate(); })) {
        in.state = encircle_msg_STATE_ACTIVE;
        in.ctx->log().info("active ({} ports, {} timers)", in.ctx->ports().size(), in.ctx->timers().size());
      }
    }
    for (auto& in : instances) publish_status(in);
  }

  void teardown() {
    for (auto it = instances.rbegin(); it != instances.rend(); ++it) {
      auto& in = *it;
      if (in.state == encircle_msg_STATE_ACTIVE) {
        if (guarded(in, "deactivate", [&] { in.comp->on_deactivate(); })) in.state = encircle_msg_STATE_INACTIVE;
      }
    }
    for (auto it = instances.rbegin(); it != instances.rend(); ++it) {
      auto& in = *it;
      if (in.state == encircle_msg_STATE_INACTIVE) {
        if (guarded(in, "cleanup", [&] { in.comp->on_cleanup(); })) in.state = encircle_msg_STATE_FINALIZED;
      }
      publish_status(in);
    }
    if (status_writer) status_writer->wait_for_acks(std::chrono::milliseconds(500));
    for (auto it = instances.rbegin(); it != instances.rend(); ++it) it->comp.reset();
  }

  bool any_error() const {
    return std::any_of(instances.begin(), instances.end(),
                       [](const Instance& i) { return i.state == encircle_msg_STATE_ERROR; });
  }

  std::string component_stop_request() const {
    for (const auto& in : instances) {
      if (in.ctx->stop_requested()) return in.ctx->name() + ": " + in.ctx->stop_reason();
    }
    return {};
  }

  // --------------------------------------------------------------------------------- delivery
  // Wall mode: deliver straight from the loan.
  void deliver_now(Instance& in, PortRuntime& p) {
    std::array<void*, 64> buf{};
    std::array<dds_sample_info_t, 64> info{};
    for (;;) {
      buf.fill(nullptr);
      const dds_return_t n = dds_take(p.reader->handle(), buf.data(), info.data(), buf.size(), buf.size());
      if (n < 0) {
        fail(in, "dds_take(" + p.topic + "): " + dds::retcode_text(n));
        return;
      }
      for (dds_return_t i = 0; i < n && in.state == encircle_msg_STATE_ACTIVE; ++i) {
        if (!info[i].valid_data) continue;
        ++p.received;
        const SampleMeta meta{Time{info[i].source_timestamp}, clock->now()};
        for (auto& cb : p.callbacks) {
          guarded(in, ("callback on " + p.topic).c_str(), [&] { cb(buf[i], meta); });
        }
        ++p.delivered;
      }
      if (n > 0) dds_return_loan(p.reader->handle(), buf.data(), n);
      if (n < static_cast<dds_return_t>(buf.size())) return;
    }
  }

  // Lockstep, phase 1: take everything the reader holds into owned copies (counted, so the
  // executor knows when every sample written up to the previous tick has arrived).
  void take_into_held(Instance& in, PortRuntime& p) {
    const auto* desc = p.decl.descriptor;
    std::array<void*, 64> buf{};
    std::array<dds_sample_info_t, 64> info{};
    for (;;) {
      buf.fill(nullptr);
      const dds_return_t n = dds_take(p.reader->handle(), buf.data(), info.data(), buf.size(), buf.size());
      if (n < 0) {
        fail(in, "dds_take(" + p.topic + "): " + dds::retcode_text(n));
        return;
      }
      for (dds_return_t i = 0; i < n; ++i) {
        if (!info[i].valid_data) continue;
        ++p.received;
        HeldSample h;
        h.desc = desc;
        h.sample = dds_alloc(desc->m_size);
        std::memset(h.sample, 0, desc->m_size);
        const auto bytes = dds::serialize(desc, buf[i]);
        dds::deserialize(desc, bytes, h.sample);
        h.meta.source_timestamp = Time{info[i].source_timestamp};
        p.held.push_back(std::move(h));
      }
      if (n > 0) dds_return_loan(p.reader->handle(), buf.data(), n);
      if (n < static_cast<dds_return_t>(buf.size())) return;
    }
  }

  // Lockstep, phase 2: deliver only samples written before `now` (a sample written during tick t
  // becomes visible at the next tick, whatever the process layout), honouring the configured
  // keep_last depth at delivery.
  void deliver_held(Instance& in, PortRuntime& p, Time now) {
    if (p.held.empty()) return;
    std::stable_sort(p.held.begin(), p.held.end(), [](const HeldSample& a, const HeldSample& b) {
      return a.meta.source_timestamp < b.meta.source_timestamp;
    });
    std::size_t visible = 0;
    while (visible < p.held.size() && p.held[visible].meta.source_timestamp < now) ++visible;
    std::size_t first = 0;
    if (p.declared_qos.history == dds::HistoryKind::kKeepLast &&
        visible > static_cast<std::size_t>(p.declared_qos.depth)) {
      first = visible - static_cast<std::size_t>(p.declared_qos.depth);
      p.dropped_history += first;
    }
    for (std::size_t i = first; i < visible && in.state == encircle_msg_STATE_ACTIVE; ++i) {
      auto& h = p.held[i];
      h.meta.received = now;
      for (auto& cb : p.callbacks) {
        guarded(in, ("callback on " + p.topic).c_str(), [&] { cb(h.sample, h.meta); });
      }
      ++p.delivered;
    }
    p.held.erase(p.held.begin(), p.held.begin() + static_cast<std::ptrdiff_t>(visible));
  }

  void run_timers(Instance& in, Time now) {
    for (auto& t : in.ctx->timers()) {
      if (in.state != encircle_msg_STATE_ACTIVE) return;
      if (t.next_due.ns == 0) t.next_due = now;
      if (t.next_due > now) continue;
      guarded(in, ("timer " + t.what).c_str(), [&] { t.cb(); });
      while (t.next_due <= now) t.next_due += t.period;
    }
  }

  Time next_timer_due() const {
    Time next{INT64_MAX};
    for (const auto& in : instances) {
      if (in.state != encircle_msg_STATE_ACTIVE) continue;
      for (const auto& t : in.ctx->timers()) next = std::min(next, t.next_due.ns == 0 ? clock->now() : t.next_due);
    }
    return next;
  }

  // ------------------------------------------------------------------------------ wall mode
  void spin_wall() {
    std::vector<std::pair<std::size_t, std::size_t>> tokens;
    for (std::size_t i = 0; i < instances.size(); ++i) {
      auto& ports = instances[i].ctx->ports();
      for (std::size_t j = 0; j < ports.size(); ++j) {
        if (!ports[j]->reader || ports[j]->callbacks.empty()) continue;
        waitset->attach(ports[j]->reader->read_condition(), static_cast<dds_attach_t>(tokens.size()));
        tokens.emplace_back(i, j);
      }
    }
    const Time start = clock->now();
    for (;;) {
      if (stop_flag) break;
      const Time now = clock->now();
      if (opt.duration && now - start >= *opt.duration) {
        request_stop("duration reached");
        break;
      }
      if (auto r = component_stop_request(); !r.empty()) {
        request_stop(r);
        break;
      }
      Time wake = std::min(next_timer_due(), now + std::chrono::milliseconds(100));
      if (opt.duration) wake = std::min(wake, start + *opt.duration);
      const Duration timeout = std::max(Duration{0}, wake - now);
      auto fired = waitset->wait(timeout);
      std::sort(fired.begin(), fired.end());
      for (auto tok : fired) {
        const auto [i, j] = tokens.at(static_cast<std::size_t>(tok));
        auto& in = instances[i];
        if (in.state != encircle_msg_STATE_ACTIVE) {
          // Drain so the read condition stops triggering.
          auto& p = *in.ctx->ports()[j];
          std::array<void*, 64> buf{};
          std::array<dds_sample_info_t, 64> info{};
          const auto n = dds_take(p.reader->handle(), buf.data(), info.data(), 64, 64);
          if (n > 0) dds_return_loan(p.reader->handle(), buf.data(), n);
          continue;
        }
        deliver_now(in, *in.ctx->ports()[j]);
      }
      const Time after = clock->now();
      for (auto& in : instances) run_timers(in, after);
      drain_events();
      publish_status_if_due();
    }
    result.sim_seconds = to_seconds(clock->now() - start);
  }

  // -------------------------------------------------------------------------- lockstep client
  std::string unmatched_ports() {
    std::string out;
    for (const auto& in : instances) {
      std::size_t k = 0;
      for (const auto& p : in.ctx->ports()) {
        const auto& rp = in.rc->ports[k++];
        const int want = dep.expected_matches(rp);
        const int have = p->writer ? p->writer->matched().current_count : p->reader->matched().current_count;
        if (have < want) {
          out += (out.empty() ? "" : "; ") + in.ctx->name() + "." + p->decl.port + " (" + p->topic + "): " +
                 std::to_string(have) + "/" + std::to_string(want) + (p->writer ? " readers" : " writers");
        }
      }
    }
    if (tick_reader->matched().current_count < 1) out += std::string(out.empty() ? "" : "; ") + "clock master";
    if (ack_writer->matched().current_count < 1) out += std::string(out.empty() ? "" : "; ") + "clock master (acks)";
    return out;
  }

  /// Cumulative samples written by this host, per topic.
  std::map<std::string, std::uint64_t> written_counts() const {
    std::map<std::string, std::uint64_t> w;
    for (const auto& in : instances) {
      for (const auto& p : in.ctx->ports()) {
        if (p->writer) w[p->topic] += p->writer->written();
      }
    }
    return w;
  }

  void send_ack(std::uint8_t state, std::uint64_t tick, Time t, const std::string& detail) {
    dds::Sample<msg::ClockAck> a;
    dds::set_string(a->client, host);
    a->tick = tick;
    a->time = dds::to_msg_time(t);
    a->state = state;
    dds::set_string(a->detail, detail);
    const auto w = written_counts();
    auto* buf = dds::resize_sequence(a->written, static_cast<std::uint32_t>(w.size()));
    std::size_t i = 0;
    for (const auto& [topic, n] : w) {
      dds::set_string(buf[i].topic, topic);
      buf[i++].count = n;
    }
    ack_writer->write(*a);
  }

  /// Waits until every read port holds all samples the deployment wrote on its topic up to the
  /// previous tick (from the tick's cumulative counts); false on timeout.
  bool await_inputs(const std::map<std::string, std::uint64_t>& expected, dds::WaitSet& ws, Duration timeout,
                    std::string& missing) {
    const Time start = steady_now();
    for (;;) {
      missing.clear();
      for (auto& in : instances) {
        for (auto& p : in.ctx->ports()) {
          if (!p->reader) continue;
          take_into_held(in, *p);
          auto it = expected.find(p->topic);
          if (it != expected.end() && p->received < it->second) {
            missing += (missing.empty() ? "" : "; ") + p->topic + " " + std::to_string(p->received) + "/" +
                       std::to_string(it->second);
          }
        }
      }
      if (missing.empty()) return true;
      if (steady_now() - start > timeout || stop_flag) return false;
      ws.wait(std::chrono::milliseconds(5));
    }
  }

  void spin_lockstep() {
    const ClockSpec& cs = dep.manifest.clock;
    // 1. Join: every endpoint matched with its peers in the deployment.
    const Time join_start = steady_now();
    Time last_report = join_start;
    for (;;) {
      if (stop_flag) return;
      const std::string missing = unmatched_ports();
      if (missing.empty()) break;
      const Time now = steady_now();
      if (now - join_start > cs.join_timeout) {
        result.exit_code = 2;
        request_stop("join timeout after " + std::to_string(to_seconds(cs.join_timeout)) + " s, unmatched: " + missing);
        log().error("{}", current_stop_reason());
        return;
      }
      if (now - last_report > std::chrono::seconds(5)) {
        log().info("waiting for peers: {}", missing);
        last_report = now;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    log().info("{}: all endpoints matched; ready for the clock", host);
    send_ack(encircle_msg_CLOCK_CLIENT_READY, 0, Time{0}, "");

    // 2. Ticks.
    dds::WaitSet tick_ws(*participant);
    tick_ws.attach(tick_reader->read_condition(), 1);
    dds::WaitSet data_ws(*participant);
    dds_attach_t token = 0;
    for (auto& in : instances) {
      for (auto& p : in.ctx->ports()) {
        if (p->reader) data_ws.attach(p->reader->read_condition(), token++);
      }
    }
    std::uint64_t ticks = 0;
    Time last_tick_wall = steady_now();
    Time t{0};
    bool leaving = false;
    while (!leaving) {
      if (stop_flag) {
        send_ack(encircle_msg_CLOCK_CLIENT_LEAVING, ticks, t, current_stop_reason());
        break;
      }
      tick_ws.wait(std::chrono::milliseconds(200));
      struct Tick {
        std::uint64_t k;
        Time time;
        std::map<std::string, std::uint64_t> written;
      };
      std::vector<Tick> pending;
      for (const auto& s : tick_reader->take()) {
        Tick tk{s.data.tick, dds::from_msg_time(s.data.time), {}};
        for (const auto& c : dds::as_span(s.data.written)) tk.written[std::string(dds::view(c.topic))] = c.count;
        pending.push_back(std::move(tk));
      }
      if (pending.empty()) {
        if (tick_reader->matched().current_count == 0) {
          request_stop("clock master left");
          break;
        }
        if (steady_now() - last_tick_wall > cs.tick_timeout + cs.join_timeout) {
          result.exit_code = 2;
          request_stop("no clock tick for " + std::to_string(to_seconds(steady_now() - last_tick_wall)) + " s");
          break;
        }
        continue;
      }
      last_tick_wall = steady_now();
      for (const auto& tk : pending) {
        std::string missing;
        if (!await_inputs(tk.written, data_ws, cs.tick_timeout, missing)) {
          result.exit_code = 2;
          request_stop("tick " + std::to_string(tk.k) + ": inputs written at the previous tick did not arrive within " +
                       std::to_string(to_seconds(cs.tick_timeout)) + " s: " + missing);
          log().error("{}", current_stop_reason());
          send_ack(encircle_msg_CLOCK_CLIENT_LEAVING, ticks, tk.time, current_stop_reason());
          leaving = true;
          break;
        }
        t = tk.time;
        clock->set_sim_time(t);
        for (auto& in : instances) {
          for (auto& p : in.ctx->ports()) {
            if (p->reader) deliver_held(in, *p, t);
          }
          if (in.state == encircle_msg_STATE_ACTIVE) run_timers(in, t);
        }
        drain_events();
        ++ticks;
        std::string reason = component_stop_request();
        if (reason.empty() && opt.duration && t - Time{0} >= *opt.duration) reason = "duration reached";
        if (reason.empty() && stop_flag) reason = current_stop_reason();
        if (!reason.empty()) {
          request_stop(reason);
          send_ack(encircle_msg_CLOCK_CLIENT_LEAVING, ticks, t, reason);
          leaving = true;
          break;
        }
        send_ack(encircle_msg_CLOCK_CLIENT_TICK_DONE, ticks, t, "");
      }
      publish_status_if_due();
    }
    result.ticks = ticks;
    result.sim_seconds = t.seconds();
  }

  // ------------------------------------------------------------------- lockstep coordinator
  void coordinate() {
    const ClockSpec& cs = dep.manifest.clock;
    try {
      dds::Writer<msg::LockstepTick> tick_writer(*participant, kTickTopic, lockstep_protocol_qos());
      dds::QosProfile ros_clock_qos;  // best effort keep last 1, for ROS 2 tools (use_sim_time)
      dds::Writer<ros_msg::Clock> clock_writer(*participant, kClockTopic, ros_clock_qos);
      dds::Reader<msg::ClockAck> acks(*participant, kAckTopic, lockstep_protocol_qos());
      std::set<std::string> hosts;
      for (const auto& h : dep.manifest.hosts) hosts.insert(h.name);
      std::map<std::string, std::int64_t> done;  // host -> last finished tick time (ns), -1 = ready
      std::map<std::string, std::map<std::string, std::uint64_t>> written;  // host -> topic -> count
      std::string leaving_reason;
      auto pump = [&] {
        for (const auto& s : acks.take()) {
          const std::string c(dds::view(s.data.client));
          if (!hosts.count(c)) continue;
          if (s.data.state == encircle_msg_CLOCK_CLIENT_READY) {
            done.emplace(c, -1);
            continue;
          }
          done[c] = dds::from_msg_time(s.data.time).ns;
          auto& w = written[c];
          for (const auto& tc : dds::as_span(s.data.written)) w[std::string(dds::view(tc.topic))] = tc.count;
          if (s.data.state == encircle_msg_CLOCK_CLIENT_LEAVING && leaving_reason.empty()) {
            leaving_reason = c + " left: " + std::string(dds::view(s.data.detail));
          }
        }
      };
      auto missing = [&](std::int64_t at_least) {
        std::string m;
        for (const auto& h : hosts) {
          auto it = done.find(h);
          if (it == done.end() || it->second < at_least) m += (m.empty() ? "" : ", ") + h;
        }
        return m;
      };
      // Join.
      const Time join_start = steady_now();
      Time last_report = join_start;
      while (!missing(-1).empty()) {
        if (stop_flag) return;
        if (!leaving_reason.empty()) throw std::runtime_error("while joining, " + leaving_reason);
        if (steady_now() - join_start > cs.join_timeout) {
          throw std::runtime_error("hosts did not join within " + std::to_string(to_seconds(cs.join_timeout)) +
                                   " s: " + missing(-1));
        }
        if (steady_now() - last_report > std::chrono::seconds(5)) {
          log().info("clock master waiting for hosts: {}", missing(-1));
          last_report = steady_now();
        }
        acks.wait_for_data(std::chrono::milliseconds(50));
        pump();
      }
      if (!tick_writer.wait_for_readers(static_cast<int>(hosts.size()), cs.join_timeout)) {
        throw std::runtime_error("not every host's tick reader matched");
      }
      log().info("clock master: {} hosts joined; step {} ms, rate {}", hosts.size(), to_seconds(cs.step) * 1e3,
                 cs.rate == 0 ? std::string("max") : std::to_string(cs.rate));
      const Time wall_start = steady_now();
      for (std::int64_t k = 0;; ++k) {
        const Time t{k * cs.step.count()};
        if (cs.rate > 0) {
          const Time due = wall_start + seconds_to_duration(t.seconds() / cs.rate);
          const Duration wait = due - steady_now();
          if (wait.count() > 0) std::this_thread::sleep_for(wait);
        }
        std::map<std::string, std::uint64_t> totals;
        for (const auto& [h, w] : written) {
          for (const auto& [topic, n] : w) totals[topic] += n;
        }
        dds::Sample<msg::LockstepTick> tick;
        tick->tick = static_cast<std::uint64_t>(k);
        tick->time = dds::to_msg_time(t);
        auto* buf = dds::resize_sequence(tick->written, static_cast<std::uint32_t>(totals.size()));
        std::size_t i = 0;
        for (const auto& [topic, n] : totals) {
          dds::set_string(buf[i].topic, topic);
          buf[i++].count = n;
        }
        tick_writer.write(*tick);
        ros_msg::Clock c{dds::to_msg_time(t)};
        clock_writer.write(c);
        const Time tick_start = steady_now();
        while (!missing(t.ns).empty()) {
          if (stop_flag && leaving_reason.empty()) leaving_reason = current_stop_reason();
          if (steady_now() - tick_start > cs.tick_timeout) {
            throw std::runtime_error("tick at t = " + std::to_string(t.seconds()) + " s: no answer within " +
                                     std::to_string(to_seconds(cs.tick_timeout)) + " s from " + missing(t.ns));
          }
          acks.wait_for_data(std::chrono::milliseconds(20));
          pump();
          if (!leaving_reason.empty() && acks.matched().current_count < static_cast<int>(hosts.size())) break;
        }
        if (!leaving_reason.empty()) {
          log().info("clock master: ending the run at t = {:.3f} s ({})", t.seconds(), leaving_reason);
          break;
        }
      }
      tick_writer.wait_for_acks(std::chrono::seconds(1));
    } catch (const std::exception& e) {
      coordinator_failed = true;
      coordinator_error = e.what();
      log().error("clock master: {}", e.what());
    }
    request_stop(coordinator_failed ? "clock master failed: " + coordinator_error : "clock master ended the run");
  }
};

Container::Container(const Deployment& d, std::string host, RunOptions o)
    : impl_(std::make_unique<Impl>(d, std::move(host), std::move(o))) {}

Container::~Container() {
  if (impl_ && impl_->coordinator.joinable()) {
    impl_->request_stop("container destroyed");
    impl_->coordinator.join();
  }
}

void Container::stop(const std::string& reason) { impl_->request_stop(reason); }

RunResult Container::run() {
  Impl& I = *impl_;
  const Time wall_start = steady_now();
  std::thread signal_thread;
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGUSR2);
  if (I.opt.install_signal_handlers) {
    // Block before Cyclone starts its threads, so that only our thread receives the signals.
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    g_signal_target = this;
    signal_thread = std::thread([set] {
      for (;;) {
        int sig = 0;
        if (sigwait(&set, &sig) != 0) return;
        if (sig == SIGUSR2) return;  // our own wake-up at the end of run()
        if (Container* c = g_signal_target.load()) c->stop(sig == SIGINT ? "SIGINT" : "SIGTERM");
      }
    });
  }
  try {
    I.setup();
    if (I.dep.manifest.clock.mode == ClockMode::kLockstep) {
      if (I.dep.manifest.clock.master == I.host) I.coordinator = std::thread([&I] { I.coordinate(); });
      I.spin_lockstep();
    } else {
      I.spin_wall();
    }
  } catch (const std::exception& e) {
    I.log().error("{}: {}", I.host, e.what());
    I.result.exit_code = 2;
    I.request_stop(e.what());
  }
  if (I.coordinator.joinable()) {
    I.coordinator.join();
    if (I.coordinator_failed) I.result.exit_code = 2;
  }
  try {
    I.teardown();
  } catch (const std::exception& e) {
    I.log().error("teardown: {}", e.what());
  }
  if (I.result.exit_code == 0 && I.any_error()) I.result.exit_code = 1;
  I.result.reason = I.current_stop_reason();
  I.result.wall_seconds = to_seconds(steady_now() - wall_start);
  if (I.opt.install_signal_handlers) {
    g_signal_target = nullptr;
    pthread_kill(signal_thread.native_handle(), SIGUSR2);
    signal_thread.join();
    pthread_sigmask(SIG_UNBLOCK, &set, nullptr);
  }
  return I.result;
}

}  // namespace encircle::runtime
