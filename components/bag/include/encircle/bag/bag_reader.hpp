#pragma once
/// @file
/// BagReader: reads an MCAP recording (ours or any spec-conforming writer's with uncompressed or
/// zstd chunks). With a valid summary it uses the Chunk Index (fast open); without one (the
/// recorder died, the file was cut) it scans the file linearly and recovers every complete chunk
/// before the damage. Damage never throws unless options.strict: it is listed in damage() and in
/// info(), with the byte offset and what was wrong.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "encircle/bag/types.hpp"
#include "encircle/core/time.hpp"

namespace encircle::bag {

/// Options of BagReader.
struct BagReaderOptions {
  /// Throw BagError at the first damage (while opening, or when a damaged chunk is reached while
  /// iterating) instead of skipping it and listing it in damage().
  bool strict = false;
};

/// Per-topic summary.
struct TopicInfo {
  std::string topic;
  std::string dds_type_name;
  std::string qos_profile;
  std::uint64_t message_count = 0;
  Time first_log_time;
  Time last_log_time;
  double rate_hz = 0.0;  ///< (count - 1) / (last - first); 0 with fewer than 2 messages
};

/// What `encircle bag info` prints (as text: recorder::format_bag_info).
struct BagInfo {
  std::filesystem::path path;
  std::uint64_t file_size = 0;
  std::string library;       ///< Header.library of the writer
  std::string profile;       ///< Header.profile
  bool has_summary = false;  ///< false: read by linear scan (recording interrupted or cut)
  std::uint64_t message_count = 0;
  std::uint64_t chunk_count = 0;
  std::string compression;               ///< "none", "zstd", or "mixed"
  std::uint64_t uncompressed_bytes = 0;  ///< sum of chunk records' uncompressed sizes
  Time start;                            ///< first log time (0 without messages)
  Time end;                              ///< last log time
  Duration duration{0};
  std::vector<TopicInfo> topics;  ///< sorted by topic
  std::vector<Damage> damage;
};

/// Which messages a cursor returns.
struct MessageFilter {
  std::set<std::string> topics;  ///< empty = all topics
  std::optional<Time> start;     ///< log_time >= start
  std::optional<Time> end;       ///< log_time < end
};

class BagReader;

/// Iterates messages in log-time order (ties in file order). Reads chunks lazily; keeps only the
/// chunks whose time ranges overlap in memory. Not thread-safe; the reader must outlive it.
class MessageCursor {
 public:
  ~MessageCursor();
  MessageCursor(MessageCursor&&) noexcept;
  MessageCursor& operator=(MessageCursor&&) noexcept;
  /// The next message, or nullopt at the end. A damaged chunk is skipped and added to the
  /// reader's damage() (strict: throws BagError after every earlier message was returned).
  std::optional<BagMessage> next();

 private:
  friend class BagReader;
  struct Impl;
  explicit MessageCursor(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// Opens an MCAP file. Throws BagError if it cannot be opened or is not MCAP (bad magic).
class BagReader {
 public:
  explicit BagReader(std::filesystem::path path, BagReaderOptions options = {});
  ~BagReader();
  BagReader(const BagReader&) = delete;
  BagReader& operator=(const BagReader&) = delete;

  const std::vector<SchemaInfo>& schemas() const;
  const std::vector<ChannelInfo>& channels() const;
  /// nullptr if unknown.
  const SchemaInfo* schema(std::uint16_t id) const;
  const ChannelInfo* channel(ChannelId id) const;
  /// The schema of a channel, or nullptr.
  const SchemaInfo* schema_of(const ChannelInfo& channel) const;
  /// The first channel with this topic, or nullptr.
  const ChannelInfo* channel_for(const std::string& topic) const;

  /// True when the footer's summary was present and valid (indexed open).
  bool has_summary() const;
  /// Per-topic counts, rates and times; file-level totals; damage found so far.
  BagInfo info() const;
  /// Problems found so far (while opening, iterating or verifying).
  const std::vector<Damage>& damage() const;

  /// Messages in log-time order.
  MessageCursor messages(const MessageFilter& filter = {});
  /// Reads every chunk and checks CRCs (and the data section CRC); returns all damage found.
  std::vector<Damage> verify();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace encircle::bag
