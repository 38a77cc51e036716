// stereo_projector component: seed 001 §11's simulated observations on topics.
//   reads  rt/sim/ground_truth             encircle::msg::GroundTruth (truth): the rig's true pose
//   writes rt/stereo/<rig>/observations    encircle::msg::StereoObservations (state)
// The true targets (fixed world positions, parameters) are projected into the rectified pair
// from the true pose of the rig (the camera_pose of ground-truth robot `robot`, with rig_offset)
// and rounded to pixel centres; stereo_target (source: observations) triangulates them with the
// same code as the detector's. Ground truth without the robot is counted (truth_without_robot).
#include <cmath>
#include <optional>
#include <random>

#include "encircle/core/check.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/geometry/transform.hpp"
#include "encircle/runtime/registry.hpp"
#include "encircle/stereo_projector/projector.hpp"

namespace encircle::stereo_projector {
namespace {

struct Params {
  std::string rig = "stereo";
  std::string robot;  // empty: rig
  std::vector<std::vector<double>> targets;
  std::vector<std::string> target_ids;
  std::vector<double> rig_offset;
  double period_s = 0.0;
  std::int64_t seed = 1;
  std::string output;
  ProjectorOptions proj;

  void validate() const {
    OptionChecker c("stereo_projector");
    c.require(!rig.empty(), "rig", "must not be empty");
    c.require(!targets.empty(), "targets", "needs at least one [x, y, z] (m, world)");
    std::string bad_targets;
    for (std::size_t i = 0; i < targets.size(); ++i) {
      bool finite = targets[i].size() == 3;
      for (double v : targets[i]) finite = finite && std::isfinite(v);
      if (!finite) bad_targets += (bad_targets.empty() ? "" : ", ") + std::to_string(i);
    }
    c.require(bad_targets.empty(), "targets",
              "each entry must be [x, y, z] of finite values (m, world)",
              "not entry " + bad_targets);
    c.require(target_ids.empty() || target_ids.size() == targets.size(), "target_ids",
              "must be empty (target/<i>) or give one id per target",
              std::to_string(target_ids.size()) + " ids for " + std::to_string(targets.size()) +
                  " targets");
    std::string empty_ids, repeated_ids;
    for (std::size_t i = 0; i < target_ids.size(); ++i) {
      if (target_ids[i].empty()) empty_ids += (empty_ids.empty() ? "" : ", ") + std::to_string(i);
      for (std::size_t j = 0; j < i; ++j) {
        if (!target_ids[i].empty() && target_ids[i] == target_ids[j]) {
          repeated_ids += (repeated_ids.empty() ? "\"" : ", \"") + target_ids[i] + "\"";
          break;
        }
      }
    }
    c.require(empty_ids.empty(), "target_ids", "no id may be empty",
              "element " + empty_ids + " is");
    c.require(repeated_ids.empty(), "target_ids", "no id may appear twice",
              "repeated: " + repeated_ids);
    c.require(rig_offset.empty() || rig_offset.size() == 6, "rig_offset",
              "must be empty or [x, y, z, roll, pitch, yaw] (m, rad)",
              "has " + std::to_string(rig_offset.size()) + " values");
    for (double v : rig_offset) c.require(std::isfinite(v), "rig_offset", "values must be finite");
    c.ge("period_s", period_s, 0.0);
    c.ge("seed", seed, std::int64_t{0});
    c.nested([&] { proj.validate(); });
    c.throw_if_any();
  }

  std::vector<TrueTarget> true_targets() const {
    std::vector<TrueTarget> out;
    for (std::size_t i = 0; i < targets.size(); ++i) {
      TrueTarget t;
      t.id = target_ids.empty() ? "target/" + std::to_string(i) : target_ids[i];
      t.kind =
          t.id.rfind("aruco/", 0) == 0 ? stereo::TargetKind::kMarker : stereo::TargetKind::kBall;
      t.p_world_m = Eigen::Vector3d(targets[i][0], targets[i][1], targets[i][2]);
      out.push_back(t);
    }
    return out;
  }
};

class StereoProjectorComponent : public runtime::Component {
 public:
  using Options = Params;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc(
        "seed 001 §11's simulated stereo observations: true targets projected into the rectified "
        "pair from the "
        "rig's true pose and rounded to pixel centres (quantization only), on the detector's "
        "observation topic");
    d.param("rig", &Params::rig, "", "rig name (output rt/stereo/<rig>/observations)");
    d.param("robot", &Params::robot, "",
            "ground-truth robot whose camera_pose carries the rig (default: rig)");
    d.param("targets", &Params::targets, "m", "true target positions [x, y, z] in world")
        .required();
    d.param("target_ids", &Params::target_ids, "",
            "target ids (\"aruco/<n>\" are markers; default target/<i>)");
    d.param(
        "rig_offset", &Params::rig_offset, "m, rad",
        "[x, y, z, roll, pitch, yaw] of the rig frame in the camera_pose frame (empty: the same)");
    d.param("period_s", &Params::period_s, "s",
            "observation period (0: every ground-truth sample)");
    d.param("seed", &Params::seed, "1", "seed of the detection noise");
    d.param("output", &Params::output, "",
            "observations topic (default rt/stereo/<rig>/observations)");
    d.param("f_px", &Params::proj, &ProjectorOptions::f_px, "px", "rectified focal length");
    d.param("cx_px", &Params::proj, &ProjectorOptions::cx_px, "px", "rectified principal point x");
    d.param("cy_px", &Params::proj, &ProjectorOptions::cy_px, "px", "rectified principal point y");
    d.param("baseline_m", &Params::proj, &ProjectorOptions::baseline_m, "m", "baseline");
    d.param("width", &Params::proj, &ProjectorOptions::width_px, "px", "image width")
        .validated_as("width_px");
    d.param("height", &Params::proj, &ProjectorOptions::height_px, "px", "image height")
        .validated_as("height_px");
    d.param("round_to_pixel", &Params::proj, &ProjectorOptions::round_to_pixel, "",
            "round to pixel centres (seed 001 §11: quantization)");
    d.param("detection_sigma_px", &Params::proj, &ProjectorOptions::detection_sigma_px, "px",
            "Gaussian noise per coordinate before rounding");
    d.param("min_depth_m", &Params::proj, &ProjectorOptions::min_depth_m, "m",
            "nearer targets are not seen");
    d.param("max_depth_m", &Params::proj, &ProjectorOptions::max_depth_m, "m",
            "farther targets are not seen");
    d.param("min_disparity_px", &Params::proj, &ProjectorOptions::min_disparity_px, "px",
            "smaller disparities are not seen");
    d.ports([](const Options& o, runtime::PortSet& p) {
      p.reads<msg::GroundTruth>("truth", "rt/sim/ground_truth", "truth", "true rig pose");
      p.writes<msg::StereoObservations>(
          "observations", o.output.empty() ? "rt/stereo/" + o.rig + "/observations" : o.output,
          "state", "projected targets, rounded to pixel centres");
    });
  }

