#include "encircle/orbit_controller/pid.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "encircle/core/angles.hpp"
#include "encircle/core/check.hpp"

namespace encircle::orbit_controller {

void PidGains::validate(const char* scope) const {
  OptionChecker c(scope);
  c.ge("kp", kp, 0.0).finite("kp", kp);
  c.ge("ki", ki, 0.0).finite("ki", ki);
  c.ge("kd", kd, 0.0).finite("kd", kd);
  c.ge("integral_limit", integral_limit, 0.0).finite("integral_limit", integral_limit);
  c.gt("output_limit", output_limit, 0.0).finite("output_limit", output_limit);
  c.ge("derivative_time_constant_s", derivative_time_constant_s, 0.0)
      .finite("derivative_time_constant_s", derivative_time_constant_s);
  c.gt("max_dt_s", max_dt_s, 0.0).finite("max_dt_s", max_dt_s);
  c.throw_if_any();
}

Pid::Pid(PidGains gains, const char* scope) : gains_(gains) { gains_.validate(scope); }

void Pid::reset() {
  has_previous_ = false;
  previous_error_ = 0.0;
  integral_ = 0.0;
  derivative_ = 0.0;
}

PidOutput Pid::update(double error, double dt_s) {
  PidOutput out;
  if (!std::isfinite(error)) throw InvalidArgument("Pid::update: error is not finite");
  if (!std::isfinite(dt_s)) throw InvalidArgument("Pid::update: dt_s is not finite");
  if (!has_previous_ || dt_s > gains_.max_dt_s) {
    reset();
    out.reset = true;
  } else if (dt_s > 0.0) {
    double de = error - previous_error_;
    if (gains_.angular) de = wrap_angle(de);
    const double raw = de / dt_s;
    const double beta = gains_.derivative_time_constant_s > 0.0
                            ? 1.0 - std::exp(-dt_s / gains_.derivative_time_constant_s)
                            : 1.0;
    derivative_ += beta * (raw - derivative_);
  }
  out.p = gains_.kp * error;
  out.d = gains_.kd * derivative_;
  if (has_previous_ && dt_s > 0.0) {
    const double candidate =
        std::clamp(integral_ + gains_.ki * error * dt_s, -gains_.integral_limit, gains_.integral_limit);
    const double u = out.p + candidate + out.d;
    const bool pushes_further = std::abs(u) > gains_.output_limit && u * error > 0.0 &&
                                std::abs(candidate) > std::abs(integral_);
    if (!pushes_further) integral_ = candidate;
  }
  out.i = integral_;
  const double u = out.p + out.i + out.d;
  out.saturated = std::abs(u) > gains_.output_limit;
  out.output = std::clamp(u, -gains_.output_limit, gains_.output_limit);
  has_previous_ = true;
  previous_error_ = error;
  return out;
}

}  // namespace encircle::orbit_controller
