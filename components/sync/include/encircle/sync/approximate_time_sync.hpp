#pragma once
/// @file
/// ApproximateTimeSync<Payload>: the ApproximateTime policy (approximate_time_policy.hpp) with
/// payloads. Seed 000 §III-A.1 groups the robots' camera frames by capture stamp this way before
/// CoSLAM; here a payload is whatever the binding carries (a CompressedImage, a decoded frame, a
/// handle), moved in on add() and moved out in the published set: it is never copied.
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/sync/approximate_time_policy.hpp"
#include "encircle/sync/sync_types.hpp"

namespace encircle::sync {

/// One message of a published set.
template <class Payload>
struct SyncedMessage {
  Time stamp;
  Payload payload;
};

/// One published set: a message per stream, std::nullopt for a stream that was silent or not
/// yet rejoined.
template <class Payload>
struct SyncedSet {
  std::vector<std::optional<SyncedMessage<Payload>>> messages;  ///< in configured stream order
  Time min_stamp;                                               ///< earliest member stamp
  Time max_stamp;                                               ///< latest member stamp
  std::uint64_t index = 0;                                      ///< 0, 1, ... in order
  /// Size of the set: latest - earliest stamp.
  Duration spread() const { return max_stamp - min_stamp; }
  /// Indices of the streams missing from this set.
  std::vector<std::size_t> missing() const {
    std::vector<std::size_t> out;
    for (std::size_t i = 0; i < messages.size(); ++i) {
      if (!messages[i]) out.push_back(i);
    }
    return out;
  }
  /// True when every stream has a message in the set.
  bool complete() const {
    for (const auto& m : messages) {
      if (!m) return false;
    }
    return true;
  }
};

/// Approximate-time synchronizer of N streams of Payload (move-constructible). Not thread-safe:
/// one owner calls add()/tick() and then poll()/poll_events() (they grow until drained).
template <class Payload>
class ApproximateTimeSync {
 public:
  /// Validates options and names (InvalidArgument naming the field).
  ApproximateTimeSync(SyncOptions options, std::vector<std::string> stream_names)
      : policy_(std::move(options), std::move(stream_names)), held_(policy_.num_streams()) {}

  /// Offers one message of `stream` stamped `stamp`, received at caller time `now`. Returns
  /// false when it was rejected (out of order) or dropped as late at once (see stats()).
  /// Throws InvalidArgument (nothing changed) for a bad stream index or out-of-range time.
  bool add(std::size_t stream, Time stamp, Payload payload, Time now) {
    const AddResult r = policy_.add(stream, stamp, now);
    if (r.accepted) held_[stream].push_back(Held{r.seq, std::move(payload)});
    collect();
    return r.accepted;
  }
  /// Advances the caller clock without a message, so silent streams time out.
  void tick(Time now) {
    policy_.tick(now);
    collect();
  }
  /// Sets published since the last call, in order.
  std::vector<SyncedSet<Payload>> poll() { return std::exchange(ready_, {}); }
  /// Events (stream silent / resumed, every dropped message) since the last call.
  std::vector<SyncEvent> poll_events() { return policy_.take_events(); }
  /// Discards all held messages and the silence state (use on a clock jump back).
  void reset() {
    policy_.reset();
    collect();
  }

  /// Counters and states of every stream.
  SyncStats stats() const { return policy_.stats(); }
  /// State of one stream.
  StreamState state(std::size_t stream) const { return policy_.state(stream); }
  /// Streams currently silent or rejoining (missing from new sets).
  std::vector<std::size_t> missing_streams() const { return policy_.missing_streams(); }
  /// Configured stream names.
  const std::vector<std::string>& stream_names() const { return policy_.stream_names(); }
  /// Validated options.
  const SyncOptions& options() const { return policy_.options(); }

 private:
  struct Held {
    std::uint64_t seq;
    Payload payload;
  };

  // Moves the payloads of newly published sets out, and frees those of dropped messages.
  // Messages leave each stream in sequence order, so each stream's held payloads are a FIFO.
  void collect() {
    for (StampSet& s : policy_.take_sets()) {
      SyncedSet<Payload> out;
      out.messages.resize(s.members.size());
      out.min_stamp = s.min_stamp;
      out.max_stamp = s.max_stamp;
      out.index = s.index;
      for (std::size_t i = 0; i < s.members.size(); ++i) {
        if (!s.members[i]) continue;
        auto& q = held_[i];
        while (!q.empty() && q.front().seq < s.members[i]->seq) q.pop_front();
        // The policy only publishes messages it accepted, so the front is that message.
        if (q.empty() || q.front().seq != s.members[i]->seq) {
          throw std::logic_error("sync: published message of stream '" + policy_.stream_names()[i] +
                                 "' has no payload (internal error)");
        }
        out.messages[i].emplace(
            SyncedMessage<Payload>{s.members[i]->stamp, std::move(q.front().payload)});
        q.pop_front();
      }
      ready_.push_back(std::move(out));
    }
    for (std::size_t i = 0; i < held_.size(); ++i) {
      const std::uint64_t oldest = policy_.oldest_held_seq(i);
      auto& q = held_[i];
      while (!q.empty() && q.front().seq < oldest) q.pop_front();
    }
  }

  ApproximateTimePolicy policy_;
  std::vector<std::deque<Held>> held_;
  std::vector<SyncedSet<Payload>> ready_;
};

}  // namespace encircle::sync
