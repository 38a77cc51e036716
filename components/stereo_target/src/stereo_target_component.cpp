// stereo_target component: seed 001 §8–9 on topics.
//   source: images (detection from a rectified pair)
//     reads  rt/<rig>/left/image/compressed   CompressedImage (sensor_stream), rectified
//     reads  rt/<rig>/right/image/compressed  CompressedImage (sensor_stream), rectified
//     reads  rt/<rig>/left/camera_info        CameraInfo (latched): P gives f, cx, cy
//     reads  rt/<rig>/right/camera_info       CameraInfo (latched): P[3] = −f·b
//     writes rt/stereo/<rig>/observations     encircle::msg::StereoObservations (state)
//   source: observations (e.g. simulation's stereo_projector)
//     reads  rt/stereo/<rig>/observations      encircle::msg::StereoObservations (state)
//   both
//     reads  rt/<rig>/camera/pose              PoseWithCovarianceStamped (state): the rig's pose
//                                              (or a body carrying it: pose_offset)
//     writes rt/stereo/<rig>/targets           encircle::msg::StereoTargets (state)
//     writes rt/stereo/<rig>/target            encircle::msg::StereoTarget (state), one per target
// Bad input is counted and skipped (docs/topics.md "Bad input on the status"): pairs whose stamps
// differ beyond stamp_tolerance_s, pairs of different sizes or not of the camera_info's size,
// undecodable images, pairs before a valid camera_info, pairs without a pose within
// pose_max_gap_s, non-finite poses, observations that triangulate to no target (by reason).
// No detection is a status: the observations list not_detected, the targets come out empty.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "encircle/camera/jpeg.hpp"
#include "encircle/core/check.hpp"
#include "encircle/dds/camera_info.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/geometry/stereo_pair.hpp"
#include "encircle/geometry/transform.hpp"
#include "encircle/runtime/registry.hpp"
#include "encircle/stereo_target/detector.hpp"
#include "encircle/stereo_target/pair_targets.hpp"
#include "encircle/stereo_target/pose_history.hpp"

namespace encircle::stereo_target {
namespace {

/// Detection noise of one kind on the observations: σ_d = √(σ₀² + (k·size_px)²) per image
/// coordinate (stereo::DetectionNoise with f·size/z = the measured apparent size).
struct KindNoise {
  double sigma_px = 0.0;
  double size_fraction = 0.0;
  double correlation = 0.0;
  double sigma_at(double size_px) const {
    const double a = size_fraction * size_px;
    return std::sqrt(sigma_px * sigma_px + a * a);
  }
};

struct Params {
  std::string rig = "stereo";
  std::string source = "images";
  // Topics (empty: the defaults of the file brief, from `rig`).
  std::string left_image, right_image, left_info, right_info, observations, targets, target, pose;
  double stamp_tolerance_s = 0.002;
  double pose_max_gap_s = 0.05;
  std::vector<double>
      pose_offset;  // [x, y, z, roll, pitch, yaw] (m, rad): the rig in the pose's body
  bool use_pose_covariance = true;
  double pose_history_s = 2.0;
  double pose_wait_s = 0.05;
  // Detector.
  std::vector<std::string> balls{"ball/red", "ball/green", "ball/blue"};
  std::vector<std::vector<double>> ball_hsv{
      {170, 10, 120, 255, 60, 255}, {45, 80, 120, 255, 60, 255}, {105, 130, 120, 255, 60, 255}};
  double ball_diameter_m = 0.04;
  std::vector<double> marker_ids;  // integers (the parameter system has no list<int>)
  DetectorOptions det;
  KindNoise ball_noise{0.10, 0.0, 0.1};    // measured: docs/results.md, stereo_detection_noise
  KindNoise marker_noise{0.07, 0.0, 0.4};  // measured: docs/results.md, stereo_detection_noise
  TriangulationOptions tri;

