// stereo_camera component: the real stereo rig (issue 11, seed 001 §7-9) on topics — two camera
// sources (V4L2 devices, video files or image folders: components/camera's) paired by capture
// stamp, rectified with the stereo calibration (encircle calibrate stereo: left.yaml, right.yaml,
// stereo.yaml), JPEG-encoded, one stamp per pair:
//   writes rt/<rig>/left/image/compressed   sensor_msgs/CompressedImage (sensor_stream), rectified
//   writes rt/<rig>/right/image/compressed  sensor_msgs/CompressedImage (sensor_stream), rectified
//   writes rt/<rig>/left/camera_info        sensor_msgs/CameraInfo (latched): the rectified model
//   writes rt/<rig>/right/camera_info       sensor_msgs/CameraInfo (latched): P[3] = −f·b
// The topics stereo_target reads by default, and those of the simulated rig: swapping the
// simulation for the real rig is a manifest change. With rectify: false the inputs are already
// rectified and pass through.
//
// Errors: a bad calibration or a source that cannot be opened at start (fail_if_unavailable)
// throw from on_configure (the component goes to ERROR with the message). A side lost while
// running is re-opened every reconnect_period_s; meanwhile the component is DEGRADED ("left
// camera lost (re-opening)") and publishes nothing. Frames that find no partner within
// stamp_tolerance_s are dropped and counted (unpaired_left / unpaired_right).
#include <filesystem>
#include <memory>
#include <optional>

#include "encircle/camera/camera.hpp"
#include "encircle/camera/source_params.hpp"
#include "encircle/dds/camera_info.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/geometry/camera_info_yaml.hpp"
#include "encircle/runtime/registry.hpp"
#include "encircle/stereo_camera/stereo_camera.hpp"

namespace encircle::stereo_camera {
namespace {

/// The two cameras as the rig asks for them: 640x480 (the robot camera's request), the left one
/// device 0 and the right one device 1.
StereoCameraOptions rig_defaults() {
  StereoCameraOptions o;
  for (camera::CameraOptions* c : {&o.left, &o.right}) {
    c->source.width_px = 640;
    c->source.height_px = 480;
  }
  o.left.source.device = "0";
  o.right.source.device = "1";
  return o;
}

/// The stereo core's options, bound straight from the manifest (each side's source and the
/// capture settings both sides share: camera::declare_*), plus what only the binding needs.
struct Params {
  std::string rig = "rig1";
  StereoCameraOptions core = rig_defaults();
  std::string calibration_dir;  // left.yaml, right.yaml [, stereo.yaml]
  std::string left_calibration;
  std::string right_calibration;
  std::string stereo_calibration;
  bool end_run_at_end = false;
  std::string left_image;  // topic overrides ("" = the defaults above)
  std::string right_image;
  std::string left_info;
  std::string right_info;

  std::string topic(const std::string& set, const std::string& side, const char* leaf) const {
    return set.empty() ? "rt/" + rig + "/" + side + "/" + leaf : set;
  }

  // The calibration files: explicit ones, else calibration_dir's (stereo.yaml only if present).
  std::string file(const std::string& set, const char* name, bool optional) const {
    if (!set.empty() || calibration_dir.empty()) return set;
    const std::string p = (std::filesystem::path(calibration_dir) / name).string();
    std::error_code ec;
    if (optional && !std::filesystem::exists(p, ec)) return {};
    return p;
  }

  bool any_device() const {
    return core.left.source.kind == camera::SourceKind::kDevice ||
           core.right.source.kind == camera::SourceKind::kDevice;
  }

