#include "encircle/io/image_header.hpp"

#include <algorithm>

namespace encircle::io {
namespace {

std::optional<EncodedImageSize> fail(std::string* why, std::string text) {
  if (why) *why = std::move(text);
  return std::nullopt;
}

std::string hex_marker(std::uint8_t code) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  return std::string("FF") + kHex[code >> 4] + kHex[code & 0xF];
}

unsigned be16(std::span<const std::uint8_t> b, std::size_t at) {
  return (static_cast<unsigned>(b[at]) << 8) | b[at + 1];
}
std::uint32_t be32(std::span<const std::uint8_t> b, std::size_t at) {
  return (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) |
         (std::uint32_t{b[at + 2]} << 8) | b[at + 3];
}

std::optional<EncodedImageSize> checked(std::string format, std::uint64_t w, std::uint64_t h,
                                        std::string* why) {
  if (w == 0 || h == 0 || w > 0x7fffffff || h > 0x7fffffff)
    return fail(
        why, format + ": declares a " + std::to_string(w) + " x " + std::to_string(h) + " image");
  return EncodedImageSize{std::move(format), static_cast<int>(w), static_cast<int>(h)};
}

std::optional<EncodedImageSize> jpeg(std::span<const std::uint8_t> b, std::string* why) {
  std::size_t at = 2;  // after SOI (FF D8)
  while (true) {
    // A marker: one or more FF fill bytes, then the marker code.
    if (at >= b.size() || b[at] != 0xFF)
      return fail(why, "JPEG: no marker at byte " + std::to_string(at) + " before a frame header");
    while (at < b.size() && b[at] == 0xFF) ++at;
    if (at >= b.size()) return fail(why, "JPEG: ends inside a marker");
    const std::uint8_t code = b[at++];
    if (code == 0xD8 || code == 0xD9 || code == 0xDA)  // SOI again, EOI, SOS before any SOF
      return fail(why, "JPEG: no frame header before marker " + hex_marker(code));
    if ((code >= 0xD0 && code <= 0xD7) || code == 0x01) continue;  // standalone markers
    if (at + 2 > b.size()) return fail(why, "JPEG: segment length past the end");
    const unsigned len = be16(b, at);
    if (len < 2 || at + len > b.size())
      return fail(why, "JPEG: segment at byte " + std::to_string(at) + " runs past the end");
    const bool sof = code >= 0xC0 && code <= 0xCF && code != 0xC4 && code != 0xC8 && code != 0xCC;
    if (sof) {
      // length (2), sample precision (1), lines Y (2), samples per line X (2)
      if (len < 7) return fail(why, "JPEG: frame header too short");
      return checked("jpeg", be16(b, at + 5), be16(b, at + 3), why);
    }
    at += len;
  }
}

std::optional<EncodedImageSize> png(std::span<const std::uint8_t> b, std::string* why) {
  // signature (8) | length (4) "IHDR" (4) | width (4) height (4) ...
  if (b.size() < 8 + 8 + 8) return fail(why, "PNG: shorter than its IHDR chunk");
  if (be32(b, 8) < 13 || b[12] != 'I' || b[13] != 'H' || b[14] != 'D' || b[15] != 'R')
    return fail(why, "PNG: IHDR missing after the signature");
  return checked("png", be32(b, 16), be32(b, 20), why);
}

}  // namespace

std::optional<EncodedImageSize> encoded_image_size(std::span<const std::uint8_t> bytes,
                                                   std::string* why) {
  static constexpr std::uint8_t kPng[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  if (bytes.size() >= 2 && bytes[0] == 0xFF && bytes[1] == 0xD8) return jpeg(bytes, why);
  if (bytes.size() >= 8 && std::equal(bytes.begin(), bytes.begin() + 8, kPng))
    return png(bytes, why);
  return fail(why, "not a JPEG or PNG (" + std::to_string(bytes.size()) + " bytes)");
}

}  // namespace encircle::io
