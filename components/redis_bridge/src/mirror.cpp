#include "encircle/redis_bridge/mirror.hpp"

#include "encircle/core/check.hpp"

namespace encircle::redis_bridge {

void MirrorOptions::validate() const {
  OptionChecker c("redis_bridge");
  c.nested([&] { redis.validate(); });
  c.ge("stream_maxlen", stream_maxlen, std::size_t{1});
  c.ge("queue_capacity", queue_capacity, std::size_t{1});
  c.ge("batch", batch, std::size_t{1});
  c.gt("reconnect_period_s", to_seconds(reconnect_period), 0.0);
  c.gt("poll_period_s", to_seconds(poll_period), 0.0);
  c.throw_if_any();
}

RedisMirror::RedisMirror(MirrorOptions options, std::vector<std::string> out_keys,
                         std::vector<std::string> out_types, std::vector<std::string> in_keys,
                         InboundFn on_inbound)
    : o_(std::move(options)),
      out_keys_(std::move(out_keys)),
      out_types_(std::move(out_types)),
      in_keys_(std::move(in_keys)),
      on_inbound_(std::move(on_inbound)),
      last_ids_(in_keys_.size()) {
  o_.validate();
  if (out_types_.size() != out_keys_.size())
    throw InvalidArgument("redis_bridge: one type per outbound key");
}

RedisMirror::~RedisMirror() {
  stop();
}

void RedisMirror::start() {
  {
    std::lock_guard lock(mu_);
    stop_ = false;
  }
  if (!worker_.joinable()) worker_ = std::thread([this] { run(); });
}

void RedisMirror::stop() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

void RedisMirror::offer(OutboundValue v) {
  {
    std::lock_guard lock(mu_);
    if (queue_.size() >= o_.queue_capacity) {
      queue_.pop_front();
      ++stats_.dropped_oldest;
    }
    queue_.push_back(std::move(v));
    stats_.queued = queue_.size();
  }
  cv_.notify_one();
}

MirrorStats RedisMirror::stats() const {
  std::lock_guard lock(mu_);
  return stats_;
}

void RedisMirror::note_error(const std::string& e) {
  std::lock_guard lock(mu_);
  stats_.last_error = e;
}

void RedisMirror::run() {
  RedisConnection conn(o_.redis);
  auto next_attempt = std::chrono::steady_clock::now();
  auto last_ping = next_attempt;
  for (;;) {
    {
      std::unique_lock lock(mu_);
      if (stop_) break;
      // Wake for outbound values, the inbound poll, or a reconnection attempt.
      cv_.wait_for(lock, o_.poll_period,
                   [&] { return stop_ || (!queue_.empty() && conn.connected()); });
      if (stop_) break;
    }
    if (!conn.connected()) {
      if (std::chrono::steady_clock::now() < next_attempt) continue;
      next_attempt = std::chrono::steady_clock::now() + o_.reconnect_period;
      if (!conn.ensure_connected()) {
        note_error(conn.last_error());
        continue;
      }
      std::lock_guard lock(mu_);
      ++stats_.connects;
      stats_.connected = true;
    }
    // Nothing may escape this thread (std::terminate would end the host): a throw from hiredis
    // glue or a value conversion is recorded as the last error, the connection is dropped and
    // re-made after the reconnect period. The batch in flight is counted in dropped_failed (as
    // for a connection broken mid-batch); the queue keeps what was not yet taken from it.
    try {
      flush(conn);
      if (conn.connected()) read_inbound(conn);
    } catch (const std::exception& e) {
      note_error(std::string("mirror thread: ") + e.what());
      conn.disconnect();
    } catch (...) {
      note_error("mirror thread: a non-standard exception");
      conn.disconnect();
    }
    // With nothing to write or read, a PING every reconnect period keeps `connected` true to
    // the server's state (a dead server is noticed before the next value needs it).
    if (conn.connected() && in_keys_.empty() &&
        std::chrono::steady_clock::now() - last_ping >= o_.reconnect_period) {
      last_ping = std::chrono::steady_clock::now();
      conn.command({"PING"});
    }
    if (!conn.connected()) {
      std::lock_guard lock(mu_);
      ++stats_.disconnects;
      stats_.connected = false;
      stats_.last_error = conn.last_error();
      next_attempt = std::chrono::steady_clock::now() + o_.reconnect_period;
    }
  }
  std::lock_guard lock(mu_);
  stats_.connected = false;
}

void RedisMirror::flush(RedisConnection& c) {
  for (;;) {
    std::vector<OutboundValue> batch;
    {
      std::lock_guard lock(mu_);
      while (!queue_.empty() && batch.size() < o_.batch) {
        batch.push_back(std::move(queue_.front()));
        queue_.pop_front();
      }
      stats_.queued = queue_.size();
    }
    if (batch.empty()) return;
    std::optional<std::vector<Reply>> replies;
    try {
      std::vector<std::vector<std::string>> cmds;
      cmds.reserve(batch.size() * 2);
      for (const auto& v : batch) {
        const auto& key = out_keys_.at(v.key_index);
        cmds.push_back({"SET", key, v.json});
        cmds.push_back({"XADD", stream_key(key), "MAXLEN", "~", std::to_string(o_.stream_maxlen),
                        "*", "json", v.json, "type", out_types_[v.key_index], "stamp_ns",
                        std::to_string(v.stamp_ns)});
      }
      replies = c.pipeline(cmds);
    } catch (...) {  // counted like a broken batch, then run() records the reason
      std::lock_guard lock(mu_);
      stats_.dropped_failed += batch.size();
      throw;
    }
    std::lock_guard lock(mu_);
    if (!replies) {
      // The connection broke mid-batch: which commands the server applied is unknown; the values
      // are counted as lost rather than written twice.
      stats_.dropped_failed += batch.size();
      return;
    }
    for (std::size_t i = 0; i < batch.size(); ++i) {
      const bool err = (*replies)[2 * i].is_error() || (*replies)[2 * i + 1].is_error();
      if (err) {
        ++stats_.redis_errors;
        stats_.last_error = "redis: " + ((*replies)[2 * i].is_error() ? (*replies)[2 * i].str
                                                                      : (*replies)[2 * i + 1].str);
      } else {
        ++stats_.written;
      }
    }
  }
}

void RedisMirror::deliver(std::size_t i, const Reply& entry) {
  // entry = [id, [field, value, field, value, ...]]
  if (entry.elements.size() != 2) return;
  last_ids_[i] = entry.elements[0].str;
  const auto& fields = entry.elements[1].elements;
  const std::string* json = nullptr;
  for (std::size_t k = 0; k + 1 < fields.size(); k += 2) {
    if (fields[k].str == "json") json = &fields[k + 1].str;
  }
  if (json == nullptr) {
    std::lock_guard lock(mu_);
    ++stats_.inbound_malformed;
    stats_.last_error = stream_key(in_keys_[i]) + " entry " + last_ids_[i] + " has no json field";
    return;
  }
  on_inbound_({i, last_ids_[i], *json});
  std::lock_guard lock(mu_);
  ++stats_.inbound;
}

void RedisMirror::read_inbound(RedisConnection& c) {
  if (in_keys_.empty()) return;
  // First connection: start at each stream's latest entry, delivered as the current value.
  for (std::size_t i = 0; i < in_keys_.size(); ++i) {
    if (!last_ids_[i].empty()) continue;
    auto r = c.command({"XREVRANGE", stream_key(in_keys_[i]), "+", "-", "COUNT", "1"});
    if (!r) return;
    last_ids_[i] = "0-0";  // empty stream: everything that comes is new
    if (r->kind == Reply::Kind::kArray && !r->elements.empty()) deliver(i, r->elements[0]);
  }
  std::vector<std::string> cmd = {"XREAD", "COUNT", "100", "STREAMS"};
  for (const auto& k : in_keys_) cmd.push_back(stream_key(k));
  for (const auto& id : last_ids_) cmd.push_back(id);
  auto r = c.command(cmd);
  if (!r) return;
  if (r->is_error()) {
    std::lock_guard lock(mu_);
    ++stats_.redis_errors;
    stats_.last_error = "redis XREAD: " + r->str;
    return;
  }
  if (r->kind != Reply::Kind::kArray) return;  // nil: nothing new
  // [[stream key, [entry, ...]], ...]
  for (const auto& stream : r->elements) {
    if (stream.elements.size() != 2) continue;
    std::size_t i = 0;
    while (i < in_keys_.size() && stream_key(in_keys_[i]) != stream.elements[0].str) ++i;
    if (i == in_keys_.size()) continue;
    for (const auto& e : stream.elements[1].elements) deliver(i, e);
  }
}

}  // namespace encircle::redis_bridge
