// nbv_planner component (one per stereo rig): seed 001 §10–12 on topics.
//   reads  rt/stereo/<rig>/targets   encircle::msg::StereoTargets (state) — triangulated targets
//                                    (world, full covariance) and the rig pose of the view
//   writes rt/stereo/<rig>/fused     encircle::msg::StereoTargets (state) — per taken view: the
//                                    fused estimates (position, covariance), header.seq = the
//                                    iteration, rejected = "<id>: <reason>" of refused ones
//   writes rt/<robot>/goal_pose      geometry_msgs/PoseStamped (state) — the next view realised:
//                                    holonomic: body x, y, lift (z), heading; create_pan: the floor
//                                    position (goto_controller drives there); create: position
//                                    and the heading that points the fixed rig (rotate–translate–
//                                    rotate in goto_controller)
//   reads  rt/<rig>/left/camera_info, rt/<rig>/right/camera_info  CameraInfo (latched) — with
//                                    intrinsics: camera_info (the default), the rectified pair's
//                                    f, cx, cy, size and baseline (the P matrices) replace the
//                                    f_px ... baseline_m parameters once a valid pair arrived;
//                                    an invalid one is refused (camera_info_invalid, logged)
//   reads  rt/<robot>/pose           PoseWithCovarianceStamped (state) — create_pan: base heading
//   reads  rt/<robot>/pan/state      encircle::msg::PanState (state)    — create_pan
//   writes rt/<robot>/pan/command    encircle::msg::PanCommand (command) — create_pan: the pan
//                                    that keeps the targets centred on the way and looks along the
//                                    planned view at it (realise.hpp)
// The loop (planner.hpp) fuses only views taken at the planned pose; bad observations are counted
// by reason (refused_<reason>) and never reach a command. With end_run: true the run ends when
// the loop finishes (max_iterations, or no feasible descent in finish_after_converged views).
#include <cmath>
#include <map>
#include <optional>
#include <set>

#include <fmt/format.h>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"
#include "encircle/dds/camera_info.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/geometry/stereo_pair.hpp"
#include "encircle/nbv/planner.hpp"
#include "encircle/nbv/realise.hpp"
#include "encircle/nbv/stereo_rig.hpp"
#include "encircle/runtime/registry.hpp"

namespace encircle::nbv {
namespace {

struct Params {
  std::string rig;
  std::string robot;
  std::string base = "holonomic";
  bool end_run = true;
  // the rig (rectified pair) and where it sits on the base; f_px ... baseline_m are used until
  // the rig's camera_info arrives (intrinsics: camera_info) or always (intrinsics: parameters)
  std::string intrinsics = "camera_info";
  double f_px = 700.0;
  double cx_px = 319.5;
  double cy_px = 239.5;
  int width_px = 640;
  int height_px = 480;
  double baseline_m = 0.20;
  double margin_px = 20.0;
  double mount_yaw_deg = 90.0;
  double mount_height_m = 0.45;
  // the covariance model the planner predicts views with (components/stereo)
  double quantization_sigma_px = 0.28867513459481287;
  double pose_position_sigma_m = 0.0;
  double pose_orientation_sigma_deg = 0.0;
  double ball_sigma_px = 0.0;
  double ball_size_fraction = 0.0;
  double ball_size_m = 0.04;
  double marker_sigma_px = 0.0;
  double marker_size_fraction = 0.0;
  double marker_size_m = 0.10;
  double detection_correlation = 0.0;
  // the calibration uncertainty the triangulation's covariance includes (stereo_target's
  // *_sigma_* of the same names): fused as the common error it is (fusion.hpp)
  double baseline_sigma_m = 0.0;
  double focal_sigma_px = 0.0;
  double disparity_offset_sigma_px = 0.0;
  double row_alignment_sigma_px = 0.0;
  double principal_point_sigma_px = 0.0;
  std::string calibration_fusion = "consider";
  // the NBV step (nbv.hpp)
  double step_m = 0.25;
  double max_yaw_step_deg = 30.0;
  double yaw_length_m = 1.0;
  double min_step_m = 0.0;
  bool slide_when_blocked = false;
  double min_range_m = 0.6;
  double max_range_m = 5.0;
  double min_height_m = 0.2;
  double max_height_m = 2.0;
  double body_radius_m = 0.2;
  double wall_margin_m = 0.05;
  std::vector<double> room{-5.0, 5.0, -5.0, 5.0};  // x_min, x_max, y_min, y_max
  std::vector<std::vector<double>> obstacles;      // [x_m, y_m, radius_m]
  // fusion and the loop
  double process_noise_m2_per_s = 0.0;
  bool gate = true;
  double gate_chi2 = 16.27;
  int max_iterations = 30;
  double arrive_position_m = 0.02;
  double arrive_yaw_deg = 2.0;
  double arrive_timeout_s = 20.0;
  int finish_after_converged = 3;
  int max_targets = 64;
  // pan joint (create_pan)
  double pan_min_deg = -180.0;
  double pan_max_deg = 180.0;
  double pan_speed_deg_s = 0.0;
  double pan_rate_hz = 20.0;

