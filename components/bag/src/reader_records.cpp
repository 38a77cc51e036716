// BagReader: Schema / Channel definitions, chunk and record parsing, loading one chunk.
#include "reader_impl.hpp"

#include <cstdio>

namespace encircle::bag {
namespace detail {

std::string hex32(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

std::string Definitions::add_schema(mcap::In& in) {
  SchemaInfo s;
  s.id = in.u16("schema id");
  s.name = in.str("schema name");
  s.encoding = in.str("schema encoding");
  s.data = in.str("schema data");
  if (s.id == 0)
    return "";  // "a Schema record with an id of zero is invalid and should be ignored"
  if (const SchemaInfo* old = schema(s.id)) {
    if (old->name != s.name || old->encoding != s.encoding || old->data != s.data) {
      return "schema " + std::to_string(s.id) + " redefined differently";
    }
    return "";
  }
  schemas_.push_back(std::move(s));
  return "";
}

std::string Definitions::add_channel(mcap::In& in) {
  ChannelInfo c;
  c.id = in.u16("channel id");
  c.schema_id = in.u16("channel schema id");
  c.topic = in.str("channel topic");
  c.message_encoding = in.str("channel message encoding");
  c.metadata = in.map_ss("channel metadata");
  if (const ChannelInfo* old = channel(c.id)) {
    if (old->topic != c.topic || old->schema_id != c.schema_id ||
        old->message_encoding != c.message_encoding || old->metadata != c.metadata) {
      return "channel " + std::to_string(c.id) + " redefined differently";
    }
    return "";
  }
  channels_.push_back(std::move(c));
  return "";
}

const SchemaInfo* Definitions::schema(std::uint16_t id) const {
  for (const auto& s : schemas_) {
    if (s.id == id) return &s;
  }
  return nullptr;
}

const ChannelInfo* Definitions::channel(std::uint16_t id) const {
  for (const auto& c : channels_) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

void Definitions::clear() {
  schemas_.clear();
  channels_.clear();
}

}  // namespace detail

using detail::hex32;
using detail::Msg;

std::string BagReader::Impl::parse_chunk(std::span<const std::uint8_t> content, ChunkRef& ref,
                                         LoadedChunk* out, bool register_definitions) {
  try {
    mcap::In in(content);
    ref.start = in.u64("message_start_time");
    ref.end = in.u64("message_end_time");
    ref.uncompressed_size = in.u64("uncompressed_size");
    const std::uint32_t crc = in.u32("uncompressed_crc");
    ref.compression = in.str("compression");
    ref.compressed_size = in.u64("records length");
    const auto payload = in.bytes(ref.compressed_size, "records");
    if (!out) return "";
    if (ref.compression.empty()) {
      if (ref.uncompressed_size != payload.size()) {
        return "uncompressed chunk holds " + std::to_string(payload.size()) +
               " bytes of records but says " + std::to_string(ref.uncompressed_size);
      }
      out->records.assign(payload.begin(), payload.end());
    } else if (ref.compression == "zstd") {
      const std::string err = mcap::zstd_decompress(payload, out->records, ref.uncompressed_size);
      if (!err.empty()) return err;
    } else {
      return "unsupported chunk compression '" + ref.compression +
             "' (this reader knows none and zstd)";
    }
    if (crc != 0) {
      const std::uint32_t got = mcap::crc32(out->records);
      if (got != crc)
        return "CRC mismatch (stored " + hex32(crc) + ", computed " + hex32(got) + ")";
    }
    return parse_records(*out, ref, register_definitions);
  } catch (const mcap::In::Truncated& t) {
    return "chunk record too short for its " + t.field;
  }
}

std::string BagReader::Impl::parse_records(LoadedChunk& out, ChunkRef& ref,
                                           bool register_definitions) {
  mcap::In in(out.records);
  ref.stats.clear();
  while (in.left() > 0) {
    const std::size_t at = in.pos();
    try {
      const std::uint8_t op = in.u8("opcode");
      const std::uint64_t len = in.u64("record length");
      if (len > in.left()) {
        return mcap::op_name(op) + " record at chunk offset " + std::to_string(at) + " needs " +
               std::to_string(len) + " bytes, only " + std::to_string(in.left()) +
               " remain in the chunk";
      }
      const auto body_start = in.pos();
      mcap::In rec(in.bytes(len, "record"));
      if (op == mcap::kMessage) {
        Msg m{};
        m.channel = rec.u16("message channel");
        m.sequence = rec.u32("message sequence");
        m.log_time = rec.u64("message log_time");
        m.publish_time = rec.u64("message publish_time");
        m.data_offset = body_start + rec.pos();
        m.data_size = rec.left();
        if (!defs.channel(m.channel)) {
          return "message at chunk offset " + std::to_string(at) + " is on unknown channel " +
                 std::to_string(m.channel);
        }
        ref.stats[m.channel].add(m.log_time);
        out.messages.push_back(m);
      } else if (op == mcap::kSchema || op == mcap::kChannel) {
        if (register_definitions) {
          const std::string err =
              op == mcap::kSchema ? defs.add_schema(rec) : defs.add_channel(rec);
          if (!err.empty()) return err;
        }
      }
      // Other records inside a chunk are not allowed by the spec; skipped.
    } catch (const mcap::In::Truncated& t) {
      return "record at chunk offset " + std::to_string(at) + " too short for its " + t.field;
    }
  }
  return "";
}

std::string BagReader::Impl::chunk_name(const ChunkRef& c) const {
  if (c.loose) return "Message record at byte " + std::to_string(c.offset);
  return "chunk #" + std::to_string(c.number) + " at byte " + std::to_string(c.offset);
}

std::optional<detail::LoadedChunk> BagReader::Impl::load(ChunkRef& ref) {
  LoadedChunk lc;
  std::string err;
  if (ref.offset > file.size() || ref.length > file.size() - ref.offset ||
      ref.length < mcap::kRecordHeader) {
    err = "extends beyond the end of the file";
  } else {
    const auto bytes = file.read_at(ref.offset, ref.length);
    mcap::In hdr(bytes);
    const std::uint8_t op = hdr.u8("opcode");
    const std::uint64_t len = hdr.u64("length");
    if (op != (ref.loose ? mcap::kMessage : mcap::kChunk)) {
      err = "expected a " + std::string(ref.loose ? "Message" : "Chunk") + " record, found " +
            mcap::op_name(op);
    } else if (len != ref.length - mcap::kRecordHeader) {
      err = "record length " + std::to_string(len) + " does not match the index (" +
            std::to_string(ref.length - mcap::kRecordHeader) + ")";
    } else if (ref.loose) {
      lc.records = bytes;  // the whole Message record, parsed like a one-record chunk
      err = parse_records(lc, ref, false);
    } else {
      err = parse_chunk(std::span<const std::uint8_t>(bytes).subspan(mcap::kRecordHeader), ref, &lc,
                        !summary);
    }
  }
  if (!err.empty()) {
    if (damaged_offsets.insert(ref.offset).second) report(ref.offset, chunk_name(ref) + ": " + err);
    return std::nullopt;
  }
  return lc;
}

}  // namespace encircle::bag
