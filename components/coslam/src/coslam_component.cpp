// coslam component: collaborative visual SLAM on topics (seed 000 §III-A).
//   reads  rt/slam/frame_set             encircle::msg::FrameSet (sensor_stream)
//   reads  rt/<r>/camera/camera_info     sensor_msgs/CameraInfo (latched), per camera
//   writes rt/<r>/pose                   PoseWithCovarianceStamped (state), robot base, world frame
//   writes rt/slam/dynamic_points        encircle::msg::DynamicPoints (state)
//   writes rt/slam/map_points            encircle::msg::MapPoints (state), every map_period_s
//   writes rt/slam/status                encircle::msg::SlamStatus (state)
// With input: track_sets (issue 16, the front-end on the robots) it maps from track sets instead:
//   reads  rt/slam/track_set             encircle::msg::TrackFrameSet (sensor_stream)
// (sync with input: tracks pairs the robots' feature_tracker track sets). No image is decoded:
// descriptors and AR-tag corners come in the sets (feature_tracker/track_set.hpp).
// The back-end is built once every camera's calibration has arrived; frame sets before that are
// counted and skipped. Robot base poses are the camera poses composed with the known mount.
// Bad input is counted and skipped, never fatal: an invalid camera_info is refused (CoSLAM waits
// for a valid one); an image that does not decode or whose size disagrees with its camera_info
// leaves that camera out of the set; a set with no usable image is dropped.

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <set>

#include "encircle/core/check.hpp"
#include "encircle/coslam/coslam.hpp"
#include "encircle/dds/camera_info.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/feature_tracker/track_set.hpp"
#include "encircle/geometry/ar_tag.hpp"
#include "encircle/geometry/camera_mount.hpp"
#include "encircle/geometry/pose.hpp"
#include "encircle/io/image_decode.hpp"
#include "encircle/runtime/registry.hpp"

namespace encircle::coslam {
namespace {

struct Params {
  std::vector<std::string> cameras{"r1", "r2"};
  std::string frame_set = "rt/slam/frame_set";
  std::string input = "frame_sets";  // or "track_sets" (issue 16)
  std::string track_set = "rt/slam/track_set";
  bool track_sets() const { return input == "track_sets"; }
  std::vector<std::vector<double>>
      markers;  // [id, x, y, centre_height, yaw_deg, side]; empty: defaults
  double camera_yaw_offset_deg = 90.0;
  double map_period_s = 1.0;
  /// camera_height_m and scale_signal bind into core.scale (the mount's height is the one the
  /// camera_height scale signal knows).
  CoSlamOptions core;

  /// The back-end's options as the component runs them, but for the calibrations (they arrive
  /// on camera_info): the cameras, the AR tags of `markers`.
  CoSlamOptions settings() const {
    CoSlamOptions o = core;
    o.camera_names = cameras;
    o.init.markers.clear();
    for (const auto& t : geometry::ar_tags_from_rows(markers))
      o.init.markers.push_back({t.id, geometry::ar_tag_corners_in_world(t)});
    return o;
  }

