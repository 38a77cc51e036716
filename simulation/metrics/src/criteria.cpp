#include "encircle/metrics/criteria.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "encircle/core/check.hpp"
#include "format.hpp"

namespace encircle::metrics {
void SuccessCriteria::validate() const {
  OptionChecker c("metrics.success");
  c.in("min_frac_time_seen_by_2plus", min_frac_time_seen_by_2plus, 0.0, 1.0)
      .ge("min_robot_robot_distance_m", min_robot_robot_distance_m, 0.0)
      .ge("min_robot_target_distance_m", min_robot_target_distance_m, 0.0)
      .gt("max_mean_abs_ratio_error", max_mean_abs_ratio_error, 0.0)
      .gt("max_abs_neighbour_error_rad", max_abs_neighbour_error_rad, 0.0)
      .finite("min_robot_robot_distance_m", min_robot_robot_distance_m)
      .finite("min_robot_target_distance_m", min_robot_target_distance_m)
      .finite("max_mean_abs_ratio_error", max_mean_abs_ratio_error)
      .finite("max_abs_neighbour_error_rad", max_abs_neighbour_error_rad);
  c.throw_if_any();
}

std::vector<CriterionResult> evaluate_success(const Summary& whole, const SuccessCriteria& c) {
  c.validate();
  // After a dropout the criteria judge the team that remained (summary.hpp, Summary::team).
  const Summary& s = whole.team ? *whole.team : whole;
  std::vector<CriterionResult> out;
  {
    // Never surrounded: the target was never seen by two cameras, the criterion fails.
    const bool surrounded = !std::isnan(s.surround_time_s);
    const double m = surrounded ? s.frac_time_target_seen_by_2plus : 0.0;
    out.push_back({"target seen by >= 2 cameras after surround",
                   (">= " + fixed(100.0 * c.min_frac_time_seen_by_2plus, 1, " %")),
                   c.min_frac_time_seen_by_2plus, m,
                   surrounded ? fixed(100.0 * m, 1, " %") : "never surrounded",
                   surrounded && m >= c.min_frac_time_seen_by_2plus});
  }
  out.push_back({"min robot-robot distance (no collision)",
                 (">= " + fixed(c.min_robot_robot_distance_m, 2, " m")),
                 c.min_robot_robot_distance_m, s.min_robot_robot_distance_m,
                 fixed(s.min_robot_robot_distance_m, 2, " m"),
                 s.min_robot_robot_distance_m >= c.min_robot_robot_distance_m});
  out.push_back({"min robot-target distance (no collision)",
                 (">= " + fixed(c.min_robot_target_distance_m, 2, " m")),
                 c.min_robot_target_distance_m, s.min_robot_target_distance_m,
                 fixed(s.min_robot_target_distance_m, 2, " m"),
                 s.min_robot_target_distance_m >= c.min_robot_target_distance_m});
  out.push_back({"mean |ratio error| after settling", ("< " + fixed(c.max_mean_abs_ratio_error, 3)),
                 c.max_mean_abs_ratio_error, s.errors.ratio.mean, fixed(s.errors.ratio.mean, 3),
                 s.errors.ratio.mean < c.max_mean_abs_ratio_error});
  out.push_back({"max |neighbour error| after settling",
                 ("<= " + fixed(rad_to_deg(c.max_abs_neighbour_error_rad), 1, " deg")),
                 c.max_abs_neighbour_error_rad, s.errors.neighbour_rad.max,
                 fixed(rad_to_deg(s.errors.neighbour_rad.max), 1, " deg"),
                 s.errors.neighbour_rad.max <= c.max_abs_neighbour_error_rad});
  if (c.require_target_path_completed) {
    out.push_back({"target path completed", "yes", 1.0, s.target_path_completed ? 1.0 : 0.0,
                   s.target_path_completed
                       ? "yes"
                       : ("no (" + fixed(100.0 * s.target_path_progress, 0, " %)")),
                   s.target_path_completed});
  }
  return out;
}

bool all_pass(const std::vector<CriterionResult>& results) {
  if (results.empty()) return false;
  for (const auto& r : results) {
    if (!r.pass) return false;
  }
  return true;
}

std::string format_criteria_table(const std::vector<CriterionResult>& results) {
  std::size_t w_name = 9, w_rule = 9, w_meas = 8;  // header widths
  for (const auto& r : results) {
    w_name = std::max(w_name, r.name.size());
    w_rule = std::max(w_rule, r.rule.size());
    w_meas = std::max(w_meas, r.measured_text.size());
  }
  auto pad = [](const std::string& s, std::size_t w) { return s + std::string(w - s.size(), ' '); };
  std::string out = pad("criterion", w_name) + "  " + pad("threshold", w_rule) + "  " +
                    pad("measured", w_meas) + "  result\n";
  out += std::string(w_name + w_rule + w_meas + 12, '-') + "\n";
  for (const auto& r : results) {
    out += pad(r.name, w_name) + "  " + pad(r.rule, w_rule) + "  " + pad(r.measured_text, w_meas) +
           "  " + (r.pass ? "PASS" : "FAIL") + "\n";
  }
  return out;
}

}  // namespace encircle::metrics
