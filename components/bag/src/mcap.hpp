#pragma once
// MCAP building blocks shared by the writer and the reader (https://mcap.dev/spec, major version
// 0): magic, opcodes, little-endian field encoding, CRC32 and chunk compression.
#include <cstdint>
#include <cstring>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace encircle::bag::mcap {

inline constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

/// "Chunk", "Message", ... for messages; "opcode 0x42" for unknown ones.
std::string op_name(std::uint8_t op);

/// Record framing: opcode (1) + content length (uint64).
inline constexpr std::size_t kRecordHeader = 9;
/// Footer record: 9 + summary_start 8 + summary_offset_start 8 + summary_crc 4.
inline constexpr std::size_t kFooterRecord = 9 + 20;

/// CRC-32 (IEEE 802.3, zlib's crc32: reflected 0xEDB88320, init and final xor 0xFFFFFFFF), the
/// checksum MCAP specifies. crc32_update() continues a running value; start from 0.
std::uint32_t crc32_update(std::uint32_t crc, const std::uint8_t* data, std::size_t size);
inline std::uint32_t crc32(std::span<const std::uint8_t> data) {
  return crc32_update(0, data.data(), data.size());
}

/// Appends little-endian MCAP fields.
class Out {
 public:
  std::vector<std::uint8_t> bytes;

  void u8(std::uint8_t v) { bytes.push_back(v); }
  void u16(std::uint16_t v) { le(v); }
  void u32(std::uint32_t v) { le(v); }
  void u64(std::uint64_t v) { le(v); }
  void raw(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    bytes.insert(bytes.end(), b, b + n);
  }
  void str(std::string_view s) {
    u32(static_cast<std::uint32_t>(s.size()));
    raw(s.data(), s.size());
  }
  void map_ss(const std::map<std::string, std::string>& m);
  /// Starts a record; returns the index of its length field for end_record().
  std::size_t begin_record(std::uint8_t op) {
    u8(op);
    const std::size_t at = bytes.size();
    u64(0);
    return at;
  }
  void end_record(std::size_t length_at) {
    const std::uint64_t len = bytes.size() - length_at - 8;
    std::memcpy(bytes.data() + length_at, &len, 8);  // little-endian host (static_assert in .cpp)
  }

 private:
  template <class T>
  void le(T v) {
    std::uint8_t b[sizeof(T)];
    for (std::size_t i = 0; i < sizeof(T); ++i) b[i] = static_cast<std::uint8_t>(v >> (8 * i));
    bytes.insert(bytes.end(), b, b + sizeof(T));
  }
};

/// Reads little-endian MCAP fields from a record's content; every read is bounds-checked and a
/// short read throws Truncated (the caller turns it into a damage report naming the record).
class In {
 public:
  struct Truncated {
    std::string field;
  };
  explicit In(std::span<const std::uint8_t> b) : b_(b) {}

  std::uint8_t u8(const char* f) { return static_cast<std::uint8_t>(get(1, f)); }
  std::uint16_t u16(const char* f) { return static_cast<std::uint16_t>(get(2, f)); }
  std::uint32_t u32(const char* f) { return static_cast<std::uint32_t>(get(4, f)); }
  std::uint64_t u64(const char* f) { return get(8, f); }
  std::string str(const char* f) {
    const std::uint32_t n = u32(f);
    const auto s = bytes(n, f);
    return std::string(reinterpret_cast<const char*>(s.data()), s.size());
  }
  std::span<const std::uint8_t> bytes(std::uint64_t n, const char* f) {
    if (n > b_.size() - pos_) throw Truncated{f};
    auto s = b_.subspan(pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    return s;
  }
  std::map<std::string, std::string> map_ss(const char* f);
  std::size_t pos() const { return pos_; }
  std::size_t left() const { return b_.size() - pos_; }

 private:
  std::uint64_t get(std::size_t n, const char* f) {
    if (n > b_.size() - pos_) throw Truncated{f};
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i) v |= std::uint64_t{b_[pos_ + i]} << (8 * i);
    pos_ += n;
    return v;
  }
  std::span<const std::uint8_t> b_;
  std::size_t pos_ = 0;
};

/// Compresses chunk records with zstd at `level`. Throws std::runtime_error if unavailable.
std::vector<std::uint8_t> zstd_compress(std::span<const std::uint8_t> in, int level);
/// The largest uncompressed chunk a reader accepts (16 GiB; the writer's chunks are a few MiB).
inline constexpr std::uint64_t kMaxChunkUncompressedBytes = std::uint64_t{1} << 34;
/// Decompresses into exactly `size` bytes; returns "" on success or what went wrong. Memory
/// follows the bytes actually decoded, never the claimed size alone.
std::string zstd_decompress(std::span<const std::uint8_t> in, std::vector<std::uint8_t>& out,
                            std::uint64_t size);
bool have_zstd();

}  // namespace encircle::bag::mcap