  /// Every rule of the back-end's settings is checked here, at the manifest, not when the last
  /// camera_info arrives: CoSlamOptions::validate_settings() owns them.
  void validate() const {
    OptionChecker c("coslam");
    c.require(cameras.size() >= 2, "cameras", "CoSLAM needs at least two cameras");
    c.require(input == "frame_sets" || input == "track_sets", "input",
              "must be frame_sets or track_sets");
    c.gt("map_period_s", map_period_s, 0.0);
    CoSlamOptions o;
    try {
      o = settings();
    } catch (const std::invalid_argument& e) {
      c.throw_if_any();
      throw InvalidArgument(std::string("coslam.markers: ") + e.what());
    }
    c.nested([&] { o.validate_settings(); });
    c.throw_if_any();
  }
  geometry::CameraMount mount() const {
    geometry::CameraMount m;
    m.height_m = core.scale.camera_height_m;
    m.yaw_offset_rad = deg_to_rad(camera_yaw_offset_deg);
    return m;
  }
};

using O = CoSlamOptions;

class CoSlamComponent : public runtime::Component {
 public:
  using Options = Params;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc(
        "collaborative visual SLAM (seed 000 §III-A): every robot's pose and the moving target's "
        "dynamic "
        "points from synchronized frame sets; world frame and scale from AR tags");
    d.param("cameras", &Params::cameras, "", "camera (robot) names, in frame-set order");
    d.param("frame_set", &Params::frame_set, "", "frame set topic");
    d.param("input", &Params::input, "",
            "frame_sets: images, tracked here; track_sets: tracks from feature_tracker on the "
            "robots (distributed front-end)")
        .choices({"frame_sets", "track_sets"});
    d.param("track_set", &Params::track_set, "", "track set topic (input: track_sets)");
    d.param("markers", &Params::markers, "1, m, m, m, deg, m",
            "AR tags [id, x, y, centre height, facing yaw, side] with known world coordinates "
            "(default: the lab's four)");
    d.param_at<double>(
        "camera_height_m", [](Params& p) -> double& { return p.core.scale.camera_height_m; }, "m",
        "optical centre above the floor (mount)");
    d.param("camera_yaw_offset_deg", &Params::camera_yaw_offset_deg, "deg",
            "optical axis relative to the heading");
    d.param("map_period_s", &Params::map_period_s, "s", "static map publication period");
    d.choice<ScaleSignal>("scale_signal",
                          [](Params& p) -> ScaleSignal& { return p.core.scale.signal; },
                          "scale-drift correction signal",
                          {{"none", ScaleSignal::kNone},
                           {"camera_height", ScaleSignal::kCameraHeight},
                           {"target_height", ScaleSignal::kTargetHeight}});
    // Ranges: CoSlamOptions::validate_settings() (and the nested structs'), not here.
    d.param("pixel_sigma_px", &Params::core, &O::pixel_sigma_px, "px",
            "feature position noise σ (all χ² gates)");
    d.param("synchronous_ba", &Params::core, &O::synchronous_ba, "",
            "bundle adjustment inline (deterministic)");
    d.param("num_threads", &Params::core, &O::num_threads, "1", "cameras tracked in parallel");
    d.param_at<int>(
        "max_features", [](Params& p) -> int& { return p.core.tracker.max_features; }, "1",
        "tracks per camera");
    d.param_at<int>(
        "recheck_interval_frames",
        [](Params& p) -> int& { return p.core.tracker.recheck_interval_frames; }, "frames",
        "BRIEF re-check period (seed 000 §III-A.2: 10)");
    d.param_at<bool>(
        "bundle_adjust", [](Params& p) -> bool& { return p.core.key_frames.bundle_adjust; }, "",
        "windowed bundle adjustment");
    d.param_at<bool>(
        "motion_check", [](Params& p) -> bool& { return p.core.dynamic_motion.enabled; }, "",
        "report a dynamic point only when its motion agrees with the moving object's (issue 15)");
    d.param_at<bool>(
        "unify", [](Params& p) -> bool& { return p.core.unify.enabled; }, "",
        "merge duplicate static map points (the original's checkUnify; issue 15)");
    d.param_at<bool>(
        "unify_refit", [](Params& p) -> bool& { return p.core.unify.refit; }, "",
        "a merged point takes the joint re-triangulation of both histories (false: keeps the older "
        "point's position)");
    d.ports([](const Options& o, runtime::PortSet& p) {
      if (o.track_sets()) {
        p.reads<msg::TrackFrameSet>("track_set", o.track_set, "sensor_stream",
                                    "synchronised track sets");
      } else {
        p.reads<msg::FrameSet>("frame_set", o.frame_set, "sensor_stream", "synchronised images");
      }
      for (const auto& c : o.cameras) {
        p.reads<ros_msg::CameraInfo>("camera_info_" + c, "rt/" + c + "/camera/camera_info",
                                     "latched", "calibration of " + c);
        p.writes<ros_msg::PoseWithCovarianceStamped>("pose_" + c, "rt/" + c + "/pose", "state",
                                                     "base pose of " + c + " (world)");
      }
      p.writes<msg::DynamicPoints>("dynamic_points", "rt/slam/dynamic_points", "state");
      p.writes<msg::MapPoints>("map_points", "rt/slam/map_points", "state");
      p.writes<msg::SlamStatus>("status", "rt/slam/status", "state");
    });
  }

