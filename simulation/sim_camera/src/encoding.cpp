#include "encircle/sim_camera/encoding.hpp"

#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "encircle/core/check.hpp"

namespace encircle::sim_camera {

std::vector<std::uint8_t> encode_jpeg(const cv::Mat& image, int quality) {
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
    throw InvalidArgument("sim_camera.encode_jpeg: image must be a non-empty CV_8UC1 or CV_8UC3");
  }
  if (quality < 1 || quality > 100) {
    throw InvalidArgument("sim_camera.encode_jpeg: quality = " + std::to_string(quality) +
                          ": must be in [1, 100]");
  }
  std::vector<std::uint8_t> out;
  if (!cv::imencode(".jpg", image, out, {cv::IMWRITE_JPEG_QUALITY, quality})) {
    throw InvalidArgument("sim_camera.encode_jpeg: cv::imencode failed");
  }
  return out;
}

cv::Mat decode_image(const std::vector<std::uint8_t>& bytes) {
  cv::Mat out = bytes.empty() ? cv::Mat() : cv::imdecode(bytes, cv::IMREAD_UNCHANGED);
  if (out.empty()) {
    throw InvalidArgument("sim_camera.decode_image: " + std::to_string(bytes.size()) +
                          " bytes are not an image");
  }
  return out;
}

cv::Mat depth_to_mm(const cv::Mat& depth_m) {
  if (depth_m.empty() || depth_m.type() != CV_32FC1) {
    throw InvalidArgument("sim_camera.depth_to_mm: depth must be a non-empty CV_32FC1");
  }
  cv::Mat mm(depth_m.size(), CV_16UC1);
  for (int y = 0; y < depth_m.rows; ++y) {
    const float* d = depth_m.ptr<float>(y);
    std::uint16_t* o = mm.ptr<std::uint16_t>(y);
    for (int x = 0; x < depth_m.cols; ++x) {
      const float v = d[x];
      o[x] = (std::isfinite(v) && v > 0.0f) ? cv::saturate_cast<std::uint16_t>(v * 1000.0f) : 0;
    }
  }
  return mm;
}

std::vector<std::uint8_t> encode_depth_png_mm(const cv::Mat& depth_m) {
  std::vector<std::uint8_t> out;
  if (!cv::imencode(".png", depth_to_mm(depth_m), out, {cv::IMWRITE_PNG_COMPRESSION, 1})) {
    throw InvalidArgument("sim_camera.encode_depth_png_mm: cv::imencode failed");
  }
  return out;
}

std::vector<std::uint8_t> encode_labels_png(const cv::Mat& labels) {
  if (labels.empty() || labels.type() != CV_8UC1) {
    throw InvalidArgument("sim_camera.encode_labels_png: labels must be a non-empty CV_8UC1");
  }
  std::vector<std::uint8_t> out;
  if (!cv::imencode(".png", labels, out, {cv::IMWRITE_PNG_COMPRESSION, 1})) {
    throw InvalidArgument("sim_camera.encode_labels_png: cv::imencode failed");
  }
  return out;
}

}  // namespace encircle::sim_camera