  bool holonomic() const { return base == "holonomic"; }
  bool from_camera_info() const { return intrinsics == "camera_info"; }
  bool with_pan() const { return base == "create_pan"; }

  StereoRig stereo_rig() const {
    StereoRig r;
    r.f_px = f_px;
    r.cx_px = cx_px;
    r.cy_px = cy_px;
    r.width_px = width_px;
    r.height_px = height_px;
    r.baseline_m = baseline_m;
    r.margin_px = margin_px;
    r.covariance.quantization_sigma_px = quantization_sigma_px;
    r.covariance.pose_position_sigma_m = pose_position_sigma_m;
    r.covariance.pose_orientation_sigma_rad = deg_to_rad(pose_orientation_sigma_deg);
    // The views it predicts carry the calibration part the triangulations do (Σ with L Lᵀ, and
    // L for the consider update of nbv.hpp).
    r.covariance.calibration = calibration();
    r.detection[static_cast<std::uint8_t>(stereo::TargetKind::kBall)] = {
        ball_sigma_px, ball_size_fraction, ball_size_m, detection_correlation};
    r.detection[static_cast<std::uint8_t>(stereo::TargetKind::kMarker)] = {
        marker_sigma_px, marker_size_fraction, marker_size_m, detection_correlation};
    return r;
  }
  PlannerOptions planner() const {
    PlannerOptions o;
    o.nbv.mobility = holonomic() ? Mobility::kHolonomic3D : Mobility::kPlanar;
    o.nbv.step_m = step_m;
    o.nbv.max_yaw_step_rad = deg_to_rad(max_yaw_step_deg);
    o.nbv.yaw_length_m = yaw_length_m;
    o.nbv.min_step_m = min_step_m;
    o.nbv.slide_when_blocked = slide_when_blocked;
    o.nbv.min_range_m = min_range_m;
    o.nbv.max_range_m = max_range_m;
    o.nbv.min_height_m = min_height_m;
    o.nbv.max_height_m = max_height_m;
    o.nbv.body_radius_m = body_radius_m;
    o.nbv.wall_margin_m = wall_margin_m;
    if (room.size() == 4) {
      o.nbv.room_min_m = {room[0], room[2]};
      o.nbv.room_max_m = {room[1], room[3]};
    }
    for (const auto& ob : obstacles) {
      if (ob.size() == 3) o.nbv.obstacles.push_back({ob[0], ob[1], ob[2]});
    }
    o.fusion.process_noise_m2_per_s = process_noise_m2_per_s;
    o.fusion.gate = gate;
    o.fusion.gate_chi2 = gate_chi2;
    o.fusion.consider_calibration = calibration_fusion == "consider";
    o.max_iterations = max_iterations;
    o.arrive_position_m = arrive_position_m;
    o.arrive_yaw_rad = deg_to_rad(arrive_yaw_deg);
    o.arrive_timeout_s = arrive_timeout_s;
    o.finish_after_converged = finish_after_converged;
    o.max_targets = max_targets;
    return o;
  }
  void validate() const {
    OptionChecker c("nbv_planner");
    c.require(!rig.empty(), "rig", "must name the stereo rig");
    c.require(!robot.empty(), "robot", "must name the base");
    c.require(room.size() == 4 && room[1] > room[0] && room[3] > room[2], "room",
              "is [x_min_m, x_max_m, y_min_m, y_max_m] with min < max");
    for (const auto& ob : obstacles) {
      c.require(ob.size() == 3, "obstacles", "each entry is [x_m, y_m, radius_m]");
    }
    c.require(pan_max_deg > pan_min_deg, "pan_max_deg", "must be > pan_min_deg");
    c.require(intrinsics == "camera_info" || intrinsics == "parameters", "intrinsics",
              "must be camera_info or parameters");
    c.require(calibration_fusion == "consider" || calibration_fusion == "independent",
              "calibration_fusion", "must be consider or independent");
    c.ge("pan_speed_deg_s", pan_speed_deg_s, 0.0);
    c.gt("pan_rate_hz", pan_rate_hz, 0.0);
    c.throw_if_any();  // planner() reads room and obstacles
    c.nested([&] { stereo_rig().validate(); });
    c.nested([&] { planner().validate(); });
    c.nested([&] { calibration().validate("nbv_planner"); });
    c.throw_if_any();
  }
  stereo::CalibrationUncertainty calibration() const {
    return {baseline_sigma_m, focal_sigma_px, disparity_offset_sigma_px, row_alignment_sigma_px,
            principal_point_sigma_px};
  }
};

Eigen::Matrix3d matrix3(const double (&m)[9]) {
  Eigen::Matrix3d out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = m[3 * r + c];
  return out;
}

class NbvPlannerComponent : public runtime::Component {
 public:
  using Options = Params;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc(
        "next best view for a mobile stereo rig (seed 001 §10-12): fuses the triangulated "
        "targets per view (information-form Kalman filter) and sends the base (and pan joint) "
        "to the view that minimises the trace of the fused covariances");
    d.param("rig", &Params::rig, "", "stereo rig name (rt/stereo/<rig>/...)").required();
    d.param("robot", &Params::robot, "", "the base carrying the rig (rt/<robot>/...)").required();
    d.param("base", &Params::base, "", "how views are realised (seed 001 §11-12)")
        .choices({"holonomic", "create_pan", "create"});
    d.param("end_run", &Params::end_run, "", "end the run when the loop finishes");
    d.param("intrinsics", &Params::intrinsics, "",
            "camera_info: the rectified pair's f, cx, cy, size and baseline from the rig's "
            "camera_info (P) once it arrives, the f_px ... baseline_m parameters until then; "
            "parameters: always the parameters")
        .choices({"camera_info", "parameters"});
    d.param("f_px", &Params::f_px, "px",
            "rectified focal length (until camera_info arrives, or with intrinsics: parameters)");
    d.param("cx_px", &Params::cx_px, "px", "rectified principal point x (likewise)");
    d.param("cy_px", &Params::cy_px, "px", "rectified principal point y (likewise)");
    d.param("width_px", &Params::width_px, "px", "rectified image width (likewise)");
    d.param("height_px", &Params::height_px, "px", "rectified image height (likewise)");
    d.param("baseline_m", &Params::baseline_m, "m", "stereo baseline (likewise)");
    d.param("margin_px", &Params::margin_px, "px", "targets stay this far inside both images");
    d.param("mount_yaw_deg", &Params::mount_yaw_deg, "deg",
            "rig look direction from the base heading (at pan 0)");
    d.param("mount_height_m", &Params::mount_height_m, "m", "rig height above the floor at lift 0");
    d.param("quantization_sigma_px", &Params::quantization_sigma_px, "px",
            "pixel rounding σ of the predicted views (sqrt(1/12))");
    d.param("pose_position_sigma_m", &Params::pose_position_sigma_m, "m",
            "rig position noise per axis in the predicted views");
    d.param("pose_orientation_sigma_deg", &Params::pose_orientation_sigma_deg, "deg",
            "rig orientation noise per axis in the predicted views")
        .validated_as("pose_orientation_sigma_rad");
    d.param("ball_sigma_px", &Params::ball_sigma_px, "px", "ball detection σ (constant part)")
        .validated_as("detection.ball.sigma_px");
    d.param("ball_size_fraction", &Params::ball_size_fraction, "1",
            "ball detection σ per px of apparent size")
        .validated_as("detection.ball.size_fraction");
    d.param("ball_size_m", &Params::ball_size_m, "m", "ball diameter")
        .validated_as("detection.ball.size_m");
    d.param("marker_sigma_px", &Params::marker_sigma_px, "px", "marker detection σ (constant part)")
        .validated_as("detection.marker.sigma_px");
    d.param("marker_size_fraction", &Params::marker_size_fraction, "1",
            "marker detection σ per px of apparent size")
        .validated_as("detection.marker.size_fraction");
    d.param("marker_size_m", &Params::marker_size_m, "m", "marker side")
        .validated_as("detection.marker.size_m");
    d.param("detection_correlation", &Params::detection_correlation, "1",
            "correlation of the two images' detection errors")
        .validated_as("detection.ball.left_right_correlation")
        .validated_as("detection.marker.left_right_correlation");
    d.param("baseline_sigma_m", &Params::baseline_sigma_m, "m",
            "calibration: baseline σ in the observations' covariance (= stereo_target's)");
    d.param("focal_sigma_px", &Params::focal_sigma_px, "px",
            "calibration: rectified focal length σ (= stereo_target's)");
    d.param("disparity_offset_sigma_px", &Params::disparity_offset_sigma_px, "px",
            "calibration: disparity offset σ (= stereo_target's)");
    d.param("row_alignment_sigma_px", &Params::row_alignment_sigma_px, "px",
            "calibration: row misalignment σ (= stereo_target's)");
    d.param("principal_point_sigma_px", &Params::principal_point_sigma_px, "px",
            "calibration: cx, cy σ (= stereo_target's)");
    d.param("calibration_fusion", &Params::calibration_fusion, "",
            "consider: the calibration part of each view is one error common to all views "
            "(Schmidt filter, the fused covariance keeps its floor); independent: fused as if "
            "independent per view");
    d.param("step_m", &Params::step_m, "m", "translation of a full NBV step");
    d.param("max_yaw_step_deg", &Params::max_yaw_step_deg, "deg", "|yaw| of a full step")
        .validated_as("max_yaw_step_rad");
    d.param("yaw_length_m", &Params::yaw_length_m, "m", "a radian of yaw weighs like this");
    d.param("min_step_m", &Params::min_step_m, "m",
            "shortest step planned (a base cannot realise one below its goal tolerance; 0: any)");
    d.param("slide_when_blocked", &Params::slide_when_blocked, "",
            "when the descent is blocked (field of view, ranges), slide across the line of sight "
            "to the targets instead of keeping the view");
    d.param("min_range_m", &Params::min_range_m, "m", "rig to every target, at least");
    d.param("max_range_m", &Params::max_range_m, "m", "rig to every target, at most");
    d.param("min_height_m", &Params::min_height_m, "m", "holonomic: lowest rig height");
    d.param("max_height_m", &Params::max_height_m, "m", "holonomic: highest rig height");
    d.param("body_radius_m", &Params::body_radius_m, "m", "the base's footprint");
    d.param("wall_margin_m", &Params::wall_margin_m, "m", "clearance beyond the footprint");
    d.param("room", &Params::room, "m", "[x_min, x_max, y_min, y_max] of the walls");
    d.param("obstacles", &Params::obstacles, "m", "[[x, y, radius], ...] circles to keep out of");
    d.param("process_noise_m2_per_s", &Params::process_noise_m2_per_s, "m^2/s",
            "random-walk intensity of the targets (0: static)");
    d.param("gate", &Params::gate, "", "refuse observations beyond gate_chi2");
    d.param("gate_chi2", &Params::gate_chi2, "1", "Mahalanobis d² gate (χ²₃)");
    d.param("max_iterations", &Params::max_iterations, "", "views fused before finishing");
    d.param("arrive_position_m", &Params::arrive_position_m, "m",
            "the rig is at the planned view within this");
    d.param("arrive_yaw_deg", &Params::arrive_yaw_deg, "deg", "and this look difference")
        .validated_as("arrive_yaw_rad");
    d.param("arrive_timeout_s", &Params::arrive_timeout_s, "s",
            "a view is taken anyway this long after the plan");
    d.param("finish_after_converged", &Params::finish_after_converged, "",
            "views in a row without a feasible descent that finish the loop");
    d.param("max_targets", &Params::max_targets, "",
            "targets fused at once; a new id beyond them is refused (refused_too_many_targets)");
    d.param("pan_min_deg", &Params::pan_min_deg, "deg", "create_pan: pan joint lower limit");
    d.param("pan_max_deg", &Params::pan_max_deg, "deg", "create_pan: pan joint upper limit");
    d.param("pan_speed_deg_s", &Params::pan_speed_deg_s, "deg/s",
            "create_pan: commanded pan speed (0: the servo's)");
    d.param("pan_rate_hz", &Params::pan_rate_hz, "Hz", "create_pan: pan command rate");
    d.ports([](const Options& o, runtime::PortSet& p) {
      p.reads<msg::StereoTargets>("targets", "rt/stereo/" + o.rig + "/targets", "state",
                                  "triangulated targets and the rig pose");
      p.writes<msg::StereoTargets>("fused", "rt/stereo/" + o.rig + "/fused", "state",
                                   "fused estimates per taken view");
      p.writes<ros_msg::PoseStamped>("goal", "rt/" + o.robot + "/goal_pose", "state",
                                     "the next view for the base");
      if (o.from_camera_info()) {
        p.reads<ros_msg::CameraInfo>("left_info", "rt/" + o.rig + "/left/camera_info", "latched",
                                     "left rectified calibration (the planner's intrinsics)");
        p.reads<ros_msg::CameraInfo>("right_info", "rt/" + o.rig + "/right/camera_info", "latched",
                                     "right rectified calibration (P[3] = -f b)");
      }
      if (o.with_pan()) {
        p.reads<ros_msg::PoseWithCovarianceStamped>("pose", "rt/" + o.robot + "/pose", "state",
                                                    "base pose (heading for the pan)");
        p.reads<msg::PanState>("pan_state", "rt/" + o.robot + "/pan/state", "state",
                               "pan joint angle");
        p.writes<msg::PanCommand>("pan_command", "rt/" + o.robot + "/pan/command", "command",
                                  "pan joint target");
      }
    });
  }