  /// The manifest is rejected before anything runs; the calibration files are read in
  /// on_configure (they live on the robot, which may not be the host validating the manifest).
  void validate() const {
    OptionChecker c("stereo_camera");
    c.require(!rig.empty(), "rig", "needs the rig name (topics rt/<rig>/left/...)");
    c.require(!calibration_dir.empty() || (!left_calibration.empty() && !right_calibration.empty()),
              "calibration_dir",
              "needs the stereo calibration: calibration_dir (left.yaml, right.yaml, stereo.yaml "
              "of encircle calibrate stereo) or left_calibration and right_calibration");
    c.require(any_device() || core.left.source.fps > 0, "fps",
              "an image folder needs a playback rate > 0");
    const auto& l = core.left.source;
    const auto& r = core.right.source;
    c.require(
        !(l.kind == camera::SourceKind::kDevice && r.kind == camera::SourceKind::kDevice &&
          !l.device.empty() && camera::device_path(l.device) == camera::device_path(r.device)),
        "right_device", "must not be the left camera's device");
    c.nested([&] { core.validate(); });
    c.throw_if_any();
  }
};

class StereoCameraComponent : public runtime::Component {
 public:
  using Options = Params;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc(
        "stereo_camera (issue 11, seed 001 §7): two cameras (V4L2 devices, video files or image "
        "folders) paired by capture stamp, rectified with the stereo calibration -> the rectified "
        "pair's JPEG CompressedImages (one stamp per pair) and CameraInfos, the topics "
        "stereo_target reads");
    d.param("rig", &Options::rig, "", "rig name: topics rt/<rig>/left/..., rt/<rig>/right/...");
    // Each side's source and the capture settings both share: camera::declare_*
    // (source_params.hpp), the camera component's own declarations.
    camera::declare_source_location<Options>(
        d, "left_", "left ", [](Options& o) -> camera::CameraOptions& { return o.core.left; });
    camera::declare_source_location<Options>(
        d, "right_", "right ", [](Options& o) -> camera::CameraOptions& { return o.core.right; });
    camera::declare_capture<Options>(d, [](Options& o) {
      return std::vector<camera::CameraOptions*>{&o.core.left, &o.core.right};
    });
    d.param("jpeg_quality", &Options::core, &StereoCameraOptions::jpeg_quality, "1",
            "JPEG quality of the published images");
    d.param("calibration_dir", &Options::calibration_dir, "",
            "folder of encircle calibrate stereo: left.yaml, right.yaml (ROS camera_info YAML) and "
            "stereo.yaml (R, T; used when present)");
    d.param("left_calibration", &Options::left_calibration, "",
            "left camera_info YAML (overrides calibration_dir's left.yaml)");
    d.param("right_calibration", &Options::right_calibration, "",
            "right camera_info YAML (overrides calibration_dir's right.yaml)");
    d.param("stereo_calibration", &Options::stereo_calibration, "",
            "stereo.yaml with R, T (overrides calibration_dir's)");
    d.param("rectify", &Options::core, &StereoCameraOptions::rectify, "",
            "rectify with the calibration's maps (false: the inputs are already rectified)");
    d.param("stamp_tolerance_s", &Options::core, &StereoCameraOptions::stamp_tolerance_s, "s",
            "left and right frames further apart than this do not pair (dropped and counted)");
    d.param("end_run_at_end", &Options::end_run_at_end, "",
            "video/folder without loop: request the end of the run when a side ends");
    d.param("left_image", &Options::left_image, "",
            "left image topic (empty = rt/<rig>/left/image/compressed)");
    d.param("right_image", &Options::right_image, "",
            "right image topic (empty = rt/<rig>/right/image/compressed)");
    d.param("left_info", &Options::left_info, "",
            "left camera_info topic (empty = rt/<rig>/left/camera_info)");
    d.param("right_info", &Options::right_info, "",
            "right camera_info topic (empty = rt/<rig>/right/camera_info)");
    d.ports([](const Options& o, runtime::PortSet& p) {
      const std::string what = o.core.rectify ? "rectified" : "already rectified (passed through)";
      p.writes<ros_msg::CompressedImage>(
          "left_image", o.topic(o.left_image, "left", "image/compressed"), "sensor_stream",
          "left " + what + " JPEG frames of " + o.rig + ", the pair's stamp");
      p.writes<ros_msg::CompressedImage>(
          "right_image", o.topic(o.right_image, "right", "image/compressed"), "sensor_stream",
          "right " + what + " JPEG frames of " + o.rig + ", the pair's stamp");
      p.writes<ros_msg::CameraInfo>("left_info", o.topic(o.left_info, "left", "camera_info"),
                                    "latched", "the left rectified camera model");
      p.writes<ros_msg::CameraInfo>("right_info", o.topic(o.right_info, "right", "camera_info"),
                                    "latched", "the right rectified camera model (P[3] = -f b)");
    });
  }

