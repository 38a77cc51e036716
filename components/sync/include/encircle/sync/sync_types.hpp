#pragma once
/// @file
/// Vocabulary of the approximate-time synchronizer (seed 000 §III-A.1: camera frames are
/// grouped by capture stamp with ROS message_filters' ApproximateTime policy before CoSLAM).
/// Options, per-stream states, drop reasons, events and statistics. No DDS, no OpenCV.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "encircle/core/time.hpp"

namespace encircle::sync {

/// Options of the ApproximateTime policy and of encircle's extensions to it.
struct SyncOptions {
  /// Messages held per stream (its queue plus the "past" of the candidate search), like
  /// message_filters' queue_size. On overflow the oldest message of that stream is dropped.
  /// >= 1; message_filters recommends >= 2.
  std::size_t queue_size = 10;
  /// Later candidate sets are penalised by (1 + age_penalty) when comparing sizes. The
  /// message_filters code defaults to 0.1 (ROS 1 and ROS 2); its wiki says 0. We follow the code.
  double age_penalty = 0.1;
  /// A set whose size (latest - earliest stamp) exceeds this is never formed. Default: unbounded.
  Duration max_interval_duration = Duration::max();
  /// Per stream, a lower bound on the stamp gap between consecutive messages (e.g. a little
  /// under the frame period). Lets the policy publish a set before the next message proves it
  /// optimal ("virtual" search). Empty = all zero; one entry = the same bound for every
  /// stream; otherwise one entry per stream. Each in [0, 1 h].
  /// A wrong (too large) bound may change the output; violations are counted per stream.
  std::vector<Duration> inter_message_lower_bounds;
  /// encircle extension: a stream that has delivered no accepted message for this long (on the
  /// `now` clock the caller passes) while the policy waits on it is declared silent, and sets
  /// are formed from the remaining streams. Must exceed the worst delivery delay of a stream.
  /// Duration::max() disables the timeout (pure message_filters behaviour: wait forever).
  Duration silence_timeout = std::chrono::seconds(1);

  /// Throws encircle::InvalidArgument naming every broken rule ("sync.queue_size = 0: ...").
  void validate(std::size_t num_streams) const;
};

/// Where a stream stands in the synchronizer.
enum class StreamState : std::uint8_t {
  kLive,     ///< takes part in the policy: every set waits for (and contains) one of its messages
  kSilent,   ///< timed out: sets are formed without it and list it as missing
  kJoining,  ///< delivered again after silence; enters the policy at the next set boundary
};

/// Why a message left the synchronizer without being part of a set.
enum class DropReason : std::uint8_t {
  kQueueOverflow,  ///< more than queue_size messages held for its stream; the oldest goes
  kUnmatched,      ///< passed over by the policy: cannot belong to any set (message_filters drop)
  kOutOfOrder,     ///< stamp not later than the previous message of the same stream (rejected)
  kLate,           ///< from a silent / rejoining stream, not later than a set already published
  kReset,          ///< discarded by reset()
};

/// Kinds of SyncEvent.
enum class SyncEventKind : std::uint8_t {
  kStreamSilent,    ///< stream timed out; `now` is when it was declared silent
  kStreamResumed,   ///< a silent stream takes part in the policy again
  kMessageDropped,  ///< one message dropped; `stamp` and `reason` say which and why
};

/// Something the caller may want to log or publish on a status topic.
struct SyncEvent {
  SyncEventKind kind = SyncEventKind::kMessageDropped;
  std::size_t stream = 0;                      ///< index into the configured stream names
  Time now;                                    ///< caller clock when it happened
  Time stamp;                                  ///< message stamp (kMessageDropped only)
  DropReason reason = DropReason::kUnmatched;  ///< kMessageDropped only
};

/// Counters of one stream. Invariant: received == emitted + dropped_* + rejected_out_of_order
/// + dropped_late + dropped_on_reset + pending.
struct StreamStats {
  std::string name;
  StreamState state = StreamState::kLive;
  std::uint64_t received = 0;                ///< add() calls for this stream
  std::uint64_t emitted = 0;                 ///< messages published in a set
  std::uint64_t dropped_queue_overflow = 0;  ///< DropReason::kQueueOverflow
  std::uint64_t dropped_unmatched = 0;       ///< DropReason::kUnmatched ("not part of any set")
  std::uint64_t rejected_out_of_order = 0;   ///< DropReason::kOutOfOrder
  std::uint64_t dropped_late = 0;            ///< DropReason::kLate ("late after a published set")
  std::uint64_t dropped_on_reset = 0;        ///< DropReason::kReset
  std::uint64_t pending = 0;                 ///< held now (queue + past)
  std::uint64_t lower_bound_violations = 0;  ///< gaps shorter than its inter_message_lower_bound
  std::uint64_t silent_episodes = 0;         ///< times it was declared silent
  std::optional<Time> last_stamp;            ///< stamp of its latest in-order message
};

/// Counters of the whole synchronizer.
struct SyncStats {
  std::vector<StreamStats> streams;        ///< in configured stream order
  std::uint64_t sets_emitted = 0;          ///< sets published
  std::uint64_t incomplete_sets = 0;       ///< sets published with at least one stream missing
  std::uint64_t candidates_destroyed = 0;  ///< candidate sets cancelled by a queue overflow
  std::uint64_t clock_backward_steps = 0;  ///< calls whose `now` was earlier than a previous one
};

/// One message as the policy sees it: its stamp and its per-stream sequence number (0, 1, ...
/// over the messages of that stream accepted by add()).
struct MessageRef {
  Time stamp;
  std::uint64_t seq = 0;
  friend bool operator==(const MessageRef&, const MessageRef&) = default;
};

/// A published set without payloads: one entry per stream, std::nullopt where it is missing.
struct StampSet {
  std::vector<std::optional<MessageRef>> members;  ///< in configured stream order
  Time min_stamp;                                  ///< earliest member stamp
  Time max_stamp;                                  ///< latest member stamp
  std::uint64_t index = 0;                         ///< 0, 1, ... in publication order
  /// Size of the set in message_filters' sense: max_stamp - min_stamp.
  Duration spread() const { return max_stamp - min_stamp; }
};

/// Human-readable names for logs ("live", "queue_overflow", ...).
const char* to_string(StreamState s);
/// Human-readable names for logs.
const char* to_string(DropReason r);
/// Human-readable names for logs.
const char* to_string(SyncEventKind k);

}  // namespace encircle::sync