  explicit StereoProjectorComponent(runtime::Context& ctx)
      : ctx_(ctx),
        o_(ctx.options<Options>()),
        robot_(o_.robot.empty() ? o_.rig : o_.robot),
        targets_(o_.true_targets()),
        T_camera_rig_(geometry::isometry_from_xyz_rpy(o_.rig_offset, "rig_offset")),
        rng_(static_cast<std::uint64_t>(o_.seed)),
        pub_(ctx.publisher<msg::StereoObservations>("observations")) {
    ctx.subscribe<msg::GroundTruth>(
        "truth", [this](const msg::GroundTruth& g, const runtime::SampleMeta&) { on_truth(g); });
  }

 private:
  void on_truth(const msg::GroundTruth& g) {
    const Time t = dds::from_msg_time(g.header.stamp);
    if (last_ && o_.period_s > 0 && t - *last_ < seconds_to_duration(o_.period_s)) return;
    std::optional<Eigen::Isometry3d> T_world_camera;
    for (const auto& r : dds::as_span(g.robots)) {
      if (dds::view(r.name) == robot_) T_world_camera = dds::to_eigen(r.camera_pose);
    }
    if (!T_world_camera) {
      ++ctx_.counter("truth_without_robot");
      return;
    }
    last_ = t;
    const Eigen::Isometry3d T_world_rig = *T_world_camera * T_camera_rig_;
    const Projection p = project_targets(targets_, T_world_rig, o_.proj, rng_);
    dds::Sample<msg::StereoObservations> s;
    dds::fill_header(s->header, t, pub_.next_seq(), o_.rig + "/rig");
    dds::set_string(s->rig, o_.rig);
    s->f_px = o_.proj.f_px;
    s->cx_px = o_.proj.cx_px;
    s->cy_px = o_.proj.cy_px;
    s->baseline_m = o_.proj.baseline_m;
    s->width = static_cast<std::uint32_t>(o_.proj.width_px);
    s->height = static_cast<std::uint32_t>(o_.proj.height_px);
    s->quantization_sigma_px = o_.proj.quantization_sigma_px();
    auto* obs = dds::resize_sequence(s->observations, static_cast<std::uint32_t>(p.seen.size()));
    for (std::size_t i = 0; i < p.seen.size(); ++i) {
      dds::set_string(obs[i].target_id, p.seen[i].id);
      obs[i].kind = static_cast<std::uint8_t>(p.seen[i].kind);
      obs[i].left_px = {p.seen[i].left_px.x(), p.seen[i].left_px.y(), 0.0};
      obs[i].right_px = {p.seen[i].right_px.x(), p.seen[i].right_px.y(), 0.0};
      obs[i].detection_sigma_px = o_.proj.detection_sigma_px;
      obs[i].detection_correlation = 0.0;
      obs[i].size_px = 0.0;
    }
    auto* nd = dds::resize_sequence(s->not_detected, static_cast<std::uint32_t>(p.not_seen.size()));
    for (std::size_t i = 0; i < p.not_seen.size(); ++i) dds::set_string(nd[i], p.not_seen[i]);
    s->unmatched = 0;
    s->processing_ms = 0.0;
    pub_.publish(*s);
    ++ctx_.counter("observations");
    ctx_.counter("not_seen") += static_cast<double>(p.not_seen.size());
  }

  runtime::Context& ctx_;
  const Params& o_;
  std::string robot_;
  std::vector<TrueTarget> targets_;
  Eigen::Isometry3d T_camera_rig_;
  std::mt19937_64 rng_;
  runtime::Publisher<msg::StereoObservations>& pub_;
  std::optional<Time> last_;
};

}  // namespace
}  // namespace encircle::stereo_projector

ENCIRCLE_REGISTER_COMPONENT(stereo_projector, encircle::stereo_projector::StereoProjectorComponent)
