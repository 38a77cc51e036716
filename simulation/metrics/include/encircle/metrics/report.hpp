#pragma once
/// @file
/// The run report: one self-contained HTML page (inline SVG and CSS, no scripts, fonts or network)
/// with the top-down trajectories and desired orbit circles (seed 000 Fig. 6), yaw / ratio /
/// neighbour error over time, ground truth vs the system's estimate (Figs. 7–9, with the FOV
/// limit and the "too close" line), cameras seeing the target, distances, localisation errors,
/// the success criteria with pass / fail and the summary tables.
#include <string>

#include "encircle/metrics/criteria.hpp"
#include "encircle/metrics/summary.hpp"
#include "encircle/metrics/table.hpp"

namespace encircle::metrics {

/// What the report shows.
struct ReportOptions {
  std::string title = "encircle run report";
  SuccessCriteria criteria;     ///< thresholds of the pass / fail table
  int num_orbit_snapshots = 5;  ///< instants drawn with robots and the desired orbit circle
  /// Throws InvalidArgument naming every broken field.
  void validate() const;
};

/// The report page for a run's table and summary; `run_name` is shown in the header.
std::string render_report_html(const MetricsTable& table, const Summary& summary,
                               const ReportOptions& options, const std::string& run_name);

/// Reads run_dir/metrics.csv and run_dir/summary.json, writes run_dir/report.html and returns
/// its path. Throws FormatError (file:line) on malformed inputs, std::runtime_error when the
/// report cannot be written.
std::string write_report(const std::string& run_dir, const ReportOptions& options = {});

}  // namespace encircle::metrics
