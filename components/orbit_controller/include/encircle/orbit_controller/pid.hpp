#pragma once
/// @file
/// A PID controller driven by the times passed in (never a fixed rate), with anti-windup and a
/// low-pass filtered derivative. Used for the yaw rate and the forward-velocity smoothing of the
/// orbit controller (seed 000 §III-B.1, §III-B.3).
///
///   u = kp·e + I + D,  I ← clamp(I + ki·e·Δt, ±integral_limit),
///   D = kd·ḋ,  ḋ ← ḋ + β·((e − e_prev)/Δt − ḋ),  β = 1 − exp(−Δt/derivative_time_constant_s)
///   (β = 1, the raw difference quotient, when the time constant is 0), u clamped to ±output_limit.
/// Anti-windup: I is kept in output units and clamped to ±integral_limit; in addition the integral
/// is frozen while the output is saturated and the error would push it further (conditional
/// integration).
/// Time: Δt ≤ 0 (a repeated stamp) integrates and differentiates nothing (the last D is held);
/// Δt > max_dt_s (a gap: the memory is stale) resets the integral and derivative first, as does the
/// first call, which therefore returns kp·e only.
/// Angular errors: with `angular` the error difference is wrapped to (−π, π], so an error crossing
/// ±π does not produce a 2π derivative spike.

namespace encircle::orbit_controller {

/// Gains and limits of a Pid. Units: output per unit error (kp), per unit error·s (ki), per unit
/// error/s (kd).
struct PidGains {
  double kp = 0.0;
  double ki = 0.0;
  double kd = 0.0;
  double integral_limit = 1e9;               ///< |I| cap, output units
  double output_limit = 1e9;                 ///< |u| cap, output units
  double derivative_time_constant_s = 0.0;   ///< first-order filter on the derivative; 0 = none
  double max_dt_s = 0.5;                     ///< a longer Δt resets the memory
  bool angular = false;                      ///< wrap error differences to (−π, π]

  /// Throws InvalidArgument naming `scope`.field and the broken rule.
  void validate(const char* scope) const;
};

/// The terms of one Pid::update().
struct PidOutput {
  double p = 0.0;
  double i = 0.0;
  double d = 0.0;
  double output = 0.0;     ///< clamped p + i + d
  bool saturated = false;  ///< p + i + d exceeded output_limit
  bool reset = false;      ///< memory was reset (first call, or Δt > max_dt_s)
};

/// PID with anti-windup and filtered derivative; see the file brief.
class Pid {
 public:
  /// Validates the gains (throws InvalidArgument).
  explicit Pid(PidGains gains, const char* scope = "pid");

  /// One step: `error` = setpoint − measurement, `dt_s` = time since the previous update().
  PidOutput update(double error, double dt_s);
  /// Forgets the integral, the derivative and the previous error.
  void reset();
  const PidGains& gains() const { return gains_; }
  double integral() const { return integral_; }

 private:
  PidGains gains_;
  bool has_previous_ = false;
  double previous_error_ = 0.0;
  double integral_ = 0.0;
  double derivative_ = 0.0;  // filtered de/dt
};

}  // namespace encircle::orbit_controller
