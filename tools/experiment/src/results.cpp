#include "encircle/experiment/results.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <set>
#include <sstream>

#include "encircle/io/csv.hpp"
#include "encircle/io/json.hpp"
#include "encircle/metrics/criteria.hpp"
#include "encircle/metrics/files.hpp"
#include "encircle/metrics/svg.hpp"

namespace encircle::experiment {
namespace fs = std::filesystem;
namespace {

double jnum(const io::Json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_number()) return kNaN;
  return j[key].get<double>();
}

void add_error(RunRecord& r, const std::string& e) {
  r.error += (r.error.empty() ? "" : "; ") + e;
}

/// Per host ports/<host>.json -> per topic delivery; controllers' counters -> stops.
void read_ports(const fs::path& dir, RunRecord& r) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    add_error(r, "no ports/ (no host wrote its port statistics)");
    return;
  }
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".json") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  struct Reader {
    std::string topic;
    double received, delivered, age_mean, age_max;
    std::int64_t missed;
  };
  std::vector<Reader> readers;
  std::map<std::string, double> written;
  std::map<std::string, double> stops;  // component.reason -> steps
  for (const auto& f : files) {
    io::Json j;
    try {
      j = io::read_json_file(f);
    } catch (const std::exception& e) {
      add_error(r, e.what());
      continue;
    }
    for (const auto& p : j.value("ports", io::Json::array())) {
      const std::string topic = p.value("topic", "");
      if (p.value("direction", "") == "out") {
        written[topic] += jnum(p, "written");
      } else {
        readers.push_back({topic, jnum(p, "received"), jnum(p, "delivered"), jnum(p, "age_mean_s"),
                           jnum(p, "age_max_s"), p.value("deadline_missed", std::int64_t{0})});
      }
    }
    const io::Json components = j.value("components", io::Json::object());
    for (const auto& [name, c] : components.items()) {
      const io::Json counters = c.value("counters", io::Json::object());
      for (const auto& [k, v] : counters.items()) {
        if (!v.is_number()) continue;
        if (k.rfind("steps_", 0) == 0) r.controller_steps += v.get<double>();
        if (k.rfind("stopped_", 0) == 0) {
          r.stopped_steps += v.get<double>();
          stops[name + "." + k.substr(8)] += v.get<double>();
        }
      }
    }
  }
  for (const auto& [k, v] : stops) {
    if (v > 0)
      r.stop_reasons +=
          (r.stop_reasons.empty() ? "" : ";") + k + "=" + std::to_string(static_cast<long long>(v));
  }
  std::map<std::string, std::pair<double, double>> age_sum;  // topic -> (sum of mean*n, n)
  std::map<std::string, double> delivery_sum;
  for (const auto& rd : readers) {
    auto& t = r.topics[rd.topic];
    t.written = written.count(rd.topic) ? written[rd.topic] : 0;
    t.received += rd.received;
    ++t.readers;
    t.deadline_missed += rd.missed;
    r.deadline_misses += rd.missed;
    if (t.written > 0) delivery_sum[rd.topic] += std::min(1.0, rd.received / t.written);
    if (!std::isnan(rd.age_mean) && rd.delivered > 0) {
      age_sum[rd.topic].first += rd.age_mean * rd.delivered;
      age_sum[rd.topic].second += rd.delivered;
    }
    if (!std::isnan(rd.age_max))
      t.age_max_s = std::isnan(t.age_max_s) ? rd.age_max : std::max(t.age_max_s, rd.age_max);
  }
  for (auto& [topic, t] : r.topics) {
    if (t.written > 0) t.delivery = delivery_sum[topic] / t.readers;
    if (age_sum[topic].second > 0) t.age_mean_s = age_sum[topic].first / age_sum[topic].second;
  }
}

void read_launch(const fs::path& file, RunRecord& r) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) {
    add_error(r, "no launch.json");
    return;
  }
  try {
    const auto j = io::read_json_file(file);
    if (!j.contains("network")) return;
    const io::Json hosts = j["network"].value("hosts", io::Json::object());
    for (const auto& [h, c] : hosts.items()) {
      r.packets_offered += c.value("tx_packets", std::uint64_t{0});
      r.packets_dropped += c.value("dropped_loss", std::uint64_t{0}) +
                           c.value("dropped_cut", std::uint64_t{0}) +
                           c.value("dropped_rate", std::uint64_t{0});
    }
  } catch (const std::exception& e) {
    add_error(r, e.what());
  }
}

