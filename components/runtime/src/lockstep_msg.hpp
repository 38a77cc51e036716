#pragma once
// Internal: the lockstep vocabulary (lockstep.hpp) <-> its IDL messages, at the DDS edge.
#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/runtime/lockstep.hpp"

#include <map>
#include <set>
#include <string>
#include <string_view>

namespace encircle::runtime::lockstep {

// Lookahead fields travel in ClockAck.detail (READY: "peer acks;lookahead;r=<topics>;w=<topics>;
// s=<topics>", topics comma-separated; TICK_DONE: "la;w=<tick>;s=<tick>"), so that the IDL type
// and every component built on it stay as they are. DDS topic names have no ';', ',' or '='.
inline constexpr std::string_view kLookaheadReady = "peer acks;lookahead";
inline constexpr std::string_view kLookaheadDone = "la;";

inline std::string join_topics(const std::set<std::string>& topics) {
  std::string out;
  for (const auto& t : topics) out += (out.empty() ? "" : ",") + t;
  return out;
}

// "k=v" fields of a ';'-separated list, after its prefix.
inline std::map<std::string, std::string> detail_fields(std::string_view d) {
  std::map<std::string, std::string> out;
  while (!d.empty()) {
    const auto end = d.find(';');
    const std::string_view f = d.substr(0, end);
    if (const auto eq = f.find('='); eq != std::string_view::npos)
      out[std::string(f.substr(0, eq))] = std::string(f.substr(eq + 1));
    if (end == std::string_view::npos) break;
    d.remove_prefix(end + 1);
  }
  return out;
}

inline std::set<std::string> split_topics(const std::string& s) {
  std::set<std::string> out;
  std::size_t start = 0;
  while (start < s.size()) {
    const auto end = s.find(',', start);
    out.insert(s.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return out;
}

inline std::int64_t parse_tick(const std::map<std::string, std::string>& f, const char* key) {
  auto it = f.find(key);
  if (it == f.end()) return -1;
  try {
    return std::stoll(it->second);
  } catch (const std::exception&) {
    return -1;
  }
}

inline Ack from_msg(const msg::ClockAck& m) {
  Ack a;
  a.client = std::string(dds::view(m.client));
  switch (m.state) {
    case encircle_msg_CLOCK_CLIENT_READY:
      a.state = Ack::State::kReady;
      break;
    case encircle_msg_CLOCK_CLIENT_TICK_DONE:
      a.state = Ack::State::kTickDone;
      break;
    case encircle_msg_CLOCK_CLIENT_LEAVING:
      a.state = Ack::State::kLeaving;
      break;
    default:
      a.state = Ack::State::kJoining;
  }
  a.tick = m.tick;
  a.time = dds::from_msg_time(m.time);
  a.detail = std::string(dds::view(m.detail));
  if (a.state == Ack::State::kReady && a.detail == kPeerModeDetail) {
    a.peer = true;
    a.detail.clear();
  } else if (a.state == Ack::State::kReady && a.detail.starts_with(kLookaheadReady)) {
    const auto f = detail_fields(std::string_view(a.detail).substr(kLookaheadReady.size()));
    a.peer = true;
    a.lookahead = true;
    if (auto it = f.find("r"); it != f.end()) a.reads = split_topics(it->second);
    if (auto it = f.find("w"); it != f.end()) a.writing_inputs = split_topics(it->second);
    if (auto it = f.find("s"); it != f.end()) a.stopping_inputs = split_topics(it->second);
    a.detail.clear();
  } else if (a.state == Ack::State::kTickDone && a.detail.starts_with(kLookaheadDone)) {
    const auto f = detail_fields(std::string_view(a.detail).substr(kLookaheadDone.size()));
    a.next_write = parse_tick(f, "w");
    a.next_stop = parse_tick(f, "s");
    a.detail.clear();
  }
  for (const auto& tc : dds::as_span(m.written))
    a.written[std::string(dds::view(tc.topic))] = tc.count;
  return a;
}

inline std::uint8_t to_msg(Ack::State s) {
  switch (s) {
    case Ack::State::kReady:
      return encircle_msg_CLOCK_CLIENT_READY;
    case Ack::State::kTickDone:
      return encircle_msg_CLOCK_CLIENT_TICK_DONE;
    case Ack::State::kLeaving:
      return encircle_msg_CLOCK_CLIENT_LEAVING;
    case Ack::State::kJoining:
      break;
  }
  return encircle_msg_CLOCK_CLIENT_JOINING;
}

inline void to_msg(const Ack& a, msg::ClockAck& m) {
  dds::set_string(m.client, a.client);
  m.tick = a.tick;
  m.time = dds::to_msg_time(a.time);
  m.state = to_msg(a.state);
  if (a.state == Ack::State::kReady && a.lookahead) {
    dds::set_string(m.detail, std::string(kLookaheadReady) + ";r=" + join_topics(a.reads) +
                                  ";w=" + join_topics(a.writing_inputs) +
                                  ";s=" + join_topics(a.stopping_inputs));
  } else if (a.state == Ack::State::kReady && a.peer) {
    dds::set_string(m.detail, kPeerModeDetail);
  } else if (a.state == Ack::State::kTickDone && a.next_write >= 0) {
    dds::set_string(m.detail, std::string(kLookaheadDone) + "w=" + std::to_string(a.next_write) +
                                  ";s=" + std::to_string(a.next_stop));
  } else {
    dds::set_string(m.detail, a.detail);
  }
  auto* buf = dds::resize_sequence(m.written, static_cast<std::uint32_t>(a.written.size()));
  std::size_t i = 0;
  for (const auto& [topic, n] : a.written) {
    dds::set_string(buf[i].topic, topic);
    buf[i++].count = n;
  }
}

inline Tick from_msg(const msg::LockstepTick& m) {
  Tick t{m.tick, dds::from_msg_time(m.time), {}};
  for (const auto& c : dds::as_span(m.written))
    t.written[std::string(dds::view(c.topic))] = c.count;
  return t;
}

inline void to_msg(const Tick& t, msg::LockstepTick& m) {
  m.tick = t.k;
  m.time = dds::to_msg_time(t.time);
  auto* buf = dds::resize_sequence(m.written, static_cast<std::uint32_t>(t.written.size()));
  std::size_t i = 0;
  for (const auto& [topic, n] : t.written) {
    dds::set_string(buf[i].topic, topic);
    buf[i++].count = n;
  }
}

}  // namespace encircle::runtime::lockstep
