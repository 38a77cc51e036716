#pragma once
/// @file
/// BagWriter: records serialized DDS samples into one MCAP file (https://mcap.dev/spec, the
/// container rosbag2 writes by default since Iron and Foxglove reads). Layout and rationale:
/// docs/bag-format.md. Messages go into Chunks (with CRC32 and per-channel Message Index
/// records); Schema and Channel records go straight to the data section when a channel is added,
/// so every closed chunk is readable even if the process dies before close() writes the summary.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "encircle/bag/types.hpp"
#include "encircle/core/time.hpp"

namespace encircle::bag {

/// Chunk compression. zstd is what `mcap` and Foxglove default to; JPEG images barely shrink.
enum class Compression { kNone, kZstd };

/// Options of BagWriter. Defaults follow rosbag2's MCAP storage plugin (768 KiB chunks).
struct BagWriterOptions {
  std::size_t chunk_size_bytes = 768 * 1024;  ///< close a chunk once its records reach this size
  Duration chunk_max_duration =
      std::chrono::seconds(1);  ///< ... or its messages span this much log time
  Compression compression = Compression::kNone;
  int zstd_level = 1;            ///< [1, 19], with Compression::kZstd
  bool sync_chunks = false;      ///< fsync() after every chunk (power-loss safety; slow)
  bool validate_schemas = true;  ///< add_channel() parses the IDL and checks it defines the type
  std::string library = "encircle bag";  ///< Header.library
  /// Throws encircle::InvalidArgument naming every broken field.
  void validate() const;
};

/// Counters of a writer so far.
struct WriterStats {
  std::uint64_t messages = 0;
  std::uint64_t chunks = 0;         ///< closed chunks
  std::uint64_t bytes_written = 0;  ///< file size so far
};

/// Writes one MCAP file. Thread-safe: add_channel() and write() may be called from several
/// threads (DDS listeners); records are serialized under one mutex.
class BagWriter {
 public:
  /// Creates (truncates) the file and writes the magic and Header. Throws BagError.
  explicit BagWriter(std::filesystem::path path, BagWriterOptions options = {});
  /// Calls close(); errors there are swallowed: call close() to see them.
  ~BagWriter();
  BagWriter(const BagWriter&) = delete;
  BagWriter& operator=(const BagWriter&) = delete;

  /// Adds a topic: an omgidl Schema (dds_type_name, idl_text; shared by topics of one type) and a
  /// Channel (topic, "cdr", metadata dds_type_name, qos_profile, qos.<policy>). idl_text must be
  /// self-contained (introspection::TypeRegistry::schema_idl()). Throws encircle::InvalidArgument
  /// for an empty or duplicate topic, an IDL that does not define the type; BagError on I/O.
  ChannelId add_channel(std::string_view topic, std::string_view dds_type_name,
                        std::string_view idl_text, const QosDescription& qos = {});

  /// Records one serialized sample. sequence defaults to a per-channel counter from 0. Throws
  /// encircle::InvalidArgument for an unknown channel or a negative time, BagError on I/O.
  void write(ChannelId channel, Time log_time, Time publish_time, std::span<const std::uint8_t> cdr,
             std::optional<std::uint32_t> sequence = std::nullopt);

  /// Closes the open chunk (if any) and flushes to the OS: call it periodically (e.g. 1 Hz) to
  /// bound what a crash can lose when messages are rare.
  void flush();
  /// Writes the last chunk, Data End, the summary (Schema, Channel, Statistics, Chunk Index
  /// groups, Summary Offsets) and the Footer. Idempotent. Throws BagError.
  void close();

  WriterStats stats() const;
  const std::filesystem::path& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// "zstd" / "none" for messages and the CLI.
std::string_view compression_name(Compression c);
/// True when this build can write and read zstd chunks.
bool zstd_available();

}  // namespace encircle::bag
