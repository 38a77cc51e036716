// BagReader: MCAP reader with an indexed path (Footer -> summary: Schema, Channel, Chunk Index,
// Message Index records) and a linear recovery scan for files without a valid summary. Every
// read is bounds-checked against the file size; damage is reported with its byte offset.
#include "encircle/bag/bag_reader.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <queue>
#include <tuple>

#include "mcap.hpp"

namespace encircle::bag {

std::string ChannelInfo::dds_type_name() const {
  auto it = metadata.find("dds_type_name");
  return it == metadata.end() ? std::string() : it->second;
}

std::string ChannelInfo::qos_profile() const {
  auto it = metadata.find("qos_profile");
  return it == metadata.end() ? std::string() : it->second;
}

namespace {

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

std::string hex32(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

}  // namespace

struct BagReader::Impl {
  std::filesystem::path path;
  BagReaderOptions opt;
  int fd = -1;
  std::uint64_t size = 0;
  std::string library;
  std::string profile;
  std::vector<SchemaInfo> schemas;
  std::vector<ChannelInfo> channels;
  std::vector<ChunkRef> chunks;
  std::vector<Damage> damage;
  std::set<std::uint64_t> damaged_offsets;
  bool summary = false;
  std::uint64_t summary_start = 0;
  std::optional<std::uint64_t> data_end_offset;

  ~Impl() {
    if (fd >= 0) ::close(fd);
  }

  std::string where(std::uint64_t off) const {
    return path.string() + " at byte " + std::to_string(off);
  }

  void report(std::uint64_t off, const std::string& what) {
    if (opt.strict) throw BagError("bag " + path.string() + ": " + what, off);
    damage.push_back(Damage{off, what});
  }

  std::vector<std::uint8_t> read_at(std::uint64_t off, std::uint64_t n) const {
    if (off > size || n > size - off) {
      throw BagError("bag " + where(off) + ": read of " + std::to_string(n) +
                         " bytes beyond the end of the file",
                     off);
    }
    std::vector<std::uint8_t> out(static_cast<std::size_t>(n));
    std::size_t done = 0;
    while (done < n) {
      const ssize_t r =
          ::pread(fd, out.data() + done, out.size() - done, static_cast<off_t>(off + done));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) {
        throw BagError("bag " + where(off + done) + ": read failed: " +
                           (r == 0 ? "unexpected end of file" : std::strerror(errno)),
                       off + done);
      }
      done += static_cast<std::size_t>(r);
    }
    return out;
  }

  const ChannelInfo* channel(std::uint16_t id) const {
    for (const auto& c : channels) {
      if (c.id == id) return &c;
    }
    return nullptr;
  }
  const SchemaInfo* schema(std::uint16_t id) const {
    for (const auto& s : schemas) {
      if (s.id == id) return &s;
    }
    return nullptr;
  }

  /// Registers a Schema record; "" on success or why it conflicts.
  std::string add_schema(mcap::In& in) {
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
    schemas.push_back(std::move(s));
    return "";
  }
  std::string add_channel(mcap::In& in) {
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
    channels.push_back(std::move(c));
    return "";
  }

  // ---- chunks ----------------------------------------------------------------------------

