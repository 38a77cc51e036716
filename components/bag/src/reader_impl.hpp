#pragma once
// Internal to BagReader: the reader's state and its units, one file each —
//   reader_file.cpp      the open file: bounded reads naming the path and byte offset
//   reader_records.cpp   Schema / Channel definitions, chunk and record parsing, loading a chunk
//   reader_index.cpp     the indexed open (Footer -> summary -> Chunk and Message Index records)
//   reader_recovery.cpp  the linear recovery scan of files without a usable summary
//   message_cursor.cpp   messages in log-time order across overlapping chunks
//   bag_reader.cpp       the public BagReader: info(), messages(), verify()
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "encircle/bag/bag_reader.hpp"
#include "mcap.hpp"

namespace encircle::bag::detail {

struct ChannelStats {
  std::uint64_t count = 0;
  std::uint64_t first = 0;
  std::uint64_t last = 0;
  void add(std::uint64_t t) {
    if (count == 0) {
      first = last = t;
    } else {
      first = std::min(first, t);
      last = std::max(last, t);
    }
    ++count;
  }
  void merge(const ChannelStats& o) {
    if (o.count == 0) return;
    if (count == 0) {
      *this = o;
      return;
    }
    count += o.count;
    first = std::min(first, o.first);
    last = std::max(last, o.last);
  }
};

/// A chunk (or a Message record outside any chunk) and what is known about it.
struct ChunkRef {
  std::size_t number = 0;    // 0-based, file order among chunks
  std::uint64_t offset = 0;  // of the record's opcode
  std::uint64_t length = 0;  // whole record, opcode and length included
  std::uint64_t start = 0;   // earliest message log time
  std::uint64_t end = 0;
  std::string compression;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
  std::map<std::uint16_t, std::uint64_t> index_offsets;
  bool loose = false;  // a Message record in the data section, outside chunks
  std::map<std::uint16_t, ChannelStats> stats;
};

struct Msg {
  std::uint16_t channel;
  std::uint32_t sequence;
  std::uint64_t log_time;
  std::uint64_t publish_time;
  std::size_t data_offset;  // in LoadedChunk::records
  std::size_t data_size;
};

struct LoadedChunk {
  std::vector<std::uint8_t> records;
  std::vector<Msg> messages;
};

/// "0x0000abcd": CRCs in damage messages.
std::string hex32(std::uint32_t v);

/// An MCAP file open for reading; every read is bounds-checked against the file size.
class BagFile {
 public:
  /// Opens the file; throws BagError when it cannot be opened or stat'ed.
  explicit BagFile(std::filesystem::path path);
  ~BagFile();
  BagFile(const BagFile&) = delete;
  BagFile& operator=(const BagFile&) = delete;
  /// n bytes at off; throws BagError naming the offset when they are not all in the file.
  std::vector<std::uint8_t> read_at(std::uint64_t off, std::uint64_t n) const;
  std::uint64_t size() const { return size_; }
  const std::filesystem::path& path() const { return path_; }
  /// "<path> at byte <off>".
  std::string where(std::uint64_t off) const;

 private:
  std::filesystem::path path_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

/// The Schema and Channel records seen so far (from the summary, or from the data section).
class Definitions {
 public:
  /// Registers a Schema record; "" on success or why it conflicts with an earlier one.
  std::string add_schema(mcap::In& in);
  /// Registers a Channel record; "" on success or why it conflicts with an earlier one.
  std::string add_channel(mcap::In& in);
  const SchemaInfo* schema(std::uint16_t id) const;
  const ChannelInfo* channel(std::uint16_t id) const;
  const std::vector<SchemaInfo>& schemas() const { return schemas_; }
  const std::vector<ChannelInfo>& channels() const { return channels_; }
  void clear();

 private:
  std::vector<SchemaInfo> schemas_;
  std::vector<ChannelInfo> channels_;
};

}  // namespace encircle::bag::detail

namespace encircle::bag {

struct BagReader::Impl {
  using ChunkRef = detail::ChunkRef;
  using LoadedChunk = detail::LoadedChunk;

  detail::BagFile file;
  BagReaderOptions opt;
  std::string library;
  std::string profile;
  detail::Definitions defs;
  std::vector<ChunkRef> chunks;
  std::vector<Damage> damage;
  std::set<std::uint64_t> damaged_offsets;
  bool summary = false;
  std::uint64_t summary_start = 0;
  std::optional<std::uint64_t> data_end_offset;

  Impl(std::filesystem::path path, BagReaderOptions options);

  /// Records damage at a byte offset (strict: throws BagError instead).
  void report(std::uint64_t off, const std::string& what);

  // reader_records.cpp
  /// Parses a Chunk record's content into `ref` (header fields) and, when `out` is given, its
  /// decompressed, CRC-checked records. Returns "" or what is wrong.
  std::string parse_chunk(std::span<const std::uint8_t> content, ChunkRef& ref, LoadedChunk* out,
                          bool register_definitions);
  std::string parse_records(LoadedChunk& out, ChunkRef& ref, bool register_definitions);
  std::string chunk_name(const ChunkRef& c) const;
  /// Reads and checks one chunk (or loose message). Returns nullopt and reports if damaged.
  std::optional<LoadedChunk> load(ChunkRef& ref);

  // reader_index.cpp
  /// Checks the magic, then opens by the summary or else by linear scan.
  void open();
  /// The indexed open: Footer, summary CRC, Schema / Channel / Chunk Index records. Returns false
  /// (having cleared what it read) when the file has no usable summary.
  bool read_summary();
  /// Per-channel counts and times of a chunk from its Message Index records; loads the chunk
  /// when they are missing or inconsistent.
  void read_message_index(ChunkRef& c);
  bool read_header();

  // reader_recovery.cpp
  /// Recovery: walks the records from the start; every complete, intact chunk is kept.
  void linear_scan();
  bool footer_valid() const;
};

}  // namespace encircle::bag
