#include "encircle/runtime/lockstep.hpp"

#include <algorithm>

namespace encircle::runtime::lockstep {

dds::QosProfile protocol_qos() {
  dds::QosProfile q;
  q.name = "lockstep_protocol";
  q.reliability = dds::Reliability::kReliable;
  q.max_blocking_time = kProtocolMaxBlocking;
  q.history = dds::HistoryKind::kKeepAll;
  return q;
}

std::int64_t tick_at_or_after(Time due, Duration step) {
  if (due.ns >= INT64_MAX / 2) return kNever;
  if (due.ns <= 0) return 0;
  const std::int64_t s = step.count();
  return std::min<std::int64_t>(kNever, (due.ns + s - 1) / s);
}

void StopRequest::request(const std::string& reason) {
  {
    std::lock_guard lk(mu_);
    if (reason_.empty()) reason_ = reason;
  }
  flag_ = true;
  if (wake_) wake_();
}

std::string StopRequest::reason() const {
  std::lock_guard lk(mu_);
  return reason_;
}

void HeldSamples::push(dds::OwnedSample sample, Time source_timestamp) {
  if (held_.size() >= kMaxHeldSamples) {
    Time oldest = held_.front().source_timestamp;
    for (const auto& h : held_) oldest = std::min(oldest, h.source_timestamp);
    throw HeldSamplesFull(
        "lockstep: " + std::to_string(held_.size()) +
        " samples held that the clock has not reached (the limit; oldest stamped " +
        std::to_string(to_seconds(Duration{oldest.ns})) + " s, this one " +
        std::to_string(to_seconds(Duration{source_timestamp.ns})) +
        " s): a writer's source timestamps run ahead of the lockstep clock");
  }
  held_.push_back(Held{std::move(sample), source_timestamp});
}

std::vector<HeldSamples::Held> HeldSamples::release(Time now,
                                                    std::optional<std::size_t> keep_last) {
  std::vector<Held> out;
  if (held_.empty()) return out;
  std::stable_sort(held_.begin(), held_.end(), [](const Held& a, const Held& b) {
    return a.source_timestamp < b.source_timestamp;
  });
  std::size_t visible = 0;
  while (visible < held_.size() && held_[visible].source_timestamp < now) ++visible;
  std::size_t first = 0;
  if (keep_last && visible > *keep_last) {
    first = visible - *keep_last;
    superseded_ += first;
  }
  out.reserve(visible - first);
  for (std::size_t i = first; i < visible; ++i) out.push_back(std::move(held_[i]));
  held_.erase(held_.begin(), held_.begin() + static_cast<std::ptrdiff_t>(visible));
  return out;
}

}  // namespace encircle::runtime::lockstep