/// A number cell: empty for a value the run lacks (NaN), else io's shortest round-trip form, so
/// results.csv reads back the doubles the runs wrote.
std::string cell(double v) {
  return std::isnan(v) ? std::string() : io::format_number(v);
}

/// A text cell, quoted by io's CSV rule (RFC 4180) where it needs it.
std::string quote(const std::string& s) {
  std::string out;
  io::append_field(out, s);
  return out;
}

std::string variant_of(const RunRecord& r) {
  std::string v = r.profile;
  if (r.bandwidth_mbit > 0) v += ", " + cell(r.bandwidth_mbit) + " Mbit/s";
  if (r.burst != "none") v += ", burst " + r.burst;
  return v;
}

const char* kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                         "#9467bd", "#8c564b", "#e377c2", "#17becf"};

/// One plot: y(run) against loss, a curve per variant (mean per loss level) and a dot per run.
std::string loss_plot(const std::string& title, const std::string& y_label,
                      const std::vector<RunRecord>& runs,
                      const std::function<double(const RunRecord&)>& y,
                      std::optional<double> threshold = std::nullopt,
                      std::optional<std::pair<double, double>> y_range = std::nullopt) {
  metrics::svg::Plot plot(title, "loss per link (%)", y_label);
  plot.size(560, 260);
  if (y_range) plot.y_range(y_range->first, y_range->second);
  std::vector<std::string> variants;
  for (const auto& r : runs) {
    if (std::find(variants.begin(), variants.end(), variant_of(r)) == variants.end())
      variants.push_back(variant_of(r));
  }
  bool any = false;
  for (std::size_t vi = 0; vi < variants.size(); ++vi) {
    const std::string color = kColors[vi % (sizeof kColors / sizeof *kColors)];
    std::map<double, std::pair<double, int>> by_loss;
    for (const auto& r : runs) {
      if (variant_of(r) != variants[vi]) continue;
      const double v = y(r);
      if (std::isnan(v)) continue;
      any = true;
      by_loss[r.loss_percent].first += v;
      ++by_loss[r.loss_percent].second;
      plot.marker(r.loss_percent, v, 2.5, color);
    }
    metrics::svg::Series s;
    s.label = variants[vi];
    s.style.color = color;
    for (const auto& [loss, acc] : by_loss) {
      s.x.push_back(loss);
      s.y.push_back(acc.first / acc.second);
    }
    if (!s.x.empty()) plot.add(std::move(s));
  }
  if (threshold) {
    metrics::svg::Style st;
    st.color = "#888";
    st.dashed = true;
    plot.hline(*threshold, "threshold", st);
  }
  if (!any) return "<p>" + metrics::svg::escape(title) + ": no run measured it.</p>\n";
  return plot.render() + "\n";
}

}  // namespace

std::string snake_case(const std::string& text) {
  std::string out;
  bool sep = false;
  for (char c : text) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      if (sep && !out.empty()) out += '_';
      sep = false;
      out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    } else {
      sep = true;
    }
  }
  return out;
}

RunRecord collect_run(const std::string& run_dir, const ExperimentSpec& spec, const Point& p,
                      int exit_code, double wall_s) {
  RunRecord r;
  r.manifest = spec.manifest;
  r.profile = p.profile ? p.profile->name : "manifest";
  r.burst = p.burst ? p.burst->name : "none";
  r.network = spec.network == Network::kNetns ? "netns" : "loopback";
  r.run_dir = run_dir;
  r.seed = p.seed;
  r.loss_percent = p.loss_percent;
  r.bandwidth_mbit = p.bandwidth_mbit;
  r.repeat = p.repeat;
  r.exit_code = exit_code;
  r.wall_s = wall_s;
  const fs::path dir(run_dir);
  std::error_code ec;
  metrics::SuccessCriteria criteria;
  criteria.require_target_path_completed = spec.require_path_completed;
  if (fs::is_regular_file(dir / "summary.json", ec)) {
    try {
      const auto summary = metrics::read_summary_json((dir / "summary.json").string());
      const auto results = metrics::evaluate_success(summary, criteria);
      for (const auto& c : results)
        r.criteria.push_back({snake_case(c.name), c.name, c.measured, c.pass});
      r.criteria_pass = metrics::all_pass(results);
    } catch (const std::exception& e) {
      add_error(r, e.what());
    }
  } else {
    add_error(r, "no summary.json (the metrics component did not finish)");
  }
  if (exit_code != 0) {
    add_error(r, "launch exited " + std::to_string(exit_code));
    r.criteria_pass = false;
  }
  read_ports(dir / "ports", r);
  read_launch(dir / "launch.json", r);
  return r;
}

