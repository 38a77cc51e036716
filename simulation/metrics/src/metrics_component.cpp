// metrics component: judges a simulated run (seed 000 §IV-C, Figs. 7–9) against ground truth and
// the system's own estimates.
//   reads rt/sim/ground_truth (truth), rt/<r>/pose for every robot (state), rt/target/estimate
//   (state) reads rt/slam/dynamic_points, rt/slam/map_points (state; optional: without a writer —
//   no coslam
//         nor reference source in the manifest — the SLAM part of the summary is simply absent)
// The SLAM's outputs are judged against the truth at their own stamps (slam.hpp, README-slam.md).
// At the end of the run (deactivate) it writes run_dir/metrics.csv, summary.json and report.html.
// reads rt/<r>/orbit/state for every robot (state; optional): a robot whose controller was heard
// and then went silent has dropped out — summary.json marks it ("dropouts") and the criteria judge
// the remaining team ("team"; recorder.hpp).
// Bad input is counted on the status and skipped: poses_rejected (non-finite), truth_rejected
// (a malformed ground-truth sample), truth_out_of_order (a stamp not after the previous one).
#include <fmt/format.h>

#include <cmath>
#include <map>
#include <optional>
#include <vector>

#include "encircle/core/check.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/metrics/criteria.hpp"
#include "encircle/metrics/recorder.hpp"
#include "encircle/metrics/report.hpp"
#include "encircle/runtime/clock.hpp"
#include "encircle/runtime/registry.hpp"

namespace encircle::metrics {
namespace {

struct Params {
  std::vector<std::string> robots{"r1", "r2"};
  std::vector<std::string> neighbours;  // a priori neighbour of robots[i]; empty: closest
  std::string target_topic = "rt/target/estimate";
  double desired_ratio = 0.6;
  double neighbour_angle_deg = 30.0;
  double target_height_m = 0.86;
  double target_radius_m = 0.2;
  double fx_px = 643.0;
  double camera_height_m = 0.45;
  double settle_delay_s = 10.0;
  double dropout_timeout_s = SummaryOptions{}.dropout_timeout_s;
  bool report = true;

  MetricsOptions metrics() const {
    MetricsOptions m;
    m.camera = geometry::CameraModel::pinhole(m.camera.width_px, m.camera.height_px, fx_px, fx_px,
                                              m.camera.cx_px(), m.camera.cy_px());
    m.mount.height_m = camera_height_m;
    m.target.height_m = target_height_m;
    m.target.radius_m = target_radius_m;
    m.desired_ratio = desired_ratio;
    m.desired_neighbour_angle_rad = deg_to_rad(neighbour_angle_deg);
    for (std::size_t i = 0; i < neighbours.size() && i < robots.size(); ++i) m.neighbour_of[robots[i]] = neighbours[i];
    m.room = geometry::Room{};
    return m;
  }
  SummaryOptions summary() const {
    SummaryOptions s;
    s.settle_delay_s = settle_delay_s;
    s.dropout_timeout_s = dropout_timeout_s;
    return s;
  }
  void validate() const {
    OptionChecker c("metrics");
    c.require(!robots.empty(), "robots", "needs at least one robot");
    c.require(neighbours.empty() || neighbours.size() == robots.size(), "neighbours",
              "one a priori neighbour per robot (or none: closest)");
    c.gt("fx_px", fx_px, 0.0);  // before the camera model is built from it
    c.gt("camera_height_m", camera_height_m, 0.0);
    c.throw_if_any();
    c.nested([&] { metrics().validate(); });
    c.nested([&] { summary().validate(); });
    c.throw_if_any();
  }
};

class MetricsComponent : public runtime::Component {
 public:
  using Options = Params;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc("run metrics (seed 000 Figs. 7-9): yaw, ratio and neighbour errors from ground truth and from the "
          "system's estimates, cameras seeing the target, distances; writes metrics.csv, summary.json, report.html");
    d.param("robots", &Params::robots, "", "robot names");
    d.param("neighbours", &Params::neighbours, "", "a priori neighbour of each robot (empty: closest)");
    d.param("target_topic", &Params::target_topic, "", "target estimate topic");
    d.param("desired_ratio", &Params::desired_ratio, "1", "desired target image height ratio");
    d.param("neighbour_angle_deg", &Params::neighbour_angle_deg, "deg", "desired neighbour angle θ̂_N")
        .validated_as("desired_neighbour_angle_rad");
    d.param("target_height_m", &Params::target_height_m, "m", "true target height").validated_as("target.height_m");
    d.param("target_radius_m", &Params::target_radius_m, "m", "true target radius").validated_as("target.radius_m");
    d.param("fx_px", &Params::fx_px, "px", "camera focal length");
    d.param("camera_height_m", &Params::camera_height_m, "m", "camera height above the floor");
    d.param("settle_delay_s", &Params::settle_delay_s, "s", "errors are averaged from surround + this");
    d.param("dropout_timeout_s", &Params::dropout_timeout_s, "s",
            "a robot's orbit controller heard, then silent this long: dropped out (the controllers' "
            "neighbour_timeout_s)");
    d.param("report", &Params::report, "", "write report.html at the end");
    d.ports([](const Options& o, runtime::PortSet& p) {
      p.reads<msg::GroundTruth>("ground_truth", "rt/sim/ground_truth", "truth", "simulation ground truth");
      for (const auto& r : o.robots) {
        p.reads<ros_msg::PoseWithCovarianceStamped>("pose_" + r, "rt/" + r + "/pose", "state", "estimated pose of " + r);
      }
      p.reads<msg::TargetEstimate>("target", o.target_topic, "state", "target estimate");
      for (const auto& r : o.robots) {
        p.reads<msg::OrbitState>("orbit_state_" + r, "rt/" + r + "/orbit/state", "state",
                                 "the orbit controller of " + r + " (optional: dropouts)");
      }
      p.reads<msg::DynamicPoints>("dynamic_points", "rt/slam/dynamic_points", "state",
                                  "SLAM dynamic points (optional: judged against the target)");
      p.reads<msg::MapPoints>("map_points", "rt/slam/map_points", "state",
                              "SLAM static map (optional: target points left static)");
    });
  }

