#include "encircle/metrics/summary.hpp"

#include <algorithm>
#include <cmath>

#include "encircle/core/check.hpp"

namespace encircle::metrics {
namespace {

constexpr int kSurroundMinCameras = 2;  // "seen by 2+" (seed 000 §IV-C)

/// Mean and max of |v| over the non-NaN values added.
class AbsAccumulator {
 public:
  void add(double v) {
    if (std::isnan(v)) return;
    const double a = std::abs(v);
    sum_ += a;
    ++n_;
    if (!(max_ >= a)) max_ = a;
  }
  double mean() const { return n_ ? sum_ / static_cast<double>(n_) : kNaN; }
  AbsStats stats() const { return {mean(), max_}; }

 private:
  double sum_ = 0.0;
  std::size_t n_ = 0;
  double max_ = kNaN;
};

/// One sample of a robot's error signals (metrics.csv columns, see table.hpp).
struct ErrorSample {
  double yaw, est_yaw, ratio, est_ratio, neighbour, est_neighbour, position;
};

/// OrbitErrors of the samples added.
class OrbitErrorAccumulator {
 public:
  void add(const ErrorSample& e) {
    yaw_.add(e.yaw);
    est_yaw_.add(e.est_yaw);
    ratio_.add(e.ratio);
    est_ratio_.add(e.est_ratio);
    neighbour_.add(e.neighbour);
    est_neighbour_.add(e.est_neighbour);
    d_yaw_.add(angle_diff(e.est_yaw, e.yaw));
    d_ratio_.add(e.est_ratio - e.ratio);
    d_neighbour_.add(e.est_neighbour - e.neighbour);
    position_.add(e.position);
  }
  OrbitErrors result() const {
    OrbitErrors o;
    o.yaw_rad = yaw_.stats();
    o.est_yaw_rad = est_yaw_.stats();
    o.ratio = ratio_.stats();
    o.est_ratio = est_ratio_.stats();
    o.neighbour_rad = neighbour_.stats();
    o.est_neighbour_rad = est_neighbour_.stats();
    o.yaw_discrepancy_rad = d_yaw_.mean();
    o.ratio_discrepancy = d_ratio_.mean();
    o.neighbour_discrepancy_rad = d_neighbour_.mean();
    o.position_m = position_.stats();
    return o;
  }

