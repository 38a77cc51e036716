#pragma once
/// @file
/// The component model. A component is one class with lifecycle hooks, constructed from one
/// Context (validated options, DDS participant, clock, logger, its ports), registered with one
/// line (registry.hpp). The framework runs the lifecycle the same way in one process or many:
/// configure -> activate -> (callbacks and timers) -> deactivate -> cleanup; an exception in a
/// hook or callback puts the component in ERROR (on_error runs, e.g. to stop a robot) without
/// taking the container down.
#include <any>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/dds/endpoint.hpp"
#include "encircle/dds/type_support.hpp"
#include "encircle/runtime/clock.hpp"
#include "encircle/runtime/log.hpp"
#include "encircle/runtime/ports.hpp"

namespace encircle::runtime {

class Component {
 public:
  virtual ~Component() = default;
  /// Allocate resources, open devices. Ports already exist.
  virtual void on_configure() {}
  /// Start producing (callbacks and timers run only while active).
  virtual void on_activate() {}
  /// Stop producing; hardware adapters stop the robot here.
  virtual void on_deactivate() {}
  virtual void on_cleanup() {}
  /// Called after a hook or callback threw; the component is in ERROR afterwards.
  virtual void on_error(const std::string& /*what*/) {}
};

/// What a callback learns about a sample besides its data.
struct SampleMeta {
  Time source_timestamp;  ///< the writer's time (simulation time in lockstep runs)
  Time received;          ///< this host's clock when delivered
};

struct PortRuntime;  // defined by the runtime (context.cpp)
class Context;

/// What a read port's callback may do besides updating the component's own state. Lockstep
/// lookahead (docs/architecture.md, "Time") lets the other hosts run ahead of a host while none of
/// its pending deliveries can make it write: most callbacks only cache the latest sample and the
/// component writes from a timer.
enum class Delivery {
  kMayWrite,  ///< may publish, request a stop or add a timer (the default)
  /// Only updates the component's state: never publishes, requests a stop nor adds a timer.
  /// Enforced: a violation throws std::logic_error naming the component and both ports, and the
  /// component goes to ERROR (the sample is not written).
  kNoWrite,
};

/// Typed publisher on a declared write port. In lockstep runs samples carry the simulation time
/// as their DDS source timestamp (the executor's visibility rule depends on it).
template <dds::DdsType T>
class Publisher {
 public:
  /// `ctx` (optional): the owning component's context, which refuses writes from a callback
  /// declared Delivery::kNoWrite.
  Publisher(dds::WriterCore& w, const Clock& c, const Context* ctx = nullptr)
      : w_(&w), clock_(&c), ctx_(ctx) {}
  void publish(const T& sample);
  /// Next value for header.seq (0, 1, 2, ...): gaps seen by a reader are losses.
  std::uint32_t next_seq() { return seq_++; }
  const std::string& topic() const { return w_->topic(); }
  dds::WriterCore& writer() { return *w_; }

 private:
  dds::WriterCore* w_;
  const Clock* clock_;
  const Context* ctx_;
  std::uint32_t seq_ = 0;
};

using UntypedCallback = std::function<void(const void* sample, const SampleMeta& meta)>;

/// Everything a component is constructed from. Owned by the container.
class Context {
 public:
  Context(std::string host, std::string name, std::string type, std::any options, Clock& clock,
          dds::Participant& participant, std::string run_dir);
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  const std::string& host() const { return host_; }
  const std::string& name() const { return name_; }
  const std::string& type() const { return type_; }
  /// Where the component writes its outputs (the run directory).
  const std::string& run_dir() const { return run_dir_; }
  const Clock& clock() const { return clock_; }
  const Logger& log() const { return log_; }
  dds::Participant& participant() { return participant_; }

  /// The validated options struct of this component.
  template <class O>
  const O& options() const {
    return std::any_cast<const O&>(options_);
  }

  /// Publisher for a declared write port; throws std::logic_error on an undeclared port or a
  /// type mismatch.
  template <dds::DdsType T>
  Publisher<T>& publisher(const std::string& port) {
    auto& w = writer_core(port, dds::TypeSupport<T>::descriptor());
    auto it = publishers_.find(port);
    if (it == publishers_.end()) {
      it = publishers_.emplace(port, std::make_shared<Publisher<T>>(w, clock_, this)).first;
    }
    return *std::static_pointer_cast<Publisher<T>>(it->second);
  }

