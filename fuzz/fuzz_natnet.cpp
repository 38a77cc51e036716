// OptiTrack NatNet datagrams (UDP from the motion-capture server, or from anyone on that LAN):
// split_packet and the SERVERINFO / MODELDEF / FRAMEOFDATA parsers return a value or a named
// ParseError for every byte string and every version, never read outside the datagram.
// Input: byte 0 picks the version the frame is read with (3.0, 3.1, 4.0, 4.1, 2.x = unsupported),
// the rest is the datagram.
#include <cstdint>
#include <cstdlib>
#include <span>

#include "encircle/mocap/natnet.hpp"

using namespace encircle::mocap::natnet;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static constexpr Version kVersions[] = {
      {3, 0, 0, 0}, {3, 1, 0, 0}, {4, 0, 0, 0}, {4, 1, 0, 0}, {2, 9, 0, 0}};
  const Version v = kVersions[data[0] % 5];
  const std::span<const std::uint8_t> datagram(data + 1, size - 1);
  const auto packet = split_packet(datagram);
  if (!packet) return 0;
  if (packet->payload.size() + 4 != datagram.size()) std::abort();  // the header's length holds
  // Every parser on every payload: a server may send any id with any content.
  (void)parse_server_info(packet->payload);
  (void)parse_model_def(packet->payload, v);
  const auto frame = parse_frame(packet->payload, v);
  if (frame && !v.supported()) std::abort();  // an unknown layout is never guessed
  return 0;
}
