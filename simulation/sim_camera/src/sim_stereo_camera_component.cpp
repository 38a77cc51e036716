// sim_stereo_camera component (issue 11, seed 001 §7-9's rig in simulation): a rectified stereo
// pair rendered from ground truth — two Renderers on one Scene (the textured room, seed 001's
// coloured 40 mm balls and ArUco markers on small posts), the left camera b/2 to the left of the
// rig frame and the right one b/2 to its right, the same pinhole (no distortion: the images are
// the rectified ones) — published like the real stereo rig, one stamp per pair:
//   reads  rt/sim/ground_truth                 encircle::msg::GroundTruth (truth): the rig frame is
//                                              the camera_pose of robot `robot`
//   writes rt/<rig>/left/image/compressed      sensor_msgs/CompressedImage, JPEG (sensor_stream)
//   writes rt/<rig>/right/image/compressed     sensor_msgs/CompressedImage, JPEG (sensor_stream)
//   writes rt/<rig>/left/camera_info           sensor_msgs/CameraInfo (latched): K, R = I, P
//   writes rt/<rig>/right/camera_info          sensor_msgs/CameraInfo (latched): P[3] = -f b
//   writes rt/sim/<rig>/targets_truth          encircle::msg::StereoTargets (latched): the true
//                                              balls (centres) and markers (square centres), world
// Calibration error: the camera_info may be perturbed (info_*_error) against the geometry the
// images are rendered with, as a real calibration is off from the real rig. A pair is captured
// at the first ground-truth instant at or after each frame time (lockstep: deterministic); both
// images carry that instant's stamp (plus one jitter draw, shared).
#include <memory>
#include <optional>

#include "encircle/dds/camera_info.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/geometry/ar_tag.hpp"
#include "encircle/runtime/registry.hpp"
#include "encircle/sim_camera/render_params.hpp"
#include "encircle/sim_camera/renderer.hpp"
#include "encircle/sim_camera/scene.hpp"

namespace encircle::sim_camera {
namespace {

/// The rig's rendering: the renderer's defaults (colour — the ball detector needs it — JPEG 90,
/// noise 1.5 DN, no blur, no jitter).
RendererOptions rig_rendering() {
  return RendererOptions{};
}

struct Params {
  std::string rig;
  std::string robot;  // empty: rig
  double fps = 10.0;
  int width_px = 640;
  int height_px = 480;
  double f_px = 700.0;
  double baseline_m = 0.20;
  /// Both images' rendering (declare_rendering); renderer(side) adds the camera model and the
  /// seed.
  RendererOptions render = rig_rendering();
  std::int64_t seed = 1;
  std::int64_t texture_seed = 1;
  std::vector<std::vector<double>> balls;  // [x, y, z] centres, world
  std::vector<std::string> ball_ids{"ball/red", "ball/green", "ball/blue"};
  std::vector<std::vector<double>> ball_bgr{{40, 40, 210}, {50, 190, 40}, {200, 80, 30}};
  double ball_diameter_m = 0.04;
  std::vector<std::vector<double>> markers;  // [id, x, y, centre_height, yaw_deg, side]
  bool posts = true;
  double post_side_m = 0.03;
  std::vector<std::vector<double>> boxes;  // [x, y, yaw_deg, side, height]
  // calibration error: camera_info = true geometry + these
  double info_focal_error_px = 0.0;
  double info_cx_error_px = 0.0;
  double info_cy_error_px = 0.0;
  double info_baseline_error_m = 0.0;

  double cx() const { return 0.5 * (width_px - 1); }
  double cy() const { return 0.5 * (height_px - 1); }

  RendererOptions renderer(int side) const {
    RendererOptions r = render;
    r.camera = geometry::CameraModel::pinhole(width_px, height_px, f_px, f_px, cx(), cy());
    r.seed = static_cast<std::uint64_t>(seed) * 2 + static_cast<std::uint64_t>(side);
    return r;
  }

  std::vector<geometry::ArTag> tags() const { return geometry::ar_tags_from_rows(markers); }

