#include "encircle/testbed/fault_runner.hpp"

#include <cstdio>

namespace {
double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}
}  // namespace

namespace encircle::testbed {

std::string describe(const LinkState& s) {
  if (s.cut) return "cut";
  if (s.loss_permille == 0) return "no random loss";
  char buf[48];
  std::snprintf(buf, sizeof buf, "loss %.1f %%", s.loss_permille / 10.0);
  return buf;
}

FaultRunner::FaultRunner(Testbed& testbed, FaultPlan plan, Log log)
    : tb_(testbed), plan_(std::move(plan)), log_(std::move(log)) {
  t0_ = std::chrono::steady_clock::now();
  for (const auto& h : tb_.hosts()) {
    const LinkFaults* f = plan_.link(h.host);
    if (!f) continue;
    const LinkState s = state_at(*f, Duration{0});
    tb_.apply(h.host, *f, s);
    current_.emplace_back(h.host, s);
    events_.push_back({h.host, s, 0.0, unix_now()});
    if (log_) log_(h.host + ": " + describe(s) + " at 0.000 s");
  }
  thread_ = std::thread([this] { run(); });
}

FaultRunner::~FaultRunner() {
  stop();
}

void FaultRunner::stop() {
  {
    std::lock_guard lk(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

int FaultRunner::changes() const {
  std::lock_guard lk(mu_);
  return changes_;
}

std::vector<std::string> FaultRunner::errors() const {
  std::lock_guard lk(mu_);
  return errors_;
}

std::vector<FaultEvent> FaultRunner::events() const {
  std::lock_guard lk(mu_);
  return events_;
}

void FaultRunner::apply(const std::string& host, const LinkFaults& f, const LinkState& s,
                        Duration t) {
  try {
    tb_.apply(host, f, s);
    const double applied = unix_now();
    std::lock_guard lk(mu_);
    ++changes_;
    events_.push_back({host, s, std::chrono::duration<double>(t).count(), applied});
  } catch (const std::exception& e) {
    std::lock_guard lk(mu_);
    errors_.push_back(e.what());
    return;
  }
  if (log_) {
    char buf[32];
    std::snprintf(buf, sizeof buf, " at %.3f s", std::chrono::duration<double>(t).count());
    log_(host + ": " + describe(s) + buf);
  }
}

void FaultRunner::run() {
  for (;;) {
    const Duration now = std::chrono::steady_clock::now() - t0_;
    std::optional<Duration> next;
    for (auto& [host, state] : current_) {
      const LinkFaults& f = *plan_.link(host);
      const LinkState s = state_at(f, now);
      if (!(s == state)) {
        apply(host, f, s, now);
        state = s;
      }
      if (auto n = next_change(f, now); n && (!next || *n < *next)) next = *n;
    }
    std::unique_lock lk(mu_);
    if (stop_) return;
    if (!next) {
      cv_.wait(lk, [this] { return stop_; });
      return;
    }
    cv_.wait_until(lk, t0_ + *next, [this] { return stop_; });
    if (stop_) return;
  }
}

}  // namespace encircle::testbed
