#include "encircle/metrics/summary.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "encircle/core/check.hpp"
#include "json.hpp"

namespace encircle::metrics {
namespace {

constexpr int kSurroundMinCameras = 2;  // "seen by 2+" (seed 000 §IV-C)
constexpr const char* kFormat = "encircle.metrics.summary/1";
constexpr const char* kSurroundRule =
    "surround_time_s = first sample at which >= 2 cameras see the whole target and keep seeing it "
    "for surround_hold_s (null: never)";
constexpr const char* kSettleRule =
    "error and position-error statistics use samples with time_s >= settle_time_s = "
    "surround_time_s + settle_delay_s (first sample time when never surrounded); "
    "frac_time_target_seen_by_2plus uses samples with time_s >= surround_time_s; "
    "minimum distances use the whole run";

/// Mean and max of |v| over the finite values added.
struct AbsStats {
  double sum = 0.0;
  std::size_t n = 0;
  double max = kNaN;
  void add(double v) {
    if (std::isnan(v)) return;
    const double a = std::abs(v);
    sum += a;
    ++n;
    if (!(max >= a)) max = a;
  }
  double mean() const { return n ? sum / static_cast<double>(n) : kNaN; }
};

double min_finite(const std::vector<double>& v, std::size_t from = 0) {
  double m = kNaN;
  for (std::size_t i = from; i < v.size(); ++i) {
    if (!std::isnan(v[i]) && !(m <= v[i])) m = v[i];
  }
  return m;
}

template <class S>
struct NumberField {
  const char* key;
  double S::*member;
  bool required;
};

// Every numeric field of the summary, in file order. `required` ones must be present in a file.
const std::vector<NumberField<Summary>>& summary_fields() {
  static const std::vector<NumberField<Summary>> kFields = {
      {"start_time_s", &Summary::start_time_s, true},
      {"end_time_s", &Summary::end_time_s, true},
      {"duration_s", &Summary::duration_s, true},
      {"target_path_progress", &Summary::target_path_progress, false},
      {"surround_time_s", &Summary::surround_time_s, true},
      {"settle_time_s", &Summary::settle_time_s, true},
      {"frac_time_target_seen_by_2plus", &Summary::frac_time_target_seen_by_2plus, true},
      {"min_cameras_seeing_target_after_surround",
       &Summary::min_cameras_seeing_target_after_surround, false},
      {"min_robot_robot_distance_m", &Summary::min_robot_robot_distance_m, true},
      {"min_robot_target_distance_m", &Summary::min_robot_target_distance_m, true},
      {"min_robot_wall_distance_m", &Summary::min_robot_wall_distance_m, false},
      {"mean_abs_yaw_error_rad", &Summary::mean_abs_yaw_error_rad, true},
      {"max_abs_yaw_error_rad", &Summary::max_abs_yaw_error_rad, true},
      {"est_mean_abs_yaw_error_rad", &Summary::est_mean_abs_yaw_error_rad, false},
      {"est_max_abs_yaw_error_rad", &Summary::est_max_abs_yaw_error_rad, false},
      {"mean_abs_ratio_error", &Summary::mean_abs_ratio_error, true},
      {"max_abs_ratio_error", &Summary::max_abs_ratio_error, true},
      {"est_mean_abs_ratio_error", &Summary::est_mean_abs_ratio_error, false},
      {"est_max_abs_ratio_error", &Summary::est_max_abs_ratio_error, false},
      {"mean_abs_neighbour_error_rad", &Summary::mean_abs_neighbour_error_rad, true},
      {"max_abs_neighbour_error_rad", &Summary::max_abs_neighbour_error_rad, true},
      {"est_mean_abs_neighbour_error_rad", &Summary::est_mean_abs_neighbour_error_rad, false},
      {"est_max_abs_neighbour_error_rad", &Summary::est_max_abs_neighbour_error_rad, false},
      {"neighbour_error_settle_time_s", &Summary::neighbour_error_settle_time_s, false},
      {"mean_abs_yaw_error_discrepancy_rad", &Summary::mean_abs_yaw_error_discrepancy_rad, false},
      {"mean_abs_ratio_error_discrepancy", &Summary::mean_abs_ratio_error_discrepancy, false},
      {"mean_abs_neighbour_error_discrepancy_rad",
       &Summary::mean_abs_neighbour_error_discrepancy_rad, false},
      {"mean_robot_position_error_m", &Summary::mean_robot_position_error_m, false},
      {"max_robot_position_error_m", &Summary::max_robot_position_error_m, false},
      {"mean_target_position_error_m", &Summary::mean_target_position_error_m, false},
      {"max_target_position_error_m", &Summary::max_target_position_error_m, false},
      {"realtime_factor", &Summary::realtime_factor, true},
  };
  return kFields;
}

const std::vector<NumberField<RobotSummary>>& robot_fields() {
  using R = RobotSummary;
  static const std::vector<NumberField<R>> kFields = {
      {"frac_time_sees_target", &R::frac_time_sees_target, false},
      {"min_target_distance_m", &R::min_target_distance_m, false},
      {"min_wall_distance_m", &R::min_wall_distance_m, false},
      {"mean_abs_yaw_error_rad", &R::mean_abs_yaw_error_rad, true},
      {"max_abs_yaw_error_rad", &R::max_abs_yaw_error_rad, true},
      {"est_mean_abs_yaw_error_rad", &R::est_mean_abs_yaw_error_rad, false},
      {"est_max_abs_yaw_error_rad", &R::est_max_abs_yaw_error_rad, false},
      {"mean_abs_ratio_error", &R::mean_abs_ratio_error, true},
      {"max_abs_ratio_error", &R::max_abs_ratio_error, true},
      {"est_mean_abs_ratio_error", &R::est_mean_abs_ratio_error, false},
      {"est_max_abs_ratio_error", &R::est_max_abs_ratio_error, false},
      {"mean_abs_neighbour_error_rad", &R::mean_abs_neighbour_error_rad, true},
      {"max_abs_neighbour_error_rad", &R::max_abs_neighbour_error_rad, true},
      {"est_mean_abs_neighbour_error_rad", &R::est_mean_abs_neighbour_error_rad, false},
      {"est_max_abs_neighbour_error_rad", &R::est_max_abs_neighbour_error_rad, false},
      {"mean_abs_yaw_error_discrepancy_rad", &R::mean_abs_yaw_error_discrepancy_rad, false},
      {"mean_abs_ratio_error_discrepancy", &R::mean_abs_ratio_error_discrepancy, false},
      {"mean_abs_neighbour_error_discrepancy_rad", &R::mean_abs_neighbour_error_discrepancy_rad,
       false},
      {"mean_position_error_m", &R::mean_position_error_m, false},
      {"max_position_error_m", &R::max_position_error_m, false},
  };
  return kFields;
}

constexpr const char* kSlamRule =
    "SLAM samples are compared with ground truth interpolated at their own stamps. "
    "slam_ate_m: RMS of |estimated - true base position| (floor plane) of every rt/<r>/pose sample "
    "from the first on, all robots pooled (per_robot: each robot), no re-alignment; "
    "slam_scale_error_max: max |estimated / true distance between the first two robots - 1| from "
    "settle_time_s on; target region: within slam_target_margin_m of the solid cylinder "
    "circumscribing the target prism; dynamic_precision: dynamic points in the target region / all "
    "reported, samples while the "
    "target moves; dynamic_recall = D / (D + S) and target_static_share = S / (D + S), D: dynamic "
    "points and S: points of the latest rt/slam/map_points map in the target region above "
    "slam_floor_margin_m, "
    "summed over dynamic-point samples while the target moves (null without rt/slam/map_points); "
    "see simulation/metrics/README-slam.md";

const std::vector<NumberField<SlamSummary>>& slam_fields() {
  using S = SlamSummary;
  static const std::vector<NumberField<S>> kFields = {
      {"slam_ate_m", &S::ate_m, false},
      {"slam_max_position_error_m", &S::max_position_error_m, false},
      {"slam_mean_abs_yaw_error_rad", &S::mean_abs_yaw_error_rad, false},
      {"slam_scale_error_max", &S::scale_error_max, false},
      {"slam_scale_error_mean", &S::scale_error_mean, false},
      {"slam_scale_ratio_final", &S::scale_ratio_final, false},
      {"slam_scale_samples", &S::scale_samples, false},
      {"dynamic_precision", &S::dynamic_precision, false},
      {"dynamic_recall", &S::dynamic_recall, false},
      {"target_static_share", &S::target_static_share, false},
      {"slam_dynamic_points_per_frame", &S::dynamic_points_per_frame, false},
      {"slam_poses_evaluated", &S::poses_evaluated, false},
      {"slam_point_frames", &S::point_frames, false},
      {"slam_unmatched_samples", &S::unmatched_samples, false},
      {"slam_target_margin_m", &S::target_margin_m, false},
      {"slam_floor_margin_m", &S::floor_margin_m, false},
  };
  return kFields;
}

const std::vector<NumberField<SlamRobotSummary>>& slam_robot_fields() {
  using R = SlamRobotSummary;
  static const std::vector<NumberField<R>> kFields = {
      {"slam_ate_m", &R::ate_m, false},
      {"slam_max_position_error_m", &R::max_position_error_m, false},
      {"slam_mean_abs_yaw_error_rad", &R::mean_abs_yaw_error_rad, false},
      {"slam_poses", &R::poses, false},
  };
  return kFields;
}

const std::vector<NumberField<RunConfig>>& config_fields() {
  using C = RunConfig;
  static const std::vector<NumberField<C>> kFields = {
      {"desired_ratio", &C::desired_ratio, true},
      {"desired_target_distance_m", &C::desired_target_distance_m, true},
      {"desired_neighbour_angle_rad", &C::desired_neighbour_angle_rad, true},
      {"desired_neighbour_distance_m", &C::desired_neighbour_distance_m, false},
      {"horizontal_fov_rad", &C::horizontal_fov_rad, true},
      {"camera_yaw_offset_rad", &C::camera_yaw_offset_rad, false},
      {"focal_px", &C::focal_px, false},
      {"image_height_px", &C::image_height_px, false},
      {"target_height_m", &C::target_height_m, false},
      {"target_radius_m", &C::target_radius_m, false},
      {"settle_delay_s", &C::settle_delay_s, false},
      {"surround_hold_s", &C::surround_hold_s, false},
      {"neighbour_band_rad", &C::neighbour_band_rad, false},
  };
  return kFields;
}

// ---- reading ------------------------------------------------------------------------------

class Reader {
 public:
  explicit Reader(const std::string& source) : source_(source) {}

