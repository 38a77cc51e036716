#include "encircle/stereo_metrics/stereo_metrics.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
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
  return s;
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

}  // namespace encircle::stereo_metrics
