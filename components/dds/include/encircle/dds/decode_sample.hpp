#pragma once
/// @file
/// Typed decoding of recorded or received CDR bytes (e.g. a bag message's data), for the tools
/// that read recordings sample by sample and skip what does not decode.
#include <cstdint>
#include <span>
#include <stdexcept>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/serialized.hpp"

namespace encircle::dds {

/// Deserializes CDR bytes (with their encapsulation header) into out; false when the bytes are
/// not a valid T (out is then unspecified and must not be used).
template <DdsType T>
bool try_decode(std::span<const std::uint8_t> bytes, Sample<T>& out) {
  try {
    deserialize(TypeSupport<T>::descriptor(), bytes, &out.get());
    return true;
  } catch (const std::invalid_argument&) {
    return false;
  }
}

}  // namespace encircle::dds
