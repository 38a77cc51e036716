// sim_camera component (one per robot camera): renders what the camera sees from ground truth and
// publishes it exactly like the real camera component, so sim and hardware swap in the manifest.
//   reads  rt/sim/ground_truth              encircle::msg::GroundTruth (truth)
//   writes rt/<r>/camera/image/compressed   sensor_msgs/CompressedImage, JPEG (sensor_stream)
//   writes rt/<r>/camera/camera_info        sensor_msgs/CameraInfo (latched)
//   writes rt/sim/<r>/frame_truth           encircle::msg::FrameTruth, labels + depth (truth), optional
// A frame is captured at the first ground-truth instant at or after each frame time, and rendered
// from that instant's true poses, so image and truth agree exactly (the stamp may carry jitter).
#include <memory>
#include <optional>

#include "encircle/dds/camera_info.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/geometry/ar_tag.hpp"
#include "encircle/runtime/registry.hpp"
#include "encircle/sim_camera/encoding.hpp"
#include "encircle/sim_camera/render_params.hpp"
#include "encircle/sim_camera/renderer.hpp"
#include "encircle/sim_camera/scene.hpp"

namespace encircle::sim_camera {
namespace {

/// A robot camera's rendering: grey JPEG at 75 with 10 ms of motion blur (the renderer's own
/// defaults are the stereo rig's: colour, JPEG 90, no blur).
RendererOptions robot_camera_rendering() {
  RendererOptions r;
  r.colour = false;
  r.jpeg_quality = 75;
  r.exposure_time_s = 0.01;
  return r;
}

struct Params {
  std::string robot;
  double fps = 30.0;
  /// Bound straight from the manifest (declare_rendering, frame_drop_probability); renderer()
  /// adds the camera model (fx_px) and the seed.
  RendererOptions render = robot_camera_rendering();
  double markers_removed_at_s = -1.0;  // < 0: never
  std::vector<std::vector<double>> markers;  // [id, x_m, y_m, centre_height_m, yaw_deg, side_m]; empty: defaults
  std::vector<std::vector<double>> boxes;    // static furniture [x_m, y_m, yaw_deg, side_m, height_m]
  bool frame_truth = false;
  double frame_truth_period_s = 1.0;
  std::int64_t seed = 1;
  std::int64_t texture_seed = 1;
  double fx_px = 643.0;