  explicit NbvPlannerComponent(runtime::Context& ctx)
      : ctx_(ctx),
        p_(ctx.options<Options>()),
        planner_(p_.planner(), stereo_rig_model(p_.stereo_rig())),
        calibration_(p_.calibration()),
        rig_(p_.stereo_rig()),
        fused_(ctx.publisher<msg::StereoTargets>("fused")),
        goal_(ctx.publisher<ros_msg::PoseStamped>("goal")) {
    ctx.subscribe<msg::StereoTargets>(
        "targets",
        [this](const msg::StereoTargets& m, const runtime::SampleMeta&) { on_targets(m); });
    if (p_.from_camera_info()) {
      ctx.subscribe<ros_msg::CameraInfo>(
          "left_info", [this](const ros_msg::CameraInfo& m, const runtime::SampleMeta&) {
            on_camera_info(m, false);
          });
      ctx.subscribe<ros_msg::CameraInfo>(
          "right_info", [this](const ros_msg::CameraInfo& m, const runtime::SampleMeta&) {
            on_camera_info(m, true);
          });
    }
    ctx.every(
        seconds_to_duration(0.05),
        [this] {
          if (stop_at_ && ctx_.clock().now() >= *stop_at_) {
            stop_at_.reset();
            ctx_.request_stop(stop_reason_);
          }
        },
        "end of run");
    if (p_.with_pan()) {
      pan_ = &ctx.publisher<msg::PanCommand>("pan_command");
      ctx.subscribe<ros_msg::PoseWithCovarianceStamped>(
          "pose", [this](const ros_msg::PoseWithCovarianceStamped& m, const runtime::SampleMeta&) {
            const auto& pp = m.pose.pose;
            const double yaw = dds::yaw_of(pp.orientation);
            if (std::isfinite(pp.position.x) && std::isfinite(pp.position.y) &&
                std::isfinite(yaw)) {
              base_ = Eigen::Vector3d(pp.position.x, pp.position.y, yaw);
            } else {
              ++ctx_.counter("base_pose_not_finite");
            }
          });
      ctx.subscribe<msg::PanState>("pan_state",
                                   [this](const msg::PanState& s, const runtime::SampleMeta&) {
                                     if (std::isfinite(s.angle_rad)) pan_angle_ = s.angle_rad;
                                   });
      ctx.every(
          seconds_to_duration(1.0 / p_.pan_rate_hz), [this] { command_pan(); }, "pan");
    }
  }

