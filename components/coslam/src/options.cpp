// Option validation of the pipeline's own option structs (coslam.hpp) and the options as the
// pipeline runs them (resolve_options). Each struct's validate() owns its fields' ranges; the
// component's declaration layer only binds and documents them.
#include <algorithm>

#include "coslam_impl.hpp"
#include "encircle/core/check.hpp"

namespace encircle::coslam {

void MappingOptions::validate() const {
  OptionChecker c("coslam.mapping");
  c.ge("inter_camera_interval_frames", inter_camera_interval_frames, 1)
      .in("max_hamming", max_hamming, 1, 256);
  c.gt("ratio", ratio, 0.0).le("ratio", ratio, 1.0).ge("min_parallax_rad", min_parallax_rad, 0.0);
  c.gt("min_depth_m", min_depth_m, 0.0).gt("max_depth_m", max_depth_m, min_depth_m);
  c.ge("min_track_age_frames", min_track_age_frames, 1)
      .ge("track_sample_interval_frames", track_sample_interval_frames, 1);
  c.ge("max_track_samples", max_track_samples, 2)
      .ge("max_new_points_per_camera", max_new_points_per_camera, 0);
  c.ge("active_window_frames", active_window_frames, 1)
      .ge("dynamic_search_px", dynamic_search_px, 0.0);
  c.ge("min_shared_points", min_shared_points, 1)
      .ge("point_sample_interval_frames", point_sample_interval_frames, 1);
  c.ge("max_point_samples", max_point_samples, 2).ge("forget_after_frames", forget_after_frames, 1);
  c.ge("forget_interval_frames", forget_interval_frames, 1);
  c.ge("min_sample_baseline_m", min_sample_baseline_m, 0.0);
  c.ge("dynamic_mask_radius_px", dynamic_mask_radius_px, 0.0)
      .ge("refine_interval_frames", refine_interval_frames, 0);
  c.ge("max_refinements_per_frame", max_refinements_per_frame, 0);
  c.in("min_inter_camera_axis_cosine", min_inter_camera_axis_cosine, -1.0, 1.0);
  c.ge("registration_border_px", registration_border_px, 0.0);
  c.ge("dynamic_mask_window_frames", dynamic_mask_window_frames, 0);
  c.ge("min_intra_camera_baseline_m", min_intra_camera_baseline_m, 0.0);
  c.throw_if_any();
}

void PoseOptions::validate() const {
  OptionChecker c("coslam.pose");
  c.ge("grid_cols", grid_cols, 1)
      .ge("grid_rows", grid_rows, 1)
      .ge("per_block", per_block, 1)
      .ge("min_static_points", min_static_points, 0);
  c.ge("stationary_median_px", stationary_median_px, 0.0).ge("min_inliers", min_inliers, 4);
  c.ge("stationary_min_tracks", stationary_min_tracks, 1);
  c.ge("parallax_window_frames", parallax_window_frames, 0)
      .ge("parallax_interval_frames", parallax_interval_frames, 1);
  c.gt("parallax_gate_px", parallax_gate_px, 0.0)
      .in("parallax_max_share", parallax_max_share, 0.0, 1.0);
  c.ge("parallax_moved_ratio", parallax_moved_ratio, 0.0)
      .ge("parallax_min_tracks", parallax_min_tracks, 2);
  c.throw_if_any();
}

void RelocalizationOptions::validate() const {
  OptionChecker c("coslam.relocalization");
  c.ge("recent_frames", recent_frames, 1).gt("min_depth_m", min_depth_m, 0.0);
  c.finite("view_margin", view_margin).ge("view_margin", view_margin, 0.0);
  c.ge("max_candidates", max_candidates, 1);
  c.gt("ratio", ratio, 0.0).le("ratio", ratio, 1.0);
  c.ge("ransac_iterations", ransac_iterations, 1);
  c.throw_if_any();
}

void KeyFrameOptions::validate() const {
  OptionChecker c("coslam.key_frames");
  c.ge("min_interval_frames", min_interval_frames, 1).gt("translation_m", translation_m, 0.0);
  c.gt("rotation_rad", rotation_rad, 0.0).in("min_linked_ratio", min_linked_ratio, 0.0, 1.0);
  c.ge("max_interval_frames", max_interval_frames, min_interval_frames);
  c.ge("window", window, 2)
      .ge("fixed_key_frames", fixed_key_frames, 1)
      .lt("fixed_key_frames", fixed_key_frames, window);
  c.throw_if_any();
  ba.validate();
}

void CoSlamOptions::validate_settings() const {
  OptionChecker c("coslam");
  c.require(!camera_names.empty(), "camera_names", "at least one camera");
  c.gt("pixel_sigma_px", pixel_sigma_px, 0.0).finite("pixel_sigma_px", pixel_sigma_px);
  c.ge("min_dynamic_frames_to_report", min_dynamic_frames_to_report, 1)
      .ge("relocalize_min_inliers", relocalize_min_inliers, 6);
  // Only chooses serial (1) or OpenCV's pool (> 1), which runs one stripe per camera at most:
  // any count >= 1 is a working setting.
  c.ge("num_threads", num_threads, 1);
  c.nested([&] { tracker.validate(); });
  c.nested([&] { classifier.validate(); });
  c.nested([&] { pnp.validate(); });
  c.nested([&] { pose.validate(); });
  c.nested([&] { relocalization.validate(); });
  c.nested([&] { init.validate(); });
  c.nested([&] { marker_detector.validate(); });
  c.nested([&] { mapping.validate(); });
  c.nested([&] { key_frames.validate(); });
  c.nested([&] { scale.validate(); });
  c.nested([&] { moving_object.validate(); });
  c.nested([&] { dynamic_motion.validate(); });
  c.nested([&] { unify.validate(); });
  // The tracker's own range is TrackerOptions::validate()'s; CoSLAM's need on top: a camera
  // given fewer tracks than a pose or a relocalisation needs inliers is lost for good.
  // (Neither minimum is a manifest parameter: the bound is a constant to a manifest's reader.)
  c.ge("tracker.max_features", tracker.max_features,
       std::max(pose.min_inliers, relocalize_min_inliers));
  c.throw_if_any();
}

void CoSlamOptions::validate() const {
  OptionChecker c("coslam");
  c.nested([&] { validate_settings(); });
  c.require(calibrations.size() == camera_names.size(), "calibrations", "one per camera");
  c.throw_if_any();
  for (std::size_t i = 0; i < calibrations.size(); ++i)
    calibrations[i].validate("coslam.calibrations[" + std::to_string(i) + "]");
}

namespace {
// Deterministic runs (synchronous_ba) do not cap a bundle adjustment by wall time: a cap makes
// the result depend on the machine's load (measured: the lockstep CoSLAM manifests diverged from
// their baseline after 5-40 s of simulation on a 2-core machine at load 15-20, and matched it
// byte for byte without the cap). The iteration limit still bounds every solve.
constexpr double kNoWallClockCapS = 1e9;

}  // namespace

CoSlamOptions resolve_options(CoSlamOptions o) {
  o.validate();
  o.classifier.pixel_sigma_px = o.pixel_sigma_px;
  o.pnp.pixel_sigma_px = o.pixel_sigma_px;
  o.init.pixel_sigma_px = o.pixel_sigma_px;
  o.key_frames.ba.pixel_sigma_px = o.pixel_sigma_px;
  if (o.synchronous_ba) {
    o.init.ba.max_solver_time_s = kNoWallClockCapS;
    o.key_frames.ba.max_solver_time_s = kNoWallClockCapS;
  }
  return o;
}

}  // namespace encircle::coslam