  explicit MetricsComponent(runtime::Context& ctx)
      : ctx_(ctx), recorder_(ctx.options<Options>().metrics(), ctx.options<Options>().summary()) {
    for (const auto& r : ctx.options<Options>().robots) {
      ctx.subscribe<ros_msg::PoseWithCovarianceStamped>(
          "pose_" + r, [this, r](const ros_msg::PoseWithCovarianceStamped& m, const runtime::SampleMeta&) {
            const geometry::Pose2D pose{m.pose.pose.position.x, m.pose.pose.position.y,
                                   dds::yaw_of(m.pose.pose.orientation)};
            if (!std::isfinite(pose.x_m) || !std::isfinite(pose.y_m) || !std::isfinite(pose.yaw_rad)) {
              // Bad input is skipped and counted: a non-finite pose would make every later
              // snapshot invalid until the next good one.
              ++ctx_.counter("poses_rejected");
              return;
            }
            poses_[r] = pose;
            recorder_.add_slam_pose(r, dds::from_msg_time(m.header.stamp), pose);
          }, runtime::Delivery::kNoWrite);  // metrics only record: no port writes
    }
    for (const auto& r : ctx.options<Options>().robots) {
      ctx.subscribe<msg::OrbitState>("orbit_state_" + r, [this, r](const msg::OrbitState& m, const runtime::SampleMeta&) {
        recorder_.add_orbit_state(r, std::string(dds::view(m.host)), dds::from_msg_time(m.header.stamp));
      }, runtime::Delivery::kNoWrite);
    }
    ctx.subscribe<msg::DynamicPoints>("dynamic_points", [this](const msg::DynamicPoints& m, const runtime::SampleMeta&) {
      recorder_.add_dynamic_points(dds::from_msg_time(m.header.stamp), positions(m.points));
      ++ctx_.counter("slam_point_samples");
    }, runtime::Delivery::kNoWrite);
    ctx.subscribe<msg::MapPoints>("map_points", [this](const msg::MapPoints& m, const runtime::SampleMeta&) {
      recorder_.add_static_map(dds::from_msg_time(m.header.stamp), positions(m.points));
      ++ctx_.counter("slam_map_samples");
    }, runtime::Delivery::kNoWrite);
    ctx.subscribe<msg::TargetEstimate>("target", [this](const msg::TargetEstimate& m, const runtime::SampleMeta&) {
      TargetEstimate e;
      e.p_target_in_world = dds::to_eigen(m.position);
      e.height_m = m.height_m;
      e.state = static_cast<TargetTrack>(m.state);
      target_ = e;
    }, runtime::Delivery::kNoWrite);
    ctx.subscribe<msg::GroundTruth>("ground_truth", [this](const msg::GroundTruth& g, const runtime::SampleMeta&) {
      on_truth(g);
    }, runtime::Delivery::kNoWrite);
    ctx.never_requests_stop();
  }

  void on_deactivate() override { finish(); }
  void on_error(const std::string&) override {
    try {
      finish();
    } catch (...) {
    }
  }

