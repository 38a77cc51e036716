#include "encircle/sync/approximate_time_policy.hpp"

#include <algorithm>
#include <limits>
#include <set>
#include <utility>

#include "encircle/core/check.hpp"

namespace encircle::sync {
namespace {

// a - b in ns, saturated (stamps are bounded, virtual times may be saturated sums).
std::int64_t diff_ns(Time a, Time b) {
  std::int64_t d = 0;
  if (__builtin_sub_overflow(a.ns, b.ns, &d)) {
    return a.ns > b.ns ? std::numeric_limits<std::int64_t>::max()
                       : std::numeric_limits<std::int64_t>::min();
  }
  return d;
}

// t + d, saturated.
Time add_sat(Time t, Duration d) {
  std::int64_t r = 0;
  if (__builtin_add_overflow(t.ns, d.count(), &r))
    return Time{std::numeric_limits<std::int64_t>::max()};
  return Time{r};
}

}  // namespace

ApproximateTimePolicy::ApproximateTimePolicy(SyncOptions options,
                                             std::vector<std::string> stream_names)
    : options_(std::move(options)), names_(std::move(stream_names)) {
  OptionChecker c("sync");
  c.require(names_.size() >= 2, "stream_names",
            "need at least 2 streams, got " + std::to_string(names_.size()));
  std::set<std::string> seen;
  for (std::size_t i = 0; i < names_.size(); ++i) {
    c.require(!names_[i].empty(), "stream_names", "entry " + std::to_string(i) + " is empty");
    c.require(seen.insert(names_[i]).second, "stream_names", "duplicate name '" + names_[i] + "'");
  }
  c.throw_if_any();
  options_.validate(names_.size());

  streams_.resize(names_.size());
  for (std::size_t i = 0; i < streams_.size(); ++i) {
    streams_[i].stats.name = names_[i];
    const auto& bounds = options_.inter_message_lower_bounds;
    if (bounds.size() == 1) streams_[i].lower_bound = bounds[0];
    if (bounds.size() == streams_.size()) streams_[i].lower_bound = bounds[i];
  }
  virtual_moves_.assign(streams_.size(), 0);
}

void ApproximateTimePolicy::check_stream(std::size_t stream, const char* where) const {
  if (stream >= streams_.size()) {
    throw InvalidArgument(std::string("sync.") + where + ": stream index " +
                          std::to_string(stream) + " out of range (" +
                          std::to_string(streams_.size()) + " streams)");
  }
}

void ApproximateTimePolicy::check_time(Time t, const char* what, const char* where) {
  if (t.ns > kMaxAbsTimeNs || t.ns < -kMaxAbsTimeNs) {
    throw InvalidArgument(std::string("sync.") + where + ": " + what + " = " +
                          std::to_string(t.ns) + " ns is out of range (|t| <= 2^62 ns)");
  }
}

void ApproximateTimePolicy::advance_clock(Time now) {
  if (!started_) {
    started_ = true;
    now_ = now;
    for (auto& s : streams_) s.last_heard = now;
    return;
  }
  if (now < now_) {
    ++clock_backward_steps_;  // keep the latest clock: timeouts never run backwards
    return;
  }
  now_ = now;
}

AddResult ApproximateTimePolicy::add(std::size_t stream, Time stamp, Time now) {
  check_stream(stream, "add");
  check_time(stamp, "stamp", "add");
  check_time(now, "now", "add");
  advance_clock(now);
  Stream& s = streams_[stream];
  ++s.stats.received;

  if (s.stats.last_stamp && stamp <= *s.stats.last_stamp) {
    count_drop(stream, MessageRef{stamp, 0}, DropReason::kOutOfOrder);
    process();  // the clock moved: other streams may time out
    return {};
  }
  if (s.stats.last_stamp && (stamp - *s.stats.last_stamp) < s.lower_bound) {
    ++s.stats.lower_bound_violations;
  }
  s.stats.last_stamp = stamp;
  s.last_heard = now_;
  if (s.state == StreamState::kSilent) s.state = StreamState::kJoining;  // proof of life
  if (s.fresh && horizon_ && stamp <= *horizon_) {
    count_drop(stream, MessageRef{stamp, 0}, DropReason::kLate);
    process();
    return {};
  }

  const MessageRef m{stamp, s.next_seq++};
  s.queue.push_back(m);
  process();
  // message_filters checks the bound after processing: during process() a queue may briefly
  // hold queue_size + 1 messages.
  if (s.queue.size() + s.past.size() > options_.queue_size) {
    if (s.state == StreamState::kLive && has_candidate()) {
      recover_all();  // cancel the candidate search: every past message back to its queue
      pivot_ = kNoPivot;
      ++candidates_destroyed_;
    }
    // Without a candidate every past is empty, so the front is the stream's oldest message.
    drop_front(stream, DropReason::kQueueOverflow);
    s.has_dropped = true;
    process();
  }
  return {true, m.seq};
}

void ApproximateTimePolicy::tick(Time now) {
  check_time(now, "now", "tick");
  advance_clock(now);
  process();
}

std::vector<StampSet> ApproximateTimePolicy::take_sets() {
  return std::exchange(sets_, {});
}

std::vector<SyncEvent> ApproximateTimePolicy::take_events() {
  return std::exchange(events_, {});
}

void ApproximateTimePolicy::reset() {
  for (std::size_t i = 0; i < streams_.size(); ++i) {
    Stream& s = streams_[i];
    for (const auto& m : s.past) count_drop(i, m, DropReason::kReset);
    for (const auto& m : s.queue) count_drop(i, m, DropReason::kReset);
    s.past.clear();
    s.queue.clear();
    s.state = StreamState::kLive;
    s.has_dropped = false;
    s.fresh = false;
    s.stats.last_stamp.reset();
  }
  pivot_ = kNoPivot;
  horizon_.reset();
  started_ = false;
}

SyncStats ApproximateTimePolicy::stats() const {
  SyncStats out;
  out.streams.reserve(streams_.size());
  for (const auto& s : streams_) {
    StreamStats st = s.stats;
    st.state = s.state;
    st.pending = s.queue.size() + s.past.size();
    out.streams.push_back(std::move(st));
  }
  out.sets_emitted = sets_emitted_;
  out.incomplete_sets = incomplete_sets_;
  out.candidates_destroyed = candidates_destroyed_;
  out.clock_backward_steps = clock_backward_steps_;
  return out;
}

StreamState ApproximateTimePolicy::state(std::size_t stream) const {
  check_stream(stream, "state");
  return streams_[stream].state;
}

std::vector<std::size_t> ApproximateTimePolicy::missing_streams() const {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < streams_.size(); ++i) {
    if (!is_live(i)) out.push_back(i);
  }
  return out;
}

