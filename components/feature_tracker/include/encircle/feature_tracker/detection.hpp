#pragma once
/// @file
/// Corner detection and spatial bucketing of the tracker: FAST (seed 000 ref. [11]) over a
/// region in a fixed number of stripes (identical to one cv::FAST call over the region, and
/// independent of the thread count), and the selection of new corners so that features stay
/// spread over the image (per-cell quota, emptiest cells first, minimum distance).
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

namespace encircle::feature_tracker {

/// FAST corners of a CV_8UC1 image whose position lies in `region` (image coordinates),
/// in raster order. Same result as cv::FAST on the whole image filtered to the region.
void detect_fast(const cv::Mat& gray, cv::Rect region, int threshold, bool nonmax_suppression,
                 std::vector<cv::KeyPoint>& corners);

/// Bucketing grid over an image: cols × rows cells of (nearly) equal size.
struct BucketGrid {
  int cols = 1;
  int rows = 1;
  cv::Size image_size;

  /// Cell index (row-major) of a point inside the image; points outside are clamped.
  int cell_of(cv::Point2f p) const;
  int num_cells() const { return cols * rows; }
};

/// How new corners are chosen.
struct SelectionParams {
  BucketGrid grid;
  int max_per_cell = 1;          ///< most points (live + new) per cell
  int border_px = 0;             ///< no new corner closer than this to the image edge
  double min_distance_px = 0.0;  ///< no new corner closer than this to a live or new point
};

/// Picks at most `wanted` corners: per cell strongest first (ties by row, then column), one
/// per cell per round with the emptiest cells served first, never exceeding max_per_cell and
/// never within min_distance_px (as a rasterised disc) of an existing or accepted point.
/// `mask` is scratch space (resized to the image). Deterministic.
std::vector<cv::Point2f> select_corners(const std::vector<cv::KeyPoint>& candidates,
                                        const std::vector<cv::Point2f>& existing,
                                        const SelectionParams& params, int wanted, cv::Mat& mask);

}  // namespace encircle::feature_tracker