 private:
  AbsAccumulator yaw_, est_yaw_, ratio_, est_ratio_, neighbour_, est_neighbour_;
  AbsAccumulator d_yaw_, d_ratio_, d_neighbour_, position_;
};

double min_finite(const std::vector<double>& v, std::size_t from = 0) {
  double m = kNaN;
  for (std::size_t i = from; i < v.size(); ++i) {
    if (!std::isnan(v[i]) && !(m <= v[i])) m = v[i];
  }
  return m;
}

}  // namespace

void SummaryOptions::validate() const {
  OptionChecker c("metrics.summary");
  c.ge("settle_delay_s", settle_delay_s, 0.0)
      .finite("settle_delay_s", settle_delay_s)
      .ge("surround_hold_s", surround_hold_s, 0.0)
      .finite("surround_hold_s", surround_hold_s)
      .gt("neighbour_band_rad", neighbour_band_rad, 0.0)
      .lt("neighbour_band_rad", neighbour_band_rad, bound(kPi, "pi"))
      .gt("dropout_timeout_s", dropout_timeout_s, 0.0)
      .finite("dropout_timeout_s", dropout_timeout_s);
  c.throw_if_any();
}

Summary summarize(const MetricsTable& table, const MetricsOptions& metrics,
                  const SummaryOptions& options, double realtime_factor) {
  metrics.validate();
  options.validate();
  if (table.num_rows() == 0)
    throw InvalidArgument("metrics summary: the metrics table has no rows");
  if (std::isinf(realtime_factor) || realtime_factor < 0.0) {
    throw InvalidArgument(
        "metrics summary: realtime_factor must be >= 0 and finite (NaN: unknown)");
  }
  Summary s;
  s.robots = table.robot_names();
  s.num_samples = table.num_rows();
  s.realtime_factor = realtime_factor;
  const std::size_t n = table.num_rows();
  const auto& t = table.column("time_s");
  s.start_time_s = t.front();
  s.end_time_s = t.back();
  s.duration_s = t.back() - t.front();
  s.target_path_completed = table.column("target_path_completed").back() != 0.0;
  const auto& progress = table.column("target_path_progress");
  s.target_path_progress = *std::max_element(progress.begin(), progress.end());

  // Surround and settling (see summary.hpp).
  const auto& cams = table.column("cameras_seeing_target");
  std::size_t surround = n;
  for (std::size_t i = 0; i < n && surround == n; ++i) {
    if (cams[i] < kSurroundMinCameras) continue;
    // Held from t[i] through t[i] + surround_hold_s (and the run lasts that long)?
    std::size_t j = i;
    while (j + 1 < n && cams[j + 1] >= kSurroundMinCameras &&
           t[j + 1] <= t[i] + options.surround_hold_s)
      ++j;
    const bool run_long_enough = t.back() >= t[i] + options.surround_hold_s;
    const bool broken = j + 1 < n && t[j + 1] <= t[i] + options.surround_hold_s;  // a drop inside
    if (run_long_enough && !broken) surround = i;
  }
  if (surround < n) {
    s.surround_time_s = t[surround];
    s.settle_time_s = t[surround] + options.settle_delay_s;
    std::size_t seen = 0;
    double min_cams = cams[surround];
    for (std::size_t i = surround; i < n; ++i) {
      if (cams[i] >= kSurroundMinCameras) ++seen;
      min_cams = std::min(min_cams, cams[i]);
    }
    s.frac_time_target_seen_by_2plus =
        static_cast<double>(seen) / static_cast<double>(n - surround);
    s.min_cameras_seeing_target_after_surround = min_cams;
  } else {
    s.settle_time_s = t.front();
    s.frac_time_target_seen_by_2plus = 0.0;
  }
  std::size_t settle = 0;
  while (settle < n && t[settle] < s.settle_time_s) ++settle;

  s.min_robot_robot_distance_m = min_finite(table.column("min_robot_robot_distance_m"));
  s.min_robot_target_distance_m = min_finite(table.column("min_robot_target_distance_m"));
  s.min_robot_wall_distance_m = min_finite(table.column("min_robot_wall_distance_m"));

  OrbitErrorAccumulator pooled;
  AbsAccumulator target_pos;
  const auto& target_err = table.column("target_position_error_m");
  for (std::size_t i = settle; i < n; ++i) target_pos.add(target_err[i]);

  for (const auto& name : s.robots) {
    auto col = [&](const char* stem) -> const std::vector<double>& {
      return table.column(std::string(stem) + "_" + name);
    };
    RobotSummary r;
    r.name = name;
    if (auto it = metrics.neighbour_of.find(name); it != metrics.neighbour_of.end()) {
      r.neighbour = it->second;
    } else if (metrics.closest_neighbour_fallback && s.robots.size() > 1) {
      r.neighbour = "closest";
    }
    const auto& sees = col("sees_target");
    if (surround < n) {
      std::size_t k = 0;
      for (std::size_t i = surround; i < n; ++i) k += sees[i] != 0.0 ? 1 : 0;
      r.frac_time_sees_target = static_cast<double>(k) / static_cast<double>(n - surround);
    }
    r.min_target_distance_m = min_finite(col("target_distance_m"));
    r.min_wall_distance_m = min_finite(col("wall_distance_m"));

    const auto& ye = col("yaw_error_rad");
    const auto& eye = col("est_yaw_error_rad");
    const auto& re = col("ratio_error");
    const auto& ere = col("est_ratio_error");
    const auto& ne = col("neighbour_error_rad");
    const auto& ene = col("est_neighbour_error_rad");
    const auto& pe = col("position_error_m");
    OrbitErrorAccumulator mine;
    for (std::size_t i = settle; i < n; ++i) {
      const ErrorSample e{ye[i], eye[i], re[i], ere[i], ne[i], ene[i], pe[i]};
      mine.add(e);
      pooled.add(e);
    }
    r.errors = mine.result();
    s.per_robot.push_back(std::move(r));
  }
  s.errors = pooled.result();
  s.target_position_m = target_pos.stats();

  // Neighbour settling: the sample after the last one with any |e_N| outside the band.
  bool any_finite = false;
  std::size_t last_out = n;  // n: none outside
  for (std::size_t i = 0; i < n; ++i) {
    for (const auto& name : s.robots) {
      const double e = table.column("neighbour_error_rad_" + name)[i];
      if (std::isnan(e)) continue;
      any_finite = true;
      if (std::abs(e) > options.neighbour_band_rad) last_out = i;
    }
  }
  if (any_finite) {
    if (last_out == n)
      s.neighbour_error_settle_time_s = t.front();
    else if (last_out + 1 < n)
      s.neighbour_error_settle_time_s = t[last_out + 1];
  }

  // Config echo for the report.
  RunConfig& c = s.config;
  c.desired_ratio = metrics.desired_ratio;
  c.desired_target_distance_m = metrics.desired_target_distance_m();
  c.desired_neighbour_angle_rad = metrics.desired_neighbour_angle_rad;
  c.desired_neighbour_distance_m =
      2.0 * c.desired_target_distance_m * std::sin(0.5 * metrics.desired_neighbour_angle_rad);
  c.horizontal_fov_rad = metrics.camera.horizontal_fov_rad();
  c.camera_yaw_offset_rad = metrics.mount.yaw_offset_rad;
  c.focal_px = metrics.camera.fy_px();
  c.image_height_px = metrics.camera.height_px;
  c.target_height_m = metrics.target.height_m;
  c.target_radius_m = metrics.target.radius_m;
  c.settle_delay_s = options.settle_delay_s;
  c.surround_hold_s = options.surround_hold_s;
  c.neighbour_band_rad = options.neighbour_band_rad;
  c.has_room = metrics.room.has_value();
  if (metrics.room) c.room = *metrics.room;
  c.neighbour_of = metrics.neighbour_of;
  c.closest_neighbour_fallback = metrics.closest_neighbour_fallback;
  return s;
}

}  // namespace encircle::metrics
