#include "encircle/coslam/coslam.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <string_view>

#include "coslam_impl.hpp"
#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"

namespace encircle::coslam {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Runs f(i) for i in [0, n) on OpenCV's pool when threads > 1 (each index once).
template <class F>
void parallel_for_cameras(int n, int threads, F&& f) {
  if (threads <= 1 || n <= 1) {
    for (int i = 0; i < n; ++i) f(i);
    return;
  }
  cv::parallel_for_(
      cv::Range(0, n),
      [&](const cv::Range& r) {
        for (int i = r.start; i < r.end; ++i) f(i);
      },
      n);
}

}  // namespace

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

void MappingOptions::validate() const {
  OptionChecker c("coslam.mapping");
  c.ge("inter_camera_interval_frames", inter_camera_interval_frames, 1)
      .in("max_hamming", max_hamming, 1, 256);
  c.gt("ratio", ratio, 0.0).le("ratio", ratio, 1.0).ge("min_parallax_rad", min_parallax_rad, 0.0);
  c.gt("min_depth_m", min_depth_m, 0.0).gt("max_depth_m", max_depth_m, min_depth_m);
  c.ge("min_track_age_frames", min_track_age_frames, 1)
      .ge("track_sample_interval_frames", track_sample_interval_frames, 1);
  c.ge("max_track_samples", max_track_samples, 2)
      .ge("max_new_points_per_camera", max_new_points_per_camera, 0);
  c.ge("active_window_frames", active_window_frames, 1)
      .ge("dynamic_search_px", dynamic_search_px, 0.0);
  c.ge("min_shared_points", min_shared_points, 1)
      .ge("point_sample_interval_frames", point_sample_interval_frames, 1);
  c.ge("max_point_samples", max_point_samples, 2).ge("forget_after_frames", forget_after_frames, 1);
  c.ge("min_sample_baseline_m", min_sample_baseline_m, 0.0);
  c.ge("dynamic_mask_radius_px", dynamic_mask_radius_px, 0.0)
      .ge("refine_interval_frames", refine_interval_frames, 0);
  c.ge("max_refinements_per_frame", max_refinements_per_frame, 0);
  c.throw_if_any();
}

void PoseOptions::validate() const {
  OptionChecker c("coslam.pose");
  c.ge("grid_cols", grid_cols, 1)
      .ge("grid_rows", grid_rows, 1)
      .ge("per_block", per_block, 1)
      .ge("min_static_points", min_static_points, 0);
  c.ge("stationary_median_px", stationary_median_px, 0.0).ge("min_inliers", min_inliers, 4);
  c.throw_if_any();
}

void KeyFrameOptions::validate() const {
  OptionChecker c("coslam.key_frames");
  c.ge("min_interval_frames", min_interval_frames, 1).gt("translation_m", translation_m, 0.0);
  c.gt("rotation_rad", rotation_rad, 0.0).in("min_linked_ratio", min_linked_ratio, 0.0, 1.0);
  c.ge("max_interval_frames", max_interval_frames, min_interval_frames);
  c.ge("window", window, 2)
      .ge("fixed_key_frames", fixed_key_frames, 1)
      .lt("fixed_key_frames", fixed_key_frames, window);
  c.throw_if_any();
  ba.validate();
}

void CoSlamOptions::validate() const {
  OptionChecker c("coslam");
  c.require(!camera_names.empty(), "camera_names", "at least one camera");
  c.require(calibrations.size() == camera_names.size(), "calibrations",
            std::to_string(calibrations.size()) + " calibrations for " +
                std::to_string(camera_names.size()) + " cameras");
  c.gt("pixel_sigma_px", pixel_sigma_px, 0.0).finite("pixel_sigma_px", pixel_sigma_px);
  c.ge("min_dynamic_frames_to_report", min_dynamic_frames_to_report, 1)
      .ge("relocalize_min_inliers", relocalize_min_inliers, 6);
  c.ge("num_threads", num_threads, 1);
  c.throw_if_any();
  for (std::size_t i = 0; i < calibrations.size(); ++i)
    calibrations[i].validate("coslam.calibrations[" + std::to_string(i) + "]");
  tracker.validate();
  classifier.validate();
  pnp.validate();
  pose.validate();
  init.validate();
  marker_detector.validate();
  mapping.validate();
  key_frames.validate();
  scale.validate();
  moving_object.validate();
}

// ---- construction ---------------------------------------------------------------------------