  /// The detector's options with the balls of the parameters.
  DetectorOptions detector() const {
    DetectorOptions o = det;
    o.balls.clear();
    for (std::size_t i = 0; i < balls.size() && i < ball_hsv.size(); ++i) {
      const auto& h = ball_hsv[i];
      if (h.size() != 6) continue;
      o.balls.push_back({balls[i], {h[0], h[1], h[2], h[3], h[4], h[5]}, ball_diameter_m});
    }
    o.marker_ids.clear();
    for (double id : marker_ids) o.marker_ids.push_back(static_cast<int>(std::lround(id)));
    o.row_tolerance_px = tri.row_tolerance_px;
    o.min_disparity_px = tri.min_disparity_px;
    return o;
  }

  std::string topic(const std::string& set, const std::string& fallback) const {
    return set.empty() ? fallback : set;
  }

  void validate() const {
    OptionChecker c("stereo_target");
    c.require(!rig.empty(), "rig", "must not be empty");
    c.require(source == "images" || source == "observations", "source",
              "must be images or observations", "not \"" + source + "\"");
    c.ge("stamp_tolerance_s", stamp_tolerance_s, 0.0);
    c.gt("pose_max_gap_s", pose_max_gap_s, 0.0);
    c.gt("pose_history_s", pose_history_s, 0.0);
    c.ge("pose_wait_s", pose_wait_s, 0.0);
    c.require(pose_offset.empty() || pose_offset.size() == 6, "pose_offset",
              "must be empty or [x, y, z, roll, pitch, yaw] (m, rad)",
              "has " + std::to_string(pose_offset.size()) + " values");
    for (double v : pose_offset)
      c.require(std::isfinite(v), "pose_offset", "values must be finite");
    c.require(balls.size() == ball_hsv.size(), "ball_hsv",
              "one [hue_low, hue_high, sat_low, sat_high, value_low, value_high] per ball",
              std::to_string(ball_hsv.size()) + " entries for " + std::to_string(balls.size()) +
                  " balls");
    std::string bad_hsv;
    for (std::size_t i = 0; i < ball_hsv.size(); ++i) {
      if (ball_hsv[i].size() != 6) bad_hsv += (bad_hsv.empty() ? "" : ", ") + std::to_string(i);
    }
    c.require(bad_hsv.empty(), "ball_hsv", "each entry has 6 values", "not entry " + bad_hsv);
    std::string bad_ids;
    for (std::size_t i = 0; i < marker_ids.size(); ++i) {
      if (!(std::isfinite(marker_ids[i]) && marker_ids[i] == std::round(marker_ids[i]) &&
            marker_ids[i] >= 0 && marker_ids[i] < 1e6))
        bad_ids += (bad_ids.empty() ? "" : ", ") + std::to_string(i);
    }
    c.require(bad_ids.empty(), "marker_ids", "each must be a non-negative integer (< 1e6)",
              "not element " + bad_ids);
    for (const auto* n : {&ball_noise, &marker_noise}) {
      const std::string k = n == &ball_noise ? "ball" : "marker";
      c.ge(k + "_detection_sigma_px", n->sigma_px, 0.0);
      c.ge(k + "_detection_size_fraction", n->size_fraction, 0.0);
      c.in(k + "_detection_correlation", n->correlation, -1.0, 1.0);
    }
    c.nested([&] { tri.validate(); });
    c.nested([&] { detector().validate(); });
    c.throw_if_any();
  }
};

// The rectified intrinsics of the pair from its two CameraInfo (geometry::StereoPair::rectified).
struct PairIntrinsics {
  double f = 0, cx = 0, cy = 0, b = 0;
  std::uint32_t width = 0, height = 0;
};

struct Image {
  Time stamp;
  std::vector<std::uint8_t> bytes;
};

// One pair's observations waiting for the pose of its stamp.
struct PendingPair {
  Time stamp;
  Time arrived;  // on the component's clock
  std::uint32_t seq = 0;
  double f = 0, cx = 0, cy = 0, b = 0, quantization_sigma_px = 0;
  std::vector<PairObservation> observations;
};

class StereoTargetComponent : public runtime::Component {
 public:
  using Options = Params;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc(
        "targets in a rectified stereo pair (seed 001 §8-9): coloured balls by HSV + Hough "
        "circles, ArUco "
        "markers, same-row correspondence, triangulation with the full covariance (quantization, "
        "detection, calibration, pose) in world");
    d.param("rig", &Params::rig, "", "rig name (topics rt/<rig>/..., rt/stereo/<rig>/...)");
    d.param("source", &Params::source, "",
            "images: detect in the rectified pair; observations: triangulate "
            "rt/stereo/<rig>/observations (e.g. simulation's stereo_projector)")
        .choices({"images", "observations"});
    d.param("left_image", &Params::left_image, "",
            "left rectified image topic (default rt/<rig>/left/image/compressed)");
    d.param("right_image", &Params::right_image, "",
            "right rectified image topic (default rt/<rig>/right/image/compressed)");
    d.param("left_info", &Params::left_info, "",
            "left camera_info topic (default rt/<rig>/left/camera_info)");
    d.param("right_info", &Params::right_info, "",
            "right camera_info topic (default rt/<rig>/right/camera_info)");
    d.param("observations", &Params::observations, "",
            "observations topic (default rt/stereo/<rig>/observations)");
    d.param("targets", &Params::targets, "", "targets topic (default rt/stereo/<rig>/targets)");
    d.param("target", &Params::target, "", "per-target topic (default rt/stereo/<rig>/target)");
    d.param("pose", &Params::pose, "",
            "rig pose topic, PoseWithCovarianceStamped in world (default rt/<rig>/camera/pose)");
    d.param("stamp_tolerance_s", &Params::stamp_tolerance_s, "s",
            "left/right stamps may differ this much");
    d.param("pose_max_gap_s", &Params::pose_max_gap_s, "s",
            "the pose used is at most this far from the pair's stamp");
    d.param("pose_history_s", &Params::pose_history_s, "s", "poses kept for the lookup");
    d.param("pose_wait_s", &Params::pose_wait_s, "s",
            "a pair waits this long for a pose at or after its stamp (then the nearest within "
            "pose_max_gap_s)");
    d.param("pose_offset", &Params::pose_offset, "m, rad",
            "[x, y, z, roll, pitch, yaw] of the rig frame in the pose's body (hand-eye; empty: the "
            "pose is the rig's)");
    d.param(
        "use_pose_covariance", &Params::use_pose_covariance, "",
        "take the pose noise from the pose messages (world axes) when non-zero, else pose_*_sigma");
    d.param("balls", &Params::balls, "", "ball target ids, one per colour")
        .validated_as("balls.id");
    d.param("ball_hsv", &Params::ball_hsv, "OpenCV HSV",
            "per ball [hue_low, hue_high, sat_low, sat_high, value_low, value_high] (hue 0-180; "
            "low > high wraps)")
        .validated_as("balls.hsv");
    d.param("ball_diameter_m", &Params::ball_diameter_m, "m", "ball diameter (table tennis: 0.04)")
        .validated_as("balls.diameter_m");
    d.param("markers", &Params::det, &DetectorOptions::markers, "", "detect ArUco markers");
    d.param("marker_dictionary", &Params::det, &DetectorOptions::marker_dictionary, "",
            "cv::aruco predefined dictionary");
    d.param("marker_ids", &Params::marker_ids, "", "expected marker ids (empty: any)");
    d.param("marker_side_m", &Params::det, &DetectorOptions::marker_side_m, "m",
            "printed side of the black square");
    d.param("marker_min_side_px", &Params::det, &DetectorOptions::marker_min_side_px, "px",
            "smallest marker side looked for (a 4x4 marker needs ~2 px per cell)");
    d.param("marker_search_margin_px", &Params::det, &DetectorOptions::marker_search_margin_px,
            "px",
            "with marker_ids: search the left image first around the previous pair's markers, "
            "grown by their side and this (0: always the whole image)");
    d.param("marker_threshold_window_min_px", &Params::det,
            &DetectorOptions::marker_threshold_window_min_px, "px",
            "smallest cv::aruco adaptive-threshold window (adaptiveThreshWinSizeMin)");
    d.param("marker_threshold_window_max_px", &Params::det,
            &DetectorOptions::marker_threshold_window_max_px, "px",
            "largest window (adaptiveThreshWinSizeMax; = min: one pass, the fastest)");
    d.param("marker_threshold_window_step_px", &Params::det,
            &DetectorOptions::marker_threshold_window_step_px, "px",
            "window step (adaptiveThreshWinSizeStep)");
    d.param("min_area_px", &Params::det, &DetectorOptions::min_area_px, "px", "smallest ball blob");
    d.param("hough_perfectness", &Params::det, &DetectorOptions::hough_perfectness, "1",
            "Hough votes the centre needs, fraction of the circle's 2 pi r");
    d.param("perspective_correction", &Params::det, &DetectorOptions::perspective_correction, "",
            "ball centre: the sphere's centre, not the ellipse's");
    d.param("max_disparity_px", &Params::det, &DetectorOptions::max_disparity_px, "px",
            "nearest target's disparity");
    d.param("row_tolerance_px", &Params::tri, &TriangulationOptions::row_tolerance_px, "px",
            "|y_L - y_R| of a match (the calibration's row alignment)");
    d.param("min_disparity_px", &Params::tri, &TriangulationOptions::min_disparity_px, "px",
            "smaller disparities give no target");
    d.param_at<double>(
        "ball_detection_sigma_px", [](Params& p) -> double& { return p.ball_noise.sigma_px; }, "px",
        "ball detection noise per coordinate, constant part");
    d.param_at<double>(
        "ball_detection_size_fraction",
        [](Params& p) -> double& { return p.ball_noise.size_fraction; }, "1",
        "ball detection noise per px of apparent diameter");
    d.param_at<double>(
        "ball_detection_correlation", [](Params& p) -> double& { return p.ball_noise.correlation; },
        "1", "correlation of the left and right ball detection errors");
    d.param_at<double>(
        "marker_detection_sigma_px", [](Params& p) -> double& { return p.marker_noise.sigma_px; },
        "px", "marker centre noise per coordinate, constant part");
    d.param_at<double>(
        "marker_detection_size_fraction",
        [](Params& p) -> double& { return p.marker_noise.size_fraction; }, "1",
        "marker centre noise per px of apparent side");
    d.param_at<double>(
        "marker_detection_correlation",
        [](Params& p) -> double& { return p.marker_noise.correlation; }, "1",
        "correlation of the left and right marker centre errors");
    d.param_at<double>(
        "pose_position_sigma_m",
        [](Params& p) -> double& { return p.tri.covariance.pose_position_sigma_m; }, "m",
        "rig position noise per axis (without pose covariance)");
    d.param_at<double>(
        "pose_orientation_sigma_rad",
        [](Params& p) -> double& { return p.tri.covariance.pose_orientation_sigma_rad; }, "rad",
        "rig orientation noise per axis (without pose covariance)");
    d.param_at<double>(
        "baseline_sigma_m",
        [](Params& p) -> double& { return p.tri.covariance.calibration.baseline_sigma_m; }, "m",
        "calibration: baseline uncertainty");
    d.param_at<double>(
        "focal_sigma_px",
        [](Params& p) -> double& { return p.tri.covariance.calibration.focal_sigma_px; }, "px",
        "calibration: rectified focal length uncertainty");
    d.param_at<double>(
        "disparity_offset_sigma_px",
        [](Params& p) -> double& { return p.tri.covariance.calibration.disparity_offset_sigma_px; },
        "px", "calibration: disparity offset (relative rotation about the vertical)");
    d.param_at<double>(
        "row_alignment_sigma_px",
        [](Params& p) -> double& { return p.tri.covariance.calibration.row_alignment_sigma_px; },
        "px", "calibration: residual row misalignment");
    d.param_at<double>(
        "principal_point_sigma_px",
        [](Params& p) -> double& { return p.tri.covariance.calibration.principal_point_sigma_px; },
        "px", "calibration: cx, cy uncertainty");
    d.ports([](const Options& o, runtime::PortSet& p) {
      const std::string r = o.rig;
      if (o.source == "images") {
        p.reads<ros_msg::CompressedImage>(
            "left_image", o.topic(o.left_image, "rt/" + r + "/left/image/compressed"),
            "sensor_stream", "left rectified image");
        p.reads<ros_msg::CompressedImage>(
            "right_image", o.topic(o.right_image, "rt/" + r + "/right/image/compressed"),
            "sensor_stream", "right rectified image");
        p.reads<ros_msg::CameraInfo>("left_info",
                                     o.topic(o.left_info, "rt/" + r + "/left/camera_info"),
                                     "latched", "left rectified calibration");
        p.reads<ros_msg::CameraInfo>("right_info",
                                     o.topic(o.right_info, "rt/" + r + "/right/camera_info"),
                                     "latched", "right rectified calibration (P[3] = -f b)");
        p.writes<msg::StereoObservations>(
            "observations", o.topic(o.observations, "rt/stereo/" + r + "/observations"), "state",
            "targets found in both images");
      } else {
        p.reads<msg::StereoObservations>(
            "observations", o.topic(o.observations, "rt/stereo/" + r + "/observations"), "state",
            "targets found in both images");
      }
      p.reads<ros_msg::PoseWithCovarianceStamped>(
          "pose", o.topic(o.pose, "rt/" + r + "/camera/pose"), "state", "rig pose in world");
      p.writes<msg::StereoTargets>("targets", o.topic(o.targets, "rt/stereo/" + r + "/targets"),
                                   "state", "triangulated targets of each pair");
      p.writes<msg::StereoTarget>("target", o.topic(o.target, "rt/stereo/" + r + "/target"),
                                  "state", "one sample per triangulated target");
    });
  }

