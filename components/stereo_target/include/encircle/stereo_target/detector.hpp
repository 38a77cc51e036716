#pragma once
/// @file
/// Target detection in a rectified stereo pair (seed 001 §8): coloured balls by HSV threshold and
/// Hough circles (one target id per colour), ArUco markers with sub-pixel corners (the marker's
/// centre is the target point, id "aruco/<n>"), and correspondence constrained to the same
/// rectified row ("any point in space that is projected onto the left camera must lie in the
/// same row ... in the right camera. Thus, we can limit our search in the right image to only the
/// row of pixels in which we found the target in the left image").
///
/// Balls, per colour, in the left image: HSV threshold (cv::inRange; a hue range with
/// hue_low > hue_high wraps through 0, for red) → connected blobs of at least min_area_px →
/// cv::HoughCircles (HOUGH_GRADIENT) on each blob's mask (blobs of 6 px or more across; once more
/// with the accumulator grid moved by half a cell when none is found, so a disc centred between
/// cells is not missed;
/// smaller ones must be compact: fill of the bounding box ≥ 0.55, aspect ≤ 1.6): a blob is a ball
/// when a circle is found within max_centre_offset radii of the blob's centroid with a radius
/// within [1/radius_tolerance, radius_tolerance] of the blob's equivalent radius √(area/π); the
/// largest such blob is the target ("the circle that most likely represents our target"). In the
/// right image the same steps run on the rows of the left detection only (± the row tolerance).
/// The ball's centre is the centroid of its blob, corrected for perspective: a sphere images
/// as an ellipse whose centre lies farther from the principal point than the image of the
/// sphere's centre; with the ellipse's radial extent [r₋, r₊] (from the blob's second moments)
/// the centre's image is at radius f·tan((atan(r₋/f) + atan(r₊/f))/2) (the tangent rays in the
/// radial plane make equal angles with the ray to the centre).
///
/// Markers: cv::aruco::detectMarkers, then cv::cornerSubPix with a window of one marker cell, in
/// the left image (first near where the previous pair's markers were: marker_search_margin_px),
/// then in the right image on the rows the left markers span; the centre is the
/// intersection of the two diagonals — the exact image of the square's centre under perspective
/// (the mean of the corners is not).
///
/// Matching: same id, |y_L − y_R| ≤ row_tolerance_px, disparity x_L − x_R in (min_disparity_px,
/// max_disparity_px]. Detections without a partner are counted (unmatched); configured targets
/// that are not matched are listed (not_detected): no detection is a status, not an error.
///
/// Pixel coordinates follow OpenCV (and components/geometry): (0, 0) is the centre of the
/// top-left pixel. Threading: a StereoDetector keeps scratch images: one thread per detector.
#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "encircle/stereo/covariance.hpp"

namespace cv::aruco {
class Dictionary;
struct DetectorParameters;
}  // namespace cv::aruco

namespace encircle::stereo_target {

/// An HSV box (OpenCV's ranges: hue 0–180, saturation and value 0–255). hue_low > hue_high
/// selects [hue_low, 180] ∪ [0, hue_high] (red).
struct HsvRange {
  double hue_low = 0.0;
  double hue_high = 180.0;
  double saturation_low = 0.0;
  double saturation_high = 255.0;
  double value_low = 0.0;
  double value_high = 255.0;
};

/// One coloured ball: a target id per colour.
struct BallTarget {
  std::string id;            ///< target id ("ball/red")
  HsvRange hsv;              ///< its colour
  double diameter_m = 0.04;  ///< table-tennis ball (seed 001 §8): 40 mm
};

/// Options of the detector. Defaults fit the 640×480 simulated rig.
struct DetectorOptions {
  std::vector<BallTarget> balls;  ///< colours to find (empty: no ball detection)
  int min_area_px = 12;           ///< smaller blobs are noise
  double min_radius_px = 2.0;     ///< Hough radius range
  double max_radius_px = 120.0;
  double hough_dp = 1.0;  ///< cv::HOUGH_GRADIENT's dp for blobs under 10 px radius, twice it above
                          ///< (dp 1 misses large blobs, 2 small ones)
  double hough_canny_high = 100.0;  ///< Canny high threshold on the blob's mask
  double hough_perfectness = 0.3;   ///< votes the centre needs, fraction of a circle's 2πr, (0, 1]
  double max_centre_offset = 0.5;   ///< Hough centre within this many radii of the centroid
  double radius_tolerance = 1.5;    ///< Hough radius within [r/tol, r·tol] of √(area/π)
  int max_blobs_per_colour = 8;     ///< largest blobs tried per colour and image
  bool markers = true;              ///< detect ArUco markers
  std::string marker_dictionary = "DICT_4X4_50";  ///< cv::aruco predefined dictionary name
  std::vector<int>
      marker_ids;  ///< expected marker ids (not_detected lists the missing); empty: any
  double marker_side_m = 0.10;  ///< printed side of the black square (apparent size, noise model)
  /// cv::aruco's adaptive-threshold windows (adaptiveThreshWinSize{Min,Max,Step}): one pass of
  /// threshold + contours per window min, min + step, ... ≤ max. Default one 5 px window:
  /// OpenCV's 3, 13, 23 (three passes) cost 7.3 ms per 640×480 pair and found no more markers
  /// 0.6–7 m (sensor noise 1.5 and 4 DN, blur σ 1.2 and 2 px) than 5 px alone at 1.1 ms
  /// (docs/results.md "stereo_target speed").
  /// Contours shorter than 4 × this are no marker candidates (cv::aruco's minMarkerPerimeterRate
  /// = 4 × this / the image's larger side; OpenCV's default 0.03 is a 4.8 px side at 640 px).
  /// 8 px: markers of 0.10 m at 0.6–7 m (f = 700 px, turned up to ±0.8 rad) were found as often
  /// as with 4.8 px, 10 px lost a fifth of them at 6 m and all at 7 m; the textured room's
  /// shorter contours cost 0.3 ms a pair.
  double marker_min_side_px = 8.0;
  /// With marker_ids set: the left image is searched first around where the previous pair's
  /// markers were (their box grown by their side and this), and only when an expected marker is
  /// not found there, whole (0: always whole). The markers found are the same (the threshold and
  /// contours of a marker well inside the region do not depend on what is outside it); a marker
  /// of another id outside the region is not seen (nor counted as unmatched). In the textured
  /// room (bench_stereo_target) the markers of a pair cost 3.2 ms searched whole, 1.75 ms near
  /// the previous pair's. 64 px: the pan's fast slews (90°/s, 110 px per frame at 10 Hz) fall
  /// back to the whole image.
  double marker_search_margin_px = 64.0;
  int marker_threshold_window_min_px = 5;
  int marker_threshold_window_max_px = 5;
  int marker_threshold_window_step_px = 10;
  double row_tolerance_px = 2.0;  ///< |y_L − y_R| allowed (from the calibration's row alignment)
  double min_disparity_px = 0.5;  ///< nearer-than-infinity bound
  double max_disparity_px = 400.0;     ///< farther-than-the-near-limit bound
  bool perspective_correction = true;  ///< ball centre: the sphere's centre, not the ellipse's

