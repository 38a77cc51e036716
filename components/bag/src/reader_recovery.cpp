// BagReader: recovery of a file without a usable summary (the recorder died, the file was cut):
// a linear scan that keeps every complete, intact chunk before the damage.
#include "reader_impl.hpp"

namespace encircle::bag {

void BagReader::Impl::linear_scan() {
  summary = false;
  std::uint64_t pos = sizeof mcap::kMagic;
  std::size_t chunk_number = 0;
  for (;;) {
    if (pos == file.size()) {
      report(pos, "file ends at byte " + std::to_string(pos) +
                      " without Data End or Footer: the recording was interrupted; everything "
                      "before was recovered");
      return;
    }
    if (file.size() - pos < mcap::kRecordHeader) {
      report(pos, "truncated record header at byte " + std::to_string(pos) + " (file ends " +
                      std::to_string(file.size() - pos) +
                      " bytes later); everything before was recovered");
      return;
    }
    const auto h = file.read_at(pos, mcap::kRecordHeader);
    mcap::In hi(h);
    const std::uint8_t op = hi.u8("opcode");
    const std::uint64_t len = hi.u64("length");
    if (op == 0) {
      report(pos, "invalid opcode 0x00 at byte " + std::to_string(pos) +
                      ": the file is damaged from here on");
      return;
    }
    if (len > file.size() - pos - mcap::kRecordHeader) {
      report(pos, "truncated " + mcap::op_name(op) + " record at byte " + std::to_string(pos) +
                      ": needs " + std::to_string(len) + " bytes, only " +
                      std::to_string(file.size() - pos - mcap::kRecordHeader) +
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
        const auto b = file.read_at(body, len);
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
        const auto b = file.read_at(body, len);
        mcap::In in(b);
        try {
          err = op == mcap::kSchema ? defs.add_schema(in) : defs.add_channel(in);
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

bool BagReader::Impl::footer_valid() const {
  const std::uint64_t tail = mcap::kFooterRecord + sizeof mcap::kMagic;
  if (file.size() < tail + 8) return false;
  const auto f = file.read_at(file.size() - tail, tail);
  return f[0] == mcap::kFooter && std::equal(f.end() - 8, f.end(), mcap::kMagic);
}
}  // namespace encircle::bag