  explicit StereoCameraComponent(runtime::Context& ctx)
      : ctx_(ctx),
        p_(ctx.options<Options>()),
        left_image_(ctx.publisher<ros_msg::CompressedImage>("left_image")),
        right_image_(ctx.publisher<ros_msg::CompressedImage>("right_image")),
        left_info_(ctx.publisher<ros_msg::CameraInfo>("left_info")),
        right_info_(ctx.publisher<ros_msg::CameraInfo>("right_info")) {
    for (const char* c :
         {"pairs",          "unpaired_left",   "unpaired_right",     "superseded",
          "skew_ms",        "rectify_ms",      "left_frames",        "right_frames",
          "left_dropped",   "right_dropped",   "left_rejected",      "right_rejected",
          "left_connected", "right_connected", "left_source_losses", "right_source_losses",
          "left_reopens",   "right_reopens",   "jpeg_bytes",         "latency_ms"}) {
      ctx_.counter(c) = 0;
    }
  }

  void on_configure() override {
    const std::string l = p_.file(p_.left_calibration, "left.yaml", false);
    const std::string r = p_.file(p_.right_calibration, "right.yaml", false);
    const std::string s = p_.file(p_.stereo_calibration, "stereo.yaml", true);
    geometry::StereoPair pair = geometry::load_stereo_pair(l, r, s);  // CalibrationError: files
    const geometry::RectifiedStereo rect = pair.rectified();
    ctx_.log().info(
        "stereo calibration {}, {}{}: {}x{}, rectified f = {:.1f} px, c = ({:.1f}, {:.1f}), "
        "baseline {:.4f} m{}",
        l, r, s.empty() ? "" : ", " + s, rect.width_px, rect.height_px, rect.f_px, rect.cx_px,
        rect.cy_px, rect.baseline_m,
        p_.core.rectify ? ""
                        : " (rectify: false: the inputs are the rectified pair, passed through)");
    const runtime::Clock& clock = ctx_.clock();
    stereo_ =
        std::make_unique<StereoCamera>(p_.core, std::move(pair), [&clock] { return clock.now(); });
    log_events(stereo_->open());  // SourceError / CameraError: the component goes to ERROR
    update_counters();
    if (!timer_added_) {
      const Duration period = stereo_->frame_period();
      const bool devices = p_.any_device();
      Duration poll = std::chrono::milliseconds(10);
      if (period.count() > 0) poll = devices ? period / 4 : period;
      ctx_.every(
          poll, [this] { tick(); }, "capture");
      timer_added_ = true;
    }
  }

  void on_activate() override { publish_camera_info(); }
  void on_deactivate() override {
    if (stereo_) stereo_->close();
  }
  void on_cleanup() override { stereo_.reset(); }
  void on_error(const std::string&) override {
    if (stereo_) stereo_->close();
  }

 private:
  void tick() {
    if (!stereo_ || stereo_->left_state() == camera::CameraState::kClosed) return;
    const Time now = ctx_.clock().now();
    StereoPollResult r = stereo_->poll(now);
    log_events(r.events);
    if (r.degraded.empty()) {
      ctx_.clear_degraded();
    } else {
      ctx_.set_degraded(r.degraded);
    }
    if (r.frame) publish(*r.frame, now);
    update_counters();
    const bool ended =
        r.left_state == camera::CameraState::kEnded || r.right_state == camera::CameraState::kEnded;
    if (ended && !ended_) {
      ended_ = true;
      ctx_.log().info("{}: end of input, {} pairs published", stereo_->describe(),
                      stereo_->stats().pairs);
      if (p_.end_run_at_end) ctx_.request_stop("end of " + stereo_->describe());
    }
  }

