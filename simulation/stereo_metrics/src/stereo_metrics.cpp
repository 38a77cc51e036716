#include "encircle/stereo_metrics/stereo_metrics.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>

#include "encircle/core/check.hpp"
#include "encircle/io/csv.hpp"
#include "encircle/io/error.hpp"
#include "encircle/io/json.hpp"

namespace encircle::stereo_metrics {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kSubMm = 1e-3;

double nees_of(const Eigen::Vector3d& e, const Eigen::Matrix3d& P) {
  const Eigen::LLT<Eigen::Matrix3d> llt(P);
  if (llt.info() != Eigen::Success || !P.allFinite()) return kNaN;
  return e.dot(llt.solve(e));
}

io::Json opt(const std::optional<double>& v) {
  return v ? io::json_number(*v) : io::Json();
}
io::Json opt(const std::optional<int>& v) {
  return v ? io::Json(*v) : io::Json();
}
}  // namespace

std::pair<double, double> chi2_band_95(int n) {
  const double h = 1.96 * std::sqrt(6.0 / std::max(1, n));
  return {3.0 - h, 3.0 + h};
}

StereoRunMetrics::StereoRunMetrics(std::map<std::string, Eigen::Vector3d> truth, RigGeometry rig)
    : truth_(std::move(truth)), rig_(rig) {
  rig_.validate("stereo_metrics");
  if (truth_.empty()) throw InvalidArgument("stereo_metrics.targets: needs at least one target");
  for (const auto& [id, p] : truth_) {
    if (!p.allFinite()) throw InvalidArgument("stereo_metrics.targets: " + id + " is not finite");
  }
}

void StereoRunMetrics::add_measurement(std::uint32_t seq, const std::string& id,
                                       const Eigen::Vector3d& p, const Eigen::Isometry3d& T) {
  const auto it = truth_.find(id);
  if (it == truth_.end() || !p.allFinite()) return;
  const double err = (p - it->second).norm();
  const double dist = T.matrix().allFinite() ? (it->second - T.translation()).norm() : kNaN;
  measurements_[seq][id] = {err, dist};
  if (std::isfinite(dist) && single_views_.size() < 200000) single_views_.emplace_back(dist, err);
  if (dist >= 2.5 && dist <= 3.5) error_3m_sum_ += err, ++error_3m_n_;
  // Keep the last few hundred messages only (a fused iteration names a recent one).
  while (measurements_.size() > 512) measurements_.erase(measurements_.begin());
}

void StereoRunMetrics::add_iteration(int iteration, std::uint32_t observation_seq,
                                     const std::vector<Fused>& fused) {
  last_iteration_ = std::max(last_iteration_, iteration);
  iterations_.insert(iteration);
  const auto views = measurements_.find(observation_seq);
  double worst = 0.0;
  for (const auto& f : fused) {
    const auto t = truth_.find(f.id);
    if (t == truth_.end()) {
      ++unknown_;
      continue;
    }
    final_fused_[f.id] = f;
    IterationRow row;
    row.iteration = iteration;
    row.target_id = f.id;
    const Eigen::Vector3d e = f.x_world - t->second;
    row.fused_error_m = e.norm();
    row.nees = nees_of(e, f.P_world);
    row.fused_sigma_m = std::sqrt(std::max(0.0, f.P_world.trace()));
    row.measurement_error_m = kNaN;
    row.distance_m = kNaN;
    auto& [sum, n] = fused_measurement_sum_[f.id];
    if (views != measurements_.end()) {
      if (const auto m = views->second.find(f.id); m != views->second.end()) {
        row.measurement_error_m = m->second.first;
        row.distance_m = m->second.second;
        sum += m->second.first;
        ++n;
      }
    }
    row.mean_measurement_error_m = n > 0 ? sum / n : kNaN;
    if (iteration >= 2 && n > 0 && row.mean_measurement_error_m > 0.0) {
      ratio_max_ = std::max(ratio_max_, row.fused_error_m / row.mean_measurement_error_m);
    }
    if (std::isfinite(row.nees)) nees_sum_ += row.nees, ++nees_n_;
    rows_.push_back(row);
  }
  // The worst of every target's current estimate: one refused at this view (gated) keeps the
  // estimate it had, which the fused message does not repeat. No estimate yet: no figure.
  if (final_fused_.empty()) return;
  for (const auto& [id, f] : final_fused_) {
    worst = std::max(worst, (f.x_world - truth_.at(id)).norm());
  }
  worst_by_iteration_[iteration] = worst;
}

void StereoRunMetrics::add_truth_pose(const Eigen::Isometry3d& T) {
  if (!T.matrix().allFinite()) return;
  ++truth_samples_;
  if (path_.size() < 200000) path_.push_back(T.translation());
  bool all = true;
  for (const auto& [id, p] : truth_) {
    const Eigen::Vector3d q = T.inverse() * p;
    all = all && rig_.in_both_images(q);
    const double d = q.norm();
    min_distance_ = min_distance_ < 0.0 ? d : std::min(min_distance_, d);
  }
  truth_all_in_view_ += all ? 1 : 0;
}