 private:
  void on_targets(const msg::StereoTargets& m) {
    ++ctx_.counter("views");
    const Eigen::Isometry3d T = dds::to_eigen(m.rig_pose);
    std::vector<ViewedTarget> seen;
    for (const auto& t : dds::as_span(m.targets)) {
      ViewedTarget v{std::string(dds::view(t.target_id)), t.kind, dds::to_eigen(t.position),
                     matrix3(t.covariance)};
      // The view's sensitivity to the common calibration error, from where the target was in
      // the rig (position_rig) and the rig's rotation; zero when no calibration σ is set.
      if (const auto l = stereo::calibration_sensitivity(dds::to_eigen(t.position_rig), rig_.f_px,
                                                         rig_.baseline_m, calibration_);
          l) {
        v.calibration_world = T.linear() * l.value;
      } else {
        ++ctx_.counter("calibration_sensitivity_" + std::string(stereo::to_string(l.error)));
      }
      seen.push_back(std::move(v));
    }
    const Time stamp = dds::from_msg_time(m.header.stamp);
    const auto it = planner_.on_view(seen, T, stamp);
    ctx_.counter("views_in_transit") = static_cast<double>(planner_.views_in_transit());
    ctx_.counter("views_skipped") = static_cast<double>(planner_.views_skipped());
    ctx_.counter("reinitialised") = static_cast<double>(planner_.reinitialised());
    for (const auto& [reason, n] : planner_.refused()) {
      ctx_.counter("refused_" + reason) = static_cast<double>(n);
      if (warned_.insert(reason).second) {
        ctx_.log().warn("observations refused: {}{}", reason,
                        reason == "calibration_exceeds_covariance"
                            ? " (the *_sigma_* calibration parameters exceed stereo_target's)"
                            : "");
      }
    }
    if (!it) return;
    ctx_.counter("iterations") = it->number;
    log_iteration(*it);
    publish_fused(*it, m);
    if (it->step && !it->step->converged) {
      send_goal(it->step->next_view, stamp);
    } else if (!it->step && !it->finished) {
      ++ctx_.counter("no_plan");
      ctx_.log().warn("view {}: no next view ({})", it->number, it->detail);
    }
    if (it->finished) {
      ctx_.log().info("NBV loop finished after {} views: {}", it->number, it->detail);
      // End the run a little later, so the last fused estimate reaches its readers first.
      if (p_.end_run) stop_at_ = ctx_.clock().now() + seconds_to_duration(0.2);
      stop_reason_ = "nbv_planner: " + it->detail;
    }
  }

