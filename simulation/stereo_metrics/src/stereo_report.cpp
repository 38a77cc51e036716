// The stereo NBV run's HTML report (issue 11 "Experiments, metrics and report"): one
// self-contained page with inline SVG (simulation/metrics' plotting helper), like the orbit's.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "encircle/core/angles.hpp"
#include "encircle/metrics/svg.hpp"
#include "encircle/stereo_metrics/stereo_metrics.hpp"

namespace encircle::stereo_metrics {
namespace {

namespace svg = metrics::svg;

const char* const kColours[] = {"#d62728", "#2ca02c", "#1f77b4", "#9467bd",
                                "#ff7f0e", "#8c564b", "#e377c2", "#17becf"};

std::string colour(std::size_t i) {
  return kColours[i % (sizeof(kColours) / sizeof(*kColours))];
}

std::string num(double v, int decimals, const char* unit = "") {
  if (!std::isfinite(v)) return "—";
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f%s", decimals, v, unit);
  return buf;
}

constexpr const char* kCss = R"(
body { font-family: "DejaVu Sans", "Liberation Sans", Arial, sans-serif; margin: 20px 28px;
       color: #222; background: #fafafa; max-width: 1360px; }
h1 { font-size: 24px; margin: 0 0 4px 0; }
h2 { font-size: 18px; margin: 26px 0 6px 0; border-bottom: 1px solid #ccc; padding-bottom: 3px; }
p.sub { margin: 0 0 12px 0; color: #555; }
p.note { margin: 2px 0 8px 0; color: #555; font-size: 13px; }
.fig { display: inline-block; background: #fff; border: 1px solid #ddd; margin: 4px 6px 6px 0; }
table { border-collapse: collapse; background: #fff; font-size: 14px; }
td, th { border: 1px solid #ccc; padding: 4px 9px; text-align: left; }
th { background: #eee; }
td.pass { color: #1d6b1a; font-weight: bold; background: #e3f4e1; }
td.fail { color: #9b1c1c; font-weight: bold; background: #fbe4e4; }
)";

struct Goal {
  std::string name, value, goal;
  std::optional<bool> pass;  // nullopt: not measured
};

std::string goal_cell(const std::optional<bool>& pass) {
  if (!pass) return "<td>not measured</td>";
  return *pass ? "<td class=\"pass\">met</td>" : "<td class=\"fail\">not met</td>";
}

}  // namespace

std::string render_stereo_report_html(const StereoRunMetrics& m, const std::string& run_name) {
  const StereoSummary s = m.summary();
  const auto& rows = m.rows();
  std::vector<std::string> ids;
  for (const auto& [id, p] : m.truth()) ids.push_back(id);

  std::string h;
  h += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>stereo NBV run "
       "— " +
       svg::escape(run_name) + "</title>\n<style>" + kCss + "</style></head>\n<body>\n";
  h += "<h1>Stereo next-best-view run</h1>\n<p class=\"sub\">run <b>" + svg::escape(run_name) +
       "</b> · " + std::to_string(s.nbv_iterations) + " views fused · " +
       std::to_string(ids.size()) + " targets · " + std::to_string(s.truth_samples) +
       " ground-truth samples</p>\n";

  // Issue 11's goals; the run's goal set (summary.json "goals") marks the required ones.
  std::vector<Goal> goals;
  for (const auto& g : stereo_goals(s)) {
    goals.push_back({g.name + (g.required ? " *" : ""), g.value, g.goal, g.pass});
  }
  h += "<h2>Goals (issue 11)</h2>\n<table><tr><th>figure</th><th>measured</th><th>goal</th><th>"
       "</th></tr>\n";
  for (const auto& g : goals) {
    h += "<tr><td>" + svg::escape(g.name) + "</td><td>" + svg::escape(g.value) + "</td><td>" +
         svg::escape(g.goal) + "</td>" + goal_cell(g.pass) + "</tr>\n";
  }
  h += "</table>\n<p class=\"note\">* required of a " + svg::escape(s.goals) +
       " run · min distance to a target " +
       (s.min_distance_to_target_m ? num(*s.min_distance_to_target_m, 2, " m") : "—") +
       " · unknown target ids " + std::to_string(s.unknown_targets) + "</p>\n";

  // Error per view, per target (seed 001 Fig. 12a-b).
  {
    svg::Plot p("Fused error per view", "view", "error (mm)");
    p.id("fused_error").size(660, 320);
    for (std::size_t i = 0; i < ids.size(); ++i) {
      svg::Series se;
      se.label = ids[i];
      se.style.color = colour(i);
      for (const auto& r : rows) {
        if (r.target_id != ids[i]) continue;
        se.x.push_back(r.iteration);
        se.y.push_back(r.fused_error_m * 1e3);
      }
      if (!se.x.empty()) p.add(std::move(se));
    }
    p.hline(1.0, "1 mm", {"#555", 1.0, true, 0.8});
    p.hline(3.0, "3 mm (goal, final)", {"#999", 1.0, true, 0.8});
    h += "<h2>Error against iteration</h2>\n<div class=\"fig\">" + p.render() + "</div>\n";
  }
  // Fused vs mean single-view error (seed 001 Fig. 12: the spike is the fused above the mean).
  {
    svg::Plot p("Fused (solid) and mean single-view error so far (dashed)", "view", "error (mm)");
    p.id("fused_vs_single").size(660, 320);
    svg::Plot q("Fused / mean single-view error (> 1: seed 001's spike)", "view", "ratio");
    q.id("ratio").size(660, 320);
    for (std::size_t i = 0; i < ids.size(); ++i) {
      svg::Series f, mean, ratio;
      f.label = ids[i];
      f.style.color = mean.style.color = ratio.style.color = colour(i);
      mean.style.dashed = true;
      ratio.label = ids[i];
      for (const auto& r : rows) {
        if (r.target_id != ids[i]) continue;
        f.x.push_back(r.iteration);
        f.y.push_back(r.fused_error_m * 1e3);
        mean.x.push_back(r.iteration);
        mean.y.push_back(r.mean_measurement_error_m * 1e3);
        if (r.iteration >= 2 && r.mean_measurement_error_m > 0.0) {
          ratio.x.push_back(r.iteration);
          ratio.y.push_back(r.fused_error_m / r.mean_measurement_error_m);
        }
      }
      if (!f.x.empty()) p.add(std::move(f)), p.add(std::move(mean));
      if (!ratio.x.empty()) q.add(std::move(ratio));
    }
    q.hline(1.0, "1", {"#555", 1.0, true, 0.8});
    h += "<h2>Fused against single-view error (seed 001 Fig. 12)</h2>\n<div class=\"fig\">" +
         p.render() + "</div><div class=\"fig\">" + q.render() + "</div>\n";
  }
  // The path, the targets and the final covariance ellipses, top-down (seed 001 Fig. 12a).
  {
    svg::Plot p("Rig path, true targets and final 3σ ellipses (top-down)", "x (m)", "y (m)");
    p.id("path").size(660, 520).equal_aspect();
    svg::Series path;
    path.label = "rig (truth)";
    path.style.color = "#444";
    const auto& pts = m.rig_path();
    const std::size_t stride = std::max<std::size_t>(1, pts.size() / 4000);
    for (std::size_t k = 0; k < pts.size(); k += stride) {
      path.x.push_back(pts[k].x());
      path.y.push_back(pts[k].y());
    }
    // Scale of the ellipses: the largest 3σ semi-axis drawn as 0.15 m.
    double largest = 0.0;
    std::map<std::string, std::pair<Eigen::Vector2d, Eigen::Matrix2d>> eig;
    for (const auto& [id, f] : m.final_fused()) {
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(f.P_world.topLeftCorner<2, 2>());
      if (es.info() != Eigen::Success) continue;
      const Eigen::Vector2d ax = (3.0 * es.eigenvalues().cwiseMax(0.0).cwiseSqrt());
      largest = std::max(largest, ax.maxCoeff());
      eig[id] = {ax, es.eigenvectors()};
    }
    const double scale = largest > 0.0 ? 0.15 / largest : 1.0;
    if (!path.x.empty()) {
      p.add(path);
      p.marker(path.x.front(), path.y.front(), 4, "#444");
      p.text(path.x.front(), path.y.front(), "start");
    }
    for (std::size_t i = 0; i < ids.size(); ++i) {
      const Eigen::Vector3d& t = m.truth().at(ids[i]);
      p.marker(t.x(), t.y(), 4, colour(i));
      p.text(t.x(), t.y(), ids[i], colour(i));
      const auto it = eig.find(ids[i]);
      if (it == eig.end()) continue;
      const Eigen::Vector3d& c = m.final_fused().at(ids[i]).x_world;
      svg::Series e;
      e.style.color = colour(i);
      for (int k = 0; k <= 48; ++k) {
        const double a = 2.0 * kPi * k / 48;
        const Eigen::Vector2d q =
            it->second.second *
            Eigen::Vector2d(it->second.first.x() * std::cos(a), it->second.first.y() * std::sin(a));
        e.x.push_back(c.x() + scale * q.x());
        e.y.push_back(c.y() + scale * q.y());
      }
      p.add(std::move(e));
    }
    h += "<h2>Camera path (seed 001 Fig. 12a)</h2>\n<p class=\"note\">ellipses: the final fused "
         "covariance's 3σ in x-y, magnified " +
         num(scale, 0, "×") + " (true size: largest semi-axis " + num(largest * 1e3, 2, " mm") +
         ")</p>\n<div class=\"fig\">" + p.render() + "</div>\n";
  }
  // Error against distance (seed 001 Fig. 9): the single views and the depth σ of the model.
  {
    svg::Plot p("Single-view error against distance (seed 001 Fig. 9)", "distance (m)",
                "error (mm)");
    p.id("distance").size(660, 360);
    double dmax = 0.0;
    const auto& views = m.single_views();
    const std::size_t every = std::max<std::size_t>(1, views.size() / 3000);
    for (std::size_t k = 0; k < views.size(); k += every) {
      dmax = std::max(dmax, views[k].first);
      p.marker(views[k].first, views[k].second * 1e3, 1.6, "#1f77b4");
    }
    if (dmax <= 0.0) dmax = 4.0;
    const double fb = m.rig().f_px * m.rig().baseline_m;
    // σ_z = z² · √2 σ / (f b): the depth error of a disparity error with σ per image (seed 001 §9).
    for (const auto& [sigma, label, col] :
         {std::tuple{std::sqrt(1.0 / 12.0), "model: quantization σ = 0.29 px", "#d62728"},
          std::tuple{0.10, "model: detection σ = 0.10 px", "#2ca02c"}}) {
      svg::Series se;
      se.label = label;
      se.style.color = col;
      for (int k = 0; k <= 60; ++k) {
        const double z = 0.3 + (dmax * 1.05 - 0.3) * k / 60.0;
        se.x.push_back(z);
        se.y.push_back(z * z * std::sqrt(2.0) * sigma / fb * 1e3);
      }
      p.add(std::move(se));
    }
    h += "<h2>Error against distance (seed 001 Fig. 9)</h2>\n<p class=\"note\">dots: the " +
         std::to_string(m.single_views().size()) +
         " single-view triangulations (every pair, fused or not); lines: the depth σ of the "
         "model</p>\n<div class=\"fig\">" +
         p.render() + "</div>\n";
  }
  h += "</body></html>\n";
  return h;
}

}  // namespace encircle::stereo_metrics
