#pragma once
/// @file
/// The text of `encircle bag info`: file-level facts (size, writer, indexed or recovered,
/// duration, start/end, messages, chunks), one table row per topic (type, message count, rate,
/// first and last log time relative to the start, QoS profile), and every damage with its byte
/// offset.
#include <string>

#include "encircle/bag/bag_reader.hpp"

namespace encircle::recorder {

/// BagInfo as `encircle bag info` prints it.
std::string format_bag_info(const bag::BagInfo& info);

}  // namespace encircle::recorder