  SceneOptions scene() const {
    SceneOptions s;
    s.texture_seed = static_cast<std::uint64_t>(texture_seed);
    s.markers.clear();
    for (const auto& t : tags()) {
      ArucoMarker a;
      a.id = t.id;
      a.x_m = t.x_m;
      a.y_m = t.y_m;
      a.centre_height_m = t.centre_height_m;
      a.yaw_rad = t.yaw_rad;
      a.side_m = t.side_m;
      s.markers.push_back(a);
      // The board is the square plus a one-cell quiet zone (4×4 markers: 6 cells across).
      const double board_bottom = t.centre_height_m - 0.5 * t.side_m * 8.0 / 6.0;
      if (posts && board_bottom > 0.05) {
        s.boxes.push_back({t.x_m, t.y_m, t.yaw_rad, post_side_m, board_bottom});
      }
    }
    const double r = 0.5 * ball_diameter_m;
    for (std::size_t i = 0; i < balls.size(); ++i) {
      Ball b;
      b.centre_world = {balls[i][0], balls[i][1], balls[i][2]};
      b.radius_m = r;
      for (int k = 0; k < 3; ++k) b.bgr[k] = static_cast<std::uint8_t>(std::lround(ball_bgr[i][k]));
      s.balls.push_back(b);
      if (posts && b.centre_world.z() - r > 0.05) {
        s.boxes.push_back({b.centre_world.x(), b.centre_world.y(), 0.0, std::min(post_side_m, r),
                           b.centre_world.z() - r});
      }
    }
    for (const auto& b : boxes) s.boxes.push_back({b[0], b[1], deg_to_rad(b[2]), b[3], b[4]});
    return s;
  }

  /// The pair's rectified camera models as published (with the calibration error).
  geometry::CameraModel info(bool right) const {
    const double f = f_px + info_focal_error_px;
    const double cx_i = cx() + info_cx_error_px, cy_i = cy() + info_cy_error_px;
    geometry::CameraModel m = geometry::CameraModel::pinhole(width_px, height_px, f, f, cx_i, cy_i);
    m.p = {f,   0.0, cx_i, right ? -f * (baseline_m + info_baseline_error_m) : 0.0,
           0.0, f,   cy_i, 0.0,
           0.0, 0.0, 1.0,  0.0};
    return m;
  }

