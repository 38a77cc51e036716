// BagWriter: MCAP writer. File layout (docs/bag-format.md):
//   Magic Header
//   { Schema Channel (when a topic is added) | Chunk [Message...] MessageIndex... }*
//   DataEnd
//   Schema* Channel* Statistics ChunkIndex*     <- summary section, grouped by opcode
//   SummaryOffset*                               <- one per summary group
//   Footer Magic
#include "encircle/bag/bag_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <map>

#include "encircle/core/check.hpp"
#include "encircle/introspection/type_registry.hpp"
#include "mcap.hpp"

namespace encircle::bag {

namespace {

struct ChunkIndexRecord {
  std::uint64_t start = 0;
  std::uint64_t end = 0;
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::map<std::uint16_t, std::uint64_t> index_offsets;
  std::uint64_t index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

void schema_record(mcap::Out& o, const SchemaInfo& s) {
  const auto at = o.begin_record(mcap::kSchema);
  o.u16(s.id);
  o.str(s.name);
  o.str(s.encoding);
  o.str(s.data);  // uint32 length-prefixed bytes: same encoding as a string
  o.end_record(at);
}

void channel_record(mcap::Out& o, const ChannelInfo& c) {
  const auto at = o.begin_record(mcap::kChannel);
  o.u16(c.id);
  o.u16(c.schema_id);
  o.str(c.topic);
  o.str(c.message_encoding);
  o.map_ss(c.metadata);
  o.end_record(at);
}

}  // namespace

std::string_view compression_name(Compression c) {
  return c == Compression::kZstd ? "zstd" : "none";
}
bool zstd_available() {
  return mcap::have_zstd();
}

void BagWriterOptions::validate() const {
  OptionChecker c("bag_writer");
  c.ge<std::size_t>("chunk_size_bytes", chunk_size_bytes, 1);
  c.gt<std::int64_t>("chunk_max_duration_ns", chunk_max_duration.count(), 0);
  if (compression == Compression::kZstd) {
    c.in("zstd_level", zstd_level, 1, 19);
    c.require(mcap::have_zstd(), "compression",
              "zstd requested, but this build has no zstd (install libzstd-dev)");
  }
  c.throw_if_any();
}

struct BagWriter::Impl {
  std::filesystem::path path;
  BagWriterOptions opt;
  int fd = -1;
  mutable std::mutex mu;
  bool closed = false;
  bool failed = false;
  std::uint64_t offset = 0;
  std::uint32_t data_crc = 0;  // CRC of every byte written so far (until Data End)

  std::vector<SchemaInfo> schemas;
  std::vector<ChannelInfo> channels;  // id = index + 1
  std::map<std::uint16_t, std::uint32_t> next_sequence;
  std::map<std::uint16_t, std::uint64_t> channel_counts;

  // The open chunk.
  mcap::Out chunk;
  std::uint64_t chunk_start = 0;
  std::uint64_t chunk_end = 0;
  bool chunk_has_messages = false;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_entries;

  std::vector<ChunkIndexRecord> chunk_indexes;
  std::uint64_t message_count = 0;
  std::uint64_t first_time = 0;
  std::uint64_t last_time = 0;

  [[noreturn]] void io_error(const std::string& what) {
    failed = true;
    throw BagError("bag " + path.string() + ": " + what + " at byte " + std::to_string(offset) +
                       ": " + std::strerror(errno),
                   offset);
  }

  void put(const std::vector<std::uint8_t>& b) {
    std::size_t done = 0;
    while (done < b.size()) {
      const ssize_t n = ::write(fd, b.data() + done, b.size() - done);
      if (n < 0) {
        if (errno == EINTR) continue;
        io_error("write failed");
      }
      done += static_cast<std::size_t>(n);
    }
    data_crc = mcap::crc32_update(data_crc, b.data(), b.size());
    offset += b.size();
  }

  void check_usable() const {
    if (closed) throw InvalidArgument("bag " + path.string() + ": writer is closed");
    if (failed)
      throw BagError(
          "bag " + path.string() +
          ": writer failed earlier (I/O error); the file ends at the last complete chunk");
  }