  [[noreturn]] void fail(const json::Value& at, const std::string& what) const {
    throw FormatError(source_ + ":" + std::to_string(at.line) + ":" + std::to_string(at.column) +
                      ": " + what);
  }
  const json::Value& object(const json::Value& v, const std::string& where) const {
    if (v.kind != json::Value::Kind::kObject) {
      fail(v, where + " must be an object, not " + json::kind_name(v.kind));
    }
    return v;
  }
  const json::Value* member(const json::Value& obj, const std::string& key, bool required,
                            const std::string& where) const {
    const json::Value* m = obj.find(key);
    if (m == nullptr && required) fail(obj, where + ": missing required key '" + key + "'");
    return m;
  }
  /// Number or null (NaN).
  double number(const json::Value& v, const std::string& key) const {
    if (v.kind == json::Value::Kind::kNull) return kNaN;
    if (v.kind != json::Value::Kind::kNumber) {
      fail(v, "'" + key + "' must be a number or null, not " + json::kind_name(v.kind));
    }
    return v.number;
  }
  bool boolean(const json::Value& v, const std::string& key) const {
    if (v.kind != json::Value::Kind::kBool) {
      fail(v, "'" + key + "' must be true or false, not " + json::kind_name(v.kind));
    }
    return v.boolean;
  }
  std::string string(const json::Value& v, const std::string& key) const {
    if (v.kind != json::Value::Kind::kString) {
      fail(v, "'" + key + "' must be a string, not " + json::kind_name(v.kind));
    }
    return v.string;
  }
  template <class S>
  void numbers(const json::Value& obj, const std::vector<NumberField<S>>& fields, S& out,
               const std::string& where) const {
    for (const auto& f : fields) {
      if (const json::Value* m = member(obj, f.key, f.required, where)) {
        out.*f.member = number(*m, f.key);
      }
    }
  }