 private:
  void on_truth(const msg::GroundTruth& g) {
    Snapshot s;
    s.stamp = dds::from_msg_time(g.header.stamp);
    for (const auto& r : dds::as_span(g.robots)) {
      RobotSnapshot rs;
      rs.name = std::string(dds::view(r.name));
      rs.base_truth = {r.pose.position.x, r.pose.position.y, dds::yaw_of(r.pose.orientation)};
      if (auto it = poses_.find(rs.name); it != poses_.end()) rs.base_estimate = it->second;
      s.robots.push_back(std::move(rs));
    }
    s.target_truth = {g.target_pose.position.x, g.target_pose.position.y, dds::yaw_of(g.target_pose.orientation)};
    if (target_ && target_->state != TargetTrack::kNeverSeen) s.target_estimate = target_;
    s.target_path_progress = g.target_path_progress;
    s.target_path_completed = g.target_path_completed;
    const auto wall = runtime::steady_now();
    // A malformed truth sample (non-finite pose, a robot set other than the first sample's, a
    // bad name) is counted and skipped, never fatal: the run's metrics go on from the good ones.
    try {
      const std::size_t dropouts = recorder_.dropouts().size();
      if (recorder_.add(s)) {
        for (std::size_t i = dropouts; i < recorder_.dropouts().size(); ++i) {
          const auto& e = recorder_.dropouts()[i];
          ctx_.log().info("dropout: {} (host {}) silent since {:.2f} s", e.robot, e.host, e.time_s);
          ++ctx_.counter("dropouts");
        }
        if (!first_sim_) {
          first_sim_ = s.stamp;
          first_wall_ = wall;
        }
        last_sim_ = s.stamp;
        ++ctx_.counter("samples");
        ctx_.counter("cameras_seeing_target") = recorder_.last().cameras_seeing_target;
      } else {
        ctx_.counter("truth_out_of_order") = static_cast<double>(recorder_.dropped_samples());
      }
    } catch (const InvalidArgument& e) {
      if (++ctx_.counter("truth_rejected") == 1.0) ctx_.log().warn("ground truth rejected: {}", e.what());
    }
  }

  void finish() {
    if (written_ || recorder_.samples().empty()) return;
    written_ = true;
    const double wall = to_seconds(runtime::steady_now() - first_wall_);
    const double sim = to_seconds(last_sim_ - *first_sim_);
    const double rtf = wall > 0 ? sim / wall : 0.0;
    const Summary summary = recorder_.write(ctx_.run_dir(), rtf);
    ctx_.log().info("wrote {}/metrics.csv and summary.json ({} samples, {:.1f} s simulated, {:.1f}x real time)",
                    ctx_.run_dir(), recorder_.samples().size(), sim, rtf);
    for (const auto& e : summary.dropouts) {
      ctx_.log().info("dropout of {} (host {}) at {:.2f} s{}: criteria judged on the remaining team", e.robot, e.host,
                      e.time_s, std::isnan(e.rejoined_s) ? "" : fmt::format(", rejoined at {:.2f} s", e.rejoined_s));
    }
    if (summary.slam.evaluated) {
      ctx_.log().info("SLAM vs ground truth: ATE {:.3f} m, max |scale ratio - 1| {:.4f}, dynamic precision {:.3f}, "
                      "recall {:.3f} ({} poses, {} point frames, {} unmatched samples)",
                      summary.slam.ate_m, summary.slam.scale_error_max, summary.slam.dynamic_precision,
                      summary.slam.dynamic_recall, summary.slam.poses_evaluated, summary.slam.point_frames,
                      summary.slam.unmatched_samples);
    }
    if (ctx_.options<Options>().report) {
      const auto path = write_report(ctx_.run_dir(), ReportOptions{});
      ctx_.log().info("wrote {}", path);
    }
  }

  template <class Seq>
  static std::vector<Eigen::Vector3d> positions(const Seq& points) {
    std::vector<Eigen::Vector3d> out;
    const auto span = dds::as_span(points);
    out.reserve(span.size());
    for (const auto& p : span) out.push_back(dds::to_eigen(p.position));
    return out;
  }

  runtime::Context& ctx_;
  MetricsRecorder recorder_;
  std::map<std::string, geometry::Pose2D> poses_;
  std::optional<TargetEstimate> target_;
  std::optional<Time> first_sim_;
  Time last_sim_{0};
  Time first_wall_{0};
  bool written_ = false;
};

}  // namespace
}  // namespace encircle::metrics

ENCIRCLE_REGISTER_COMPONENT(metrics, encircle::metrics::MetricsComponent)
