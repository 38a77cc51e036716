#include "encircle/experiment/spec.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "encircle/dds/qos_profiles.hpp"
#include "encircle/runtime/diagnostic.hpp"
#include "encircle/runtime/manifest.hpp"
#include "encircle/testbed/yaml_diagnostics.hpp"

namespace encircle::experiment {
namespace fs = std::filesystem;
namespace {

int yline(const YAML::Node& n) {
  return testbed::YamlDiagnostics::line(n);
}

std::string join(const std::set<std::string>& s) {
  std::string a;
  for (const auto& x : s) a += (a.empty() ? "" : ", ") + x;
  return a;
}

std::string join(const std::vector<std::string>& s) {
  std::string a;
  for (const auto& x : s) a += (a.empty() ? "" : ", ") + x;
  return a;
}

/// "10", "2.5": the shortest text of a sweep value for slugs and files.
std::string num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

struct Loader : testbed::YamlDiagnostics {
  using YamlDiagnostics::YamlDiagnostics;

  std::optional<std::string> str(const YAML::Node& n, const std::string& what) {
    if (!n.IsScalar() || n.Scalar().empty()) {
      err(n, what + ": expected a non-empty string");
      return std::nullopt;
    }
    return n.Scalar();
  }

  /// A number or a list of numbers (each checked); duplicates refused.
  std::optional<std::vector<double>> numbers(const YAML::Node& n, const std::string& what,
                                             double lo, double hi, bool lo_open, bool hi_open,
                                             const std::string& range) {
    std::vector<double> out;
    bool ok = true;
    auto one = [&](const YAML::Node& x, const std::string& w) {
      auto v = number(x, w, lo, hi, lo_open, hi_open, range);
      if (!v) {
        ok = false;
        return;
      }
      for (double e : out) {
        if (e == *v) {
          err(x, w + " = " + x.Scalar() + ": given twice");
          ok = false;
          return;
        }
      }
      out.push_back(*v);
    };
    if (n.IsSequence()) {
      if (n.size() == 0) {
        err(n, what + ": an empty list (give at least one value)");
        return std::nullopt;
      }
      for (std::size_t i = 0; i < n.size(); ++i) one(n[i], what + "[" + std::to_string(i) + "]");
    } else {
      one(n, what);
    }
    if (!ok) return std::nullopt;
    return out;
  }

  std::optional<Duration> duration(const YAML::Node& n, const std::string& what, bool positive) {
    return YamlDiagnostics::duration(n, what, positive, "300ms, 60s");
  }

