// target_estimator component: seed 000 §III-A.3 on topics.
//   reads  rt/slam/dynamic_points  encircle::msg::DynamicPoints (state)
//   reads  rt/<r>/pose              PoseWithCovarianceStamped (state), optional: where the cameras
//                                   stand, for the visible-surface bias correction
//   writes rt/target/estimate      encircle::msg::TargetEstimate (state)
// Publishes after every batch and, without batches, every tick_period_s, so that a target that is
// no longer observed is reported LOST (stale) instead of silently frozen.
#include <fmt/format.h>

#include <cmath>
#include <map>
#include <vector>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/runtime/registry.hpp"
#include "encircle/target_estimator/target_estimator.hpp"

namespace encircle::target_estimator {
namespace {

struct Params {
  std::vector<std::string> robots;  // whose poses give the viewpoints (empty: no bias correction)
  double viewpoint_max_age_s = 1.0;
  std::string input = "rt/slam/dynamic_points";
  std::string output = "rt/target/estimate";
  double tick_period_s = 0.1;
  TargetEstimatorOptions est;
  void validate() const {
    OptionChecker c("target_estimator");
    c.gt("tick_period_s", tick_period_s, 0.0);
    c.gt("viewpoint_max_age_s", viewpoint_max_age_s, 0.0);
    c.nested([&] { est.validate(); });
    c.throw_if_any();
  }
};

using E = TargetEstimatorOptions;

class TargetEstimatorComponent : public runtime::Component {
 public:
  using Options = Params;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc("target position, velocity, covariance and height from dynamic points: travel gate, geometric "
          "median, low-pass (seed 000 §III-A.3)");
    d.param("input", &Params::input, "", "dynamic points topic");
    d.param("output", &Params::output, "", "target estimate topic");
    d.param("tick_period_s", &Params::tick_period_s, "s", "publication period without new points");
    d.param("robots", &Params::robots, "", "robots whose poses locate the cameras (visible-surface bias correction)");
    d.param("viewpoint_max_age_s", &Params::viewpoint_max_age_s, "s", "older robot poses are not used as viewpoints");
    d.param("surface_offset_m", &Params::est, &E::surface_offset_m, "m",
            "push the median this far away from the cameras (dynamic points lie on the visible side); 0: off");
    d.param("max_target_speed_mps", &Params::est, &E::max_target_speed_mps, "m/s",
            "travel gate: fastest the target is expected to move");
    d.param("gate_margin_m", &Params::est, &E::gate_margin_m, "m", "travel gate slack (target extent + noise)");
    d.param("initial_gate_radius_m", &Params::est, &E::initial_gate_radius_m, "m",
            "gate around the batch median when there is no trustworthy estimate");
    d.param("min_points", &Params::est, &E::min_points, "1", "points needed after the gate (SFU: > 10)");
    d.param("min_points_to_acquire", &Params::est, &E::min_points_to_acquire, "1",
            "points needed after the initial gate to (re)acquire the target (below min_points: min_points)");
    d.param("position_time_constant_s", &Params::est, &E::position_time_constant_s, "s", "low-pass τ of the position");
    d.param("height_time_constant_s", &Params::est, &E::height_time_constant_s, "s", "low-pass τ of the height");
    d.param("height_percentile", &Params::est, &E::height_percentile, "1", "quantile of z taken as the target's top");
    d.param("floor_z_m", &Params::est, &E::floor_z_m, "m", "floor height in world");
    d.param("lost_timeout_s", &Params::est, &E::lost_timeout_s, "s", "TRACKING -> LOST without accepted points");
    d.param("velocity_window_s", &Params::est, &E::velocity_window_s, "s", "window of the velocity fit");
    // Acquisition of a never-seen target: a separated, consistently moving cluster (issue 15;
    // rules in TargetEstimatorOptions::validate()).
    d.param("acquire_window_s", &Params::est, &E::acquire_window_s, "s",
            "acquire only a cluster followed this long, moving consistently (0: the first batch with enough points)");
    d.param("acquire_min_travel_m", &Params::est, &E::acquire_min_travel_m, "m", "acquisition: net fitted travel over the window");
    d.param("acquire_max_residual_m", &Params::est, &E::acquire_max_residual_m, "m",
            "acquisition: RMS of the cluster medians about the fitted straight line");
    d.param("acquire_max_spread_m", &Params::est, &E::acquire_max_spread_m, "m",
            "acquisition: horizontal spread of the cluster about its median (acquire_spread_quantile)");
    d.param("acquire_spread_quantile", &Params::est, &E::acquire_spread_quantile, "1",
            "acquisition: the quantile acquire_max_spread_m bounds");
    d.param("acquire_min_share", &Params::est, &E::acquire_min_share, "1",
            "acquisition: share of the batch's dynamic points in the cluster (separation)");
    d.param("acquire_max_jump_m", &Params::est, &E::acquire_max_jump_m, "m",
            "acquisition: cluster median jitter allowed between batches beyond the travel");
    d.param("acquire_max_gap_s", &Params::est, &E::acquire_max_gap_s, "s",
            "acquisition: longest time without a qualifying batch before the candidate starts again");
    d.ports([](const Options& o, runtime::PortSet& p) {
      p.reads<msg::DynamicPoints>("points", o.input, "state", "CoSLAM dynamic points (world frame)");
      for (const auto& r : o.robots) {
        p.reads<ros_msg::PoseWithCovarianceStamped>("pose_" + r, "rt/" + r + "/pose", "state", "pose of " + r);
      }
      p.writes<msg::TargetEstimate>("estimate", o.output, "state", "filtered target estimate");
    });
  }

