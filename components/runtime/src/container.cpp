#include "encircle/runtime/container.hpp"

#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string_view>
#include <thread>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/error.hpp"
#include "encircle/dds/loan.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/waitset.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/runtime/clock_master.hpp"
#include "encircle/runtime/lockstep_client.hpp"
#include "port_runtime.hpp"

namespace encircle::runtime {
namespace {

constexpr const char* kStatusTopic = "rt/encircle/status";
// USER_DATA of every port endpoint a container creates, followed by "<host>;<instance>": other
// hosts tell the deployment's endpoints from observers by it (docs/architecture.md "Time").
constexpr std::string_view kPortUserData = "encircle:port;host=";

// Every component's status goes out at this period (and on every change of state).
constexpr Duration kStatusPeriod = std::chrono::seconds(1);
// Without an "event" profile in the manifest: reliable, and deep enough for every component of a
// host to report a burst of changes before a late reader catches up.
constexpr int kStatusDepth = 100;
// At teardown the final statuses get this long to reach their readers.
constexpr Duration kFinalStatusDelivery = std::chrono::milliseconds(500);
// Wall mode: the executor wakes at least this often (stop requests, status, events) when no
// timer is due sooner.
constexpr Duration kWallMaxIdle = std::chrono::milliseconds(100);

dds::QosProfile status_qos(const dds::QosProfileSet& profiles) {
  if (profiles.contains("event")) return profiles.get("event");
  dds::QosProfile q;
  q.reliability = dds::Reliability::kReliable;
  q.history = dds::HistoryKind::kKeepLast;
  q.depth = kStatusDepth;
  return q;
}

std::atomic<Container*> g_signal_target{nullptr};

}  // namespace

struct Container::Impl final : lockstep::LockstepHost {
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
  lockstep::StopRequest stop;

  // lockstep
  std::unique_ptr<lockstep::LockstepClient> lockstep_client;
  std::thread coordinator;
  std::atomic<bool> coordinator_failed{false};
  std::string coordinator_error;
  RunResult result;
  lockstep::TickProfile tick_profile;  // the client's
  bool peer_mode = false;
  std::uint64_t peer_ticks = 0;
  bool lookahead = false;
  std::uint64_t master_ticks = 0;  // the clock master's (its host only)
  double master_tick_s = 0;

  Impl(const Deployment& d, std::string h, RunOptions o)
      : dep(d), host(std::move(h)), opt(std::move(o)) {
    stop.on_request([this] {
      if (waitset) waitset->wake();
    });
  }

  const Logger& log() const {
    static const Logger l("container");
    return l;
  }