  explicit StereoTargetComponent(runtime::Context& ctx)
      : ctx_(ctx),
        o_(ctx.options<Options>()),
        T_body_rig_(geometry::isometry_from_xyz_rpy(o_.pose_offset, "pose_offset")),
        poses_(seconds_to_duration(o_.pose_history_s)),
        targets_pub_(ctx.publisher<msg::StereoTargets>("targets")),
        target_pub_(ctx.publisher<msg::StereoTarget>("target")) {
    if (o_.source == "images") {
      detector_.emplace(o_.detector());
      obs_pub_ = &ctx.publisher<msg::StereoObservations>("observations");
      ctx.subscribe<ros_msg::CameraInfo>(
          "left_info", [this](const ros_msg::CameraInfo& m, const runtime::SampleMeta&) {
            left_info_ = model_of(m, "left");
            update_intrinsics();
          });
      ctx.subscribe<ros_msg::CameraInfo>(
          "right_info", [this](const ros_msg::CameraInfo& m, const runtime::SampleMeta&) {
            right_info_ = model_of(m, "right");
            update_intrinsics();
          });
      ctx.subscribe<ros_msg::CompressedImage>(
          "left_image", [this](const ros_msg::CompressedImage& m, const runtime::SampleMeta&) {
            on_image(m, left_);
          });
      ctx.subscribe<ros_msg::CompressedImage>(
          "right_image", [this](const ros_msg::CompressedImage& m, const runtime::SampleMeta&) {
            on_image(m, right_);
          });
    } else {
      ctx.subscribe<msg::StereoObservations>(
          "observations",
          [this](const msg::StereoObservations& m, const runtime::SampleMeta&) { triangulate(m); });
    }
    ctx.subscribe<ros_msg::PoseWithCovarianceStamped>(
        "pose", [this](const ros_msg::PoseWithCovarianceStamped& m, const runtime::SampleMeta&) {
          on_pose(m);
        });
    ctx.every(
        std::chrono::milliseconds(10), [this] { flush(); }, "pose_wait");
  }