std::string results_csv(const std::vector<RunRecord>& runs) {
  // Criterion columns in the order of the first run that has them (evaluate_success's order).
  std::vector<std::string> crit;
  for (const auto& r : runs) {
    for (const auto& c : r.criteria) {
      if (std::find(crit.begin(), crit.end(), c.key) == crit.end()) crit.push_back(c.key);
    }
  }
  std::set<std::string> topics;
  for (const auto& r : runs) {
    for (const auto& [t, s] : r.topics) topics.insert(t);
  }
  std::ostringstream o;
  o << "manifest,profile,seed,loss,burst,bandwidth_mbit,repeat,network,exit_code,wall_s,"
       "criteria_pass";
  for (const auto& c : crit) o << "," << c << "," << c << "_pass";
  for (const auto& t : topics)
    o << ",delivery:" << t << ",age_mean_s:" << t << ",age_max_s:" << t << ",deadline_missed:" << t;
  o << ",deadline_misses,controller_steps,stopped_steps,stop_reasons,packets_offered,"
       "packets_dropped,error,run_dir\n";
  for (const auto& r : runs) {
    o << quote(r.manifest) << "," << quote(r.profile) << ","
      << (r.seed ? std::to_string(*r.seed) : std::string()) << "," << cell(r.loss_percent) << ","
      << quote(r.burst) << "," << cell(r.bandwidth_mbit) << "," << r.repeat << "," << r.network
      << "," << r.exit_code << "," << cell(r.wall_s) << "," << (r.criteria_pass ? "true" : "false");
    for (const auto& key : crit) {
      auto it = std::find_if(r.criteria.begin(), r.criteria.end(),
                             [&](const CriterionValue& c) { return c.key == key; });
      if (it == r.criteria.end())
        o << ",,";
      else
        o << "," << cell(it->measured) << "," << (it->pass ? "true" : "false");
    }
    for (const auto& t : topics) {
      auto it = r.topics.find(t);
      if (it == r.topics.end()) {
        o << ",,,,";
        continue;
      }
      o << "," << cell(it->second.delivery) << "," << cell(it->second.age_mean_s) << ","
        << cell(it->second.age_max_s) << "," << it->second.deadline_missed;
    }
    o << "," << r.deadline_misses << "," << cell(r.controller_steps) << "," << cell(r.stopped_steps)
      << "," << quote(r.stop_reasons) << "," << r.packets_offered << "," << r.packets_dropped << ","
      << quote(r.error) << "," << quote(r.run_dir) << "\n";
  }
  return o.str();
}

