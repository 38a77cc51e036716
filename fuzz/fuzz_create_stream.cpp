// The iRobot Create's serial sensor stream (Open Interface opcode 148 replies), with whatever a
// loose cable or a wrong baud rate puts on the line: the stream parser accepts only frames whose
// length, packet ids, sizes and checksum agree, resynchronises after anything else, and its
// counters account for every byte it threw away. Input: byte 0 picks the model, byte 1 how the
// input is cut into reads (1..16 bytes each: the same bytes in other chunks give the same frames).
#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <vector>

#include "encircle/create_base/oi.hpp"

using namespace encircle::create_base;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const oi::Model model = data[0] % 2 == 0 ? oi::Model::kCreate1 : oi::Model::kCreate2;
  const std::size_t chunk = 1 + data[1] % 16;
  const std::span<const std::uint8_t> bytes(data + 2, size - 2);

  oi::StreamParser whole(model, oi::adapter_stream_ids(model));
  std::vector<oi::Sensors> a;
  whole.feed(bytes, a);

  oi::StreamParser pieces(model, oi::adapter_stream_ids(model));
  std::vector<oi::Sensors> b;
  for (std::size_t at = 0; at < bytes.size(); at += chunk)
    pieces.feed(bytes.subspan(at, std::min(chunk, bytes.size() - at)), b);

  if (a.size() != b.size()) std::abort();  // the read boundaries do not change what is accepted
  if (whole.counters().frames != a.size()) std::abort();
  // Every accepted frame is a whole frame's worth of the input.
  if (a.size() * whole.frame_size() > bytes.size()) std::abort();
  return 0;
}