namespace {
// Deterministic runs (synchronous_ba) do not cap a bundle adjustment by wall time: a cap makes
// the result depend on the machine's load (measured: the lockstep CoSLAM manifests diverged from
// their baseline after 5-40 s of simulation on a 2-core machine at load 15-20, and matched it
// byte for byte without the cap). The iteration limit still bounds every solve.
constexpr double kNoWallClockCapS = 1e9;

CoSlamOptions propagate_sigma(CoSlamOptions o) {
  o.validate();
  o.classifier.pixel_sigma_px = o.pixel_sigma_px;
  o.pnp.pixel_sigma_px = o.pixel_sigma_px;
  o.init.pixel_sigma_px = o.pixel_sigma_px;
  o.key_frames.ba.pixel_sigma_px = o.pixel_sigma_px;
  if (o.synchronous_ba) {
    o.init.ba.max_solver_time_s = kNoWallClockCapS;
    o.key_frames.ba.max_solver_time_s = kNoWallClockCapS;
  }
  return o;
}
}  // namespace

CoSlam::Impl::Impl(CoSlamOptions o)
    : opt(propagate_sigma(std::move(o))),
      nc(static_cast<int>(opt.camera_names.size())),
      map(nc, opt.classifier),
      region(opt.moving_object) {
  cams.resize(static_cast<std::size_t>(nc));
  for (int c = 0; c < nc; ++c) {
    CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    cr.name = opt.camera_names[static_cast<std::size_t>(c)];
    cr.camera = opt.calibrations[static_cast<std::size_t>(c)];
    cr.ideal = cr.camera.ideal();
    cr.tracker = std::make_unique<feature_tracker::FeatureTracker>(opt.tracker);
    cr.brief = std::make_unique<feature_tracker::BriefExtractor>(opt.tracker.brief);
  }
  gate_view = chi2_quantile(2, 1.0 - opt.classifier.false_alarm_probability);
  // Two independent pixel errors project onto the epipolar normal: σ√2; gate at χ²₁(1 − α).
  epipolar_gate_px = std::sqrt(chi2_quantile(1, 1.0 - opt.classifier.false_alarm_probability)) *
                     std::sqrt(2.0) * opt.pixel_sigma_px;
  key_frame_now.assign(static_cast<std::size_t>(nc), 0);
  region_box.assign(static_cast<std::size_t>(nc), RegionImageBox{});
}

CoSlam::CoSlam(CoSlamOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}

CoSlam::~CoSlam() {
  if (impl_ && impl_->ba && impl_->ba->future.valid()) impl_->ba->future.wait();
}

const CoSlamOptions& CoSlam::options() const {
  return impl_->opt;
}
bool CoSlam::initialized() const {
  return impl_->initialized;
}
const Map& CoSlam::map() const {
  return impl_->map;
}

void CoSlam::finish_bundle_adjustment() {
  FrameResult dummy;
  impl_->poll_ba(dummy, true);
}

// ---- per frame ------------------------------------------------------------------------------

FrameResult CoSlam::process(const FrameSetInput& set) {
  Impl& I = *impl_;
  if (static_cast<int>(set.cameras.size()) != I.nc) {
    throw InvalidArgument("coslam.process: frame set has " + std::to_string(set.cameras.size()) +
                          " cameras, configured " + std::to_string(I.nc));
  }
  bool any = false;
  for (std::size_t c = 0; c < set.cameras.size(); ++c) {
    const cv::Mat& im = set.cameras[c].image;
    if (im.empty()) continue;
    any = true;
    if (im.type() != CV_8UC1 && im.type() != CV_8UC3) {
      throw InvalidArgument("coslam.process: camera " + I.cams[c].name + " image type " +
                            std::to_string(im.type()) + ": must be CV_8UC1 or CV_8UC3");
    }
    const geometry::CameraModel& K = I.cams[c].camera;
    if (im.cols != K.width_px || im.rows != K.height_px) {
      throw InvalidArgument("coslam.process: camera " + I.cams[c].name + " image is " +
                            std::to_string(im.cols) + "x" + std::to_string(im.rows) +
                            ", calibration says " + std::to_string(K.width_px) + "x" +
                            std::to_string(K.height_px));
    }
  }
  if (!any) throw InvalidArgument("coslam.process: frame set without any image");
  const auto t0 = Clock::now();
  std::vector<TrackedCameraInput> tracked(static_cast<std::size_t>(I.nc));
  parallel_for_cameras(I.nc, I.opt.num_threads, [&](int c) {
    const CameraFrameInput& in = set.cameras[static_cast<std::size_t>(c)];
    if (in.image.empty()) return;
    TrackedCameraInput& out = tracked[static_cast<std::size_t>(c)];
    if (in.image.type() == CV_8UC3) {
      cv::cvtColor(in.image, out.grey, cv::COLOR_BGR2GRAY);
    } else {
      out.grey = in.image;
    }
    feature_tracker::TrackerFrame tf =
        I.cams[static_cast<std::size_t>(c)].tracker->process(out.grey, in.stamp);
    out.present = true;
    out.stamp = in.stamp;
    out.tracks = std::move(tf.tracks);
    out.lost = std::move(tf.lost);
  });
  return I.run(set.stamp, tracked, ms_since(t0));
}

