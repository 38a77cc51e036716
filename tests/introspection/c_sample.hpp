#pragma once
// Test support: fills an idlc-generated C sample of any registry type with seeded random values
// (laid out by the C rules idlc 0.10 uses: strings are char*, sequences are
// {uint32 _maximum; uint32 _length; T* _buffer; bool _release;}, arrays inline), remembers the
// value of every leaf by field path, and serializes the sample with Cyclone's own CDR writer
// (dds_stream_write{LE,BE} with the topic descriptor's ops): no participant needed.
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "encircle/introspection/cdr.hpp"
#include "encircle/introspection/types.hpp"

struct dds_topic_descriptor;

namespace encircle::introspection::testing {

/// sizeof / alignof of the C representation idlc generates for a type.
struct CLayout {
  std::size_t size = 0;
  std::size_t align = 1;
};
CLayout c_layout(const TypeSpec& t);
CLayout c_layout(const StructType& s);
/// Byte offset of each field of s in its C struct.
std::vector<std::size_t> c_field_offsets(const StructType& s);

/// A C sample of one struct type that owns its memory (strings, sequence buffers).
class CSample {
 public:
  /// Fills every field with values drawn from rng; sequences get 0..max_sequence elements.
  CSample(std::shared_ptr<const StructType> type, std::mt19937& rng,
          std::uint32_t max_sequence = 4);
  CSample(const CSample&) = delete;
  CSample& operator=(const CSample&) = delete;

  const void* data() const { return block_.get(); }
  /// Every leaf as (path, value as CdrDecoder reports it), in serialization order.
  const std::vector<std::pair<std::string, FieldValue>>& leaves() const { return leaves_; }
  /// Every sequence / array as (path, element count).
  const std::vector<std::pair<std::string, std::uint64_t>>& containers() const {
    return containers_;
  }

 private:
  void fill_struct(const StructType& s, unsigned char* dst, const std::string& path);
  void fill_value(const TypeSpec& t, unsigned char* dst, const std::string& path);
  unsigned char* allocate(std::size_t size, std::size_t align);

  std::shared_ptr<const StructType> type_;
  std::mt19937& rng_;
  std::uint32_t max_sequence_;
  std::unique_ptr<unsigned char[]> block_;
  std::vector<std::unique_ptr<unsigned char[]>> owned_;
  std::vector<std::pair<std::string, FieldValue>> leaves_;
  std::vector<std::pair<std::string, std::uint64_t>> containers_;
};

/// Cyclone's serialization of a C sample: 4-byte encapsulation header + XCDR1 body.
std::vector<std::uint8_t> cyclone_serialize(const dds_topic_descriptor& desc, const void* sample,
                                            bool little_endian = true);

}  // namespace encircle::introspection::testing