  void publish(const StereoFrame& f, Time now) {
    for (int side = 0; side < 2; ++side) {
      dds::Sample<ros_msg::CompressedImage> s;
      dds::fill_header(s->header, f.stamp, p_.rig + (side == 0 ? "/left" : "/right"));
      dds::set_string(s->format, "jpeg");
      dds::borrow_sequence(s->data, side == 0 ? f.left_jpeg : f.right_jpeg);  // outlive the write
      (side == 0 ? left_image_ : right_image_).publish(*s);
    }
    ctx_.counter("jpeg_bytes") = static_cast<double>(f.left_jpeg.size() + f.right_jpeg.size());
    ctx_.counter("latency_ms") = to_seconds(now - f.stamp) * 1e3;
  }

  void publish_camera_info() {
    if (!stereo_) return;
    for (auto side : {geometry::StereoSide::kLeft, geometry::StereoSide::kRight}) {
      const bool l = side == geometry::StereoSide::kLeft;
      dds::Sample<ros_msg::CameraInfo> s;
      dds::fill_header(s->header, ctx_.clock().now(), p_.rig + (l ? "/left" : "/right"));
      dds::to_camera_info(stereo_->published_model(side), *s);
      (l ? left_info_ : right_info_).publish(*s);
    }
  }

  void log_events(const std::vector<camera::CameraEvent>& events) {
    for (const auto& e : events) {
      switch (e.level) {
        case camera::CameraEvent::Level::kDebug:
          ctx_.log().debug("{}", e.message);
          break;
        case camera::CameraEvent::Level::kInfo:
          ctx_.log().info("{}", e.message);
          break;
        case camera::CameraEvent::Level::kWarn:
          ctx_.log().warn("{}", e.message);
          break;
        case camera::CameraEvent::Level::kError:
          ctx_.log().error("{}", e.message);
          break;
      }
    }
  }

  void update_counters() {
    if (!stereo_) return;
    const StereoStats s = stereo_->stats();
    ctx_.counter("pairs") = static_cast<double>(s.pairs);
    ctx_.counter("unpaired_left") = static_cast<double>(s.unpaired_left);
    ctx_.counter("unpaired_right") = static_cast<double>(s.unpaired_right);
    ctx_.counter("superseded") = static_cast<double>(s.superseded);
    ctx_.counter("skew_ms") = s.last_skew_s * 1e3;
    ctx_.counter("rectify_ms") = s.last_rectify_ms;
    for (int side = 0; side < 2; ++side) {
      const std::string k = side == 0 ? "left_" : "right_";
      const camera::CameraStats c = side == 0 ? stereo_->left_stats() : stereo_->right_stats();
      const auto state = side == 0 ? stereo_->left_state() : stereo_->right_state();
      ctx_.counter(k + "frames") = static_cast<double>(c.frames);
      ctx_.counter(k + "dropped") = static_cast<double>(c.dropped());
      ctx_.counter(k + "rejected") = static_cast<double>(c.rejected);
      ctx_.counter(k + "source_losses") = static_cast<double>(c.source_losses);
      ctx_.counter(k + "reopens") = static_cast<double>(c.reopens);
      ctx_.counter(k + "connected") = state == camera::CameraState::kStreaming ? 1.0 : 0.0;
    }
  }

  runtime::Context& ctx_;
  const Options& p_;
  runtime::Publisher<ros_msg::CompressedImage>& left_image_;
  runtime::Publisher<ros_msg::CompressedImage>& right_image_;
  runtime::Publisher<ros_msg::CameraInfo>& left_info_;
  runtime::Publisher<ros_msg::CameraInfo>& right_info_;
  std::unique_ptr<StereoCamera> stereo_;
  bool timer_added_ = false;
  bool ended_ = false;
};

}  // namespace
}  // namespace encircle::stereo_camera

ENCIRCLE_REGISTER_COMPONENT(stereo_camera, encircle::stereo_camera::StereoCameraComponent)