  explicit CoSlamComponent(runtime::Context& ctx)
      : ctx_(ctx),
        p_(ctx.options<Options>()),
        points_pub_(ctx.publisher<msg::DynamicPoints>("dynamic_points")),
        map_pub_(ctx.publisher<msg::MapPoints>("map_points")),
        status_pub_(ctx.publisher<msg::SlamStatus>("status")) {
    // T_base_camera from the mount (the camera's pose for a robot at the origin).
    T_camera_base_ = geometry::camera_pose_in_base(p_.mount()).inverse();
    for (std::size_t i = 0; i < p_.cameras.size(); ++i) {
      const std::string c = p_.cameras[i];
      pose_pubs_.push_back(&ctx.publisher<ros_msg::PoseWithCovarianceStamped>("pose_" + c));
      ctx.subscribe<ros_msg::CameraInfo>(
          "camera_info_" + c,
          [this, i](const ros_msg::CameraInfo& m, const runtime::SampleMeta&) { on_info(i, m); });
    }
    if (p_.track_sets()) {
      ctx.subscribe<msg::TrackFrameSet>(
          "track_set",
          [this](const msg::TrackFrameSet& m, const runtime::SampleMeta&) { on_track_set(m); });
    } else {
      ctx.subscribe<msg::FrameSet>(
          "frame_set", [this](const msg::FrameSet& m, const runtime::SampleMeta&) { on_set(m); });
    }
    ctx.every(
        seconds_to_duration(p_.map_period_s), [this] { publish_map(); }, "map");
  }

  void on_deactivate() override {
    if (slam_) slam_->finish_bundle_adjustment();
  }

 private:
  void on_info(std::size_t i, const ros_msg::CameraInfo& m) {
    // A bad calibration is refused (CoSLAM waits for a good one), never fatal: the camera
    // component may republish a corrected one.
    const std::string& name = p_.cameras[i];
    geometry::CameraModel cal;
    try {
      cal = dds::camera_model_from(m, "coslam: camera_info[" + name + "]");
    } catch (const InvalidArgument& e) {
      ++ctx_.counter("bad_camera_info");
      ctx_.log().error("{} (refused; waiting for a valid one)", e.what());
      return;
    }
    if (slam_) {
      if (calibrations_.at(i) != cal) {
        ++ctx_.counter("calibration_changes_ignored");
        ctx_.log().warn(
            "coslam: camera_info of {} changed after CoSLAM started; the first one stays in use",
            name);
      }
      return;
    }
    calibrations_[i] = cal;
    if (calibrations_.size() == p_.cameras.size()) build();
  }

  void build() {
    CoSlamOptions o = p_.settings();
    o.calibrations.clear();
    for (std::size_t i = 0; i < p_.cameras.size(); ++i)
      o.calibrations.push_back(calibrations_.at(i));
    slam_ = std::make_unique<CoSlam>(o);
    ctx_.log().info("calibrations of {} cameras received: CoSLAM ready", p_.cameras.size());
  }

  void on_set(const msg::FrameSet& m) {
    if (!slam_) {
      ++ctx_.counter("sets_before_calibration");
      return;
    }
    FrameSetInput in;
    in.stamp = dds::from_msg_time(m.header.stamp);
    in.cameras.resize(p_.cameras.size());
    for (const auto& f : dds::as_span(m.frames)) {
      for (std::size_t i = 0; i < p_.cameras.size(); ++i) {
        if (dds::view(f.camera) != p_.cameras[i]) continue;
        const auto data = dds::as_span(f.data);
        in.cameras[i].stamp = dds::from_msg_time(f.header.stamp);
        // The size the image declares is checked against the calibration before decoding, so an
        // image claiming a huge size is never allocated (issue 14); then it is decoded.
        const geometry::CameraModel& K = calibrations_.at(i);
        io::DecodedImage d = io::decode_compressed_image(
            data, io::ImageExpectation{K.width_px, K.height_px, 0}, io::ImageColour::grey);
        if (d.refusal == io::ImageRefusal::size_mismatch) {
          // The camera is missing from this set rather than CoSLAM failing on it.
          ++ctx_.counter("image_size_mismatches");
          warn_once(i, "size",
                    "an image of " + p_.cameras[i] + ": " + d.why + ": camera skipped in that set");
        } else if (!d.ok()) {
          ++ctx_.counter("undecodable_images");
          warn_once(i, "undecodable",
                    "an image of " + p_.cameras[i] + " does not decode (" + d.why +
                        "): camera skipped in that set");
        }
        in.cameras[i].image = std::move(d.image);
      }
    }
    if (std::none_of(in.cameras.begin(), in.cameras.end(),
                     [](const CameraFrameInput& c) { return !c.image.empty(); })) {
      ++ctx_.counter("sets_without_images");
      return;
    }
    publish(slam_->process(in));
  }