  /// One side's camera_info, converted at once (dds::camera_model_from: the one conversion,
  /// validated). Both sides valid and a rectified pair (geometry::StereoPair, the ROS convention:
  /// the same f, cx, cy and size, right P[3] = -f b < 0) replace the rig's intrinsics; a side that
  /// is no camera model, or a pair that is no rectified pair, is refused (counted
  /// camera_info_invalid, its rules logged once per message text) and the intrinsics stay what
  /// they were.
  void on_camera_info(const ros_msg::CameraInfo& m, bool right) {
    const std::string scope = "nbv_planner." + p_.rig + ".camera_info";
    auto& slot = right ? right_info_ : left_info_;
    try {
      slot = dds::camera_model_from(m, scope + (right ? ".right" : ".left"));
    } catch (const std::exception& e) {
      slot.reset();
      refuse_camera_info(e.what());
      return;
    }
    if (!left_info_ || !right_info_) return;
    StereoRig next = rig_;
    try {
      geometry::StereoPair pair{*left_info_, *right_info_, std::nullopt};
      pair.validate(scope);
      const geometry::RectifiedStereo r = pair.rectified();
      next.f_px = r.f_px;
      next.cx_px = r.cx_px;
      next.cy_px = r.cy_px;
      next.width_px = r.width_px;
      next.height_px = r.height_px;
      next.baseline_m = r.baseline_m;
      next.validate();
      planner_.set_model(stereo_rig_model(next));
    } catch (const std::exception& e) {
      refuse_camera_info(e.what());
      return;
    }
    rig_ = std::move(next);
    ++ctx_.counter("camera_info_applied");
    ctx_.counter("intrinsics_f_px") = rig_.f_px;
    ctx_.counter("intrinsics_baseline_m") = rig_.baseline_m;
    ctx_.log().info(
        "intrinsics from camera_info: f {:.3f} px, cx {:.3f}, cy {:.3f}, {}x{}, b {:.5f} m",
        rig_.f_px, rig_.cx_px, rig_.cy_px, rig_.width_px, rig_.height_px, rig_.baseline_m);
  }