 private:
  const std::string& source_;
};

}  // namespace

void SummaryOptions::validate() const {
  OptionChecker c("metrics.summary");
  c.ge("settle_delay_s", settle_delay_s, 0.0)
      .finite("settle_delay_s", settle_delay_s)
      .ge("surround_hold_s", surround_hold_s, 0.0)
      .finite("surround_hold_s", surround_hold_s)
      .gt("neighbour_band_rad", neighbour_band_rad, 0.0)
      .lt("neighbour_band_rad", neighbour_band_rad, kPi);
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

  AbsStats yaw, est_yaw, ratio, est_ratio, nb, est_nb, d_yaw, d_ratio, d_nb, pos, target_pos;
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
    AbsStats r_yaw, r_est_yaw, r_ratio, r_est_ratio, r_nb, r_est_nb, r_dyaw, r_dratio, r_dnb, r_pos;
    for (std::size_t i = settle; i < n; ++i) {
      r_yaw.add(ye[i]);
      r_est_yaw.add(eye[i]);
      r_ratio.add(re[i]);
      r_est_ratio.add(ere[i]);
      r_nb.add(ne[i]);
      r_est_nb.add(ene[i]);
      r_dyaw.add(angle_diff(eye[i], ye[i]));
      r_dratio.add(ere[i] - re[i]);
      r_dnb.add(ene[i] - ne[i]);
      r_pos.add(pe[i]);
      yaw.add(ye[i]);
      est_yaw.add(eye[i]);
      ratio.add(re[i]);
      est_ratio.add(ere[i]);
      nb.add(ne[i]);
      est_nb.add(ene[i]);
      d_yaw.add(angle_diff(eye[i], ye[i]));
      d_ratio.add(ere[i] - re[i]);
      d_nb.add(ene[i] - ne[i]);
      pos.add(pe[i]);
    }
    r.mean_abs_yaw_error_rad = r_yaw.mean();
    r.max_abs_yaw_error_rad = r_yaw.max;
    r.est_mean_abs_yaw_error_rad = r_est_yaw.mean();
    r.est_max_abs_yaw_error_rad = r_est_yaw.max;
    r.mean_abs_ratio_error = r_ratio.mean();
    r.max_abs_ratio_error = r_ratio.max;
    r.est_mean_abs_ratio_error = r_est_ratio.mean();
    r.est_max_abs_ratio_error = r_est_ratio.max;
    r.mean_abs_neighbour_error_rad = r_nb.mean();
    r.max_abs_neighbour_error_rad = r_nb.max;
    r.est_mean_abs_neighbour_error_rad = r_est_nb.mean();
    r.est_max_abs_neighbour_error_rad = r_est_nb.max;
    r.mean_abs_yaw_error_discrepancy_rad = r_dyaw.mean();
    r.mean_abs_ratio_error_discrepancy = r_dratio.mean();
    r.mean_abs_neighbour_error_discrepancy_rad = r_dnb.mean();
    r.mean_position_error_m = r_pos.mean();
    r.max_position_error_m = r_pos.max;
    s.per_robot.push_back(std::move(r));
  }
  s.mean_abs_yaw_error_rad = yaw.mean();
  s.max_abs_yaw_error_rad = yaw.max;
  s.est_mean_abs_yaw_error_rad = est_yaw.mean();
  s.est_max_abs_yaw_error_rad = est_yaw.max;
  s.mean_abs_ratio_error = ratio.mean();
  s.max_abs_ratio_error = ratio.max;
  s.est_mean_abs_ratio_error = est_ratio.mean();
  s.est_max_abs_ratio_error = est_ratio.max;
  s.mean_abs_neighbour_error_rad = nb.mean();
  s.max_abs_neighbour_error_rad = nb.max;
  s.est_mean_abs_neighbour_error_rad = est_nb.mean();
  s.est_max_abs_neighbour_error_rad = est_nb.max;
  s.mean_abs_yaw_error_discrepancy_rad = d_yaw.mean();
  s.mean_abs_ratio_error_discrepancy = d_ratio.mean();
  s.mean_abs_neighbour_error_discrepancy_rad = d_nb.mean();
  s.mean_robot_position_error_m = pos.mean();
  s.max_robot_position_error_m = pos.max;
  s.mean_target_position_error_m = target_pos.mean();
  s.max_target_position_error_m = target_pos.max;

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
  c.focal_px = metrics.camera.fy_px;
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

std::string summary_to_json(const Summary& s) {
  json::Writer w;
  w.begin_object();
  w.key("format").value(kFormat);
  w.key("robots").begin_array();
  for (const auto& r : s.robots) w.value(std::string_view(r));
  w.end_array();
  w.key("num_samples").value(static_cast<double>(s.num_samples));
  w.key("target_path_completed").value(s.target_path_completed);
  w.key("surround_rule").value(kSurroundRule);
  w.key("settle_rule").value(kSettleRule);
  for (const auto& f : summary_fields()) w.key(f.key).value(s.*f.member);
  w.key("target_error_mean_m").value(s.mean_target_position_error_m);  // the name
  if (s.slam.evaluated) {
    w.key("slam_evaluated").value(true);
    w.key("slam_rule").value(kSlamRule);
    for (const auto& f : slam_fields()) w.key(f.key).value(s.slam.*f.member);
  }

  w.key("config").begin_object();
  for (const auto& f : config_fields()) w.key(f.key).value(s.config.*f.member);
  w.key("room");
  if (s.config.has_room) {
    w.begin_object()
        .key("x_min_m")
        .value(s.config.room.x_min_m)
        .key("x_max_m")
        .value(s.config.room.x_max_m)
        .key("y_min_m")
        .value(s.config.room.y_min_m)
        .key("y_max_m")
        .value(s.config.room.y_max_m)
        .end_object();
  } else {
    w.null();
  }
  w.key("neighbour_of").begin_object();
  for (const auto& [robot, neighbour] : s.config.neighbour_of) {
    w.key(robot).value(std::string_view(neighbour));
  }
  w.end_object();
  w.key("closest_neighbour_fallback").value(s.config.closest_neighbour_fallback);
  w.end_object();

  w.key("per_robot").begin_object();
  for (const auto& r : s.per_robot) {
    w.key(r.name).begin_object();
    w.key("neighbour").value(std::string_view(r.neighbour));
    for (const auto& f : robot_fields()) w.key(f.key).value(r.*f.member);
    if (s.slam.evaluated) {
      for (const auto& sr : s.slam.per_robot) {
        if (sr.name != r.name) continue;
        for (const auto& f : slam_robot_fields()) w.key(f.key).value(sr.*f.member);
      }
    }
    w.end_object();
  }
  w.end_object();
  w.end_object();
  return w.str();
}

void write_summary_json(const std::string& path, const Summary& summary) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) throw std::runtime_error("metrics: cannot open '" + path + "' for writing");
  f << summary_to_json(summary);
  f.close();
  if (!f) throw std::runtime_error("metrics: failed writing '" + path + "'");
}