  /// A name usable in a folder name and a CSV cell: letters, digits, '_', '-', '.'.
  bool name_ok(const YAML::Node& n, const std::string& s, const std::string& what) {
    const bool ok = !s.empty() && s.size() <= 40 && std::all_of(s.begin(), s.end(), [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
    });
    if (!ok) err(n, what + " '" + s + "': use 1-40 letters, digits, '_', '-' or '.'");
    return ok;
  }
};

std::string resolve(const std::string& origin, const std::string& path) {
  if (path.empty() || fs::path(path).is_absolute()) return path;
  return (fs::path(origin).parent_path() / path).lexically_normal().string();
}

/// The names of the profiles in a profiles file (empty when it cannot be read: the run's own
/// validation will name the problem).
std::set<std::string> profile_names(const std::string& file) {
  std::set<std::string> out;
  try {
    const auto root = YAML::LoadFile(file);
    if (root["profiles"] && root["profiles"].IsMap()) {
      for (const auto& kv : root["profiles"]) out.insert(kv.first.as<std::string>());
    }
  } catch (const std::exception&) {
  }
  return out;
}

}  // namespace

std::size_t ExperimentSpec::runs() const {
  return loss_percent.size() * bursts.size() * bandwidth_mbit.size() * profiles.size() *
         std::max<std::size_t>(1, seeds.size()) * static_cast<std::size_t>(repeats);
}

std::string Point::slug() const {
  char idx[16];
  std::snprintf(idx, sizeof idx, "%04zu", index);
  std::string s = std::string(idx) + "-loss" + num(loss_percent) + "-" +
                  (burst ? burst->name : std::string("none")) + "-bw" + num(bandwidth_mbit) + "-" +
                  (profile ? profile->name : std::string("manifest"));
  if (seed) s += "-s" + std::to_string(*seed);
  if (repeat > 0) s += "-r" + std::to_string(repeat);
  return s;
}

std::vector<Point> expand(const ExperimentSpec& spec) {
  std::vector<Point> out;
  std::vector<std::optional<std::int64_t>> seeds;
  for (auto s : spec.seeds) seeds.emplace_back(s);
  if (seeds.empty()) seeds.emplace_back(std::nullopt);
  for (const auto& prof : spec.profiles) {
    for (double bw : spec.bandwidth_mbit) {
      for (const auto& burst : spec.bursts) {
        for (const auto& seed : seeds) {
          for (int r = 0; r < spec.repeats; ++r) {
            for (double loss : spec.loss_percent) {
              Point p;
              p.index = out.size();
              p.loss_percent = loss;
              p.burst = &burst;
              p.bandwidth_mbit = bw;
              p.profile = &prof;
              p.seed = seed;
              p.repeat = r;
              out.push_back(p);
            }
          }
        }
      }
    }
  }
  return out;
}

std::string faults_yaml(const ExperimentSpec& spec, const Point& p) {
  const bool burst = p.burst && p.burst->burst;
  if (p.loss_percent == 0 && !burst && p.bandwidth_mbit == 0) return {};
  std::ostringstream o;
  o << "# encircle experiment " << spec.name << ", run " << p.slug() << "\nlinks:\n";
  for (const auto& h : spec.links) {
    o << "  \"" << h << "\":\n";
    if (p.loss_percent > 0) o << "    loss_percent: " << num(p.loss_percent) << "\n";
    if (burst) {
      const auto& b = *p.burst->burst;
      o << "    burst: {loss_percent: " << num(b.loss * 100.0)
        << ", on: " << std::chrono::duration_cast<std::chrono::microseconds>(b.on).count()
        << "us, off: " << std::chrono::duration_cast<std::chrono::microseconds>(b.off).count()
        << "us, start: " << std::chrono::duration_cast<std::chrono::microseconds>(b.start).count()
        << "us}\n";
    }
    if (p.bandwidth_mbit > 0) o << "    bandwidth_mbit: " << num(p.bandwidth_mbit) << "\n";
  }
  return o.str();
}

std::string loopback_loss_xml(const Point& p) {
  const long permille = std::lround(p.loss_percent * 10.0);
  if (permille <= 0) return {};
  return "<Internal><Test><XmitLossiness>" + std::to_string(permille) +
         "</XmitLossiness></Test></Internal>";
}

ExperimentSpec load_spec(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw runtime::ConfigurationError({{path, 0, "cannot open experiment spec"}});
  std::stringstream ss;
  ss << in.rdbuf();
  return load_spec_string(ss.str(), path);
}

ExperimentSpec load_spec_string(const std::string& text, const std::string& origin) {
  Loader L(origin);
  const YAML::Node root = L.parse(text);
  ExperimentSpec s;
  s.file = origin;
  if (!root.IsMap()) {
    throw runtime::ConfigurationError(
        {{origin, 1, "an experiment spec is a map (experiment, manifest, duration, ...)"}});
  }
  L.check_keys(root,
               {"experiment", "manifest", "network", "clock", "duration", "loss_percent", "links",
                "bursts", "bandwidth_mbit", "profiles", "seeds", "seed_param", "set",
                "require_path_completed", "repeats"},
               "experiment spec");

  if (auto n = root["experiment"]) {
    if (auto v = L.str(n, "experiment")) {
      if (L.name_ok(n, *v, "experiment")) s.name = *v;
    }
  } else {
    L.errors.push_back({origin, 1, "missing 'experiment' (the sweep's name)"});
  }

  // The manifest: its hosts and components are what links and seed_param may name.
  std::optional<runtime::Manifest> manifest;
  if (auto n = root["manifest"]) {
    if (auto v = L.str(n, "manifest")) {
      s.manifest = resolve(origin, *v);
      std::error_code ec;
      if (!fs::is_regular_file(s.manifest, ec)) {
        L.err(n, "manifest '" + s.manifest + "' does not exist");
      } else {
        try {
          manifest = runtime::load_manifest(s.manifest);
        } catch (const runtime::ConfigurationError& e) {
          L.err(n, "manifest '" + s.manifest + "' is invalid (" +
                       std::to_string(e.diagnostics().size()) +
                       " error(s); run encircle validate on it)");
        }
      }
    }
  } else {
    L.errors.push_back({origin, 1, "missing 'manifest' (the deployment every run launches)"});
  }
  std::vector<std::string> hosts;
  if (manifest) {
    for (const auto& h : manifest->hosts) hosts.push_back(h.name);
  }

  if (auto n = root["network"]) {
    const std::string v = n.IsScalar() ? n.Scalar() : "";
    if (v == "netns")
      s.network = Network::kNetns;
    else if (v == "loopback")
      s.network = Network::kLoopback;
    else
      L.err(n, "network = '" + v + "': must be netns or loopback");
  }
  if (auto n = root["clock"]) {
    const std::string v = n.IsScalar() ? n.Scalar() : "";
    if (v == "manifest")
      s.clock = ClockChoice::kManifest;
    else if (v == "wall")
      s.clock = ClockChoice::kWall;
    else if (v == "lockstep")
      s.clock = ClockChoice::kLockstep;
    else
      L.err(n, "clock = '" + v + "': must be manifest, wall or lockstep");
  }
  if (auto n = root["duration"]) {
    if (auto d = L.duration(n, "duration", true)) s.duration = *d;
  } else {
    L.errors.push_back({origin, 1, "missing 'duration' (each run's length, e.g. 60s)"});
  }
  if (auto n = root["loss_percent"]) {
    if (auto v = L.numbers(n, "loss_percent", 0, 100, false, true, "in [0, 100)"))
      s.loss_percent = *v;
  }
  if (auto n = root["bandwidth_mbit"]) {
    if (auto v =
            L.numbers(n, "bandwidth_mbit", 0, 10000, false, false, "in [0, 10000] (0: no cap)"))
      s.bandwidth_mbit = *v;
    if (s.network == Network::kLoopback &&
        std::any_of(s.bandwidth_mbit.begin(), s.bandwidth_mbit.end(),
                    [](double b) { return b > 0; }))
      L.err(n, "bandwidth_mbit: a cap needs network: netns (loopback has only XmitLossiness)");
  }
  if (auto n = root["links"]) {
    if (!n.IsSequence() || n.size() == 0) {
      L.err(n, "links: expected a non-empty list of host names (or [\"*\"]: every host)");
    } else {
      s.links.clear();
      for (std::size_t i = 0; i < n.size(); ++i) {
        auto v = L.str(n[i], "links[" + std::to_string(i) + "]");
        if (!v) continue;
        if (*v != "*" && manifest && std::find(hosts.begin(), hosts.end(), *v) == hosts.end()) {
          L.err(n[i], "links[" + std::to_string(i) + "] = '" + *v +
                          "': not a host of the manifest (hosts: " + join(hosts) + ")");
          continue;
        }
        if (std::find(s.links.begin(), s.links.end(), *v) != s.links.end()) {
          L.err(n[i], "links[" + std::to_string(i) + "] = '" + *v + "': given twice");
          continue;
        }
        s.links.push_back(*v);
      }
      if (s.links.size() > 1 && std::find(s.links.begin(), s.links.end(), "*") != s.links.end())
        L.err(n, "links: \"*\" already means every host; list hosts or \"*\", not both");
    }
    if (s.network == Network::kLoopback)
      L.err(n, "links: per-link faults need network: netns (XmitLossiness acts in every process)");
  }
  if (auto n = root["bursts"]) {
    if (!n.IsSequence() || n.size() == 0) {
      L.err(n, "bursts: expected a non-empty list (none, or {name, loss_percent, on, off, start})");
    } else {
      s.bursts.clear();
      std::set<std::string> names;
      for (std::size_t i = 0; i < n.size(); ++i) {
        const auto b = n[i];
        const std::string w = "bursts[" + std::to_string(i) + "]";
        BurstPattern bp;
        if (b.IsScalar() && b.Scalar() == "none") {
          bp.name = "none";
        } else if (!b.IsMap()) {
          L.err(b, w + ": expected none or a map {name, loss_percent, on, off, start}");
          continue;
        } else {
          L.check_keys(b, {"name", "loss_percent", "on", "off", "start"}, w);
          testbed::Burst burst;
          bool ok = true;
          if (auto v = b["name"]) {
            auto x = L.str(v, w + ".name");
            if (x && L.name_ok(v, *x, w + ".name"))
              bp.name = *x;
            else
              ok = false;
          } else {
            L.err(b, w + ": 'name' is required (it names the runs and the plots' curves)");
            ok = false;
          }
          if (auto v = b["loss_percent"]) {
            if (auto x = L.number(v, w + ".loss_percent", 0, 100, true, false, "in (0, 100]"))
              burst.loss = *x / 100.0;
            else
              ok = false;
          }
          for (const char* key : {"on", "off"}) {
            if (!b[key]) {
              L.err(b, w + ": '" + key + "' is required");
              ok = false;
            } else if (auto d = L.duration(b[key], w + "." + key, true)) {
              (key[1] == 'n' ? burst.on : burst.off) = *d;
            } else {
              ok = false;
            }
          }
          if (auto v = b["start"]) {
            if (auto d = L.duration(v, w + ".start", false))
              burst.start = *d;
            else
              ok = false;
          }
          if (!ok) continue;
          bp.burst = burst;
        }
        if (!names.insert(bp.name).second) {
          L.err(b, w + ": the name '" + bp.name + "' is given twice");
          continue;
        }
        s.bursts.push_back(bp);
      }
      if (s.network == Network::kLoopback &&
          std::any_of(s.bursts.begin(), s.bursts.end(), [](const auto& b) { return b.burst; }))
        L.err(n, "bursts: loss bursts need network: netns");
    }
  }
  if (auto n = root["profiles"]) {
    if (!n.IsMap() || n.size() == 0) {
      L.err(n,
            "profiles: expected a map of variant name -> {qos_profiles, set, dds_extra} (an "
            "empty map {} is the manifest's own)");
    } else {
      for (const auto& kv : n) {
        const std::string name = kv.first.as<std::string>();
        const std::string w = "profiles." + name;
        if (!L.name_ok(kv.first, name, "profiles: variant")) continue;
        ProfileVariant v;
        v.name = name;
        v.line = yline(kv.first);
        const auto b = kv.second;
        if (b.IsNull()) {
          s.profiles.push_back(v);
          continue;
        }
        if (!b.IsMap()) {
          L.err(b, w + ": expected a map {qos_profiles, set, dds_extra} ({}: the manifest's)");
          continue;
        }
        L.check_keys(b, {"qos_profiles", "set", "dds_extra"}, w);
        if (auto f = b["qos_profiles"]) {
          if (auto x = L.str(f, w + ".qos_profiles")) {
            v.qos_profiles = resolve(origin, *x);
            std::error_code ec;
            if (!fs::is_regular_file(v.qos_profiles, ec))
              L.err(f, w + ".qos_profiles '" + v.qos_profiles + "' does not exist");
          }
        }
        if (auto x = b["dds_extra"]) {
          if (auto t = L.str(x, w + ".dds_extra")) v.dds_extra = *t;
        }
        if (auto set = b["set"]) {
          if (!set.IsMap()) {
            L.err(set, w + ".set: expected a map of profile -> {key: value}");
          } else {
            const std::string base = !v.qos_profiles.empty()
                                         ? v.qos_profiles
                                         : (manifest ? manifest->qos_profiles : std::string());
            const auto known = profile_names(base);
            for (const auto& pk : set) {
              const std::string prof = pk.first.as<std::string>();
              if (!known.empty() && !known.count(prof)) {
                L.err(pk.first, w + ".set: '" + prof + "' is not a profile of " + base +
                                    " (profiles: " + join(known) + ")");
                continue;
              }
              if (!pk.second.IsMap() || pk.second.size() == 0) {
                L.err(pk.second, w + ".set." + prof + ": expected a map of key: value");
                continue;
              }
              std::vector<std::pair<std::string, std::string>> keys;
              for (const auto& e : pk.second) {
                if (!e.second.IsScalar()) {
                  L.err(e.second, w + ".set." + prof + "." + e.first.as<std::string>() +
                                      ": expected a scalar value");
                  continue;
                }
                keys.emplace_back(e.first.as<std::string>(), e.second.Scalar());
              }
              v.overrides.emplace_back(prof, std::move(keys));
            }
          }
        }
        s.profiles.push_back(std::move(v));
      }
    }
  }
  if (s.profiles.empty()) s.profiles.push_back(ProfileVariant{"manifest", {}, {}, {}, 0});

  if (auto n = root["seeds"]) {
    if (auto v = L.numbers(n, "seeds", 0, 9.007199254740992e15, false, false,
                           "an integer in [0, 2^53]")) {
      for (std::size_t i = 0; i < v->size(); ++i) {
        const double x = (*v)[i];
        if (x != std::floor(x)) {
          L.err(n.IsSequence() ? n[i] : n, "seeds: " + num(x) + " is not an integer");
          continue;
        }
        s.seeds.push_back(static_cast<std::int64_t>(x));
      }
    }
    if (!root["seed_param"])
      L.err(n,
            "seeds need seed_param (host.component.param the seed is set on, e.g. "
            "sim.world.seed)");
  }
  if (auto n = root["seed_param"]) {
    if (auto v = L.str(n, "seed_param")) {
      const auto a = v->find('.');
      const auto b = a == std::string::npos ? a : v->find('.', a + 1);
      if (b == std::string::npos || b == a + 1 || b + 1 >= v->size()) {
        L.err(n, "seed_param '" + *v + "': expected host.component.param");
      } else if (manifest) {
        const std::string host = v->substr(0, a), comp = v->substr(a + 1, b - a - 1);
        const auto* h = manifest->host(host);
        if (!h) {
          L.err(n, "seed_param '" + *v + "': no host '" + host + "' (hosts: " + join(hosts) + ")");
        } else if (std::none_of(h->components.begin(), h->components.end(),
                                [&](const auto& c) { return c.name == comp; })) {
          std::vector<std::string> names;
          for (const auto& c : h->components) names.push_back(c.name);
          L.err(n, "seed_param '" + *v + "': host " + host + " has no component '" + comp +
                       "' (components: " + join(names) + ")");
        } else {
          s.seed_param = *v;
        }
      } else {
        s.seed_param = *v;
      }
    }
    if (!root["seeds"]) L.err(n, "seed_param without seeds");
  }
  if (auto n = root["set"]) {
    if (!n.IsSequence()) {
      L.err(n, "set: expected a list of host.component.param=value");
    } else {
      for (std::size_t i = 0; i < n.size(); ++i) {
        auto v = L.str(n[i], "set[" + std::to_string(i) + "]");
        if (!v) continue;
        if (v->find('=') == std::string::npos) {
          L.err(n[i], "set[" + std::to_string(i) + "] = '" + *v +
                          "': expected host.component.param=value");
          continue;
        }
        s.sets.push_back(*v);
      }
    }
  }
  if (auto n = root["require_path_completed"]) {
    try {
      if (!n.IsScalar()) throw std::runtime_error("");
      s.require_path_completed = n.as<bool>();
    } catch (const std::exception&) {
      L.err(n, "require_path_completed: expected true or false");
    }
  }
  if (auto n = root["repeats"]) {
    if (auto v = L.number(n, "repeats", 1, 100, false, false, "an integer in [1, 100]")) {
      if (*v != std::floor(*v))
        L.err(n, "repeats = " + n.Scalar() + ": must be an integer in [1, 100]");
      else
        s.repeats = static_cast<int>(*v);
    }
  }
  if (!L.errors.empty()) throw runtime::ConfigurationError(L.errors);
  return s;
}

}  // namespace encircle::experiment
