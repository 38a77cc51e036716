#pragma once
// Test images for the tracker tests: a corner-rich texture resampled at a sub-pixel offset.
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "encircle/feature_tracker/occlusion_scene.hpp"

namespace encircle::feature_tracker::test {

/// A 8-bit view of `texture` (CV_32FC1) whose pixel (x, y) shows texture point
/// (x + origin.x - shift.x, y + origin.y - shift.y): content moves by +shift in the image.
inline cv::Mat view_of(const cv::Mat& texture, cv::Point2d origin, cv::Point2d shift,
                       cv::Size size = {640, 480}) {
  cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, origin.x - shift.x, 0, 1, origin.y - shift.y);
  cv::Mat f, out;
  cv::warpAffine(texture, f, m, size, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_REFLECT_101);
  f.convertTo(out, CV_8U);
  return out;
}

/// The background texture of the default occlusion scene, 800 × 640 px.
inline cv::Mat corner_texture(std::uint32_t seed = 11) {
  return make_corner_texture(cv::Size(800, 640), seed, 60, 230, 6, 34, 1.0);
}

}  // namespace encircle::feature_tracker::test
