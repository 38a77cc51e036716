// Camera tracking: ingest of one camera's tracks, its pose, relocalisation (tracking.hpp).
#include "tracking.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>

#include "encircle/core/quantile.hpp"

namespace encircle::coslam {

void ingest_tracks(CameraRuntime& cr, int camera, const TrackedCameraInput& in, Map& map) {
  cr.present = in.present;
  if (!in.present) return;
  cr.stamp = in.stamp;
  cr.grey = in.grey;
  cr.markers.reset();
  if (in.grey.empty()) cr.markers = in.markers;
  for (const auto& l : in.lost) {
    cr.tracks.erase(l.id);
    map.on_track_lost(camera, l.id);
  }
  // Undistort all positions at once into the ideal model (the identity without distortion). A
  // position the lens model cannot invert (NaN) drops its track: it is unlinked below.
  std::vector<Eigen::Vector2d> raw(in.tracks.size());
  for (std::size_t i = 0; i < in.tracks.size(); ++i)
    raw[i] = Eigen::Vector2d(in.tracks[i].x_px, in.tracks[i].y_px);
  const std::vector<Eigen::Vector2d> uv = cr.camera.undistort_px(raw);
  std::unordered_map<std::uint64_t, TrackInfo> next;
  next.reserve(in.tracks.size() * 2);
  cr.order.clear();
  for (std::size_t i = 0; i < in.tracks.size(); ++i) {
    const auto& t = in.tracks[i];
    if (!uv[i].allFinite()) continue;
    auto it = cr.tracks.find(t.id);
    const bool existed = it != cr.tracks.end();
    TrackInfo info = existed ? std::move(it->second) : TrackInfo{};
    info.prev_uv_px = info.uv_px;
    info.has_prev_uv = existed;
    info.uv_px = uv[i];
    info.raw_px = cv::Point2f(t.x_px, t.y_px);
    info.age = t.age_frames;
    next.emplace(t.id, std::move(info));
    cr.order.push_back(t.id);
  }
  // Track-set path: the descriptors computed by the front-end in this frame.
  if (in.grey.empty()) {
    for (const auto& d : in.descriptors) {
      const auto it = next.find(d.id);
      if (it == next.end()) continue;  // its position did not undistort: dropped above
      it->second.descriptor = d.descriptor;
      it->second.received_descriptor = true;
      // A point made from this track before its descriptor arrived takes this one.
      if (MapPoint* p = map.point_of_track(camera, d.id); p != nullptr && !p->has_descriptor) {
        p->descriptor = d.descriptor;
        p->has_descriptor = true;
      }
    }
  }
  // Tracks that disappeared without a loss record (another tracker's convention): unlink.
  for (const auto& [id, info] : cr.tracks) {
    if (next.find(id) == next.end()) map.on_track_lost(camera, id);
  }
  cr.tracks = std::move(next);
}

std::optional<double> median_track_motion(const CameraRuntime& cr, int min_tracks) {
  std::vector<double> motion;
  motion.reserve(cr.order.size());
  for (std::uint64_t id : cr.order) {
    const TrackInfo& t = cr.tracks.find(id)->second;
    if (t.has_prev_uv) motion.push_back((t.uv_px - t.prev_uv_px).norm());
  }
  if (static_cast<int>(motion.size()) < min_tracks || motion.empty()) return std::nullopt;
  // The sample median x[n/2] (the upper middle one of an even count).
  return quantile_in_place(std::span<double>(motion), 0.5, QuantileRule::kSample);
}

void update_pose(CameraRuntime& cr, int camera, const Map& map, const MovingRegion& region,
                 const PoseOptions& po, const PnpOptions& pnp, double pixel_sigma_px) {
  const geometry::CameraModel& K = cr.ideal;
  // Standing still? Median image motion of every track that existed in the last frame.
  cr.stationary = false;
  cr.median_motion_px = 0.0;
  if (const auto median = median_track_motion(cr, po.stationary_min_tracks)) {
    cr.median_motion_px = *median;
    if (cr.median_motion_px < po.stationary_median_px) {
      cr.stationary = true;
      cr.T_cw_prev = cr.T_cw;  // zero velocity
      cr.has_prev = true;
      cr.lost_frames = 0;
      return;
    }
  }
  // Static points, spatially balanced: at most per_block per image block, the longest-standing
  // points first (ties by id: deterministic).
  struct Cand {
    const MapPoint* p;
    Eigen::Vector2d uv;
    int block;
  };
  std::vector<Cand> stat, unc;
  for (std::uint64_t id : cr.order) {
    const MapPoint* p = map.point_of_track(camera, id);
    if (p == nullptr || p->point_class == PointClass::kDynamic) continue;
    if (region.contains(p->p_world)) continue;
    const Eigen::Vector2d& uv = cr.tracks.find(id)->second.uv_px;
    const int bx =
        std::clamp(static_cast<int>(uv.x() * po.grid_cols / K.width_px), 0, po.grid_cols - 1);
    const int by =
        std::clamp(static_cast<int>(uv.y() * po.grid_rows / K.height_px), 0, po.grid_rows - 1);
    const bool seasoned = po.uncertain_min_frames >= 0 && p->motion_verified &&
                          p->consistent_frames >= po.uncertain_min_frames;
    (p->point_class == PointClass::kStatic || seasoned ? stat : unc)
        .push_back(Cand{p, uv, by * po.grid_cols + bx});
  }
  if (static_cast<int>(stat.size()) < po.min_static_points)
    stat.insert(stat.end(), unc.begin(), unc.end());
  std::sort(stat.begin(), stat.end(), [](const Cand& a, const Cand& b) {
    if (a.p->point_class != b.p->point_class) return a.p->point_class == PointClass::kStatic;
    return a.p->class_since_frame != b.p->class_since_frame
               ? a.p->class_since_frame < b.p->class_since_frame
               : a.p->id < b.p->id;
  });
  std::vector<int> used(static_cast<std::size_t>(po.grid_cols * po.grid_rows), 0);
  std::vector<Eigen::Vector3d> P;
  std::vector<Eigen::Vector2d> uv;
  std::vector<const MapPoint*> pts;
  for (const Cand& k : stat) {
    if (used[static_cast<std::size_t>(k.block)]++ >= po.per_block) continue;
    P.push_back(k.p->p_world);
    uv.push_back(k.uv);
    pts.push_back(k.p);
  }
  // Constant-velocity prediction: T(t+1) ≈ (T(t)·T(t−1)⁻¹)·T(t).
  // (Re-orthonormalised: Isometry3d::inverse() transposes, so composing poses with a rotation
  // that is orthonormal only to rounding would amplify the defect about 3x per frame.)
  const Eigen::Isometry3d prior =
      cr.has_prev && po.constant_velocity_prior
          ? orthonormalized((cr.T_cw * cr.T_cw_prev.inverse()) * cr.T_cw)
          : cr.T_cw;
  // Weights from each point's own uncertainty projected at the prior: σ² / (σ² + σ_point²),
  // σ_point² the mean per-axis variance of the projected 2 × 2 covariance (half its trace). A
  // point at or behind the prior's centre keeps weight 1 (its projection has no Jacobian; PnP
  // itself rejects it).
  constexpr double kMinDepth = 1e-6;
  std::vector<double> w(P.size(), 1.0);
  const double s2 = pixel_sigma_px * pixel_sigma_px;
  for (std::size_t i = 0; i < P.size(); ++i) {
    const Eigen::Vector3d pc = prior * P[i];
    if (!(pc.z() > kMinDepth)) continue;
    const Eigen::Matrix<double, 2, 3> J = projection_jacobian(K, pc) * prior.linear();
    w[i] = s2 / (s2 + 0.5 * (J * pts[i]->covariance_m2 * J.transpose()).trace());
  }
  const PnpResult pr = solve_pnp(P, uv, K, pnp, prior, w);
  if (!pr.ok || pr.num_inliers < po.min_inliers) {
    cr.state = CameraState::kLost;
    cr.lost_frames = 1;
    cr.num_registered = pr.num_inliers;
    return;
  }
  cr.T_cw_prev = cr.T_cw;
  cr.has_prev = true;
  cr.T_cw = pr.T_camera_world;
  cr.covariance = pr.covariance;
  cr.num_registered = pr.num_inliers;
  cr.rms_px = pr.rms_px;
  cr.lost_frames = 0;
}

void check_parallax(CameraRuntime& cr, int camera, std::uint64_t frame, const Map& map,
                    const MovingRegion& region, const PoseOptions& po) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  cr.parallax_share = cr.parallax_translation_m = cr.parallax_moved_m = kNaN;
  cr.translation_suspect = false;
  if (po.parallax_window_frames <= 0 ||
      frame % static_cast<std::uint64_t>(po.parallax_interval_frames) != 0)
    return;
  const geometry::CameraModel& K = cr.ideal;
  // This frame's record: background tracks with the depth of their point at this pose.
  ParallaxSnapshot now;
  now.frame = frame;
  now.T_cw = cr.T_cw;
  for (std::uint64_t id : cr.order) {
    const MapPoint* p = map.point_of_track(camera, id);
    if (p == nullptr ||
        (p->point_class != PointClass::kStatic && p->point_class != PointClass::kUncertain))
      continue;
    if (region.contains(p->p_world)) continue;
    const double z = (cr.T_cw * p->p_world).z();
    if (!(z > 0.0)) continue;
    now.tracks.emplace(id, std::make_pair(cr.tracks.find(id)->second.uv_px, z));
  }
  // The oldest record at least the window old is the reference; older ones are dropped.
  const auto window = static_cast<std::uint64_t>(po.parallax_window_frames);
  while (cr.parallax_history.size() >= 2 && cr.parallax_history[1].frame + window <= frame)
    cr.parallax_history.pop_front();
  const ParallaxSnapshot* then = nullptr;
  if (!cr.parallax_history.empty() && cr.parallax_history.front().frame + window <= frame)
    then = &cr.parallax_history.front();
  if (then != nullptr) {
    const Eigen::Matrix3d K_inv = K.camera_matrix().inverse();
    std::vector<Eigen::Vector3d> b0, b1;
    std::vector<double> inv_depth;
    for (const auto& [id, rec] : then->tracks) {
      const auto t = cr.tracks.find(id);
      if (t == cr.tracks.end()) continue;
      b0.push_back(K_inv * rec.first.homogeneous());
      b1.push_back(K_inv * t->second.uv_px.homogeneous());
      inv_depth.push_back(1.0 / rec.second);
    }
    if (static_cast<int>(b0.size()) >= po.parallax_min_tracks) {
      // Sorted for determinism (the records are hash maps): by bearing, then inverse depth.
      std::vector<std::size_t> order(b0.size());
      for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
      std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        if (b0[a].x() != b0[b].x()) return b0[a].x() < b0[b].x();
        if (b0[a].y() != b0[b].y()) return b0[a].y() < b0[b].y();
        return inv_depth[a] < inv_depth[b];
      });
      std::vector<Eigen::Vector3d> s0, s1;
      std::vector<double> w;
      for (std::size_t i : order) {
        s0.push_back(b0[i]);
        s1.push_back(b1[i]);
        w.push_back(inv_depth[i]);
      }
      const RotationFit fit = fit_rotation(s0, s1, po.parallax_gate_px / K.fx_px());
      // Translating by t past points at inverse depths w leaves |t|·|w − c| after the best
      // rotation (c: the inverse depth the rotation absorbs): |t| ≈ median residual / median
      // |w − median w|.
      std::vector<double> ws = w;
      const double w_med = quantile_in_place(std::span<double>(ws), 0.5, QuantileRule::kSample);
      for (double& x : ws) x = std::abs(x - w_med);
      const double spread = quantile_in_place(std::span<double>(ws), 0.5, QuantileRule::kSample);
      cr.parallax_share = fit.explained_share;
      cr.parallax_translation_m = spread > 0.0 ? fit.median_residual_rad / spread : kNaN;
      cr.parallax_moved_m =
          (cr.T_cw.inverse().translation() - then->T_cw.inverse().translation()).norm();
      cr.translation_suspect =
          fit.explained_share < po.parallax_max_share && std::isfinite(cr.parallax_translation_m) &&
          cr.parallax_moved_m < po.parallax_moved_ratio * cr.parallax_translation_m;
    }
  }
  cr.parallax_history.push_back(std::move(now));
}

