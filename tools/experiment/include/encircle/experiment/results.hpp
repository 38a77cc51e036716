#pragma once
/// @file
/// What one run of an experiment measured, read from its run directory (summary.json of the
/// metrics component, ports/<host>.json of every host, launch.json), and the sweep's two
/// outputs: results.csv (one row per run) and index.html (plots against loss, per variant).
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "encircle/experiment/spec.hpp"

namespace encircle::experiment {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Delivery on one topic, over every reader port of the deployment.
struct TopicStats {
  double written = 0;        ///< samples written on the topic, every writer
  double received = 0;       ///< samples received, summed over reader ports
  int readers = 0;           ///< reader ports
  double delivery = kNaN;    ///< mean over reader ports of received / written
  double age_mean_s = kNaN;  ///< delivery clock - source timestamp, mean over delivered samples
  double age_max_s = kNaN;
  std::int64_t deadline_missed = 0;  ///< requested deadlines missed, summed over reader ports
};

/// One evaluated criterion (metrics::evaluate_success), as a results column.
struct CriterionValue {
  std::string key;  ///< column name: the criterion's name in snake case
  std::string name;
  double measured = kNaN;
  bool pass = false;
};

struct RunRecord {
  // The point
  std::string manifest, profile, burst, network, run_dir;
  std::optional<std::int64_t> seed;
  double loss_percent = 0;
  double bandwidth_mbit = 0;
  int repeat = 0;
  // The run
  int exit_code = -1;
  double wall_s = kNaN;
  std::string error;  ///< why the run could not be judged (no summary.json, ...); empty if it was
  bool criteria_pass = false;
  std::vector<CriterionValue> criteria;
  std::map<std::string, TopicStats> topics;
  std::int64_t deadline_misses = 0;   ///< every reader port, every topic
  double controller_steps = 0;        ///< steps of every orbit controller (counters steps_*)
  double stopped_steps = 0;           ///< of which held still (counters stopped_*)
  std::string stop_reasons;           ///< "r1_controller.target_stale=12;..." (empty: none)
  std::uint64_t packets_offered = 0;  ///< netns: IPv4 packets the hosts sent, before faults
  std::uint64_t packets_dropped = 0;  ///< netns: dropped by the faults (loss, cut, cap)
};

/// Reads a finished run's directory. Missing files are not errors: they leave the fields empty
/// and `error` says what was missing (a run that failed still has a row).
RunRecord collect_run(const std::string& run_dir, const ExperimentSpec& spec, const Point& point,
                      int exit_code, double wall_s);

/// "target seen by >= 2 cameras after surround" -> "target_seen_by_2_cameras_after_surround".
std::string snake_case(const std::string& text);

/// results.csv: fixed columns (manifest, profile, seed, loss, burst, bandwidth_mbit, repeat,
/// network, exit_code, wall_s, criteria_pass), then per criterion its measured value and
/// `<key>_pass`, then per topic (every topic of any run, sorted) delivery, age_mean_s, age_max_s
/// and deadline_missed as `delivery:<topic>` ..., then deadline_misses, controller_steps,
/// stopped_steps, stop_reasons, packets_offered, packets_dropped, error, run_dir. RFC 4180
/// quoting where a cell needs it; empty cells for values a run lacks.
std::string results_csv(const std::vector<RunRecord>& runs);
/// index.html: self-contained (inline SVG), every criterion and every topic's delivery against
/// loss with one curve per variant (profile, bandwidth, burst; seeds and repeats averaged, each
/// run a dot), and the table of runs.
std::string index_html(const ExperimentSpec& spec, const std::vector<RunRecord>& runs);

}  // namespace encircle::experiment
