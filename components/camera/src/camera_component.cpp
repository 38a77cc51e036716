// camera component: binds the camera core (camera.hpp) and its calibration file (geometry::
// load_calibration, a ROS camera_info YAML) to topics, one per robot.
//   writes rt/<robot>/camera/image/compressed  sensor_msgs/CompressedImage (sensor_stream)
//   writes rt/<robot>/camera/camera_info       sensor_msgs/CameraInfo      (latched; only with a
//   calibration file)
// The same topics and types as the simulated camera: swapping simulation for hardware is a
// manifest change. Seed 000 §III-A.1: frames carry their capture stamps (NTP-synchronised hosts;
// clock_offset_s corrects a known offset) so that the base station pairs them by time.
//
// Errors: a bad calibration, a source that cannot be opened at start (fail_if_unavailable) or a
// frame size that differs from the calibration throw from on_configure: the framework reports
// the component in ERROR with the message. A source lost while running (unplugged device,
// deleted folder) is logged, counted (source_losses, connected = 0) and re-opened every
// reconnect_period_s; the component stays ACTIVE and resumes when the source comes back.
#include <memory>
#include <optional>
#include <span>

#include "encircle/camera/camera.hpp"
#include "encircle/camera/source_params.hpp"
#include "encircle/dds/camera_info.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/geometry/camera_info_yaml.hpp"
#include "encircle/runtime/registry.hpp"

namespace encircle::camera {
namespace {

/// The robot's camera asks for 640x480 (the paper's cameras; 3 robots x 30 Hz of JPEG fit WiFi,
/// docs/camera.md); the core's own default is the driver's size (0).
CameraOptions robot_camera_defaults() {
  CameraOptions o;
  o.source.width_px = 640;
  o.source.height_px = 480;
  return o;
}

/// The camera core's options, bound straight from the manifest, plus what only the binding
/// needs (names, the calibration file read in on_configure, end_run_at_end).
struct CameraParams {
  std::string robot = "r1";
  CameraOptions camera = robot_camera_defaults();
  std::string calibration_file;
  std::string frame_id;  // "" = <robot>/camera
  bool end_run_at_end = false;
  std::string image_topic;        // "" = rt/<robot>/camera/image/compressed
  std::string camera_info_topic;  // "" = rt/<robot>/camera/camera_info

  std::string image_topic_or_default() const {
    return image_topic.empty() ? "rt/" + robot + "/camera/image/compressed" : image_topic;
  }
  std::string camera_info_topic_or_default() const {
    return camera_info_topic.empty() ? "rt/" + robot + "/camera/camera_info" : camera_info_topic;
  }
  std::string frame_id_or_default() const {
    return frame_id.empty() ? robot + "/camera" : frame_id;
  }

  /// Checks this struct, then the core's option rules (the ranges live there), so a manifest is
  /// rejected before anything runs. The calibration file is read in on_configure (it lives on
  /// the robot, which may not be the host validating the manifest).
  void validate() const {
    OptionChecker c("camera");
    c.require(!robot.empty(), "robot", "needs the robot name (topics rt/<robot>/camera/...)");
    c.nested([&] { camera.validate(); });
    c.throw_if_any();
  }
};

class CameraComponent : public runtime::Component {
 public:
  using Options = CameraParams;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc(
        "camera (seed 000 §III-A.1): V4L2 device, video file or image folder -> JPEG "
        "CompressedImage with "
        "capture stamps, and the calibration as a latched CameraInfo");
    d.param("robot", &Options::robot, "", "robot name: topics rt/<robot>/camera/...");
    // The source and capture parameters are camera::declare_* (source_params.hpp), shared with
    // stereo_camera.
    camera::declare_source_location<Options>(d, "", "",
                                             [](Options& o) -> CameraOptions& { return o.camera; });
    camera::declare_capture<Options>(
        d, [](Options& o) { return std::vector<CameraOptions*>{&o.camera}; });
    d.param("jpeg_quality", &Options::camera, &CameraOptions::jpeg_quality, "1",
            "JPEG quality of the published images");
    d.param("calibration_file", &Options::calibration_file, "",
            "ROS camera_info YAML (camera_calibration layout); empty = no camera_info topic");
    d.param("frame_id", &Options::frame_id, "", "header.frame_id (empty = <robot>/camera)");
    d.param("end_run_at_end", &Options::end_run_at_end, "",
            "video/folder without loop: request the end of the run");
    d.param("image_topic", &Options::image_topic, "",
            "image topic (empty = rt/<robot>/camera/image/compressed)");
    d.param("camera_info_topic", &Options::camera_info_topic, "",
            "camera info topic (empty = rt/<robot>/camera/camera_info)");
    d.ports([](const Options& o, runtime::PortSet& p) {
      p.writes<ros_msg::CompressedImage>("image", o.image_topic_or_default(), "sensor_stream",
                                         "JPEG frames of " + o.robot + ", stamped at capture");
      if (!o.calibration_file.empty()) {
        p.writes<ros_msg::CameraInfo>("camera_info", o.camera_info_topic_or_default(), "latched",
                                      "calibration of " + o.robot + "'s camera");
      }
    });
  }

  explicit CameraComponent(runtime::Context& ctx)
      : ctx_(ctx),
        p_(ctx.options<Options>()),
        frame_id_(p_.frame_id_or_default()),
        image_pub_(ctx.publisher<ros_msg::CompressedImage>("image")) {
    if (!p_.calibration_file.empty())
      info_pub_ = &ctx.publisher<ros_msg::CameraInfo>("camera_info");
    for (const char* c :
         {"frames", "dropped", "dropped_late", "dropped_gap", "dropped_while_lost", "grab_failures",
          "rejected", "decimated", "source_losses", "open_failures", "reopens", "loops",
          "connected", "jpeg_bytes", "latency_ms"}) {
      ctx_.counter(c) = 0;
    }
  }

