// The outputs of a frame set (FrameResult: cameras, dynamic points, observed points) and of the
// map (CoSlam::map_points).
#include <algorithm>
#include <cmath>

#include "coslam_impl.hpp"

namespace encircle::coslam {

const char* to_string(CameraState s) {
  switch (s) {
    case CameraState::kUninitialized:
      return "uninitialized";
    case CameraState::kTracking:
      return "tracking";
    case CameraState::kLost:
      return "lost";
  }
  return "unknown";
}

// ---- outputs --------------------------------------------------------------------------------

void CoSlam::Impl::outputs(FrameResult& r) const {
  r.initialized = initialized;
  r.scale = scale_total;
  r.moving_region_valid = region.valid();
  r.moving_region_xy_m = region.centre();
  r.cameras.resize(static_cast<std::size_t>(nc));
  for (int c = 0; c < nc; ++c) {
    const CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    CameraOutput& o = r.cameras[static_cast<std::size_t>(c)];
    o.name = cr.name;
    o.state = cr.state;
    o.has_frame = cr.present;
    o.group = cr.group;
    o.stamp = cr.stamp;
    o.T_world_camera = cr.T_cw.inverse();
    o.covariance = cr.covariance;
    o.num_features = static_cast<int>(cr.order.size());
    o.num_registered = cr.num_registered;
    o.stationary = cr.stationary;
    o.median_motion_px = cr.median_motion_px;
    o.parallax_share = cr.parallax_share;
    o.parallax_translation_m = cr.parallax_translation_m;
    o.parallax_moved_m = cr.parallax_moved_m;
    o.translation_suspect = cr.translation_suspect;
    o.reprojection_rms_px = cr.rms_px;
    o.key_frame = local_mapping.key_frame_now(c);
  }
  if (!initialized) return;
  const Eigen::Vector2d nan(std::nan(""), std::nan(""));
  for (const auto& [id, views] : views_by_point) {
    const MapPoint* p = map.find(id);
    if (p == nullptr || p->point_class != PointClass::kDynamic || p->dynamic_stamp_frame != frame)
      continue;
    if (p->dynamic_frames < opt.min_dynamic_frames_to_report || !p->motion_consistent) continue;
    PointOutput o;
    o.id = id;
    o.p_world = p->p_world;
    o.covariance_m2 = p->covariance_m2;
    o.point_class = p->point_class;
    o.uv_px.assign(static_cast<std::size_t>(nc), nan);
    for (const CurrentView& v : views) {
      if (p->track_id[static_cast<std::size_t>(v.camera)] != v.track_id) continue;
      o.uv_px[static_cast<std::size_t>(v.camera)] = v.view.uv_px;
      ++o.num_views;
    }
    r.dynamic_points.push_back(std::move(o));
  }
  std::sort(r.dynamic_points.begin(), r.dynamic_points.end(),
            [](const PointOutput& a, const PointOutput& b) { return a.id < b.id; });
  if (!opt.report_observations) return;
  for (const auto& [id, views] : views_by_point) {
    const MapPoint* p = map.find(id);
    if (p == nullptr) continue;
    PointOutput o;
    o.id = id;
    o.p_world = p->p_world;
    o.covariance_m2 = p->covariance_m2;
    o.point_class = p->point_class;
    o.decision = p->last_decision;
    o.created_frame = p->created_frame;
    o.uv_px.assign(static_cast<std::size_t>(nc), nan);
    for (const CurrentView& v : views) {
      if (p->track_id[static_cast<std::size_t>(v.camera)] != v.track_id) continue;
      o.uv_px[static_cast<std::size_t>(v.camera)] = v.view.uv_px;
      ++o.num_views;
    }
    if (o.num_views > 0) r.observed_points.push_back(std::move(o));
  }
  std::sort(r.observed_points.begin(), r.observed_points.end(),
            [](const PointOutput& a, const PointOutput& b) { return a.id < b.id; });
}

std::vector<PointOutput> CoSlam::map_points(PointClass point_class) const {
  std::vector<PointOutput> out;
  for (const auto& [id, p] : impl_->map.points()) {
    if (p.point_class != point_class) continue;
    PointOutput o;
    o.id = id;
    o.p_world = p.p_world;
    o.covariance_m2 = p.covariance_m2;
    o.point_class = p.point_class;
    o.num_views = p.num_linked();
    out.push_back(std::move(o));
  }
  std::sort(out.begin(), out.end(),
            [](const PointOutput& a, const PointOutput& b) { return a.id < b.id; });
  return out;
}

}  // namespace encircle::coslam
