#include "encircle/coslam/initializer.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "encircle/core/check.hpp"

namespace encircle::coslam {

void InitializerOptions::validate() const {
  OptionChecker c("coslam.init");
  c.require(!markers.empty(), "markers",
            "no marker world coordinates given (the tags set scale and world frame)");
  c.ge("min_markers", min_markers, 1).gt("max_tag_rms_m", max_tag_rms_m, 0.0);
  c.in("max_hamming", max_hamming, 1, 256).gt("ratio", ratio, 0.0).le("ratio", ratio, 1.0);
  c.ge("min_matches", min_matches, 8).gt("essential_threshold_px", essential_threshold_px, 0.0);
  c.gt("essential_confidence", essential_confidence, 0.0)
      .lt("essential_confidence", essential_confidence, 1.0);
  c.gt("pixel_sigma_px", pixel_sigma_px, 0.0)
      .gt("false_alarm_probability", false_alarm_probability, 0.0);
  c.lt("false_alarm_probability", false_alarm_probability, 0.5)
      .ge("min_parallax_rad", min_parallax_rad, 0.0);
  c.ge("min_points", min_points, 3);
  // The rule's text is the same whatever the markers (`encircle components` documents it); which
  // markers broke it is said only when one did.
  std::string non_finite;
  for (std::size_t i = 0; i < markers.size(); ++i) {
    bool finite = true;
    for (const auto& p : markers[i].corners_world) finite = finite && p.allFinite();
    if (!finite) non_finite += (non_finite.empty() ? "" : ", ") + std::to_string(i);
  }
  c.require(non_finite.empty(), "markers",
            std::string("every corner must be finite") +
                (non_finite.empty() ? "" : " (not those of marker " + non_finite + ")"));
  c.throw_if_any();
  ba.validate();
}

std::vector<std::pair<int, int>> match_descriptors(std::span<const PointDescriptor> a,
                                                   std::span<const PointDescriptor> b,
                                                   int max_hamming, double ratio) {
  std::vector<std::pair<int, int>> out;
  if (a.empty() || b.empty()) return out;
  std::vector<int> best_b_for_a(a.size(), -1), best_a_for_b(b.size(), -1);
  std::vector<int> best_b_dist(b.size(), 1 << 20);
  std::vector<int> a_best(a.size(), 1 << 20), a_second(a.size(), 1 << 20);
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (std::size_t j = 0; j < b.size(); ++j) {
      const int d = hamming_distance(a[i], b[j]);
      if (d < a_best[i]) {
        a_second[i] = a_best[i];
        a_best[i] = d;
        best_b_for_a[i] = static_cast<int>(j);
      } else if (d < a_second[i]) {
        a_second[i] = d;
      }
      if (d < best_b_dist[j]) {
        best_b_dist[j] = d;
        best_a_for_b[j] = static_cast<int>(i);
      }
    }
  }
  for (std::size_t i = 0; i < a.size(); ++i) {
    const int j = best_b_for_a[i];
    if (j < 0 || a_best[i] > max_hamming) continue;
    if (a_best[i] >= ratio * a_second[i]) continue;
    if (best_a_for_b[static_cast<std::size_t>(j)] != static_cast<int>(i)) continue;
    out.emplace_back(static_cast<int>(i), j);
  }
  return out;
}

namespace {

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(int n) : parent(static_cast<std::size_t>(n)) {
    std::iota(parent.begin(), parent.end(), 0);
  }
  int find(int x) {
    while (parent[static_cast<std::size_t>(x)] != x) {
      parent[static_cast<std::size_t>(x)] =
          parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
      x = parent[static_cast<std::size_t>(x)];
    }
    return x;
  }
  void unite(int a, int b) { parent[static_cast<std::size_t>(find(a))] = find(b); }
};

InitResult fail(InitResult r, std::string why) {
  r.ok = false;
  r.failure = std::move(why);
  return r;
}

}  // namespace