Summary parse_summary_json(std::string_view text, const std::string& source) {
  const json::Value doc = json::parse(text, source);
  const Reader rd(source);
  rd.object(doc, "the document");
  Summary s;
  if (const auto* f = rd.member(doc, "format", true, "summary")) {
    const std::string format = rd.string(*f, "format");
    if (format != kFormat) {
      rd.fail(*f, "format '" + format + "' is not '" + std::string(kFormat) + "'");
    }
  }
  const json::Value& robots = *rd.member(doc, "robots", true, "summary");
  if (robots.kind != json::Value::Kind::kArray) rd.fail(robots, "'robots' must be an array");
  for (const auto& r : robots.array) s.robots.push_back(rd.string(r, "robots[]"));
  if (const auto* v = rd.member(doc, "num_samples", true, "summary")) {
    const double ns = rd.number(*v, "num_samples");
    if (!(ns >= 0.0) || ns != std::floor(ns)) rd.fail(*v, "'num_samples' must be a count");
    s.num_samples = static_cast<std::size_t>(ns);
  }
  s.target_path_completed = rd.boolean(*rd.member(doc, "target_path_completed", true, "summary"),
                                       "target_path_completed");
  rd.numbers(doc, summary_fields(), s, "summary");
  if (const auto* ev = doc.find("slam_evaluated")) {
    s.slam.evaluated = rd.boolean(*ev, "slam_evaluated");
  }
  if (s.slam.evaluated) rd.numbers(doc, slam_fields(), s.slam, "summary");

  if (const auto* cfg = rd.member(doc, "config", false, "summary")) {
    rd.object(*cfg, "'config'");
    rd.numbers(*cfg, config_fields(), s.config, "config");
    if (const auto* room = cfg->find("room"); room && room->kind != json::Value::Kind::kNull) {
      rd.object(*room, "'config.room'");
      s.config.has_room = true;
      s.config.room.x_min_m =
          rd.number(*rd.member(*room, "x_min_m", true, "config.room"), "x_min_m");
      s.config.room.x_max_m =
          rd.number(*rd.member(*room, "x_max_m", true, "config.room"), "x_max_m");
      s.config.room.y_min_m =
          rd.number(*rd.member(*room, "y_min_m", true, "config.room"), "y_min_m");
      s.config.room.y_max_m =
          rd.number(*rd.member(*room, "y_max_m", true, "config.room"), "y_max_m");
    }
    if (const auto* nb = cfg->find("neighbour_of")) {
      rd.object(*nb, "'config.neighbour_of'");
      for (const auto& [robot, neighbour] : nb->object) {
        s.config.neighbour_of[robot] = rd.string(neighbour, "neighbour_of." + robot);
      }
    }
    if (const auto* fb = cfg->find("closest_neighbour_fallback")) {
      s.config.closest_neighbour_fallback = rd.boolean(*fb, "closest_neighbour_fallback");
    }
  }

  const json::Value& per_robot = *rd.member(doc, "per_robot", true, "summary");
  rd.object(per_robot, "'per_robot'");
  for (const auto& name : s.robots) {
    const json::Value* r = rd.member(per_robot, name, true, "per_robot");
    rd.object(*r, "'per_robot." + name + "'");
    RobotSummary rs;
    rs.name = name;
    if (const auto* nb = r->find("neighbour")) rs.neighbour = rd.string(*nb, "neighbour");
    rd.numbers(*r, robot_fields(), rs, "per_robot." + name);
    s.per_robot.push_back(std::move(rs));
    if (s.slam.evaluated) {
      SlamRobotSummary sr;
      sr.name = name;
      rd.numbers(*r, slam_robot_fields(), sr, "per_robot." + name);
      s.slam.per_robot.push_back(std::move(sr));
    }
  }
  return s;
}

Summary read_summary_json(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw FormatError(path + ": cannot open for reading");
  std::ostringstream ss;
  ss << f.rdbuf();
  return parse_summary_json(ss.str(), path);
}

}  // namespace encircle::metrics
