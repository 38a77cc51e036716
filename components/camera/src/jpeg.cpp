#include "encircle/camera/jpeg.hpp"

#include <opencv2/imgcodecs.hpp>
#include <string>

#include "encircle/core/check.hpp"
#include "encircle/io/image_header.hpp"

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
  std::string why;
  const auto declared = io::encoded_image_size(bytes, &why);
  if (!declared) throw InvalidArgument("camera.decode_image: " + why);
  if (declared->width_px != width_px || declared->height_px != height_px) {
    throw ImageSizeError("camera.decode_image: the image declares " +
                         std::to_string(declared->width_px) + "x" +
                         std::to_string(declared->height_px) + ", its camera_info says " +
                         std::to_string(width_px) + "x" + std::to_string(height_px));
  }
  cv::Mat out = decode_image(bytes);
  if (out.cols != width_px || out.rows != height_px)  // a header that lied about the data
    throw ImageSizeError("camera.decode_image: decoded " + std::to_string(out.cols) + "x" +
                         std::to_string(out.rows) + " from a header of " +
                         std::to_string(width_px) + "x" + std::to_string(height_px));
  return out;
}

}  // namespace encircle::camera