 private:
  // The camera model of one CameraInfo (dds::camera_model_from: the one conversion, validated);
  // nullopt, counted and logged, when it is not one.
  std::optional<geometry::CameraModel> model_of(const ros_msg::CameraInfo& m, const char* side) {
    try {
      return dds::camera_model_from(m, "stereo_target." + o_.rig + "." + side + "_info");
    } catch (const std::exception& e) {
      ++ctx_.counter("camera_info_invalid");
      ctx_.log().warn("{}", e.what());
      intrinsics_.reset();
      return std::nullopt;
    }
  }

  // The pair's rectified intrinsics through geometry::StereoPair (the ROS stereo convention:
  // both P share f, cx, cy; the right P[3] = -f b < 0; the same size); a pair that breaks a rule
  // is counted and its message logged once.
  void update_intrinsics() {
    if (!left_info_ || !right_info_) return;
    geometry::StereoPair pair{*left_info_, *right_info_, std::nullopt};
    try {
      pair.validate("stereo_target." + o_.rig + ".camera_info");
    } catch (const InvalidArgument& e) {
      ++ctx_.counter("camera_info_invalid");
      if (!warned_info_) {
        warned_info_ = true;
        ctx_.log().warn(
            "stereo_target {}: camera_info of the pair is not a rectified pair; pairs are skipped "
            "until it is: {}",
            o_.rig, e.what());
      }
      intrinsics_.reset();
      return;
    }
    const geometry::RectifiedStereo r = pair.rectified();
    intrinsics_ = PairIntrinsics{r.f_px,
                                 r.cx_px,
                                 r.cy_px,
                                 r.baseline_m,
                                 static_cast<std::uint32_t>(r.width_px),
                                 static_cast<std::uint32_t>(r.height_px)};
  }