  void on_configure() override {
    CameraOptions o = p_.camera;
    if (!p_.calibration_file.empty()) {
      calibration_ =
          geometry::load_calibration(p_.calibration_file);  // CalibrationError: file, line, key
      o.expected_width_px = calibration_->width_px;
      o.expected_height_px = calibration_->height_px;
      ctx_.log().info("calibration {} ('{}'): {}x{}, fx = {:.1f} px, fy = {:.1f} px, {}",
                      p_.calibration_file, calibration_->camera_name, calibration_->width_px,
                      calibration_->height_px, calibration_->fx_px(), calibration_->fy_px(),
                      geometry::to_string(calibration_->distortion_model));
    }
    const runtime::Clock& clock = ctx_.clock();
    camera_ = std::make_unique<Camera>(o, [&clock] { return clock.now(); });
    log_events(camera_->open());  // SourceError / CameraError: the component goes to ERROR
    update_counters();
    if (!timer_added_) {
      // Files/folders are paced by their schedule (one poll per frame period, aligned with the
      // first frame); a device thread grabs, so poll at a quarter period to add little latency.
      const Duration period = camera_->frame_period();
      Duration poll = std::chrono::milliseconds(10);
      if (period.count() > 0)
        poll = p_.camera.source.kind == SourceKind::kDevice ? period / 4 : period;
      ctx_.every(
          poll, [this] { tick(); }, "capture");
      timer_added_ = true;
    }
  }

  void on_activate() override { publish_camera_info(); }

  void on_deactivate() override {
    if (camera_) camera_->close();
  }

  void on_cleanup() override { camera_.reset(); }

  void on_error(const std::string&) override {
    if (camera_) camera_->close();
  }

 private:
  void tick() {
    if (!camera_ || camera_->state() == CameraState::kClosed) return;
    const Time now = ctx_.clock().now();
    PollResult r = camera_->poll(now);
    log_events(r.events);
    if (r.frame) publish_image(*r.frame, now);
    update_counters();
    if (r.state == CameraState::kEnded && !ended_) {
      ended_ = true;
      ctx_.log().info("{}: end of input, {} frames published", camera_->describe(),
                      camera_->stats().frames);
      if (p_.end_run_at_end) ctx_.request_stop("end of " + camera_->describe());
    }
  }

  void publish_image(const CapturedFrame& f, Time now) {
    dds::Sample<ros_msg::CompressedImage> s;
    dds::fill_header(s->header, f.stamp, frame_id_);
    dds::set_string(s->format, "jpeg");
    dds::borrow_sequence(s->data, f.jpeg);  // f.jpeg outlives the write
    image_pub_.publish(*s);
    ctx_.counter("jpeg_bytes") = static_cast<double>(f.jpeg.size());
    ctx_.counter("latency_ms") = to_seconds(now - f.stamp) * 1e3;
  }

  void publish_camera_info() {
    if (!info_pub_ || !calibration_) return;
    dds::Sample<ros_msg::CameraInfo> s;
    dds::fill_header(s->header, ctx_.clock().now(), frame_id_);
    dds::to_camera_info(*calibration_, *s);
    info_pub_->publish(*s);
  }

  void log_events(const std::vector<CameraEvent>& events) {
    for (const auto& e : events) {
      switch (e.level) {
        case CameraEvent::Level::kDebug:
          ctx_.log().debug("{}", e.message);
          break;
        case CameraEvent::Level::kInfo:
          ctx_.log().info("{}", e.message);
          break;
        case CameraEvent::Level::kWarn:
          ctx_.log().warn("{}", e.message);
          break;
        case CameraEvent::Level::kError:
          ctx_.log().error("{}", e.message);
          break;
      }
    }
  }

  void update_counters() {
    if (!camera_) return;
    const CameraStats s = camera_->stats();
    ctx_.counter("frames") = static_cast<double>(s.frames);
    ctx_.counter("dropped") = static_cast<double>(s.dropped());
    ctx_.counter("dropped_late") = static_cast<double>(s.dropped_late);
    ctx_.counter("dropped_gap") = static_cast<double>(s.dropped_gap);
    ctx_.counter("dropped_while_lost") = static_cast<double>(s.dropped_while_lost);
    ctx_.counter("grab_failures") = static_cast<double>(s.grab_failures);
    ctx_.counter("rejected") = static_cast<double>(s.rejected);
    ctx_.counter("decimated") = static_cast<double>(s.decimated);
    ctx_.counter("source_losses") = static_cast<double>(s.source_losses);
    ctx_.counter("open_failures") = static_cast<double>(s.open_failures);
    ctx_.counter("reopens") = static_cast<double>(s.reopens);
    ctx_.counter("loops") = static_cast<double>(s.loops);
    ctx_.counter("connected") = camera_->state() == CameraState::kStreaming ? 1.0 : 0.0;
  }

  runtime::Context& ctx_;
  const Options& p_;
  std::string frame_id_;
  runtime::Publisher<ros_msg::CompressedImage>& image_pub_;
  runtime::Publisher<ros_msg::CameraInfo>* info_pub_ = nullptr;
  std::optional<geometry::CameraModel> calibration_;
  std::unique_ptr<Camera> camera_;
  bool timer_added_ = false;
  bool ended_ = false;
};

}  // namespace
}  // namespace encircle::camera

ENCIRCLE_REGISTER_COMPONENT(camera, encircle::camera::CameraComponent)
