#include "encircle/testbed/faults.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "encircle/dds/qos_profiles.hpp"
#include "encircle/runtime/diagnostic.hpp"
#include "encircle/testbed/yaml_diagnostics.hpp"

namespace encircle::testbed {
namespace {

int yline(const YAML::Node& n) {
  return YamlDiagnostics::line(n);
}

struct Loader : YamlDiagnostics {
  using YamlDiagnostics::YamlDiagnostics;

  LinkFaults link(const YAML::Node& n, const std::string& where) {
    LinkFaults f;
    f.line = yline(n);
    if (!n.IsMap()) {
      err(n, where +
                 ": expected a map (loss_percent, direction, burst, bandwidth_mbit, "
                 "bandwidth_burst_kbytes, cuts)");
      return f;
    }
    check_keys(
        n,
        {"loss_percent", "direction", "burst", "bandwidth_mbit", "bandwidth_burst_kbytes", "cuts"},
        where);
    if (auto v = n["loss_percent"]) {
      if (auto x = number(v, where + ".loss_percent", 0, 100, false, true, "in [0, 100)"))
        f.loss = *x / 100.0;
    }
    if (auto v = n["direction"]) {
      const std::string s = v.IsScalar() ? v.Scalar() : "";
      if (s == "both")
        f.direction = Direction::kBoth;
      else if (s == "egress")
        f.direction = Direction::kEgress;
      else if (s == "ingress")
        f.direction = Direction::kIngress;
      else
        err(v, where + ".direction = '" + s + "': must be both, egress or ingress");
    }
    if (auto v = n["bandwidth_mbit"]) {
      if (auto x = number(v, where + ".bandwidth_mbit", 0, 10000, true, false, "in (0, 10000]"))
        f.bandwidth_mbit = *x;
    }
    if (auto v = n["bandwidth_burst_kbytes"]) {
      if (auto x = number(v, where + ".bandwidth_burst_kbytes", 0, 100000, false, false,
                          "in [0, 100000]"))
        f.bandwidth_burst_kbytes = *x;
      if (!n["bandwidth_mbit"]) err(v, where + ".bandwidth_burst_kbytes without bandwidth_mbit");
    }
    if (auto b = n["burst"]) {
      const std::string w = where + ".burst";
      if (!b.IsMap()) {
        err(b, w + ": expected a map (loss_percent, on, off, start)");
      } else {
        check_keys(b, {"loss_percent", "on", "off", "start"}, w);
        Burst burst;
        bool ok = true;
        if (auto v = b["loss_percent"]) {
          if (auto x = number(v, w + ".loss_percent", 0, 100, true, false, "in (0, 100]"))
            burst.loss = *x / 100.0;
          else
            ok = false;
        }
        for (const char* key : {"on", "off"}) {
          if (!b[key]) {
            err(b, w + ": '" + key + "' is required (how long the loss is " +
                       (key[1] == 'n' ? "on" : "off") + ")");
            ok = false;
          } else if (auto d = duration(b[key], w + "." + key, true)) {
            (key[1] == 'n' ? burst.on : burst.off) = *d;
          } else {
            ok = false;
          }
        }
        if (auto v = b["start"]) {
          if (auto d = duration(v, w + ".start", false))
            burst.start = *d;
          else
            ok = false;
        }
        if (ok) f.burst = burst;
      }
    }
    if (auto c = n["cuts"]) {
      const std::string w = where + ".cuts";
      if (!c.IsSequence()) {
        err(c, w + ": expected a list of {at, for}");
      } else {
        for (std::size_t i = 0; i < c.size(); ++i) {
          const auto e = c[i];
          const std::string wi = w + "[" + std::to_string(i) + "]";
          if (!e.IsMap()) {
            err(e, wi + ": expected a map {at, for}");
            continue;
          }
          check_keys(e, {"at", "for"}, wi);
          Cut cut;
          bool ok = true;
          for (const char* key : {"at", "for"}) {
            if (!e[key]) {
              err(e, wi + ": '" + key + "' is required");
              ok = false;
            } else if (auto d = duration(e[key], wi + "." + key, key[0] == 'f')) {
              (key[0] == 'a' ? cut.at : cut.duration) = *d;
            } else {
              ok = false;
            }
          }
          if (!ok) continue;
          if (!f.cuts.empty() && cut.at < f.cuts.back().at + f.cuts.back().duration) {
            err(e, wi + ": starts before the previous cut ends (cuts must be in time order, not "
                        "overlapping)");
            continue;
          }
          f.cuts.push_back(cut);
        }
      }
    }
    return f;
  }