FrameResult CoSlam::process_tracked(Time stamp, std::span<const TrackedCameraInput> cameras) {
  Impl& I = *impl_;
  if (static_cast<int>(cameras.size()) != I.nc) {
    throw InvalidArgument("coslam.process_tracked: " + std::to_string(cameras.size()) +
                          " cameras, configured " + std::to_string(I.nc));
  }
  for (std::size_t c = 0; c < cameras.size(); ++c) {
    if (cameras[c].present && (cameras[c].grey.empty() || cameras[c].grey.type() != CV_8UC1)) {
      throw InvalidArgument("coslam.process_tracked: camera " + I.cams[c].name +
                            " needs its grey (CV_8UC1) image");
    }
    for (const auto& t : cameras[c].tracks) {
      if (!std::isfinite(t.x_px) || !std::isfinite(t.y_px)) {
        throw InvalidArgument("coslam.process_tracked: camera " + I.cams[c].name + " track " +
                              std::to_string(t.id) + " is not finite");
      }
    }
  }
  return I.run(stamp, cameras, 0.0);
}

FrameResult CoSlam::Impl::run(Time stamp, std::span<const TrackedCameraInput> inputs,
                              double tracking_ms) {
  const auto t_start = Clock::now();
  FrameResult r;
  r.stamp = stamp;
  r.frame_index = frame;
  r.times.tracking_ms = tracking_ms;
  poll_ba(r, false);
  std::fill(key_frame_now.begin(), key_frame_now.end(), 0);
  for (int c = 0; c < nc; ++c) ingest(c, inputs[static_cast<std::size_t>(c)]);

  if (!initialized) {
    const auto t0 = Clock::now();
    try_initialize(r);
    r.times.initialization_ms = ms_since(t0);
    outputs(r);
    r.times.total_ms = tracking_ms + ms_since(t_start);
    ++frame;
    return r;
  }

  auto t0 = Clock::now();
  parallel_for_cameras(nc, opt.num_threads, [&](int c) {
    const CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    if (cr.present && cr.state == CameraState::kTracking) update_pose(c);
  });
  for (int c = 0; c < nc; ++c) {
    CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    if (cr.present && cr.state == CameraState::kLost) relocalize(c);
    // Track samples for single-camera triangulation, at the pose just estimated.
    if (!usable(c)) continue;
    for (std::uint64_t id : cr.order) {
      TrackInfo& t = cr.tracks[id];
      if (!t.samples.empty() &&
          frame < t.samples.back().frame +
                      static_cast<std::uint64_t>(opt.mapping.track_sample_interval_frames))
        continue;
      if (!t.samples.empty() && (t.samples.back().T_camera_world.inverse().translation() -
                                 cr.T_cw.inverse().translation())
                                        .norm() < opt.mapping.min_sample_baseline_m) {
        continue;
      }
      if (static_cast<int>(t.samples.size()) >= opt.mapping.max_track_samples)
        t.samples.erase(t.samples.begin() + 1);
      t.samples.push_back(TrackSample{frame, t.uv_px, cr.T_cw});
    }
  }
  r.times.pose_ms = ms_since(t0);

  t0 = Clock::now();
  classify(r);
  group_cameras();
  update_moving_region(stamp);
  r.times.classification_ms = ms_since(t0);

  t0 = Clock::now();
  if (frame % static_cast<std::uint64_t>(opt.mapping.inter_camera_interval_frames) == 0)
    map_inter_camera(r);
  if (opt.mapping.register_points) register_points(r);
  map_intra_camera(r);
  // Forget long-unseen points.
  if (frame % 30 == 0) {
    std::vector<std::uint64_t> old;
    for (const auto& [id, p] : map.points()) {
      if (p.last_seen_frame + static_cast<std::uint64_t>(opt.mapping.forget_after_frames) < frame)
        old.push_back(id);
    }
    for (std::uint64_t id : old) map.erase(id);
  }
  r.times.mapping_ms = ms_since(t0);

  t0 = Clock::now();
  key_frames(r);
  r.times.key_frame_ms = ms_since(t0);

  t0 = Clock::now();
  correct_scale(r);
  r.times.scale_ms = ms_since(t0);

  outputs(r);
  r.times.total_ms = tracking_ms + ms_since(t_start);
  ++frame;
  return r;
}