std::uint64_t ApproximateTimePolicy::oldest_held_seq(std::size_t stream) const {
  check_stream(stream, "oldest_held_seq");
  const Stream& s = streams_[stream];
  if (!s.past.empty()) return s.past.front().seq;
  if (!s.queue.empty()) return s.queue.front().seq;
  return s.next_seq;
}

// ---------------------------------------------------------------------------------------------
// The search. Invariants: with no candidate every past is empty; with a candidate the set of
// live streams does not change, and each live stream holds its candidate member at past.front()
// (or queue.front() if it has not moved yet).

void ApproximateTimePolicy::process() {
  for (;;) {
    if (!has_candidate() && admit_joining()) continue;
    bool any_live = false;
    bool all_live_nonempty = true;
    for (std::size_t i = 0; i < streams_.size(); ++i) {
      if (!is_live(i)) continue;
      any_live = true;
      if (streams_[i].queue.empty()) all_live_nonempty = false;
    }
    if (any_live && all_live_nonempty) {
      step();
      continue;
    }
    if (expire_silent()) continue;
    if (has_candidate() && virtual_search()) continue;
    return;
  }
}

bool ApproximateTimePolicy::admit_joining() {
  bool any_joining = false;
  bool any_live = false;
  bool all_live_nonempty = true;
  Time live_end{std::numeric_limits<std::int64_t>::min()};
  for (std::size_t i = 0; i < streams_.size(); ++i) {
    Stream& s = streams_[i];
    if (s.state == StreamState::kJoining) {
      any_joining = true;
      // The horizon may have moved on since these arrived.
      while (horizon_ && !s.queue.empty() && s.queue.front().stamp <= *horizon_) {
        drop_front(i, DropReason::kLate);
      }
    } else if (s.state == StreamState::kLive) {
      any_live = true;
      if (s.queue.empty()) {
        all_live_nonempty = false;
      } else {
        live_end = std::max(live_end, s.queue.front().stamp);
      }
    }
  }
  if (!any_joining) return false;
  bool admitted = false;
  for (std::size_t i = 0; i < streams_.size(); ++i) {
    Stream& s = streams_[i];
    if (s.state != StreamState::kJoining) continue;
    const bool admit =
        s.queue.empty() || !any_live || (all_live_nonempty && s.queue.front().stamp <= live_end);
    if (!admit) continue;
    s.state = StreamState::kLive;
    admitted = true;
    events_.push_back(SyncEvent{SyncEventKind::kStreamResumed, i, now_, Time{}, DropReason{}});
  }
  return admitted;
}