  void on_image(const ros_msg::CompressedImage& m, std::optional<Image>& slot) {
    const auto data = dds::as_span(m.data);
    slot = Image{dds::from_msg_time(m.header.stamp),
                 std::vector<std::uint8_t>(data.begin(), data.end())};
    if (!left_ || !right_) return;
    const Duration dt = left_->stamp - right_->stamp;
    if (std::abs(to_seconds(dt)) > o_.stamp_tolerance_s) {
      // Beyond tolerance: the older image can no longer be paired.
      ++ctx_.counter("pairs_stamp_mismatch");
      (dt < Duration::zero() ? left_ : right_).reset();
      return;
    }
    Image l = std::move(*left_), r = std::move(*right_);
    left_.reset();
    right_.reset();
    process_pair(l, r);
  }

  void process_pair(const Image& l, const Image& r) {
    ++ctx_.counter("pairs");
    if (!intrinsics_) {
      ++ctx_.counter("pairs_without_camera_info");
      return;
    }
    const auto& in = *intrinsics_;
    cv::Mat left, right;
    try {
      // Each image's declared size is checked against the camera_info before it is decoded.
      left = camera::decode_image(l.bytes, static_cast<int>(in.width), static_cast<int>(in.height));
      right =
          camera::decode_image(r.bytes, static_cast<int>(in.width), static_cast<int>(in.height));
    } catch (const camera::ImageSizeError&) {
      ++ctx_.counter("pairs_size_mismatch");
      return;
    } catch (const std::exception&) {
      ++ctx_.counter("images_undecodable");
      return;
    }
    const PairResult res = detector_->detect(left, right, PrincipalPoint{in.f, in.cx, in.cy});
    dds::Sample<msg::StereoObservations> s;
    dds::fill_header(s->header, l.stamp, obs_pub_->next_seq(), o_.rig + "/rig");
    dds::set_string(s->rig, o_.rig);
    s->f_px = in.f;
    s->cx_px = in.cx;
    s->cy_px = in.cy;
    s->baseline_m = in.b;
    s->width = in.width;
    s->height = in.height;
    s->quantization_sigma_px = 0.0;  // sub-pixel detector: its error is the detection noise
    auto* obs =
        dds::resize_sequence(s->observations, static_cast<std::uint32_t>(res.matched.size()));
    for (std::size_t i = 0; i < res.matched.size(); ++i) {
      const auto& m = res.matched[i];
      const KindNoise& n = m.kind == stereo::TargetKind::kBall ? o_.ball_noise : o_.marker_noise;
      dds::set_string(obs[i].target_id, m.id);
      obs[i].kind = static_cast<std::uint8_t>(m.kind);
      obs[i].left_px = {m.left_px.x(), m.left_px.y(), 0.0};
      obs[i].right_px = {m.right_px.x(), m.right_px.y(), 0.0};
      obs[i].detection_sigma_px = n.sigma_at(m.size_px);
      obs[i].detection_correlation = n.correlation;
      obs[i].size_px = m.size_px;
    }
    auto* nd =
        dds::resize_sequence(s->not_detected, static_cast<std::uint32_t>(res.not_detected.size()));
    for (std::size_t i = 0; i < res.not_detected.size(); ++i)
      dds::set_string(nd[i], res.not_detected[i]);
    s->unmatched = static_cast<std::uint32_t>(res.unmatched);
    s->processing_ms = res.processing_ms;
    obs_pub_->publish(*s);
    ctx_.counter("detect_ms") = res.processing_ms;
    // Over the run: the mean and the worst pair (detect_ms is the last one).
    ++detected_pairs_;
    detect_ms_sum_ += res.processing_ms;
    ctx_.counter("detect_ms_mean") = detect_ms_sum_ / static_cast<double>(detected_pairs_);
    double& worst = ctx_.counter("detect_ms_max");
    worst = std::max(worst, res.processing_ms);
    ctx_.counter("not_detected") += static_cast<double>(res.not_detected.size());
    ctx_.counter("unmatched") += res.unmatched;
    triangulate(*s);
  }

