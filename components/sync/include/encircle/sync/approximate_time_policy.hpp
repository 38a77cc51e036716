#pragma once
/// @file
/// The approximate-time synchronization policy of ROS message_filters (sync_policies/
/// ApproximateTime, see research/slam_anchors.md §4) for N streams chosen at run time, on
/// stamps only, plus encircle's extensions: a silence timeout, per-stream drop counters and
/// explicit out-of-order rejection. Used by seed 000 §III-A.1 to group the robots' frames.
///
/// The policy (message_filters, restated):
///  - Each stream holds a queue and a "past" vector. The search runs while every queue of the
///    streams taking part is non-empty; the heads of the queues form the current head set,
///    start = earliest head, end = latest head (ties: start is the lowest stream index, end
///    the highest).
///  - No candidate: if end - start > max_interval_duration, or the end stream has dropped
///    messages (queue overflow), the start head is dropped. Otherwise the heads become the
///    candidate, the end stream is the pivot (pivot_time = end), and the start head moves to past.
///  - With a candidate: the head set replaces it iff
///    (end - cand_end)(1 + age_penalty) < (start - cand_start); the start head moves to past
///    either way (a replacement first drops everything in past: those messages cannot be in any
///    later set).
///  - The candidate is published when the start stream is the pivot (every set with the pivot's
///    message was tried) or when (end - cand_end)(1 + age_penalty) >= pivot_time - cand_start
///    (provably optimal: every later set spans [pivot_time, end]). Otherwise, when a queue is
///    empty, a "virtual" search replaces each empty queue's head by the earliest stamp it may
///    still take, max(last stamp + inter_message_lower_bound, pivot_time), and runs the same
///    sweep to prove optimality early; if it cannot, the policy waits for messages.
///  - After publishing, past messages go back to their queues and the published ones are removed.
///  - Queue overflow (queue + past > queue_size after add): the past goes back to the queues
///    (the search is cancelled), the oldest message of that stream is dropped, the stream is
///    flagged "has dropped messages" (it cannot be the pivot until another stream is the end of a
///    head set) and a pending candidate is destroyed.
/// Guarantees (message_filters wiki) kept for the streams taking part: each message is used at
/// most once; sets do not cross (per stream, stamps increase from set to set); sets are
/// contiguous (one stream has no dropped message between two sets); each set has minimal size
/// among the sets contiguous to the previous one (exact for age_penalty = 0); the output depends
/// only on the stamps, not on the arrival interleaving across streams, as long as each stream
/// arrives in order, no queue overflows, no stream times out and the lower bounds are true.
///
/// Extensions (encircle):
///  - Out-of-order arrival within a stream is REJECTED, not reordered: a message whose stamp is
///    not later than the previous in-order message of its stream (equal = duplicate) is dropped
///    with DropReason::kOutOfOrder. Reordering would need a delay buffer, and the policy may
///    already have acted on the later message; message_filters itself only warns once.
///  - Silence timeout. A live stream is declared silent when its queue is empty (the policy is
///    waiting on it) and it has delivered no accepted message for silence_timeout on the `now`
///    clock. Silence is treated as the end of that stream: its next stamp is taken as +infinity,
///    so a candidate pending on it is provably optimal and is published at once (it contains a
///    real message of the silent stream); then the stream leaves the policy, which from there on
///    runs unchanged over the live streams only, and sets list it as missing. A stream with
///    queued messages is never declared silent (the policy is not waiting on it).
///  - Resume. The first message from a silent stream (even one dropped as late) makes it
///    kJoining. It enters the policy only at a set boundary (no candidate pending) and when
///    either it holds no message, or no stream is live, or every live queue is non-empty and its
///    head is not later than the latest live head (so the live streams first publish, without
///    it, the sets that lie wholly before its first message). Until it is part of a published
///    set, its messages whose stamp is not later than the latest stamp of any set published so
///    far are dropped as kLate. Hence the first set containing a resumed stream lies after every
///    earlier set for that stream, and the live streams' sets are never cancelled by a resume.
///  - Every dropped message is counted per stream and reported as an event.
///
/// Threading: not thread-safe; one owner calls add()/tick() and drains take_sets() and
/// take_events() after each call (they grow until drained).
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/sync/sync_types.hpp"

