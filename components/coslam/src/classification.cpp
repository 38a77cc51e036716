// Classification of the observed map points and camera grouping (classification.hpp).
#include "classification.hpp"

#include <algorithm>
#include <functional>
#include <numeric>
#include <optional>
#include <span>
#include <string_view>
#include <utility>

#include "encircle/core/quantile.hpp"

namespace encircle::coslam {

void collect_views(const std::vector<CameraRuntime>& cams, const Map& map, ViewsByPoint& out) {
  out.clear();
  for (std::size_t c = 0; c < cams.size(); ++c) {
    const CameraRuntime& cr = cams[c];
    if (!cr.usable()) continue;
    for (std::uint64_t id : cr.order) {
      if (const MapPoint* p = map.point_of_track(static_cast<int>(c), id)) {
        out[p->id].push_back(
            CurrentView{static_cast<int>(c), id, cr.view_of(cr.tracks.find(id)->second.uv_px)});
      }
    }
  }
}

void refine_and_sample_points(Map& map, const ViewsByPoint& views_by_point, std::uint64_t frame,
                              const MappingOptions& mo, double pixel_sigma_px, double gate_view) {
  int refined = 0;
  const double s2 = pixel_sigma_px * pixel_sigma_px;
  for (const auto& [id, views] : views_by_point) {
    MapPoint* p = map.find(id);
    if (p == nullptr) continue;
    // Re-triangulation from the samples as parallax grows.
    if (mo.refine_interval_frames > 0 && refined < mo.max_refinements_per_frame &&
        p->samples.size() >= 2 &&
        (p->point_class == PointClass::kStatic || p->point_class == PointClass::kUncertain) &&
        std::string_view(p->last_decision) != "fit failed" &&
        frame >= p->refined_frame + static_cast<std::uint64_t>(mo.refine_interval_frames)) {
      p->refined_frame = frame;
      ++refined;
      std::vector<View> vs;
      for (const PointSample& smp : p->samples) {
        if (smp.frame != frame) vs.push_back(smp.view);
      }
      for (const CurrentView& v : views) {
        if (p->track_id[static_cast<std::size_t>(v.camera)] == v.track_id) vs.push_back(v.view);
      }
      const Triangulation t =
          triangulate(vs, TriangulationOptions{.pixel_sigma_px = pixel_sigma_px});
      if (t.ok() && t.covariance_m2.trace() < p->covariance_m2.trace()) {
        bool ok = true;
        for (const View& v : vs) {
          const auto e = reprojection_residual(v, t.p_world);
          ok = ok && e && e->squaredNorm() / s2 <= gate_view;
        }
        if (ok) {
          p->p_world = t.p_world;
          p->covariance_m2 = t.covariance_m2;
        }
      }
    }
    for (const CurrentView& v : views) {
      if (p->track_id[static_cast<std::size_t>(v.camera)] == v.track_id) {
        map.add_sample(*p, v.camera, frame, v.view, mo.point_sample_interval_frames,
                       static_cast<std::size_t>(mo.max_point_samples), mo.min_sample_baseline_m);
      }
    }
  }
}

std::vector<int> camera_groups(const ViewsByPoint& views_by_point, const Map& map,
                               const std::vector<CameraRuntime>& cams, int min_shared_points) {
  const int nc = static_cast<int>(cams.size());
  std::vector<int> shared(static_cast<std::size_t>(nc * nc), 0);
  for (const auto& [id, views] : views_by_point) {
    const MapPoint* p = map.find(id);
    if (p == nullptr) continue;
    for (std::size_t a = 0; a < views.size(); ++a) {
      for (std::size_t b = a + 1; b < views.size(); ++b) {
        const int i = views[a].camera, j = views[b].camera;
        if (p->track_id[static_cast<std::size_t>(i)] == 0 ||
            p->track_id[static_cast<std::size_t>(j)] == 0)
          continue;
        ++shared[static_cast<std::size_t>(std::min(i, j) * nc + std::max(i, j))];
      }
    }
  }
  std::vector<int> g(static_cast<std::size_t>(nc));
  std::iota(g.begin(), g.end(), 0);
  std::function<int(int)> root = [&](int x) {
    return g[static_cast<std::size_t>(x)] == x
               ? x
               : g[static_cast<std::size_t>(x)] = root(g[static_cast<std::size_t>(x)]);
  };
  for (int i = 0; i < nc; ++i) {
    for (int j = i + 1; j < nc; ++j) {
      if (cams[static_cast<std::size_t>(i)].usable() &&
          cams[static_cast<std::size_t>(j)].usable() &&
          shared[static_cast<std::size_t>(i * nc + j)] >= min_shared_points) {
        const int a = root(i), b = root(j);
        g[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
      }
    }
  }
  std::vector<int> group(static_cast<std::size_t>(nc));
  for (int c = 0; c < nc; ++c) {
    const bool tracking = cams[static_cast<std::size_t>(c)].state == CameraState::kTracking;
    group[static_cast<std::size_t>(c)] = tracking ? root(c) : -1;
  }
  return group;
}

}  // namespace encircle::coslam

namespace encircle::coslam {

namespace {

/// Least-squares slope of the horizontal positions over the fixes' stamps (relative to the
/// newest, to keep the numbers small); nullopt when the stamps do not spread.
std::optional<Eigen::Vector2d> fix_velocity(std::span<const DynamicFix> fixes) {
  const Time newest = fixes.back().stamp;
  double t_mean = 0.0;
  Eigen::Vector2d p_mean = Eigen::Vector2d::Zero();
  for (const DynamicFix& f : fixes) {
    t_mean += to_seconds(f.stamp - newest);
    p_mean += f.p_world.head<2>();
  }
  const double n = static_cast<double>(fixes.size());
  t_mean /= n;
  p_mean /= n;
  double stt = 0.0;
  Eigen::Vector2d stp = Eigen::Vector2d::Zero();
  for (const DynamicFix& f : fixes) {
    const double dt = to_seconds(f.stamp - newest) - t_mean;
    stt += dt * dt;
    stp += dt * (f.p_world.head<2>() - p_mean);
  }
  if (!(stt > 0.0)) return std::nullopt;
  return Eigen::Vector2d(stp / stt);
}

}  // namespace

DynamicMotionStats check_dynamic_motion(Map& map, const ViewsByPoint& views, std::uint64_t frame,
                                        Time stamp, const MovingRegion& region,
                                        const DynamicMotionOptions& o) {
  DynamicMotionStats st;
  // This frame's fits into each point's history; the velocities of those with a full window.
  std::vector<std::pair<MapPoint*, std::optional<Eigen::Vector2d>>> fitted;
  for (const auto& [id, v] : views) {
    MapPoint* p = map.find(id);
    if (p == nullptr) continue;
    if (p->point_class != PointClass::kDynamic) {
      p->dynamic_fixes.clear();
      p->motion_consistent = false;
      p->inconsistent_frames = 0;
      continue;
    }
    if (p->dynamic_stamp_frame != frame) continue;  // not fitted in this set: not reported
    if (!o.enabled) {
      p->motion_consistent = true;
      continue;
    }
    if (!p->dynamic_fixes.empty() && stamp <= p->dynamic_fixes.back().stamp) {
      p->dynamic_fixes.clear();  // the clock went back (a replay restarted)
    }
    p->dynamic_fixes.push_back(DynamicFix{stamp, p->p_world});
    const auto window = static_cast<std::size_t>(o.window_fixes);
    if (p->dynamic_fixes.size() > window) {
      p->dynamic_fixes.erase(p->dynamic_fixes.begin(),
                             p->dynamic_fixes.end() - static_cast<std::ptrdiff_t>(window));
    }
    std::optional<Eigen::Vector2d> vel;
    if (p->dynamic_fixes.size() == window) vel = fix_velocity(p->dynamic_fixes);
    if (vel) ++st.with_velocity;
    fitted.emplace_back(p, vel);
  }
  if (!o.enabled) return st;
  // The consensus: the component-wise median of the velocities (the moving object's motion).
  if (st.with_velocity >= o.min_points_for_consensus) {
    std::vector<double> vx, vy;
    for (const auto& [p, vel] : fitted) {
      if (!vel || !vel->allFinite()) continue;  // the median refuses a NaN
      vx.push_back(vel->x());
      vy.push_back(vel->y());
    }
    if (!vx.empty()) {
      st.consensus = true;
      st.consensus_velocity_mps =
          Eigen::Vector2d(median(std::move(vx), QuantileRule::kInterpolated),
                          median(std::move(vy), QuantileRule::kInterpolated));
    }
  }
  std::vector<std::uint64_t> discard;
  for (auto& [p, vel] : fitted) {
    if (vel && st.consensus) {
      if ((*vel - st.consensus_velocity_mps).norm() <= o.max_velocity_difference_mps) {
        p->motion_consistent = true;
        p->inconsistent_frames = 0;
        ++st.consistent;
      } else {
        p->motion_consistent = false;
        ++st.inconsistent;
        if (++p->inconsistent_frames >= o.max_inconsistent_frames) discard.push_back(p->id);
      }
      continue;
    }
    // Younger, or no consensus: the region is the prior (no region yet: reported).
    p->motion_consistent = !region.valid() || region.contains(p->p_world);
    ++(p->motion_consistent ? st.young_in_region : st.young_outside_region);
  }
  std::sort(discard.begin(), discard.end());
  for (std::uint64_t id : discard) map.erase(id);
  st.discarded = static_cast<int>(discard.size());
  return st;
}

}  // namespace encircle::coslam