  void refuse_camera_info(const std::string& why) {
    ++ctx_.counter("camera_info_invalid");
    if (warned_info_.insert(why).second) {
      ctx_.log().warn("camera_info refused, the planner keeps its intrinsics (f {} px, b {} m): {}",
                      rig_.f_px, rig_.baseline_m, why);
    }
  }

  /// One line per taken view: where it was taken, what was fused, and the step planned from it.
  void log_iteration(const Iteration& it) {
    int fused = 0;
    for (const auto& t : it.targets) fused += accepted(t.result) ? 1 : 0;
    const Eigen::Vector3d c = it.T_world_rig.translation();
    std::string plan = it.detail;
    if (it.step) {
      const Eigen::Vector3d n = it.step->next_view.translation();
      plan = it.step->converged
                 ? "converged (" + it.step->detail + ")"
                 : fmt::format(
                       "next ({:.3f}, {:.3f}, {:.3f}) m look {:.1f} deg, U {:.3g} -> {:.3g} "
                       "m^2, step {:.3g}",
                       n.x(), n.y(), n.z(), rad_to_deg(look_yaw(it.step->next_view)),
                       it.step->objective_before_m2, it.step->objective_after_m2,
                       it.step->step_fraction);
    }
    // The targets not simply fused: refused (reason, d² against the estimate) or restarted.
    std::string others;
    for (const auto& t : it.targets) {
      if (t.result == UpdateResult::kFused || t.result == UpdateResult::kInitialised) continue;
      others += fmt::format("{}{} {} (d2 {:.1f})", others.empty() ? " [" : ", ", t.id,
                            to_string(t.result), t.mahalanobis_sq);
    }
    if (!others.empty()) others += "]";
    ctx_.log().info("view {} at ({:.3f}, {:.3f}, {:.3f}) m look {:.1f} deg{}: fused {} of {}{}; {}",
                    it.number, c.x(), c.y(), c.z(), rad_to_deg(look_yaw(it.T_world_rig)),
                    it.arrived ? "" : " (arrive timeout)", fused, it.targets.size(), others, plan);
  }

