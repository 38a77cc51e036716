#pragma once
/// @file
/// Options of the CoSLAM front-end tracker (seed 000 §III-A.2). Defaults start from the SFU
/// real-time CoSLAM tracker (research/slam_anchors.md §1b "Tracker": FAST 20 with NMS, 1000
/// features, LK 15×15 with maxLevel 3, 20 iterations / 0.03 px, min eigenvalue 1e-4, 40 px gate,
/// BRIEF-32 with Hamming < 30 every 10 frames, 20 px detection border); where this project
/// measured something better the comment says so (see components/feature_tracker/README.md).

namespace encircle::feature_tracker {

/// BRIEF descriptor layout (Calonder et al., seed 000 ref. [4]): 256 tests = 32 bytes.
struct BriefOptions {
  /// px, side of the square patch the tests sample (OpenCV / SFU BRIEF: 48).
  int patch_size_px = 48;
  /// px, side of the box filter that smooths the image before the tests (SFU: 9, odd, <= 15).
  int kernel_size_px = 9;

  /// Throws encircle::InvalidArgument naming every broken field (scope "feature_tracker.brief").
  void validate() const;
};

/// Every knob of FeatureTracker, with units. validate() names the broken field.
struct TrackerOptions {
  // --- detection and replenishment ---------------------------------------------------------
  /// Target number of live tracks; new FAST corners are added as tracks die (SFU: 1000).
  int max_features = 1000;
  /// FAST threshold, intensity levels (0–255) of the 8-bit grey image (SFU: 20).
  int fast_threshold = 20;
  /// Non-maximum suppression of FAST corners (SFU: on).
  bool fast_nonmax_suppression = true;
  /// Bucketing grid, cells across the image width; keeps features spread over the image.
  int bucket_cols = 16;
  /// Bucketing grid, cells down the image height.
  int bucket_rows = 12;
  /// Most live tracks per cell; 0 = automatic, ceil(2 · max_features / cells).
  int max_per_cell = 0;
  /// px, no corner is detected closer than this to the image edge (SFU: 20).
  int detection_border_px = 20;
  /// px, no corner is detected closer than this to a live track or another new corner (SFU: 5).
  double min_distance_px = 8.0;
  /// Detection (FAST + bucketing) runs when at least this many tracks were lost since the last
  /// detection (1 = after every loss, as SFU). 10 (1 % of 1000) measured on the occlusion scene:
  /// FAST in 58 instead of 197 of 201 frames, 0.31 instead of 1.11 ms/frame, live count 991–1000,
  /// coverage and false tracks unchanged. Always runs while no track is alive.
  int detect_min_lost = 10;
  /// frames, detection also runs when this many frames passed since the last one and the count
  /// is below max_features (new texture may come into view without any loss); 0 = never.
  int detect_max_interval_frames = 10;

  // --- pyramidal Lucas–Kanade (seed 000 ref. [3]) ----------------------------------------------
  /// px, side of the square LK window at every pyramid level (SFU: 15).
  int lk_window_px = 15;
  /// 0-based top pyramid level, OpenCV's maxLevel: 3 = four levels (SFU: 3).
  int lk_max_level = 3;
  /// LK iterations per level at most (SFU: 20).
  int lk_max_iterations = 20;
  /// px, LK stops when an iteration moves the point less than this (SFU: 0.03).
  double lk_epsilon_px = 0.03;
  /// Smallest eigenvalue of the LK normal matrix Σ∇I∇Iᵀ over the window, in OpenCV's units:
  /// divided by the window's pixel count and by 1024, ∇I in levels/px (1e-4 ≈ a mean gradient
  /// of 0.3 levels/px along the weakest direction); tracks below it are lost by LK (SFU: 1e-4).
  double lk_min_eigenvalue = 1e-4;
  /// Intensity levels, largest mean absolute difference per window pixel between the patch
  /// and its match; 0 = off (SFU: off).
  double lk_max_error = 0.0;

  // --- gates -----------------------------------------------------------------------------------
  /// px, largest displacement of a track between consecutive frames (SFU: 40).
  double max_displacement_px = 40.0;
  /// Track back from the new frame to the previous one and drop tracks that do not return.
  bool forward_backward_check = false;
  /// px, largest forward–backward round-trip error when the check is on.
  double forward_backward_max_px = 1.0;

  // --- false-track detection (seed 000 §III-A.2) -----------------------------------------------
  /// frames, re-check each track's BRIEF descriptor every this many frames of its life (seed
  /// 000: every 10 frames), phase-shifted by track id so the work is spread evenly over frames
  /// (first check at an age in [1, N]); 0 = off (no descriptors are computed at all).
  int recheck_interval_frames = 10;
  /// bits of 256, a track whose descriptor moved further than this is dropped (SFU: < 30).
  int brief_max_hamming = 30;
  /// true: a passing check replaces the reference descriptor (SFU's "check and refresh"),
  /// so slow appearance change over long tracks is tolerated; false: always compare with
  /// the descriptor from the track's birth.
  bool brief_refresh_on_pass = true;
  /// Descriptor layout.
  BriefOptions brief;

  /// Throws encircle::InvalidArgument naming every broken field (scope "feature_tracker").
  void validate() const;
  /// max_per_cell with 0 resolved to its automatic value.
  int effective_max_per_cell() const;
};

}  // namespace encircle::feature_tracker