  void validate() const {
    OptionChecker c("sim_stereo_camera");
    c.require(!rig.empty(), "rig",
              "must name the stereo rig (topics rt/<rig>/left/..., right/...)");
    c.gt("fps", fps, 0.0).gt("f_px", f_px, 0.0).gt("baseline_m", baseline_m, 0.0);
    c.ge("seed", seed, std::int64_t{0}).ge("texture_seed", texture_seed, std::int64_t{0});
    // A ball a pair of cameras can resolve and a post can hold (table tennis: 0.04).
    c.in("ball_diameter_m", ball_diameter_m, 0.005, 0.5);
    // Each rule's text is the same whatever the values (`encircle components` documents it);
    // the values are said, as the rule's detail, only when the rule is broken.
    const auto counts = [&](std::size_t n, const char* what) {
      return std::to_string(n) + " " + what + " for " + std::to_string(balls.size()) + " balls";
    };
    c.require(ball_ids.size() >= balls.size(), "ball_ids", "one id per ball",
              counts(ball_ids.size(), "ids"));
    c.require(ball_bgr.size() >= balls.size(), "ball_bgr", "one [b, g, r] per ball",
              counts(ball_bgr.size(), "colours"));
    const auto broken = [](const std::vector<std::vector<double>>& rows, auto ok) {
      std::string bad;
      for (std::size_t i = 0; i < rows.size(); ++i) {
        if (!ok(rows[i])) bad += (bad.empty() ? "" : ", ") + std::to_string(i);
      }
      return bad;
    };
    const std::string bad_balls = broken(balls, [](const std::vector<double>& b) {
      bool ok = b.size() == 3;
      for (double v : b) ok = ok && std::isfinite(v);
      return ok;
    });
    c.require(bad_balls.empty(), "balls", "each must be a finite [x_m, y_m, z_m]",
              "not entry " + bad_balls);
    const std::string bad_bgr = broken(ball_bgr, [](const std::vector<double>& b) {
      bool ok = b.size() == 3;
      for (double v : b) ok = ok && v >= 0.0 && v <= 255.0;
      return ok;
    });
    c.require(bad_bgr.empty(), "ball_bgr", "each must be [b, g, r] in 0..255",
              "not entry " + bad_bgr);
    for (const auto& m : markers) {
      c.require(m.size() == 6, "markers",
                "each marker is [id, x_m, y_m, centre_height_m, yaw_deg, side_m]");
    }
    for (const auto& b : boxes) {
      c.require(b.size() == 5, "boxes", "each box is [x_m, y_m, yaw_deg, side_m, height_m]");
    }
    c.gt("post_side_m", post_side_m, 0.0);
    c.require(f_px + info_focal_error_px > 0.0, "info_focal_error_px",
              "the published focal length f_px + info_focal_error_px must be > 0");
    c.require(baseline_m + info_baseline_error_m > 0.0, "info_baseline_error_m",
              "the published baseline baseline_m + info_baseline_error_m must be > 0");
    c.require(!balls.empty() || !markers.empty(), "balls",
              "the rig needs something to look at: give balls or markers");
    c.throw_if_any();  // renderer() and scene() are built from these
    // The image size, noise, exposure, jitter and JPEG quality are the renderer's rules.
    c.nested([&] { renderer(0).validate(); });
    c.nested([&] { scene().validate(); });
    c.throw_if_any();
  }
};

class SimStereoCameraComponent : public runtime::Component {
 public:
  using Options = Params;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc(
        "a rectified stereo pair rendered from ground truth (issue 11): seed 001's coloured balls "
        "and ArUco markers on posts in the textured room, left/right JPEG images with one stamp "
        "per pair and camera_info with R and P (optionally perturbed: calibration error)");
    d.param("rig", &Params::rig, "", "rig name (topics rt/<rig>/left/..., rt/<rig>/right/...)")
        .required();
    d.param("robot", &Params::robot, "",
            "ground-truth robot whose camera_pose is the rig frame (default: rig)");
    // Ranges: validate() and the renderer's and scene's (RendererOptions, SceneOptions), not here.
    d.param("fps", &Params::fps, "Hz", "pair rate");
    d.param("width_px", &Params::width_px, "px", "image width");
    d.param("height_px", &Params::height_px, "px", "image height");
    d.param("f_px", &Params::f_px, "px", "rectified focal length (rendering)");
    d.param("baseline_m", &Params::baseline_m, "m", "stereo baseline (rendering)");
    // Shared with sim_camera (render_params.hpp).
    declare_rendering<Params>(d, [](Params& p) -> RendererOptions& { return p.render; });
    d.param("seed", &Params::seed, "1", "noise / jitter seed");
    d.param("texture_seed", &Params::texture_seed, "1", "world texture seed");
    d.param("balls", &Params::balls, "m", "ball centres [[x, y, z], ...] (world)");
    d.param("ball_ids", &Params::ball_ids, "", "their target ids, in order");
    d.param("ball_bgr", &Params::ball_bgr, "0-255", "their colours [b, g, r], in order");
    d.param("ball_diameter_m", &Params::ball_diameter_m, "m", "ball diameter (table tennis: 0.04)");
    d.param("markers", &Params::markers, "1, m, m, m, deg, m",
            "ArUco markers [id, x, y, centre height, facing yaw, side] (DICT_4X4_50)");
    d.param("posts", &Params::posts, "", "stand balls and markers on thin posts");
    d.param("post_side_m", &Params::post_side_m, "m", "post cross-section");
    d.param("boxes", &Params::boxes, "m, m, deg, m, m",
            "static textured boxes [x, y, yaw, side, height]");
    d.param("info_focal_error_px", &Params::info_focal_error_px, "px",
            "calibration error: published f minus the rendering's");
    d.param("info_cx_error_px", &Params::info_cx_error_px, "px",
            "calibration error: published cx minus the rendering's");
    d.param("info_cy_error_px", &Params::info_cy_error_px, "px",
            "calibration error: published cy minus the rendering's");
    d.param("info_baseline_error_m", &Params::info_baseline_error_m, "m",
            "calibration error: published baseline minus the rendering's");
    d.ports([](const Options& o, runtime::PortSet& p) {
      const std::string r = o.rig;
      p.reads<msg::GroundTruth>("ground_truth", "rt/sim/ground_truth", "truth",
                                "poses to render from");
      p.writes<ros_msg::CompressedImage>("left_image", "rt/" + r + "/left/image/compressed",
                                         "sensor_stream", "left rectified image");
      p.writes<ros_msg::CompressedImage>("right_image", "rt/" + r + "/right/image/compressed",
                                         "sensor_stream", "right rectified image");
      p.writes<ros_msg::CameraInfo>("left_info", "rt/" + r + "/left/camera_info", "latched",
                                    "left rectified calibration");
      p.writes<ros_msg::CameraInfo>("right_info", "rt/" + r + "/right/camera_info", "latched",
                                    "right rectified calibration (P[3] = -f b)");
      p.writes<msg::StereoTargets>("targets_truth", "rt/sim/" + r + "/targets_truth", "latched",
                                   "the true targets (simulation only)");
    });
  }

