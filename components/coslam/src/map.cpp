#include "encircle/coslam/map.hpp"

#include <algorithm>
#include <cmath>

#include "encircle/core/check.hpp"

namespace encircle::coslam {

const char* to_string(PointClass c) {
  switch (c) {
    case PointClass::kStatic:
      return "static";
    case PointClass::kDynamic:
      return "dynamic";
    case PointClass::kFalse:
      return "false";
    case PointClass::kUncertain:
      return "uncertain";
  }
  return "unknown";
}

int MapPoint::num_linked() const {
  return static_cast<int>(
      std::count_if(track_id.begin(), track_id.end(), [](std::uint64_t t) { return t != 0; }));
}

void ClassifierOptions::validate() const {
  OptionChecker c("coslam.classifier");
  c.gt("pixel_sigma_px", pixel_sigma_px, 0.0).finite("pixel_sigma_px", pixel_sigma_px);
  c.gt("false_alarm_probability", false_alarm_probability, 0.0)
      .lt("false_alarm_probability", false_alarm_probability, 0.5);
  c.gt("max_relative_uncertainty", max_relative_uncertainty, 0.0)
      .ge("min_dynamic_parallax_rad", min_dynamic_parallax_rad, 0.0);
  c.ge("frames_to_confirm", frames_to_confirm, 0).ge("max_static_failures", max_static_failures, 1);
  c.ge("confirm_baseline_m", confirm_baseline_m, 0.0);
  c.ge("max_single_view_frames", max_single_view_frames, 0)
      .ge("frames_still_to_static", frames_still_to_static, 1);
  c.throw_if_any();
}

double ClassifierOptions::view_gate_chi2() const {
  return chi2_quantile(2, 1.0 - false_alarm_probability);
}
double ClassifierOptions::fit_gate_chi2(int n) const {
  return chi2_quantile(std::max(1, 2 * n - 3), 1.0 - false_alarm_probability);
}
double ClassifierOptions::still_gate_chi2() const {
  return chi2_quantile(3, 1.0 - false_alarm_probability);
}

namespace {

// Gates cached per options value (chi2_quantile bisects; the classifier runs per point).
struct Gates {
  double view = 0.0;
  double fit[32] = {};
  double still = 0.0;
};

Gates gates_of(const ClassifierOptions& o) {
  thread_local double cached_alpha = -1.0;
  thread_local Gates cached;
  if (cached_alpha != o.false_alarm_probability) {
    cached.view = o.view_gate_chi2();
    for (int n = 2; n < 32; ++n) cached.fit[n] = o.fit_gate_chi2(n);
    cached.still = o.still_gate_chi2();
    cached_alpha = o.false_alarm_probability;
  }
  return cached;
}

double fit_gate(const Gates& g, const ClassifierOptions& o, int n) {
  return n < 32 ? g.fit[n] : o.fit_gate_chi2(n);
}

struct DynamicFit {
  bool ok = false;
  Triangulation t;
  const char* reason = "";
};

// The dynamic test: re-triangulate from the views at this instant and check the fit.
DynamicFit dynamic_fit(std::span<const CurrentView> views, const ClassifierOptions& o,
                       const Gates& g) {
  DynamicFit f;
  std::vector<View> vs;
  vs.reserve(views.size());
  for (const CurrentView& v : views) vs.push_back(v.view);
  f.t = triangulate(vs, TriangulationOptions{.pixel_sigma_px = o.pixel_sigma_px});
  if (!f.t.ok()) {
    f.reason = f.t.status == TriangulationStatus::kBehindCamera ? "behind camera" : "degenerate";
    return f;
  }
  if (f.t.parallax_rad < o.min_dynamic_parallax_rad) {
    f.reason = "too little parallax";
    return f;
  }
  const double s2 = o.pixel_sigma_px * o.pixel_sigma_px;
  double min_depth = 1e300;
  for (const View& v : vs) {
    const Eigen::Vector3d pc = v.T_camera_world * f.t.p_world;
    min_depth = std::min(min_depth, pc.z());
    if ((v.camera->project_ideal(pc) - v.uv_px).squaredNorm() / s2 > g.view) {
      f.reason = "view error";
      return f;
    }
  }
  if (f.t.chi2 > fit_gate(g, o, static_cast<int>(vs.size()))) {
    f.reason = "fit error";
    return f;
  }
  if (std::sqrt(f.t.covariance_m2.trace()) > o.max_relative_uncertainty * min_depth) {
    f.reason = "too uncertain";
    return f;
  }
  f.ok = true;
  return f;
}

// Largest distance of a current view's camera centre from where that camera first saw the point.
double confirmation_baseline(const MapPoint& p, std::span<const CurrentView> views) {
  double best = 0.0;
  for (const CurrentView& v : views) {
    const Eigen::Vector3d c = v.view.T_camera_world.inverse().translation();
    for (const PointSample& s : p.samples) {
      if (s.camera != v.camera) continue;
      best = std::max(best, (c - s.view.T_camera_world.inverse().translation()).norm());
      break;  // the first sample of this camera
    }
  }
  return best;
}

// Static hypothesis over time: one position fitting the point's past samples and the current
// views, each view within the gate and the whole fit within χ²_{2n−3}. Needs parallax between
// the views (else a moved point fits trivially).
DynamicFit static_refit(const MapPoint& p, std::span<const CurrentView> views,
                        const ClassifierOptions& o, const Gates& g) {
  DynamicFit f;
  std::vector<View> vs;
  for (const PointSample& s : p.samples) vs.push_back(s.view);
  for (const CurrentView& v : views) vs.push_back(v.view);
  if (vs.size() < 3) return f;
  f.t = triangulate(vs, TriangulationOptions{.pixel_sigma_px = o.pixel_sigma_px});
  if (!f.t.ok() || f.t.parallax_rad < o.min_dynamic_parallax_rad) return f;
  const double s2 = o.pixel_sigma_px * o.pixel_sigma_px;
  for (const View& v : vs) {
    const auto e = reprojection_residual(v, f.t.p_world);
    if (!e || e->squaredNorm() / s2 > g.view) return f;
  }
  if (f.t.chi2 > fit_gate(g, o, static_cast<int>(vs.size()))) return f;
  f.ok = true;
  return f;
}

std::vector<double> static_chi2(const MapPoint& p, std::span<const CurrentView> views,
                                double sigma) {
  std::vector<double> d(views.size());
  for (std::size_t i = 0; i < views.size(); ++i)
    d[i] = reprojection_chi2(views[i].view, p.p_world, p.covariance_m2, sigma);
  return d;
}

}  // namespace

ClassifierDecision classify_point(const MapPoint& p, std::span<const CurrentView> views,
                                  const ClassifierOptions& o) {
  ClassifierDecision d;
  d.point_class = p.point_class;
  d.p_world = p.p_world;
  d.covariance_m2 = p.covariance_m2;
  if (views.empty() || p.point_class == PointClass::kFalse) {
    d.reason = "not seen";
    return d;
  }
  const Gates g = gates_of(o);
  const std::size_t n = views.size();
  auto worst_index = [](const std::vector<double>& v) {
    return static_cast<std::size_t>(std::max_element(v.begin(), v.end()) - v.begin());
  };

  if (p.point_class == PointClass::kStatic || p.point_class == PointClass::kUncertain) {
    const std::vector<double> chi = static_chi2(p, views, o.pixel_sigma_px);
    d.max_view_chi2 = *std::max_element(chi.begin(), chi.end());
    if (d.max_view_chi2 <= g.view) {
      d.reason = "static ok";
      if (p.point_class == PointClass::kUncertain && !p.hold_uncertain &&
          p.consistent_frames + 1 >= o.frames_to_confirm &&
          confirmation_baseline(p, views) >= o.confirm_baseline_m) {
        d.action = ClassifierDecision::Action::kUpdate;
        d.point_class = PointClass::kStatic;
        d.reason = "confirmed static";
      }
      return d;
    }
    // Failed against the stored position. A static point whose stored position is merely
    // imprecise still has one 3D position consistent with its past views and the current ones
    // (the original's isStaticPoint re-triangulates over the last frames): keep it, refined.
    if (!p.samples.empty()) {
      const DynamicFit sf = static_refit(p, views, o, g);
      if (sf.ok) {
        d.action = ClassifierDecision::Action::kUpdate;
        d.p_world = sf.t.p_world;
        d.covariance_m2 = sf.t.covariance_m2;
        d.reason = "static refit";
        return d;
      }
    }
    // Is it the same point at a new place for every camera at this instant?
    if (n >= 2) {
      const DynamicFit f = dynamic_fit(views, o, g);
      if (f.ok) {
        d.action = ClassifierDecision::Action::kUpdate;
        d.point_class = PointClass::kDynamic;
        d.p_world = f.t.p_world;
        d.covariance_m2 = f.t.covariance_m2;
        d.retriangulated = true;
        d.reason = "dynamic fit";
        return d;
      }
    }
    if (n >= 3) {
      // Drop the worst view if the others still agree with the stored position.
      const std::size_t w = worst_index(chi);
      bool rest_ok = true;
      for (std::size_t i = 0; i < n; ++i) rest_ok = rest_ok && (i == w || chi[i] <= g.view);
      if (rest_ok) {
        d.action = ClassifierDecision::Action::kUnlinkView;
        d.unlink_camera = views[w].camera;
        d.reason = "worst view dropped";
        return d;
      }
    }
    if (n == 1 && p.point_class == PointClass::kStatic &&
        p.static_failures + 1 < o.max_static_failures) {
      d.action = ClassifierDecision::Action::kUnlinkView;
      d.unlink_camera = views[0].camera;
      d.reason = "single view failed";
      return d;
    }
    d.action = ClassifierDecision::Action::kDiscard;
    d.point_class = PointClass::kFalse;
    d.reason = n == 1 ? "single view failed" : "fit failed";
    return d;
  }

  // Dynamic.
  if (n < 2) {
    if (p.single_view_frames + 1 > o.max_single_view_frames) {
      d.action = ClassifierDecision::Action::kDiscard;
      d.point_class = PointClass::kFalse;
      d.reason = "dynamic without a second view";
    } else {
      d.reason = "dynamic single view";
    }
    return d;
  }
  DynamicFit f = dynamic_fit(views, o, g);
  if (!f.ok && n >= 3) {
    // Retry without each view in turn; keep the best subset that fits.
    for (std::size_t w = 0; w < n; ++w) {
      std::vector<CurrentView> rest;
      for (std::size_t i = 0; i < n; ++i) {
        if (i != w) rest.push_back(views[i]);
      }
      const DynamicFit fr = dynamic_fit(rest, o, g);
      if (fr.ok) {
        d.action = ClassifierDecision::Action::kUnlinkView;
        d.unlink_camera = views[w].camera;
        d.reason = "dynamic worst view dropped";
        return d;
      }
    }
  }
  if (!f.ok) {
    d.action = ClassifierDecision::Action::kDiscard;
    d.point_class = PointClass::kFalse;
    d.reason = "dynamic fit failed";
    return d;
  }
  d.action = ClassifierDecision::Action::kUpdate;
  d.point_class = PointClass::kDynamic;
  d.p_world = f.t.p_world;
  d.covariance_m2 = f.t.covariance_m2;
  d.retriangulated = true;
  d.reason = "dynamic fit";
  // Still test against the anchor: a dynamic point that stops for long enough is static again.
  const Eigen::Vector3d dp = f.t.p_world - p.anchor_world;
  const Eigen::Matrix3d S = f.t.covariance_m2 + p.anchor_covariance_m2;
  const bool still = p.dynamic_frames > 0 && dp.dot(S.inverse() * dp) <= g.still;
  if (still && p.still_frames + 1 >= o.frames_still_to_static) {
    d.point_class = PointClass::kStatic;
    d.reason = "stopped moving";
  }
  return d;
}

Map::Map(int num_cameras, ClassifierOptions options)
    : num_cameras_(num_cameras),
      options_(options),
      track_to_point_(static_cast<std::size_t>(std::max(0, num_cameras))) {
  if (num_cameras < 1)
    throw InvalidArgument("coslam.map: num_cameras = " + std::to_string(num_cameras) +
                          ": must be >= 1");
  options_.validate();
}

std::uint64_t Map::add_point(const Eigen::Vector3d& p_world, const Eigen::Matrix3d& cov,
                             std::span<const CurrentView> views, std::uint64_t frame,
                             PointClass point_class) {
  if (!p_world.allFinite() || !cov.allFinite())
    throw InvalidArgument("coslam.map.add_point: non-finite point");
  MapPoint p;
  p.id = next_id_++;
  p.p_world = p_world;
  p.covariance_m2 = cov;
  p.point_class = point_class;
  p.created_frame = frame;
  p.class_since_frame = frame;
  p.last_seen_frame = frame;
  p.track_id.assign(static_cast<std::size_t>(num_cameras_), 0);
  p.anchor_world = p_world;
  p.anchor_covariance_m2 = cov;
  const std::uint64_t id = p.id;
  auto& stored = points_.emplace(id, std::move(p)).first->second;
  for (const CurrentView& v : views) {
    link(id, v.camera, v.track_id);
    stored.samples.push_back(PointSample{v.camera, frame, v.view});
  }
  return id;
}

void Map::link(std::uint64_t point_id, int camera, std::uint64_t track_id) {
  if (camera < 0 || camera >= num_cameras_) {
    throw InvalidArgument("coslam.map.link: camera " + std::to_string(camera) + " out of range");
  }
  MapPoint* p = find(point_id);
  if (p == nullptr || track_id == 0) return;
  auto& table = track_to_point_[static_cast<std::size_t>(camera)];
  // The track may be linked to another point: move it.
  if (auto it = table.find(track_id); it != table.end() && it->second != point_id) {
    if (MapPoint* other = find(it->second)) other->track_id[static_cast<std::size_t>(camera)] = 0;
  }
  // The point may hold another track of this camera: release it.
  const std::uint64_t old = p->track_id[static_cast<std::size_t>(camera)];
  if (old != 0 && old != track_id) table.erase(old);
  p->track_id[static_cast<std::size_t>(camera)] = track_id;
  table[track_id] = point_id;
}

void Map::unlink(std::uint64_t point_id, int camera) {
  MapPoint* p = find(point_id);
  if (p == nullptr || camera < 0 || camera >= num_cameras_) return;
  const std::uint64_t t = p->track_id[static_cast<std::size_t>(camera)];
  if (t != 0) track_to_point_[static_cast<std::size_t>(camera)].erase(t);
  p->track_id[static_cast<std::size_t>(camera)] = 0;
}

void Map::erase(std::uint64_t point_id) {
  MapPoint* p = find(point_id);
  if (p == nullptr) return;
  for (int c = 0; c < num_cameras_; ++c) unlink(point_id, c);
  points_.erase(point_id);
}

void Map::merge(std::uint64_t keep, std::uint64_t drop, const Eigen::Vector3d& p_world,
                const Eigen::Matrix3d& covariance_m2, std::size_t max_samples) {
  if (keep == drop)
    throw InvalidArgument("coslam.map.merge: point " + std::to_string(keep) + " into itself");
  MapPoint* k = find(keep);
  MapPoint* d = find(drop);
  if (k == nullptr || d == nullptr) {
    throw InvalidArgument("coslam.map.merge: unknown point " +
                          std::to_string(k == nullptr ? keep : drop));
  }
  if (!p_world.allFinite() || !covariance_m2.allFinite())
    throw InvalidArgument("coslam.map.merge: non-finite point");
  for (int c = 0; c < num_cameras_; ++c) {
    const std::uint64_t t = d->track_id[static_cast<std::size_t>(c)];
    if (t != 0 && k->track_id[static_cast<std::size_t>(c)] == 0) link(keep, c, t);
  }
  std::vector<PointSample> samples = std::move(k->samples);
  samples.insert(samples.end(), d->samples.begin(), d->samples.end());
  std::stable_sort(samples.begin(), samples.end(),
                   [](const PointSample& a, const PointSample& b) { return a.frame < b.frame; });
  if (max_samples >= 2 && samples.size() > max_samples)
    samples.erase(samples.begin() + 1,
                  samples.end() - static_cast<std::ptrdiff_t>(max_samples - 1));
  k->samples = std::move(samples);
  k->p_world = p_world;
  k->covariance_m2 = covariance_m2;
  k->last_seen_frame = std::max(k->last_seen_frame, d->last_seen_frame);
  k->consistent_frames = std::max(k->consistent_frames, d->consistent_frames);
  k->motion_verified = k->motion_verified || d->motion_verified;
  k->refined_frame = std::max(k->refined_frame, d->refined_frame);
  if (!k->has_descriptor && d->has_descriptor) {
    k->descriptor = d->descriptor;
    k->has_descriptor = true;
  }
  k->last_decision = "merged";
  erase(drop);
}

void Map::on_track_lost(int camera, std::uint64_t track_id) {
  if (camera < 0 || camera >= num_cameras_) return;
  auto& table = track_to_point_[static_cast<std::size_t>(camera)];
  const auto it = table.find(track_id);
  if (it == table.end()) return;
  if (MapPoint* p = find(it->second)) p->track_id[static_cast<std::size_t>(camera)] = 0;
  table.erase(it);
}

const MapPoint* Map::point_of_track(int camera, std::uint64_t track_id) const {
  if (camera < 0 || camera >= num_cameras_) return nullptr;
  const auto& table = track_to_point_[static_cast<std::size_t>(camera)];
  const auto it = table.find(track_id);
  return it == table.end() ? nullptr : find(it->second);
}

MapPoint* Map::point_of_track(int camera, std::uint64_t track_id) {
  return const_cast<MapPoint*>(static_cast<const Map*>(this)->point_of_track(camera, track_id));
}

const MapPoint* Map::find(std::uint64_t id) const {
  const auto it = points_.find(id);
  return it == points_.end() ? nullptr : &it->second;
}

MapPoint* Map::find(std::uint64_t id) {
  const auto it = points_.find(id);
  return it == points_.end() ? nullptr : &it->second;
}

void Map::add_sample(MapPoint& p, int camera, std::uint64_t frame, const View& view, int interval,
                     std::size_t max_samples, double min_baseline_m) {
  std::uint64_t last = 0;
  const PointSample* last_sample = nullptr;
  for (const PointSample& s : p.samples) {
    if (s.camera == camera && (last_sample == nullptr || s.frame >= last)) {
      last = s.frame;
      last_sample = &s;
    }
  }
  if (last_sample != nullptr && frame < last + static_cast<std::uint64_t>(interval)) return;
  if (last_sample != nullptr && min_baseline_m > 0.0) {
    const Eigen::Vector3d c0 = last_sample->view.T_camera_world.inverse().translation();
    const Eigen::Vector3d c1 = view.T_camera_world.inverse().translation();
    if ((c1 - c0).norm() < min_baseline_m) return;
  }
  if (p.samples.size() >= max_samples && max_samples >= 2)
    p.samples.erase(p.samples.begin() + 1);  // keep the first
  p.samples.push_back(PointSample{camera, frame, view});
}

void Map::apply(MapPoint& p, const ClassifierDecision& d, std::uint64_t frame) {
  using A = ClassifierDecision::Action;
  const PointClass before = p.point_class;
  switch (d.action) {
    case A::kKeep:
      break;
    case A::kUnlinkView:
      unlink(p.id, d.unlink_camera);
      if (before == PointClass::kStatic || before == PointClass::kUncertain) ++p.static_failures;
      break;
    case A::kUpdate:
      p.point_class = d.point_class;
      p.p_world = d.p_world;
      p.covariance_m2 = d.covariance_m2;
      break;
    case A::kDiscard:
      return;  // erased by the caller
  }
  if (p.point_class != before) p.class_since_frame = frame;
  // Counters.
  if (p.point_class == PointClass::kStatic || p.point_class == PointClass::kUncertain) {
    if (d.action == A::kKeep || (d.action == A::kUpdate && before != PointClass::kDynamic))
      ++p.consistent_frames;
    if (before == PointClass::kDynamic) {
      p.consistent_frames = 0;
      p.dynamic_frames = 0;
      p.still_frames = 0;
    }
  } else if (p.point_class == PointClass::kDynamic) {
    p.consistent_frames = 0;
    if (d.retriangulated) {
      p.single_view_frames = 0;
      p.dynamic_stamp_frame = frame;
      const Eigen::Vector3d dp = d.p_world - p.anchor_world;
      const Eigen::Matrix3d S = d.covariance_m2 + p.anchor_covariance_m2;
      const bool still =
          p.dynamic_frames > 0 && dp.dot(S.inverse() * dp) <= gates_of(options_).still;
      if (still) {
        ++p.still_frames;
      } else {
        p.still_frames = 0;
        p.anchor_world = d.p_world;
        p.anchor_covariance_m2 = d.covariance_m2;
      }
      ++p.dynamic_frames;
    } else if (d.action == A::kKeep) {
      ++p.single_view_frames;
    }
  }
}

ClassCounts Map::classify(
    const std::unordered_map<std::uint64_t, std::vector<CurrentView>>& views_by_point,
    std::uint64_t frame, const std::function<bool(const Eigen::Vector3d&)>& on_moving_object) {
  std::vector<std::uint64_t> discard;
  for (const auto& [id, views] : views_by_point) {
    MapPoint* p = find(id);
    if (p == nullptr || views.empty()) continue;
    p->last_seen_frame = frame;
    ClassifierDecision d = classify_point(*p, views, options_);
    if (on_moving_object && p->point_class == PointClass::kDynamic &&
        d.action == ClassifierDecision::Action::kUpdate && d.point_class == PointClass::kStatic &&
        on_moving_object(d.p_world)) {
      d.point_class = PointClass::kDynamic;
      d.reason = "still on the moving object";
    }
    p->last_decision = d.reason;
    if (d.action == ClassifierDecision::Action::kDiscard) {
      discard.push_back(id);
      continue;
    }
    apply(*p, d, frame);
  }
  for (std::uint64_t id : discard) erase(id);
  discarded_total_ += static_cast<int>(discard.size());
  ClassCounts c = counts();
  c.num_false = static_cast<int>(discard.size());
  return c;
}

ClassCounts Map::counts() const {
  ClassCounts c;
  for (const auto& [id, p] : points_) {
    switch (p.point_class) {
      case PointClass::kStatic:
        ++c.num_static;
        break;
      case PointClass::kDynamic:
        ++c.num_dynamic;
        break;
      case PointClass::kUncertain:
        ++c.num_uncertain;
        break;
      case PointClass::kFalse:
        break;
    }
  }
  c.num_false = discarded_total_;
  return c;
}

}  // namespace encircle::coslam