  /// Throws InvalidArgument naming every broken rule ("stereo_target.balls[1].hsv.hue_low ...").
  void validate(const std::string& scope = "stereo_target") const;
};

/// cv::aruco dictionary id of a name ("DICT_4X4_50", ... "DICT_ARUCO_ORIGINAL"); -1 if unknown.
int aruco_dictionary_id(const std::string& name);

/// One target found in one image.
struct ImageDetection {
  std::string id;
  stereo::TargetKind kind = stereo::TargetKind::kBall;
  Eigen::Vector2d uv_px = Eigen::Vector2d::Zero();  ///< target point, rectified px
  double size_px = 0.0;                             ///< ball diameter / marker side, px
};

/// One target found in both images on the same row.
struct PairDetection {
  std::string id;
  stereo::TargetKind kind = stereo::TargetKind::kBall;
  Eigen::Vector2d left_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d right_px = Eigen::Vector2d::Zero();
  double size_px = 0.0;  ///< in the left image
};

/// What one pair gave.
struct PairResult {
  std::vector<PairDetection> matched;     ///< in configuration order: balls, then markers by id
  std::vector<std::string> not_detected;  ///< configured balls and expected markers not matched
  int unmatched = 0;                      ///< detections without a partner in the other image
  double processing_ms = 0.0;             ///< CPU time of the calling thread
  bool markers_searched_near_previous =
      false;  ///< every expected marker found near the last pair's
};

/// The rectified intrinsics the perspective correction needs (px).
struct PrincipalPoint {
  double f_px = 643.0;
  double cx_px = 319.5;
  double cy_px = 239.5;
};

/// Detector of one rig. Keeps scratch buffers: one thread per detector.
class StereoDetector {
 public:
  /// Validates the options (throws InvalidArgument).
  explicit StereoDetector(DetectorOptions options);
  ~StereoDetector();
  StereoDetector(const StereoDetector&) = delete;
  StereoDetector& operator=(const StereoDetector&) = delete;

  /// Detects and matches the targets of a rectified pair (BGR8 images of the same size; throws
  /// InvalidArgument otherwise — the binding checks sizes and counts mismatches first).
  PairResult detect(const cv::Mat& left_bgr, const cv::Mat& right_bgr, const PrincipalPoint& pp);

  /// Balls and markers in one whole image (for tests and tools).
  std::vector<ImageDetection> detect_image(const cv::Mat& bgr, const PrincipalPoint& pp);

  const DetectorOptions& options() const { return options_; }

 private:
  // The best ball of colour `ball` in `hsv`, the HSV image of the rows from row0 on; with a
  // finite expect_row (the right image) only at that row (± row_tol) and left of expect_col_max.
  bool find_ball(const cv::Mat& hsv, int row0, const BallTarget& ball, const PrincipalPoint& pp,
                 double expect_row, double row_tol, double expect_col_max, ImageDetection& out);
  std::vector<ImageDetection> find_markers(const cv::Mat& bgr, cv::Rect roi);

  DetectorOptions options_;
  cv::Ptr<cv::aruco::Dictionary> dictionary_;
  cv::Ptr<cv::aruco::DetectorParameters> aruco_params_;
  cv::Mat hsv_, hsv_band_, mask_, mask2_, stats_, centroids_, grey_, shifted_;
  std::optional<cv::Rect> marker_roi_;  // where the previous pair's markers were (left image)
  cv::Size marker_roi_size_;
  std::vector<std::vector<cv::Point>> contours_;
  std::vector<cv::Vec4i> hierarchy_;
};

}  // namespace encircle::stereo_target
