#include "encircle/metrics/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "encircle/core/check.hpp"
#include "encircle/metrics/files.hpp"
#include "encircle/metrics/svg.hpp"
#include "format.hpp"

namespace encircle::metrics {
namespace {

constexpr const char* kTruthColor = "#2ca02c";     // seed 000 Figs. 7-8: ground truth is green
constexpr const char* kEstimateColor = "#1f77b4";  // ... and the system's measurement blue
constexpr const char* kControllerColor = "#9467bd";
constexpr const char* kLimitColor = "#d62728";  // the red limit lines of Figs. 7 and 9
constexpr const char* kTargetColor = "#d62728";
constexpr const char* kOrbitColor = "#7f7f7f";
const char* const kRobotColors[] = {"#1f77b4", "#ff7f0e", "#9467bd", "#8c564b",
                                    "#e377c2", "#17becf", "#bcbd22", "#7f7f7f"};
constexpr int kWidePlotPx = 1330;
constexpr int kHalfPlotPx = 640;
constexpr int kErrorPlotHeightPx = 270;

const char* robot_color(std::size_t i) {
  return kRobotColors[i % std::size(kRobotColors)];
}

std::string deg(double rad) {
  return fixed(rad_to_deg(rad), 2);
}
/// Degrees for labels: whole degrees unless that loses a fraction (10 → "10", 7.5 → "7.5").
std::string deg_label(double rad) {
  const double d = rad_to_deg(rad);
  return fixed(d, std::abs(d - std::round(d)) < 0.05 ? 0 : 1);
}

std::vector<double> scaled(const std::vector<double>& v, double k) {
  std::vector<double> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out[i] = v[i] * k;
  return out;
}
bool any_finite(const std::vector<double>& v) {
  return std::any_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

/// Table column or an all-NaN column when the file lacks it (older or partial runs).
class Columns {
 public:
  explicit Columns(const MetricsTable& t) : t_(t), nan_(t.num_rows(), kNaN) {}
  const std::vector<double>& operator()(const std::string& name) const {
    return t_.has(name) ? t_.column(name) : nan_;
  }

 private:
  const MetricsTable& t_;
  std::vector<double> nan_;
};

svg::Style style(const char* color, double width = 1.5, bool dashed = false, double opacity = 1.0) {
  return svg::Style{color, width, dashed, opacity};
}

void add_phase_lines(svg::Plot& p, const Summary& s) {
  if (std::isfinite(s.surround_time_s)) {
    p.vline(s.surround_time_s, "surround", style("#555", 1.0, true));
  }
  if (std::isfinite(s.surround_time_s) && std::isfinite(s.settle_time_s) &&
      s.settle_time_s > s.surround_time_s) {
    p.vline(s.settle_time_s, "settled", style("#999", 1.0, true));
  }
}

/// Truth / estimate / controller series of one error, degrees or unitless.
void add_error_series(svg::Plot& p, const Columns& c, const std::string& stem,
                      const std::string& robot, double k) {
  const auto& t = c("time_s");
  const auto& ctrl = c("ctrl_" + stem + "_" + robot);
  const auto& est = c("est_" + stem + "_" + robot);
  if (any_finite(est)) p.add({"estimate (system)", t, scaled(est, k), style(kEstimateColor, 1.4)});
  p.add({"ground truth", t, scaled(c(stem + "_" + robot), k), style(kTruthColor, 1.6)});
  if (any_finite(ctrl)) {
    p.add({"controller reported", t, scaled(ctrl, k), style(kControllerColor, 1.2, true)});
  }
}

std::string section(const std::string& title, const std::string& note) {
  return "<h2>" + svg::escape(title) + "</h2>\n" +
         (note.empty() ? "" : "<p class=\"note\">" + svg::escape(note) + "</p>\n");
}

std::string figure(const std::string& svg_text) {
  return "<div class=\"fig\">" + svg_text + "</div>\n";
}

std::string trajectory_plot(const MetricsTable& table, const Columns& c, const Summary& s,
                            const ReportOptions& o) {
  svg::Plot p("Top-down trajectories with the desired orbit (cf. seed 000 Fig. 6)", "x (m)",
              "y (m)");
  p.id("trajectories").size(kHalfPlotPx, 600).equal_aspect();
  if (s.config.has_room) {
    p.rect(s.config.room.x_min_m, s.config.room.y_min_m, s.config.room.x_max_m,
           s.config.room.y_max_m, style("#444", 2.0), "walls");
  }
  const auto robots = table.robot_names();
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const auto& r = robots[i];
    const auto& ex = c("est_x_m_" + r);
    if (any_finite(ex)) {
      p.add({r + " estimate", ex, c("est_y_m_" + r), style(robot_color(i), 1.0, true, 0.7)});
    }
    p.add({r, c("x_m_" + r), c("y_m_" + r), style(robot_color(i), 1.6)});
  }
  if (any_finite(c("est_target_x_m"))) {
    p.add({"target estimate", c("est_target_x_m"), c("est_target_y_m"),
           style(kTargetColor, 1.0, true, 0.7)});
  }
  p.add({"target", c("target_x_m"), c("target_y_m"), style(kTargetColor, 2.2)});

  // A few instants: target, robots (dot + camera direction) and the desired orbit circle.
  const auto& t = c("time_s");
  const std::size_t n = table.num_rows();
  if (n == 0) return p.render();
  std::size_t first = 0;
  if (std::isfinite(s.surround_time_s)) {
    while (first + 1 < n && t[first] < s.surround_time_s) ++first;
  }
  const int k = std::max(1, o.num_orbit_snapshots);
  const double radius = s.config.desired_target_distance_m;
  const double offset =
      std::isfinite(s.config.camera_yaw_offset_rad) ? s.config.camera_yaw_offset_rad : kPi / 2.0;
  bool labelled = false;
  for (int j = 0; j < k; ++j) {
    // Midpoints of k equal slices of [surround, end]: never both the start and the end, which
    // coincide on a closed target path.
    const std::size_t i =
        first +
        static_cast<std::size_t>(std::llround(static_cast<double>(n - 1 - first) * (j + 0.5) / k));
    const double tx = c("target_x_m")[i], ty = c("target_y_m")[i];
    if (std::isfinite(radius) && std::isfinite(tx)) {
      p.circle(tx, ty, radius, style(kOrbitColor, 1.0, true),
               labelled ? "" : ("desired orbit r = " + fixed(radius, 2, " m")));
      labelled = true;
    }
    p.marker(tx, ty, 4.5, kTargetColor);
    p.text(tx, ty, ("t = " + fixed(t[i], 0, " s")), "#555",
           j % 2 == 0 ? -6.0 : 15.0);  // alternate above / below
    for (std::size_t ri = 0; ri < robots.size(); ++ri) {
      const double x = c("x_m_" + robots[ri])[i], y = c("y_m_" + robots[ri])[i];
      const double yaw = c("yaw_rad_" + robots[ri])[i];
      if (std::isfinite(x) && std::isfinite(y)) {
        p.marker(x, y, 4.0, robot_color(ri),
                 std::isfinite(yaw) ? std::optional<double>(yaw + offset) : std::nullopt, 14.0);
      }
    }
  }
  return p.render();
}

std::string criteria_table(const std::vector<CriterionResult>& results) {
  std::string o =
      "<table class=\"crit\"><tr><th>criterion (seed 000 §IV-C)</th><th>threshold</th>"
      "<th>measured</th><th>result</th></tr>\n";
  for (const auto& r : results) {
    o += std::string("<tr><td>") + svg::escape(r.name) + "</td><td>" + svg::escape(r.rule) +
         "</td><td>" + svg::escape(r.measured_text) + "</td><td class=\"" +
         (r.pass ? "pass\">PASS" : "fail\">FAIL") + "</td></tr>\n";
  }
  return o + "</table>\n";
}

struct Row {
  std::string label;
  std::string value;
};

std::string key_table(const std::vector<Row>& rows) {
  std::string o = "<table class=\"kv\">\n";
  for (const auto& r : rows) {
    o += "<tr><td>" + svg::escape(r.label) + "</td><td>" + svg::escape(r.value) + "</td></tr>\n";
  }
  return o + "</table>\n";
}

std::string per_robot_table(const Summary& s) {
  struct Stat {
    const char* label;
    std::string (*get)(const RobotSummary&);
  };
  static const Stat kStats[] = {
      {"neighbour",
       [](const RobotSummary& r) {
         return r.neighbour.empty() ? std::string("none") : r.neighbour;
       }},
      {"time seeing the whole target after surround",
       [](const RobotSummary& r) { return fixed(100.0 * r.frac_time_sees_target, 1, " %"); }},
      {"mean / max |yaw error|, truth (deg)",
       [](const RobotSummary& r) {
         return deg(r.errors.yaw_rad.mean) + " / " + deg(r.errors.yaw_rad.max);
       }},
      {"mean / max |yaw error|, estimate (deg)",
       [](const RobotSummary& r) {
         return deg(r.errors.est_yaw_rad.mean) + " / " + deg(r.errors.est_yaw_rad.max);
       }},
      {"mean / max |ratio error|, truth",
       [](const RobotSummary& r) {
         return fixed(r.errors.ratio.mean, 3) + " / " + fixed(r.errors.ratio.max, 3);
       }},
      {"mean / max |ratio error|, estimate",
       [](const RobotSummary& r) {
         return fixed(r.errors.est_ratio.mean, 3) + " / " + fixed(r.errors.est_ratio.max, 3);
       }},
      {"mean / max |neighbour error|, truth (deg)",
       [](const RobotSummary& r) {
         return deg(r.errors.neighbour_rad.mean) + " / " + deg(r.errors.neighbour_rad.max);
       }},
      {"mean / max |neighbour error|, estimate (deg)",
       [](const RobotSummary& r) {
         return deg(r.errors.est_neighbour_rad.mean) + " / " + deg(r.errors.est_neighbour_rad.max);
       }},
      {"mean |estimate − truth|: yaw (deg) / ratio",
       [](const RobotSummary& r) {
         return deg(r.errors.yaw_discrepancy_rad) + " / " + fixed(r.errors.ratio_discrepancy, 3);
       }},
      {"mean / max position error (m)",
       [](const RobotSummary& r) {
         return fixed(r.errors.position_m.mean, 3) + " / " + fixed(r.errors.position_m.max, 3);
       }},
      {"min distance to target (m)",
       [](const RobotSummary& r) { return fixed(r.min_target_distance_m, 2); }},
      {"min distance to a wall (m)",
       [](const RobotSummary& r) { return fixed(r.min_wall_distance_m, 2); }},
  };
  std::string o = "<table class=\"grid\"><tr><th>statistic (after settling)</th>";
  for (const auto& r : s.per_robot) o += "<th>" + svg::escape(r.name) + "</th>";
  o += "</tr>\n";
  for (const auto& st : kStats) {
    o += std::string("<tr><td>") + svg::escape(st.label) + "</td>";
    for (const auto& r : s.per_robot) o += "<td>" + svg::escape(st.get(r)) + "</td>";
    o += "</tr>\n";
  }
  return o + "</table>\n";
}

/// The SLAM against ground truth (slam.hpp): figures, pose error, scale and dynamic points.
std::string slam_section(const Columns& c, const Summary& s,
                         const std::vector<std::string>& robots) {
  const SlamSummary& sl = s.slam;
  const auto& t = c("time_s");
  std::string h = section(
      "SLAM against ground truth",
      "Every SLAM sample is compared with the ground truth at its own stamp (no re-alignment: the "
      "world frame the tags fixed). Target region: within " +
          fixed(sl.target_margin_m, 2, " m") +
          " of the cylinder around the target prism; recall and target left static count static "
          "map points (rt/slam/map_points) in that region above " +
          fixed(sl.floor_margin_m, 2, " m") +
          " while the target moves (see simulation/metrics/README-slam.md).");
  std::string per_robot_ate;
  for (const auto& r : sl.per_robot) {
    per_robot_ate += (per_robot_ate.empty() ? "" : ", ") + r.name + " " + fixed(r.ate_m, 3);
  }
  h += "<div class=\"row\"><div class=\"col\">";
  h += key_table({
      {"ATE (RMS base position error), all robots", fixed(sl.ate_m, 3, " m")},
      {"ATE per robot", per_robot_ate.empty() ? "—" : per_robot_ate + " m"},
      {"ATE after one rigid alignment of the team's frame (rotation, shift)",
       fixed(sl.ate_aligned_m, 3, " m") + " (" + deg(sl.alignment_yaw_rad) + " deg, " +
           fixed(sl.alignment_offset_m, 3, " m") + ")"},
      {"max position error / mean |yaw error|",
       fixed(sl.max_position_error_m, 3, " m") + " / " + deg(sl.mean_abs_yaw_error_rad) + " deg"},
      {"max / mean |scale ratio − 1| after settling, final ratio",
       fixed(100.0 * sl.scale_error_max, 2, " %") + " / " +
           fixed(100.0 * sl.scale_error_mean, 2, " %") + ", " + fixed(sl.scale_ratio_final, 4)},
      {"dynamic precision (3D) / recall / target left static",
       fixed(sl.dynamic_precision, 3) + " / " + fixed(sl.dynamic_recall, 3) + " / " +
           fixed(100.0 * sl.target_static_share, 1, " %")},
      {"dynamic points per frame while the target moves", fixed(sl.dynamic_points_per_frame, 1)},
      {"poses / point frames evaluated, unmatched samples", fixed(sl.poses_evaluated, 0) + " / " +
                                                                fixed(sl.point_frames, 0) + ", " +
                                                                fixed(sl.unmatched_samples, 0)},
  });
  h += "</div></div>\n<div class=\"row\">";
  {
    svg::Plot p("SLAM base position error (ATE over time)", "time (s)", "error (m)");
    p.id("slam_ate").size(kHalfPlotPx, kErrorPlotHeightPx);
    for (std::size_t i = 0; i < robots.size(); ++i) {
      p.add({robots[i], t, c("slam_position_error_m_" + robots[i]), style(robot_color(i), 1.3)});
    }
    if (std::isfinite(sl.ate_m))
      p.hline(sl.ate_m, "ATE (RMS) " + fixed(sl.ate_m, 3, " m"), style("#555", 1.0, true));
    add_phase_lines(p, s);
    h += figure(p.render());
  }
  {
    svg::Plot p("Scale: estimated / true distance between two robots", "time (s)", "ratio");
    p.id("slam_scale").size(kHalfPlotPx, kErrorPlotHeightPx);
    p.hline(1.0, "exact", style(kTruthColor, 1.2, true));
    p.add({"scale ratio", t, c("slam_scale_ratio"), style(kEstimateColor, 1.4)});
    add_phase_lines(p, s);
    h += figure(p.render());
  }
  {
    svg::Plot p("Dynamic points per frame", "time (s)", "points");
    p.id("slam_points").size(kHalfPlotPx, kErrorPlotHeightPx);
    double top = 0.0;  // counts: the axis starts at 0
    for (const char* col : {"slam_dynamic_reported", "slam_static_on_surface"}) {
      for (double v : c(col)) {
        if (std::isfinite(v)) top = std::max(top, v);
      }
    }
    p.y_range(0.0, top > 0.0 ? 1.08 * top : 1.0);
    svg::Series reported{"reported dynamic", t, c("slam_dynamic_reported"), style("#222", 1.2)};
    svg::Series near{"dynamic near the target", t, c("slam_dynamic_near_target"),
                     style(kTruthColor, 1.3)};
    svg::Series left{"static map points on the target", t, c("slam_static_on_surface"),
                     style(kLimitColor, 1.2)};
    reported.step = near.step = left.step = true;
    p.add(std::move(reported));
    p.add(std::move(near));
    if (any_finite(c("slam_static_on_surface"))) p.add(std::move(left));
    add_phase_lines(p, s);
    h += figure(p.render());
  }
  {
    svg::Plot p("Dynamic precision per frame (3D)", "time (s)", "precision");
    p.id("slam_precision").size(kHalfPlotPx, kErrorPlotHeightPx).y_range(0.0, 1.05);
    svg::Series prec{"near the target / reported", t, c("slam_dynamic_precision"),
                     style(kEstimateColor, 1.2)};
    prec.step = true;
    p.add(std::move(prec));
    if (std::isfinite(sl.dynamic_precision)) {
      p.hline(sl.dynamic_precision, "run (target moving) " + fixed(sl.dynamic_precision, 3),
              style("#555", 1.0, true));
    }
    add_phase_lines(p, s);
    h += figure(p.render());
  }
  h += "</div>\n";
  return h;
}

constexpr const char* kCss = R"(
body { font-family: "DejaVu Sans", "Liberation Sans", Arial, sans-serif; margin: 20px 28px;
       color: #222; background: #fafafa; max-width: 1360px; }
h1 { font-size: 24px; margin: 0 0 4px 0; }
h2 { font-size: 18px; margin: 26px 0 6px 0; border-bottom: 1px solid #ccc; padding-bottom: 3px; }
p.sub { margin: 0 0 12px 0; color: #555; }
p.note { margin: 2px 0 8px 0; color: #555; font-size: 13px; }
.verdict { font-size: 20px; font-weight: bold; padding: 10px 14px; border-radius: 6px;
           margin: 10px 0 12px 0; }
.verdict.pass { background: #e3f4e1; color: #1d6b1a; border: 1px solid #9fd19a; }
.verdict.fail { background: #fbe4e4; color: #9b1c1c; border: 1px solid #eba3a3; }
.row { display: flex; flex-wrap: wrap; gap: 10px; align-items: flex-start; }
.col { flex: 1 1 640px; min-width: 0; }
.stack { display: flex; flex-direction: column; }
.fig { display: inline-block; background: #fff; border: 1px solid #ddd; margin: 4px 6px 6px 0; }
table { border-collapse: collapse; background: #fff; font-size: 14px; }
td, th { border: 1px solid #ccc; padding: 4px 9px; text-align: left; }
th { background: #eee; }
td.pass { color: #1d6b1a; font-weight: bold; background: #e3f4e1; }
td.fail { color: #9b1c1c; font-weight: bold; background: #fbe4e4; }
table.kv td:first-child { color: #444; }
table.kv td:last-child { font-variant-numeric: tabular-nums; }
)";

}  // namespace

void ReportOptions::validate() const {
  OptionChecker c("metrics.report");
  c.in("num_orbit_snapshots", num_orbit_snapshots, 1, 50);
  c.throw_if_any();
  criteria.validate();
}

std::string render_report_html(const MetricsTable& table, const Summary& s, const ReportOptions& o,
                               const std::string& run_name) {
  o.validate();
  if (!table.has("time_s")) throw InvalidArgument("metrics report: the table has no time_s column");
  const Columns c(table);
  const auto robots = table.robot_names();
  const auto results = evaluate_success(s, o.criteria);
  const std::size_t failed = static_cast<std::size_t>(
      std::count_if(results.begin(), results.end(), [](const auto& r) { return !r.pass; }));
  const auto& t = c("time_s");

  std::string h;
  h.reserve(1 << 20);
  h += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>" +
       svg::escape(o.title + " — " + run_name) + "</title>\n<style>" + kCss +
       "</style></head>\n<body>\n";
  h += "<h1>" + svg::escape(o.title) + "</h1>\n";
  std::string names;
  for (const auto& r : robots) names += (names.empty() ? "" : ", ") + r;
  h += "<p class=\"sub\">run <b>" + svg::escape(run_name) + "</b> · " +
       svg::escape(fixed(s.duration_s, 1, " s")) + " simulated · " + std::to_string(s.num_samples) +
       " samples · robots " + svg::escape(names) + " · real-time factor " +
       svg::escape(fixed(s.realtime_factor, 2)) + "</p>\n";
  h += std::string("<div class=\"verdict ") +
       (failed == 0 ? "pass\">PASS — all " : "fail\">FAIL — ") +
       (failed == 0 ? std::to_string(results.size()) + " success criteria met"
                    : std::to_string(failed) + " of " + std::to_string(results.size()) +
                          " success criteria not met") +
       "</div>\n";
  for (const auto& e : s.dropouts) {  // issue 13: the criteria above judge the remaining team
    h += "<p class=\"sub\">dropout: <b>" + svg::escape(e.robot) + "</b> (host " +
         svg::escape(e.host) + ") silent from " + svg::escape(fixed(e.time_s, 2, " s")) +
         (std::isnan(e.rejoined_s) ? std::string(", never back")
                                   : ", back at " + svg::escape(fixed(e.rejoined_s, 2, " s"))) +
         " — the success criteria judge the remaining team; the summary below is the whole "
         "team's</p>\n";
  }

  // Criteria and headline numbers side by side.
  h += "<div class=\"row\"><div class=\"col\">" + section("Success criteria", "") +
       criteria_table(results) + "</div><div class=\"col\">" + section("Summary", "");
  h += key_table({
      {"target path completed", s.target_path_completed
                                    ? "yes"
                                    : ("no (" + fixed(100.0 * s.target_path_progress, 0, " %)"))},
      {"surround time (>= 2 cameras see the whole target)", fixed(s.surround_time_s, 1, " s")},
      {"settle time (errors averaged from)", fixed(s.settle_time_s, 1, " s")},
      {"time seen by >= 2 cameras after surround",
       fixed(100.0 * s.frac_time_target_seen_by_2plus, 1, " %")},
      {"min cameras seeing the target after surround",
       fixed(s.min_cameras_seeing_target_after_surround, 0)},
      {"min robot–robot / robot–target / robot–wall distance",
       fixed(s.min_robot_robot_distance_m, 2) + " / " + fixed(s.min_robot_target_distance_m, 2) +
           " / " + fixed(s.min_robot_wall_distance_m, 2, " m")},
      {"mean / max |yaw error| truth (estimate)",
       deg(s.errors.yaw_rad.mean) + " / " + deg(s.errors.yaw_rad.max) + " deg (" +
           deg(s.errors.est_yaw_rad.mean) + " / " + deg(s.errors.est_yaw_rad.max) + ")"},
      {"mean / max |ratio error| truth (estimate)",
       fixed(s.errors.ratio.mean, 3) + " / " + fixed(s.errors.ratio.max, 3) + " (" +
           fixed(s.errors.est_ratio.mean, 3) + " / " + fixed(s.errors.est_ratio.max, 3) + ")"},
      {"mean / max |neighbour error| truth (estimate)",
       deg(s.errors.neighbour_rad.mean) + " / " + deg(s.errors.neighbour_rad.max) + " deg (" +
           deg(s.errors.est_neighbour_rad.mean) + " / " + deg(s.errors.est_neighbour_rad.max) +
           ")"},
      {"neighbour error within ±" + deg_label(s.config.neighbour_band_rad) + " deg from",
       fixed(s.neighbour_error_settle_time_s, 1, " s")},
      {"mean robot / target position error",
       fixed(s.errors.position_m.mean, 3) + " / " + fixed(s.target_position_m.mean, 3, " m")},
      {"SLAM ATE / max |scale ratio − 1| / dynamic precision",
       s.slam.evaluated
           ? fixed(s.slam.ate_m, 3, " m") + " / " + fixed(100.0 * s.slam.scale_error_max, 2, " %") +
                 " / " + fixed(s.slam.dynamic_precision, 3)
           : std::string("no SLAM topics")},
      {"desired radius d̂_T / neighbour angle θ̂_N",
       fixed(s.config.desired_target_distance_m, 2, " m") + " / " +
           deg_label(s.config.desired_neighbour_angle_rad) + " deg"},
  });
  h += "</div></div>\n";

  // Fig. 6 and the team-level time series.
  h += section("Trajectories and team",
               "Solid: ground truth; dashed: the system's estimates. Dots with ticks: robots "
               "and their camera directions at evenly spaced instants after the surround, with the "
               "desired orbit "
               "circle around the target.");
  h += "<div class=\"row\"><div>" + figure(trajectory_plot(table, c, s, o)) +
       "</div><div class=\"stack\">";
  {
    svg::Plot p("Cameras seeing the whole target", "time (s)", "cameras");
    p.id("cameras")
        .size(kHalfPlotPx, 190)
        .y_range(-0.2, static_cast<double>(robots.size()) + 0.4)
        .y_tick_step(1.0);
    p.hline(2.0, "minimum (2)", style(kLimitColor, 1.2, true));
    add_phase_lines(p, s);
    svg::Series cams{"ground truth", t, c("cameras_seeing_target"), style("#222", 1.6)};
    cams.step = true;
    p.add(std::move(cams));
    h += figure(p.render());
  }
  {
    svg::Plot p("Closest approaches", "time (s)", "distance (m)");
    p.id("distances").size(kHalfPlotPx, 210);
    p.add({"robot–robot", t, c("min_robot_robot_distance_m"), style("#1f77b4")});
    p.add({"robot–target", t, c("min_robot_target_distance_m"), style("#ff7f0e")});
    if (any_finite(c("min_robot_wall_distance_m"))) {
      p.add({"robot–wall", t, c("min_robot_wall_distance_m"), style("#7f7f7f")});
    }
    p.hline(o.criteria.min_robot_robot_distance_m, "collision limit",
            style(kLimitColor, 1.2, true));
    add_phase_lines(p, s);
    h += figure(p.render());
  }
  {
    svg::Plot p("Localisation error (estimate vs ground truth)", "time (s)", "error (m)");
    p.id("localisation").size(kHalfPlotPx, 210);
    p.add({"target", t, c("target_position_error_m"), style(kTargetColor, 1.4)});
    for (std::size_t i = 0; i < robots.size(); ++i) {
      p.add({robots[i], t, c("position_error_m_" + robots[i]), style(robot_color(i), 1.2)});
    }
    add_phase_lines(p, s);
    h += figure(p.render());
  }
  h += "</div></div>\n";

  // Figs. 7-9, one plot per robot.
  const double half_fov_deg = rad_to_deg(0.5 * s.config.horizontal_fov_rad);
  h += section(
      "Yaw error (cf. seed 000 Fig. 7)",
      "Angle from the camera's optical axis to the target centre (positive: target to the left). "
      "Beyond the red lines the target centre leaves the field of view.");
  for (const auto& r : robots) {
    svg::Plot p("Yaw error — " + r, "time (s)", "yaw error (deg)");
    p.id("yaw_" + r).size(kHalfPlotPx, kErrorPlotHeightPx);
    add_error_series(p, c, "yaw_error_rad", r, rad_to_deg(1.0));
    if (std::isfinite(half_fov_deg)) {
      p.hline(half_fov_deg, "FOV limit", style(kLimitColor, 1.2));
      p.hline(-half_fov_deg, "", style(kLimitColor, 1.2));
    }
    add_phase_lines(p, s);
    h += figure(p.render());
  }
  h += section("Ratio error (cf. seed 000 Fig. 8)",
               "Target height in the image / image height − desired ratio " +
                   fixed(s.config.desired_ratio, 2) +
                   "; the band is the success threshold on the mean.");
  for (const auto& r : robots) {
    svg::Plot p("Ratio error — " + r, "time (s)", "ratio error");
    p.id("ratio_" + r).size(kHalfPlotPx, kErrorPlotHeightPx);
    p.band(-o.criteria.max_mean_abs_ratio_error, o.criteria.max_mean_abs_ratio_error,
           ("±" + fixed(o.criteria.max_mean_abs_ratio_error, 2)), kTruthColor, 0.12);
    add_error_series(p, c, "ratio_error", r, 1.0);
    add_phase_lines(p, s);
    h += figure(p.render());
  }
  // "Too close": both robots on the desired orbit closer than the collision distance, i.e. the
  // neighbour angle below 2·asin(d_min / (2·d̂_T)) (chord of the orbit, cf. seed 000 eq. 4).
  const double d_t = s.config.desired_target_distance_m;
  const double too_close_deg =
      std::isfinite(d_t) && o.criteria.min_robot_robot_distance_m < 2.0 * d_t
          ? rad_to_deg(2.0 * std::asin(0.5 * o.criteria.min_robot_robot_distance_m / d_t) -
                       s.config.desired_neighbour_angle_rad)
          : kNaN;
  h += section("Neighbour error (cf. seed 000 Fig. 9)",
               "Angle subtended at the target by the robot and its neighbour − desired " +
                   deg_label(s.config.desired_neighbour_angle_rad) +
                   " deg. Below the red line two robots on the desired orbit are closer than " +
                   fixed(o.criteria.min_robot_robot_distance_m, 2, " m") + " (too close).");
  for (const auto& r : robots) {
    if (!any_finite(c("neighbour_error_rad_" + r))) continue;
    svg::Plot p("Neighbour error — " + r, "time (s)", "neighbour error (deg)");
    p.id("neighbour_" + r).size(kHalfPlotPx, kErrorPlotHeightPx);
    p.band(-rad_to_deg(o.criteria.max_abs_neighbour_error_rad),
           rad_to_deg(o.criteria.max_abs_neighbour_error_rad),
           "±" + deg_label(o.criteria.max_abs_neighbour_error_rad) + " deg", kTruthColor, 0.12);
    add_error_series(p, c, "neighbour_error_rad", r, rad_to_deg(1.0));
    if (std::isfinite(too_close_deg)) p.hline(too_close_deg, "too close", style(kLimitColor, 1.2));
    add_phase_lines(p, s);
    h += figure(p.render());
  }

  if (s.slam.evaluated || table.has("slam_scale_ratio")) h += slam_section(c, s, robots);

  h += section("Per-robot statistics", "");
  h += per_robot_table(s);
  h += "<p class=\"note\">Surround: the first sample at which at least two cameras see the whole "
       "target. "
       "Error statistics use the samples from the settle time on (surround + " +
       svg::escape(fixed(s.config.settle_delay_s, 0, " s")) +
       "); minimum distances use the whole run. Angles are shown in degrees (summary.json keeps "
       "radians).</p>\n";
  h += "</body></html>\n";
  return h;
}

std::string write_report(const std::string& run_dir, const ReportOptions& options) {
  const Summary s = read_summary_json(run_dir + "/summary.json");
  const MetricsTable t = read_metrics_csv(run_dir + "/metrics.csv");
  std::string name = run_dir;
  while (name.size() > 1 && name.back() == '/') name.pop_back();
  if (const auto slash = name.rfind('/'); slash != std::string::npos) name = name.substr(slash + 1);
  const std::string html = render_report_html(t, s, options, name);
  const std::string path = run_dir + "/report.html";
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) throw std::runtime_error("metrics: cannot open '" + path + "' for writing");
  f << html;
  f.close();
  if (!f) throw std::runtime_error("metrics: failed writing '" + path + "'");
  return path;
}

}  // namespace encircle::metrics