std::string index_html(const ExperimentSpec& spec, const std::vector<RunRecord>& runs) {
  using metrics::svg::escape;
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>encircle experiment "
    << escape(spec.name)
    << "</title>\n<style>body{font-family:sans-serif;margin:1em 2em}table{border-collapse:"
       "collapse;font-size:12px}td,th{border:1px solid #ccc;padding:2px 6px}td.pass{background:"
       "#dfd}td.fail{background:#fdd}svg{margin:4px}</style></head><body>\n";
  std::size_t passed = 0;
  for (const auto& r : runs) passed += r.criteria_pass ? 1 : 0;
  o << "<h1>Experiment " << escape(spec.name) << "</h1>\n<p>" << escape(spec.file) << ": "
    << escape(spec.manifest) << ", network "
    << (spec.network == Network::kNetns ? "netns" : "loopback") << ", " << runs.size()
    << " run(s), " << passed
    << " passing every criterion. Curves: mean over seeds and repeats per loss level, one per "
       "variant (QoS profile, bandwidth cap, burst); dots: single runs.</p>\n";

  o << "<h2>Criteria</h2>\n";
  o << loss_plot(
      "runs passing every criterion", "fraction", runs,
      [](const RunRecord& r) { return r.criteria_pass ? 1.0 : 0.0; }, std::nullopt,
      std::make_pair(0.0, 1.0));
  std::vector<std::pair<std::string, std::string>> crit;  // key, name
  for (const auto& r : runs) {
    for (const auto& c : r.criteria) {
      if (std::none_of(crit.begin(), crit.end(), [&](const auto& k) { return k.first == c.key; }))
        crit.emplace_back(c.key, c.name);
    }
  }
  metrics::SuccessCriteria thresholds;
  for (const auto& [key, name] : crit) {
    std::optional<double> th;
    for (const auto& r0 : metrics::evaluate_success(metrics::Summary{}, thresholds)) {
      if (snake_case(r0.name) == key) th = r0.threshold;
    }
    const std::string k = key;
    o << loss_plot(
        name, "measured", runs,
        [k](const RunRecord& r) {
          for (const auto& c : r.criteria) {
            if (c.key == k) return c.measured;
          }
          return kNaN;
        },
        th);
  }
  o << "<h2>Delivery per topic</h2>\n<p>Samples received / written, mean over the topic's "
       "reader ports (written counts what was sent before the readers matched too).</p>\n";
  std::set<std::string> topics;
  for (const auto& r : runs) {
    for (const auto& [t, s] : r.topics) topics.insert(t);
  }
  for (const auto& t : topics) {
    o << loss_plot(
        "delivery " + t, "fraction", runs,
        [t](const RunRecord& r) {
          auto it = r.topics.find(t);
          return it == r.topics.end() ? kNaN : it->second.delivery;
        },
        std::nullopt, std::make_pair(0.0, 1.0));
  }
  o << "<h2>Stops and packets</h2>\n";
  o << loss_plot(
      "controller steps held still (stale or missing input)", "fraction", runs,
      [](const RunRecord& r) {
        return r.controller_steps > 0 ? r.stopped_steps / r.controller_steps : kNaN;
      },
      std::nullopt, std::make_pair(0.0, 1.0));
  o << loss_plot(
      "packets dropped by the faults / offered", "fraction", runs, [](const RunRecord& r) {
        return r.packets_offered > 0
                   ? static_cast<double>(r.packets_dropped) / static_cast<double>(r.packets_offered)
                   : kNaN;
      });
  o << "<h2>Runs</h2>\n<table><tr><th>run</th><th>profile</th><th>seed</th><th>loss %</th><th>"
       "burst</th><th>Mbit/s</th><th>exit</th><th>wall s</th><th>criteria</th>";
  for (const auto& [key, name] : crit) o << "<th>" << escape(name) << "</th>";
  o << "<th>stopped steps</th><th>error</th></tr>\n";
  for (const auto& r : runs) {
    o << "<tr><td>" << escape(fs::path(r.run_dir).filename().string()) << "</td><td>"
      << escape(r.profile) << "</td><td>" << (r.seed ? std::to_string(*r.seed) : "") << "</td><td>"
      << cell(r.loss_percent) << "</td><td>" << escape(r.burst) << "</td><td>"
      << cell(r.bandwidth_mbit) << "</td><td>" << r.exit_code << "</td><td>"
      << cell(std::round(r.wall_s * 10) / 10) << "</td><td class=\""
      << (r.criteria_pass ? "pass\">pass" : "fail\">fail") << "</td>";
    for (const auto& [key, name] : crit) {
      auto it = std::find_if(r.criteria.begin(), r.criteria.end(),
                             [&](const CriterionValue& c) { return c.key == key; });
      if (it == r.criteria.end()) {
        o << "<td></td>";
        continue;
      }
      std::ostringstream v;
      v.precision(4);
      v << it->measured;
      o << "<td class=\"" << (it->pass ? "pass" : "fail") << "\">" << escape(v.str()) << "</td>";
    }
    o << "<td>" << cell(r.stopped_steps) << "</td><td>" << escape(r.error) << "</td></tr>\n";
  }
  o << "</table>\n</body></html>\n";
  return o.str();
}

}  // namespace encircle::experiment
