#pragma once
/// @file
/// The one way a binding turns the bytes of a `sensor_msgs/CompressedImage` into pixels
/// (issue 14, "an image's declared size checked ... before decoding"). The size the JPEG or PNG
/// declares in its header (image_header.hpp) is checked against what the camera can send — its
/// calibration's exact size, or a largest side — before OpenCV allocates anything; bytes that
/// are neither JPEG nor PNG are refused without reaching a decoder (OpenCV would also try BMP,
/// TIFF, WebP, PXM, ... on whatever arrives); a decoded image whose size differs from its
/// header is refused too. Nothing is thrown: a binding counts the refusal by its kind and skips
/// the image. camera, coslam, feature_tracker and stereo_target decode through here, and
/// fuzz/fuzz_compressed_image.cpp drives it.
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <span>
#include <string>

namespace encircle::io {

/// What the receiving camera can send. width_px/height_px > 0: exactly that size (the
/// camera_info's); 0: any size whose sides are at most max_side_px.
struct ImageExpectation {
  int width_px = 0;
  int height_px = 0;
  int max_side_px = 8192;  ///< larger than any camera served (8K is 7680 px wide)
};

enum class ImageColour { bgr, grey };

enum class ImageRefusal {
  none,
  not_an_image,   ///< no JPEG/PNG header (or a damaged one): never decoded
  size_mismatch,  ///< declares another size than the exact one expected: never decoded
  too_large,      ///< declares a side above max_side_px: never decoded
  undecodable,    ///< the decoder refused it, or its pixels are not the size its header says
};

/// "not_an_image", "size_mismatch", "too_large", "undecodable" ("none" for none).
const char* to_string(ImageRefusal r);

struct DecodedImage {
  cv::Mat image;  ///< CV_8UC3 (BGR) or CV_8UC1; empty when refused
  ImageRefusal refusal = ImageRefusal::none;
  std::string why;  ///< the reason, naming sizes and byte counts; empty when decoded
  bool ok() const { return refusal == ImageRefusal::none; }
};

DecodedImage decode_compressed_image(std::span<const std::uint8_t> bytes,
                                     const ImageExpectation& expect,
                                     ImageColour colour = ImageColour::bgr);

}  // namespace encircle::io
