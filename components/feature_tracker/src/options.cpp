#include "encircle/feature_tracker/options.hpp"

#include "encircle/core/check.hpp"

namespace encircle::feature_tracker {

void BriefOptions::validate() const {
  OptionChecker c("feature_tracker.brief");
  c.in("patch_size_px", patch_size_px, 8, 64);
  c.in("kernel_size_px", kernel_size_px, 1, 15);
  c.require(kernel_size_px % 2 == 1, "kernel_size_px", "must be odd");
  c.throw_if_any();
}

void TrackerOptions::validate() const {
  OptionChecker c("feature_tracker");
  // The one range of max_features (the component declarations of feature_tracker and coslam
  // bind the field without one): any positive budget is a working tracker — fewer corners than
  // asked are simply kept — and the upper bound only refuses a typo (640 × 480 at
  // min_distance_px 8 holds at most 80 · 60 = 4800 separated corners). What a user of the
  // tracker needs beyond that is that user's rule (CoSlamOptions: at least its PnP minima).
  c.in("max_features", max_features, 1, 100000);
  // FAST (OpenCV's) marks a corner where ring pixels are brighter than p + t or darker than
  // p − t; on 8-bit grey levels no pixel exceeds p + 255 or falls below p − 255, so t = 255
  // detects nothing: 254 is the largest threshold that can still find a corner (0 vs 255).
  c.in("fast_threshold", fast_threshold, 1, 254);
  c.in("bucket_cols", bucket_cols, 1, 1000);
  c.in("bucket_rows", bucket_rows, 1, 1000);
  c.ge("max_per_cell", max_per_cell, 0);
  c.in("detection_border_px", detection_border_px, 0, 10000);
  c.finite("min_distance_px", min_distance_px).in("min_distance_px", min_distance_px, 0.0, 1000.0);
  c.ge("detect_min_lost", detect_min_lost, 1)
      .le("detect_min_lost", detect_min_lost, bound(max_features, "max_features"));
  c.ge("detect_max_interval_frames", detect_max_interval_frames, 0);
  c.in("lk_window_px", lk_window_px, 3, 101);
  c.in("lk_max_level", lk_max_level, 0, 8);
  c.in("lk_max_iterations", lk_max_iterations, 1, 100);
  c.finite("lk_epsilon_px", lk_epsilon_px).gt("lk_epsilon_px", lk_epsilon_px, 0.0);
  c.le("lk_epsilon_px", lk_epsilon_px, 10.0);
  c.finite("lk_min_eigenvalue", lk_min_eigenvalue).ge("lk_min_eigenvalue", lk_min_eigenvalue, 0.0);
  c.finite("lk_max_error", lk_max_error).ge("lk_max_error", lk_max_error, 0.0);
  c.finite("max_displacement_px", max_displacement_px);
  c.gt("max_displacement_px", max_displacement_px, 0.0);
  c.finite("forward_backward_max_px", forward_backward_max_px);
  c.gt("forward_backward_max_px", forward_backward_max_px, 0.0);
  c.ge("recheck_interval_frames", recheck_interval_frames, 0);
  c.in("brief_max_hamming", brief_max_hamming, 0, 256);
  c.throw_if_any();
  brief.validate();
}

int TrackerOptions::effective_max_per_cell() const {
  if (max_per_cell > 0) return max_per_cell;
  const long cells = static_cast<long>(bucket_cols) * bucket_rows;
  return static_cast<int>((2L * max_features + cells - 1) / cells);
}

}  // namespace encircle::feature_tracker