  void on_pose(const ros_msg::PoseWithCovarianceStamped& m) {
    const auto& pp = m.pose.pose;
    const Eigen::Quaterniond q(pp.orientation.w, pp.orientation.x, pp.orientation.y,
                               pp.orientation.z);
    const Eigen::Vector3d c(pp.position.x, pp.position.y, pp.position.z);
    stereo::PoseCovariance cov;
    for (int i = 0; i < 36; ++i) cov(i / 6, i % 6) = m.pose.covariance[i];
    if (!c.allFinite() || !q.coeffs().allFinite() || std::abs(q.norm() - 1.0) > 1e-3 ||
        !cov.allFinite()) {
      ++ctx_.counter("poses_invalid");
      return;
    }
    Eigen::Isometry3d T_world_body = Eigen::Isometry3d::Identity();
    T_world_body.linear() = q.normalized().toRotationMatrix();
    T_world_body.translation() = c;
    RigPose p;
    p.stamp = dds::from_msg_time(m.header.stamp);
    p.T_world_rig = T_world_body * T_body_rig_;
    if (o_.use_pose_covariance && cov.cwiseAbs().maxCoeff() > 0.0) {
      p.covariance_rig = stereo::rig_pose_covariance_from_world(cov, p.T_world_rig, c);
    } else {
      p.covariance_rig = o_.tri.covariance.pose_covariance();
    }
    poses_.add(p);
    flush();
  }