  // A track set per camera: decoded and checked (a set that does not decode, or whose image size
  // disagrees with the camera_info, leaves that camera out of the set), then the back-end.
  void on_track_set(const msg::TrackFrameSet& m) {
    if (!slam_) {
      ++ctx_.counter("sets_before_calibration");
      return;
    }
    std::vector<TrackedCameraInput> in(p_.cameras.size());
    bool any = false;
    for (const auto& ts : dds::as_span(m.sets)) {
      for (std::size_t i = 0; i < p_.cameras.size(); ++i) {
        if (dds::view(ts.camera) != p_.cameras[i]) continue;
        feature_tracker::TrackSetData d;
        try {
          d = feature_tracker::from_msg(ts, "coslam: track set of " + p_.cameras[i]);
        } catch (const InvalidArgument& e) {
          ++ctx_.counter("bad_track_sets");
          warn_once(i, "bad_track_set", std::string(e.what()) + ": camera skipped in that set");
          continue;
        }
        const geometry::CameraModel& K = calibrations_.at(i);
        if (static_cast<int>(d.width) != K.width_px || static_cast<int>(d.height) != K.height_px) {
          ++ctx_.counter("image_size_mismatches");
          warn_once(i, "size",
                    "a track set of " + p_.cameras[i] + " is for a " + std::to_string(d.width) +
                        "x" + std::to_string(d.height) + " image, its camera_info says " +
                        std::to_string(K.width_px) + "x" + std::to_string(K.height_px) +
                        ": camera skipped in that set");
          continue;
        }
        TrackedCameraInput& c = in[i];
        c.present = true;
        c.stamp = d.stamp;
        c.tracks = std::move(d.tracks);
        c.descriptors = std::move(d.descriptors);
        if (d.markers_detected) {
          std::vector<MarkerObservation> obs;
          for (const auto& mk : d.markers) {
            MarkerObservation o;
            o.id = mk.id;
            for (std::size_t k = 0; k < 4; ++k)
              o.corners_px[k] = Eigen::Vector2d(mk.corners[2 * k], mk.corners[2 * k + 1]);
            obs.push_back(o);
          }
          c.markers = std::move(obs);
        }
        any = true;
      }
    }
    if (!any) {
      ++ctx_.counter("sets_without_tracks");
      return;
    }
    publish(slam_->process_tracked(dds::from_msg_time(m.header.stamp), in));
  }

  void publish(const FrameResult& r) {
    ++ctx_.counter("sets");
    if (r.initialized_now)
      ctx_.log().info("initialised: world frame and scale from the AR tags (scale {:.4f})",
                      r.scale);
    if (!r.initialized && !r.init_failure.empty()) {
      ++ctx_.counter("init_attempts");
      if (r.init_failure != last_init_failure_)
        ctx_.log().info("not initialised yet: {}", r.init_failure);
      last_init_failure_ = r.init_failure;
    }
    if (r.initialized) publish_poses(r);
    publish_points(r);
    publish_status(r);
  }

  // Logs a kind of input problem once per camera (the counters keep the totals).
  void warn_once(std::size_t camera, const std::string& kind, const std::string& text) {
    if (warned_.insert(kind + "/" + std::to_string(camera)).second)
      ctx_.log().warn("coslam: {}", text);
  }

  void publish_poses(const FrameResult& r) {
    for (std::size_t i = 0; i < r.cameras.size(); ++i) {
      const CameraOutput& c = r.cameras[i];
      if (c.state != CameraState::kTracking || !c.has_frame) continue;
      const Eigen::Isometry3d T_world_base = c.T_world_camera * T_camera_base_;
      const Eigen::Vector3d x_axis = T_world_base.linear().col(0);
      dds::Sample<ros_msg::PoseWithCovarianceStamped> s;
      dds::fill_header(s->header, c.stamp, "world");
      s->pose.pose =
          dds::planar_pose(T_world_base.translation().x(), T_world_base.translation().y(),
                           std::atan2(x_axis.y(), x_axis.x()));
      // The camera pose covariance (position m, rotation rad) stands for the base's: the mount is
      // rigid; the lever arm of the camera height adds |t|·δθ, small at these rotation σ.
      for (int a = 0; a < 6; ++a) {
        for (int b = 0; b < 6; ++b) s->pose.covariance[6 * a + b] = c.covariance(a, b);
      }
      pose_pubs_[i]->publish(*s);
    }
  }

