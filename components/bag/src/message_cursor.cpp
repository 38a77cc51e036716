// BagReader: the message cursor — messages in log-time order (ties in file order) across
// overlapping chunks, loading chunks lazily.
#include "reader_impl.hpp"

#include <algorithm>
#include <memory>
#include <queue>
#include <tuple>

namespace encircle::bag {

using detail::ChunkRef;
using detail::LoadedChunk;
using detail::Msg;

struct MessageCursor::Impl {
  BagReader::Impl* r = nullptr;
  MessageFilter filter;
  std::set<std::uint16_t> wanted;  // empty: all
  std::vector<std::size_t> order;  // chunk indexes by (start, offset)
  std::size_t next_chunk = 0;
  std::size_t loaded = 0;
  struct Live {
    std::shared_ptr<LoadedChunk> chunk;
    std::size_t rank;  // load order: ties in log time come out in file order
    std::size_t index;
  };
  struct Later {
    bool operator()(const Live& a, const Live& b) const {
      const auto& ma = a.chunk->messages[a.index];
      const auto& mb = b.chunk->messages[b.index];
      return std::tie(ma.log_time, a.rank, a.index) > std::tie(mb.log_time, b.rank, b.index);
    }
  };
  std::priority_queue<Live, std::vector<Live>, Later> heap;

  bool keep(const Msg& m) const {
    if (!wanted.empty() && !wanted.count(m.channel)) return false;
    if (filter.start &&
        m.log_time < static_cast<std::uint64_t>(std::max<std::int64_t>(filter.start->ns, 0)))
      return false;
    if (filter.end &&
        (filter.end->ns <= 0 || m.log_time >= static_cast<std::uint64_t>(filter.end->ns)))
      return false;
    return true;
  }

  std::uint64_t top_time() const { return heap.top().chunk->messages[heap.top().index].log_time; }

  void load_next() {
    ChunkRef& ref = r->chunks[order[next_chunk++]];
    auto lc = r->load(ref);
    if (!lc) return;
    auto chunk = std::make_shared<LoadedChunk>(std::move(*lc));
    auto& msgs = chunk->messages;
    msgs.erase(std::remove_if(msgs.begin(), msgs.end(), [&](const Msg& m) { return !keep(m); }),
               msgs.end());
    std::stable_sort(msgs.begin(), msgs.end(),
                     [](const Msg& a, const Msg& b) { return a.log_time < b.log_time; });
    if (!msgs.empty()) heap.push(Live{std::move(chunk), loaded++, 0});
  }

  std::optional<BagMessage> next() {
    for (;;) {
      while (next_chunk < order.size() &&
             (heap.empty() || r->chunks[order[next_chunk]].start <= top_time())) {
        load_next();
      }
      if (heap.empty()) return std::nullopt;
      Live top = heap.top();
      heap.pop();
      const Msg& m = top.chunk->messages[top.index];
      BagMessage out;
      out.channel_id = m.channel;
      out.sequence = m.sequence;
      out.log_time = Time::from_ns(static_cast<std::int64_t>(m.log_time));
      out.publish_time = Time::from_ns(static_cast<std::int64_t>(m.publish_time));
      const auto* b = top.chunk->records.data() + m.data_offset;
      out.data.assign(b, b + m.data_size);
      if (++top.index < top.chunk->messages.size()) heap.push(std::move(top));
      return out;
    }
  }
};

MessageCursor::MessageCursor(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MessageCursor::~MessageCursor() = default;
MessageCursor::MessageCursor(MessageCursor&&) noexcept = default;
MessageCursor& MessageCursor::operator=(MessageCursor&&) noexcept = default;
std::optional<BagMessage> MessageCursor::next() {
  return impl_->next();
}

MessageCursor BagReader::messages(const MessageFilter& filter) {
  auto c = std::make_unique<MessageCursor::Impl>();
  c->r = impl_.get();
  c->filter = filter;
  if (!filter.topics.empty()) {
    for (const auto& ch : impl_->defs.channels()) {
      if (filter.topics.count(ch.topic)) c->wanted.insert(ch.id);
    }
    if (c->wanted.empty()) return MessageCursor(std::move(c));  // no such topic: nothing to read
  }
  for (std::size_t i = 0; i < impl_->chunks.size(); ++i) {
    const ChunkRef& ref = impl_->chunks[i];
    if (impl_->damaged_offsets.count(ref.offset)) continue;
    if (filter.end && filter.end->ns >= 0 &&
        ref.start >= static_cast<std::uint64_t>(filter.end->ns))
      continue;
    if (filter.start && filter.start->ns > 0 &&
        ref.end < static_cast<std::uint64_t>(filter.start->ns))
      continue;
    if (!c->wanted.empty() && !ref.stats.empty()) {
      bool any = false;
      for (const auto& [ch, s] : ref.stats) any = any || c->wanted.count(ch);
      if (!any) continue;
    }
    c->order.push_back(i);
  }
  std::stable_sort(c->order.begin(), c->order.end(), [&](std::size_t a, std::size_t b) {
    return std::tie(impl_->chunks[a].start, impl_->chunks[a].offset) <
           std::tie(impl_->chunks[b].start, impl_->chunks[b].offset);
  });
  return MessageCursor(std::move(c));
}

}  // namespace encircle::bag
