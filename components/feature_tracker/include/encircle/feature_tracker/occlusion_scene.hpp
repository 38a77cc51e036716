#pragma once
/// @file
/// A scripted synthetic occlusion scene with ground truth known by construction (seed 000
/// §III-A.2, Fig. 2): a static background textured with many corners, seen by a camera that
/// drifts slowly (the background slides in the image), and a textured rectangular occluder
/// (its own texture) that slides slowly across it like the paper's slow target. Frames are
/// rendered with sub-pixel motion (bilinear resampling of band-limited textures, anti-aliased
/// occluder edges). Used by the tests and the benchmark, and as a demo input.
///
/// Surfaces: 0 = background, coordinates (u, v) = where the point is in frame 0's image (px);
/// 1 = occluder, coordinates (u, v) = offset from the occluder's top-left corner (px).
#include <cstdint>

#include <opencv2/core.hpp>

#include "encircle/feature_tracker/evaluation.hpp"

namespace encircle::feature_tracker {

/// Script of the scene. Motions are image motions in px per frame.
struct OcclusionSceneOptions {
  int width_px = 640;
  int height_px = 480;
  /// Frames the background texture is made large enough for (the scene renders 0..max_frames).
  int max_frames = 300;
  /// Background image motion, px/frame (a slowly panning camera); plus a sinusoidal jitter.
  cv::Point2d background_velocity_px{0.3, 0.1};
  /// px amplitude and frames period of the background's sinusoidal jitter (0 = none).
  double jitter_amplitude_px = 0.5;
  double jitter_period_frames = 40.0;
  /// Occluder rectangle: size, top-left in frame 0, image motion (px/frame).
  cv::Size occluder_size_px{150, 330};
  cv::Point2d occluder_start_px{60.0, 70.0};
  cv::Point2d occluder_velocity_px{1.5, 0.0};
  /// Gaussian blur of the textures, px (band-limits them so sub-pixel resampling is accurate).
  double texture_blur_px = 1.0;
  /// Additive Gaussian image noise, intensity levels (seeded per frame; 0 = none).
  double noise_sigma = 1.0;
  std::uint32_t background_seed = 1;
  std::uint32_t occluder_seed = 2;

  /// Throws encircle::InvalidArgument naming the broken field (scope "occlusion_scene").
  void validate() const;
};

/// Renders frames and answers ground-truth queries for them.
class OcclusionScene {
 public:
  static constexpr int kBackground = 0;
  static constexpr int kOccluder = 1;

  /// Builds both textures (deterministic for the options). Throws on invalid options.
  explicit OcclusionScene(const OcclusionSceneOptions& options = {});

  /// The CV_8UC1 image of frame k (0 <= k <= max_frames).
  cv::Mat render(int k) const;
  /// CV_8UC1 surface id per pixel of frame k (kOccluder where a pixel centre is covered).
  cv::Mat labels(int k) const;
  /// Ground truth of frame k, for TrackEvaluator (holds a copy of what it needs).
  FrameTruth truth(int k) const;

  /// Background image displacement of frame k relative to frame 0, px.
  cv::Point2d background_offset(int k) const;
  /// Occluder top-left corner in frame k, px.
  cv::Point2d occluder_origin(int k) const;
  /// True if pixel p of frame k lies on the occluder (pixel centre inside the rectangle).
  bool on_occluder(int k, cv::Point2d p) const;

  const OcclusionSceneOptions& options() const { return options_; }

 private:
  void check_frame(int k) const;
  OcclusionSceneOptions options_;
  cv::Mat background_;             // CV_32FC1 texture, larger than the view
  cv::Point2d background_origin_;  // texture coordinates of frame 0's pixel (0, 0)
  cv::Mat occluder_;               // CV_32FC1 texture with a margin
  int occluder_margin_ = 0;
};

/// A corner-rich texture: many random filled polygons of random grey levels in [lo, hi],
/// anti-aliased, blurred by a Gaussian of sigma blur_px. CV_32FC1, deterministic for the seed.
cv::Mat make_corner_texture(cv::Size size, std::uint32_t seed, int grey_lo, int grey_hi,
                            int shape_lo_px, int shape_hi_px, double blur_px);

}  // namespace encircle::feature_tracker