  void flush_chunk() {
    if (chunk.bytes.empty()) return;
    const std::vector<std::uint8_t>& records = chunk.bytes;
    const std::uint32_t crc = mcap::crc32(records);
    std::vector<std::uint8_t> compressed;
    const bool zstd = opt.compression == Compression::kZstd;
    if (zstd) compressed = mcap::zstd_compress(records, opt.zstd_level);
    const std::vector<std::uint8_t>& payload = zstd ? compressed : records;

    mcap::Out rec;
    const auto at = rec.begin_record(mcap::kChunk);
    rec.u64(chunk_has_messages ? chunk_start : 0);
    rec.u64(chunk_has_messages ? chunk_end : 0);
    rec.u64(records.size());
    rec.u32(crc);
    rec.str(zstd ? "zstd" : "");
    rec.u64(payload.size());
    rec.raw(payload.data(), payload.size());
    rec.end_record(at);

    ChunkIndexRecord ci;
    ci.start = chunk_has_messages ? chunk_start : 0;
    ci.end = chunk_has_messages ? chunk_end : 0;
    ci.offset = offset;
    ci.length = rec.bytes.size();
    ci.compression = zstd ? "zstd" : "";
    ci.compressed_size = payload.size();
    ci.uncompressed_size = records.size();

    // One Message Index per channel with messages in the chunk, right after it.
    mcap::Out idx;
    for (auto& [channel, entries] : chunk_entries) {
      std::stable_sort(entries.begin(), entries.end());
      ci.index_offsets[channel] = offset + rec.bytes.size() + idx.bytes.size();
      const auto iat = idx.begin_record(mcap::kMessageIndex);
      idx.u16(channel);
      idx.u32(static_cast<std::uint32_t>(entries.size() * 16));
      for (const auto& [t, off] : entries) {
        idx.u64(t);
        idx.u64(off);
      }
      idx.end_record(iat);
    }
    ci.index_length = idx.bytes.size();
    put(rec.bytes);
    put(idx.bytes);
    chunk_indexes.push_back(std::move(ci));

    chunk.bytes.clear();
    chunk_entries.clear();
    chunk_has_messages = false;
    if (opt.sync_chunks && ::fsync(fd) != 0) io_error("fsync failed");
  }