  explicit SimStereoCameraComponent(runtime::Context& ctx)
      : ctx_(ctx),
        p_(ctx.options<Options>()),
        scene_(std::make_unique<Scene>(p_.scene())),
        left_(std::make_unique<Renderer>(*scene_, p_.renderer(0))),
        right_(std::make_unique<Renderer>(*scene_, p_.renderer(1))),
        period_(seconds_to_duration(1.0 / p_.fps)),
        left_pub_(ctx.publisher<ros_msg::CompressedImage>("left_image")),
        right_pub_(ctx.publisher<ros_msg::CompressedImage>("right_image")),
        left_info_pub_(ctx.publisher<ros_msg::CameraInfo>("left_info")),
        right_info_pub_(ctx.publisher<ros_msg::CameraInfo>("right_info")),
        truth_pub_(ctx.publisher<msg::StereoTargets>("targets_truth")),
        robot_(p_.robot.empty() ? p_.rig : p_.robot) {
    T_rig_left_.translation() = Eigen::Vector3d(-0.5 * p_.baseline_m, 0.0, 0.0);
    T_rig_right_.translation() = Eigen::Vector3d(0.5 * p_.baseline_m, 0.0, 0.0);
    ctx.subscribe<msg::GroundTruth>(
        "ground_truth",
        [this](const msg::GroundTruth& g, const runtime::SampleMeta&) { on_truth(g); });
  }

  void on_activate() override {
    const Time now = ctx_.clock().now();
    for (const bool right : {false, true}) {
      dds::Sample<ros_msg::CameraInfo> s;
      dds::fill_header(s->header, now, p_.rig + (right ? "/right" : "/left"));
      dds::to_camera_info(p_.info(right), *s);
      (right ? right_info_pub_ : left_info_pub_).publish(*s);
    }
    publish_truth(now);
  }

 private:
  void publish_truth(Time now) {
    const auto tags = p_.tags();
    dds::Sample<msg::StereoTargets> s;
    dds::fill_header(s->header, now, truth_pub_.next_seq(), "world");
    dds::set_string(s->rig, p_.rig);
    s->rig_pose.orientation.w = 1.0;
    auto* t =
        dds::resize_sequence(s->targets, static_cast<std::uint32_t>(p_.balls.size() + tags.size()));
    std::size_t k = 0;
    for (std::size_t i = 0; i < p_.balls.size(); ++i, ++k) {
      dds::fill_header(t[k].header, now, 0, "world");
      dds::set_string(t[k].target_id, p_.ball_ids[i]);
      t[k].kind = encircle_msg_STEREO_BALL;
      t[k].position =
          dds::to_point(Eigen::Vector3d(p_.balls[i][0], p_.balls[i][1], p_.balls[i][2]));
    }
    for (const auto& tag : tags) {
      dds::fill_header(t[k].header, now, 0, "world");
      dds::set_string(t[k].target_id, "aruco/" + std::to_string(tag.id));
      t[k].kind = encircle_msg_STEREO_MARKER;
      t[k].position = dds::to_point(Eigen::Vector3d(tag.x_m, tag.y_m, tag.centre_height_m));
      ++k;
    }
    truth_pub_.publish(*s);
  }

