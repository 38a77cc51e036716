#pragma once
// Test support: an independent, spec-driven MCAP walker (https://mcap.dev/spec) written from the
// record tables, sharing no code with encircle::bag, that checks a file's structure with zlib's
// crc32 as the reference CRC. Used to assert that what BagWriter writes is faithful MCAP and to
// know chunk boundaries for truncation tests.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace encircle::bag::testing {

struct WalkMessage {
  std::uint16_t channel = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;
  std::uint64_t publish_time = 0;
  std::vector<std::uint8_t> data;
};

struct WalkChunk {
  std::uint64_t offset = 0;     // Chunk record start
  std::uint64_t end = 0;        // one past the chunk record
  std::uint64_t index_end = 0;  // one past its Message Index records
  std::uint64_t start_time = 0;
  std::uint64_t end_time = 0;
  std::uint64_t records_start = 0;  // file offset of the (uncompressed) records field
  std::uint64_t records_size = 0;
  std::string compression;
  std::vector<WalkMessage> messages;
};

struct Walk {
  std::vector<std::string> problems;  // empty = conforming
  std::vector<std::uint8_t> opcodes;  // data section records in order
  std::vector<WalkChunk> chunks;
  std::uint64_t data_end_offset = 0;
  std::uint64_t summary_start = 0;
  std::map<std::uint16_t, std::string> channel_topics;
  std::map<std::uint16_t, std::string> schema_encodings;
  std::uint64_t statistics_message_count = 0;
  std::map<std::uint16_t, std::uint64_t> statistics_channel_counts;
};

/// Walks a complete file (magic, records, summary, footer) and lists every problem found.
Walk walk_mcap(const std::vector<std::uint8_t>& file);

}  // namespace encircle::bag::testing