  // Queues one pair's observations until the pose of its stamp is known (a pose at or after it,
  // or pose_wait_s on the component's clock): images and poses come on different topics.
  void triangulate(const msg::StereoObservations& m) {
    ++ctx_.counter("observations");
    PendingPair p;
    p.stamp = dds::from_msg_time(m.header.stamp);
    p.arrived = ctx_.clock().now();
    p.seq = m.header.seq;
    p.f = m.f_px;
    p.cx = m.cx_px;
    p.cy = m.cy_px;
    p.b = m.baseline_m;
    p.quantization_sigma_px = m.quantization_sigma_px;
    for (const auto& o : dds::as_span(m.observations)) {
      PairObservation q;
      q.id = std::string(dds::view(o.target_id));
      q.kind = o.kind == encircle_msg_STEREO_MARKER ? stereo::TargetKind::kMarker
                                                    : stereo::TargetKind::kBall;
      q.left_px = Eigen::Vector2d(o.left_px.x, o.left_px.y);
      q.right_px = Eigen::Vector2d(o.right_px.x, o.right_px.y);
      q.detection_sigma_px = o.detection_sigma_px;
      q.detection_correlation = o.detection_correlation;
      q.size_px = o.size_px;
      p.observations.push_back(std::move(q));
    }
    pending_.push_back(std::move(p));
    flush();
  }

  void flush() {
    const Time now = ctx_.clock().now();
    const Duration wait = seconds_to_duration(o_.pose_wait_s);
    while (!pending_.empty()) {
      const PendingPair& p = pending_.front();
      if (!poses_.covers(p.stamp) && now - p.arrived < wait && pending_.size() <= kMaxPending)
        break;
      process(p);
      pending_.pop_front();
    }
  }

