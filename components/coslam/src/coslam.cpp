// The CoSLAM frame loop (coslam.hpp): construction, input checks, and per frame set the order
// of the stages, each in its module — tracking.cpp (ingest, pose, relocalisation),
// classification.cpp (classification, camera groups), mapping.cpp (new points, registration),
// local_mapping.cpp (key frames, the BA job), moving_region.cpp, scale_correction.cpp (the
// update from scale.cpp's signals, applied to the map and the poses), outputs.cpp.
#include "encircle/coslam/coslam.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <unordered_set>

#include "coslam_impl.hpp"
#include "encircle/core/check.hpp"
#include "tracking.hpp"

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

// ---- construction ---------------------------------------------------------------------------

CoSlam::Impl::Impl(CoSlamOptions o)
    : opt(resolve_options(std::move(o))),
      nc(static_cast<int>(opt.camera_names.size())),
      map(nc, opt.classifier),
      local_mapping(opt.key_frames, opt.synchronous_ba, nc),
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
  region_box.assign(static_cast<std::size_t>(nc), RegionImageBox{});
}

CoSlam::CoSlam(CoSlamOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}

// A bundle adjustment still running is cancelled and waited for (LocalMapping's BaJob).
CoSlam::~CoSlam() = default;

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
  impl_->local_mapping.poll(impl_->cams, impl_->map, dummy, true);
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
    if (cameras[c].present && !cameras[c].grey.empty() && cameras[c].grey.type() != CV_8UC1) {
      throw InvalidArgument("coslam.process_tracked: camera " + I.cams[c].name +
                            " grey image must be CV_8UC1 (or empty: descriptors sent)");
    }
    std::unordered_set<std::uint64_t> live;
    for (const auto& t : cameras[c].tracks) {
      if (!std::isfinite(t.x_px) || !std::isfinite(t.y_px)) {
        throw InvalidArgument("coslam.process_tracked: camera " + I.cams[c].name + " track " +
                              std::to_string(t.id) + " is not finite");
      }
      live.insert(t.id);
    }
    for (const auto& d : cameras[c].descriptors) {
      if (live.find(d.id) == live.end()) {
        throw InvalidArgument("coslam.process_tracked: camera " + I.cams[c].name +
                              " descriptor of track " + std::to_string(d.id) +
                              ", which is not among its tracks");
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
  local_mapping.poll(cams, map, r, false);
  local_mapping.begin_frame();
  for (int c = 0; c < nc; ++c)
    ingest_tracks(cams[static_cast<std::size_t>(c)], c, inputs[static_cast<std::size_t>(c)], map);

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
    CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    if (cr.usable()) {
      update_pose(cr, c, map, region, opt.pose, opt.pnp, opt.pixel_sigma_px);
      if (cr.usable()) check_parallax(cr, c, frame, map, region, opt.pose);
    }
    if (!cr.usable()) {
      cr.parallax_history.clear();  // a pose to compare with again once it tracks
      cr.parallax_share = cr.parallax_translation_m = cr.parallax_moved_m =
          std::numeric_limits<double>::quiet_NaN();
      cr.translation_suspect = false;
    }
  });
  for (int c = 0; c < nc; ++c) {
    CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    if (cr.present && cr.state == CameraState::kLost) {
      relocalize(cr, c, map, frame, opt.relocalization, opt.mapping.max_hamming,
                 opt.relocalize_min_inliers, opt.pnp);
    }
    // Track samples for single-camera triangulation, at the pose just estimated.
    if (cr.usable()) add_track_samples(cr, frame, opt.mapping);
  }
  r.times.pose_ms = ms_since(t0);

  t0 = Clock::now();
  classify(r);
  group_cameras();
  update_moving_region(stamp);
  // Dynamic points reported once their motion agrees with the moving object's (issue 15).
  r.dynamic_motion =
      check_dynamic_motion(map, views_by_point, frame, stamp, region, opt.dynamic_motion);
  r.times.classification_ms = ms_since(t0);

  t0 = Clock::now();
  if (frame % static_cast<std::uint64_t>(opt.mapping.inter_camera_interval_frames) == 0)
    map_inter_camera(r);
  if (opt.mapping.register_points) register_points(r);
  map_intra_camera(r);
  if (opt.unify.enabled && frame % static_cast<std::uint64_t>(opt.unify.interval_frames) == 0)
    unify_duplicates(r);
  forget_old_points();
  r.times.mapping_ms = ms_since(t0);

  t0 = Clock::now();
  local_mapping.update(frame, cams, map, r);
  r.times.key_frame_ms = ms_since(t0);

  t0 = Clock::now();
  correct_scale(r);
  r.times.scale_ms = ms_since(t0);

  outputs(r);
  r.times.total_ms = tracking_ms + ms_since(t_start);
  ++frame;
  return r;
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
      if (!cr.has_descriptor(id)) continue;  // matched by descriptor: none yet (track-set path)
      InitFeature f;
      f.track_id = id;
      f.uv_px = cr.tracks[id].uv_px;
      f.descriptor = cr.descriptor(id, frame);
      cam.features.push_back(f);
    }
    // Markers detected on the image, or (track-set path) by the front-end that sent the set.
    const std::vector<MarkerObservation> seen =
        !cr.grey.empty() ? detect_markers(cr.grey, opt.marker_detector)
                         : cr.markers.value_or(std::vector<MarkerObservation>{});
    for (MarkerObservation m : seen) {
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
  collect_views(cams, map, views_by_point);
  group_cameras();
  local_mapping.update(frame, cams, map, r);
  return true;
}