View CoSlam::Impl::view_of(int c, const Eigen::Vector2d& uv) const {
  const CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
  return View{cr.T_cw, &cr.ideal, uv};
}

void CoSlam::Impl::ingest(int c, const TrackedCameraInput& in) {
  CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
  cr.present = in.present;
  if (!in.present) return;
  cr.stamp = in.stamp;
  cr.grey = in.grey;
  for (const auto& l : in.lost) {
    cr.tracks.erase(l.id);
    map.on_track_lost(c, l.id);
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
  // Tracks that disappeared without a loss record (another tracker's convention): unlink.
  for (const auto& [id, info] : cr.tracks) {
    if (next.find(id) == next.end()) map.on_track_lost(c, id);
  }
  cr.tracks = std::move(next);
}

const PointDescriptor& CoSlam::Impl::descriptor(int c, std::uint64_t track_id) {
  CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
  TrackInfo& t = cr.tracks[track_id];
  if (t.descriptor_frame != frame) {
    if (cr.brief_frame != frame) {
      cr.brief->set_image(cr.grey);
      cr.brief_frame = frame;
    }
    t.descriptor = cr.brief->compute(t.raw_px);
    t.descriptor_frame = frame;
  }
  return t.descriptor;
}

// ---- initialisation -------------------------------------------------------------------------

bool CoSlam::Impl::try_initialize(FrameResult& r) {
  for (int c = 0; c < nc; ++c) {
    if (!cams[static_cast<std::size_t>(c)].present) {
      r.init_failure =
          "camera " + cams[static_cast<std::size_t>(c)].name + " has no frame in this set";
      return false;
    }
  }
  if (nc < 2) {
    r.init_failure = "initialisation needs two or more cameras";
    return false;
  }
  std::vector<InitCamera> ic(static_cast<std::size_t>(nc));
  for (int c = 0; c < nc; ++c) {
    CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    InitCamera& cam = ic[static_cast<std::size_t>(c)];
    cam.camera = cr.ideal;
    for (std::uint64_t id : cr.order) {
      InitFeature f;
      f.track_id = id;
      f.uv_px = cr.tracks[id].uv_px;
      f.descriptor = descriptor(c, id);
      cam.features.push_back(f);
    }
    for (MarkerObservation m : detect_markers(cr.grey, opt.marker_detector)) {
      // Corners into the ideal model like the tracks; a marker with a corner the lens model
      // cannot invert is left out.
      bool ok = true;
      for (auto& p : m.corners_px) {
        const auto ideal = cr.camera.undistort_px(p);
        ok = ok && ideal.has_value();
        if (ideal) p = *ideal;
      }
      if (ok) cam.markers.push_back(m);
    }
  }
  const InitResult res = initialize_map(ic, opt.init);
  if (!res.ok) {
    r.init_failure = res.failure;
    return false;
  }
  initialized = true;
  r.initialized_now = true;
  scale_total = res.map_to_world.scale;
  for (int c = 0; c < nc; ++c) {
    CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    cr.T_cw = res.T_camera_world[static_cast<std::size_t>(c)];
    cr.T_cw_prev = cr.T_cw;
    cr.has_prev = false;
    cr.state = CameraState::kTracking;
    cr.num_registered = 0;
  }
  for (const InitPoint& p : res.points) {
    std::vector<CurrentView> views;
    for (int c = 0; c < nc; ++c) {
      const std::uint64_t tid = p.track_id[static_cast<std::size_t>(c)];
      if (tid == 0) continue;
      views.push_back(
          CurrentView{c, tid, view_of(c, cams[static_cast<std::size_t>(c)].tracks[tid].uv_px)});
    }
    const std::uint64_t id =
        map.add_point(p.p_world, p.covariance_m2, views, frame, PointClass::kStatic);
    MapPoint* mp = map.find(id);
    mp->descriptor = descriptor(views.front().camera, views.front().track_id);
    mp->has_descriptor = true;
  }
  for (int c = 0; c < nc; ++c) {
    CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    for (std::uint64_t id : cr.order)
      cr.tracks[id].samples.push_back(TrackSample{frame, cr.tracks[id].uv_px, cr.T_cw});
  }
  // The first key frame and the first camera groups.
  views_by_point.clear();
  for (int c = 0; c < nc; ++c) {
    for (std::uint64_t id : cams[static_cast<std::size_t>(c)].order) {
      if (const MapPoint* p = map.point_of_track(c, id)) {
        views_by_point[p->id].push_back(
            CurrentView{c, id, view_of(c, cams[static_cast<std::size_t>(c)].tracks[id].uv_px)});
      }
    }
  }
  group_cameras();
  key_frames(r);
  return true;
}

// ---- pose -----------------------------------------------------------------------------------

void CoSlam::Impl::update_pose(int c) {
  CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
  const PoseOptions& po = opt.pose;
  const geometry::CameraModel& K = cr.ideal;
  // Standing still? Median image motion of every track that existed in the last frame.
  cr.stationary = false;
  {
    std::vector<double> motion;
    motion.reserve(cr.order.size());
    for (std::uint64_t id : cr.order) {
      const TrackInfo& t = cr.tracks.find(id)->second;
      if (t.has_prev_uv) motion.push_back((t.uv_px - t.prev_uv_px).norm());
    }
    cr.median_motion_px = 0.0;
    if (motion.size() >= 20) {
      std::nth_element(motion.begin(),
                       motion.begin() + static_cast<std::ptrdiff_t>(motion.size() / 2),
                       motion.end());
      cr.median_motion_px = motion[motion.size() / 2];
      if (cr.median_motion_px < po.stationary_median_px) {
        cr.stationary = true;
        cr.T_cw_prev = cr.T_cw;  // zero velocity
        cr.has_prev = true;
        cr.lost_frames = 0;
        return;
      }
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
    const MapPoint* p = static_cast<const Map&>(map).point_of_track(c, id);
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
  // Weights from each point's own uncertainty projected at the prior (σ² / (σ² + σ_point²)).
  std::vector<double> w(P.size(), 1.0);
  const double s2 = opt.pixel_sigma_px * opt.pixel_sigma_px;
  for (std::size_t i = 0; i < P.size(); ++i) {
    const Eigen::Vector3d pc = prior * P[i];
    if (!(pc.z() > 1e-6)) continue;
    const Eigen::Matrix<double, 2, 3> J = projection_jacobian(K, pc) * prior.linear();
    w[i] = s2 / (s2 + 0.5 * (J * pts[i]->covariance_m2 * J.transpose()).trace());
  }
  const PnpResult pr = solve_pnp(P, uv, K, opt.pnp, prior, w);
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

void CoSlam::Impl::relocalize(int c) {
  CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
  ++cr.lost_frames;
  // Candidate points: static or uncertain, with a descriptor, seen recently, and in front of
  // the camera's last pose within a generous field of view (repetitive texture elsewhere in
  // the map would defeat the ratio test); newest first, bounded.
  const geometry::CameraModel& K = cr.ideal;
  std::vector<const MapPoint*> cand;
  for (const auto& [id, p] : map.points()) {
    if (p.point_class == PointClass::kDynamic || p.point_class == PointClass::kFalse ||
        !p.has_descriptor)
      continue;
    if (p.last_seen_frame + 300 < frame) continue;
    const Eigen::Vector3d pc = cr.T_cw * p.p_world;
    if (pc.z() < 0.2) continue;
    const Eigen::Vector2d uv = K.project_ideal(pc);
    if (uv.x() < -0.5 * K.width_px || uv.x() > 1.5 * K.width_px || uv.y() < -0.5 * K.height_px ||
        uv.y() > 1.5 * K.height_px)
      continue;
    cand.push_back(&p);
  }
  std::sort(cand.begin(), cand.end(), [](const MapPoint* a, const MapPoint* b) {
    return a->last_seen_frame != b->last_seen_frame ? a->last_seen_frame > b->last_seen_frame
                                                    : a->id < b->id;
  });
  if (cand.size() > 3000) cand.resize(3000);
  std::vector<PointDescriptor> pd, td;
  for (const MapPoint* p : cand) pd.push_back(p->descriptor);
  for (std::uint64_t id : cr.order) td.push_back(descriptor(c, id));
  const auto m = match_descriptors(td, pd, opt.mapping.max_hamming, 0.9);
  if (static_cast<int>(m.size()) < opt.relocalize_min_inliers) return;
  std::vector<Eigen::Vector3d> P;
  std::vector<Eigen::Vector2d> uv;
  for (const auto& [ti, pi] : m) {
    P.push_back(cand[static_cast<std::size_t>(pi)]->p_world);
    uv.push_back(cr.tracks[cr.order[static_cast<std::size_t>(ti)]].uv_px);
  }
  PnpOptions po = opt.pnp;
  po.ransac_iterations = 500;
  const PnpResult pr = solve_pnp(P, uv, cr.ideal, po);
  if (!pr.ok || pr.num_inliers < opt.relocalize_min_inliers) return;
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
      map.link(cand[static_cast<std::size_t>(m[k].second)]->id, c,
               cr.order[static_cast<std::size_t>(m[k].first)]);
  }
}

// ---- classification and grouping ------------------------------------------------------------

void CoSlam::Impl::classify(FrameResult& r) {
  views_by_point.clear();
  for (int c = 0; c < nc; ++c) {
    if (!usable(c)) continue;
    const CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    for (std::uint64_t id : cr.order) {
      if (const MapPoint* p = map.point_of_track(c, id)) {
        views_by_point[p->id].push_back(
            CurrentView{c, id, view_of(c, cr.tracks.find(id)->second.uv_px)});
      }
    }
  }
  const MovingObjectOptions& mob = opt.moving_object;
  std::function<bool(const Eigen::Vector3d&)> on_object;
  if (mob.enabled && mob.keep_still_points_dynamic && region.valid()) {
    on_object = [&](const Eigen::Vector3d& p) { return region.contains(p); };
  }
  r.counts = map.classify(views_by_point, frame, on_object);
  const MappingOptions& mo = opt.mapping;
  int refined = 0;
  const double s2 = opt.pixel_sigma_px * opt.pixel_sigma_px;
  for (auto& [id, views] : views_by_point) {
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
          triangulate(vs, TriangulationOptions{.pixel_sigma_px = opt.pixel_sigma_px});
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
        map.add_sample(*p, v.camera, frame, v.view, opt.mapping.point_sample_interval_frames,
                       static_cast<std::size_t>(opt.mapping.max_point_samples),
                       opt.mapping.min_sample_baseline_m);
      }
    }
  }
}

void CoSlam::Impl::group_cameras() {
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
      if (usable(i) && usable(j) &&
          shared[static_cast<std::size_t>(i * nc + j)] >= opt.mapping.min_shared_points) {
        const int a = root(i), b = root(j);
        g[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
      }
    }
  }
  for (int c = 0; c < nc; ++c) {
    const bool tracking = cams[static_cast<std::size_t>(c)].state == CameraState::kTracking;
    cams[static_cast<std::size_t>(c)].group = tracking ? root(c) : -1;
  }
}

