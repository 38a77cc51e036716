// Scale-drift correction, one stage of the frame loop (scale.hpp: the signals, the bounded
// factor and the update's decision): every options.interval_frames sets, the map as it stands
// is handed to plan_scale_correction(), and a correction rescales the map points, their
// samples, every camera pose and the local-mapping window about the cameras' centroid.
#include <cstdint>
#include <utility>
#include <vector>

#include "coslam_impl.hpp"

namespace encircle::coslam {

void CoSlam::Impl::correct_scale(FrameResult& r) {
  const ScaleCorrectionOptions& so = opt.scale;
  if (so.signal == ScaleSignal::kNone ||
      frame % static_cast<std::uint64_t>(so.interval_frames) != 0)
    return;
  ScaleInputs in;
  for (int c = 0; c < nc; ++c) {
    if (!usable(c)) continue;
    const CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    in.camera_centres_world.push_back(cr.T_cw.inverse().translation());
    if (so.signal != ScaleSignal::kCameraHeight) continue;
    std::vector<Eigen::Vector3d> pts;
    for (std::uint64_t id : cr.order) {
      const MapPoint* p = map.point_of_track(c, id);
      if (p != nullptr && p->point_class == PointClass::kStatic) pts.push_back(p->p_world);
    }
    in.static_points_world.push_back(std::move(pts));
  }
  if (so.signal == ScaleSignal::kTargetHeight) {
    for (const auto& [id, views] : views_by_point) {
      const MapPoint* p = map.find(id);
      if (p != nullptr && p->point_class == PointClass::kDynamic && p->dynamic_stamp_frame == frame)
        in.target_points_world.push_back(p->p_world);
    }
  }
  const auto correction = plan_scale_correction(in, so);
  if (!correction) return;
  apply_scale(correction->factor, correction->pivot_world);
  r.scale_correction = *correction;
}

void CoSlam::Impl::apply_scale(double f, const Eigen::Vector3d& pivot) {
  auto scale_point = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector3d(pivot + f * (p - pivot));
  };
  auto scale_pose = [&](const Eigen::Isometry3d& T_cw) {
    Eigen::Isometry3d T_wc = T_cw.inverse();
    T_wc.translation() = scale_point(T_wc.translation());
    return T_wc.inverse();
  };
  for (const auto& [id, p0] : map.points()) {
    MapPoint& p = *map.find(id);
    p.p_world = scale_point(p.p_world);
    p.anchor_world = scale_point(p.anchor_world);
    for (DynamicFix& fx : p.dynamic_fixes) fx.p_world = scale_point(fx.p_world);
    p.covariance_m2 *= f * f;
    p.anchor_covariance_m2 *= f * f;
    for (PointSample& s : p.samples) s.view.T_camera_world = scale_pose(s.view.T_camera_world);
  }
  for (CameraRuntime& cr : cams) {
    cr.T_cw = scale_pose(cr.T_cw);
    cr.T_cw_prev = scale_pose(cr.T_cw_prev);
    for (auto& [id, t] : cr.tracks) {
      for (TrackSample& s : t.samples) s.T_camera_world = scale_pose(s.T_camera_world);
    }
  }
  local_mapping.rescale(scale_pose);
  scale_total *= f;
}

}  // namespace encircle::coslam