  void on_truth(const msg::GroundTruth& g) {
    const Time t = dds::from_msg_time(g.header.stamp);
    if (next_frame_ && t < *next_frame_) return;
    if (!next_frame_) next_frame_ = t;
    while (*next_frame_ <= t) *next_frame_ += period_;
    std::optional<Eigen::Isometry3d> T_world_rig;
    for (const auto& r : dds::as_span(g.robots)) {
      if (dds::view(r.name) == robot_) T_world_rig = dds::to_eigen(r.camera_pose);
    }
    if (!T_world_rig) {
      ++ctx_.counter("truth_without_robot");
      return;
    }
    const Eigen::Isometry3d T_wl = *T_world_rig * T_rig_left_, T_wr = *T_world_rig * T_rig_right_;
    FrameInputs in_l, in_r;
    if (previous_) {
      in_l.previous = FrameInputs::Previous{previous_->T_world_rig * T_rig_left_, previous_->time};
      in_r.previous = FrameInputs::Previous{previous_->T_world_rig * T_rig_right_, previous_->time};
    }
    const RenderedFrame fl = left_->render(T_wl, in_l, t);
    const RenderedFrame fr = right_->render(T_wr, in_r, t);
    previous_ = Previous{*T_world_rig, t};
    const Time stamp = fl.stamp;  // one stamp per pair (the left camera's jitter draw)
    const auto jl = left_->encode(fl);
    const auto jr = right_->encode(fr);
    for (const bool right : {false, true}) {
      dds::Sample<ros_msg::CompressedImage> img;
      dds::fill_header(img->header, stamp, p_.rig + (right ? "/right" : "/left"));
      dds::set_string(img->format, "jpeg");
      dds::borrow_sequence(img->data, std::span<const std::uint8_t>(right ? jr : jl));
      (right ? right_pub_ : left_pub_).publish(*img);
    }
    ++ctx_.counter("pairs");
    ctx_.counter("jpeg_bytes") = static_cast<double>(jl.size() + jr.size());
    const auto ms = [](const RenderedFrame& f) {
      return f.diagnostics.rasterise_ms + f.diagnostics.geometry_ms + f.diagnostics.shade_ms;
    };
    ctx_.counter("render_ms") = ms(fl) + ms(fr);
  }

  struct Previous {
    Eigen::Isometry3d T_world_rig;
    Time time;
  };

  runtime::Context& ctx_;
  const Options& p_;
  std::unique_ptr<Scene> scene_;
  std::unique_ptr<Renderer> left_, right_;
  Duration period_;
  runtime::Publisher<ros_msg::CompressedImage>& left_pub_;
  runtime::Publisher<ros_msg::CompressedImage>& right_pub_;
  runtime::Publisher<ros_msg::CameraInfo>& left_info_pub_;
  runtime::Publisher<ros_msg::CameraInfo>& right_info_pub_;
  runtime::Publisher<msg::StereoTargets>& truth_pub_;
  std::string robot_;
  Eigen::Isometry3d T_rig_left_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_rig_right_ = Eigen::Isometry3d::Identity();
  std::optional<Time> next_frame_;
  std::optional<Previous> previous_;
};

}  // namespace
}  // namespace encircle::sim_camera

ENCIRCLE_REGISTER_COMPONENT(sim_stereo_camera, encircle::sim_camera::SimStereoCameraComponent)
