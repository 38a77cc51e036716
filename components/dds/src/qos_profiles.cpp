#include "encircle/dds/qos_profiles.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

namespace encircle::dds {
namespace {

int yaml_line(const YAML::Node& n) { return n.Mark().line >= 0 ? n.Mark().line + 1 : 0; }

struct Ctx {
  std::string origin;
  [[noreturn]] void fail(const YAML::Node& n, const std::string& msg) const {
    throw ConfigError(origin, yaml_line(n), msg);
  }
};

std::string scalar(const Ctx& c, const YAML::Node& n, const std::string& what) {
  if (!n.IsScalar()) c.fail(n, what + ": expected a scalar value");
  return n.Scalar();
}

template <class E>
E enum_value(const Ctx& c, const YAML::Node& n, const std::string& what,
             const std::vector<std::pair<const char*, E>>& options) {
  const std::string v = scalar(c, n, what);
  std::string allowed;
  for (const auto& [k, e] : options) {
    if (v == k) return e;
    allowed += (allowed.empty() ? "" : ", ") + std::string(k);
  }
  c.fail(n, what + " = '" + v + "': must be one of " + allowed);
}

std::int32_t int_value(const Ctx& c, const YAML::Node& n, const std::string& what, std::int32_t lo) {
  const std::string v = scalar(c, n, what);
  std::size_t pos = 0;
  long long x = 0;
  try {
    x = std::stoll(v, &pos);
  } catch (const std::exception&) {
    pos = 0;
  }
  if (pos != v.size() || v.empty()) c.fail(n, what + " = '" + v + "': expected an integer");
  if (x < lo || x > 100'000'000) c.fail(n, what + " = " + v + ": must be >= " + std::to_string(lo));
  return static_cast<std::int32_t>(x);
}

std::optional<Duration> duration_value(const Ctx& c, const YAML::Node& n, const std::string& what) {
  const std::string v = scalar(c, n, what);
  try {
    auto d = parse_duration(v);
    if (d && d->count() <= 0) c.fail(n, what + " = '" + v + "': must be > 0 (or 'infinite')");
    return d;
  } catch (const std::invalid_argument& e) {
    c.fail(n, what + " = '" + v + "': " + e.what());
  }
}

const std::set<std::string> kKeys = {
    "doc",      "base",        "reliability",      "max_blocking_time", "durability",
    "history",  "depth",       "max_samples",      "deadline",          "lifespan",
    "latency_budget", "liveliness", "liveliness_lease", "ownership",   "ownership_strength"};

void apply(const Ctx& c, const std::string& pname, const YAML::Node& body, QosProfile& p) {
  for (const auto& kv : body) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    const std::string what = pname + "." + key;
    if (!kKeys.count(key)) {
      std::string allowed;
      for (const auto& k : kKeys) allowed += (allowed.empty() ? "" : ", ") + k;
      c.fail(kv.first, "unknown key '" + what + "' (allowed: " + allowed + ")");
    }
    if (key == "doc") p.doc = scalar(c, v, what);
    else if (key == "base") continue;
    else if (key == "reliability")
      p.reliability = enum_value<Reliability>(c, v, what, {{"best_effort", Reliability::kBestEffort},
                                                           {"reliable", Reliability::kReliable}});
    else if (key == "max_blocking_time") {
      auto d = duration_value(c, v, what);
      if (!d) c.fail(v, what + ": must be finite");
      p.max_blocking_time = *d;
    } else if (key == "durability")
      p.durability = enum_value<Durability>(c, v, what, {{"volatile", Durability::kVolatile},
                                                         {"transient_local", Durability::kTransientLocal}});
    else if (key == "history")
      p.history = enum_value<HistoryKind>(c, v, what, {{"keep_last", HistoryKind::kKeepLast},
                                                       {"keep_all", HistoryKind::kKeepAll}});
    else if (key == "depth") p.depth = int_value(c, v, what, 1);
    else if (key == "max_samples") p.max_samples = int_value(c, v, what, 1);
    else if (key == "deadline") p.deadline = duration_value(c, v, what);
    else if (key == "lifespan") p.lifespan = duration_value(c, v, what);
    else if (key == "latency_budget") p.latency_budget = duration_value(c, v, what);
    else if (key == "liveliness")
      p.liveliness = enum_value<LivelinessKind>(
          c, v, what, {{"automatic", LivelinessKind::kAutomatic},
                       {"manual_by_participant", LivelinessKind::kManualByParticipant},
                       {"manual_by_topic", LivelinessKind::kManualByTopic}});
    else if (key == "liveliness_lease") p.liveliness_lease = duration_value(c, v, what);
    else if (key == "ownership")
      p.ownership = enum_value<OwnershipKind>(c, v, what, {{"shared", OwnershipKind::kShared},
                                                           {"exclusive", OwnershipKind::kExclusive}});
    else if (key == "ownership_strength") p.ownership_strength = int_value(c, v, what, 0);
  }
}

}  // namespace

ConfigError::ConfigError(std::string file, int line, const std::string& message)
    : std::runtime_error(file + ":" + std::to_string(line) + ": " + message),
      file_(std::move(file)),
      line_(line),
      message_(message) {}