  void publish_fused(const Iteration& it, const msg::StereoTargets& in) {
    dds::Sample<msg::StereoTargets> s;
    dds::fill_header(s->header, it.stamp, static_cast<std::uint32_t>(it.number), "world");
    dds::set_string(s->rig, p_.rig);
    s->observation_seq = in.header.seq;
    s->rig_pose = in.rig_pose;
    for (int i = 0; i < 36; ++i) s->rig_pose_covariance[i] = in.rig_pose_covariance[i];
    s->pose_stamp = in.pose_stamp;
    std::vector<const TargetOutcome*> fused, refused;
    for (const auto& t : it.targets) (accepted(t.result) ? fused : refused).push_back(&t);
    auto* out = dds::resize_sequence(s->targets, static_cast<std::uint32_t>(fused.size()));
    for (std::size_t i = 0; i < fused.size(); ++i) {
      const auto& t = *fused[i];
      dds::fill_header(out[i].header, it.stamp, static_cast<std::uint32_t>(it.number), "world");
      dds::set_string(out[i].target_id, t.id);
      out[i].kind = t.kind;
      out[i].position = dds::to_point(t.fused_world_m);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) out[i].covariance[3 * r + c] = t.fused_covariance_m2(r, c);
    }
    auto* rej = dds::resize_sequence(s->rejected, static_cast<std::uint32_t>(refused.size()));
    for (std::size_t i = 0; i < refused.size(); ++i) {
      dds::set_string(rej[i], refused[i]->id + ": " + to_string(refused[i]->result));
    }
    fused_.publish(*s);
  }