// ---- classification ---------------------------------------------------------------------------

void CoSlam::Impl::classify(FrameResult& r) {
  collect_views(cams, map, views_by_point);
  const MovingObjectOptions& mob = opt.moving_object;
  std::function<bool(const Eigen::Vector3d&)> on_object;
  if (mob.enabled && mob.keep_still_points_dynamic && region.valid()) {
    on_object = [&](const Eigen::Vector3d& p) { return region.contains(p); };
  }
  r.counts = map.classify(views_by_point, frame, on_object);
  refine_and_sample_points(map, views_by_point, frame, opt.mapping, opt.pixel_sigma_px, gate_view);
}

void CoSlam::Impl::group_cameras() {
  const std::vector<int> groups =
      camera_groups(views_by_point, map, cams, opt.mapping.min_shared_points);
  for (int c = 0; c < nc; ++c)
    cams[static_cast<std::size_t>(c)].group = groups[static_cast<std::size_t>(c)];
}

void CoSlam::Impl::unify_duplicates(FrameResult& r) {
  std::vector<UnifyCamera> uc(static_cast<std::size_t>(nc));
  for (int c = 0; c < nc; ++c) {
    const CameraRuntime& cr = cams[static_cast<std::size_t>(c)];
    uc[static_cast<std::size_t>(c)] = UnifyCamera{usable(c), cr.T_cw, &cr.ideal};
  }
  const UnifyStats st = unify_points(map, uc, views_by_point, frame, opt.unify,
                                     static_cast<std::size_t>(opt.mapping.max_point_samples));
  // The key frames' observations of a merged point are the kept point's (the next BA sees both
  // histories as one point).
  for (const auto& [kept, dropped] : st.merges) local_mapping.rename_point(dropped, kept);
  r.merged_points = st.merged;
  for (const std::uint64_t u : st.unseen_frames)
    r.merged_revisits += u > static_cast<std::uint64_t>(opt.mapping.active_window_frames) ? 1 : 0;
}

void CoSlam::Impl::forget_old_points() {
  // Points unseen for forget_after_frames are dropped, checked every forget_interval_frames.
  if (frame % static_cast<std::uint64_t>(opt.mapping.forget_interval_frames) != 0) return;
  std::vector<std::uint64_t> old;
  for (const auto& [id, p] : map.points()) {
    if (p.last_seen_frame + static_cast<std::uint64_t>(opt.mapping.forget_after_frames) < frame)
      old.push_back(id);
  }
  for (std::uint64_t id : old) map.erase(id);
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

}  // namespace encircle::coslam
