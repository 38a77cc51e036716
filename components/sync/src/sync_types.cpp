#include "encircle/sync/sync_types.hpp"

#include <cmath>

#include "encircle/core/check.hpp"

namespace encircle::sync {

void SyncOptions::validate(std::size_t num_streams) const {
  OptionChecker c("sync");
  c.in<std::size_t>("queue_size", queue_size, 1,
                    1000);  // more than 1000 frames per stream: a misconfiguration
  c.finite("age_penalty", age_penalty);
  if (std::isfinite(age_penalty)) c.ge("age_penalty", age_penalty, 0.0);
  c.require(max_interval_duration >= Duration::zero(), "max_interval_duration",
            "must be >= 0 ns (got " + std::to_string(max_interval_duration.count()) + " ns)");
  c.require(silence_timeout > Duration::zero(), "silence_timeout",
            "must be > 0 ns, Duration::max() disables it (got " +
                std::to_string(silence_timeout.count()) + " ns)");
  const std::size_t nb = inter_message_lower_bounds.size();
  c.require(nb <= 1 || nb == num_streams, "inter_message_lower_bounds",
            "must have 0, 1 or one entry per stream (" + std::to_string(num_streams) + "), got " +
                std::to_string(nb));
  constexpr Duration kMaxBound = std::chrono::hours(1);
  for (std::size_t i = 0; i < inter_message_lower_bounds.size(); ++i) {
    const Duration b = inter_message_lower_bounds[i];
    c.require(b >= Duration::zero() && b <= kMaxBound, "inter_message_lower_bounds",
              "entry " + std::to_string(i) + " = " + std::to_string(b.count()) +
                  " ns: must be in [0, 1 h]");
  }
  c.throw_if_any();
}

const char* to_string(StreamState s) {
  switch (s) {
    case StreamState::kLive:
      return "live";
    case StreamState::kSilent:
      return "silent";
    case StreamState::kJoining:
      return "joining";
  }
  return "?";
}

const char* to_string(DropReason r) {
  switch (r) {
    case DropReason::kQueueOverflow:
      return "queue_overflow";
    case DropReason::kUnmatched:
      return "unmatched";
    case DropReason::kOutOfOrder:
      return "out_of_order";
    case DropReason::kLate:
      return "late";
    case DropReason::kReset:
      return "reset";
  }
  return "?";
}

const char* to_string(SyncEventKind k) {
  switch (k) {
    case SyncEventKind::kStreamSilent:
      return "stream_silent";
    case SyncEventKind::kStreamResumed:
      return "stream_resumed";
    case SyncEventKind::kMessageDropped:
      return "message_dropped";
  }
  return "?";
}

}  // namespace encircle::sync