StereoSummary StereoRunMetrics::summary() const {
  StereoSummary s;
  s.nbv_iterations = static_cast<int>(iterations_.size());
  if (!worst_by_iteration_.empty()) {
    s.target_error_final_m = worst_by_iteration_.rbegin()->second;
    std::optional<int> first;
    for (auto it = worst_by_iteration_.rbegin(); it != worst_by_iteration_.rend(); ++it) {
      if (it->second >= kSubMm) break;
      first = it->first;
    }
    s.iterations_to_sub_mm = first;
  }
  if (ratio_max_ >= 0.0) s.fused_over_mean_measurement_max = ratio_max_;
  if (nees_n_ > 0) s.fused_nees_mean = nees_sum_ / nees_n_;
  s.fused_nees_samples = nees_n_;
  if (error_3m_n_ > 0) s.single_view_error_at_3m_m = error_3m_sum_ / error_3m_n_;
  s.single_views_at_3m = error_3m_n_;
  if (truth_samples_ > 0) {
    s.targets_in_view_fraction = static_cast<double>(truth_all_in_view_) / truth_samples_;
    s.min_distance_to_target_m = min_distance_;
  }
  s.truth_samples = truth_samples_;
  s.unknown_targets = unknown_;
  s.goals = goals_;
  return s;
}

void StereoRunMetrics::set_goals(const std::string& goal_set) {
  if (goal_set != "realistic" && goal_set != "quantization") {
    throw InvalidArgument("stereo_metrics.goals = \"" + goal_set +
                          "\": must be realistic or quantization");
  }
  goals_ = goal_set;
}

void StereoRunMetrics::write(const std::filesystem::path& dir) const {
  const StereoSummary s = summary();
  io::Json j;
  j["nbv_iterations"] = s.nbv_iterations;
  j["target_error_final_m"] = opt(s.target_error_final_m);
  j["iterations_to_sub_mm"] = opt(s.iterations_to_sub_mm);
  j["fused_over_mean_measurement_max"] = opt(s.fused_over_mean_measurement_max);
  j["fused_nees_mean"] = opt(s.fused_nees_mean);
  j["fused_nees_samples"] = s.fused_nees_samples;
  if (s.fused_nees_samples > 0) {
    const auto [lo, hi] = chi2_band_95(s.fused_nees_samples);
    j["fused_nees_band_95"] = io::Json::array({io::json_number(lo), io::json_number(hi)});
  }
  j["single_view_error_at_3m_m"] = opt(s.single_view_error_at_3m_m);
  j["single_views_at_3m"] = s.single_views_at_3m;
  j["targets_in_view_fraction"] = opt(s.targets_in_view_fraction);
  j["min_distance_to_target_m"] = opt(s.min_distance_to_target_m);
  j["truth_samples"] = s.truth_samples;
  j["targets"] = static_cast<int>(truth_.size());
  j["unknown_targets"] = s.unknown_targets;
  j["goals"] = s.goals;
  io::write_json_file(dir / "summary.json", j);
  io::CsvWriter csv(dir / "stereo_metrics.csv",
                    {"iteration", "target_id", "fused_error_m", "measurement_error_m",
                     "mean_measurement_error_m", "nees", "fused_sigma_m", "distance_m"});
  for (const auto& r : rows_) {
    csv.integer(r.iteration)
        .text(r.target_id)
        .number(r.fused_error_m)
        .number(r.measurement_error_m)
        .number(r.mean_measurement_error_m)
        .number(r.nees)
        .number(r.fused_sigma_m)
        .number(r.distance_m);
    csv.end_row();
  }
  csv.close();
  const std::filesystem::path report = dir / "report.html";
  std::ofstream out(report);
  out << render_stereo_report_html(*this, dir.filename().string());
  out.close();
  if (!out) throw io::FileError(report.string() + ": cannot write the report");
}

namespace {
std::string fmt_num(double v, int digits, const std::string& unit = "") {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b + unit;
}
}  // namespace

