#include "encircle/goto_controller/goto_controller.hpp"

#include <algorithm>
#include <cmath>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"

namespace encircle::goto_controller {

const char* to_string(GotoLaw law) {
  switch (law) {
    case GotoLaw::kPotentialField:
      return "potential_field";
    case GotoLaw::kRotateTranslateRotate:
      return "rotate_translate_rotate";
  }
  return "?";
}

const char* to_string(GotoState state) {
  switch (state) {
    case GotoState::kNoGoal:
      return "no_goal";
    case GotoState::kBadInput:
      return "bad_input";
    case GotoState::kTurning:
      return "turning";
    case GotoState::kDriving:
      return "driving";
    case GotoState::kAligning:
      return "aligning";
    case GotoState::kArrived:
      return "arrived";
  }
  return "?";
}

void GotoOptions::validate() const {
  OptionChecker c("goto_controller");
  c.gt("speed_mps", speed_mps, 0.0);
  c.gt("heading_gain_per_s", heading_gain_per_s, 0.0);
  c.gt("stop_radius_m", stop_radius_m, 0.0);
  c.require(resume_radius_m > stop_radius_m, "resume_radius_m",
            "must be > stop_radius_m (the arrival hysteresis)");
  c.gt("slow_radius_m", slow_radius_m, 0.0);
  c.gt("max_speed_mps", max_speed_mps, 0.0);
  c.gt("max_omega_rad_s", max_omega_rad_s, 0.0);
  // Named bound: the rule `encircle components` prints reads "<= pi/2", not "1.5708".
  c.ge("align_tolerance_rad", align_tolerance_rad, 1e-4)
      .le("align_tolerance_rad", align_tolerance_rad, bound(kPi / 2, "pi/2"));
  c.ge("yaw_tolerance_rad", yaw_tolerance_rad, 1e-4)
      .le("yaw_tolerance_rad", yaw_tolerance_rad, bound(kPi / 2, "pi/2"));
  c.throw_if_any();
}

GotoController::GotoController(GotoOptions options) : o_(options) {
  o_.validate();
}

void GotoController::set_goal(const GotoGoal& goal) {
  if (goal_) {
    const double moved = std::hypot(goal.x_m - goal_->x_m, goal.y_m - goal_->y_m);
    if (moved > o_.stop_radius_m) {
      position_reached_ = false;
      reverse_.reset();
    }
  } else {
    position_reached_ = false;
    reverse_.reset();
  }
  goal_ = goal;
}

void GotoController::clear_goal() {
  goal_.reset();
  position_reached_ = false;
  reverse_.reset();
}

GotoCommand GotoController::step(double x_m, double y_m, double yaw_rad) {
  GotoCommand c;
  if (!goal_) return c;  // kNoGoal, zero command
  if (!std::isfinite(x_m) || !std::isfinite(y_m) || !std::isfinite(yaw_rad)) {
    c.state = GotoState::kBadInput;
    c.detail = "pose not finite";
    return c;
  }
  const GotoGoal& g = *goal_;
  if (!std::isfinite(g.x_m) || !std::isfinite(g.y_m) || (g.yaw_rad && !std::isfinite(*g.yaw_rad)) ||
      (g.drive_heading_rad && !std::isfinite(*g.drive_heading_rad))) {
    c.state = GotoState::kBadInput;
    c.detail = "goal not finite";
    return c;
  }
  const double dx = g.x_m - x_m, dy = g.y_m - y_m;
  const double r = std::hypot(dx, dy);
  c.distance_m = r;
  if (r <= o_.stop_radius_m) {
    position_reached_ = true;
    reverse_.reset();  // the next approach chooses its direction again
  }
  if (r > o_.resume_radius_m) position_reached_ = false;

  const auto turn = [&](double error_rad) {
    return std::clamp(o_.heading_gain_per_s * error_rad, -o_.max_omega_rad_s, o_.max_omega_rad_s);
  };

  if (position_reached_) {
    if (g.yaw_rad) {
      const double e = angle_diff(*g.yaw_rad, yaw_rad);
      c.heading_error_rad = e;
      if (std::abs(e) > o_.yaw_tolerance_rad) {
        c.state = GotoState::kAligning;
        c.omega_rad_s = turn(e);
        return c;
      }
    }
    c.state = GotoState::kArrived;
    return c;
  }

  // Seed 001 §5: u = k (c − x)/|c − x|; its heading β is the bearing to the goal.
  const double bearing = std::atan2(dy, dx);
  if (!reverse_) {
    const double reference = g.drive_heading_rad.value_or(yaw_rad);
    reverse_ = o_.reverse_when_behind && std::abs(angle_diff(bearing, reference)) > 0.5 * kPi;
  }
  c.reverse = *reverse_;
  // Driving in reverse is driving forwards with the heading turned by π (see the header).
  const double heading = *reverse_ ? wrap_angle(yaw_rad + kPi) : yaw_rad;
  const double e = angle_diff(bearing, heading);
  c.heading_error_rad = e;
  if (o_.law == GotoLaw::kRotateTranslateRotate && std::abs(e) > o_.align_tolerance_rad) {
    c.state = GotoState::kTurning;
    c.omega_rad_s = turn(e);
    return c;
  }
  const double k = std::min(o_.speed_mps, o_.max_speed_mps) * std::min(1.0, r / o_.slow_radius_m);
  const double v = k * std::max(0.0, std::cos(e));  // projection of u onto the heading
  // ω = β̇ + k_θ e with β̇ = (v/r) sin e (the unicycle inversion on the field; see the header).
  const double omega = (v / r) * std::sin(e) + o_.heading_gain_per_s * e;
  c.v_mps = *reverse_ ? -v : v;
  c.omega_rad_s = std::clamp(omega, -o_.max_omega_rad_s, o_.max_omega_rad_s);
  c.state = v > 0.0 ? GotoState::kDriving : GotoState::kTurning;
  return c;
}

}  // namespace encircle::goto_controller
