// Duplicate map points merged (map.hpp, unify_points): the original CoSLAM's checkUnify
// (research/slam_anchors.md §1.3, "Map point registration": currentMapPointsRegister merges
// duplicates every 50th frame). The original projects a current static point into the cameras
// of its group that do not see it; when the nearest feature there already belongs to another
// static point, the two are re-triangulated together from their current and largest-parallax
// views and unified when every view fits. Here the same test runs over every older static point
// the camera does not observe — also those unseen for longer than the registration's active
// window — with the descriptor as the appearance check (the original's NCC) and χ² gates
// derived from σ and α like the rest of the map.
#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <unordered_set>

#include "encircle/core/check.hpp"
#include "encircle/coslam/map.hpp"

namespace encircle::coslam {

void UnifyOptions::validate() const {
  OptionChecker c("coslam.unify");
  c.ge("interval_frames", interval_frames, 1);
  c.ge("max_hamming", max_hamming, 0).le("max_hamming", max_hamming, 256);
  c.gt("ratio", ratio, 0.0).le("ratio", ratio, 1.0);
  c.throw_if_any();
}

namespace {

constexpr int kCell = 16;  // px, the search grid of the observed points (a search structure only)
constexpr int kNone = std::numeric_limits<int>::max();

bool mergeable_class(const MapPoint& p) {
  return p.point_class == PointClass::kStatic && p.has_descriptor && !p.hold_uncertain;
}

// Two points each observed by one camera through different live tracks are two image features.
bool share_a_camera(const MapPoint& a, const MapPoint& b) {
  for (std::size_t c = 0; c < a.track_id.size(); ++c) {
    if (a.track_id[c] != 0 && b.track_id[c] != 0) return true;
  }
  return false;
}

// A point's evidence: its samples of earlier frames plus its current views.
void append_views(const MapPoint& p, const std::vector<CurrentView>* current, std::uint64_t frame,
                  std::vector<View>& out) {
  for (const PointSample& s : p.samples) {
    if (s.frame != frame) out.push_back(s.view);
  }
  if (current == nullptr) return;
  for (const CurrentView& v : *current) {
    if (p.track_id[static_cast<std::size_t>(v.camera)] == v.track_id) out.push_back(v.view);
  }
}

struct Best {  // best and second-best descriptor distance among a point's candidates
  int best = kNone, second = kNone;
  std::uint64_t best_id = 0;
  void offer(int d, std::uint64_t id) {
    if (d < best || (d == best && id < best_id)) {
      second = best;
      best = d;
      best_id = id;
    } else if (d < second) {
      second = d;
    }
  }
  bool distinct(int max_hamming, double ratio) const {
    return best_id != 0 && best <= max_hamming &&
           (second == kNone || static_cast<double>(best) < ratio * static_cast<double>(second));
  }
};

}  // namespace

UnifyStats unify_points(Map& map, std::span<const UnifyCamera> cameras,
                        std::unordered_map<std::uint64_t, std::vector<CurrentView>>& views_by_point,
                        std::uint64_t frame, const UnifyOptions& options, std::size_t max_samples) {
  if (static_cast<int>(cameras.size()) != map.num_cameras()) {
    throw InvalidArgument("coslam.unify_points: " + std::to_string(cameras.size()) +
                          " cameras for a map of " + std::to_string(map.num_cameras()));
  }
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    if (cameras[c].usable && cameras[c].camera == nullptr) {
      throw InvalidArgument("coslam.unify_points: camera " + std::to_string(c) +
                            " is usable but has no model");
    }
  }
  options.validate();
  const ClassifierOptions& co = map.options();
  const double s2 = co.pixel_sigma_px * co.pixel_sigma_px;
  const double gate_view = co.view_gate_chi2();
  const TriangulationOptions tri{.pixel_sigma_px = co.pixel_sigma_px};
  UnifyStats st;
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    const UnifyCamera& cam = cameras[c];
    if (!cam.usable) continue;
    const geometry::CameraModel& K = *cam.camera;
    // The static points this camera observes now, binned by pixel.
    const int gw = K.width_px / kCell + 1, gh = K.height_px / kCell + 1;
    std::vector<std::vector<std::pair<std::uint64_t, Eigen::Vector2d>>> grid(
        static_cast<std::size_t>(gw * gh));
    for (const auto& [id, views] : views_by_point) {
      const MapPoint* q = map.find(id);
      if (q == nullptr || !mergeable_class(*q)) continue;
      for (const CurrentView& v : views) {
        if (v.camera != static_cast<int>(c) || q->track_id[c] != v.track_id) continue;
        const int gx = std::clamp(static_cast<int>(v.view.uv_px.x()) / kCell, 0, gw - 1),
                  gy = std::clamp(static_cast<int>(v.view.uv_px.y()) / kCell, 0, gh - 1);
        grid[static_cast<std::size_t>(gy * gw + gx)].emplace_back(id, v.view.uv_px);
      }
    }
    // Older static points the camera does not observe, projected; their candidates around.
    std::unordered_map<std::uint64_t, Best> best_of_old, best_of_new;
    for (const auto& [pid, p] : map.points()) {
      if (!mergeable_class(p) || p.track_id[c] != 0) continue;
      const Eigen::Vector3d pc = cam.T_camera_world * p.p_world;
      if (!(pc.z() > 1e-6)) continue;
      const Eigen::Vector2d uv = K.project_ideal(pc);
      if (!K.contains(uv)) continue;
      const Eigen::Matrix<double, 2, 3> J =
          projection_jacobian(K, pc) * cam.T_camera_world.linear();
      const Eigen::Matrix2d S = J * p.covariance_m2 * J.transpose();
      const double radius = std::sqrt(gate_view * (s2 + S.trace()));
      const int x0 = std::max(0, static_cast<int>((uv.x() - radius) / kCell)),
                x1 = std::min(gw - 1, static_cast<int>((uv.x() + radius) / kCell));
      const int y0 = std::max(0, static_cast<int>((uv.y() - radius) / kCell)),
                y1 = std::min(gh - 1, static_cast<int>((uv.y() + radius) / kCell));
      Best b;
      for (int gy = y0; gy <= y1; ++gy) {
        for (int gx = x0; gx <= x1; ++gx) {
          for (const auto& [qid, quv] : grid[static_cast<std::size_t>(gy * gw + gx)]) {
            if (qid <= pid || (quv - uv).squaredNorm() > radius * radius) continue;
            const MapPoint& q = *map.find(qid);
            const int d = feature_tracker::hamming_distance(p.descriptor, q.descriptor);
            // A look-alike that some camera sees beside this point still makes the match
            // ambiguous: it counts for the ratio, and it cannot be the match.
            const bool beside = share_a_camera(p, q);
            b.offer(d, beside ? 0 : qid);
            if (!beside) best_of_new[qid].offer(d, pid);
          }
        }
      }
      if (b.best_id != 0) best_of_old.emplace(pid, b);
    }
    struct Pair {
      int d;
      std::uint64_t old_id, new_id;
    };
    std::vector<Pair> pairs;
    for (const auto& [pid, b] : best_of_old) {
      if (!b.distinct(options.max_hamming, options.ratio)) continue;
      const Best& bn = best_of_new[b.best_id];
      if (bn.best_id != pid || !bn.distinct(options.max_hamming, options.ratio)) continue;
      pairs.push_back(Pair{b.best, pid, b.best_id});
    }
    std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) {
      return a.d != b.d             ? a.d < b.d
             : a.old_id != b.old_id ? a.old_id < b.old_id
                                    : a.new_id < b.new_id;
    });
    for (const Pair& pr : pairs) {
      MapPoint* p = map.find(pr.old_id);
      MapPoint* q = map.find(pr.new_id);
      if (p == nullptr || q == nullptr || share_a_camera(*p, *q)) continue;
      ++st.candidates;
      const auto vp = views_by_point.find(pr.old_id);
      const auto vq = views_by_point.find(pr.new_id);
      std::vector<View> vs;
      append_views(*p, vp == views_by_point.end() ? nullptr : &vp->second, frame, vs);
      append_views(*q, vq == views_by_point.end() ? nullptr : &vq->second, frame, vs);
      const Triangulation t = triangulate(vs, tri);
      bool ok = t.ok() && t.chi2 <= co.fit_gate_chi2(static_cast<int>(vs.size()));
      for (std::size_t k = 0; ok && k < vs.size(); ++k) {
        const auto e = reprojection_residual(vs[k], t.p_world);
        ok = e && e->squaredNorm() / s2 <= gate_view;
      }
      if (!ok) {
        ++st.rejected_fit;
        continue;
      }
      const std::uint64_t unseen = frame > p->last_seen_frame ? frame - p->last_seen_frame : 0;
      std::vector<CurrentView> moved;
      if (vq != views_by_point.end()) moved = std::move(vq->second);
      // Copies: merge() writes the kept point's position.
      const Eigen::Vector3d p_kept = options.refit ? t.p_world : p->p_world;
      const Eigen::Matrix3d cov_kept = options.refit ? t.covariance_m2 : p->covariance_m2;
      map.merge(pr.old_id, pr.new_id, p_kept, cov_kept, max_samples);
      views_by_point.erase(pr.new_id);
      p = map.find(pr.old_id);
      std::vector<CurrentView>& kept = views_by_point[pr.old_id];
      for (const CurrentView& v : moved) {
        if (p->track_id[static_cast<std::size_t>(v.camera)] == v.track_id) kept.push_back(v);
      }
      if (kept.empty()) views_by_point.erase(pr.old_id);
      ++st.merged;
      st.merges.emplace_back(pr.old_id, pr.new_id);
      st.unseen_frames.push_back(unseen);
    }
  }
  return st;
}

}  // namespace encircle::coslam
