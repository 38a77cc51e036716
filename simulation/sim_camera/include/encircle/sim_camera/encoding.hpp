#pragma once
/// @file
/// Encoders for what the simulated camera publishes: the image as JPEG (CompressedImage,
/// format "jpeg"), and the ground truth of FrameTruth: labels as 8-bit PNG, depth as 16-bit PNG
/// in millimetres (0 = no surface, ROS depth-image convention).
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

namespace encircle::sim_camera {

/// JPEG bytes of a CV_8UC1 or CV_8UC3 (BGR) image; quality 1..100. Throws InvalidArgument on a
/// bad image or quality.
std::vector<std::uint8_t> encode_jpeg(const cv::Mat& image, int quality);

/// Decodes JPEG or PNG bytes (as stored, grey or BGR; 16-bit PNG kept 16-bit). Throws
/// InvalidArgument when the bytes are not an image.
cv::Mat decode_image(const std::vector<std::uint8_t>& bytes);

/// CV_32FC1 depth in metres -> CV_16UC1 millimetres (rounded; 0 and non-finite stay 0, beyond
/// 65.535 m saturates).
cv::Mat depth_to_mm(const cv::Mat& depth_m);

/// 16-bit PNG of depth_to_mm(depth_m).
std::vector<std::uint8_t> encode_depth_png_mm(const cv::Mat& depth_m);

/// 8-bit PNG of a CV_8UC1 label image.
std::vector<std::uint8_t> encode_labels_png(const cv::Mat& labels);

}  // namespace encircle::sim_camera