  /// Parses a Chunk record's content into `ref` (header fields) and, when `out` is given, its
  /// decompressed, CRC-checked records. Returns "" or what is wrong.
  std::string parse_chunk(std::span<const std::uint8_t> content, ChunkRef& ref, LoadedChunk* out,
                          bool register_definitions) {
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

  std::string parse_records(LoadedChunk& out, ChunkRef& ref, bool register_definitions) {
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
          if (!channel(m.channel)) {
            return "message at chunk offset " + std::to_string(at) + " is on unknown channel " +
                   std::to_string(m.channel);
          }
          ref.stats[m.channel].add(m.log_time);
          out.messages.push_back(m);
        } else if (op == mcap::kSchema || op == mcap::kChannel) {
          if (register_definitions) {
            const std::string err = op == mcap::kSchema ? add_schema(rec) : add_channel(rec);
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

  std::string chunk_name(const ChunkRef& c) const {
    if (c.loose) return "Message record at byte " + std::to_string(c.offset);
    return "chunk #" + std::to_string(c.number) + " at byte " + std::to_string(c.offset);
  }

  /// Reads and checks one chunk (or loose message). Returns nullopt and reports if damaged.
  std::optional<LoadedChunk> load(ChunkRef& ref) {
    LoadedChunk lc;
    std::string err;
    if (ref.offset > size || ref.length > size - ref.offset || ref.length < mcap::kRecordHeader) {
      err = "extends beyond the end of the file";
    } else {
      const auto bytes = read_at(ref.offset, ref.length);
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
        err = parse_chunk(std::span<const std::uint8_t>(bytes).subspan(mcap::kRecordHeader), ref,
                          &lc, !summary);
      }
    }
    if (!err.empty()) {
      if (damaged_offsets.insert(ref.offset).second)
        report(ref.offset, chunk_name(ref) + ": " + err);
      return std::nullopt;
    }
    return lc;
  }

  // ---- opening ---------------------------------------------------------------------------

  void open() {
    fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw BagError("bag " + path.string() + ": cannot open: " + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd, &st) != 0)
      throw BagError("bag " + path.string() + ": cannot stat: " + std::strerror(errno));
    size = static_cast<std::uint64_t>(st.st_size);
    if (size < sizeof mcap::kMagic) {
      throw BagError("bag " + path.string() + ": not an MCAP file (" + std::to_string(size) +
                         " bytes, shorter than the 8-byte magic)",
                     0);
    }
    const auto magic = read_at(0, sizeof mcap::kMagic);
    if (!std::equal(magic.begin(), magic.end(), mcap::kMagic)) {
      throw BagError("bag " + path.string() + ": not an MCAP file (bad magic at byte 0)", 0);
    }
    if (!read_summary()) linear_scan();
  }

  /// The indexed open: Footer, summary CRC, Schema / Channel / Chunk Index records. Returns false
  /// (having cleared what it read) when the file has no usable summary.
  bool read_summary() {
    const std::uint64_t tail = mcap::kFooterRecord + sizeof mcap::kMagic;
    if (size < sizeof mcap::kMagic + tail) return false;
    const std::uint64_t footer_at = size - tail;
    const auto f = read_at(footer_at, tail);
    if (!std::equal(f.end() - 8, f.end(), mcap::kMagic))
      return false;  // no trailing magic: cut or still recording
    mcap::In in(f);
    if (in.u8("opcode") != mcap::kFooter || in.u64("length") != 20) return false;
    const std::uint64_t sum_start = in.u64("summary_start");
    const std::uint64_t sum_offset_start = in.u64("summary_offset_start");
    const std::uint32_t sum_crc = in.u32("summary_crc");
    if (!read_header()) return false;
    if (sum_start == 0) return false;  // a valid file without a summary: scan it
    if (sum_start < sizeof mcap::kMagic || sum_start > footer_at ||
        (sum_offset_start != 0 && (sum_offset_start < sum_start || sum_offset_start > footer_at))) {
      report(footer_at, "Footer points outside the file (summary_start " +
                            std::to_string(sum_start) + "); reading by linear scan");
      return false;
    }
    const auto summary_bytes = read_at(sum_start, footer_at - sum_start);
    if (sum_crc != 0) {
      std::uint32_t crc = mcap::crc32(summary_bytes);
      crc = mcap::crc32_update(crc, f.data(), 1 + 8 + 8 + 8);
      if (crc != sum_crc) {
        report(sum_start, "summary CRC mismatch (stored " + hex32(sum_crc) + ", computed " +
                              hex32(crc) + "); reading by linear scan");
        return false;
      }
    }
    const std::uint64_t summary_end = sum_offset_start ? sum_offset_start : footer_at;
    mcap::In s(std::span<const std::uint8_t>(summary_bytes)
                   .first(static_cast<std::size_t>(summary_end - sum_start)));
    std::string err;
    try {
      while (s.left() > 0 && err.empty()) {
        const std::size_t at = s.pos();
        const std::uint8_t op = s.u8("opcode");
        const std::uint64_t len = s.u64("record length");
        mcap::In rec(s.bytes(len, "summary record"));
        if (op == mcap::kSchema) {
          err = add_schema(rec);
        } else if (op == mcap::kChannel) {
          err = add_channel(rec);
        } else if (op == mcap::kChunkIndex) {
          ChunkRef c;
          c.number = chunks.size();
          c.start = rec.u64("chunk index start");
          c.end = rec.u64("chunk index end");
          c.offset = rec.u64("chunk index offset");
          c.length = rec.u64("chunk index length");
          {
            const std::uint32_t n = rec.u32("message index offsets");
            mcap::In m(rec.bytes(n, "message index offsets"));
            while (m.left() > 0) {
              const std::uint16_t ch = m.u16("message index channel");
              c.index_offsets[ch] = m.u64("message index offset");
            }
          }
          rec.u64("message index length");
          c.compression = rec.str("compression");
          c.compressed_size = rec.u64("compressed size");
          c.uncompressed_size = rec.u64("uncompressed size");
          if (c.offset < sizeof mcap::kMagic || c.length > sum_start ||
              c.offset > sum_start - c.length) {
            err = "Chunk Index at summary byte " + std::to_string(sum_start + at) +
                  " points outside the data section";
          }
          chunks.push_back(std::move(c));
        }
      }
    } catch (const mcap::In::Truncated& t) {
      err = "summary record too short for its " + t.field;
    }
    if (err.empty()) {
      for (const auto& c : chunks) {
        for (const auto& [ch, off] : c.index_offsets) {
          (void)off;
          if (!channel(ch))
            err = "Chunk Index names channel " + std::to_string(ch) + ", which the summary lacks";
        }
      }
    }
    if (!err.empty()) {
      report(sum_start, "summary damaged: " + err + "; reading by linear scan");
      schemas.clear();
      channels.clear();
      chunks.clear();
      return false;
    }
    summary = true;
    summary_start = sum_start;
    for (auto& c : chunks) read_message_index(c);
    return true;
  }

  /// Per-channel counts and times of a chunk from its Message Index records; loads the chunk
  /// when they are missing or inconsistent.
  void read_message_index(ChunkRef& c) {
    bool ok = !c.index_offsets.empty();
    std::map<std::uint16_t, ChannelStats> stats;
    for (const auto& [ch, off] : c.index_offsets) {
      if (!ok) break;
      if (off > size || size - off < mcap::kRecordHeader) {
        ok = false;
        break;
      }
      const auto h = read_at(off, mcap::kRecordHeader);
      mcap::In hi(h);
      const std::uint8_t op = hi.u8("opcode");
      const std::uint64_t len = hi.u64("length");
      if (op != mcap::kMessageIndex || len > size - off - mcap::kRecordHeader || len < 6) {
        ok = false;
        break;
      }
      try {
        const auto body = read_at(off + mcap::kRecordHeader, len);
        mcap::In in(body);
        if (in.u16("channel") != ch) {
          ok = false;
          break;
        }
        const std::uint32_t n = in.u32("entries");
        mcap::In e(in.bytes(n, "entries"));
        if (n % 16 != 0) ok = false;
        while (ok && e.left() >= 16) {
          const std::uint64_t t = e.u64("log_time");
          const std::uint64_t o = e.u64("offset");
          if (t < c.start || t > c.end || o >= c.uncompressed_size) ok = false;
          stats[ch].add(t);
        }
      } catch (const mcap::In::Truncated&) {
        ok = false;
      }
    }
    if (ok) {
      c.stats = std::move(stats);
      return;
    }
    load(c);  // fills c.stats, or reports the chunk as damaged
  }

  bool read_header() {
    if (size < sizeof mcap::kMagic + mcap::kRecordHeader) return false;
    const auto h = read_at(8, mcap::kRecordHeader);
    mcap::In hi(h);
    if (hi.u8("opcode") != mcap::kHeader) return false;
    const std::uint64_t len = hi.u64("length");
    if (len > size - 8 - mcap::kRecordHeader) return false;
    try {
      const auto body = read_at(8 + mcap::kRecordHeader, len);
      mcap::In in(body);
      profile = in.str("profile");
      library = in.str("library");
    } catch (const mcap::In::Truncated&) {
      return false;
    }
    return true;
  }

  /// Recovery: walks the records from the start; every complete, intact chunk is kept.
  void linear_scan() {
    summary = false;
    std::uint64_t pos = sizeof mcap::kMagic;
    std::size_t chunk_number = 0;
    for (;;) {
      if (pos == size) {
        report(pos, "file ends at byte " + std::to_string(pos) +
                        " without Data End or Footer: the recording was interrupted; everything "
                        "before was recovered");
        return;
      }
      if (size - pos < mcap::kRecordHeader) {
        report(pos, "truncated record header at byte " + std::to_string(pos) + " (file ends " +
                        std::to_string(size - pos) +
                        " bytes later); everything before was recovered");
        return;
      }
      const auto h = read_at(pos, mcap::kRecordHeader);
      mcap::In hi(h);
      const std::uint8_t op = hi.u8("opcode");
      const std::uint64_t len = hi.u64("length");
      if (op == 0) {
        report(pos, "invalid opcode 0x00 at byte " + std::to_string(pos) +
                        ": the file is damaged from here on");
        return;
      }
      if (len > size - pos - mcap::kRecordHeader) {
        report(pos, "truncated " + mcap::op_name(op) + " record at byte " + std::to_string(pos) +
                        ": needs " + std::to_string(len) + " bytes, only " +
                        std::to_string(size - pos - mcap::kRecordHeader) +
                        " remain; everything before was recovered");
        return;
      }
      if (pos == sizeof mcap::kMagic && op != mcap::kHeader) {
        report(pos, "the first record is " + mcap::op_name(op) + ", not Header");
        return;
      }
      const std::uint64_t body = pos + mcap::kRecordHeader;
      const std::uint64_t next = body + len;
      std::string err;
      switch (op) {
        case mcap::kHeader: {
          const auto b = read_at(body, len);
          mcap::In in(b);
          try {
            profile = in.str("profile");
            library = in.str("library");
          } catch (const mcap::In::Truncated& t) {
            err = "Header record too short for its " + t.field;
          }
          break;
        }
        case mcap::kSchema:
        case mcap::kChannel: {
          const auto b = read_at(body, len);
          mcap::In in(b);
          try {
            err = op == mcap::kSchema ? add_schema(in) : add_channel(in);
          } catch (const mcap::In::Truncated& t) {
            err = mcap::op_name(op) + " record too short for its " + t.field;
          }
          break;
        }
        case mcap::kMessage: {
          ChunkRef c;
          c.loose = true;
          c.offset = pos;
          c.length = next - pos;
          if (auto lc = load(c)) {
            c.start = c.end = lc->messages.front().log_time;
            chunks.push_back(std::move(c));
          }
          break;
        }
        case mcap::kChunk: {
          ChunkRef c;
          c.number = chunk_number++;
          c.offset = pos;
          c.length = next - pos;
          if (load(c)) chunks.push_back(std::move(c));
          break;
        }
        case mcap::kDataEnd:
          data_end_offset = pos;
          break;
        default:
          break;  // Message Index, Attachment, Metadata, unknown opcodes: skipped
      }
      if (!err.empty())
        report(pos, mcap::op_name(op) + " record at byte " + std::to_string(pos) + ": " + err);
      if (op == mcap::kDataEnd || op == mcap::kFooter) {
        if (op == mcap::kDataEnd && !footer_valid()) {
          report(next, "the data section is complete (Data End at byte " + std::to_string(pos) +
                           ") but the summary or footer after it is missing or damaged; every "
                           "message was recovered");
        }
        return;
      }
      pos = next;
    }
  }

  bool footer_valid() const {
    const std::uint64_t tail = mcap::kFooterRecord + sizeof mcap::kMagic;
    if (size < tail + 8) return false;
    const auto f = read_at(size - tail, tail);
    return f[0] == mcap::kFooter && std::equal(f.end() - 8, f.end(), mcap::kMagic);
  }
};

// ---- cursor ------------------------------------------------------------------------------

struct MessageCursor::Impl {
  BagReader::Impl* r = nullptr;
  MessageFilter filter;
  std::set<std::uint16_t> wanted;  // empty: all
  std::vector<std::size_t> order;  // chunk indexes by (start, offset)
  std::size_t next_chunk = 0;
  std::size_t loaded = 0;
  struct Live {
    std::shared_ptr<LoadedChunk> chunk;
    std::size_t rank;  // load order: ties in log time come out in file order
    std::size_t index;
  };
  struct Later {
    bool operator()(const Live& a, const Live& b) const {
      const auto& ma = a.chunk->messages[a.index];
      const auto& mb = b.chunk->messages[b.index];
      return std::tie(ma.log_time, a.rank, a.index) > std::tie(mb.log_time, b.rank, b.index);
    }
  };
  std::priority_queue<Live, std::vector<Live>, Later> heap;

