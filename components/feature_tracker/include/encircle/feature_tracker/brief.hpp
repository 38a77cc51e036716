#pragma once
/// @file
/// Upright BRIEF-256 (Calonder et al., ECCV 2010 = seed 000 ref. [4]), written here because
/// Debian's OpenCV has no xfeatures2d. Used by the tracker's false-track re-check (seed 000
/// §III-A.2): a descriptor is taken at a track's birth and compared every N frames.
///
/// Layout, as the SFU tracker's BriefExtractor (research/slam_anchors.md §1b): the image is
/// smoothed by a k×k box filter (k = 9) through an integral image computed once per frame
/// (exact integer box sums, reflect-101 at the image edge), then 256 intensity tests
/// τ(x, y) = [S(p + x) < S(p + y)] on pairs drawn once from an isotropic Gaussian
/// (Calonder's G II: x, y i.i.d. N(0, patch²/25), clipped to the patch) with a fixed seed.
/// Bit i of the descriptor is bit (i % 8) of byte i / 8.
///
/// Why not ORB's descriptor on the given keypoints: it steers the pattern by an intensity-
/// centroid orientation (rotation invariance a roll-free ground camera does not need, and an
/// orientation that itself jitters as an occluder enters the patch), drops and reorders
/// keypoints near the border, and Gaussian-blurs the whole image per call. Upright BRIEF is
/// more discriminative (Calonder; Rublee et al. on steered BRIEF's lost variance) and costs
/// one integral image per frame (~0.1 ms at 640×480) plus 2048 lookups per descriptor.
///
/// Border handling: a patch that does not fit in the image samples box sums at centres clamped
/// into the image (the smoothed image's edge replicated; the box itself reflects at the edge);
/// every in-image point has a descriptor, and near the edge it is less stable (replicated
/// pixels change as the scene moves).
#include <array>
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "encircle/feature_tracker/options.hpp"

namespace encircle::feature_tracker {

/// 256 binary tests packed into 32 bytes.
using BriefDescriptor = std::array<std::uint8_t, 32>;

/// Number of differing bits (0–256).
int hamming_distance(const BriefDescriptor& a, const BriefDescriptor& b);

/// Computes upright BRIEF-256 descriptors on one frame at a time.
/// Not thread-safe across set_image(); compute() is const and may run concurrently.
class BriefExtractor {
 public:
  /// Throws encircle::InvalidArgument if the options are invalid.
  explicit BriefExtractor(const BriefOptions& options = {});

  /// Prepares a CV_8UC1 image for the following compute() calls (copies what it needs).
  void set_image(const cv::Mat& gray);
  /// True once set_image() has been called.
  bool has_image() const { return !integral_.empty(); }

  /// Descriptor at p (px, rounded to the nearest pixel). p must lie inside the image.
  BriefDescriptor compute(cv::Point2f p) const;

  /// The test pairs (dx1, dy1, dx2, dy2), px relative to the keypoint; fixed for all runs.
  const std::vector<std::array<std::int8_t, 4>>& pattern() const { return pattern_; }
  const BriefOptions& options() const { return options_; }

 private:
  BriefOptions options_;
  std::vector<std::array<std::int8_t, 4>> pattern_;
  std::uint32_t box_sum(int x, int y) const;  // k×k box sum centred on image pixel (x, y)

  std::vector<std::array<int, 2>> offsets_;  // element offsets of the test pairs in integral_
  std::array<int, 4> corner_offsets_{};      // the 4 integral lookups of one box sum
  int radius_px_ = 0;                        // largest |dx|, |dy| of the pattern
  int cols_ = 0, rows_ = 0;                  // image size
  cv::Mat padded_;                           // image padded by k/2, reflect-101
  cv::Mat integral_;                         // CV_32SC1 integral of padded_
};

/// The fixed BRIEF test pattern for a patch size: 256 pairs, seeded, identical on every run.
std::vector<std::array<std::int8_t, 4>> make_brief_pattern(int patch_size_px);

}  // namespace encircle::feature_tracker