// ---- key frames and bundle adjustment -------------------------------------------------------

void CoSlam::Impl::key_frames(FrameResult& r) {
  if (!opt.key_frames.bundle_adjust && !key_frames_.empty()) return;
  const KeyFrameOptions& ko = opt.key_frames;
  bool need = key_frames_.empty();
  if (!need && frame >= last_key_frame + static_cast<std::uint64_t>(ko.min_interval_frames)) {
    for (int c = 0; c < nc && !need; ++c) {
      if (!usable(c)) continue;
      const CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
      if (!cr.has_key) {
        need = true;
        break;
      }
      const Eigen::Isometry3d d = cr.T_cw * cr.T_cw_key.inverse();
      const double moved =
          (cr.T_cw.inverse().translation() - cr.T_cw_key.inverse().translation()).norm();
      const double turned = Eigen::AngleAxisd(d.linear()).angle();
      int linked = 0;
      for (std::uint64_t id : cr.order) linked += map.point_of_track(c, id) != nullptr;
      need = moved >= ko.translation_m || turned >= ko.rotation_rad ||
             linked < ko.min_linked_ratio * cr.linked_at_key ||
             (frame >= last_key_frame + static_cast<std::uint64_t>(ko.max_interval_frames) &&
              moved > 0.2 * ko.translation_m);
    }
  }
  if (!need) return;
  KeyFrame kf;
  kf.frame = frame;
  kf.T_cw.resize(static_cast<std::size_t>(nc));
  kf.observations.resize(static_cast<std::size_t>(nc));
  for (int c = 0; c < nc; ++c) {
    CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    if (!usable(c)) continue;
    kf.T_cw[static_cast<std::size_t>(c)] = cr.T_cw;
    int linked = 0;
    for (std::uint64_t id : cr.order) {
      const MapPoint* p = map.point_of_track(c, id);
      if (p == nullptr) continue;
      ++linked;
      if (p->point_class == PointClass::kStatic || p->point_class == PointClass::kUncertain) {
        kf.observations[static_cast<std::size_t>(c)].emplace_back(p->id, cr.tracks[id].uv_px);
      }
    }
    cr.T_cw_key = cr.T_cw;
    cr.linked_at_key = linked;
    cr.has_key = true;
    key_frame_now[static_cast<std::size_t>(c)] = 1;
  }
  key_frames_.push_back(std::move(kf));
  while (static_cast<int>(key_frames_.size()) > ko.window) key_frames_.pop_front();
  last_key_frame = frame;
  if (ko.bundle_adjust && !ba && static_cast<int>(key_frames_.size()) > ko.fixed_key_frames) {
    launch_ba();
    r.ba_started = ba.has_value();
    if (opt.synchronous_ba) poll_ba(r, true);
  }
}