  explicit TargetEstimatorComponent(runtime::Context& ctx)
      : ctx_(ctx),
        period_(seconds_to_duration(ctx.options<Options>().tick_period_s)),
        estimator_(ctx.options<Options>().est),
        pub_(ctx.publisher<msg::TargetEstimate>("estimate")) {
    ctx.subscribe<msg::DynamicPoints>("points", [this](const msg::DynamicPoints& m, const runtime::SampleMeta&) {
      points_.clear();
      for (const auto& p : dds::as_span(m.points)) {
        if (p.point_class == encircle_msg_POINT_DYNAMIC) points_.push_back(dds::to_eigen(p.position));
      }
      const Time stamp = dds::from_msg_time(m.header.stamp);
      viewpoints_.clear();
      for (const auto& [name, vp] : robot_xy_) {
        if (std::abs(to_seconds(stamp - vp.second)) <= max_age_s_) viewpoints_.push_back(vp.first);
      }
      const TargetState before = estimator_.state();
      const auto& e = estimator_.update(points_, stamp, viewpoints_);
      ++ctx_.counter("batches");
      if (before == TargetState::kNeverSeen && e.state == TargetState::kTracking) {
        ctx_.log().info("target acquired at {:.3f} s: {}{}", stamp.seconds(), e.reason,
                        std::isfinite(e.acquire_travel_m)
                            ? fmt::format("; followed {:.2f} s, travel {:.3f} m, residual {:.3f} m, speed "
                                          "{:.3f} m/s, spread {:.2f} m, share {:.2f}",
                                          e.acquire_span_s, e.acquire_travel_m, e.acquire_residual_m,
                                          e.acquire_speed_mps, e.cluster_spread_m, e.cluster_share)
                            : std::string());
      } else if (e.state == TargetState::kNeverSeen) {
        ctx_.log().debug("{:.3f} s: {}", stamp.seconds(), e.reason);
      }
      if (e.outcome != BatchOutcome::kAccepted) {
        // Bad input counted by kind: batches_out_of_order, batches_too_few_finite_points,
        // batches_too_few_after_gate (and their sum, batches_rejected).
        ++ctx_.counter("batches_rejected");
        ++ctx_.counter(std::string("batches_") + to_string(e.outcome));
      }
      ctx_.counter("points_non_finite") += static_cast<double>(e.num_points_nonfinite);
      publish(e);
    });
    for (const auto& r : ctx.options<Options>().robots) {
      ctx.subscribe<ros_msg::PoseWithCovarianceStamped>(
          "pose_" + r, [this, r](const ros_msg::PoseWithCovarianceStamped& m, const runtime::SampleMeta&) {
            robot_xy_[r] = {Eigen::Vector2d(m.pose.pose.position.x, m.pose.pose.position.y),
                            dds::from_msg_time(m.header.stamp)};
          }, runtime::Delivery::kNoWrite);  // cached; the points callback above publishes
    }
    ctx.never_requests_stop();
    ctx.every(period_, [this] {
      const Time now = ctx_.clock().now();
      if (now - last_publish_ >= period_) publish(estimator_.tick(now));
    }, "tick");
  }

 private:
  void publish(const TargetEstimate& e) {
    dds::Sample<msg::TargetEstimate> s;
    dds::fill_header(s->header, e.stamp, pub_.next_seq(), "world");
    s->position = dds::to_point(e.position_world_m);
    s->velocity = dds::to_vector3(e.velocity_valid ? e.velocity_world_mps : Eigen::Vector3d::Zero());
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) s->position_covariance[3 * r + c] = e.position_covariance_m2(r, c);
    }
    s->height_m = e.height_m;
    s->num_points_used = static_cast<std::uint32_t>(e.num_points_used);
    s->num_points_received = static_cast<std::uint32_t>(e.num_points_received);
    s->state = static_cast<std::uint8_t>(e.state);
    s->last_observed = dds::to_msg_time(e.last_observed);
    pub_.publish(*s);
    last_publish_ = ctx_.clock().now();
    ctx_.counter("state") = static_cast<double>(e.state);
  }

  runtime::Context& ctx_;
  Duration period_;
  TargetEstimator estimator_;
  runtime::Publisher<msg::TargetEstimate>& pub_;
  std::vector<Eigen::Vector3d> points_;
  std::vector<Eigen::Vector2d> viewpoints_;
  std::map<std::string, std::pair<Eigen::Vector2d, Time>> robot_xy_;
  double max_age_s_ = ctx_.options<Options>().viewpoint_max_age_s;
  Time last_publish_{INT64_MIN / 2};
};

}  // namespace
}  // namespace encircle::target_estimator

ENCIRCLE_REGISTER_COMPONENT(target_estimator, encircle::target_estimator::TargetEstimatorComponent)
