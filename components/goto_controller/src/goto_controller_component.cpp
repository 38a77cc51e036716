// goto_controller component (one per robot): seed 001 §5 on topics.
//   reads  rt/<robot>/pose       PoseWithCovarianceStamped (state) — own pose, world frame
//   reads  rt/<robot>/goal_pose  geometry_msgs/PoseStamped (state) — where to go (world; its yaw
//                                is the final heading when align_yaw is true)
//   writes rt/<robot>/cmd_vel    geometry_msgs/Twist (command)
// Steps at rate_hz on the system clock. A pose older than pose_deadline_s, stamped in the
// future, or not finite stops the robot (counted as stopped_<reason>); a non-finite goal is
// refused and counted (goals_rejected) and the previous goal kept. Deactivation or an error
// publishes a zero command.
#include <cmath>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/goto_controller/goto_controller.hpp"
#include "encircle/runtime/registry.hpp"

namespace encircle::goto_controller {
namespace {

struct Params {
  std::string robot;
  std::string goal_topic;  // default rt/<robot>/goal_pose
  bool align_yaw = true;
  bool drive_heading_from_goal = false;
  double rate_hz = 20.0;
  double pose_deadline_s = 0.5;
  double future_tolerance_s = 0.1;
  GotoOptions core;

  void validate() const {
    OptionChecker c("goto_controller");
    c.require(!robot.empty(), "robot", "must name the robot");
    c.gt("rate_hz", rate_hz, 0.0);
    c.gt("pose_deadline_s", pose_deadline_s, 0.0);
    c.ge("future_tolerance_s", future_tolerance_s, 0.0);
    c.nested([&] { core.validate(); });
    c.throw_if_any();
  }
};

class GotoControllerComponent : public runtime::Component {
 public:
  using Options = Params;

  static void declare(runtime::ComponentDecl<Options>& d) {
    d.doc(
        "drive a unicycle base to a goal pose: potential-field go-to-goal with the unicycle "
        "inversion "
        "(seed 001 §5), or rotate-translate-rotate (§12)");
    d.param("robot", &Params::robot, "", "this robot's name (topics rt/<robot>/...)").required();
    d.param("goal_topic", &Params::goal_topic, "", "goal topic (default rt/<robot>/goal_pose)");
    d.choice<GotoLaw>("law", [](Params& p) -> GotoLaw& { return p.core.law; }, "control law",
                      {{"potential_field", GotoLaw::kPotentialField},
                       {"rotate_translate_rotate", GotoLaw::kRotateTranslateRotate}});
    d.param("align_yaw", &Params::align_yaw, "", "turn to the goal's yaw at the goal");
    d.param("drive_heading_from_goal", &Params::drive_heading_from_goal, "",
            "with align_yaw false and reverse_when_behind: drive forward or in reverse so the "
            "heading stays within 90 deg of the goal's yaw (nbv_planner's create_pan sends the "
            "heading that centres the pan: the pan stays away from its limits)");
    d.param("rate_hz", &Params::rate_hz, "Hz", "control rate");
    d.param("pose_deadline_s", &Params::pose_deadline_s, "s", "own pose older than this: stop");
    d.param("future_tolerance_s", &Params::future_tolerance_s, "s",
            "pose stamped further ahead: stop");
    d.param("speed_mps", &Params::core, &GotoOptions::speed_mps, "m/s",
            "k: desired speed (seed 001 §5)");
    d.param("heading_gain_per_s", &Params::core, &GotoOptions::heading_gain_per_s, "1/s",
            "k_θ: heading-error rate");
    d.param("stop_radius_m", &Params::core, &GotoOptions::stop_radius_m, "m",
            "goal reached within");
    d.param("resume_radius_m", &Params::core, &GotoOptions::resume_radius_m, "m",
            "reached goal driven to again beyond");
    d.param("slow_radius_m", &Params::core, &GotoOptions::slow_radius_m, "m",
            "speed falls to 0 linearly inside");
    d.param("max_speed_mps", &Params::core, &GotoOptions::max_speed_mps, "m/s", "|v| limit");
    d.param("max_omega_rad_s", &Params::core, &GotoOptions::max_omega_rad_s, "rad/s", "|ω| limit");
    d.param("align_tolerance_rad", &Params::core, &GotoOptions::align_tolerance_rad, "rad",
            "rotate_translate_rotate: drive once the heading error is below");
    d.param("yaw_tolerance_rad", &Params::core, &GotoOptions::yaw_tolerance_rad, "rad",
            "goal yaw reached within");
    d.param("reverse_when_behind", &Params::core, &GotoOptions::reverse_when_behind, "",
            "drive in reverse to a goal behind the base when the approach starts (at most a "
            "quarter turn; a pan-mounted rig keeps facing the targets)");
    d.ports([](const Options& o, runtime::PortSet& p) {
      p.reads<ros_msg::PoseWithCovarianceStamped>("pose", "rt/" + o.robot + "/pose", "state",
                                                  "own pose (world)");
      p.reads<ros_msg::PoseStamped>(
          "goal", o.goal_topic.empty() ? "rt/" + o.robot + "/goal_pose" : o.goal_topic, "state",
          "goal pose (world)");
      p.writes<ros_msg::Twist>("cmd_vel", "rt/" + o.robot + "/cmd_vel", "command",
                               "velocity command");
    });
  }