void ApproximateTimePolicy::step() {
  // Head set over the live streams: start = first earliest, end = last latest.
  std::size_t start = kNoPivot;
  std::size_t end = kNoPivot;
  Time start_t;
  Time end_t;
  for (std::size_t i = 0; i < streams_.size(); ++i) {
    if (!is_live(i)) continue;
    const Time t = streams_[i].queue.front().stamp;
    if (start == kNoPivot || t < start_t) {
      start = i;
      start_t = t;
    }
    if (end == kNoPivot || t >= end_t) {
      end = i;
      end_t = t;
    }
  }
  std::size_t live = 0;
  for (std::size_t i = 0; i < streams_.size(); ++i) {
    // A dropped message of stream i could not have been better than what we have when another
    // stream is the latest head: i may be pivot again.
    if (i != end && is_live(i)) streams_[i].has_dropped = false;
    if (is_live(i)) ++live;
  }
  // With a single live stream (the others silent) every message is its own optimal set: the
  // "has dropped, cannot be pivot" rule, which waits for another stream to become the latest
  // head, would otherwise never clear and drop everything.
  if (live == 1) streams_[end].has_dropped = false;

  if (!has_candidate()) {
    if (end_t - start_t > options_.max_interval_duration || streams_[end].has_dropped) {
      drop_front(start, DropReason::kUnmatched);
      return;
    }
    make_candidate(start_t, end_t);
    pivot_ = end;
    pivot_time_ = end_t;
  } else if (better(end_t, start_t)) {
    make_candidate(start_t, end_t);  // same pivot and pivot time
  }
  move_to_past(start);

  if (start == pivot_) {
    publish();  // every head set containing the pivot's message has been tried
  } else if (proves_optimal(end_t)) {
    publish();  // every later set contains [pivot_time, end]: already no better
  }
}

bool ApproximateTimePolicy::expire_silent() {
  if (options_.silence_timeout == Duration::max()) return false;
  bool any = false;
  for (std::size_t i = 0; i < streams_.size(); ++i) {
    const Stream& s = streams_[i];
    if (is_live(i) && s.queue.empty() && now_ - s.last_heard >= options_.silence_timeout) {
      any = true;
    }
  }
  if (!any) return false;
  if (has_candidate()) {
    // The silent stream's next stamp is taken as +inf: the candidate is provably optimal.
    publish();
    return true;
  }
  for (std::size_t i = 0; i < streams_.size(); ++i) {
    Stream& s = streams_[i];
    if (is_live(i) && s.queue.empty() && now_ - s.last_heard >= options_.silence_timeout) {
      s.state = StreamState::kSilent;
      s.fresh = true;
      s.has_dropped = false;
      ++s.stats.silent_episodes;
      events_.push_back(SyncEvent{SyncEventKind::kStreamSilent, i, now_, Time{}, DropReason{}});
    }
  }
  return true;
}

