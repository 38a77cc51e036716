#pragma once
/// @file
/// The size an encoded image declares, read from its header without decoding it — so that a
/// binding can refuse an image whose size does not match the camera's calibration (or is absurd)
/// before OpenCV allocates and decodes it (issue 14: a 20-byte JPEG may claim 65535 x 65535).
/// JPEG: the first start-of-frame marker (SOF0-SOF15 except DHT C4, JPG C8, DAC CC) after SOI,
/// walking the marker segments by their lengths (ITU-T T.81 §B.1.1, B.2.2). PNG: the IHDR chunk,
/// which the format requires first after the 8-byte signature (RFC 2083 / PNG §11.2.2).
/// Hand-written because OpenCV 4.6 has no header-only query in its public API.
#include <cstdint>
#include <optional>
#include <span>
#include <string>

namespace encircle::io {

struct EncodedImageSize {
  std::string format;  ///< "jpeg" or "png"
  int width_px = 0;
  int height_px = 0;
};

/// The declared size, or nullopt with `why` set ("not a JPEG or PNG", "JPEG: segment at byte 20
/// runs past the end", "PNG: IHDR missing", "declares a 0 x 480 image", ...).
std::optional<EncodedImageSize> encoded_image_size(std::span<const std::uint8_t> bytes,
                                                   std::string* why = nullptr);

}  // namespace encircle::io
