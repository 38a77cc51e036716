#include "mcap_walk.hpp"

#include <zlib.h>

#include <cstring>
#include <set>

namespace encircle::bag::testing {

namespace {

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

std::uint32_t zcrc(const std::uint8_t* p, std::size_t n) {
  return static_cast<std::uint32_t>(::crc32(0L, p, static_cast<uInt>(n)));
}

/// Bounded little-endian cursor; `ok` turns false on any overrun.
struct Cur {
  const std::vector<std::uint8_t>& f;
  std::uint64_t pos;
  std::uint64_t end;
  bool ok = true;
  std::uint64_t get(int n) {
    if (!ok || end - pos < static_cast<std::uint64_t>(n) || pos > end) {
      ok = false;
      return 0;
    }
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i)
      v |= std::uint64_t{f[pos + static_cast<std::uint64_t>(i)]} << (8 * i);
    pos += static_cast<std::uint64_t>(n);
    return v;
  }
  std::uint8_t u8() { return static_cast<std::uint8_t>(get(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(get(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(get(4)); }
  std::uint64_t u64() { return get(8); }
  std::string str() {
    const std::uint32_t n = u32();
    if (!ok || end - pos < n) {
      ok = false;
      return "";
    }
    std::string s(reinterpret_cast<const char*>(f.data() + pos), n);
    pos += n;
    return s;
  }
};

}  // namespace

Walk walk_mcap(const std::vector<std::uint8_t>& f) {
  Walk w;
  auto problem = [&](const std::string& p) { w.problems.push_back(p); };
  if (f.size() < 16 || std::memcmp(f.data(), kMagic, 8) != 0 ||
      std::memcmp(f.data() + f.size() - 8, kMagic, 8) != 0) {
    problem("missing leading or trailing magic");
    return w;
  }
  const std::uint64_t footer = f.size() - 8 - 29;
  Cur ft{f, footer, f.size() - 8};
  if (ft.u8() != 0x02 || ft.u64() != 20) problem("no Footer record before the trailing magic");
  const std::uint64_t summary_start = ft.u64();
  const std::uint64_t summary_offset_start = ft.u64();
  const std::uint32_t summary_crc = ft.u32();
  w.summary_start = summary_start;
  if (summary_crc !=
      zcrc(f.data() + summary_start, static_cast<std::size_t>(footer + 25 - summary_start))) {
    problem("Footer summary_crc does not match zlib crc32 of summary .. summary_offset_start");
  }

  // Data section.
  std::uint64_t pos = 8;
  std::set<std::uint16_t> channels_seen;
  WalkChunk* last_chunk = nullptr;
  bool first = true;
  while (pos < summary_start) {
    Cur r{f, pos, summary_start};
    const std::uint8_t op = r.u8();
    const std::uint64_t len = r.u64();
    if (!r.ok || len > summary_start - r.pos) {
      problem("record at " + std::to_string(pos) + " runs past the data section");
      return w;
    }
    const std::uint64_t body = r.pos;
    const std::uint64_t next = body + len;
    if (first && op != 0x01) problem("first record is not Header");
    first = false;
    w.opcodes.push_back(op);
    Cur b{f, body, next};
    if (op == 0x03) {
      const std::uint16_t id = b.u16();
      b.str();
      w.schema_encodings[id] = b.str();
      const std::uint32_t n = b.u32();
      if (!b.ok || n != next - b.pos)
        problem("Schema data length mismatch at " + std::to_string(pos));
    } else if (op == 0x04) {
      const std::uint16_t id = b.u16();
      b.u16();
      w.channel_topics[id] = b.str();
      b.str();
      const std::uint32_t n = b.u32();
      if (!b.ok || n != next - b.pos)
        problem("Channel metadata length mismatch at " + std::to_string(pos));
      channels_seen.insert(id);
    } else if (op == 0x06) {
      WalkChunk c;
      c.offset = pos;
      c.end = next;
      c.index_end = next;
      c.start_time = b.u64();
      c.end_time = b.u64();
      const std::uint64_t usize = b.u64();
      const std::uint32_t crc = b.u32();
      c.compression = b.str();
      const std::uint64_t rlen = b.u64();
      c.records_start = b.pos;
      c.records_size = rlen;
      if (!b.ok || rlen != next - b.pos)
        problem("Chunk records length mismatch at " + std::to_string(pos));
      if (c.compression.empty()) {
        if (usize != rlen) problem("uncompressed chunk size mismatch at " + std::to_string(pos));
        if (crc != zcrc(f.data() + c.records_start, static_cast<std::size_t>(rlen))) {
          problem("chunk CRC differs from zlib crc32 at " + std::to_string(pos));
        }
        std::uint64_t min_t = ~0ull;
        std::uint64_t max_t = 0;
        std::uint64_t p = c.records_start;
        while (p < next) {
          Cur ir{f, p, next};
          const std::uint8_t iop = ir.u8();
          const std::uint64_t ilen = ir.u64();
          const std::uint64_t ibody = ir.pos;
          if (!ir.ok || ilen > next - ir.pos) {
            problem("record inside chunk at " + std::to_string(p) + " overruns");
            break;
          }
          if (iop == 0x05) {
            WalkMessage m;
            m.channel = ir.u16();
            m.sequence = ir.u32();
            m.log_time = ir.u64();
            m.publish_time = ir.u64();
            m.data.assign(f.begin() + static_cast<std::ptrdiff_t>(ir.pos),
                          f.begin() + static_cast<std::ptrdiff_t>(ir.pos + ilen - 22));
            if (!channels_seen.count(m.channel)) problem("message before its Channel record");
            min_t = std::min(min_t, m.log_time);
            max_t = std::max(max_t, m.log_time);
            c.messages.push_back(std::move(m));
          } else if (iop != 0x03 && iop != 0x04) {
            problem("record type " + std::to_string(iop) + " inside a chunk");
          }
          p = ibody + ilen;
        }
        if (!c.messages.empty() && (min_t != c.start_time || max_t != c.end_time)) {
          problem("chunk message_start/end_time differ from its messages at " +
                  std::to_string(pos));
        }
      }
      w.chunks.push_back(std::move(c));
      last_chunk = &w.chunks.back();
    } else if (op == 0x07) {
      if (!last_chunk) {
        problem("Message Index before any chunk");
      } else {
        last_chunk->index_end = next;
        b.u16();
        const std::uint32_t n = b.u32();
        if (!b.ok || n != next - b.pos || n % 16)
          problem("Message Index length mismatch at " + std::to_string(pos));
        for (std::uint32_t k = 0; k < n / 16 && last_chunk->compression.empty(); ++k) {
          const std::uint64_t t = b.u64();
          const std::uint64_t off = b.u64();
          Cur m{f, last_chunk->records_start + off, last_chunk->end};
          if (m.u8() != 0x05) {
            problem("Message Index offset does not point at a Message record");
            continue;
          }
          m.u64();
          m.u16();
          m.u32();
          if (m.u64() != t) problem("Message Index log_time differs from the message's");
        }
      }
    } else if (op == 0x0f) {
      w.data_end_offset = pos;
      const std::uint32_t crc = b.u32();
      if (crc != zcrc(f.data(), static_cast<std::size_t>(pos)))
        problem("Data End CRC differs from zlib crc32");
      if (next != summary_start) problem("Data End is not the last data section record");
    }
    pos = next;
  }
  if (w.opcodes.empty() || w.opcodes.back() != 0x0f)
    problem("data section does not end with Data End");

  // Summary section: grouped by opcode, with Summary Offsets describing each group.
  std::vector<std::uint8_t> summary_ops;
  std::map<std::uint8_t, std::pair<std::uint64_t, std::uint64_t>> groups;
  pos = summary_start;
  std::size_t chunk_index_count = 0;
  while (pos < summary_offset_start) {
    Cur r{f, pos, summary_offset_start};
    const std::uint8_t op = r.u8();
    const std::uint64_t len = r.u64();
    const std::uint64_t next = r.pos + len;
    if (!r.ok || next > summary_offset_start) {
      problem("summary record overruns");
      return w;
    }
    if (!summary_ops.empty() && summary_ops.back() != op && groups.count(op))
      problem("summary not grouped by opcode");
    if (!groups.count(op)) groups[op] = {pos, 0};
    groups[op].second = next - groups[op].first;
    summary_ops.push_back(op);
    Cur b{f, r.pos, next};
    if (op == 0x0b) {
      w.statistics_message_count = b.u64();
      b.u16();
      b.u32();
      b.u32();
      b.u32();
      const std::uint32_t chunk_count = b.u32();
      if (chunk_count != w.chunks.size())
        problem("Statistics chunk_count differs from the chunks found");
      b.u64();
      b.u64();
      const std::uint32_t n = b.u32();
      for (std::uint32_t k = 0; k < n / 10; ++k) {
        const std::uint16_t ch = b.u16();
        w.statistics_channel_counts[ch] = b.u64();
      }
      if (!b.ok) problem("Statistics record malformed");
    } else if (op == 0x08) {
      if (chunk_index_count >= w.chunks.size()) {
        problem("more Chunk Index records than chunks");
      } else {
        const WalkChunk& c = w.chunks[chunk_index_count];
        const std::uint64_t st = b.u64();
        const std::uint64_t et = b.u64();
        const std::uint64_t off = b.u64();
        const std::uint64_t clen = b.u64();
        if (st != c.start_time || et != c.end_time || off != c.offset || clen != c.end - c.offset) {
          problem("Chunk Index " + std::to_string(chunk_index_count) +
                  " does not describe its chunk");
        }
        const std::uint32_t n = b.u32();
        for (std::uint32_t k = 0; k < n / 10; ++k) {
          b.u16();
          const std::uint64_t mi = b.u64();
          if (mi < c.end || mi >= c.index_end || f[mi] != 0x07)
            problem("Chunk Index message index offset is wrong");
        }
        if (b.u64() != c.index_end - c.end) problem("Chunk Index message_index_length is wrong");
        if (b.str() != c.compression) problem("Chunk Index compression differs");
        if (b.u64() != c.records_size) problem("Chunk Index compressed_size differs");
        b.u64();
        if (!b.ok) problem("Chunk Index record malformed");
      }
      ++chunk_index_count;
    }
    pos = next;
  }
  if (chunk_index_count != w.chunks.size()) problem("a chunk has no Chunk Index");
  // Summary Offset records.
  std::size_t offsets = 0;
  while (pos < footer) {
    Cur r{f, pos, footer};
    const std::uint8_t op = r.u8();
    const std::uint64_t len = r.u64();
    if (op != 0x0e) problem("non Summary Offset record in the summary offset section");
    const std::uint8_t gop = r.u8();
    const std::uint64_t gstart = r.u64();
    const std::uint64_t glen = r.u64();
    if (!groups.count(gop) || groups[gop].first != gstart || groups[gop].second != glen) {
      problem("Summary Offset for opcode " + std::to_string(gop) + " is wrong");
    }
    ++offsets;
    pos = r.pos + len - 17;
  }
  if (offsets != groups.size()) problem("not every summary group has a Summary Offset");
  return w;
}

}  // namespace encircle::bag::testing
