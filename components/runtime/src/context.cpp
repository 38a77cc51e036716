#include <stdexcept>

#include "encircle/runtime/component.hpp"
#include "port_runtime.hpp"

namespace encircle::runtime {

Context::Context(std::string host, std::string name, std::string type, std::any options, Clock& clock,
                 dds::Participant& participant, std::string run_dir)
    : host_(std::move(host)),
      name_(std::move(name)),
      type_(std::move(type)),
      options_(std::move(options)),
      clock_(clock),
      participant_(participant),
      run_dir_(std::move(run_dir)),
      log_(host_ + "/" + name_) {}

Context::~Context() = default;

void Context::add_port(const PortDecl& decl, const std::string& topic, const dds::QosProfile& qos) {
  auto p = std::make_unique<PortRuntime>();
  p->decl = decl;
  p->topic = topic;
  p->declared_qos = qos;
  p->wire_qos = qos;
  ports_.push_back(std::move(p));
}

dds::WriterCore& Context::writer_core(const std::string& port, const dds_topic_descriptor_t* desc) {
  for (auto& p : ports_) {
    if (p->decl.port != port) continue;
    if (p->decl.direction != PortDirection::kWrite) {
      throw std::logic_error(name_ + ": port '" + port + "' is declared as a read port, not a write port");
    }
    if (p->decl.descriptor != desc) {
      throw std::logic_error(name_ + ": port '" + port + "' is declared with type " + p->decl.type_name() +
                             ", not " + desc->m_typename);
    }
    if (!p->writer) throw std::logic_error(name_ + ": port '" + port + "' has no writer (not created)");
    return *p->writer;
  }
  throw std::logic_error(name_ + ": no declared port '" + port + "'");
}

void Context::add_callback(const std::string& port, const dds_topic_descriptor_t* desc, UntypedCallback cb,
                           Delivery delivery) {
  for (auto& p : ports_) {
    if (p->decl.port != port) continue;
    if (p->decl.direction != PortDirection::kRead) {
      throw std::logic_error(name_ + ": port '" + port + "' is declared as a write port, not a read port");
    }
    if (p->decl.descriptor != desc) {
      throw std::logic_error(name_ + ": port '" + port + "' is declared with type " + p->decl.type_name() +
                             ", not " + desc->m_typename);
    }
    p->callbacks.push_back(std::move(cb));
    p->deliveries.push_back(delivery);
    return;
  }
  throw std::logic_error(name_ + ": no declared port '" + port + "'");
}

const dds_topic_descriptor_t* Context::port_descriptor(const std::string& port) const {
  for (const auto& p : ports_) {
    if (p->decl.port == port) return p->decl.descriptor;
  }
  throw std::logic_error(name_ + ": no declared port '" + port + "'");
}

void Context::subscribe_untyped(const std::string& port, UntypedCallback cb, Delivery delivery) {
  add_callback(port, port_descriptor(port), std::move(cb), delivery);
}

void Context::refuse(const char* action, const std::string& target) const {
  throw std::logic_error(name_ + ": " + action + " " + target + " from the callback on port '" +
                         *no_write_callback_ +
                         "', which is declared Delivery::kNoWrite (it may only update the "
                         "component's state; declare it Delivery::kMayWrite)");
}

void Context::publish_untyped(const std::string& port, const void* sample) {
  check_may_write("a write on", port);
  auto& w = writer_core(port, port_descriptor(port));
  if (clock_.simulated()) w.write_raw(sample, clock_.now());
  else w.write_raw(sample);
}

void Context::every(Duration period, std::function<void()> cb, std::string what) {
  check_may_write("adding the timer", "'" + what + "'");
  if (period.count() <= 0) throw std::invalid_argument(name_ + ": timer '" + what + "' needs a period > 0");
  timers_.push_back(Timer{period, Time{0}, std::move(cb), std::move(what)});
}

void Context::request_stop(const std::string& reason) {
  check_may_write("request_stop", "(\"" + reason + "\")");
  if (!may_request_stop_) {
    throw std::logic_error(name_ + ": request_stop(\"" + reason +
                           "\") though the component declared never_requests_stop()");
  }
  if (stop_reason_.empty()) stop_reason_ = reason.empty() ? name_ + " requested stop" : reason;
}

}  // namespace encircle::runtime
