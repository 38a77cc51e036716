#pragma once
/// @file
/// JPEG encoding of captured frames (cv::imencode, libjpeg-turbo in Debian's OpenCV), with a
/// reused output buffer, and decoding for tests, tools and benchmarks.
#include <cstdint>
#include <opencv2/core.hpp>
#include <span>
#include <vector>

#include "encircle/core/check.hpp"

namespace encircle::camera {

/// Encodes 8-bit grey or BGR images as JPEG at a fixed quality.
class JpegEncoder {
 public:
  /// quality in [1, 100] (cv::IMWRITE_JPEG_QUALITY); throws InvalidArgument otherwise.
  explicit JpegEncoder(int quality = 75);
  int quality() const { return quality_; }
  /// JPEG bytes of a non-empty CV_8UC1 or CV_8UC3 (BGR) image; valid until the next call.
  /// Throws InvalidArgument on another image type.
  const std::vector<std::uint8_t>& encode(const cv::Mat& image);

 private:
  int quality_;
  std::vector<int> params_;
  std::vector<std::uint8_t> buffer_;
};

/// Decodes JPEG (or any format OpenCV reads) to BGR8; throws InvalidArgument when the bytes are
/// not an image.
cv::Mat decode_image(std::span<const std::uint8_t> bytes);

/// An image whose declared size is not the one its camera_info gives.
class ImageSizeError : public InvalidArgument {
 public:
  using InvalidArgument::InvalidArgument;
};
/// Decodes a JPEG or PNG of a camera whose calibration says width x height: the size the image
/// declares in its header is checked first (io/image_header.hpp), so an image claiming another
/// size is refused with ImageSizeError before anything is allocated (issue 14); bytes that are
/// not a JPEG/PNG or do not decode throw InvalidArgument.
cv::Mat decode_image(std::span<const std::uint8_t> bytes, int width_px, int height_px);

}  // namespace encircle::camera