  /// The planned view as a base goal (realise.hpp).
  void send_goal(const Eigen::Isometry3d& view, Time stamp) {
    const double look = look_yaw(view);
    const double mount_yaw = deg_to_rad(p_.mount_yaw_deg);
    const Eigen::Vector3d c = view.translation();
    dds::Sample<ros_msg::PoseStamped> s;
    dds::fill_header(s->header, stamp, "world");
    if (p_.holonomic()) {
      const BodyGoal g = holonomic_goal(c.x(), c.y(), c.z(), look, mount_yaw, p_.mount_height_m);
      s->pose = dds::planar_pose(g.x_m, g.y_m, g.yaw_rad);
      s->pose.position.z = g.lift_m;
    } else {
      // create: the heading that points the fixed rig along the look; create_pan: the pan does
      // the looking, the heading at the goal is free (goto_controller with align_yaw: false).
      s->pose = dds::planar_pose(c.x(), c.y(), wrap_angle(look - mount_yaw));
    }
    goal_.publish(*s);
    ++ctx_.counter("goals");
  }

  /// create_pan: on the way, the pan keeps the targets centred in both images from where the rig
  /// is (image_centring_yaw); within
  /// arrive_position_m of the view, it looks along the view.
  void command_pan() {
    if (!base_ || !pan_angle_) return;
    const auto planned = planner_.planned_targets();
    if (planned.empty()) return;
    const Eigen::Vector3d rig(base_->x(), base_->y(), p_.mount_height_m);
    double look = image_centring_yaw(rig_, planned, rig);
    if (const auto& v = planner_.planned_view();
        v && (v->translation().head<2>() - rig.head<2>()).norm() <= p_.arrive_position_m) {
      look = look_yaw(*v);
    }
    const auto pan = pan_for_look(look, base_->z(), deg_to_rad(p_.mount_yaw_deg), *pan_angle_,
                                  deg_to_rad(p_.pan_min_deg), deg_to_rad(p_.pan_max_deg));
    if (!pan) {
      ++ctx_.counter("pan_out_of_limits");
      return;
    }
    dds::Sample<msg::PanCommand> s;
    dds::fill_header(s->header, ctx_.clock().now(), pan_->next_seq(), p_.robot + "/pan");
    s->angle_rad = *pan;
    s->max_speed_rad_s = deg_to_rad(p_.pan_speed_deg_s);
    pan_->publish(*s);
  }

  runtime::Context& ctx_;
  const Options& p_;
  Planner planner_;
  stereo::CalibrationUncertainty calibration_;
  StereoRig rig_;  // the intrinsics in use (parameters, then camera_info), and the pan's centring
  std::optional<geometry::CameraModel> left_info_, right_info_;  // the latest valid of each side
  std::set<std::string> warned_info_;  // camera_info refusals already logged
  std::set<std::string> warned_;       // refusal reasons already logged
  runtime::Publisher<msg::StereoTargets>& fused_;
  runtime::Publisher<ros_msg::PoseStamped>& goal_;
  runtime::Publisher<msg::PanCommand>* pan_ = nullptr;
  std::optional<Eigen::Vector3d> base_;  // x, y, yaw
  std::optional<double> pan_angle_;
  std::optional<Time> stop_at_;
  std::string stop_reason_;
};

}  // namespace
}  // namespace encircle::nbv

ENCIRCLE_REGISTER_COMPONENT(nbv_planner, encircle::nbv::NbvPlannerComponent)
