#pragma once
/// @file
/// AR-tag (ArUco) detection: the corners of the printed tags that fix CoSLAM's scale and world
/// frame at initialisation (seed 000 §III-A.1: "the scaling factor s and the rigid
/// transformation are solved by registering the 3D coordinates of the AR tags in F_C and F_W").
/// A library of its own (encircle::marker_detector, robot-side): the robots' feature_tracker
/// detects the tags and sends their corners (distributed CoSLAM, issue 16) without linking the
/// back-end, and coslam_core uses the same detector on its image path. Plain C++ on OpenCV; no DDS.
#include <Eigen/Core>
#include <array>
#include <vector>

namespace cv {
class Mat;
}

namespace encircle::feature_tracker {

/// A marker detected in one image: id and corner pixels in cv::aruco order (top-left,
/// top-right, bottom-right, bottom-left of the printed square seen from the front).
struct MarkerObservation {
  int id = 0;
  std::array<Eigen::Vector2d, 4> corners_px{};
};

/// ArUco detection settings.
struct MarkerDetectorOptions {
  int dictionary = 0;            ///< cv::aruco::PREDEFINED_DICTIONARY_NAME (0 = DICT_4X4_50)
  bool subpixel_corners = true;  ///< CORNER_REFINE_SUBPIX
  /// Throws InvalidArgument naming the field (scope "coslam.markers": CoSLAM's option name).
  void validate() const;
};

/// Detects ArUco markers in a grey (CV_8UC1) or BGR (CV_8UC3) image; corners in image pixels
/// (not undistorted), markers sorted by id. Throws InvalidArgument on invalid options or an
/// empty or unsupported image.
std::vector<MarkerObservation> detect_markers(const cv::Mat& image,
                                              const MarkerDetectorOptions& options = {});

}  // namespace encircle::feature_tracker
