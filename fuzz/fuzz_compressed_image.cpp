// CompressedImage bytes as a binding receives them from any participant (issue 14): the one
// decoder every binding uses, io::decode_compressed_image (camera, coslam, feature_tracker,
// stereo_target). Properties: nothing escapes; an image is returned exactly when nothing was
// refused, and then it is the type asked for and the size its header declares, within what the
// receiver expects; a refusal has a reason and its kind agrees with the header (a size is refused
// before decoding, bytes with no JPEG/PNG header never reach a decoder).
// Input: byte 0 picks what the receiver expects — 0: exactly 64x48 (a camera_info), 1: exactly
// the size the header declares when both sides are at most 256 (so the decoder itself is fuzzed
// on matching headers), 2: any size up to 256 px a side (the feature tracker's rule, scaled
// down); byte 1 bit 0 picks BGR or grey; the rest is the image.
#include <cstdint>
#include <cstdlib>
#include <span>

#include "encircle/io/image_decode.hpp"
#include "encircle/io/image_header.hpp"

using namespace encircle::io;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const std::span<const std::uint8_t> bytes(data + 2, size - 2);
  const auto declared = encoded_image_size(bytes);
  constexpr int kSide = 256;
  ImageExpectation expect{64, 48, 0};
  switch (data[0] % 3) {
    case 0:
      break;
    case 1:
      if (declared && declared->width_px <= kSide && declared->height_px <= kSide)
        expect = {declared->width_px, declared->height_px, 0};
      break;
    default:
      expect = {0, 0, kSide};
      break;
  }
  const ImageColour colour = (data[1] & 1) ? ImageColour::grey : ImageColour::bgr;
  const DecodedImage d = decode_compressed_image(bytes, expect, colour);

  if (d.ok() != !d.image.empty()) std::abort();
  if (!d.ok() && d.why.empty()) std::abort();
  if (!declared && d.refusal != ImageRefusal::not_an_image) std::abort();
  if (d.refusal == ImageRefusal::not_an_image && declared) std::abort();
  const bool exact = expect.width_px > 0;
  if (d.refusal == ImageRefusal::size_mismatch &&
      (!exact ||
       (declared->width_px == expect.width_px && declared->height_px == expect.height_px)))
    std::abort();
  if (d.refusal == ImageRefusal::too_large &&
      (exact || (declared->width_px <= kSide && declared->height_px <= kSide)))
    std::abort();
  if (d.ok()) {
    if (d.image.type() != (colour == ImageColour::grey ? CV_8UC1 : CV_8UC3)) std::abort();
    if (d.image.cols != declared->width_px || d.image.rows != declared->height_px) std::abort();
    if (exact && (d.image.cols != expect.width_px || d.image.rows != expect.height_px))
      std::abort();
    if (!exact && (d.image.cols > kSide || d.image.rows > kSide)) std::abort();
  }
  return 0;
}