void CoSlam::Impl::launch_ba() {
  BaProblem prob;
  BaJob job;
  std::unordered_map<std::uint64_t, int> point_index;
  for (std::size_t k = 0; k < key_frames_.size(); ++k) {
    const KeyFrame& kf = key_frames_[k];
    for (int c = 0; c < nc; ++c) {
      if (!kf.T_cw[static_cast<std::size_t>(c)]) continue;
      const int ci = static_cast<int>(prob.cameras.size());
      prob.cameras.push_back(BaCamera{*kf.T_cw[static_cast<std::size_t>(c)],
                                      cams[static_cast<std::size_t>(c)].ideal,
                                      static_cast<int>(k) < opt.key_frames.fixed_key_frames});
      job.camera_of.emplace_back(kf.frame, c);
      for (const auto& [pid, uv] : kf.observations[static_cast<std::size_t>(c)]) {
        const MapPoint* p = map.find(pid);
        if (p == nullptr ||
            (p->point_class != PointClass::kStatic && p->point_class != PointClass::kUncertain))
          continue;
        auto [it, inserted] = point_index.try_emplace(pid, static_cast<int>(prob.points.size()));
        if (inserted) {
          prob.points.push_back(BaPoint{p->p_world, false});
          job.point_of.push_back(pid);
        }
        prob.observations.push_back(BaObservation{ci, it->second, uv});
      }
    }
  }
  if (prob.observations.empty()) return;
  const BaOptions bo = opt.key_frames.ba;
  job.future = std::async(std::launch::async,
                          [p = std::move(prob), bo]() { return solve_bundle_adjustment(p, bo); });
  ba = std::move(job);
}