std::vector<StereoGoal> stereo_goals(const StereoSummary& s) {
  const bool realistic = s.goals == "realistic";
  const auto lt = [](const std::optional<double>& v, double bound) -> std::optional<bool> {
    if (!v) return std::nullopt;
    return *v < bound;
  };
  std::vector<StereoGoal> g;
  g.push_back(
      {"single view at 3 m (mean, targets 2.5-3.5 m away)",
       s.single_view_error_at_3m_m ? fmt_num(*s.single_view_error_at_3m_m * 1e3, 2, " mm") : "-",
       "< 10 mm", lt(s.single_view_error_at_3m_m, 0.01), realistic});
  g.push_back(
      {"fused / mean single-view error, max over views >= 2",
       s.fused_over_mean_measurement_max ? fmt_num(*s.fused_over_mean_measurement_max, 3) : "-",
       "<= 1",
       s.fused_over_mean_measurement_max
           ? std::optional<bool>(*s.fused_over_mean_measurement_max <= 1.0)
           : std::nullopt,
       realistic});
  std::optional<bool> nees_pass;
  std::string band = "-";
  if (s.fused_nees_mean && s.fused_nees_samples > 0) {
    const auto [lo, hi] = chi2_band_95(s.fused_nees_samples);
    nees_pass = *s.fused_nees_mean >= lo && *s.fused_nees_mean <= hi;
    band = fmt_num(lo, 2) + "-" + fmt_num(hi, 2);
  }
  g.push_back({"fused NEES, mean over targets and views",
               s.fused_nees_mean ? fmt_num(*s.fused_nees_mean, 2) : "-", "in " + band, nees_pass,
               realistic});
  g.push_back(
      {"all targets inside both images",
       s.targets_in_view_fraction ? fmt_num(*s.targets_in_view_fraction * 100.0, 2, " %") : "-",
       ">= 99 %",
       s.targets_in_view_fraction ? std::optional<bool>(*s.targets_in_view_fraction >= 0.99)
                                  : std::nullopt,
       true});
  g.push_back({"final fused error, worst target",
               s.target_error_final_m ? fmt_num(*s.target_error_final_m * 1e3, 2, " mm") : "-",
               "< 3 mm", lt(s.target_error_final_m, 3e-3), realistic});
  g.push_back({"every target under 1 mm from view",
               s.iterations_to_sub_mm ? std::to_string(*s.iterations_to_sub_mm) : "never",
               "<= 20 (quantization-only run)",
               std::optional<bool>(s.iterations_to_sub_mm && *s.iterations_to_sub_mm <= 20),
               !realistic});
  return g;
}

bool stereo_goals_pass(const std::vector<StereoGoal>& goals) {
  for (const auto& g : goals) {
    if (g.required && !(g.pass && *g.pass)) return false;
  }
  return true;
}

std::string format_stereo_goals(const std::vector<StereoGoal>& goals, const std::string& goal_set) {
  std::string out = "stereo NBV goals (issue 11, " + goal_set + " run; * = required)\n";
  for (const auto& g : goals) {
    char line[256];
    std::snprintf(line, sizeof line, "%s %-54s %14s  %-30s %s\n", g.required ? "*" : " ",
                  g.name.c_str(), g.value.c_str(), g.goal.c_str(),
                  !g.pass ? "not measured" : (*g.pass ? "met" : "NOT MET"));
    out += line;
  }
  return out;
}

StereoSummary read_stereo_summary(const std::filesystem::path& path) {
  const io::Json j = io::read_json_file(path);
  const std::string where = path.string();
  if (!j.is_object() || !j.contains("nbv_iterations")) {
    throw InvalidArgument(where + ": not a stereo NBV summary (no nbv_iterations)");
  }
  const auto number = [&](const char* key) -> std::optional<double> {
    if (!j.contains(key) || j[key].is_null()) return std::nullopt;
    if (!j[key].is_number())
      throw InvalidArgument(where + ": " + key + " must be a number or null");
    return j[key].get<double>();
  };
  const auto integer = [&](const char* key) -> std::optional<int> {
    if (!j.contains(key) || j[key].is_null()) return std::nullopt;
    if (!j[key].is_number_integer()) {
      throw InvalidArgument(where + ": " + key + " must be an integer or null");
    }
    return j[key].get<int>();
  };
  StereoSummary s;
  s.nbv_iterations = integer("nbv_iterations").value_or(0);
  s.target_error_final_m = number("target_error_final_m");
  s.iterations_to_sub_mm = integer("iterations_to_sub_mm");
  s.fused_over_mean_measurement_max = number("fused_over_mean_measurement_max");
  s.fused_nees_mean = number("fused_nees_mean");
  s.fused_nees_samples = integer("fused_nees_samples").value_or(0);
  s.single_view_error_at_3m_m = number("single_view_error_at_3m_m");
  s.single_views_at_3m = integer("single_views_at_3m").value_or(0);
  s.targets_in_view_fraction = number("targets_in_view_fraction");
  s.min_distance_to_target_m = number("min_distance_to_target_m");
  s.truth_samples = integer("truth_samples").value_or(0);
  s.unknown_targets = integer("unknown_targets").value_or(0);
  if (j.contains("goals")) {
    if (!j["goals"].is_string()) throw InvalidArgument(where + ": goals must be a string");
    s.goals = j["goals"].get<std::string>();
    if (s.goals != "realistic" && s.goals != "quantization") {
      throw InvalidArgument(where + ": goals = \"" + s.goals +
                            "\": must be realistic or quantization");
    }
  }
  return s;
}

}  // namespace encircle::stereo_metrics
