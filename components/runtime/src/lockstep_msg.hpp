#pragma once
// Internal: the lockstep vocabulary (lockstep.hpp) <-> its IDL messages, at the DDS edge.
#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/runtime/lockstep.hpp"

namespace encircle::runtime::lockstep {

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
  dds::set_string(m.detail, a.state == Ack::State::kReady && a.peer ? kPeerModeDetail : a.detail);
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
