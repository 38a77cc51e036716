// New map points (seed 000 §III-A: "new map points can be generated using the feature matches
// from a single camera or multiple cameras") and re-registration of active points into the
// cameras that do not observe them (the original's activeMapPointsRegister /
// currentMapPointsRegister, research/slam_anchors.md §1.3).
#include <algorithm>
#include <cmath>

#include "coslam_impl.hpp"

namespace encircle::coslam {

namespace {

bool depth_ok(const View& v, const Eigen::Vector3d& p, double lo, double hi) {
  const double z = (v.T_camera_world * p).z();
  return z >= lo && z <= hi;
}

}  // namespace

void CoSlam::Impl::map_inter_camera(FrameResult& r) {
  const MappingOptions& mo = opt.mapping;
  const double s2 = opt.pixel_sigma_px * opt.pixel_sigma_px;
  for (int i = 0; i < nc; ++i) {
    for (int j = i + 1; j < nc; ++j) {
      if (!usable(i) || !usable(j)) continue;
      CameraRuntime& ci = cams[static_cast<std::size_t>(i)];
      CameraRuntime& cj = cams[static_cast<std::size_t>(j)];
      // Cameras of one group, or whose optical axes are within 60° (they may overlap again).
      const Eigen::Vector3d zi = ci.T_cw.linear().row(2).transpose(),
                            zj = cj.T_cw.linear().row(2).transpose();
      if (ci.group != cj.group && zi.dot(zj) < mo.min_inter_camera_axis_cosine) continue;
      std::vector<std::uint64_t> a, b;
      // Unmapped tracks with a descriptor (on the track-set path, one received).
      for (std::uint64_t id : ci.order) {
        if (map.point_of_track(i, id) == nullptr && ci.has_descriptor(id)) a.push_back(id);
      }
      for (std::uint64_t id : cj.order) {
        if (map.point_of_track(j, id) == nullptr && cj.has_descriptor(id)) b.push_back(id);
      }
      if (a.empty() || b.empty()) continue;
      std::vector<const PointDescriptor*> da(a.size()), db(b.size());
      for (std::size_t k = 0; k < a.size(); ++k) da[k] = &descriptor(i, a[k]);
      for (std::size_t k = 0; k < b.size(); ++k) db[k] = &descriptor(j, b[k]);
      // Fundamental matrix from the poses: x_jᵀ F x_i = 0, F = K_j⁻ᵀ [t]× R K_i⁻¹ with (R, t) =
      // T_j·T_i⁻¹.
      const Eigen::Isometry3d T_ji = cj.T_cw * ci.T_cw.inverse();
      const Eigen::Matrix3d Ki_inv = ci.ideal.camera_matrix().inverse();
      const Eigen::Matrix3d Kj_inv = cj.ideal.camera_matrix().inverse();
      const Eigen::Matrix3d F =
          Kj_inv.transpose() * skew(T_ji.translation()) * T_ji.linear() * Ki_inv;
      std::vector<int> best_of_a(a.size(), -1), best_d_a(a.size(), 1 << 20),
          second_d_a(a.size(), 1 << 20);
      std::vector<int> best_of_b(b.size(), -1), best_d_b(b.size(), 1 << 20);
      std::vector<Eigen::Vector3d> xb(b.size());
      for (std::size_t k = 0; k < b.size(); ++k) xb[k] = cj.tracks[b[k]].uv_px.homogeneous();
      for (std::size_t ka = 0; ka < a.size(); ++ka) {
        const Eigen::Vector3d l = F * ci.tracks[a[ka]].uv_px.homogeneous();
        const double norm = std::hypot(l.x(), l.y());
        if (!(norm > 0.0)) continue;
        for (std::size_t kb = 0; kb < b.size(); ++kb) {
          if (std::abs(l.dot(xb[kb])) > epipolar_gate_px * norm) continue;
          const int d = hamming_distance(*da[ka], *db[kb]);
          if (d < best_d_a[ka]) {
            second_d_a[ka] = best_d_a[ka];
            best_d_a[ka] = d;
            best_of_a[ka] = static_cast<int>(kb);
          } else if (d < second_d_a[ka]) {
            second_d_a[ka] = d;
          }
          if (d < best_d_b[kb]) {
            best_d_b[kb] = d;
            best_of_b[kb] = static_cast<int>(ka);
          }
        }
      }
      for (std::size_t ka = 0; ka < a.size(); ++ka) {
        const int kb = best_of_a[ka];
        if (kb < 0 || best_d_a[ka] > mo.max_hamming || best_d_a[ka] >= mo.ratio * second_d_a[ka])
          continue;
        if (best_of_b[static_cast<std::size_t>(kb)] != static_cast<int>(ka)) continue;
        const std::uint64_t ta = a[ka], tb = b[static_cast<std::size_t>(kb)];
        const std::vector<View> vs{view_of(i, ci.tracks[ta].uv_px),
                                   view_of(j, cj.tracks[tb].uv_px)};
        const Triangulation t =
            triangulate(vs, TriangulationOptions{.pixel_sigma_px = opt.pixel_sigma_px});
        if (!t.ok() || t.parallax_rad < mo.min_parallax_rad) continue;
        bool ok = true;
        for (const View& v : vs) {
          const auto e = reprojection_residual(v, t.p_world);
          ok = ok && e && e->squaredNorm() / s2 <= gate_view &&
               depth_ok(v, t.p_world, mo.min_depth_m, mo.max_depth_m);
        }
        if (!ok) continue;
        const std::vector<CurrentView> cv{CurrentView{i, ta, vs[0]}, CurrentView{j, tb, vs[1]}};
        const std::uint64_t id =
            map.add_point(t.p_world, t.covariance_m2, cv, frame, PointClass::kUncertain);
        MapPoint* p = map.find(id);
        p->descriptor = *da[ka];
        p->has_descriptor = true;
        views_by_point[id] = cv;
        ++r.new_points;
      }
    }
  }
}

void CoSlam::Impl::register_points(FrameResult& r) {
  const MappingOptions& mo = opt.mapping;
  // The side of the cells the unregistered tracks are binned in: a search structure only (the
  // gate radius decides which tracks are candidates), but it sets the order candidates are met
  // in, hence which of two equally distant descriptors wins: fixed, not an option.
  constexpr int kCell = 16;
  for (int c = 0; c < nc; ++c) {
    if (!usable(c)) continue;
    CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    const geometry::CameraModel& K = cr.ideal;
    const int gw = K.width_px / kCell + 1, gh = K.height_px / kCell + 1;
    std::vector<std::vector<std::uint64_t>> grid(static_cast<std::size_t>(gw * gh));
    for (std::uint64_t id : cr.order) {
      if (map.point_of_track(c, id) != nullptr || !cr.has_descriptor(id)) continue;
      const Eigen::Vector2d& uv = cr.tracks[id].uv_px;
      const int gx = std::clamp(static_cast<int>(uv.x()) / kCell, 0, gw - 1),
                gy = std::clamp(static_cast<int>(uv.y()) / kCell, 0, gh - 1);
      grid[static_cast<std::size_t>(gy * gw + gx)].push_back(id);
    }
    // Points in a fixed order (by id) so the greedy assignment is deterministic.
    std::vector<std::uint64_t> ids;
    for (const auto& [id, p] : map.points()) {
      if (p.track_id[static_cast<std::size_t>(c)] != 0 || !p.has_descriptor) continue;
      if (p.point_class == PointClass::kFalse) continue;
      if (p.last_seen_frame + static_cast<std::uint64_t>(mo.active_window_frames) < frame) continue;
      ids.push_back(id);
    }
    std::sort(ids.begin(), ids.end());
    const double s2 = opt.pixel_sigma_px * opt.pixel_sigma_px;
    for (std::uint64_t pid : ids) {
      const MapPoint& p = *map.find(pid);
      const Eigen::Vector3d pc = cr.T_cw * p.p_world;
      if (pc.z() < mo.min_depth_m || pc.z() > mo.max_depth_m) continue;
      const Eigen::Vector2d uv = K.project_ideal(pc);
      if (!K.contains(uv, mo.registration_border_px)) continue;
      const Eigen::Matrix<double, 2, 3> J = projection_jacobian(K, pc) * cr.T_cw.linear();
      const Eigen::Matrix2d S = J * p.covariance_m2 * J.transpose();
      double radius = std::sqrt(gate_view * (s2 + S.trace()));
      if (p.point_class == PointClass::kDynamic) radius += mo.dynamic_search_px;
      const int x0 = std::max(0, static_cast<int>((uv.x() - radius) / kCell)),
                x1 = std::min(gw - 1, static_cast<int>((uv.x() + radius) / kCell));
      const int y0 = std::max(0, static_cast<int>((uv.y() - radius) / kCell)),
                y1 = std::min(gh - 1, static_cast<int>((uv.y() + radius) / kCell));
      int best = 1 << 20, second = 1 << 20;
      std::uint64_t best_id = 0;
      for (int gy = y0; gy <= y1; ++gy) {
        for (int gx = x0; gx <= x1; ++gx) {
          for (std::uint64_t tid : grid[static_cast<std::size_t>(gy * gw + gx)]) {
            if (map.point_of_track(c, tid) != nullptr) continue;  // taken by an earlier point
            if ((cr.tracks[tid].uv_px - uv).squaredNorm() > radius * radius) continue;
            const int d = hamming_distance(p.descriptor, descriptor(c, tid));
            if (d < best) {
              second = best;
              best = d;
              best_id = tid;
            } else if (d < second) {
              second = d;
            }
          }
        }
      }
      if (best_id == 0 || best > mo.max_hamming || best >= mo.ratio * second) continue;
      map.link(pid, c, best_id);
      views_by_point[pid].push_back(CurrentView{c, best_id, view_of(c, cr.tracks[best_id].uv_px)});
      ++r.registered_points;
    }
  }
}

void CoSlam::Impl::map_intra_camera(FrameResult& r) {
  const MappingOptions& mo = opt.mapping;
  const double s2 = opt.pixel_sigma_px * opt.pixel_sigma_px;
  const double cos_min = std::cos(mo.min_parallax_rad);
  for (int c = 0; c < nc; ++c) {
    if (!usable(c)) continue;
    CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    const geometry::CameraModel& K = cr.ideal;
    const Eigen::Isometry3d T_wc = cr.T_cw.inverse();
    // Where the moving object is in this camera: every dynamic point re-triangulated within the
    // last second, projected with this camera's pose (also where this camera itself has no
    // dynamic views); single-camera mapping stays away from it.
    std::vector<Eigen::Vector2d> dyn_px;
    for (const auto& [pid, p] : map.points()) {
      if (p.point_class != PointClass::kDynamic ||
          p.dynamic_stamp_frame + static_cast<std::uint64_t>(mo.dynamic_mask_window_frames) < frame)
        continue;
      const Eigen::Vector3d pc = cr.T_cw * p.p_world;
      if (pc.z() <= mo.min_depth_m) continue;
      const Eigen::Vector2d uv = K.project_ideal(pc);
      if (K.contains(uv, -mo.dynamic_mask_radius_px)) dyn_px.push_back(uv);
    }
    const double mask2 = mo.dynamic_mask_radius_px * mo.dynamic_mask_radius_px;
    int made = 0;
    for (std::uint64_t id : cr.order) {
      if (made >= mo.max_new_points_per_camera) break;
      TrackInfo& t = cr.tracks[id];
      if (static_cast<int>(t.age) < mo.min_track_age_frames || t.samples.size() < 2) continue;
      if (map.point_of_track(c, id) != nullptr) continue;
      if (std::any_of(dyn_px.begin(), dyn_px.end(), [&](const Eigen::Vector2d& d) {
            return (d - t.uv_px).squaredNorm() < mask2;
          }))
        continue;
      if (region_box[static_cast<std::size_t>(c)].contains(t.uv_px)) continue;
      // Quick parallax test between the first sample's ray and the current one.
      const TrackSample& s0 = t.samples.front();
      const Eigen::Isometry3d T_wc0 = s0.T_camera_world.inverse();
      const Eigen::Vector3d r0 = (T_wc0.linear() * K.ray_ideal(s0.uv_px)).normalized();
      const Eigen::Vector3d r1 = (T_wc.linear() * K.ray_ideal(t.uv_px)).normalized();
      if (r0.dot(r1) > cos_min) continue;
      if ((T_wc0.translation() - T_wc.translation()).norm() < mo.min_intra_camera_baseline_m)
        continue;
      std::vector<View> vs;
      for (const TrackSample& s : t.samples) {
        if (s.frame != frame) vs.push_back(View{s.T_camera_world, &K, s.uv_px});
      }
      vs.push_back(view_of(c, t.uv_px));
      const Triangulation tr =
          triangulate(vs, TriangulationOptions{.pixel_sigma_px = opt.pixel_sigma_px});
      if (!tr.ok() || tr.parallax_rad < mo.min_parallax_rad) continue;
      bool ok = depth_ok(vs.back(), tr.p_world, mo.min_depth_m, mo.max_depth_m);
      for (const View& v : vs) {
        const auto e = reprojection_residual(v, tr.p_world);
        ok = ok && e && e->squaredNorm() / s2 <= gate_view;
      }
      if (!ok) continue;
      const std::vector<CurrentView> cv{CurrentView{c, id, vs.back()}};
      const std::uint64_t pid =
          map.add_point(tr.p_world, tr.covariance_m2, cv, frame, PointClass::kUncertain);
      MapPoint* p = map.find(pid);
      p->motion_verified =
          (T_wc0.translation() - T_wc.translation()).norm() >= opt.classifier.confirm_baseline_m;
      // Track-set path: a track whose descriptor has not arrived yet gives a point that is
      // tracked but not re-registered or relocalised against until it has one.
      if (cr.has_descriptor(id)) {
        p->descriptor = descriptor(c, id);
        p->has_descriptor = true;
      }
      views_by_point[pid] = cv;
      ++made;
      ++r.new_points;
    }
  }
}

}  // namespace encircle::coslam
