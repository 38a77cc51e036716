#include "encircle/target_estimator/target_estimator.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "encircle/core/check.hpp"
#include "encircle/core/quantile.hpp"

namespace encircle::target_estimator {

const char* to_string(TargetState s) {
  switch (s) {
    case TargetState::kNeverSeen:
      return "NEVER_SEEN";
    case TargetState::kTracking:
      return "TRACKING";
    case TargetState::kLost:
      return "LOST";
  }
  return "?";
}

const char* to_string(BatchOutcome o) {
  switch (o) {
    case BatchOutcome::kTick:
      return "tick";
    case BatchOutcome::kAccepted:
      return "accepted";
    case BatchOutcome::kOutOfOrder:
      return "out_of_order";
    case BatchOutcome::kTooFewFinitePoints:
      return "too_few_finite_points";
    case BatchOutcome::kTooFewAfterGate:
      return "too_few_after_gate";
    case BatchOutcome::kNotSeparated:
      return "not_separated";
    case BatchOutcome::kAcquiring:
      return "acquiring";
  }
  return "?";
}

void TargetEstimatorOptions::validate() const {
  OptionChecker c("target_estimator");
  c.gt("max_target_speed_mps", max_target_speed_mps, 0.0)
      .finite("max_target_speed_mps", max_target_speed_mps);
  c.ge("gate_margin_m", gate_margin_m, 0.0).finite("gate_margin_m", gate_margin_m);
  c.gt("initial_gate_radius_m", initial_gate_radius_m, 0.0)
      .finite("initial_gate_radius_m", initial_gate_radius_m);
  c.ge("min_points", min_points, std::size_t{1});
  c.gt("position_time_constant_s", position_time_constant_s, 0.0)
      .finite("position_time_constant_s", position_time_constant_s);
  c.gt("height_time_constant_s", height_time_constant_s, 0.0)
      .finite("height_time_constant_s", height_time_constant_s);
  c.in("height_percentile", height_percentile, 0.5, 1.0);
  c.finite("floor_z_m", floor_z_m);
  c.gt("lost_timeout_s", lost_timeout_s, 0.0).finite("lost_timeout_s", lost_timeout_s);
  c.gt("velocity_window_s", velocity_window_s, 0.0).finite("velocity_window_s", velocity_window_s);
  c.in("surface_offset_m", surface_offset_m, 0.0, 5.0);
  c.gt("min_position_sigma_m", min_position_sigma_m, 0.0)
      .finite("min_position_sigma_m", min_position_sigma_m);
  c.ge("process_speed_sigma_mps", process_speed_sigma_mps, 0.0)
      .finite("process_speed_sigma_mps", process_speed_sigma_mps);
  c.ge("acquire_window_s", acquire_window_s, 0.0).finite("acquire_window_s", acquire_window_s);
  c.ge("acquire_min_travel_m", acquire_min_travel_m, 0.0)
      .finite("acquire_min_travel_m", acquire_min_travel_m);
  c.gt("acquire_max_residual_m", acquire_max_residual_m, 0.0)
      .finite("acquire_max_residual_m", acquire_max_residual_m);
  c.gt("acquire_max_spread_m", acquire_max_spread_m, 0.0)
      .finite("acquire_max_spread_m", acquire_max_spread_m);
  c.in("acquire_spread_quantile", acquire_spread_quantile, 0.0, 1.0);
  c.in("acquire_min_share", acquire_min_share, 0.0, 1.0);
  c.ge("acquire_max_jump_m", acquire_max_jump_m, 0.0)
      .finite("acquire_max_jump_m", acquire_max_jump_m);
  c.gt("acquire_max_gap_s", acquire_max_gap_s, 0.0).finite("acquire_max_gap_s", acquire_max_gap_s);
  c.nested([&] { median.validate(); });
  c.throw_if_any();
}

TargetEstimator::TargetEstimator(TargetEstimatorOptions options) : options_(std::move(options)) {
  options_.validate();
  reset();
}

void TargetEstimator::reset() {
  estimate_ = TargetEstimate{};
  estimate_.reason = "never seen";
  last_batch_stamp_.reset();
  filtered_xy_.setZero();
  filtered_height_m_ = 0.0;
  filter_covariance_.setZero();
  window_.clear();
  candidate_.clear();
}

bool TargetEstimator::acquisition_step(Time stamp, const Eigen::Vector3d& centre) {
  TargetEstimate& e = estimate_;
  const TargetEstimatorOptions& o = options_;
  // Compact and separated (file brief, step 3a).
  z_.clear();
  for (const auto& p : used_) z_.push_back((p - centre).head<2>().norm());
  e.cluster_spread_m = quantile_in_place(std::span<double>(z_), o.acquire_spread_quantile,
                                         QuantileRule::kInterpolated);
  e.cluster_share = static_cast<double>(used_.size()) / static_cast<double>(finite_.size());
  // A candidate followed so far survives a non-qualifying batch only for acquire_max_gap_s.
  if (!candidate_.empty() && to_seconds(stamp - candidate_.back().stamp) > o.acquire_max_gap_s) {
    candidate_.clear();
  }
  if (e.cluster_spread_m > o.acquire_max_spread_m || e.cluster_share < o.acquire_min_share) {
    e.outcome = BatchOutcome::kNotSeparated;
    e.acquire_span_s =
        candidate_.empty() ? 0.0 : to_seconds(candidate_.back().stamp - candidate_.front().stamp);
    e.reason = fmt::format(
        "acquiring: cluster of {} of {} points not separated (spread {:.2f} m, max {:.2f}; share "
        "{:.2f}, min {:.2f})",
        used_.size(), finite_.size(), e.cluster_spread_m, o.acquire_max_spread_m, e.cluster_share,
        o.acquire_min_share);
    return false;
  }
  // Consecutive candidate medians follow each other, else the candidate starts again here.
  if (!candidate_.empty()) {
    const double dt_s = to_seconds(stamp - candidate_.back().stamp);
    const double reach_m = o.max_target_speed_mps * dt_s + o.acquire_max_jump_m;
    if ((centre - candidate_.back().position).head<2>().norm() > reach_m) candidate_.clear();
  }
  candidate_.push_back({stamp, centre});
  // The shortest suffix spanning the window.
  while (candidate_.size() > 2 && to_seconds(stamp - candidate_[1].stamp) >= o.acquire_window_s) {
    candidate_.pop_front();
  }
  const double span_s = to_seconds(stamp - candidate_.front().stamp);
  e.acquire_span_s = span_s;
  if (candidate_.size() < 3 || span_s < o.acquire_window_s) {
    e.outcome = BatchOutcome::kAcquiring;
    e.reason = fmt::format("acquiring: candidate followed for {:.2f} s of {:.2f} s ({} batches)",
                           span_s, o.acquire_window_s, candidate_.size());
    return false;
  }
  // Constant-velocity least-squares line through the horizontal medians.
  double t_mean = 0.0;
  Eigen::Vector2d p_mean = Eigen::Vector2d::Zero();
  for (const auto& c : candidate_) {
    t_mean += to_seconds(c.stamp - stamp);
    p_mean += c.position.head<2>();
  }
  const double n = static_cast<double>(candidate_.size());
  t_mean /= n;
  p_mean /= n;
  double stt = 0.0;
  Eigen::Vector2d stp = Eigen::Vector2d::Zero();
  for (const auto& c : candidate_) {
    const double dt = to_seconds(c.stamp - stamp) - t_mean;
    stt += dt * dt;
    stp += dt * (c.position.head<2>() - p_mean);
  }
  const Eigen::Vector2d v = stp / stt;
  double ss = 0.0;
  for (const auto& c : candidate_) {
    const double dt = to_seconds(c.stamp - stamp) - t_mean;
    ss += (c.position.head<2>() - (p_mean + v * dt)).squaredNorm();
  }
  e.acquire_speed_mps = v.norm();
  e.acquire_travel_m = v.norm() * span_s;
  e.acquire_residual_m = std::sqrt(ss / n);
  const bool moving = e.acquire_travel_m >= o.acquire_min_travel_m;
  const bool consistent = e.acquire_residual_m <= o.acquire_max_residual_m;
  const bool plausible = e.acquire_speed_mps <= o.max_target_speed_mps;
  if (moving && consistent && plausible) return true;
  e.outcome = BatchOutcome::kAcquiring;
  e.reason = fmt::format(
      "acquiring: candidate over {:.2f} s travelled {:.3f} m (min {:.3f}), residual {:.3f} m (max "
      "{:.3f}), speed {:.2f} m/s (max {:.2f})",
      span_s, e.acquire_travel_m, o.acquire_min_travel_m, e.acquire_residual_m,
      o.acquire_max_residual_m, e.acquire_speed_mps, o.max_target_speed_mps);
  return false;
}

void TargetEstimator::apply_timeout(Time now) {
  if (estimate_.state == TargetState::kTracking &&
      to_seconds(now - estimate_.last_observed) > options_.lost_timeout_s) {
    estimate_.state = TargetState::kLost;
  }
}

void TargetEstimator::refresh_outputs(Time now) {
  estimate_.stamp = now;
  estimate_.stale = estimate_.state != TargetState::kTracking;
  if (estimate_.state == TargetState::kNeverSeen) {
    estimate_.age_s = 0.0;
    return;
  }
  estimate_.age_s = std::max(0.0, to_seconds(now - estimate_.last_observed));
  const double spread_m = options_.max_target_speed_mps * estimate_.age_s;
  Eigen::Matrix3d cov = filter_covariance_;
  cov(0, 0) += spread_m * spread_m;
  cov(1, 1) += spread_m * spread_m;
  estimate_.position_covariance_m2 = cov;
  if (estimate_.state != TargetState::kTracking) estimate_.velocity_valid = false;
}

void TargetEstimator::update_velocity() {
  const Time newest = window_.back().stamp;
  while (!window_.empty() &&
         to_seconds(newest - window_.front().stamp) > options_.velocity_window_s) {
    window_.pop_front();
  }
  const double span_s = to_seconds(window_.back().stamp - window_.front().stamp);
  if (window_.size() < 3 || span_s < 0.5 * options_.velocity_window_s) {
    estimate_.velocity_valid = false;
    estimate_.velocity_world_mps.setZero();
    return;
  }
  // Least-squares slope, times relative to the newest sample (keeps the numbers small).
  double t_mean = 0.0;
  Eigen::Vector3d p_mean = Eigen::Vector3d::Zero();
  for (const auto& s : window_) {
    t_mean += to_seconds(s.stamp - newest);
    p_mean += s.position;
  }
  const double n = static_cast<double>(window_.size());
  t_mean /= n;
  p_mean /= n;
  double stt = 0.0;
  Eigen::Vector3d stp = Eigen::Vector3d::Zero();
  for (const auto& s : window_) {
    const double dt = to_seconds(s.stamp - newest) - t_mean;
    stt += dt * dt;
    stp += dt * (s.position - p_mean);
  }
  estimate_.velocity_world_mps = stp / stt;
  estimate_.velocity_valid = true;
}

const TargetEstimate& TargetEstimator::tick(Time now) {
  if (!last_batch_stamp_ || now >= *last_batch_stamp_) apply_timeout(now);
  estimate_.outcome = BatchOutcome::kTick;
  estimate_.reason = estimate_.state == TargetState::kNeverSeen
                         ? "never seen"
                         : fmt::format("{}: last observed {:.3f} s ago", to_string(estimate_.state),
                                       std::max(0.0, to_seconds(now - estimate_.last_observed)));
  estimate_.num_points_received = estimate_.num_points_nonfinite = 0;
  estimate_.num_points_gated_out = estimate_.num_points_used = 0;
  refresh_outputs(now);
  return estimate_;
}

const TargetEstimate& TargetEstimator::update(std::span<const Eigen::Vector3d> points_world_m,
                                              Time stamp) {
  return update(points_world_m, stamp, {});
}

const TargetEstimate& TargetEstimator::update(std::span<const Eigen::Vector3d> points_world_m,
                                              Time stamp,
                                              std::span<const Eigen::Vector2d> viewpoints_world_m) {
  TargetEstimate& e = estimate_;
  e.num_points_received = points_world_m.size();
  e.num_points_nonfinite = e.num_points_gated_out = e.num_points_used = 0;
  e.gate_radius_m = TargetEstimate::kNaN;
  e.initial_gate = false;
  e.median_world_m.setConstant(TargetEstimate::kNaN);
  e.measured_height_m = TargetEstimate::kNaN;
  e.median_iterations = 0;
  e.cluster_spread_m = e.cluster_share = TargetEstimate::kNaN;
  e.acquire_travel_m = e.acquire_residual_m = e.acquire_speed_mps = TargetEstimate::kNaN;
  e.acquire_span_s = 0.0;
  if (last_batch_stamp_ && stamp <= *last_batch_stamp_) {
    e.outcome = BatchOutcome::kOutOfOrder;
    e.reason =
        fmt::format("batch stamp {:.6f} s is not newer than the previous batch's {:.6f} s: ignored",
                    stamp.seconds(), last_batch_stamp_->seconds());
    return e;
  }
  last_batch_stamp_ = stamp;
  apply_timeout(stamp);

  finite_.clear();
  for (const auto& p : points_world_m) {
    if (p.allFinite()) finite_.push_back(p);
  }
  e.num_points_nonfinite = points_world_m.size() - finite_.size();
  if (finite_.size() < options_.min_points) {
    e.outcome = BatchOutcome::kTooFewFinitePoints;
    e.reason = fmt::format("{} finite points ({} received, {} non-finite): need {}", finite_.size(),
                           points_world_m.size(), e.num_points_nonfinite, options_.min_points);
    refresh_outputs(stamp);
    return e;
  }

  // Gate (seed 000 §III-A.3): expected travel from the last estimate, or around the batch median.
  const bool reinit = e.state != TargetState::kTracking;
  Eigen::Vector3d centre;
  if (reinit) {
    centre = geometric_median(finite_, options_.median).median;
    e.gate_radius_m = options_.initial_gate_radius_m;
    e.initial_gate = true;
  } else {
    centre = e.position_world_m;
    e.gate_radius_m = options_.max_target_speed_mps * to_seconds(stamp - e.last_observed) +
                      options_.gate_margin_m;
  }
  used_.clear();
  for (const auto& p : finite_) {
    if ((p - centre).norm() <= e.gate_radius_m) used_.push_back(p);
  }
  e.num_points_gated_out = finite_.size() - used_.size();
  const std::size_t needed =
      reinit ? std::max(options_.min_points, options_.min_points_to_acquire) : options_.min_points;
  if (used_.size() < needed) {
    e.outcome = BatchOutcome::kTooFewAfterGate;
    e.reason =
        fmt::format("{} of {} finite points within the {} gate of {:.2f} m: need {}", used_.size(),
                    finite_.size(), reinit ? "initial" : "travel", e.gate_radius_m, needed);
    refresh_outputs(stamp);
    return e;
  }
  // Median of this batch's cluster.
  const GeometricMedianResult gm = geometric_median(used_, options_.median);
  // Acquisition of a never-seen target: a separated, consistently moving cluster (step 3a).
  if (e.state == TargetState::kNeverSeen && options_.acquire_window_s > 0.0 &&
      !acquisition_step(stamp, gm.median)) {
    e.median_world_m = gm.median;
    refresh_outputs(stamp);
    return e;
  }
  candidate_.clear();
  e.num_points_used = used_.size();

  // Spread, height of this batch.
  e.median_world_m = gm.median;
  e.median_iterations = gm.iterations;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  z_.clear();
  for (const auto& p : used_) {
    const Eigen::Vector3d d = p - gm.median;
    scatter += d * d.transpose();
    z_.push_back(p.z());
  }
  const double n = static_cast<double>(used_.size());
  if (used_.size() > 1) scatter /= (n - 1.0);
  const double sigma2_min = options_.min_position_sigma_m * options_.min_position_sigma_m;
  const Eigen::Matrix3d cov_meas = scatter / n + sigma2_min * Eigen::Matrix3d::Identity();
  const double height_m =
      std::max(0.0, quantile_in_place(std::span<double>(z_), options_.height_percentile,
                                      QuantileRule::kInterpolated) -
                        options_.floor_z_m);
  e.measured_height_m = height_m;

  // Visible-surface bias: move the measurement away from the cameras (see surface_offset_m).
  Eigen::Vector2d measured_xy = gm.median.head<2>();
  if (options_.surface_offset_m > 0.0 && !viewpoints_world_m.empty()) {
    Eigen::Vector2d eye = Eigen::Vector2d::Zero();
    int finite_views = 0;
    for (const auto& v : viewpoints_world_m) {
      if (!v.allFinite()) continue;
      eye += v;
      ++finite_views;
    }
    if (finite_views > 0) {
      const Eigen::Vector2d away = measured_xy - eye / finite_views;
      if (away.norm() > 1e-6) measured_xy += options_.surface_offset_m * away.normalized();
    }
  }

  // Low-pass (exponential with time constants, file brief step 6).
  if (reinit) {
    filtered_xy_ = measured_xy;
    filtered_height_m_ = height_m;
    filter_covariance_ = cov_meas;
    window_.clear();
  } else {
    const double dt_s = to_seconds(stamp - e.last_observed);
    const double a_pos = 1.0 - std::exp(-dt_s / options_.position_time_constant_s);
    const double a_h = 1.0 - std::exp(-dt_s / options_.height_time_constant_s);
    filtered_xy_ += a_pos * (measured_xy - filtered_xy_);
    filtered_height_m_ += a_h * (height_m - filtered_height_m_);
    Eigen::Matrix3d q = Eigen::Matrix3d::Zero();
    const double step_m = options_.process_speed_sigma_mps * dt_s;
    q(0, 0) = q(1, 1) = step_m * step_m;
    filter_covariance_ =
        (1.0 - a_pos) * (1.0 - a_pos) * (filter_covariance_ + q) + a_pos * a_pos * cov_meas;
  }
  e.state = TargetState::kTracking;
  e.last_observed = stamp;
  e.position_world_m = Eigen::Vector3d(filtered_xy_.x(), filtered_xy_.y(),
                                       options_.floor_z_m + 0.5 * filtered_height_m_);
  e.height_m = filtered_height_m_;
  window_.push_back({stamp, e.position_world_m});
  update_velocity();
  e.outcome = BatchOutcome::kAccepted;
  e.reason = fmt::format("{} of {} points used ({} non-finite, {} outside the {} gate of {:.2f} m)",
                         e.num_points_used, e.num_points_received, e.num_points_nonfinite,
                         e.num_points_gated_out, reinit ? "initial" : "travel", e.gate_radius_m);
  refresh_outputs(stamp);
  return e;
}

}  // namespace encircle::target_estimator