  void request_stop(const std::string& reason) { stop.request(reason); }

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
    std::vector<std::pair<std::string, double>> counters(in.ctx->counters().begin(),
                                                         in.ctx->counters().end());
    for (const auto& p : in.ctx->ports()) {
      if (p->reader) counters.emplace_back("in." + p->decl.port, static_cast<double>(p->delivered));
      if (p->writer)
        counters.emplace_back("out." + p->decl.port, static_cast<double>(p->writer->written()));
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
    next_status_wall = now + kStatusPeriod;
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
    participant = std::make_unique<dds::Participant>(dds::ParticipantOptions{
        static_cast<dds_domainid_t>(m.domain), m.dds_config, m.extra_dds_config});
    clock = std::make_unique<Clock>(m.clock.mode, m.clock.wall_offset);
    waitset = std::make_unique<dds::WaitSet>(*participant);
    status_writer = std::make_unique<dds::Writer<msg::ComponentStatus>>(*participant, kStatusTopic,
                                                                        status_qos(dep.profiles));
    const bool lockstep = m.clock.mode == ClockMode::kLockstep;
    if (lockstep) {
      std::set<std::string> hosts;
      for (const auto& h : m.hosts) hosts.insert(h.name);
      lockstep_client =
          std::make_unique<lockstep::LockstepClient>(*participant, host, m.clock, std::move(hosts));
    }
    auto it = dep.components.find(host);
    if (it == dep.components.end())
      throw std::runtime_error("host '" + host + "' is not in the manifest");
    std::filesystem::create_directories(opt.run_dir);
    for (const auto& rc : it->second) {
      Instance in;
      in.rc = &rc;
      in.ctx = std::make_unique<Context>(host, rc.spec->name, rc.spec->type, rc.options, *clock,
                                         *participant, opt.run_dir);
      const auto decls = rc.type->ports(rc.options);
      for (std::size_t i = 0; i < rc.ports.size(); ++i) {
        const auto& rp = rc.ports[i];
        in.ctx->add_port(decls[i], rp.topic, rp.qos);
        auto& pr = *in.ctx->ports().back();
        pr.wire_qos = lockstep ? lockstep_qos(rp.qos) : rp.qos;
        // Tagged as this deployment's (kPortUserData): the join counts only tagged matches.
        const std::string tag = std::string(kPortUserData) + host + ";" + rc.spec->name;
        if (rp.direction == PortDirection::kWrite) {
          pr.writer = std::make_unique<dds::WriterCore>(*participant, rp.descriptor, rp.topic,
                                                        pr.wire_qos, tag);
        } else {
          pr.reader = std::make_unique<dds::ReaderCore>(*participant, rp.descriptor, rp.topic,
                                                        pr.wire_qos, tag);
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
      if (guarded(in, "configure", [&] { in.comp->on_configure(); }))
        in.state = encircle_msg_STATE_INACTIVE;
    }
    for (auto& in : instances) {
      if (in.state != encircle_msg_STATE_INACTIVE) continue;
      if (guarded(in, "activate", [&] { in.comp->on_activate(); })) {
        in.state = encircle_msg_STATE_ACTIVE;
        in.ctx->log().info("active ({} ports, {} timers)", in.ctx->ports().size(),
                           in.ctx->timers().size());
      }
    }
    for (auto& in : instances) publish_status(in);
  }

  void teardown() {
    for (auto it = instances.rbegin(); it != instances.rend(); ++it) {
      auto& in = *it;
      if (in.state == encircle_msg_STATE_ACTIVE) {
        if (guarded(in, "deactivate", [&] { in.comp->on_deactivate(); }))
          in.state = encircle_msg_STATE_INACTIVE;
      }
    }
    for (auto it = instances.rbegin(); it != instances.rend(); ++it) {
      auto& in = *it;
      if (in.state == encircle_msg_STATE_INACTIVE) {
        if (guarded(in, "cleanup", [&] { in.comp->on_cleanup(); }))
          in.state = encircle_msg_STATE_FINALIZED;
      }
      publish_status(in);
    }
    write_port_stats();
    if (status_writer) status_writer->wait_for_acks(kFinalStatusDelivery);
    for (auto it = instances.rbegin(); it != instances.rend(); ++it) it->comp.reset();
  }

  // RUN_DIR/ports/<host>.json (docs/deployment.md, "Running"): per component its final
  // state and counters, per port what it wrote or received and delivered, the age of what it
  // delivered and the deadlines DDS reported missed — what `encircle experiment` judges delivery
  // by. Written at teardown; a failure to write is logged, never fatal.
  void write_port_stats() {
    nlohmann::ordered_json j;
    j["format"] = "encircle.runtime.ports/1";
    j["host"] = host;
    j["clock"] = dep.manifest.clock.mode == ClockMode::kLockstep ? "lockstep" : "wall";
    j["sim_seconds"] = result.sim_seconds;
    if (dep.manifest.clock.mode == ClockMode::kLockstep) {
      // Where the ticks' wall time went (seconds summed over the ticks; bench_lockstep's profile).
      nlohmann::ordered_json l;
      l["ticks"] = result.ticks;
      l["wait_tick_s"] = tick_profile.wait_tick_s;
      l["wait_inputs_s"] = tick_profile.wait_inputs_s;
      l["run_tick_s"] = tick_profile.run_tick_s;
      l["ack_s"] = tick_profile.ack_s;
      l["peer_mode"] = peer_mode;
      l["peer_ticks"] = peer_ticks;
      l["lookahead"] = lookahead;
      l["acks"] = tick_profile.acks;
      if (dep.manifest.clock.master == host) {
        l["master_ticks"] = master_ticks;
        l["master_tick_s"] = master_tick_s;
      }
      j["lockstep"] = l;
    }
    j["components"] = nlohmann::ordered_json::object();
    j["ports"] = nlohmann::ordered_json::array();
    for (const auto& in : instances) {
      nlohmann::ordered_json c;
      c["type"] = in.ctx->type();
      c["state"] = static_cast<int>(in.state);
      c["last_error"] = in.last_error;
      c["counters"] = nlohmann::ordered_json::object();
      for (const auto& [k, v] : in.ctx->counters()) c["counters"][k] = v;
      j["components"][in.ctx->name()] = c;
      std::size_t k = 0;
      for (const auto& p : in.ctx->ports()) {
        const auto& rp = in.rc->ports[k++];
        nlohmann::ordered_json pj;
        pj["component"] = in.ctx->name();
        pj["port"] = p->decl.port;
        pj["topic"] = p->topic;
        pj["profile"] = rp.profile;
        if (p->writer) {
          pj["direction"] = "out";
          pj["written"] = p->writer->written();
          pj["deadline_missed"] = p->writer->deadline_missed().total_count;
        } else {
          pj["direction"] = "in";
          pj["received"] = p->received;
          pj["delivered"] = p->delivered;
          pj["deadline_missed"] = p->reader->deadline_missed().total_count;
          pj["sample_lost"] = p->reader->sample_lost().total_count;
          if (p->delivered > 0) {
            pj["age_mean_s"] = p->age_sum_s / static_cast<double>(p->delivered);
            pj["age_max_s"] = p->age_max_s;
          } else {
            pj["age_mean_s"] = nullptr;
            pj["age_max_s"] = nullptr;
          }
        }
        j["ports"].push_back(pj);
      }
    }
    try {
      const auto dir = std::filesystem::path(opt.run_dir) / "ports";
      std::filesystem::create_directories(dir);
      std::ofstream out(dir / (host + ".json"));
      out << j.dump(2) << "\n";
      if (!out) throw std::runtime_error("cannot write " + (dir / (host + ".json")).string());
    } catch (const std::exception& e) {
      log().warn("port statistics: {}", e.what());
    }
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
  void run_callbacks(Instance& in, PortRuntime& p, const void* sample, const SampleMeta& meta) {
    for (std::size_t i = 0; i < p.callbacks.size(); ++i) {
      const bool no_write = p.deliveries[i] == Delivery::kNoWrite;
      if (no_write) in.ctx->set_no_write_callback(&p.decl.port);
      guarded(in, ("callback on " + p.topic).c_str(), [&] { p.callbacks[i](sample, meta); });
      if (no_write) in.ctx->set_no_write_callback(nullptr);
    }
    ++p.delivered;
    const double age_s = to_seconds(meta.received - meta.source_timestamp);
    p.age_sum_s += age_s;
    p.age_max_s = std::max(p.age_max_s, age_s);
  }

  // Wall mode: deliver straight from the loan.
  void deliver_now(Instance& in, PortRuntime& p) {
    for (;;) {
      try {
        const dds::Loan loan(*p.reader);
        for (std::int32_t i = 0; i < loan.raw_count() && in.state == encircle_msg_STATE_ACTIVE;
             ++i) {
          if (!loan.valid(i)) continue;
          ++p.received;
          run_callbacks(in, p, loan.sample(i),
                        SampleMeta{loan.info(i).source_timestamp, clock->now()});
        }
        if (!loan.full()) return;
      } catch (const dds::DdsError& e) {
        fail(in, e.what());
        return;
      }
    }
  }

  // Takes and drops what a reader holds (an inactive component's port), so that its read
  // condition stops triggering.
  static void drain(PortRuntime& p) { const dds::Loan loan(*p.reader); }

  // Lockstep, phase 1: take everything the reader holds into owned copies (counted, so the
  // executor knows when every sample written up to the previous tick has arrived).
  void take_into_held(Instance& in, PortRuntime& p) {
    std::string full;  // the HeldSamplesFull message, once the bound is hit
    for (;;) {
      try {
        const dds::Loan loan(*p.reader);
        for (std::int32_t i = 0; i < loan.raw_count(); ++i) {
          if (!loan.valid(i)) continue;
          ++p.received;  // counted even when not held, so the tick's input accounting holds
          if (!full.empty()) continue;
          try {
            p.held.push(dds::OwnedSample(p.decl.descriptor, loan.sample(i)),
                        loan.info(i).source_timestamp);
          } catch (const lockstep::HeldSamples::HeldSamplesFull& e) {
            full = e.what();
          }
        }
        if (!loan.full()) break;
      } catch (const dds::DdsError& e) {
        fail(in, e.what());
        return;
      }
    }
    // Reported once: while the component stays in error the port keeps refusing (bounded).
    if (!full.empty() && in.state != encircle_msg_STATE_ERROR)
      fail(in, "port '" + p.decl.port + "' (" + p.topic + "): " + full);
  }

  // Lockstep, phase 2: deliver only samples written before `now` (lockstep::HeldSamples), with the
  // configured keep_last depth applied at delivery.
  void deliver_held(Instance& in, PortRuntime& p, Time now) {
    std::optional<std::size_t> keep_last;
    if (p.declared_qos.history == dds::HistoryKind::kKeepLast) {
      keep_last = static_cast<std::size_t>(p.declared_qos.depth);
    }
    const auto visible = p.held.release(now, keep_last);
    for (const auto& h : visible) {
      if (in.state != encircle_msg_STATE_ACTIVE) break;
      run_callbacks(in, p, h.sample.get(), SampleMeta{h.source_timestamp, now});
    }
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
      for (const auto& t : in.ctx->timers())
        next = std::min(next, t.next_due.ns == 0 ? clock->now() : t.next_due);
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
        waitset->attach(ports[j]->reader->read_condition(),
                        static_cast<dds_attach_t>(tokens.size()));
        tokens.emplace_back(i, j);
      }
    }
    const Time start = clock->now();
    for (;;) {
      if (stop.requested()) break;
      const Time now = clock->now();
      if (opt.duration && now - start >= *opt.duration) {
        request_stop("duration reached");
        break;
      }
      if (auto r = component_stop_request(); !r.empty()) {
        request_stop(r);
        break;
      }
      Time wake = std::min(next_timer_due(), now + kWallMaxIdle);
      if (opt.duration) wake = std::min(wake, start + *opt.duration);
      const Duration timeout = std::max(Duration{0}, wake - now);
      auto fired = waitset->wait(timeout);
      std::sort(fired.begin(), fired.end());
      for (auto tok : fired) {
        const auto [i, j] = tokens.at(static_cast<std::size_t>(tok));
        auto& in = instances[i];
        if (in.state != encircle_msg_STATE_ACTIVE) {
          drain(*in.ctx->ports()[j]);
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

  // ---------------------------------------------------------- lockstep: what the client drives
  std::string unmatched_ports() override {
    std::string out;
    for (const auto& in : instances) {
      std::size_t k = 0;
      for (const auto& p : in.ctx->ports()) {
        const auto& rp = in.rc->ports[k++];
        const int want = dep.expected_matches(rp);
        // Only the deployment's own endpoints count: an observer's reader (a test's, `encircle
        // echo`) would otherwise fill a slot, and a writer would write tick 0 before a
        // deployment reader matched it; a volatile sample is never delivered to a reader that
        // matches after the write (the lockstep hang "inputs ... did not arrive": r2's orbit
        // state at tick 0, seen once in CI with the dropout test's observer).
        const int have = p->writer ? p->writer->matched_with_user_data(kPortUserData)
                                   : p->reader->matched_with_user_data(kPortUserData);
        if (have < want) {
          out += (out.empty() ? "" : "; ") + in.ctx->name() + "." + p->decl.port + " (" + p->topic +
                 "): " + std::to_string(have) + "/" + std::to_string(want) +
                 (p->writer ? " readers" : " writers");
        }
      }
    }
    return out;
  }

  std::vector<const dds::ReaderCore*> readers() override {
    std::vector<const dds::ReaderCore*> out;
    for (auto& in : instances) {
      for (auto& p : in.ctx->ports()) {
        if (p->reader) out.push_back(p->reader.get());
      }
    }
    return out;
  }

  // Per topic, the fewest samples any of this host's ports on it has received.
  lockstep::TopicCounts take_inputs() override {
    lockstep::TopicCounts received;
    for (auto& in : instances) {
      for (auto& p : in.ctx->ports()) {
        if (!p->reader) continue;
        take_into_held(in, *p);
        auto [it, fresh] = received.emplace(p->topic, p->received);
        if (!fresh) it->second = std::min(it->second, p->received);
      }
    }
    return received;
  }

  void run_tick(Time t) override {
    clock->set_sim_time(t);
    for (auto& in : instances) {
      for (auto& p : in.ctx->ports()) {
        if (p->reader) deliver_held(in, *p, t);
      }
      if (in.state == encircle_msg_STATE_ACTIVE) run_timers(in, t);
    }
    drain_events();
  }

  /// Cumulative samples written by this host, per topic.
  lockstep::TopicCounts written() override {
    lockstep::TopicCounts w;
    for (const auto& in : instances) {
      for (const auto& p : in.ctx->ports()) {
        if (p->writer) w[p->topic] += p->writer->written();
      }
    }
    return w;
  }

  std::string end_of_run(Time t) override {
    std::string reason = component_stop_request();
    if (reason.empty() && opt.duration && t - Time{0} >= *opt.duration) reason = "duration reached";
    return reason;
  }

  void idle() override { publish_status_if_due(); }

  // Lookahead: the next due timers of the active components (for the run's end, of those that
  // may request a stop) and the duration.
  Upcoming upcoming(Time t) override {
    Upcoming up;
    for (const auto& in : instances) {
      if (in.state != encircle_msg_STATE_ACTIVE) continue;
      for (const auto& tm : in.ctx->timers()) {
        const Time due = tm.next_due.ns == 0 ? t + Duration{1} : tm.next_due;
        up.write = std::min(up.write, due);
        if (in.ctx->may_request_stop()) up.stop = std::min(up.stop, due);
      }
    }
    if (opt.duration) up.stop = std::min(up.stop, Time{0} + *opt.duration);
    return up;
  }

  // The topics with a callback that may write (and, for stopping_inputs, of a component that may
  // request a stop). Ports without callbacks deliver to nothing.
  std::set<std::string> inputs_that_may(bool stopping) const {
    std::set<std::string> out;
    for (const auto& in : instances) {
      if (stopping && !in.ctx->may_request_stop()) continue;
      for (const auto& p : in.ctx->ports()) {
        if (!p->reader) continue;
        for (const auto d : p->deliveries) {
          if (d == Delivery::kMayWrite) out.insert(p->topic);
        }
      }
    }
    return out;
  }
  std::set<std::string> writing_inputs() override { return inputs_that_may(false); }
  std::set<std::string> stopping_inputs() override { return inputs_that_may(true); }

  void spin_lockstep() {
    const auto r = lockstep_client->run(*this, stop);
    if (r.failed) result.exit_code = 2;
    result.ticks = r.ticks;
    result.sim_seconds = r.last.seconds();
    tick_profile = r.profile;
    peer_mode = r.peer_mode;
    peer_ticks = r.peer_ticks;
    lookahead = r.lookahead;
  }

  // ------------------------------------------------------------------- lockstep coordinator
  void coordinate() {
    try {
      std::set<std::string> hosts;
      for (const auto& h : dep.manifest.hosts) hosts.insert(h.name);
      lockstep::ClockMaster master(*participant, dep.manifest.clock, std::move(hosts));
      master.run(stop);
      master_ticks = master.ticks();
      master_tick_s = master.tick_seconds();
    } catch (const std::exception& e) {
      coordinator_failed = true;
      coordinator_error = e.what();
      log().error("clock master: {}", e.what());
    }
    // A client in peer mode ends by the acks it reads, at the same tick as every other host; a
    // stop request here could end it a tick early (the master lags behind the acks).
    if (coordinator_failed || !lockstep_client->peer_mode())
      request_stop(coordinator_failed ? "clock master failed: " + coordinator_error
                                      : "clock master ended the run");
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

void Container::stop(const std::string& reason) {
  impl_->request_stop(reason);
}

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
      if (I.dep.manifest.clock.master == I.host)
        I.coordinator = std::thread([&I] { I.coordinate(); });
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
  I.result.reason = I.stop.reason();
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