bool CoSlam::Impl::apply_ba(const BaResult& res, const BaJob& job) {
  if (!res.usable || job.stale) return false;
  // Newest corrected key frame per camera: the current pose moves with it.
  std::vector<std::optional<Eigen::Isometry3d>> delta(static_cast<std::size_t>(nc));
  std::vector<std::uint64_t> newest(static_cast<std::size_t>(nc), 0);
  for (std::size_t i = 0; i < job.camera_of.size(); ++i) {
    const auto [kf_frame, c] = job.camera_of[i];
    for (KeyFrame& kf : key_frames_) {
      if (kf.frame != kf_frame || !kf.T_cw[static_cast<std::size_t>(c)]) continue;
      const Eigen::Isometry3d old = *kf.T_cw[static_cast<std::size_t>(c)];
      kf.T_cw[static_cast<std::size_t>(c)] = res.T_camera_world[i];
      if (kf_frame >= newest[static_cast<std::size_t>(c)]) {
        newest[static_cast<std::size_t>(c)] = kf_frame;
        delta[static_cast<std::size_t>(c)] = old.inverse() * res.T_camera_world[i];
      }
    }
  }
  for (int c = 0; c < nc; ++c) {
    if (!delta[static_cast<std::size_t>(c)]) continue;
    CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    cr.T_cw = orthonormalized(cr.T_cw * *delta[static_cast<std::size_t>(c)]);
    cr.T_cw_prev = orthonormalized(cr.T_cw_prev * *delta[static_cast<std::size_t>(c)]);
    cr.T_cw_key = orthonormalized(cr.T_cw_key * *delta[static_cast<std::size_t>(c)]);
  }
  for (std::size_t i = 0; i < job.point_of.size(); ++i) {
    if (!res.point_optimised[i]) continue;
    MapPoint* p = map.find(job.point_of[i]);
    if (p == nullptr ||
        (p->point_class != PointClass::kStatic && p->point_class != PointClass::kUncertain))
      continue;
    p->p_world = res.p_world[i];
  }
  return true;
}

