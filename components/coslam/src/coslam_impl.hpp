#pragma once
// Private state of CoSlam: the frame loop (src/coslam.cpp) over the modules — camera tracking
// (tracking.hpp), classification and camera grouping (classification.hpp), new points and
// registration (src/mapping.cpp), key frames and the bundle adjustment job (local_mapping.hpp),
// the moving-object region (moving_region.hpp), scale correction (scale.hpp) and the outputs
// (src/outputs.cpp). What stays here is what several of them read in one frame set.
#include <cstdint>
#include <vector>

#include "camera_state.hpp"
#include "classification.hpp"
#include "encircle/coslam/coslam.hpp"
#include "encircle/coslam/moving_region.hpp"
#include "local_mapping.hpp"

namespace encircle::coslam {

/// The options as the pipeline runs them (options.cpp): validated, the one pixel σ propagated
/// into every nested gate, and the BA's wall-clock cap lifted in synchronous mode.
CoSlamOptions resolve_options(CoSlamOptions o);

struct CoSlam::Impl {
  explicit Impl(CoSlamOptions o);

  FrameResult run(Time stamp, std::span<const TrackedCameraInput> inputs, double tracking_ms);
  bool try_initialize(FrameResult& r);
  void classify(FrameResult& r);
  void group_cameras();
  void map_inter_camera(FrameResult& r);
  void register_points(FrameResult& r);
  void map_intra_camera(FrameResult& r);
  void unify_duplicates(FrameResult& r);
  void forget_old_points();
  void correct_scale(FrameResult& r);
  void update_moving_region(Time stamp);
  void apply_scale(double factor, const Eigen::Vector3d& pivot);
  void outputs(FrameResult& r) const;

  const PointDescriptor& descriptor(int c, std::uint64_t track_id) {
    return cams[static_cast<std::size_t>(c)].descriptor(track_id, frame);
  }
  View view_of(int c, const Eigen::Vector2d& uv) const {
    return cams[static_cast<std::size_t>(c)].view_of(uv);
  }
  bool usable(int c) const { return cams[static_cast<std::size_t>(c)].usable(); }

  CoSlamOptions opt;
  int nc = 0;
  std::vector<CameraRuntime> cams;
  Map map;
  std::uint64_t frame = 0;
  bool initialized = false;
  double scale_total = 1.0;
  double gate_view = 0.0;  // χ²₂(1 − α)
  double epipolar_gate_px = 0.0;
  ViewsByPoint views_by_point;  // this frame set's views of every linked point
  LocalMapping local_mapping;
  MovingRegion region;
  std::vector<RegionImageBox> region_box;  // per camera, this frame (empty when none)
};

}  // namespace encircle::coslam