  void process(const PendingPair& m) {
    RigPose pose;
    const PoseLookup found = poses_.at(m.stamp, seconds_to_duration(o_.pose_max_gap_s), pose);
    if (found != PoseLookup::kOk) {
      ++ctx_.counter(std::string("pairs_") +
                     to_string(found));  // pairs_pose_missing, pairs_pose_too_old
      return;
    }
    const PairTargets res =
        triangulate_pair(m.observations, m.f, m.cx, m.cy, m.b, m.quantization_sigma_px, o_.tri,
                         pose.T_world_rig, pose.covariance_rig);
    const Time stamp = m.stamp;
    dds::Sample<msg::StereoTargets> s;
    dds::fill_header(s->header, stamp, targets_pub_.next_seq(), "world");
    dds::set_string(s->rig, o_.rig);
    s->observation_seq = m.seq;
    s->rig_pose = dds::to_pose(pose.T_world_rig);
    for (int i = 0; i < 36; ++i) s->rig_pose_covariance[i] = pose.covariance_rig(i / 6, i % 6);
    s->pose_stamp = dds::to_msg_time(pose.stamp);
    auto* out = dds::resize_sequence(s->targets, static_cast<std::uint32_t>(res.targets.size()));
    for (std::size_t i = 0; i < res.targets.size(); ++i) fill_target(out[i], res.targets[i], stamp);
    auto* rej = dds::resize_sequence(s->rejected, static_cast<std::uint32_t>(res.rejected.size()));
    for (std::size_t i = 0; i < res.rejected.size(); ++i) dds::set_string(rej[i], res.rejected[i]);
    targets_pub_.publish(*s);
    for (std::size_t i = 0; i < res.targets.size(); ++i) target_pub_.publish(out[i]);
    ctx_.counter("targets") += static_cast<double>(res.targets.size());
    for (const auto& [reason, n] : res.rejected_by_reason) ctx_.counter("rejected_" + reason) += n;
  }

  static void fill_target(msg::StereoTarget& t, const PairTarget& p, Time stamp) {
    dds::fill_header(t.header, stamp, 0, "world");
    dds::set_string(t.target_id, p.id);
    t.kind = static_cast<std::uint8_t>(p.kind);
    t.position = dds::to_point(p.target.p_world_m);
    t.position_rig = dds::to_point(p.target.p_rig_m);
    for (int i = 0; i < 9; ++i) {
      t.covariance[i] = p.target.covariance_world_m2(i / 3, i % 3);
      t.covariance_rig[i] = p.target.covariance_rig_m2(i / 3, i % 3);
      t.quantization_covariance[i] = p.quantization_world_m2(i / 3, i % 3);
    }
    t.disparity_px = p.disparity_px;
    t.left_px = {p.observation->left_px.x(), p.observation->left_px.y(), 0.0};
    t.right_px = {p.observation->right_px.x(), p.observation->right_px.y(), 0.0};
    t.detection_sigma_px = p.observation->detection_sigma_px;
  }

  runtime::Context& ctx_;
  const Params& o_;
  Eigen::Isometry3d T_body_rig_;
  PoseHistory poses_;
  std::optional<StereoDetector> detector_;
  runtime::Publisher<msg::StereoObservations>* obs_pub_ = nullptr;
  runtime::Publisher<msg::StereoTargets>& targets_pub_;
  runtime::Publisher<msg::StereoTarget>& target_pub_;
  std::optional<geometry::CameraModel> left_info_, right_info_;
  std::optional<PairIntrinsics> intrinsics_;
  bool warned_info_ = false;
  std::uint64_t detected_pairs_ = 0;  // detect_ms_mean
  double detect_ms_sum_ = 0.0;
  std::optional<Image> left_, right_;
  static constexpr std::size_t kMaxPending = 16;  // pairs waiting for their pose
  std::deque<PendingPair> pending_;
};

}  // namespace
}  // namespace encircle::stereo_target

ENCIRCLE_REGISTER_COMPONENT(stereo_target, encircle::stereo_target::StereoTargetComponent)
