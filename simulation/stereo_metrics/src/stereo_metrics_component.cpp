// stereo_metrics component: what a stereo NBV run is judged by (issue 11), from ground truth.
//   reads rt/stereo/<rig>/targets   encircle::msg::StereoTargets (state) — single views
//   reads rt/stereo/<rig>/fused     encircle::msg::StereoTargets (state) — nbv_planner's fused
//                                   estimates per iteration (observation_seq: the view fused)
//   reads rt/sim/ground_truth       encircle::msg::GroundTruth (truth) — the rig's true pose
//                                   (camera_pose of robot `robot`)
//   reads rt/sim/<rig>/targets_truth encircle::msg::StereoTargets (latched) — with truth: topic,
//                                   the true targets as the simulated world publishes them
//                                   (sim_stereo_camera); the rig's poses wait for them
// The true target positions are parameters (the same list the projector is given), or, with
// truth: topic, the world's own list (sim_stereo_camera's rendered balls and markers). At
// the end of the run (deactivate) it writes run_dir/summary.json and stereo_metrics.csv
// (stereo_metrics.hpp); the orbit's metrics component is a different one.
#include <cmath>
#include <optional>
#include <vector>

#include "encircle/core/check.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/runtime/registry.hpp"
#include "encircle/stereo_metrics/stereo_metrics.hpp"

namespace encircle::stereo_metrics {
namespace {

struct Params {
  std::string rig;
  std::string robot;  // empty: rig
  std::string truth = "params";
  std::string goals = "realistic";
  std::vector<std::vector<double>> targets;
  std::vector<std::string> target_ids;
  RigGeometry geometry;

  std::map<std::string, Eigen::Vector3d> truth_list() const {
    std::map<std::string, Eigen::Vector3d> t;
    for (std::size_t i = 0; i < targets.size() && i < target_ids.size(); ++i) {
      if (targets[i].size() == 3) t[target_ids[i]] = {targets[i][0], targets[i][1], targets[i][2]};
    }
    return t;
  }
  void validate() const {
    OptionChecker c("stereo_metrics");
    c.require(!rig.empty(), "rig", "must name the stereo rig");
    c.require(truth == "params" || truth == "topic", "truth", "must be params or topic");
    c.require(goals == "realistic" || goals == "quantization", "goals",
              "must be realistic or quantization", "not \"" + goals + "\"");
    c.require(truth == "topic" || !targets.empty(), "targets",
              "needs at least one [x, y, z] (m, world) with truth: params");
    c.require(targets.size() == target_ids.size(), "target_ids", "needs one id per target");
    for (const auto& t : targets) {
      bool ok = t.size() == 3;
      for (double v : t) ok = ok && std::isfinite(v);
      c.require(ok, "targets", "each entry is a finite [x_m, y_m, z_m]");
    }
    c.nested([&] { geometry.validate(); });
    c.throw_if_any();
  }
};

constexpr std::size_t kMaxPendingPoses = 100000;  // truth poses held for the true targets

Eigen::Matrix3d matrix3(const double (&m)[9]) {
  Eigen::Matrix3d out;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out(r, c) = m[3 * r + c];
  return out;
}

class StereoMetricsComponent : public runtime::Component {
 public:
  using Options = Params;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc(
        "stereo NBV run metrics from ground truth (issue 11): fused and single-view errors, NEES, "
        "targets in view, distances; writes summary.json and stereo_metrics.csv");
    d.param("rig", &Params::rig, "", "stereo rig name (rt/stereo/<rig>/...)").required();
    d.param("robot", &Params::robot, "", "ground-truth robot carrying the rig (default: rig)");
    d.param("truth", &Params::truth, "",
            "params: the true targets are `targets`; topic: rt/sim/<rig>/targets_truth (the "
            "simulated world's, e.g. sim_stereo_camera)");
    d.param("goals", &Params::goals, "",
            "which of issue 11's goals the run must meet (summary.json goals; encircle report "
            "--check): realistic or quantization (seed 001 §11: sub-mm within 20 views)");
    d.param("targets", &Params::targets, "m", "true target positions [[x, y, z], ...] (world)");
    d.param("target_ids", &Params::target_ids, "", "their ids, in order");
    d.param("f_px", &Params::geometry, &RigGeometry::f_px, "px", "rectified focal length");
    d.param("cx_px", &Params::geometry, &RigGeometry::cx_px, "px", "rectified principal point x");
    d.param("cy_px", &Params::geometry, &RigGeometry::cy_px, "px", "rectified principal point y");
    d.param("width_px", &Params::geometry, &RigGeometry::width_px, "px", "image width");
    d.param("height_px", &Params::geometry, &RigGeometry::height_px, "px", "image height");
    d.param("baseline_m", &Params::geometry, &RigGeometry::baseline_m, "m", "stereo baseline");
    d.ports([](const Options& o, runtime::PortSet& p) {
      p.reads<msg::StereoTargets>("targets", "rt/stereo/" + o.rig + "/targets", "state",
                                  "single-view triangulations");
      p.reads<msg::StereoTargets>("fused", "rt/stereo/" + o.rig + "/fused", "state",
                                  "fused estimates per NBV iteration");
      p.reads<msg::GroundTruth>("ground_truth", "rt/sim/ground_truth", "truth",
                                "simulation ground truth");
      if (o.truth == "topic") {
        p.reads<msg::StereoTargets>("targets_truth", "rt/sim/" + o.rig + "/targets_truth",
                                    "latched", "the true targets");
      }
    });
  }

