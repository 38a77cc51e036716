#include "mcap.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <stdexcept>

#ifdef ENCIRCLE_BAG_HAVE_ZSTD
#include <zstd.h>
#endif

namespace encircle::bag::mcap {

static_assert(std::endian::native == std::endian::little,
              "the MCAP writer patches lengths in host order");

std::string op_name(std::uint8_t op) {
  switch (op) {
    case kHeader:
      return "Header";
    case kFooter:
      return "Footer";
    case kSchema:
      return "Schema";
    case kChannel:
      return "Channel";
    case kMessage:
      return "Message";
    case kChunk:
      return "Chunk";
    case kMessageIndex:
      return "Message Index";
    case kChunkIndex:
      return "Chunk Index";
    case kAttachment:
      return "Attachment";
    case kAttachmentIndex:
      return "Attachment Index";
    case kStatistics:
      return "Statistics";
    case kMetadata:
      return "Metadata";
    case kMetadataIndex:
      return "Metadata Index";
    case kSummaryOffset:
      return "Summary Offset";
    case kDataEnd:
      return "Data End";
    default: {
      char buf[24];
      std::snprintf(buf, sizeof buf, "opcode 0x%02x", op);
      return buf;
    }
  }
}

namespace {
// Slicing-by-8 tables for the reflected polynomial 0xEDB88320.
struct Crc32Tables {
  std::array<std::array<std::uint32_t, 256>, 8> t{};
  Crc32Tables() {
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[0][i] = c;
    }
    for (std::uint32_t i = 0; i < 256; ++i) {
      for (std::size_t s = 1; s < 8; ++s) t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xff];
    }
  }
};
const Crc32Tables& tables() {
  static const Crc32Tables k;
  return k;
}
}  // namespace

std::uint32_t crc32_update(std::uint32_t crc, const std::uint8_t* p, std::size_t n) {
  const auto& t = tables().t;
  std::uint32_t c = ~crc;
  while (n >= 8) {
    std::uint32_t lo;
    std::uint32_t hi;
    std::memcpy(&lo, p, 4);
    std::memcpy(&hi, p + 4, 4);
    lo ^= c;
    c = t[7][lo & 0xff] ^ t[6][(lo >> 8) & 0xff] ^ t[5][(lo >> 16) & 0xff] ^ t[4][lo >> 24] ^
        t[3][hi & 0xff] ^ t[2][(hi >> 8) & 0xff] ^ t[1][(hi >> 16) & 0xff] ^ t[0][hi >> 24];
    p += 8;
    n -= 8;
  }
  while (n--) c = t[0][(c ^ *p++) & 0xff] ^ (c >> 8);
  return ~c;
}

void Out::map_ss(const std::map<std::string, std::string>& m) {
  const std::size_t at = bytes.size();
  u32(0);
  for (const auto& [k, v] : m) {
    str(k);
    str(v);
  }
  const auto len = static_cast<std::uint32_t>(bytes.size() - at - 4);
  std::memcpy(bytes.data() + at, &len, 4);
}

std::map<std::string, std::string> In::map_ss(const char* f) {
  const std::uint32_t n = u32(f);
  In sub(bytes(n, f));
  std::map<std::string, std::string> m;
  while (sub.left() > 0) {
    std::string k = sub.str(f);
    std::string v = sub.str(f);
    m[std::move(k)] = std::move(v);
  }
  return m;
}

bool have_zstd() {
#ifdef ENCIRCLE_BAG_HAVE_ZSTD
  return true;
#else
  return false;
#endif
}

std::vector<std::uint8_t> zstd_compress(std::span<const std::uint8_t> in, int level) {
#ifdef ENCIRCLE_BAG_HAVE_ZSTD
  std::vector<std::uint8_t> out(ZSTD_compressBound(in.size()));
  const std::size_t n = ZSTD_compress(out.data(), out.size(), in.data(), in.size(), level);
  if (ZSTD_isError(n))
    throw std::runtime_error(std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
  out.resize(n);
  return out;
#else
  (void)in;
  (void)level;
  throw std::runtime_error("this build has no zstd support (libzstd-dev was not found)");
#endif
}

std::string zstd_decompress(std::span<const std::uint8_t> in, std::vector<std::uint8_t>& out,
                            std::uint64_t size) {
#ifdef ENCIRCLE_BAG_HAVE_ZSTD
  // The frame header states the content size: it must agree with the chunk's.
  const unsigned long long frame = ZSTD_getFrameContentSize(in.data(), in.size());
  if (frame == ZSTD_CONTENTSIZE_ERROR) return "not a zstd frame";
  if (frame != ZSTD_CONTENTSIZE_UNKNOWN && frame != size) {
    return "zstd frame holds " + std::to_string(frame) + " bytes, the chunk says " +
           std::to_string(size);
  }
  if (size > kMaxChunkUncompressedBytes) {
    return "uncompressed size " + std::to_string(size) + " is above this reader's limit of " +
           std::to_string(kMaxChunkUncompressedBytes) + " bytes per chunk";
  }
  // Both sizes are claims a damaged or hostile file can make up (a few bytes can say 4 GiB), so
  // the buffer grows with what the decoder actually produces instead of being allocated from the
  // claim: it starts at a small multiple of the compressed size and doubles, never beyond `size`.
  // Memory is thus bounded by twice the real output, whatever the header says.
  struct DCtx {
    ZSTD_DCtx* p = ZSTD_createDCtx();
    ~DCtx() { ZSTD_freeDCtx(p); }
  } dctx;
  if (!dctx.p) return "zstd: cannot create a decompression context";
  constexpr std::uint64_t kFirst = 64 * 1024;
  out.clear();
  out.resize(
      static_cast<std::size_t>(std::min(size, std::max(kFirst, 8 * std::uint64_t{in.size()}))));
  ZSTD_inBuffer src{in.data(), in.size(), 0};
  std::size_t produced = 0;
  for (;;) {
    ZSTD_outBuffer dst{out.data(), out.size(), produced};
    const std::size_t r = ZSTD_decompressStream(dctx.p, &dst, &src);
    if (ZSTD_isError(r)) return std::string("zstd: ") + ZSTD_getErrorName(r);
    produced = dst.pos;
    if (r == 0) break;  // the frame is complete
    if (produced < out.size()) {
      if (src.pos == src.size)
        return "zstd frame is truncated after " + std::to_string(produced) + " bytes";
      continue;
    }
    if (out.size() >= size) {  // full, and the frame is not complete: more than claimed
      return "zstd frame holds more than the " + std::to_string(size) + " bytes the chunk says";
    }
    out.resize(static_cast<std::size_t>(std::min<std::uint64_t>(size, 2 * out.size())));
  }
  if (src.pos != src.size)
    return "zstd: " + std::to_string(src.size - src.pos) + " bytes after the end of the frame";
  if (produced != size)
    return "zstd produced " + std::to_string(produced) + " bytes, the chunk says " +
           std::to_string(size);
  out.resize(produced);
  return "";
#else
  (void)in;
  (void)out;
  (void)size;
  return "zstd-compressed chunk, but this build has no zstd support";
#endif
}

}  // namespace encircle::bag::mcap