void CoSlam::Impl::poll_ba(FrameResult& r, bool wait) {
  if (!ba || !ba->future.valid()) {
    ba.reset();
    return;
  }
  if (!wait && ba->future.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
  const BaResult res = ba->future.get();
  r.ba_applied = apply_ba(res, *ba);
  r.ba_rms_px = res.final_rms_px;
  r.ba_solve_ms = res.solve_ms;
  r.ba_cameras = static_cast<int>(ba->camera_of.size());
  r.ba_points = static_cast<int>(ba->point_of.size());
  ba.reset();
}

// ---- scale drift ----------------------------------------------------------------------------

void CoSlam::Impl::correct_scale(FrameResult& r) {
  const ScaleCorrectionOptions& so = opt.scale;
  if (so.signal == ScaleSignal::kNone ||
      frame % static_cast<std::uint64_t>(so.interval_frames) != 0)
    return;
  std::vector<double> ratios;
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
  int n = 0;
  for (int c = 0; c < nc; ++c) {
    if (!usable(c)) continue;
    pivot += cams[static_cast<std::size_t>(c)].T_cw.inverse().translation();
    ++n;
  }
  if (n == 0) return;
  pivot /= n;
  if (so.signal == ScaleSignal::kCameraHeight) {
    for (int c = 0; c < nc; ++c) {
      if (!usable(c)) continue;
      const CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
      std::vector<Eigen::Vector3d> pts;
      for (std::uint64_t id : cr.order) {
        const MapPoint* p = map.point_of_track(c, id);
        if (p != nullptr && p->point_class == PointClass::kStatic) pts.push_back(p->p_world);
      }
      const ScaleMeasurement m = measure_scale_from_floor(cr.T_cw.inverse().translation(), pts, so);
      if (m.ok) ratios.push_back(m.ratio);
    }
  } else {
    std::vector<Eigen::Vector3d> pts;
    for (const auto& [id, views] : views_by_point) {
      const MapPoint* p = map.find(id);
      if (p != nullptr && p->point_class == PointClass::kDynamic && p->dynamic_stamp_frame == frame)
        pts.push_back(p->p_world);
    }
    const ScaleMeasurement m = measure_scale_from_target(pts, so);
    if (m.ok) ratios.push_back(m.ratio);
  }
  if (ratios.empty()) return;
  std::sort(ratios.begin(), ratios.end());
  const double k = ratios[ratios.size() / 2];
  const double f = scale_correction_factor(k, so);
  if (f == 1.0) return;
  apply_scale(f, pivot);
  r.scale_correction = ScaleCorrection{k, f, pivot, so.signal};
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
    p.covariance_m2 *= f * f;
    p.anchor_covariance_m2 *= f * f;
    for (PointSample& s : p.samples) s.view.T_camera_world = scale_pose(s.view.T_camera_world);
  }
  for (CameraRuntime& cr : cams) {
    cr.T_cw = scale_pose(cr.T_cw);
    cr.T_cw_prev = scale_pose(cr.T_cw_prev);
    cr.T_cw_key = scale_pose(cr.T_cw_key);
    for (auto& [id, t] : cr.tracks) {
      for (TrackSample& s : t.samples) s.T_camera_world = scale_pose(s.T_camera_world);
    }
  }
  for (KeyFrame& kf : key_frames_) {
    for (auto& T : kf.T_cw) {
      if (T) T = scale_pose(*T);
    }
  }
  if (ba) ba->stale = true;
  scale_total *= f;
}

// ---- the moving object's region ---------------------------------------------------------------

void CoSlam::Impl::update_moving_region(Time stamp) {
  if (!opt.moving_object.enabled) return;
  std::vector<Eigen::Vector3d> dynamic_points;
  for (const auto& [id, views] : views_by_point) {
    const MapPoint* p = map.find(id);
    if (p == nullptr || p->point_class != PointClass::kDynamic || p->dynamic_stamp_frame != frame)
      continue;
    dynamic_points.push_back(p->p_world);
  }
  region.update(stamp, dynamic_points);
  // Points in the region are held uncertain (never confirmed static there).
  for (auto& [id, p0] : map.points()) {
    MapPoint& p = *map.find(id);
    p.hold_uncertain = region.contains(p.p_world);
  }
  // The region's image box per camera (for single-camera mapping).
  for (int c = 0; c < nc; ++c) {
    const CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    region_box[static_cast<std::size_t>(c)] =
        usable(c) ? region.image_box(cr.T_cw, cr.ideal) : RegionImageBox{};
  }
}

// ---- outputs --------------------------------------------------------------------------------

void CoSlam::Impl::outputs(FrameResult& r) {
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
    o.reprojection_rms_px = cr.rms_px;
    o.key_frame = key_frame_now[static_cast<std::size_t>(c)] != 0;
  }
  if (!initialized) return;
  const Eigen::Vector2d nan(std::nan(""), std::nan(""));
  for (const auto& [id, views] : views_by_point) {
    const MapPoint* p = map.find(id);
    if (p == nullptr || p->point_class != PointClass::kDynamic || p->dynamic_stamp_frame != frame)
      continue;
    if (p->dynamic_frames < opt.min_dynamic_frames_to_report) continue;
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