  explicit StereoMetricsComponent(runtime::Context& ctx) : ctx_(ctx), p_(ctx.options<Options>()) {
    if (p_.truth == "params") {
      metrics_.emplace(p_.truth_list(), p_.geometry);
      metrics_->set_goals(p_.goals);
    }
    const std::string robot = p_.robot.empty() ? p_.rig : p_.robot;
    if (p_.truth == "topic") {
      ctx.subscribe<msg::StereoTargets>(
          "targets_truth", [this](const msg::StereoTargets& m, const runtime::SampleMeta&) {
            if (metrics_) return;  // the first list is the world's
            std::map<std::string, Eigen::Vector3d> truth;
            for (const auto& t : dds::as_span(m.targets)) {
              truth[std::string(dds::view(t.target_id))] = dds::to_eigen(t.position);
            }
            try {
              metrics_.emplace(std::move(truth), p_.geometry);
              metrics_->set_goals(p_.goals);
            } catch (const std::exception& e) {
              ++ctx_.counter("truth_invalid");
              ctx_.log().warn("stereo_metrics {}: {}", p_.rig, e.what());
              return;
            }
            for (const auto& T : pending_poses_) metrics_->add_truth_pose(T);
            pending_poses_.clear();
            ctx_.counter("targets") = static_cast<double>(dds::as_span(m.targets).size());
          });
    }
    ctx.subscribe<msg::StereoTargets>(
        "targets", [this](const msg::StereoTargets& m, const runtime::SampleMeta&) {
          if (!metrics_) {
            ++ctx_.counter("views_before_truth");
            return;
          }
          const Eigen::Isometry3d T = dds::to_eigen(m.rig_pose);
          for (const auto& t : dds::as_span(m.targets)) {
            metrics_->add_measurement(m.header.seq, std::string(dds::view(t.target_id)),
                                      dds::to_eigen(t.position), T);
          }
          ++ctx_.counter("views");
        });
    ctx.subscribe<msg::StereoTargets>(
        "fused", [this](const msg::StereoTargets& m, const runtime::SampleMeta&) {
          if (!metrics_) {
            ++ctx_.counter("iterations_before_truth");
            return;
          }
          std::vector<StereoRunMetrics::Fused> fused;
          for (const auto& t : dds::as_span(m.targets)) {
            fused.push_back({std::string(dds::view(t.target_id)), dds::to_eigen(t.position),
                             matrix3(t.covariance)});
          }
          metrics_->add_iteration(static_cast<int>(m.header.seq), m.observation_seq, fused);
          ++ctx_.counter("iterations");
        });
    ctx.subscribe<msg::GroundTruth>(
        "ground_truth", [this, robot](const msg::GroundTruth& g, const runtime::SampleMeta&) {
          for (const auto& r : dds::as_span(g.robots)) {
            if (dds::view(r.name) == robot) {
              if (metrics_) {
                metrics_->add_truth_pose(dds::to_eigen(r.camera_pose));
              } else if (pending_poses_.size() < kMaxPendingPoses) {
                pending_poses_.push_back(dds::to_eigen(r.camera_pose));
              } else {
                ++ctx_.counter("truth_poses_dropped");
              }
              return;
            }
          }
          ++ctx_.counter("truth_without_robot");
        });
  }

  void on_deactivate() override { finish(); }

 private:
  void finish() {
    if (written_) return;
    written_ = true;
    if (ctx_.run_dir().empty()) return;
    if (!metrics_) {
      ctx_.log().warn(
          "stereo_metrics {}: no true targets arrived on rt/sim/{}/targets_truth: "
          "nothing written",
          p_.rig, p_.rig);
      return;
    }
    metrics_->write(ctx_.run_dir());
    const StereoSummary s = metrics_->summary();
    ctx_.log().info("wrote {}/summary.json and stereo_metrics.csv: {} iterations, final error {} m",
                    ctx_.run_dir(), s.nbv_iterations,
                    s.target_error_final_m ? *s.target_error_final_m : NAN);
  }

  runtime::Context& ctx_;
  const Options& p_;
  std::optional<StereoRunMetrics> metrics_;
  std::vector<Eigen::Isometry3d> pending_poses_;  // truth: topic, before the true targets came
  bool written_ = false;
};

}  // namespace
}  // namespace encircle::stereo_metrics

ENCIRCLE_REGISTER_COMPONENT(stereo_metrics, encircle::stereo_metrics::StereoMetricsComponent)
