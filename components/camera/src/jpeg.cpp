#include "encircle/camera/jpeg.hpp"

#include <opencv2/imgcodecs.hpp>
#include <string>

#include "encircle/core/check.hpp"
#include "encircle/io/image_decode.hpp"

namespace encircle::camera {

JpegEncoder::JpegEncoder(int quality) : quality_(quality) {
  if (quality < 1 || quality > 100) {
    throw InvalidArgument("camera.jpeg_quality = " + std::to_string(quality) +
                          ": must be in [1, 100]");
  }
  params_ = {cv::IMWRITE_JPEG_QUALITY, quality_};
}

const std::vector<std::uint8_t>& JpegEncoder::encode(const cv::Mat& image) {
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
    throw InvalidArgument(
        "camera.JpegEncoder::encode: image must be a non-empty CV_8UC1 or CV_8UC3, got type " +
        std::to_string(image.type()) + " " + std::to_string(image.cols) + "x" +
        std::to_string(image.rows));
  }
  buffer_.clear();
  if (!cv::imencode(".jpg", image, buffer_, params_))
    throw InvalidArgument("camera.JpegEncoder::encode: cv::imencode failed");
  return buffer_;
}

cv::Mat decode_image(std::span<const std::uint8_t> bytes) {
  cv::Mat out;
  if (!bytes.empty()) {
    const cv::Mat wrapped(1, static_cast<int>(bytes.size()), CV_8UC1,
                          const_cast<std::uint8_t*>(bytes.data()));
    out = cv::imdecode(wrapped, cv::IMREAD_COLOR);
  }
  if (out.empty())
    throw InvalidArgument("camera.decode_image: " + std::to_string(bytes.size()) +
                          " bytes are not an image");
  return out;
}

cv::Mat decode_image(std::span<const std::uint8_t> bytes, int width_px, int height_px) {
  io::DecodedImage d =
      io::decode_compressed_image(bytes, io::ImageExpectation{width_px, height_px, 0});
  if (d.refusal == io::ImageRefusal::size_mismatch)
    throw ImageSizeError("camera.decode_image: " + d.why);
  if (!d.ok()) throw InvalidArgument("camera.decode_image: " + d.why);
  return std::move(d.image);
}

}  // namespace encircle::camera
