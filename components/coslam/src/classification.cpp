// Classification of the observed map points and camera grouping (classification.hpp).
#include "classification.hpp"

#include <algorithm>
#include <functional>
#include <numeric>
#include <string_view>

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
