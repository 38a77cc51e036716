#pragma once
// Camera tracking (seed 000 §III-A.2 and §III-A "the camera poses are estimated from the static
// points"): one camera's tracks into its runtime state, its pose by robust PnP on the static
// map, and relocalisation of a lost camera. Each function works on one camera and is given what
// it reads of the rest (the map, the moving-object region, the options).
#include <cstdint>

#include "camera_state.hpp"
#include "encircle/coslam/coslam.hpp"
#include "encircle/coslam/map.hpp"
#include "encircle/coslam/moving_region.hpp"

namespace encircle::coslam {

/// The tracker's output for camera `camera` into its state: ended tracks are unlinked from the
/// map, positions undistorted into the ideal model (a position the lens model cannot invert
/// drops its track), tracks that vanished without a loss record unlinked too.
void ingest_tracks(CameraRuntime& cr, int camera, const TrackedCameraInput& in, Map& map);

/// Median image motion (px) of the tracks that existed in the last frame, or nullopt when fewer
/// than `min_tracks` did.
std::optional<double> median_track_motion(const CameraRuntime& cr, int min_tracks);

/// The pose of a tracking camera at this frame set: held when it stands still
/// (PoseOptions::stationary_median_px), else robust PnP on its tracks linked to static points
/// outside the moving-object region, spatially balanced and weighted by each point's projected
/// uncertainty, from the constant-velocity prediction. Too few inliers: the camera is lost.
/// Reads the map only (cameras may run in parallel).
void update_pose(CameraRuntime& cr, int camera, const Map& map, const MovingRegion& region,
                 const PoseOptions& po, const PnpOptions& pnp, double pixel_sigma_px);

/// The parallax check of a usable camera (PoseOptions::parallax_window_frames): records its
/// background tracks every parallax_interval_frames, fits one rotation to their bearings
/// against the record parallax_window_frames old, and sets the camera's parallax_share,
/// parallax_translation_m, parallax_moved_m and translation_suspect (NaN / false when not run
/// in this set). Reads the map only.
void check_parallax(CameraRuntime& cr, int camera, std::uint64_t frame, const Map& map,
                    const MovingRegion& region, const PoseOptions& po);

/// A lost camera relocalises: BRIEF matches of its tracks against recent static / uncertain
/// points in front of its last pose, then PnP RANSAC; on success it is tracking again and the
/// inlier tracks are linked to their points. Returns whether it relocalised.
bool relocalize(CameraRuntime& cr, int camera, Map& map, std::uint64_t frame,
                const RelocalizationOptions& ro, int max_hamming, int min_inliers,
                const PnpOptions& pnp);

/// A pose/pixel sample for every track of a usable camera, at the pose just estimated, every
/// MappingOptions::track_sample_interval_frames and once the camera moved
/// min_sample_baseline_m (the first sample and the latest max_track_samples − 1 are kept).
void add_track_samples(CameraRuntime& cr, std::uint64_t frame, const MappingOptions& mo);

}  // namespace encircle::coslam
