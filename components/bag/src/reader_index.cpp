// BagReader: the indexed open (Footer -> summary -> Schema, Channel, Chunk Index and Message
// Index records).
#include "reader_impl.hpp"

#include <algorithm>

namespace encircle::bag {

using detail::ChannelStats;
using detail::hex32;

void BagReader::Impl::open() {
  if (file.size() < sizeof mcap::kMagic) {
    throw BagError("bag " + file.path().string() + ": not an MCAP file (" +
                       std::to_string(file.size()) + " bytes, shorter than the 8-byte magic)",
                   0);
  }
  const auto magic = file.read_at(0, sizeof mcap::kMagic);
  if (!std::equal(magic.begin(), magic.end(), mcap::kMagic)) {
    throw BagError("bag " + file.path().string() + ": not an MCAP file (bad magic at byte 0)", 0);
  }
  if (!read_summary()) linear_scan();
}

bool BagReader::Impl::read_summary() {
  const std::uint64_t tail = mcap::kFooterRecord + sizeof mcap::kMagic;
  if (file.size() < sizeof mcap::kMagic + tail) return false;
  const std::uint64_t footer_at = file.size() - tail;
  const auto f = file.read_at(footer_at, tail);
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
    report(footer_at, "Footer points outside the file (summary_start " + std::to_string(sum_start) +
                          "); reading by linear scan");
    return false;
  }
  const auto summary_bytes = file.read_at(sum_start, footer_at - sum_start);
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
        err = defs.add_schema(rec);
      } else if (op == mcap::kChannel) {
        err = defs.add_channel(rec);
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
        c.compressed_size = rec.u64("compressed file.size()");
        c.uncompressed_size = rec.u64("uncompressed file.size()");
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
        if (!defs.channel(ch))
          err = "Chunk Index names channel " + std::to_string(ch) + ", which the summary lacks";
      }
    }
  }
  if (!err.empty()) {
    report(sum_start, "summary damaged: " + err + "; reading by linear scan");
    defs.clear();
    chunks.clear();
    return false;
  }
  summary = true;
  summary_start = sum_start;
  for (auto& c : chunks) read_message_index(c);
  return true;
}

void BagReader::Impl::read_message_index(ChunkRef& c) {
  bool ok = !c.index_offsets.empty();
  std::map<std::uint16_t, ChannelStats> stats;
  for (const auto& [ch, off] : c.index_offsets) {
    if (!ok) break;
    if (off > file.size() || file.size() - off < mcap::kRecordHeader) {
      ok = false;
      break;
    }
    const auto h = file.read_at(off, mcap::kRecordHeader);
    mcap::In hi(h);
    const std::uint8_t op = hi.u8("opcode");
    const std::uint64_t len = hi.u64("length");
    if (op != mcap::kMessageIndex || len > file.size() - off - mcap::kRecordHeader || len < 6) {
      ok = false;
      break;
    }
    try {
      const auto body = file.read_at(off + mcap::kRecordHeader, len);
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

bool BagReader::Impl::read_header() {
  if (file.size() < sizeof mcap::kMagic + mcap::kRecordHeader) return false;
  const auto h = file.read_at(8, mcap::kRecordHeader);
  mcap::In hi(h);
  if (hi.u8("opcode") != mcap::kHeader) return false;
  const std::uint64_t len = hi.u64("length");
  if (len > file.size() - 8 - mcap::kRecordHeader) return false;
  try {
    const auto body = file.read_at(8 + mcap::kRecordHeader, len);
    mcap::In in(body);
    profile = in.str("profile");
    library = in.str("library");
  } catch (const mcap::In::Truncated&) {
    return false;
  }
  return true;
}

}  // namespace encircle::bag