bool ApproximateTimePolicy::virtual_search() {
  std::fill(virtual_moves_.begin(), virtual_moves_.end(), 0);
  auto undo = [this] {
    for (std::size_t i = 0; i < streams_.size(); ++i) {
      Stream& s = streams_[i];
      for (std::size_t k = 0; k < virtual_moves_[i]; ++k) {
        s.queue.push_front(s.past.back());
        s.past.pop_back();
      }
    }
  };
  for (;;) {
    std::size_t start = kNoPivot;
    std::size_t end = kNoPivot;
    Time start_t;
    Time end_t;
    for (std::size_t i = 0; i < streams_.size(); ++i) {
      if (!is_live(i)) continue;
      const Stream& s = streams_[i];
      Time t = pivot_time_;
      if (!s.queue.empty()) {
        t = s.queue.front().stamp;
      } else if (!s.past.empty()) {
        // Optimistic: the earliest stamp its next message may have.
        t = std::max(add_sat(s.past.back().stamp, s.lower_bound), pivot_time_);
      }
      if (start == kNoPivot || t < start_t) {
        start = i;
        start_t = t;
      }
      if (end == kNoPivot || t >= end_t) {
        end = i;
        end_t = t;
      }
    }
    if (proves_optimal(end_t)) {
      publish();  // restores the virtually moved messages as a by-product
      return true;
    }
    // An optimistic head set beats the candidate: optimality cannot be proved yet. (When the
    // start is an empty queue, start_t >= pivot_time and this test holds, so we never move it.)
    if (better(end_t, start_t) || streams_[start].queue.empty()) {
      undo();
      return false;
    }
    move_to_past(start);
    ++virtual_moves_[start];
  }
}

bool ApproximateTimePolicy::better(Time end, Time start) const {
  const double lhs = static_cast<double>(diff_ns(end, cand_end_)) * (1.0 + options_.age_penalty);
  return lhs < static_cast<double>(diff_ns(start, cand_start_));
}

bool ApproximateTimePolicy::proves_optimal(Time end) const {
  const double lhs = static_cast<double>(diff_ns(end, cand_end_)) * (1.0 + options_.age_penalty);
  return lhs >= static_cast<double>(diff_ns(pivot_time_, cand_start_));
}

void ApproximateTimePolicy::make_candidate(Time start, Time end) {
  // Messages passed over since the previous candidate are older than the new candidate's
  // members of their stream: no later set can use them.
  for (std::size_t i = 0; i < streams_.size(); ++i) {
    Stream& s = streams_[i];
    for (const auto& m : s.past) count_drop(i, m, DropReason::kUnmatched);
    s.past.clear();
  }
  cand_start_ = start;
  cand_end_ = end;
}

void ApproximateTimePolicy::publish() {
  StampSet set;
  set.members.resize(streams_.size());
  bool first = true;
  bool missing = false;
  for (std::size_t i = 0; i < streams_.size(); ++i) {
    if (!is_live(i)) {
      missing = true;
      continue;
    }
    Stream& s = streams_[i];
    while (!s.past.empty()) {
      s.queue.push_front(s.past.back());
      s.past.pop_back();
    }
    const MessageRef m = s.queue.front();
    s.queue.pop_front();
    set.members[i] = m;
    ++s.stats.emitted;
    s.fresh = false;
    if (first || m.stamp < set.min_stamp) set.min_stamp = m.stamp;
    if (first || m.stamp > set.max_stamp) set.max_stamp = m.stamp;
    first = false;
  }
  set.index = sets_emitted_++;
  if (missing) ++incomplete_sets_;
  if (!horizon_ || set.max_stamp > *horizon_) horizon_ = set.max_stamp;
  pivot_ = kNoPivot;
  sets_.push_back(std::move(set));
}

void ApproximateTimePolicy::move_to_past(std::size_t i) {
  Stream& s = streams_[i];
  s.past.push_back(s.queue.front());
  s.queue.pop_front();
}

void ApproximateTimePolicy::recover_all() {
  for (auto& s : streams_) {
    while (!s.past.empty()) {
      s.queue.push_front(s.past.back());
      s.past.pop_back();
    }
  }
}

void ApproximateTimePolicy::drop_front(std::size_t i, DropReason reason) {
  Stream& s = streams_[i];
  const MessageRef m = s.queue.front();
  s.queue.pop_front();
  count_drop(i, m, reason);
}

void ApproximateTimePolicy::count_drop(std::size_t i, const MessageRef& m, DropReason reason) {
  StreamStats& st = streams_[i].stats;
  switch (reason) {
    case DropReason::kQueueOverflow:
      ++st.dropped_queue_overflow;
      break;
    case DropReason::kUnmatched:
      ++st.dropped_unmatched;
      break;
    case DropReason::kOutOfOrder:
      ++st.rejected_out_of_order;
      break;
    case DropReason::kLate:
      ++st.dropped_late;
      break;
    case DropReason::kReset:
      ++st.dropped_on_reset;
      break;
  }
  events_.push_back(SyncEvent{SyncEventKind::kMessageDropped, i, now_, m.stamp, reason});
}

}  // namespace encircle::sync
