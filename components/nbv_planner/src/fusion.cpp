#include "encircle/nbv/fusion.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

#include "encircle/core/check.hpp"

namespace encircle::nbv {

const char* to_string(UpdateResult r) {
  switch (r) {
    case UpdateResult::kInitialised:
      return "initialised";
    case UpdateResult::kFused:
      return "fused";
    case UpdateResult::kGated:
      return "gated";
    case UpdateResult::kReinitialised:
      return "reinitialised";
    case UpdateResult::kNotFinite:
      return "not_finite";
    case UpdateResult::kSingularCovariance:
      return "singular_covariance";
    case UpdateResult::kOutOfOrder:
      return "out_of_order";
    case UpdateResult::kCalibrationExceedsCovariance:
      return "calibration_exceeds_covariance";
  }
  return "?";
}

void FusionOptions::validate() const {
  OptionChecker c("fusion");
  c.ge("process_noise_m2_per_s", process_noise_m2_per_s, 0.0);
  c.gt("gate_chi2", gate_chi2, 0.0);
  c.ge("reinit_after_gated", reinit_after_gated, 0);
  c.gt("min_eigenvalue_m2", min_eigenvalue_m2, 0.0);
  c.gt("max_condition", max_condition, 1.0);
  c.throw_if_any();
}

std::string covariance_problem(const Eigen::Matrix3d& cov, const FusionOptions& o) {
  if (!cov.allFinite()) return "not finite";
  const double scale = cov.cwiseAbs().maxCoeff();
  if (!(scale > 0.0)) return "zero";
  if ((cov - cov.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale) return "not symmetric";
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov, Eigen::EigenvaluesOnly);
  if (es.info() != Eigen::Success) return "eigen decomposition failed";
  const double lo = es.eigenvalues()(0), hi = es.eigenvalues()(2);
  if (!(lo >= o.min_eigenvalue_m2))
    return "singular (smallest eigenvalue " + std::to_string(lo) + " m^2)";
  if (hi / lo > o.max_condition)
    return "singular (condition number " + std::to_string(hi / lo) + ")";
  return {};
}

namespace {
Eigen::Matrix3d symmetric(const Eigen::Matrix3d& m) {
  return 0.5 * (m + m.transpose());
}
Eigen::Matrix3d inverse_spd(const Eigen::Matrix3d& m) {
  return symmetric(m.ldlt().solve(Eigen::Matrix3d::Identity()));
}
}  // namespace

TargetFilter::TargetFilter(FusionOptions options)
    : o_(options), last_d2_(std::numeric_limits<double>::quiet_NaN()) {
  o_.validate();
}

Eigen::Matrix3d TargetFilter::predicted_covariance(Time t) const {
  const double dt = std::max(0.0, to_seconds(t - stamp_));
  return P_ + o_.process_noise_m2_per_s * dt * Eigen::Matrix3d::Identity();
}

void TargetFilter::reset_to(const Eigen::Vector3d& z, const Eigen::Matrix3d& R,
                            const ConsiderSensitivity& L, Time stamp) {
  initialised_ = true;
  x_ = z;
  P_ = symmetric(R);
  Y_ = inverse_spd(P_);
  C_ = L;  // the first view's error is L ε + v
  stamp_ = stamp;
  ++updates_;
  gated_in_a_row_ = 0;
  refused_.clear();
}

bool TargetFilter::refused_observation(const Eigen::Vector3d& z, const Eigen::Matrix3d& R,
                                       const ConsiderSensitivity& L, Time stamp) {
  refused_.push_back({z, R, L, stamp});
  // The run's fusion, in order, each gated against the ones before it (the same gate); one that
  // does not agree starts the run again from itself.
  FusionOptions o = o_;
  o.reinit_after_gated = 0;
  TargetFilter run(o);
  for (const auto& r : refused_) {
    if (run.update(r.z, r.R, r.stamp, r.L) == UpdateResult::kGated) {
      refused_.erase(refused_.begin(), refused_.end() - 1);
      run = TargetFilter(o);
      run.update(z, R, stamp, L);
      break;
    }
  }
  gated_in_a_row_ = static_cast<int>(refused_.size());
  if (gated_in_a_row_ < o_.reinit_after_gated) return false;
  x_ = run.x_;
  P_ = run.P_;
  Y_ = run.Y_;
  C_ = run.C_;
  stamp_ = run.stamp_;
  ++updates_;
  gated_in_a_row_ = 0;
  refused_.clear();
  return true;
}

UpdateResult TargetFilter::update(const Eigen::Vector3d& z, const Eigen::Matrix3d& R, Time stamp) {
  return update(z, R, stamp, ConsiderSensitivity::Zero());
}

UpdateResult TargetFilter::update(const Eigen::Vector3d& z, const Eigen::Matrix3d& R, Time stamp,
                                  const ConsiderSensitivity& L_in) {
  const ConsiderSensitivity L = o_.consider_calibration ? L_in : ConsiderSensitivity::Zero();
  if (!z.allFinite() || !R.allFinite() || !L.allFinite()) {
    last_d2_ = std::numeric_limits<double>::quiet_NaN();
    return UpdateResult::kNotFinite;
  }
  if (!covariance_problem(R, o_).empty()) {
    last_d2_ = std::numeric_limits<double>::quiet_NaN();
    return UpdateResult::kSingularCovariance;
  }
  const bool consider = !L.isZero() || !C_.isZero();
  if (!L.isZero() && !covariance_problem(symmetric(R - L * L.transpose()), o_).empty()) {
    // R − L Lᵀ is the independent part R_v of the observation: it must be a covariance.
    last_d2_ = std::numeric_limits<double>::quiet_NaN();
    return UpdateResult::kCalibrationExceedsCovariance;
  }
  if (!initialised_) {
    reset_to(z, R, L, stamp);
    return UpdateResult::kInitialised;
  }
  if (stamp < stamp_) return UpdateResult::kOutOfOrder;

  // Prediction (random walk, F = I): P⁻ = P + q·Δt·I (ε is constant: C unchanged).
  const Eigen::Matrix3d P_pred = predicted_covariance(stamp);
  const Eigen::Vector3d nu = z - x_;
  // S = P − C Lᵀ − L Cᵀ + R (file brief; = P + R without calibration sensitivity).
  const Eigen::Matrix3d PHt = P_pred - C_ * L.transpose();
  const Eigen::Matrix3d S = symmetric(PHt - L * C_.transpose() + R);
  const Eigen::LDLT<Eigen::Matrix3d> S_ldlt(S);
  last_d2_ = nu.dot(S_ldlt.solve(nu));
  if (o_.gate && !(last_d2_ <= o_.gate_chi2)) {
    if (o_.reinit_after_gated <= 0) return UpdateResult::kGated;
    const double d2 = last_d2_;
    const bool restarted = refused_observation(z, R, L, stamp);
    last_d2_ = d2;  // against the estimate refused
    return restarted ? UpdateResult::kReinitialised : UpdateResult::kGated;
  }
  if (consider) {
    // Schmidt-Kalman update (file brief): K = (P − C Lᵀ) S⁻¹, x⁺ = x + K ν, P⁺ = P − K S Kᵀ,
    // C⁺ = C − K (C − L); the calibration's own covariance (I) is never reduced.
    const Eigen::Matrix3d K = S_ldlt.solve(PHt.transpose()).transpose();
    const Eigen::Vector3d x_new = x_ + K * nu;
    const Eigen::Matrix3d P_new = symmetric(P_pred - K * S * K.transpose());
    const ConsiderSensitivity C_new = C_ - K * (C_ - L);
    if (!x_new.allFinite() || !P_new.allFinite() || !covariance_problem(P_new, o_).empty()) {
      return UpdateResult::kSingularCovariance;
    }
    x_ = x_new;
    P_ = P_new;
    Y_ = inverse_spd(P_new);
    C_ = C_new;
    stamp_ = stamp;
    ++updates_;
    gated_in_a_row_ = 0;
    refused_.clear();
    return UpdateResult::kFused;
  }
  // Information form: Y⁺ = P⁻⁻¹ + R⁻¹, y⁺ = P⁻⁻¹x + R⁻¹z.
  const Eigen::Matrix3d Y_pred = inverse_spd(P_pred);
  const Eigen::Matrix3d R_inv = inverse_spd(R);
  const Eigen::Matrix3d Y_new = symmetric(Y_pred + R_inv);
  const Eigen::Vector3d y_new = Y_pred * x_ + R_inv * z;
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(Y_new);
  const Eigen::Vector3d x_new = ldlt.solve(y_new);
  const Eigen::Matrix3d P_new = symmetric(ldlt.solve(Eigen::Matrix3d::Identity()));
  if (!x_new.allFinite() || !P_new.allFinite()) return UpdateResult::kSingularCovariance;
  x_ = x_new;
  P_ = P_new;
  Y_ = Y_new;
  stamp_ = stamp;
  ++updates_;
  gated_in_a_row_ = 0;
  refused_.clear();
  return UpdateResult::kFused;
}

double nees(const Eigen::Vector3d& x, const Eigen::Matrix3d& P, const Eigen::Vector3d& x_true) {
  const Eigen::LLT<Eigen::Matrix3d> llt(symmetric(P));
  if (llt.info() != Eigen::Success || !x.allFinite() || !x_true.allFinite()) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const Eigen::Vector3d e = x - x_true;
  return e.dot(llt.solve(e));
}

}  // namespace encircle::nbv