  bool keep(const Msg& m) const {
    if (!wanted.empty() && !wanted.count(m.channel)) return false;
    if (filter.start &&
        m.log_time < static_cast<std::uint64_t>(std::max<std::int64_t>(filter.start->ns, 0)))
      return false;
    if (filter.end &&
        (filter.end->ns <= 0 || m.log_time >= static_cast<std::uint64_t>(filter.end->ns)))
      return false;
    return true;
  }

  std::uint64_t top_time() const { return heap.top().chunk->messages[heap.top().index].log_time; }

  void load_next() {
    ChunkRef& ref = r->chunks[order[next_chunk++]];
    auto lc = r->load(ref);
    if (!lc) return;
    auto chunk = std::make_shared<LoadedChunk>(std::move(*lc));
    auto& msgs = chunk->messages;
    msgs.erase(std::remove_if(msgs.begin(), msgs.end(), [&](const Msg& m) { return !keep(m); }),
               msgs.end());
    std::stable_sort(msgs.begin(), msgs.end(),
                     [](const Msg& a, const Msg& b) { return a.log_time < b.log_time; });
    if (!msgs.empty()) heap.push(Live{std::move(chunk), loaded++, 0});
  }

  std::optional<BagMessage> next() {
    for (;;) {
      while (next_chunk < order.size() &&
             (heap.empty() || r->chunks[order[next_chunk]].start <= top_time())) {
        load_next();
      }
      if (heap.empty()) return std::nullopt;
      Live top = heap.top();
      heap.pop();
      const Msg& m = top.chunk->messages[top.index];
      BagMessage out;
      out.channel_id = m.channel;
      out.sequence = m.sequence;
      out.log_time = Time::from_ns(static_cast<std::int64_t>(m.log_time));
      out.publish_time = Time::from_ns(static_cast<std::int64_t>(m.publish_time));
      const auto* b = top.chunk->records.data() + m.data_offset;
      out.data.assign(b, b + m.data_size);
      if (++top.index < top.chunk->messages.size()) heap.push(std::move(top));
      return out;
    }
  }
};

MessageCursor::MessageCursor(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MessageCursor::~MessageCursor() = default;
MessageCursor::MessageCursor(MessageCursor&&) noexcept = default;
MessageCursor& MessageCursor::operator=(MessageCursor&&) noexcept = default;
std::optional<BagMessage> MessageCursor::next() {
  return impl_->next();
}

// ---- reader ------------------------------------------------------------------------------

BagReader::BagReader(std::filesystem::path path, BagReaderOptions options)
    : impl_(std::make_unique<Impl>()) {
  impl_->path = std::move(path);
  impl_->opt = options;
  impl_->open();
}

BagReader::~BagReader() = default;

const std::vector<SchemaInfo>& BagReader::schemas() const {
  return impl_->schemas;
}
const std::vector<ChannelInfo>& BagReader::channels() const {
  return impl_->channels;
}
const SchemaInfo* BagReader::schema(std::uint16_t id) const {
  return impl_->schema(id);
}
const ChannelInfo* BagReader::channel(ChannelId id) const {
  return impl_->channel(id);
}
const SchemaInfo* BagReader::schema_of(const ChannelInfo& c) const {
  return impl_->schema(c.schema_id);
}
const ChannelInfo* BagReader::channel_for(const std::string& topic) const {
  for (const auto& c : impl_->channels) {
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
  info.path = m.path;
  info.file_size = m.size;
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
  for (const auto& c : m.channels) {
    TopicInfo& t = topics[c.topic];
    t.topic = c.topic;
    if (t.dds_type_name.empty()) t.dds_type_name = c.dds_type_name();
    if (t.dds_type_name.empty()) {
      if (const SchemaInfo* s = m.schema(c.schema_id)) t.dds_type_name = s->name;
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

std::string format_info(const BagInfo& info) {
  auto seconds = [](Time t) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%lld.%09lld s", static_cast<long long>(t.ns / 1'000'000'000),
                  static_cast<long long>(t.ns % 1'000'000'000));
    return std::string(buf);
  };
  char buf[256];
  std::string out;
  auto line = [&](const char* key, const std::string& value) {
    std::snprintf(buf, sizeof buf, "%-13s%s\n", key, value.c_str());
    out += buf;
  };
  line("path:", info.path.string());
  std::snprintf(buf, sizeof buf, "%.3f MB", static_cast<double>(info.file_size) / 1e6);
  line("size:", buf);
  line("library:", info.library.empty() ? std::string("(none)") : info.library);
  line("indexed:", info.has_summary ? "yes (summary)"
                                    : "no: read by linear scan (interrupted or damaged recording)");
  std::snprintf(buf, sizeof buf, "%.3f s", to_seconds(info.duration));
  line("duration:", buf);
  line("start:", seconds(info.start));
  line("end:", seconds(info.end));
  line("messages:", std::to_string(info.message_count));
  std::snprintf(buf, sizeof buf, "%llu (%s), %.3f MB of records",
                static_cast<unsigned long long>(info.chunk_count), info.compression.c_str(),
                static_cast<double>(info.uncompressed_bytes) / 1e6);
  line("chunks:", buf);
  out += "topics:\n";
  for (const auto& t : info.topics) {
    std::snprintf(buf, sizeof buf, "  %-40s %8llu msgs %9.3f Hz  %s", t.topic.c_str(),
                  static_cast<unsigned long long>(t.message_count), t.rate_hz,
                  t.dds_type_name.c_str());
    out += buf;
    if (!t.qos_profile.empty()) out += "  [" + t.qos_profile + "]";
    out += "\n";
  }
  if (!info.damage.empty()) {
    out += "damage:\n";
    for (const auto& d : info.damage)
      out += "  at byte " + std::to_string(d.offset) + ": " + d.what + "\n";
  }
  return out;
}

MessageCursor BagReader::messages(const MessageFilter& filter) {
  auto c = std::make_unique<MessageCursor::Impl>();
  c->r = impl_.get();
  c->filter = filter;
  if (!filter.topics.empty()) {
    for (const auto& ch : impl_->channels) {
      if (filter.topics.count(ch.topic)) c->wanted.insert(ch.id);
    }
    if (c->wanted.empty()) return MessageCursor(std::move(c));  // no such topic: nothing to read
  }
  for (std::size_t i = 0; i < impl_->chunks.size(); ++i) {
    const ChunkRef& ref = impl_->chunks[i];
    if (impl_->damaged_offsets.count(ref.offset)) continue;
    if (filter.end && filter.end->ns >= 0 &&
        ref.start >= static_cast<std::uint64_t>(filter.end->ns))
      continue;
    if (filter.start && filter.start->ns > 0 &&
        ref.end < static_cast<std::uint64_t>(filter.start->ns))
      continue;
    if (!c->wanted.empty() && !ref.stats.empty()) {
      bool any = false;
      for (const auto& [ch, s] : ref.stats) any = any || c->wanted.count(ch);
      if (!any) continue;
    }
    c->order.push_back(i);
  }
  std::stable_sort(c->order.begin(), c->order.end(), [&](std::size_t a, std::size_t b) {
    return std::tie(impl_->chunks[a].start, impl_->chunks[a].offset) <
           std::tie(impl_->chunks[b].start, impl_->chunks[b].offset);
  });
  return MessageCursor(std::move(c));
}

std::vector<Damage> BagReader::verify() {
  Impl& m = *impl_;
  for (auto& c : m.chunks) {
    if (!m.damaged_offsets.count(c.offset)) m.load(c);
  }
  // The Data End record's CRC covers every byte before it.
  std::optional<std::uint64_t> de = m.data_end_offset;
  if (!de && m.summary && m.summary_start >= sizeof mcap::kMagic + 13) de = m.summary_start - 13;
  if (de && *de + 13 <= m.size) {
    const auto rec = m.read_at(*de, 13);
    mcap::In in(rec);
    if (in.u8("opcode") == mcap::kDataEnd && in.u64("length") == 4) {
      const std::uint32_t stored = in.u32("data_section_crc");
      if (stored != 0) {
        std::uint32_t crc = 0;
        constexpr std::uint64_t kBlock = 1 << 20;
        for (std::uint64_t off = 0; off < *de; off += kBlock) {
          const auto b = m.read_at(off, std::min(kBlock, *de - off));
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