  void close_file() {
    flush_chunk();
    // Data End carries the CRC of everything before it.
    mcap::Out de;
    const auto at = de.begin_record(mcap::kDataEnd);
    de.u32(data_crc);
    de.end_record(at);
    put(de.bytes);

    const std::uint64_t summary_start = offset;
    mcap::Out sum;
    std::vector<std::tuple<std::uint8_t, std::uint64_t, std::uint64_t>> groups;
    auto group = [&](std::uint8_t op, auto&& body) {
      const std::size_t before = sum.bytes.size();
      body();
      if (sum.bytes.size() > before)
        groups.emplace_back(op, summary_start + before, sum.bytes.size() - before);
    };
    group(mcap::kSchema, [&] {
      for (const auto& s : schemas) schema_record(sum, s);
    });
    group(mcap::kChannel, [&] {
      for (const auto& c : channels) channel_record(sum, c);
    });
    group(mcap::kStatistics, [&] {
      const auto sat = sum.begin_record(mcap::kStatistics);
      sum.u64(message_count);
      sum.u16(static_cast<std::uint16_t>(schemas.size()));
      sum.u32(static_cast<std::uint32_t>(channels.size()));
      sum.u32(0);  // attachments
      sum.u32(0);  // metadata
      sum.u32(static_cast<std::uint32_t>(chunk_indexes.size()));
      sum.u64(message_count ? first_time : 0);
      sum.u64(message_count ? last_time : 0);
      sum.u32(static_cast<std::uint32_t>(channels.size() * 10));
      for (const auto& c : channels) {
        sum.u16(c.id);
        sum.u64(channel_counts[c.id]);
      }
      sum.end_record(sat);
    });
    group(mcap::kChunkIndex, [&] {
      for (const auto& ci : chunk_indexes) {
        const auto cat = sum.begin_record(mcap::kChunkIndex);
        sum.u64(ci.start);
        sum.u64(ci.end);
        sum.u64(ci.offset);
        sum.u64(ci.length);
        sum.u32(static_cast<std::uint32_t>(ci.index_offsets.size() * 10));
        for (const auto& [ch, off] : ci.index_offsets) {
          sum.u16(ch);
          sum.u64(off);
        }
        sum.u64(ci.index_length);
        sum.str(ci.compression);
        sum.u64(ci.compressed_size);
        sum.u64(ci.uncompressed_size);
        sum.end_record(cat);
      }
    });
    const std::uint64_t summary_offset_start = summary_start + sum.bytes.size();
    for (const auto& [op, start, length] : groups) {
      const auto oat = sum.begin_record(mcap::kSummaryOffset);
      sum.u8(op);
      sum.u64(start);
      sum.u64(length);
      sum.end_record(oat);
    }
    // Footer: the summary CRC covers the summary and summary offset sections and the footer up to
    // (and including) summary_offset_start.
    sum.u8(mcap::kFooter);
    sum.u64(20);
    sum.u64(summary_start);
    sum.u64(summary_offset_start);
    sum.u32(mcap::crc32(sum.bytes));
    sum.raw(mcap::kMagic, sizeof mcap::kMagic);
    put(sum.bytes);
    if (::fsync(fd) != 0) io_error("fsync failed");
    if (::close(fd) != 0) {
      fd = -1;
      io_error("close failed");
    }
    fd = -1;
  }
};

BagWriter::BagWriter(std::filesystem::path path, BagWriterOptions options)
    : impl_(std::make_unique<Impl>()) {
  options.validate();
  impl_->path = std::move(path);
  impl_->opt = std::move(options);
  impl_->fd = ::open(impl_->path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (impl_->fd < 0) impl_->io_error("cannot create file");
  mcap::Out o;
  o.raw(mcap::kMagic, sizeof mcap::kMagic);
  const auto at = o.begin_record(mcap::kHeader);
  o.str("");  // profile: none of MCAP's well-known ones (ros2 requires ros2msg/ros2idl schemas)
  o.str(impl_->opt.library);
  o.end_record(at);
  try {
    impl_->put(o.bytes);
  } catch (...) {
    ::close(impl_->fd);
    throw;
  }
}

BagWriter::~BagWriter() {
  try {
    close();
  } catch (...) {  // NOLINT(bugprone-empty-catch): a destructor must not throw; close() reports
  }
  if (impl_ && impl_->fd >= 0) ::close(impl_->fd);
}

ChannelId BagWriter::add_channel(std::string_view topic, std::string_view dds_type_name,
                                 std::string_view idl_text, const QosDescription& qos) {
  std::lock_guard lock(impl_->mu);
  Impl& m = *impl_;
  m.check_usable();
  const std::string where =
      "bag " + m.path.string() + ": add_channel('" + std::string(topic) + "')";
  if (topic.empty()) throw InvalidArgument(where + ": topic is empty");
  if (dds_type_name.empty()) throw InvalidArgument(where + ": dds_type_name is empty");
  if (idl_text.empty())
    throw InvalidArgument(where + ": idl_text is empty (a recording must be self-describing)");
  for (const auto& c : m.channels) {
    if (c.topic == topic)
      throw InvalidArgument(where + ": topic already recorded as channel " + std::to_string(c.id));
  }
  if (m.channels.size() >= 0xffff) throw InvalidArgument(where + ": too many channels (65535)");
  if (m.opt.validate_schemas) {
    try {
      const auto reg = introspection::TypeRegistry::from_text(
          idl_text, "<schema of " + std::string(topic) + ">");
      reg.at(dds_type_name);
    } catch (const std::exception& e) {
      throw InvalidArgument(where + ": idl_text does not define '" + std::string(dds_type_name) +
                            "': " + e.what());
    }
  }
  mcap::Out o;
  std::uint16_t schema_id = 0;
  for (const auto& s : m.schemas) {
    if (s.name == dds_type_name && s.data == idl_text) schema_id = s.id;
  }
  if (schema_id == 0) {
    SchemaInfo s;
    s.id = static_cast<std::uint16_t>(m.schemas.size() + 1);
    s.name = std::string(dds_type_name);
    s.encoding = "omgidl";
    s.data = std::string(idl_text);
    schema_record(o, s);
    schema_id = s.id;
    m.schemas.push_back(std::move(s));
  }
  ChannelInfo c;
  c.id = static_cast<ChannelId>(m.channels.size() + 1);
  c.schema_id = schema_id;
  c.topic = std::string(topic);
  c.message_encoding = "cdr";
  c.metadata["dds_type_name"] = std::string(dds_type_name);
  if (!qos.profile.empty()) c.metadata["qos_profile"] = qos.profile;
  for (const auto& [k, v] : qos.values) c.metadata["qos." + k] = v;
  channel_record(o, c);
  m.put(o.bytes);
  m.channel_counts[c.id] = 0;
  m.channels.push_back(c);
  return c.id;
}

void BagWriter::write(ChannelId channel, Time log_time, Time publish_time,
                      std::span<const std::uint8_t> cdr, std::optional<std::uint32_t> sequence) {
  std::lock_guard lock(impl_->mu);
  Impl& m = *impl_;
  m.check_usable();
  if (channel == 0 || channel > m.channels.size()) {
    throw InvalidArgument("bag " + m.path.string() + ": write on unknown channel " +
                          std::to_string(channel));
  }
  if (log_time.ns < 0 || publish_time.ns < 0) {
    throw InvalidArgument("bag " + m.path.string() + ": negative time (log " +
                          std::to_string(log_time.ns) + " ns, publish " +
                          std::to_string(publish_time.ns) + " ns); MCAP times are unsigned");
  }
  const auto log_ns = static_cast<std::uint64_t>(log_time.ns);
  std::uint32_t seq = 0;
  if (sequence) {
    seq = *sequence;
  } else {
    seq = m.next_sequence[channel]++;
  }
  const std::uint64_t in_chunk = m.chunk.bytes.size();
  const auto at = m.chunk.begin_record(mcap::kMessage);
  m.chunk.u16(channel);
  m.chunk.u32(seq);
  m.chunk.u64(log_ns);
  m.chunk.u64(static_cast<std::uint64_t>(publish_time.ns));
  m.chunk.raw(cdr.data(), cdr.size());
  m.chunk.end_record(at);
  m.chunk_entries[channel].emplace_back(log_ns, in_chunk);
  if (!m.chunk_has_messages) {
    m.chunk_start = m.chunk_end = log_ns;
    m.chunk_has_messages = true;
  } else {
    m.chunk_start = std::min(m.chunk_start, log_ns);
    m.chunk_end = std::max(m.chunk_end, log_ns);
  }
  if (m.message_count == 0) {
    m.first_time = m.last_time = log_ns;
  } else {
    m.first_time = std::min(m.first_time, log_ns);
    m.last_time = std::max(m.last_time, log_ns);
  }
  ++m.message_count;
  ++m.channel_counts[channel];
  if (m.chunk.bytes.size() >= m.opt.chunk_size_bytes ||
      m.chunk_end - m.chunk_start >= static_cast<std::uint64_t>(m.opt.chunk_max_duration.count())) {
    m.flush_chunk();
  }
}

void BagWriter::flush() {
  std::lock_guard lock(impl_->mu);
  impl_->check_usable();
  impl_->flush_chunk();
}

void BagWriter::close() {
  std::lock_guard lock(impl_->mu);
  Impl& m = *impl_;
  if (m.closed || m.failed) return;
  m.closed = true;
  m.close_file();
}

WriterStats BagWriter::stats() const {
  std::lock_guard lock(impl_->mu);
  WriterStats s;
  s.messages = impl_->message_count;
  s.chunks = impl_->chunk_indexes.size();
  s.bytes_written = impl_->offset;
  return s;
}

const std::filesystem::path& BagWriter::path() const {
  return impl_->path;
}

}  // namespace encircle::bag