  std::optional<ProcessFault> process(const YAML::Node& n, const std::string& where) {
    if (!n.IsMap()) {
      err(n, where + ": expected a map (kill_at, restart_after)");
      return std::nullopt;
    }
    check_keys(n, {"kill_at", "restart_after"}, where);
    ProcessFault f;
    f.line = yline(n);
    bool ok = true;
    if (!n["kill_at"]) {
      err(n, where + ": 'kill_at' is required (when the host's process is killed)");
      ok = false;
    } else if (auto d = duration(n["kill_at"], where + ".kill_at", true)) {
      f.kill_at = *d;
    } else {
      ok = false;
    }
    if (auto v = n["restart_after"]) {
      if (auto d = duration(v, where + ".restart_after", true))
        f.restart_after = *d;
      else
        ok = false;
    }
    if (!ok) return std::nullopt;
    return f;
  }
};

}  // namespace

const LinkFaults* FaultPlan::link(const std::string& host) const {
  if (auto it = links.find(host); it != links.end()) return &it->second;
  if (auto it = links.find("*"); it != links.end()) return &it->second;
  return nullptr;
}

LinkState state_at(const LinkFaults& f, Duration t) {
  LinkState s;
  for (const auto& c : f.cuts) {
    if (t >= c.at && t < c.at + c.duration) s.cut = true;
  }
  double loss = f.loss;
  if (f.burst && t >= f.burst->start) {
    const auto period = f.burst->on + f.burst->off;
    if ((t - f.burst->start) % period < f.burst->on) loss = f.burst->loss;
  }
  s.loss_permille = static_cast<int>(std::lround(loss * 1000.0));
  return s;
}

std::optional<Duration> next_change(const LinkFaults& f, Duration t) {
  std::optional<Duration> best;
  auto consider = [&](Duration c) {
    if (c > t && (!best || c < *best)) best = c;
  };
  for (const auto& c : f.cuts) {
    consider(c.at);
    consider(c.at + c.duration);
  }
  if (f.burst) {
    if (t < f.burst->start) {
      consider(f.burst->start);
    } else {
      const auto period = f.burst->on + f.burst->off;
      const auto phase = (t - f.burst->start) % period;
      const auto cycle_start = t - phase;
      consider(phase < f.burst->on ? cycle_start + f.burst->on : cycle_start + period);
    }
  }
  return best;
}

FaultPlan load_faults(const std::string& path, const std::vector<std::string>& hosts) {
  std::ifstream in(path);
  if (!in) throw runtime::ConfigurationError({{path, 0, "cannot open faults file"}});
  std::stringstream ss;
  ss << in.rdbuf();
  return load_faults_string(ss.str(), path, hosts);
}

namespace {

/// The faults of a map with `links` (a faults file's root, or a manifest's `network:`).
FaultPlan parse_plan(Loader& L, const YAML::Node& root, const std::string& what,
                     const std::vector<std::string>& hosts) {
  FaultPlan plan;
  plan.file = L.file;
  L.check_keys(root, {"links", "hosts"}, what);
  const auto links = root["links"];
  const auto procs = root["hosts"];
  std::string known;
  for (const auto& h : hosts) known += (known.empty() ? "" : ", ") + h;
  if (procs) {
    if (!procs.IsMap()) {
      L.err(procs, "hosts: expected a map of host name -> {kill_at, restart_after}");
    } else {
      for (const auto& kv : procs) {
        const std::string host = kv.first.as<std::string>();
        if (std::find(hosts.begin(), hosts.end(), host) == hosts.end()) {
          L.err(kv.first,
                "hosts: '" + host + "' is not a host of the manifest (hosts: " + known + ")");
          continue;
        }
        if (auto f = L.process(kv.second, "hosts." + host)) plan.processes[host] = *f;
      }
    }
  }
  if (!links && procs) return plan;  // process faults alone: every link clean
  if (!links || !links.IsMap()) {
    L.err(links ? links : root,
          "links: expected a map of host name (or \"*\" for every host) -> faults");
  } else {
    for (const auto& kv : links) {
      const std::string host = kv.first.as<std::string>();
      if (host != "*" && std::find(hosts.begin(), hosts.end(), host) == hosts.end()) {
        L.err(kv.first, "links: '" + host + "' is not a host of the manifest (hosts: " + known +
                            "; \"*\": every host)");
        continue;
      }
      plan.links[host] = L.link(kv.second, "links." + host);
    }
  }
  return plan;
}

}  // namespace

FaultPlan load_faults_string(const std::string& text, const std::string& origin,
                             const std::vector<std::string>& hosts) {
  Loader L(origin);
  const YAML::Node root = L.parse(text);
  if (!root.IsMap()) {
    L.errors.push_back(
        {origin, 1,
         "a faults file is a map with 'links' (host -> faults) and/or 'hosts' (host -> "
         "{kill_at, restart_after})"});
    throw runtime::ConfigurationError(L.errors);
  }
  FaultPlan plan = parse_plan(L, root, "faults file", hosts);
  if (!L.errors.empty()) throw runtime::ConfigurationError(L.errors);
  return plan;
}

FaultPlan load_manifest_faults(const std::string& manifest_path,
                               const std::vector<std::string>& hosts) {
  Loader L(manifest_path);
  YAML::Node root;
  try {
    root = YAML::LoadFile(manifest_path);
  } catch (const YAML::Exception& e) {
    throw runtime::ConfigurationError(
        {{manifest_path, e.mark.line >= 0 ? e.mark.line + 1 : 0, "YAML syntax: " + e.msg}});
  }
  FaultPlan plan;
  plan.file = manifest_path;
  if (!root.IsMap() || !root["network"]) return plan;
  const auto net = root["network"];
  if (!net.IsMap()) {
    L.err(net, "network: expected a map with 'links' (host -> faults, as a faults file)");
    throw runtime::ConfigurationError(L.errors);
  }
  plan = parse_plan(L, net, "network", hosts);
  if (!L.errors.empty()) throw runtime::ConfigurationError(L.errors);
  return plan;
}

}  // namespace encircle::testbed