std::optional<Duration> parse_duration(const std::string& text) {
  if (text == "infinite" || text == "inf") return std::nullopt;
  std::size_t pos = 0;
  double v = 0;
  try {
    v = std::stod(text, &pos);
  } catch (const std::exception&) {
    throw std::invalid_argument("expected a duration like 100ms, 0.5s or 'infinite'");
  }
  const std::string unit = text.substr(pos);
  double scale = 0;
  if (unit == "ns") scale = 1;
  else if (unit == "us") scale = 1e3;
  else if (unit == "ms") scale = 1e6;
  else if (unit == "s") scale = 1e9;
  else if (unit == "min") scale = 60e9;
  else if (unit.empty()) throw std::invalid_argument("a duration needs a unit (ns, us, ms, s, min)");
  else throw std::invalid_argument("unknown duration unit '" + unit + "' (ns, us, ms, s, min)");
  if (!std::isfinite(v)) throw std::invalid_argument("duration must be finite");
  if (v < 0) throw std::invalid_argument("duration must not be negative");
  return Duration{static_cast<std::int64_t>(std::llround(v * scale))};
}

QosProfileSet QosProfileSet::load_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, 0, "cannot open QoS profile file");
  std::stringstream ss;
  ss << in.rdbuf();
  return load_string(ss.str(), path);
}

QosProfileSet QosProfileSet::load_string(const std::string& text, const std::string& origin) {
  Ctx c{origin};
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin, e.mark.line >= 0 ? e.mark.line + 1 : 0, "YAML syntax: " + e.msg);
  }
  if (!root.IsMap()) throw ConfigError(origin, 1, "expected a map with a 'profiles' key");
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (key != "profiles" && key != "version") {
      c.fail(kv.first, "unknown top-level key '" + key + "' (allowed: version, profiles)");
    }
  }
  if (root["version"] && scalar(c, root["version"], "version") != "1") {
    c.fail(root["version"], "version must be 1");
  }
  const YAML::Node profiles = root["profiles"];
  if (!profiles || !profiles.IsMap()) throw ConfigError(origin, 1, "'profiles' must be a map of profiles");

  QosProfileSet set;
  set.origin_ = origin;
  std::map<std::string, YAML::Node> bodies;
  for (const auto& kv : profiles) {
    const std::string name = kv.first.as<std::string>();
    if (!kv.second.IsMap()) c.fail(kv.second, "profile '" + name + "' must be a map of policies");
    if (bodies.count(name)) c.fail(kv.first, "duplicate profile '" + name + "'");
    bodies[name] = kv.second;
    set.lines_[name] = yaml_line(kv.first);
  }
  // Resolve single inheritance (base: other) with cycle detection.
  std::function<QosProfile(const std::string&, std::set<std::string>&)> resolve =
      [&](const std::string& name, std::set<std::string>& seen) -> QosProfile {
    if (auto it = set.profiles_.find(name); it != set.profiles_.end()) return it->second;
    const YAML::Node& body = bodies.at(name);
    QosProfile p;
    if (const YAML::Node base = body["base"]) {
      const std::string b = scalar(c, base, name + ".base");
      if (!bodies.count(b)) c.fail(base, name + ".base: unknown profile '" + b + "'");
      if (!seen.insert(b).second) c.fail(base, name + ".base: inheritance cycle through '" + b + "'");
      p = resolve(b, seen);
      p.doc.clear();
    }
    apply(c, name, body, p);
    p.name = name;
    if (p.history == HistoryKind::kKeepAll && !p.max_samples) {
      throw ConfigError(origin, set.lines_[name], name + ": keep_all must be bounded: set max_samples");
    }
    if (p.max_samples && p.history == HistoryKind::kKeepLast && *p.max_samples < p.depth) {
      throw ConfigError(origin, set.lines_[name], name + ": max_samples (" + std::to_string(*p.max_samples) +
                                                      ") < depth (" + std::to_string(p.depth) + ")");
    }
    if (p.ownership == OwnershipKind::kShared && p.ownership_strength != 0) {
      throw ConfigError(origin, set.lines_[name], name + ": ownership_strength needs ownership: exclusive");
    }
    set.profiles_[name] = p;
    return p;
  };
  for (const auto& [name, body] : bodies) {
    std::set<std::string> seen{name};
    resolve(name, seen);
  }
  return set;
}

const QosProfile& QosProfileSet::get(const std::string& name) const {
  auto it = profiles_.find(name);
  if (it == profiles_.end()) {
    throw std::out_of_range("unknown QoS profile '" + name + "' (not in " + origin_ + ")");
  }
  return it->second;
}

std::vector<std::string> QosProfileSet::names() const {
  std::vector<std::string> out;
  for (const auto& [n, p] : profiles_) out.push_back(n);
  return out;
}

int QosProfileSet::line_of(const std::string& name) const {
  auto it = lines_.find(name);
  return it == lines_.end() ? 0 : it->second;
}

}  // namespace encircle::dds