bool relocalize(CameraRuntime& cr, int camera, Map& map, std::uint64_t frame,
                const RelocalizationOptions& ro, int max_hamming, int min_inliers,
                const PnpOptions& pnp) {
  ++cr.lost_frames;
  // Candidate points: static or uncertain, with a descriptor, seen recently, and in front of
  // the camera's last pose within a generous field of view (repetitive texture elsewhere in
  // the map would defeat the ratio test); newest first, bounded.
  const geometry::CameraModel& K = cr.ideal;
  const double mx = ro.view_margin * K.width_px, my = ro.view_margin * K.height_px;
  std::vector<const MapPoint*> cand;
  for (const auto& [id, p] : map.points()) {
    if (p.point_class == PointClass::kDynamic || p.point_class == PointClass::kFalse ||
        !p.has_descriptor)
      continue;
    if (p.last_seen_frame + static_cast<std::uint64_t>(ro.recent_frames) < frame) continue;
    const Eigen::Vector3d pc = cr.T_cw * p.p_world;
    if (pc.z() < ro.min_depth_m) continue;
    const Eigen::Vector2d uv = K.project_ideal(pc);
    if (uv.x() < -mx || uv.x() > K.width_px + mx || uv.y() < -my || uv.y() > K.height_px + my)
      continue;
    cand.push_back(&p);
  }
  std::sort(cand.begin(), cand.end(), [](const MapPoint* a, const MapPoint* b) {
    return a->last_seen_frame != b->last_seen_frame ? a->last_seen_frame > b->last_seen_frame
                                                    : a->id < b->id;
  });
  if (cand.size() > static_cast<std::size_t>(ro.max_candidates))
    cand.resize(static_cast<std::size_t>(ro.max_candidates));
  std::vector<PointDescriptor> pd, td;
  for (const MapPoint* p : cand) pd.push_back(p->descriptor);
  std::vector<std::uint64_t> tid;  // the tracks matched: those with a descriptor
  for (std::uint64_t id : cr.order) {
    if (!cr.has_descriptor(id)) continue;
    tid.push_back(id);
    td.push_back(cr.descriptor(id, frame));
  }
  const auto m = match_descriptors(td, pd, max_hamming, ro.ratio);
  if (static_cast<int>(m.size()) < min_inliers) return false;
  std::vector<Eigen::Vector3d> P;
  std::vector<Eigen::Vector2d> uv;
  for (const auto& [ti, pi] : m) {
    P.push_back(cand[static_cast<std::size_t>(pi)]->p_world);
    uv.push_back(cr.tracks[tid[static_cast<std::size_t>(ti)]].uv_px);
  }
  PnpOptions po = pnp;
  po.ransac_iterations = ro.ransac_iterations;
  const PnpResult pr = solve_pnp(P, uv, cr.ideal, po);
  if (!pr.ok || pr.num_inliers < min_inliers) return false;
  cr.T_cw = pr.T_camera_world;
  cr.T_cw_prev = cr.T_cw;
  cr.has_prev = false;
  cr.covariance = pr.covariance;
  cr.num_registered = pr.num_inliers;
  cr.rms_px = pr.rms_px;
  cr.state = CameraState::kTracking;
  cr.lost_frames = 0;
  for (std::size_t k = 0; k < m.size(); ++k) {
    if (pr.inliers[k])
      map.link(cand[static_cast<std::size_t>(m[k].second)]->id, camera,
               cr.order[static_cast<std::size_t>(m[k].first)]);
  }
  return true;
}

void add_track_samples(CameraRuntime& cr, std::uint64_t frame, const MappingOptions& mo) {
  for (std::uint64_t id : cr.order) {
    TrackInfo& t = cr.tracks[id];
    if (!t.samples.empty() && frame < t.samples.back().frame + static_cast<std::uint64_t>(
                                                                   mo.track_sample_interval_frames))
      continue;
    if (!t.samples.empty() &&
        (t.samples.back().T_camera_world.inverse().translation() - cr.T_cw.inverse().translation())
                .norm() < mo.min_sample_baseline_m) {
      continue;
    }
    if (static_cast<int>(t.samples.size()) >= mo.max_track_samples)
      t.samples.erase(t.samples.begin() + 1);
    t.samples.push_back(TrackSample{frame, t.uv_px, cr.T_cw});
  }
}

}  // namespace encircle::coslam
