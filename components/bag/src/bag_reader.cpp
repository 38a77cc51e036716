// BagReader: MCAP reader with an indexed path (Footer -> summary: Schema, Channel, Chunk Index,
// Message Index records) and a linear recovery scan for files without a valid summary. Every
// read is bounds-checked against the file size; damage is reported with its byte offset. The
// units are listed in reader_impl.hpp; this file holds the public API, info() and verify().
#include "encircle/bag/bag_reader.hpp"

#include <algorithm>

#include "reader_impl.hpp"

namespace encircle::bag {

using detail::ChannelStats;
using detail::hex32;

std::string ChannelInfo::dds_type_name() const {
  auto it = metadata.find("dds_type_name");
  return it == metadata.end() ? std::string() : it->second;
}

std::string ChannelInfo::qos_profile() const {
  auto it = metadata.find("qos_profile");
  return it == metadata.end() ? std::string() : it->second;
}

BagReader::Impl::Impl(std::filesystem::path path, BagReaderOptions options)
    : file(std::move(path)), opt(options) {}

void BagReader::Impl::report(std::uint64_t off, const std::string& what) {
  if (opt.strict) throw BagError("bag " + file.path().string() + ": " + what, off);
  damage.push_back(Damage{off, what});
}

BagReader::BagReader(std::filesystem::path path, BagReaderOptions options)
    : impl_(std::make_unique<Impl>(std::move(path), options)) {
  impl_->open();
}

BagReader::~BagReader() = default;

const std::vector<SchemaInfo>& BagReader::schemas() const {
  return impl_->defs.schemas();
}
const std::vector<ChannelInfo>& BagReader::channels() const {
  return impl_->defs.channels();
}
const SchemaInfo* BagReader::schema(std::uint16_t id) const {
  return impl_->defs.schema(id);
}
const ChannelInfo* BagReader::channel(ChannelId id) const {
  return impl_->defs.channel(id);
}
const SchemaInfo* BagReader::schema_of(const ChannelInfo& c) const {
  return impl_->defs.schema(c.schema_id);
}
const ChannelInfo* BagReader::channel_for(const std::string& topic) const {
  for (const auto& c : impl_->defs.channels()) {
    if (c.topic == topic) return &c;
  }
  return nullptr;
}
bool BagReader::has_summary() const {
  return impl_->summary;
}
const std::vector<Damage>& BagReader::damage() const {
  return impl_->damage;
}

BagInfo BagReader::info() const {
  const Impl& m = *impl_;
  BagInfo info;
  info.path = m.file.path();
  info.file_size = m.file.size();
  info.library = m.library;
  info.profile = m.profile;
  info.has_summary = m.summary;
  info.damage = m.damage;
  std::map<std::uint16_t, ChannelStats> per_channel;
  std::set<std::string> compressions;
  for (const auto& c : m.chunks) {
    if (m.damaged_offsets.count(c.offset)) continue;
    if (!c.loose) {
      ++info.chunk_count;
      info.uncompressed_bytes += c.uncompressed_size;
      compressions.insert(c.compression.empty() ? "none" : c.compression);
    }
    for (const auto& [ch, s] : c.stats) per_channel[ch].merge(s);
  }
  info.compression = compressions.empty()       ? "none"
                     : compressions.size() == 1 ? *compressions.begin()
                                                : "mixed";
  ChannelStats all;
  std::map<std::string, TopicInfo> topics;
  std::map<std::string, ChannelStats> topic_stats;
  for (const auto& c : m.defs.channels()) {
    TopicInfo& t = topics[c.topic];
    t.topic = c.topic;
    if (t.dds_type_name.empty()) t.dds_type_name = c.dds_type_name();
    if (t.dds_type_name.empty()) {
      if (const SchemaInfo* s = m.defs.schema(c.schema_id)) t.dds_type_name = s->name;
    }
    if (t.qos_profile.empty()) t.qos_profile = c.qos_profile();
    if (auto it = per_channel.find(c.id); it != per_channel.end()) {
      topic_stats[c.topic].merge(it->second);
      all.merge(it->second);
    }
  }
  for (auto& [name, t] : topics) {
    const ChannelStats& s = topic_stats[name];
    t.message_count = s.count;
    t.first_log_time = Time::from_ns(static_cast<std::int64_t>(s.first));
    t.last_log_time = Time::from_ns(static_cast<std::int64_t>(s.last));
    if (t.message_count >= 2 && t.last_log_time > t.first_log_time) {
      t.rate_hz =
          static_cast<double>(t.message_count - 1) / to_seconds(t.last_log_time - t.first_log_time);
    }
    info.topics.push_back(t);
  }
  info.message_count = all.count;
  info.start = Time::from_ns(static_cast<std::int64_t>(all.first));
  info.end = Time::from_ns(static_cast<std::int64_t>(all.last));
  info.duration = info.end - info.start;
  return info;
}

std::vector<Damage> BagReader::verify() {
  Impl& m = *impl_;
  for (auto& c : m.chunks) {
    if (!m.damaged_offsets.count(c.offset)) m.load(c);
  }
  // The Data End record's CRC covers every byte before it.
  std::optional<std::uint64_t> de = m.data_end_offset;
  if (!de && m.summary && m.summary_start >= sizeof mcap::kMagic + 13) de = m.summary_start - 13;
  if (de && *de + 13 <= m.file.size()) {
    const auto rec = m.file.read_at(*de, 13);
    mcap::In in(rec);
    if (in.u8("opcode") == mcap::kDataEnd && in.u64("length") == 4) {
      const std::uint32_t stored = in.u32("data_section_crc");
      if (stored != 0) {
        std::uint32_t crc = 0;
        constexpr std::uint64_t kBlock = 1 << 20;
        for (std::uint64_t off = 0; off < *de; off += kBlock) {
          const auto b = m.file.read_at(off, std::min(kBlock, *de - off));
          crc = mcap::crc32_update(crc, b.data(), b.size());
        }
        if (crc != stored) {
          m.report(*de, "data section CRC mismatch (Data End stores " + hex32(stored) +
                            ", computed " + hex32(crc) + ")");
        }
      }
    }
  }
  return m.damage;
}

}  // namespace encircle::bag
