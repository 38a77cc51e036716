#include "encircle/metrics/recorder.hpp"

#include <cmath>
#include <stdexcept>

#include "encircle/core/check.hpp"
#include "encircle/metrics/files.hpp"

namespace encircle::metrics {

MetricsRecorder::MetricsRecorder(MetricsOptions metrics, SummaryOptions summary,
                                 SlamEvalOptions slam)
    : metrics_(std::move(metrics)), summary_options_(summary), slam_(slam, metrics_.target) {
  metrics_.validate();
  summary_options_.validate();
}

bool MetricsRecorder::add(const Snapshot& snapshot) {
  if (!samples_.empty() && snapshot.stamp <= samples_.back().stamp) {
    ++dropped_;
    return false;
  }
  InstantMetrics m = compute_instant(snapshot, metrics_);
  if (robots_.empty()) {
    for (const auto& r : m.robots) robots_.push_back(r.name);
  } else {
    bool same = m.robots.size() == robots_.size();
    for (const auto& r : m.robots) {
      bool found = false;
      for (const auto& name : robots_) found = found || name == r.name;
      same = same && found;
    }
    if (!same) {
      std::string first;
      for (const auto& name : robots_) first += (first.empty() ? "" : ", ") + name;
      throw InvalidArgument(
          "metrics recorder: snapshot at t = " + std::to_string(snapshot.stamp.seconds()) +
          " s has a different robot set than the first one (" + first + ")");
    }
  }
  samples_.push_back(std::move(m));
  snapshots_.push_back(snapshot);
  slam_.add_truth(snapshot);
  for (auto& [robot, h] : heard_) {
    if (h.out || !(to_seconds(snapshot.stamp - h.last) > summary_options_.dropout_timeout_s))
      continue;
    h.out = true;
    dropouts_.push_back({robot, h.host, h.last.seconds(), snapshot.stamp.seconds(), kNaN});
  }
  return true;
}

void MetricsRecorder::add_orbit_state(const std::string& robot, const std::string& host,
                                      Time stamp) {
  auto [it, first] = heard_.try_emplace(robot, Heard{host, stamp, false});
  Heard& h = it->second;
  if (first) return;
  if (h.out) {  // back: the open dropout of this robot ends here
    for (auto e = dropouts_.rbegin(); e != dropouts_.rend(); ++e) {
      if (e->robot == robot && std::isnan(e->rejoined_s)) {
        e->rejoined_s = stamp.seconds();
        break;
      }
    }
    h.out = false;
  }
  if (stamp > h.last) h.last = stamp;
  h.host = host;
}

void MetricsRecorder::summarize_team(Summary& s) const {
  s.dropouts.clear();
  s.dropout_timeout_s = kNaN;
  s.team.reset();
  if (snapshots_.empty()) return;
  const double end_s = snapshots_.back().stamp.seconds();
  for (const auto& e : dropouts_) {
    if (std::isnan(e.rejoined_s) && end_s - e.time_s <= 2.0 * summary_options_.dropout_timeout_s)
      continue;
    s.dropouts.push_back(e);
  }
  if (s.dropouts.empty()) return;
  s.dropout_timeout_s = summary_options_.dropout_timeout_s;
  std::vector<InstantMetrics> team;
  team.reserve(snapshots_.size());
  for (Snapshot snap : snapshots_) {
    const double t = snap.stamp.seconds();
    for (auto& r : snap.robots) {
      for (const auto& e : s.dropouts) {
        if (e.robot == r.name && t >= e.time_s && (std::isnan(e.rejoined_s) || t < e.rejoined_s))
          r.in_team = false;
      }
    }
    team.push_back(compute_instant(snap, metrics_));
  }
  auto t = std::make_shared<Summary>(
      summarize(make_table(team), metrics_, summary_options_, s.realtime_factor));
  s.team = std::move(t);
}

const InstantMetrics& MetricsRecorder::last() const {
  if (samples_.empty()) throw std::logic_error("metrics recorder: last() before the first add()");
  return samples_.back();
}

MetricsTable MetricsRecorder::table() const {
  return make_table(samples_, &slam_);
}

Summary MetricsRecorder::summary(double realtime_factor) const {
  Summary s = summarize(table(), metrics_, summary_options_, realtime_factor);
  s.slam = summarize_slam(slam_, s.robots, s.settle_time_s);
  summarize_team(s);
  return s;
}

Summary MetricsRecorder::write(const std::string& run_dir, double realtime_factor) const {
  const MetricsTable t = table();
  Summary s = summarize(t, metrics_, summary_options_, realtime_factor);
  s.slam = summarize_slam(slam_, s.robots, s.settle_time_s);
  summarize_team(s);
  write_metrics_csv(run_dir + "/metrics.csv", t);
  write_summary_json(run_dir + "/summary.json", s);
  return s;
}

}  // namespace encircle::metrics