  explicit GotoControllerComponent(runtime::Context& ctx)
      : ctx_(ctx),
        p_(ctx.options<Options>()),
        controller_(p_.core),
        cmd_(ctx.publisher<ros_msg::Twist>("cmd_vel")) {
    ctx.subscribe<ros_msg::PoseWithCovarianceStamped>(
        "pose", [this](const ros_msg::PoseWithCovarianceStamped& m, const runtime::SampleMeta&) {
          pose_ = m.pose.pose;
          pose_stamp_ = dds::from_msg_time(m.header.stamp);
          have_pose_ = true;
        });
    ctx.subscribe<ros_msg::PoseStamped>(
        "goal", [this](const ros_msg::PoseStamped& m, const runtime::SampleMeta&) { on_goal(m); });
    ctx.every(
        seconds_to_duration(1.0 / p_.rate_hz), [this] { step(); }, "control");
  }

  void on_deactivate() override { publish(0.0, 0.0); }
  void on_error(const std::string&) override {
    try {
      publish(0.0, 0.0);
    } catch (...) {
    }
  }

 private:
  void on_goal(const ros_msg::PoseStamped& m) {
    const auto& q = m.pose.orientation;
    const double yaw = dds::yaw_of(q);
    if (!std::isfinite(m.pose.position.x) || !std::isfinite(m.pose.position.y) ||
        (p_.align_yaw && !std::isfinite(yaw))) {
      ++ctx_.counter("goals_rejected");
      ctx_.log().warn("goal ({}, {}) not finite: refused, previous goal kept", m.pose.position.x,
                      m.pose.position.y);
      return;
    }
    GotoGoal g{m.pose.position.x, m.pose.position.y, std::nullopt, std::nullopt};
    if (p_.align_yaw) g.yaw_rad = yaw;
    if (!p_.align_yaw && p_.drive_heading_from_goal && std::isfinite(yaw))
      g.drive_heading_rad = yaw;
    controller_.set_goal(g);
    ++ctx_.counter("goals");
  }

  void step() {
    const Time now = ctx_.clock().now();
    const char* stop = nullptr;
    if (!have_pose_)
      stop = "no_pose";
    else if (now - pose_stamp_ > seconds_to_duration(p_.pose_deadline_s))
      stop = "pose_stale";
    else if (pose_stamp_ - now > seconds_to_duration(p_.future_tolerance_s))
      stop = "pose_future";
    if (stop) {
      publish(0.0, 0.0);
      ++ctx_.counter(std::string("stopped_") + stop);
      report(std::string("stopped: ") + stop);
      return;
    }
    const GotoCommand c =
        controller_.step(pose_.position.x, pose_.position.y, dds::yaw_of(pose_.orientation));
    publish(c.v_mps, c.omega_rad_s);
    ++ctx_.counter(std::string("steps_") + to_string(c.state));
    ctx_.counter("distance_m") = c.distance_m;
    report(std::string(to_string(c.state)) + (c.detail.empty() ? "" : ": " + c.detail));
  }

  void report(const std::string& what) {
    if (what == last_report_) return;
    ctx_.log().info("{}", what);
    last_report_ = what;
  }

  void publish(double v, double w) {
    ros_msg::Twist t{};
    t.linear.x = v;
    t.angular.z = w;
    cmd_.publish(t);
  }

  runtime::Context& ctx_;
  const Options& p_;
  GotoController controller_;
  runtime::Publisher<ros_msg::Twist>& cmd_;
  ros_msg::Pose pose_{};
  Time pose_stamp_{0};
  bool have_pose_ = false;
  std::string last_report_;
};

}  // namespace
}  // namespace encircle::goto_controller

ENCIRCLE_REGISTER_COMPONENT(goto_controller, encircle::goto_controller::GotoControllerComponent)
