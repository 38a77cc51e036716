#pragma once
// Classification of the observed map points and camera grouping (seed 000 §III-A: "map points
// are classified as static or dynamic"; Zou & Tan's camera groups): this frame's views of every
// linked point, the classifier over them (map.hpp), re-triangulation of static points from their
// samples as parallax grows, and the groups of cameras sharing points. Pure functions over the
// cameras' state and the map.
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "camera_state.hpp"
#include "encircle/coslam/coslam.hpp"
#include "encircle/coslam/map.hpp"
#include "encircle/coslam/moving_region.hpp"

namespace encircle::coslam {

/// Per map point id, its views in this frame set.
using ViewsByPoint = std::unordered_map<std::uint64_t, std::vector<CurrentView>>;

/// `out` cleared and filled with the current views of every map point linked to a track of a
/// usable camera. (Refilled rather than returned: the map's iteration order, which later stages
/// follow, depends on its bucket count, which a cleared map keeps; a run is reproducible either
/// way, and this keeps it the same as before the split.)
void collect_views(const std::vector<CameraRuntime>& cams, const Map& map, ViewsByPoint& out);

/// Static and uncertain points re-triangulated from their samples plus their current views
/// (the original's sequential re-triangulation; MappingOptions::refine_interval_frames, at most
/// max_refinements_per_frame per frame), kept when every view passes the χ²₂ gate `gate_view`
/// and the covariance shrank; then each point's current views enter its sample history.
void refine_and_sample_points(Map& map, const ViewsByPoint& views, std::uint64_t frame,
                              const MappingOptions& mo, double pixel_sigma_px, double gate_view);

/// The motion check of the dynamic points fitted in this frame set (DynamicMotionOptions,
/// moving_region.hpp): each such point's fit at `stamp` enters its history (window_fixes long),
/// then MapPoint::motion_consistent says whether it is reported; points inconsistent for
/// max_inconsistent_frames are erased from the map. Disabled: every fitted point is consistent.
/// `region` is this frame's moving-object region (the prior for points without a velocity).
DynamicMotionStats check_dynamic_motion(Map& map, const ViewsByPoint& views, std::uint64_t frame,
                                        Time stamp, const MovingRegion& region,
                                        const DynamicMotionOptions& o);

/// Camera groups (connected components of cameras sharing at least `min_shared_points`
/// points observed by both in this frame set): per camera the lowest camera index of its
/// group, −1 for a camera that is not tracking. Cameras that are not usable join no group.
std::vector<int> camera_groups(const ViewsByPoint& views, const Map& map,
                               const std::vector<CameraRuntime>& cams, int min_shared_points);

}  // namespace encircle::coslam
