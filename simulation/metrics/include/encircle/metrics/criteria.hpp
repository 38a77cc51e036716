#pragma once
/// @file
/// The success criteria of the SFU run (seed 000 §IV-C: "keeping it in view of at least two
/// cameras at all times", "the robots never collided"; the issue's thresholds), evaluated on a
/// Summary into rows the demo prints as a table.
#include <string>
#include <vector>

#include "encircle/metrics/summary.hpp"

namespace encircle::metrics {

/// Thresholds of the success criteria.
struct SuccessCriteria {
  double min_frac_time_seen_by_2plus = 1.0;               ///< after the surround: the whole time
  double min_robot_robot_distance_m = 0.5;                ///< no collision between robots
  double min_robot_target_distance_m = 0.5;               ///< no collision with the target
  double max_mean_abs_ratio_error = 0.05;                 ///< strict: mean |ratio error| < this
  double max_abs_neighbour_error_rad = deg_to_rad(10.0);  ///< |e_N| <= this after settling
  bool require_target_path_completed = true;
  /// Throws InvalidArgument naming every broken field.
  void validate() const;
};

/// One evaluated criterion.
struct CriterionResult {
  std::string name;           ///< "target seen by >= 2 cameras after surround"
  std::string rule;           ///< threshold as text: ">= 100 %", "< 0.05", "<= 10 deg"
  double threshold = kNaN;    ///< in the summary's unit (fraction, m, rad, 1 for "true")
  double measured = kNaN;     ///< in the summary's unit; NaN when not available (fails)
  std::string measured_text;  ///< measured value as shown ("98.5 %", "0.62 m", "n/a")
  bool pass = false;
};

/// Evaluates every criterion, in a fixed order. A NaN measurement fails its criterion. A run with
/// dropouts is judged on its remaining team (Summary::team): every criterion is then about the
/// robots still in the team, collisions with a dropped robot included.
std::vector<CriterionResult> evaluate_success(const Summary& summary,
                                              const SuccessCriteria& criteria = {});
/// True when every criterion passes (and there is at least one).
bool all_pass(const std::vector<CriterionResult>& results);
/// A fixed-width text table (criterion | threshold | measured | PASS/FAIL) for terminals.
std::string format_criteria_table(const std::vector<CriterionResult>& results);

}  // namespace encircle::metrics