InitResult initialize_map(std::span<const InitCamera> cameras, const InitializerOptions& o) {
  o.validate();
  if (cameras.size() < 2)
    throw InvalidArgument("coslam.initialize_map: needs at least two cameras");
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    cameras[c].camera.validate("coslam.init.cameras[" + std::to_string(c) + "].camera");
    for (const InitFeature& f : cameras[c].features) {
      if (!f.uv_px.allFinite())
        throw InvalidArgument("coslam.initialize_map: camera " + std::to_string(c) +
                              " has a non-finite feature");
    }
  }
  InitResult res;
  const int nc = static_cast<int>(cameras.size());
  const double view_gate = chi2_quantile(2, 1.0 - o.false_alarm_probability);
  const double s2 = o.pixel_sigma_px * o.pixel_sigma_px;

  // 1. Descriptor matches of every pair.
  std::vector<std::vector<PointDescriptor>> desc(static_cast<std::size_t>(nc));
  for (int c = 0; c < nc; ++c) {
    for (const InitFeature& f : cameras[static_cast<std::size_t>(c)].features)
      desc[static_cast<std::size_t>(c)].push_back(f.descriptor);
  }
  std::map<std::pair<int, int>, std::vector<std::pair<int, int>>> matches;
  for (int i = 0; i < nc; ++i) {
    for (int j = i + 1; j < nc; ++j) {
      matches[{i, j}] =
          match_descriptors(desc[static_cast<std::size_t>(i)], desc[static_cast<std::size_t>(j)],
                            o.max_hamming, o.ratio);
    }
  }
  for (int k = 1; k < nc; ++k)
    res.pairs.push_back(InitPairStats{k, static_cast<int>(matches[{0, k}].size()), 0});

  // 2. Relative pose of camera 1 from the essential matrix (normalised coordinates).
  const auto& m01 = matches[{0, 1}];
  if (static_cast<int>(m01.size()) < o.min_matches) {
    return fail(res, "cameras 0 and 1 share too few matches: " + std::to_string(m01.size()) +
                         " < " + std::to_string(o.min_matches));
  }
  const geometry::CameraModel& K0 = cameras[0].camera;
  const geometry::CameraModel& K1 = cameras[1].camera;
  std::vector<cv::Point2d> n0, n1;
  for (const auto& [a, b] : m01) {
    const Eigen::Vector3d r0 = K0.ray_ideal(cameras[0].features[static_cast<std::size_t>(a)].uv_px);
    const Eigen::Vector3d r1 = K1.ray_ideal(cameras[1].features[static_cast<std::size_t>(b)].uv_px);
    n0.emplace_back(r0.x(), r0.y());
    n1.emplace_back(r1.x(), r1.y());
  }
  const double f_mean = 0.25 * (K0.fx_px() + K0.fy_px() + K1.fx_px() + K1.fy_px());
  cv::Mat inlier_mask;
  const cv::Mat E =
      cv::findEssentialMat(n0, n1, 1.0, cv::Point2d(0, 0), cv::RANSAC, o.essential_confidence,
                           o.essential_threshold_px / f_mean, inlier_mask);
  if (E.rows != 3 || E.cols != 3) return fail(res, "no essential matrix between cameras 0 and 1");
  cv::Mat R, t;
  const int pose_inliers = cv::recoverPose(E, n0, n1, R, t, 1.0, cv::Point2d(0, 0), inlier_mask);
  res.pairs[0].inliers = pose_inliers;
  if (pose_inliers < o.min_matches / 2) {
    return fail(res, "essential matrix of cameras 0 and 1 has too few inliers: " +
                         std::to_string(pose_inliers));
  }
  std::vector<Eigen::Isometry3d> T(static_cast<std::size_t>(nc), Eigen::Isometry3d::Identity());
  std::vector<bool> registered(static_cast<std::size_t>(nc), false);
  registered[0] = registered[1] = true;
  {
    Eigen::Matrix3d Re;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) Re(r, c) = R.at<double>(r, c);
    }
    T[1].linear() = Re;
    T[1].translation() = Eigen::Vector3d(t.at<double>(0), t.at<double>(1), t.at<double>(2));
  }
  const TriangulationOptions topt{.pixel_sigma_px = o.pixel_sigma_px};

  auto view_of = [&](int cam, int feat) {
    return View{
        T[static_cast<std::size_t>(cam)], &cameras[static_cast<std::size_t>(cam)].camera,
        cameras[static_cast<std::size_t>(cam)].features[static_cast<std::size_t>(feat)].uv_px};
  };
  auto views_pass = [&](std::span<const View> vs, const Eigen::Vector3d& p) {
    for (const View& v : vs) {
      const auto e = reprojection_residual(v, p);
      if (!e || e->squaredNorm() / s2 > view_gate) return false;
    }
    return true;
  };

  // 3. Points of the pair (0, 1), then the other cameras by PnP on them.
  std::vector<int> pair_point_of_feat0(cameras[0].features.size(), -1);
  std::vector<Eigen::Vector3d> pair_points;
  for (std::size_t i = 0; i < m01.size(); ++i) {
    if (!inlier_mask.empty() && inlier_mask.at<std::uint8_t>(static_cast<int>(i)) == 0) continue;
    const std::vector<View> vs{view_of(0, m01[i].first), view_of(1, m01[i].second)};
    const Triangulation tr = triangulate(vs, topt);
    if (!tr.ok() || tr.parallax_rad < o.min_parallax_rad || !views_pass(vs, tr.p_world)) continue;
    pair_point_of_feat0[static_cast<std::size_t>(m01[i].first)] =
        static_cast<int>(pair_points.size());
    pair_points.push_back(tr.p_world);
  }
  if (static_cast<int>(pair_points.size()) < o.min_points) {
    return fail(
        res, "cameras 0 and 1 triangulate too few points: " + std::to_string(pair_points.size()));
  }
  for (int k = 2; k < nc; ++k) {
    std::vector<Eigen::Vector3d> P;
    std::vector<Eigen::Vector2d> uv;
    for (const auto& [a, b] : matches[{0, k}]) {
      const int pi = pair_point_of_feat0[static_cast<std::size_t>(a)];
      if (pi < 0) continue;
      P.push_back(pair_points[static_cast<std::size_t>(pi)]);
      uv.push_back(
          cameras[static_cast<std::size_t>(k)].features[static_cast<std::size_t>(b)].uv_px);
    }
    PnpOptions po;
    po.pixel_sigma_px = o.pixel_sigma_px;
    po.ransac_threshold_px = 4.0 * o.pixel_sigma_px;
    po.ransac_iterations = 300;
    const PnpResult pr = solve_pnp(P, uv, cameras[static_cast<std::size_t>(k)].camera, po);
    res.pairs[static_cast<std::size_t>(k - 1)].inliers = pr.num_inliers;
    if (!pr.ok)
      return fail(res, "camera " + std::to_string(k) + " could not be registered: " + pr.failure);
    T[static_cast<std::size_t>(k)] = pr.T_camera_world;
    registered[static_cast<std::size_t>(k)] = true;
  }

  // 4. Multi-view tracks from all pairwise matches (a track holding two features of one camera
  // is contradictory and dropped), triangulated and gated.
  std::vector<int> offset(static_cast<std::size_t>(nc) + 1, 0);
  for (int c = 0; c < nc; ++c)
    offset[static_cast<std::size_t>(c) + 1] =
        offset[static_cast<std::size_t>(c)] +
        static_cast<int>(cameras[static_cast<std::size_t>(c)].features.size());
  UnionFind uf(offset.back());
  std::vector<char> matched(static_cast<std::size_t>(offset.back()), 0);
  for (const auto& [pair, ms] : matches) {
    for (const auto& [a, b] : ms) {
      const int na = offset[static_cast<std::size_t>(pair.first)] + a,
                nb = offset[static_cast<std::size_t>(pair.second)] + b;
      uf.unite(na, nb);
      matched[static_cast<std::size_t>(na)] = matched[static_cast<std::size_t>(nb)] = 1;
    }
  }
  std::map<int, std::vector<int>>
      feat_of_root_cam;  // root → per camera feature index (−1, −2 = conflict)
  for (int c = 0; c < nc; ++c) {
    for (int f = 0; f < static_cast<int>(cameras[static_cast<std::size_t>(c)].features.size());
         ++f) {
      const int node = offset[static_cast<std::size_t>(c)] + f;
      if (!matched[static_cast<std::size_t>(node)]) continue;
      auto& slot =
          feat_of_root_cam
              .try_emplace(uf.find(node), std::vector<int>(static_cast<std::size_t>(nc), -1))
              .first->second;
      slot[static_cast<std::size_t>(c)] = slot[static_cast<std::size_t>(c)] == -1 ? f : -2;
    }
  }
  struct Track {
    std::vector<int> feat;
    Eigen::Vector3d p;
  };
  std::vector<Track> tracks;
  for (const auto& [root, feats] : feat_of_root_cam) {
    if (std::any_of(feats.begin(), feats.end(), [](int f) { return f == -2; })) continue;
    std::vector<View> vs;
    for (int c = 0; c < nc; ++c) {
      if (feats[static_cast<std::size_t>(c)] >= 0)
        vs.push_back(view_of(c, feats[static_cast<std::size_t>(c)]));
    }
    if (vs.size() < 2) continue;
    const Triangulation tr = triangulate(vs, topt);
    if (!tr.ok() || tr.parallax_rad < o.min_parallax_rad || !views_pass(vs, tr.p_world)) continue;
    tracks.push_back(Track{feats, tr.p_world});
  }
  if (static_cast<int>(tracks.size()) < o.min_points) {
    return fail(res, "too few multi-camera points: " + std::to_string(tracks.size()) + " < " +
                         std::to_string(o.min_points));
  }

  // Bundle adjustment over every camera and point (camera 0 fixed; the map's scale is free
  // and set by the tags below).
  if (o.bundle_adjust) {
    BaProblem bp;
    for (int c = 0; c < nc; ++c)
      bp.cameras.push_back(BaCamera{T[static_cast<std::size_t>(c)],
                                    cameras[static_cast<std::size_t>(c)].camera, c == 0});
    for (const Track& tk : tracks) {
      const int pi = static_cast<int>(bp.points.size());
      bp.points.push_back(BaPoint{tk.p, false});
      for (int c = 0; c < nc; ++c) {
        const int f = tk.feat[static_cast<std::size_t>(c)];
        if (f >= 0)
          bp.observations.push_back(BaObservation{
              c, pi,
              cameras[static_cast<std::size_t>(c)].features[static_cast<std::size_t>(f)].uv_px});
      }
    }
    BaOptions bo = o.ba;
    bo.pixel_sigma_px = o.pixel_sigma_px;
    const BaResult br = solve_bundle_adjustment(bp, bo);
    if (br.usable) {
      for (int c = 0; c < nc; ++c)
        T[static_cast<std::size_t>(c)] = br.T_camera_world[static_cast<std::size_t>(c)];
      for (std::size_t i = 0; i < tracks.size(); ++i) tracks[i].p = br.p_world[i];
      res.ba_final_rms_px = br.final_rms_px;
    }
  }

  // Final points: re-triangulated from the refined cameras (covariance), gated again.
  std::vector<InitPoint> points;
  for (const Track& tk : tracks) {
    std::vector<View> vs;
    for (int c = 0; c < nc; ++c) {
      if (tk.feat[static_cast<std::size_t>(c)] >= 0)
        vs.push_back(view_of(c, tk.feat[static_cast<std::size_t>(c)]));
    }
    const Triangulation tr = triangulate(vs, topt);
    if (!tr.ok() || tr.parallax_rad < o.min_parallax_rad || !views_pass(vs, tr.p_world)) continue;
    InitPoint ip;
    ip.p_world = tr.p_world;
    ip.covariance_m2 = tr.covariance_m2;
    ip.track_id.assign(static_cast<std::size_t>(nc), 0);
    ip.feature_index = tk.feat;
    for (int c = 0; c < nc; ++c) {
      const int f = tk.feat[static_cast<std::size_t>(c)];
      if (f >= 0)
        ip.track_id[static_cast<std::size_t>(c)] =
            cameras[static_cast<std::size_t>(c)].features[static_cast<std::size_t>(f)].track_id;
    }
    points.push_back(std::move(ip));
  }
  if (static_cast<int>(points.size()) < o.min_points) {
    return fail(res, "too few points after refinement: " + std::to_string(points.size()));
  }

  // 5. Tags: triangulate each known marker's corners from the cameras that saw it.
  std::vector<Eigen::Vector3d> src, dst;
  for (const KnownMarker& km : o.markers) {
    std::vector<std::pair<int, const MarkerObservation*>> seen;
    for (int c = 0; c < nc; ++c) {
      for (const MarkerObservation& mo : cameras[static_cast<std::size_t>(c)].markers) {
        if (mo.id == km.id) seen.emplace_back(c, &mo);
      }
    }
    if (seen.size() < 2) continue;
    std::vector<Eigen::Vector3d> corners_map;
    for (std::size_t k = 0; k < 4; ++k) {
      std::vector<View> vs;
      for (const auto& [c, mo] : seen)
        vs.push_back(View{T[static_cast<std::size_t>(c)],
                          &cameras[static_cast<std::size_t>(c)].camera, mo->corners_px[k]});
      const Triangulation tr = triangulate(vs, topt);
      if (!tr.ok()) break;
      corners_map.push_back(tr.p_world);
    }
    if (corners_map.size() != 4) continue;
    for (std::size_t k = 0; k < 4; ++k) {
      src.push_back(corners_map[k]);
      dst.push_back(km.corners_world[k]);
    }
    res.marker_ids_used.push_back(km.id);
  }
  if (static_cast<int>(res.marker_ids_used.size()) < o.min_markers) {
    return fail(res,
                "too few tags seen by two cameras: " + std::to_string(res.marker_ids_used.size()) +
                    " < " + std::to_string(o.min_markers));
  }
  try {
    res.tag_fit = fit_similarity(src, dst);
  } catch (const InvalidArgument& e) {
    return fail(res, std::string("tag registration failed: ") + e.what());
  }
  if (res.tag_fit.rms > o.max_tag_rms_m) {
    return fail(res, "tag registration residual RMS " + std::to_string(res.tag_fit.rms) + " m > " +
                         std::to_string(o.max_tag_rms_m) + " m");
  }
  res.map_to_world = res.tag_fit.transform;

  // 6. Everything into the world frame.
  const Similarity3& S = res.map_to_world;
  res.T_camera_world.resize(static_cast<std::size_t>(nc));
  for (int c = 0; c < nc; ++c) {
    res.T_camera_world[static_cast<std::size_t>(c)] =
        S.apply_to_pose(T[static_cast<std::size_t>(c)].inverse()).inverse();
  }
  for (InitPoint& p : points) {
    p.p_world = S.apply(p.p_world);
    p.covariance_m2 = S.apply_to_covariance(p.covariance_m2);
  }
  res.points = std::move(points);
  res.ok = true;
  return res;
}

}  // namespace encircle::coslam