  RendererOptions renderer() const {
    RendererOptions r = render;
    r.camera = geometry::CameraModel::pinhole(r.camera.width_px, r.camera.height_px, fx_px, fx_px,
                                              r.camera.cx_px(), r.camera.cy_px());
    r.seed = static_cast<std::uint64_t>(seed);
    return r;
  }
  /// `start`: the run's start on the component's clock (0 in lockstep; the wall time at
  /// construction in wall mode); markers_removed_at_s counts from it, as world_sim's times do.
  SceneOptions scene(Time start = Time{0}) const {
    SceneOptions s;
    s.texture_seed = static_cast<std::uint64_t>(texture_seed);
    if (!markers.empty()) {
      s.markers.clear();
      for (const auto& t : geometry::ar_tags_from_rows(markers)) {
        ArucoMarker a;
        a.id = t.id;
        a.x_m = t.x_m;
        a.y_m = t.y_m;
        a.centre_height_m = t.centre_height_m;
        a.yaw_rad = t.yaw_rad;
        a.side_m = t.side_m;
        s.markers.push_back(a);
      }
    }
    for (const auto& b : boxes) {
      if (b.size() == 5) s.boxes.push_back({b[0], b[1], deg_to_rad(b[2]), b[3], b[4]});
    }
    if (markers_removed_at_s >= 0) {
      for (auto& m : s.markers) m.removed_at = start + seconds_to_duration(markers_removed_at_s);
    }
    return s;
  }
  void validate() const {
    OptionChecker c("sim_camera");
    c.require(!robot.empty(), "robot", "must name the robot whose camera this is");
    c.gt("fps", fps, 0.0);
    c.gt("fx_px", fx_px, 0.0);  // before the camera model is built from it
    c.ge("frame_truth_period_s", frame_truth_period_s, 0.0);
    c.ge("seed", seed, std::int64_t{0}).ge("texture_seed", texture_seed, std::int64_t{0});
    for (const auto& m : markers) {
      c.require(m.size() == 6, "markers", "each marker is [id, x_m, y_m, centre_height_m, yaw_deg, side_m]");
    }
    for (const auto& b : boxes) c.require(b.size() == 5, "boxes", "each box is [x_m, y_m, yaw_deg, side_m, height_m]");
    c.throw_if_any();  // renderer() and scene() are built from these
    c.nested([&] { renderer().validate(); });
    c.nested([&] { scene().validate(); });
    c.throw_if_any();
  }
};

class SimCameraComponent : public runtime::Component {
 public:
  using Options = Params;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc("renders a robot camera's view (textured room, target, ArUco markers, other robots) from ground "
          "truth and publishes JPEG images and camera info like the real camera");
    d.param("robot", &Params::robot, "", "robot whose camera this is").required();
    d.param("fps", &Params::fps, "Hz", "frame rate");
    // Shared with sim_stereo_camera (render_params.hpp); the ranges are RendererOptions'.
    declare_rendering<Params>(d, [](Params& p) -> RendererOptions& { return p.render; });
    d.param("frame_drop_probability", &Params::render, &RendererOptions::frame_drop_probability, "1",
            "frames dropped at random");
    d.param("markers_removed_at_s", &Params::markers_removed_at_s, "s", "AR tags taken away this long after the run starts (< 0: never)");
    d.param("markers", &Params::markers, "1, m, m, m, deg, m",
            "AR tags [id, x, y, centre height, facing yaw, side] (DICT_4X4_50; default: four tags in the start area)");
    d.param("boxes", &Params::boxes, "m, m, deg, m, m",
            "static textured boxes (furniture) [x, y, yaw, side, height]: near structure for the SLAM");
    d.param("frame_truth", &Params::frame_truth, "", "publish per-pixel labels and depth (costly PNGs)");
    d.param("frame_truth_period_s", &Params::frame_truth_period_s, "s", "frame truth period (0: every frame)");
    d.param("seed", &Params::seed, "1", "noise / drop / jitter seed (one per camera)");
    d.param("texture_seed", &Params::texture_seed, "1", "world texture seed (same for every camera)");
    d.param("fx_px", &Params::fx_px, "px", "focal length (640x480)");
    d.ports([](const Options& o, runtime::PortSet& p) {
      p.reads<msg::GroundTruth>("ground_truth", "rt/sim/ground_truth", "truth", "poses to render from");
      p.writes<ros_msg::CompressedImage>("image", "rt/" + o.robot + "/camera/image/compressed", "sensor_stream");
      p.writes<ros_msg::CameraInfo>("camera_info", "rt/" + o.robot + "/camera/camera_info", "latched");
      if (o.frame_truth) p.writes<msg::FrameTruth>("frame_truth", "rt/sim/" + o.robot + "/frame_truth", "truth");
    });
  }

  explicit SimCameraComponent(runtime::Context& ctx)
      : ctx_(ctx),
        p_(ctx.options<Options>()),
        scene_(std::make_unique<Scene>(p_.scene(ctx.clock().now()))),
        renderer_(std::make_unique<Renderer>(*scene_, p_.renderer())),
        period_(seconds_to_duration(1.0 / p_.fps)),
        image_pub_(ctx.publisher<ros_msg::CompressedImage>("image")),
        info_pub_(ctx.publisher<ros_msg::CameraInfo>("camera_info")) {
    if (p_.frame_truth) truth_pub_ = &ctx.publisher<msg::FrameTruth>("frame_truth");
    frame_id_ = p_.robot + "/camera";
    ctx.subscribe<msg::GroundTruth>("ground_truth", [this](const msg::GroundTruth& g, const runtime::SampleMeta&) {
      on_truth(g);
    });
  }

  void on_activate() override { publish_camera_info(); }