  void publish_points(const FrameResult& r) {
    dds::Sample<msg::DynamicPoints> s;
    dds::fill_header(s->header, r.stamp, points_pub_.next_seq(), "world");
    auto* pts =
        dds::resize_sequence(s->points, static_cast<std::uint32_t>(r.dynamic_points.size()));
    for (std::size_t i = 0; i < r.dynamic_points.size(); ++i)
      fill_point(pts[i], r.dynamic_points[i]);
    points_pub_.publish(*s);
    ctx_.counter("dynamic_points") = static_cast<double>(r.dynamic_points.size());
  }

  static void fill_point(msg::MapPoint& out, const PointOutput& p) {
    out.id = p.id;
    out.position = dds::to_point(p.p_world);
    const auto& C = p.covariance_m2;
    const float cov[6] = {static_cast<float>(C(0, 0)), static_cast<float>(C(0, 1)),
                          static_cast<float>(C(0, 2)), static_cast<float>(C(1, 1)),
                          static_cast<float>(C(1, 2)), static_cast<float>(C(2, 2))};
    for (int k = 0; k < 6; ++k) out.covariance[k] = cov[k];
    out.point_class = static_cast<std::uint8_t>(p.point_class);
    out.num_views = static_cast<std::uint16_t>(p.num_views);
  }

  void publish_map() {
    if (!slam_ || !slam_->initialized()) return;
    const auto points = slam_->map_points(PointClass::kStatic);
    dds::Sample<msg::MapPoints> s;
    dds::fill_header(s->header, ctx_.clock().now(), map_pub_.next_seq(), "world");
    auto* pts = dds::resize_sequence(s->points, static_cast<std::uint32_t>(points.size()));
    for (std::size_t i = 0; i < points.size(); ++i) fill_point(pts[i], points[i]);
    map_pub_.publish(*s);
  }

  void publish_status(const FrameResult& r) {
    dds::Sample<msg::SlamStatus> s;
    dds::fill_header(s->header, r.stamp, status_pub_.next_seq(), "world");
    s->initialized = r.initialized ? 1 : 0;
    s->scale = r.scale;
    s->num_static = static_cast<std::uint32_t>(r.counts.num_static);
    s->num_dynamic = static_cast<std::uint32_t>(r.counts.num_dynamic);
    s->num_false = static_cast<std::uint32_t>(r.counts.num_false);
    s->num_uncertain = static_cast<std::uint32_t>(r.counts.num_uncertain);
    s->processing_ms = r.times.total_ms;
    auto* cams = dds::resize_sequence(s->cameras, static_cast<std::uint32_t>(r.cameras.size()));
    for (std::size_t i = 0; i < r.cameras.size(); ++i) {
      dds::set_string(cams[i].camera, r.cameras[i].name);
      cams[i].state = static_cast<std::uint8_t>(r.cameras[i].state);
      cams[i].group = static_cast<std::uint32_t>(std::max(0, r.cameras[i].group));
      cams[i].num_features = static_cast<std::uint32_t>(r.cameras[i].num_features);
      cams[i].num_registered = static_cast<std::uint32_t>(r.cameras[i].num_registered);
      cams[i].reprojection_rms_px = r.cameras[i].reprojection_rms_px;
    }
    status_pub_.publish(*s);
    ctx_.counter("processing_ms") = r.times.total_ms;
    ctx_.counter("static_points") = r.counts.num_static;
    ctx_.counter("merged_points") += r.merged_points;
    ctx_.counter("merged_revisits") += r.merged_revisits;
    ctx_.counter("initialized") = r.initialized ? 1 : 0;
  }

  runtime::Context& ctx_;
  const Options& p_;
  Eigen::Isometry3d T_camera_base_;
  std::map<std::size_t, geometry::CameraModel> calibrations_;
  std::unique_ptr<CoSlam> slam_;
  std::vector<runtime::Publisher<ros_msg::PoseWithCovarianceStamped>*> pose_pubs_;
  runtime::Publisher<msg::DynamicPoints>& points_pub_;
  runtime::Publisher<msg::MapPoints>& map_pub_;
  runtime::Publisher<msg::SlamStatus>& status_pub_;
  std::string last_init_failure_;
  std::set<std::string> warned_;
};

}  // namespace
}  // namespace encircle::coslam

ENCIRCLE_REGISTER_COMPONENT(coslam, encircle::coslam::CoSlamComponent)