  /// Calls cb for every sample on a declared read port, on the container's executor thread.
  /// `delivery`: Delivery::kNoWrite when cb only updates the component's state (enforced).
  template <dds::DdsType T>
  void subscribe(const std::string& port, std::function<void(const T&, const SampleMeta&)> cb,
                 Delivery delivery = Delivery::kMayWrite) {
    add_callback(port, dds::TypeSupport<T>::descriptor(),
                 [cb = std::move(cb)](const void* s, const SampleMeta& m) { cb(*static_cast<const T*>(s), m); },
                 delivery);
  }

  /// For ports declared with a run-time type (PortSet::reads_type): cb gets the idlc C sample of
  /// the port's declared type, on the executor thread.
  void subscribe_untyped(const std::string& port, UntypedCallback cb, Delivery delivery = Delivery::kMayWrite);
  /// For ports declared with a run-time type (PortSet::writes_type): writes an idlc C sample of
  /// the port's declared type (stamped like Publisher::publish). Thread-safe (dds_write).
  void publish_untyped(const std::string& port, const void* sample);
  /// The declared type of a port; throws std::logic_error on an undeclared port.
  const dds_topic_descriptor_t* port_descriptor(const std::string& port) const;

  /// Runs cb every period of system time (simulation time in lockstep runs) while active.
  void every(Duration period, std::function<void()> cb, std::string what = "timer");

  /// A named counter reported in the component's status (frames, drops, ...).
  double& counter(const std::string& name) { return counters_[name]; }
  const std::map<std::string, double>& counters() const { return counters_; }

  /// Asks the container to end the run (e.g. the target path is complete). Throws
  /// std::logic_error after never_requests_stop() or from a callback declared Delivery::kNoWrite.
  void request_stop(const std::string& reason);
  /// Declares that this component never calls request_stop (enforced), so that in lockstep runs
  /// the other hosts need not wait for its timers to know that the run goes on (lookahead,
  /// docs/architecture.md "Time"). Call from the constructor.
  void never_requests_stop() { may_request_stop_ = false; }
  bool may_request_stop() const { return may_request_stop_; }

  /// Reports a non-fatal condition (a device unplugged and being reopened, a device not
  /// answering): while active, the status shows STATE_DEGRADED with `why` as last_error, published
  /// at once when `why` changes; callbacks and timers keep running. An empty `why` is
  /// clear_degraded(). Call from the component's own callbacks, timers and hooks.
  void set_degraded(const std::string& why) { degraded_ = why; }
  /// The condition is over: the status shows ACTIVE again.
  void clear_degraded() { degraded_.clear(); }
  /// The condition reported, empty when none.
  const std::string& degraded() const { return degraded_; }

  // ---- used by the runtime ----
  void add_port(const PortDecl& decl, const std::string& topic, const dds::QosProfile& qos);
  std::vector<std::unique_ptr<PortRuntime>>& ports() { return ports_; }
  struct Timer {
    Duration period;
    Time next_due;
    std::function<void()> cb;
    std::string what;
  };
  std::vector<Timer>& timers() { return timers_; }
  const std::string& stop_reason() const { return stop_reason_; }
  bool stop_requested() const { return !stop_reason_.empty(); }
  /// The executor runs a callback declared Delivery::kNoWrite on this read port (nullptr: none).
  void set_no_write_callback(const std::string* port) { no_write_callback_ = port; }
  /// Throws std::logic_error when called from a callback declared Delivery::kNoWrite: `action`
  /// on `target` ("a write", "rt/r1/cmd_vel").
  void check_may_write(const char* action, const std::string& target) const {
    if (no_write_callback_) refuse(action, target);
  }

 private:
  dds::WriterCore& writer_core(const std::string& port, const dds_topic_descriptor_t* desc);
  void add_callback(const std::string& port, const dds_topic_descriptor_t* desc, UntypedCallback cb,
                    Delivery delivery);
  [[noreturn]] void refuse(const char* action, const std::string& target) const;

  std::string host_, name_, type_;
  std::any options_;
  Clock& clock_;
  dds::Participant& participant_;
  std::string run_dir_;
  Logger log_;
  std::vector<std::unique_ptr<PortRuntime>> ports_;
  std::map<std::string, std::shared_ptr<void>> publishers_;
  std::vector<Timer> timers_;
  std::map<std::string, double> counters_;
  std::string stop_reason_;
  std::string degraded_;
  bool may_request_stop_ = true;
  const std::string* no_write_callback_ = nullptr;
};

template <dds::DdsType T>
void Publisher<T>::publish(const T& sample) {
  if (ctx_) ctx_->check_may_write("a write on", w_->topic());
  if (clock_->simulated()) w_->write_raw(&sample, clock_->now());
  else w_->write_raw(&sample);
}

}  // namespace encircle::runtime