 private:
  void publish_camera_info() {
    dds::Sample<ros_msg::CameraInfo> s;
    dds::fill_header(s->header, ctx_.clock().now(), frame_id_);
    dds::to_camera_info(renderer_->camera(), *s);
    info_pub_.publish(*s);
  }

  void on_truth(const msg::GroundTruth& g) {
    const Time t = dds::from_msg_time(g.header.stamp);
    if (next_frame_ && t < *next_frame_) return;
    if (!next_frame_) next_frame_ = t;
    while (*next_frame_ <= t) *next_frame_ += period_;
    FrameInputs in;
    std::optional<Eigen::Isometry3d> T_world_camera;
    for (const auto& r : dds::as_span(g.robots)) {
      if (dds::view(r.name) == p_.robot) {
        T_world_camera = dds::to_eigen(r.camera_pose);
      } else {
        in.other_robots.push_back({r.pose.position.x, r.pose.position.y, dds::yaw_of(r.pose.orientation)});
      }
    }
    if (!T_world_camera) {
      throw std::runtime_error("ground truth has no robot '" + p_.robot + "'");
    }
    in.target = geometry::Pose2D{g.target_pose.position.x, g.target_pose.position.y,
                                 dds::yaw_of(g.target_pose.orientation)};
    if (previous_) in.previous = FrameInputs::Previous{previous_->T_world_camera, previous_->time};
    const RenderedFrame f = renderer_->render(*T_world_camera, in, t);
    previous_ = PreviousFrame{*T_world_camera, t};
    if (f.dropped) {
      ++ctx_.counter("frames_dropped");
      return;
    }
    const auto jpeg = renderer_->encode(f);
    dds::Sample<ros_msg::CompressedImage> img;
    dds::fill_header(img->header, f.stamp, frame_id_);
    dds::set_string(img->format, "jpeg");
    dds::borrow_sequence(img->data, std::span<const std::uint8_t>(jpeg));
    image_pub_.publish(*img);
    ++ctx_.counter("frames");
    ctx_.counter("jpeg_bytes") = static_cast<double>(jpeg.size());
    ctx_.counter("render_ms") = f.diagnostics.rasterise_ms + f.diagnostics.geometry_ms + f.diagnostics.shade_ms;
    if (truth_pub_ && (!last_truth_ || t - *last_truth_ >= seconds_to_duration(p_.frame_truth_period_s))) {
      last_truth_ = t;
      dds::Sample<msg::FrameTruth> ft;
      dds::fill_header(ft->header, f.stamp, truth_pub_->next_seq(), "world");
      dds::set_string(ft->camera, p_.robot);
      ft->image_seq = static_cast<std::uint32_t>(ctx_.counter("frames") - 1);
      ft->camera_pose = dds::to_pose(f.T_world_camera);
      const auto labels = encode_labels_png(f.labels);
      const auto depth = encode_depth_png_mm(f.depth_m);
      dds::borrow_sequence(ft->labels_png, std::span<const std::uint8_t>(labels));
      dds::borrow_sequence(ft->depth_png, std::span<const std::uint8_t>(depth));
      truth_pub_->publish(*ft);
    }
  }

  struct PreviousFrame {
    Eigen::Isometry3d T_world_camera;
    Time time;
  };

  runtime::Context& ctx_;
  const Options& p_;
  std::unique_ptr<Scene> scene_;
  std::unique_ptr<Renderer> renderer_;
  Duration period_;
  runtime::Publisher<ros_msg::CompressedImage>& image_pub_;
  runtime::Publisher<ros_msg::CameraInfo>& info_pub_;
  runtime::Publisher<msg::FrameTruth>* truth_pub_ = nullptr;
  std::string frame_id_;
  std::optional<Time> next_frame_;
  std::optional<Time> last_truth_;
  std::optional<PreviousFrame> previous_;
};

}  // namespace
}  // namespace encircle::sim_camera

ENCIRCLE_REGISTER_COMPONENT(sim_camera, encircle::sim_camera::SimCameraComponent)