namespace encircle::sync {

/// Result of ApproximateTimePolicy::add().
struct AddResult {
  bool accepted = false;  ///< false: rejected (out of order) or dropped as late at once
  std::uint64_t seq = 0;  ///< per-stream sequence number of an accepted message
};

/// The ApproximateTime policy on stamps and per-stream sequence numbers (no payloads).
class ApproximateTimePolicy {
 public:
  /// Largest |stamp| and |now| accepted, in ns (about 146 years around the epoch).
  static constexpr std::int64_t kMaxAbsTimeNs = std::int64_t{1} << 62;

  /// Validates options (see SyncOptions::validate) and names: >= 2, non-empty, unique.
  ApproximateTimePolicy(SyncOptions options, std::vector<std::string> stream_names);

  /// Offers one message of `stream` stamped `stamp`, received at caller time `now`.
  /// Throws InvalidArgument (state unchanged) for a bad stream index or an out-of-range time.
  AddResult add(std::size_t stream, Time stamp, Time now);
  /// Advances the caller clock without a message (silence timeouts).
  void tick(Time now);
  /// Sets published since the last call, in publication order.
  std::vector<StampSet> take_sets();
  /// Events since the last call, in order.
  std::vector<SyncEvent> take_events();
  /// Discards every held message (DropReason::kReset), the candidate, the out-of-order memory
  /// and the silence state (all streams live again, timed from the next call). Counters stay.
  /// Call it when the clock jumps back (e.g. a replay restarts).
  void reset();

  /// Counters and states of every stream.
  SyncStats stats() const;
  /// State of one stream.
  StreamState state(std::size_t stream) const;
  /// Indices of the streams currently silent or joining (missing from new sets).
  std::vector<std::size_t> missing_streams() const;
  /// Sequence number of the oldest message of `stream` still held (queue or past), or the next
  /// sequence number if none. Messages leave each stream in sequence order.
  std::uint64_t oldest_held_seq(std::size_t stream) const;
  /// Number of streams.
  std::size_t num_streams() const { return streams_.size(); }
  /// Configured stream names.
  const std::vector<std::string>& stream_names() const { return names_; }
  /// Validated options.
  const SyncOptions& options() const { return options_; }

 private:
  static constexpr std::size_t kNoPivot = static_cast<std::size_t>(-1);

  struct Stream {
    std::deque<MessageRef> queue;
    std::vector<MessageRef> past;
    StreamState state = StreamState::kLive;
    bool has_dropped = false;  // message_filters' has_dropped_messages
    bool fresh = false;        // silent since its last published set: kLate rule applies
    Time last_heard;           // caller clock of its last accepted message
    Duration lower_bound{0};
    std::uint64_t next_seq = 0;
    StreamStats stats;
  };

  void check_stream(std::size_t stream, const char* where) const;
  static void check_time(Time t, const char* what, const char* where);
  void advance_clock(Time now);
  bool has_candidate() const { return pivot_ != kNoPivot; }
  bool is_live(std::size_t i) const { return streams_[i].state == StreamState::kLive; }

  void process();
  bool admit_joining();
  void step();
  bool expire_silent();
  bool virtual_search();
  bool better(Time end, Time start) const;
  bool proves_optimal(Time end) const;
  void make_candidate(Time start, Time end);
  void publish();
  void move_to_past(std::size_t i);
  void recover_all();
  void drop_front(std::size_t i, DropReason reason);
  void count_drop(std::size_t i, const MessageRef& m, DropReason reason);

  SyncOptions options_;
  std::vector<std::string> names_;
  std::vector<Stream> streams_;
  std::vector<std::size_t> virtual_moves_;  // scratch for virtual_search()

  // Candidate search (message_filters' candidate_, pivot_, ...). The candidate's members are
  // implicit: for each live stream, past.front() if past is non-empty, else queue.front().
  std::size_t pivot_ = kNoPivot;
  Time pivot_time_;
  Time cand_start_;
  Time cand_end_;

  bool started_ = false;
  Time now_;                     // latest caller clock seen
  std::optional<Time> horizon_;  // latest stamp of any published set
  std::uint64_t sets_emitted_ = 0;
  std::uint64_t incomplete_sets_ = 0;
  std::uint64_t candidates_destroyed_ = 0;
  std::uint64_t clock_backward_steps_ = 0;

  std::vector<StampSet> sets_;
  std::vector<SyncEvent> events_;
};

}  // namespace encircle::sync
