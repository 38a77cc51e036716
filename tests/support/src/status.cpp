// StatusMonitor (see status.hpp).
#include "encircle/test/status.hpp"

#include <sstream>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/qos.hpp"

namespace encircle::test {
namespace {

dds::QosProfile status_reader_qos() {
  dds::QosProfile q;  // matches the framework's "event" writer: reliable, nothing overwritten
  q.reliability = dds::Reliability::kReliable;
  q.history = dds::HistoryKind::kKeepAll;
  return q;
}

}  // namespace

std::string state_name(int state) {
  switch (state) {
    case encircle_msg_STATE_UNCONFIGURED:
      return "UNCONFIGURED";
    case encircle_msg_STATE_INACTIVE:
      return "INACTIVE";
    case encircle_msg_STATE_ACTIVE:
      return "ACTIVE";
    case encircle_msg_STATE_FINALIZED:
      return "FINALIZED";
    case encircle_msg_STATE_ERROR:
      return "ERROR";
    case encircle_msg_STATE_DEGRADED:
      return "DEGRADED";
    case -1:
      return "(no status yet)";
    default:
      return std::to_string(state);
  }
}

double ComponentStatusView::counter(const std::string& name, double absent) const {
  const auto it = counters.find(name);
  return it == counters.end() ? absent : it->second;
}

std::string ComponentStatusView::describe() const {
  std::ostringstream s;
  s << "state " << state_name(state) << ", error '" << last_error << "', counters {";
  bool first = true;
  for (const auto& [k, v] : counters) {
    s << (first ? "" : ", ") << k << "=" << v;
    first = false;
  }
  s << "}";
  return s.str();
}

StatusMonitor::StatusMonitor(dds::Participant& participant, std::string component)
    : component_(std::move(component)),
      reader_(participant, "rt/encircle/status", status_reader_qos()) {}

const ComponentStatusView& StatusMonitor::poll() {
  drain(reader_, [this](const auto& s) {
    if (dds::view(s.data.component) != component_) return;
    last_.state = s.data.state;
    last_.stamp = dds::from_msg_time(s.data.header.stamp);
    last_.entered.emplace(last_.state, last_.stamp);
    last_.last_error = std::string(dds::view(s.data.last_error));
    last_.counters.clear();
    for (const auto& c : dds::as_span(s.data.counters))
      last_.counters[std::string(dds::view(c.name))] = c.value;
    ++last_.updates;
  });
  return last_;
}

::testing::AssertionResult StatusMonitor::wait_until(
    const std::function<bool(const ComponentStatusView&)>& ok, std::string_view what,
    Duration timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (ok(poll())) return ::testing::AssertionSuccess();
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) {
      return ::testing::AssertionFailure()
             << timed_out(component_ + " " + std::string(what), timeout)
             << "; last status: " << last_.describe();
    }
    reader_.wait_for_data(std::min<Duration>(std::chrono::duration_cast<Duration>(deadline - now),
                                             std::chrono::milliseconds(100)));
  }
}

::testing::AssertionResult StatusMonitor::wait_for_state(int state, Duration timeout) {
  return wait_until([state](const ComponentStatusView& v) { return v.state == state; },
                    "to report state " + state_name(state), timeout);
}

::testing::AssertionResult StatusMonitor::wait_for_counter(const std::string& name, double at_least,
                                                           Duration timeout) {
  std::ostringstream what;
  what << "to count " << name << " >= " << at_least;
  return wait_until(
      [&](const ComponentStatusView& v) { return v.has(name) && v.counter(name) >= at_least; },
      what.str(), timeout);
}

}  // namespace encircle::test
