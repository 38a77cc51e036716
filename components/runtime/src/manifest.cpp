#include "encircle/runtime/manifest.hpp"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "encircle/dds/participant.hpp"
#include "yaml_param.hpp"

namespace encircle::runtime {
namespace fs = std::filesystem;

namespace {
int yline(const YAML::Node& n) { return n.Mark().line >= 0 ? n.Mark().line + 1 : 0; }
}  // namespace

namespace detail {
std::string map_key(const YAML::Node& key, const std::string& file) {
  if (key.IsScalar()) return key.Scalar();
  const char* what = key.IsSequence() ? "a sequence" : key.IsMap() ? "a map" : "empty (null)";
  throw ConfigurationError(
      {{file, yline(key), std::string("a map key must be a plain name, not ") + what}});
}

ParamNode to_param_node(const YAML::Node& n, const std::string& file) {
  ParamNode out;
  out.file = file;
  out.line = yline(n);
  if (!n || n.IsNull()) {
    out.kind = ParamNode::Kind::kNull;
  } else if (n.IsScalar()) {
    out.kind = ParamNode::Kind::kScalar;
    out.scalar = n.Scalar();
  } else if (n.IsSequence()) {
    out.kind = ParamNode::Kind::kSequence;
    for (const auto& e : n) out.items.push_back(to_param_node(e, file));
  } else if (n.IsMap()) {
    out.kind = ParamNode::Kind::kMap;
    for (const auto& kv : n) {
      out.entries.emplace_back(map_key(kv.first, file), to_param_node(kv.second, file));
      out.key_lines.push_back(yline(kv.first));
    }
  }
  return out;
}

}  // namespace detail
using detail::to_param_node;

namespace {

struct Loader {
  std::string file;
  std::vector<Diagnostic> errors;

  void err(const YAML::Node& n, const std::string& msg) { errors.push_back({file, yline(n), msg}); }

  void check_keys(const YAML::Node& map, const std::set<std::string>& allowed, const std::string& where) {
    for (const auto& kv : map) {
      const auto k = detail::map_key(kv.first, file);
      if (!allowed.count(k)) {
        std::string a;
        for (const auto& x : allowed) a += (a.empty() ? "" : ", ") + x;
        err(kv.first, "unknown key '" + k + "' in " + where + " (allowed: " + a + ")");
      }
    }
  }

  std::optional<std::string> str(const YAML::Node& n, const std::string& what) {
    if (!n.IsScalar()) {
      err(n, what + ": expected a string");
      return std::nullopt;
    }
    return n.Scalar();
  }

  std::optional<Duration> duration(const YAML::Node& n, const std::string& what) {
    auto s = str(n, what);
    if (!s) return std::nullopt;
    try {
      auto d = dds::parse_duration(*s);
      if (!d) {
        err(n, what + " must be finite");
        return std::nullopt;
      }
      return d;
    } catch (const std::exception& e) {
      err(n, what + " = '" + *s + "': " + e.what());
      return std::nullopt;
    }
  }

  std::map<std::string, std::string> string_map(const YAML::Node& n, const std::string& what) {
    std::map<std::string, std::string> out;
    if (!n) return out;
    if (!n.IsMap()) {
      err(n, what + ": expected a map");
      return out;
    }
    for (const auto& kv : n) {
      const std::string key = detail::map_key(kv.first, file);
      if (auto v = str(kv.second, what + "." + key)) out[key] = *v;
    }
    return out;
  }
};

std::string resolve_relative(const std::string& manifest_file, const std::string& path) {
  if (path.empty() || fs::path(path).is_absolute()) return path;
  return (fs::absolute(manifest_file).parent_path() / path).lexically_normal().string();
}

}  // namespace

std::string default_qos_profiles_path() {
  return (fs::path(dds::default_cyclone_config()).parent_path() / "profiles.yaml").string();
}

const HostSpec* Manifest::host(const std::string& name) const {
  for (const auto& h : hosts) {
    if (h.name == name) return &h;
  }
  return nullptr;
}

Manifest load_manifest(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigurationError({{path, 0, "cannot open manifest"}});
  std::stringstream ss;
  ss << in.rdbuf();
  return load_manifest_string(ss.str(), path);
}

Manifest load_manifest_string(const std::string& text, const std::string& origin) {
  Loader L{origin, {}};
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigurationError({{origin, e.mark.line >= 0 ? e.mark.line + 1 : 0, "YAML syntax: " + e.msg}});
  }
  Manifest m;
  m.file = origin;
  if (!root.IsMap()) throw ConfigurationError({{origin, 1, "a manifest is a map (system, domain, hosts, ...)"}});
  L.check_keys(root, {"system", "domain", "dds_config", "dds_extra", "qos_profiles", "clock", "hosts", "network"},
               "manifest");
  // network: per-link faults of the netns testbed, read and validated by tools/testbed
  // (encircle validate / launch; docs/network.md); here only its shape.
  if (auto n = root["network"]) {
    if (!n.IsMap()) L.err(n, "network: expected a map with 'links' (host -> faults, docs/network.md)");
  }

  if (auto n = root["system"]) {
    if (auto s = L.str(n, "system")) m.system = *s;
  } else {
    L.errors.push_back({origin, 1, "missing 'system' (the system's name)"});
  }
  if (auto n = root["domain"]) {
    std::int64_t d = -1;
    if (!n.IsScalar() || !detail::parse_scalar(n.Scalar(), d) || d < 0 || d > 230) {
      L.err(n, "domain must be an integer in [0, 230]");
    } else {
      m.domain = static_cast<int>(d);
    }
  } else {
    L.errors.push_back({origin, 1, "missing 'domain' (DDS domain id)"});
  }
  if (auto n = root["dds_config"]) {
    if (auto s = L.str(n, "dds_config")) {
      m.dds_config = resolve_relative(origin, *s);
      std::error_code ec;
      if (!fs::is_regular_file(m.dds_config, ec)) L.err(n, "dds_config '" + m.dds_config + "' does not exist");
    }
  }
  if (auto n = root["dds_extra"]) {
    if (auto s = L.str(n, "dds_extra")) m.extra_dds_config = *s;
  }
  if (auto n = root["qos_profiles"]) {
    if (auto s = L.str(n, "qos_profiles")) {
      m.qos_profiles = resolve_relative(origin, *s);
      std::error_code ec;
      if (!fs::is_regular_file(m.qos_profiles, ec)) L.err(n, "qos_profiles '" + m.qos_profiles + "' does not exist");
    }
  }
  if (auto c = root["clock"]) {
    if (!c.IsMap()) {
      L.err(c, "clock: expected a map");
    } else {
      L.check_keys(c, {"mode", "step", "rate", "master", "tick_timeout", "join_timeout", "wall_offset", "may_leave", "leave_at", "peer_acks", "lookahead"}, "clock");
      if (auto n = c["mode"]) {
        auto s = L.str(n, "clock.mode");
        if (s && *s == "lockstep") m.clock.mode = ClockMode::kLockstep;
        else if (s && *s == "wall") m.clock.mode = ClockMode::kWall;
        else if (s) L.err(n, "clock.mode = '" + *s + "': must be lockstep or wall");
      }
      if (auto n = c["step"]) {
        if (auto d = L.duration(n, "clock.step")) {
          if (d->count() <= 0) L.err(n, "clock.step must be > 0");
          m.clock.step = *d;
        }
      }
      if (auto n = c["rate"]) {
        double r = -1;
        if (!n.IsScalar() || !detail::parse_scalar(n.Scalar(), r) || !(r >= 0) || r > 1000) {
          L.err(n, "clock.rate must be a number in [0, 1000] (0 = as fast as possible, 1 = real time)");
        } else {
          m.clock.rate = r;
        }
      }
      if (auto n = c["master"]) {
        if (auto s = L.str(n, "clock.master")) m.clock.master = *s;
      }
      if (auto n = c["peer_acks"]) {
        if (!n.IsScalar() || (n.Scalar() != "true" && n.Scalar() != "false"))
          L.err(n, "clock.peer_acks must be true or false");
        else
          m.clock.peer_acks = n.Scalar() == "true";
      }
      if (auto n = c["lookahead"]) {
        if (!n.IsScalar() || (n.Scalar() != "true" && n.Scalar() != "false"))
          L.err(n, "clock.lookahead must be true or false");
        else if (n.Scalar() == "true" && m.clock.peer_acks == false)
          L.err(n, "clock.lookahead: true needs every host to read the others' acks, which clock.peer_acks: false forbids");
        else
          m.clock.lookahead = n.Scalar() == "true";
      }
      if (auto n = c["tick_timeout"]) {
        if (auto d = L.duration(n, "clock.tick_timeout")) m.clock.tick_timeout = *d;
      }
      if (auto n = c["join_timeout"]) {
        if (auto d = L.duration(n, "clock.join_timeout")) m.clock.join_timeout = *d;
      }
      if (auto n = c["wall_offset"]) {
        auto s = L.str(n, "clock.wall_offset");
        if (s) {
          const bool neg = !s->empty() && (*s)[0] == '-';
          try {
            auto d = dds::parse_duration(neg ? s->substr(1) : *s);
            if (!d) L.err(n, "clock.wall_offset must be finite");
            else m.clock.wall_offset = neg ? -*d : *d;
          } catch (const std::exception& e) {
            L.err(n, "clock.wall_offset = '" + *s + "': " + e.what());
          }
        }
      }
      if (auto n = c["may_leave"]) {
        if (!n.IsSequence()) {
          L.err(n, "clock.may_leave: expected a list of host names");
        } else {
          for (const auto& h : n) {
            if (auto s = L.str(h, "clock.may_leave[]")) m.clock.may_leave.insert(*s);
          }
        }
      }
      if (auto n = c["leave_at"]) {
        if (!n.IsMap()) {
          L.err(n, "clock.leave_at: expected a map of host name -> simulation time (e.g. r2: 30s)");
        } else {
          for (const auto& kv : n) {
            const std::string h = kv.first.as<std::string>();
            if (auto d = L.duration(kv.second, "clock.leave_at." + h)) {
              if (d->count() <= 0) L.err(kv.second, "clock.leave_at." + h + " must be > 0");
              else m.clock.leave_at[h] = *d;
            }
            if (!m.clock.may_leave.count(h))
              L.err(kv.first, "clock.leave_at." + h + ": '" + h + "' must also be in clock.may_leave (the master ends the run when any other host leaves)");
          }
        }
      }
      if (m.clock.mode == ClockMode::kLockstep && m.clock.master.empty()) {
        L.err(c, "clock.master: a lockstep clock needs the host that drives it");
      }
      if (m.clock.mode != ClockMode::kLockstep && (c["may_leave"] || c["leave_at"])) {
        L.err(c["may_leave"] ? c["may_leave"] : c["leave_at"], "clock.may_leave / clock.leave_at: only with mode: lockstep (on the wall clock a host leaving never ends the run)");
      }
    }
  }
  const YAML::Node hosts = root["hosts"];
  if (!hosts) {
    L.errors.push_back({origin, 1, "missing 'hosts'"});
  } else if (!hosts.IsMap() || hosts.size() == 0) {
    L.err(hosts, "hosts: expected a non-empty map of host name -> {components: [...]}");
  } else {
    for (const auto& hkv : hosts) {
      HostSpec h;
      h.name = detail::map_key(hkv.first, origin);
      h.line = yline(hkv.first);
      const YAML::Node hb = hkv.second;
      if (!hb.IsMap()) {
        L.err(hb, "host '" + h.name + "': expected a map with 'components'");
        continue;
      }
      L.check_keys(hb, {"components"}, "host '" + h.name + "'");
      const YAML::Node comps = hb["components"];
      if (!comps || !comps.IsSequence()) {
        L.err(hb, "host '" + h.name + "': 'components' must be a list");
        continue;
      }
      for (const auto& cn : comps) {
        ComponentSpec cs;
        cs.file = origin;
        cs.line = yline(cn);
        if (!cn.IsMap()) {
          L.err(cn, "host '" + h.name + "': a component is a map (type, name, params, remap, qos)");
          continue;
        }
        L.check_keys(cn, {"type", "name", "params", "remap", "qos"}, "component");
        if (auto n = cn["type"]) {
          if (auto s = L.str(n, "type")) cs.type = *s;
        } else {
          L.err(cn, "component without 'type'");
        }
        if (auto n = cn["name"]) {
          if (auto s = L.str(n, "name")) cs.name = *s;
        } else {
          cs.name = cs.type;
        }
        if (auto n = cn["params"]) {
          if (!n.IsMap() && !n.IsNull()) L.err(n, "params: expected a map");
          cs.params = to_param_node(n, origin);
        } else {
          cs.params.file = origin;
          cs.params.line = cs.line;
        }
        cs.remap = L.string_map(cn["remap"], "remap");
        cs.qos = L.string_map(cn["qos"], "qos");
        h.components.push_back(std::move(cs));
      }
      m.hosts.push_back(std::move(h));
    }
  }
  if (m.clock.mode == ClockMode::kLockstep && !m.clock.master.empty() && !m.host(m.clock.master) && root["clock"]) {
    L.err(root["clock"]["master"], "clock.master '" + m.clock.master + "' is not a host of this manifest");
  }
  if (const auto c = root["clock"]; c && c.IsMap() && c["may_leave"] && c["may_leave"].IsSequence()) {
    for (const auto& h : c["may_leave"]) {
      if (!h.IsScalar()) continue;
      if (!m.host(h.Scalar())) L.err(h, "clock.may_leave: '" + h.Scalar() + "' is not a host of this manifest");
      else if (h.Scalar() == m.clock.master) L.err(h, "clock.may_leave: '" + h.Scalar() + "' drives the clock; the run ends when it leaves");
    }
  }
  if (m.dds_config.empty()) {
    try {
      m.dds_config = dds::default_cyclone_config();
    } catch (const std::exception& e) {
      L.errors.push_back({origin, 1, e.what()});
    }
  }
  if (m.qos_profiles.empty() && !m.dds_config.empty()) {
    try {
      m.qos_profiles = default_qos_profiles_path();
    } catch (const std::exception& e) {
      L.errors.push_back({origin, 1, e.what()});
    }
  }
  if (!L.errors.empty()) throw ConfigurationError(L.errors);
  return m;
}

dds::QosProfile lockstep_qos(const dds::QosProfile& p) {
  dds::QosProfile q = p;
  q.reliability = dds::Reliability::kReliable;
  q.max_blocking_time = std::chrono::seconds(10);
  q.history = dds::HistoryKind::kKeepAll;
  q.max_samples.reset();
  q.deadline.reset();
  q.lifespan.reset();
  q.latency_budget.reset();
  q.liveliness_lease.reset();
  return q;
}

int Deployment::expected_matches(const ResolvedPort& p) const {
  int n = 0;
  for (const auto* o : all_ports()) {
    if (o->topic != p.topic || o->direction == p.direction) continue;
    const auto& w = p.direction == PortDirection::kWrite ? p : *o;
    const auto& r = p.direction == PortDirection::kWrite ? *o : p;
    if (dds::check_compatibility(w.qos, r.qos).empty()) ++n;
  }
  return n;
}

std::vector<const ResolvedPort*> Deployment::all_ports() const {
  std::vector<const ResolvedPort*> out;
  for (const auto& [host, comps] : components) {
    for (const auto& c : comps) {
      for (const auto& p : c.ports) out.push_back(&p);
    }
  }
  return out;
}

Deployment validate(Manifest manifest, const Registry& registry) {
  std::vector<Diagnostic> errors;
  Deployment d{std::move(manifest), {}, {}, {}};
  const Manifest& m = d.manifest;
  try {
    d.profiles = dds::QosProfileSet::load_file(m.qos_profiles);
  } catch (const dds::ConfigError& e) {
    errors.push_back({e.file(), e.line(), "QoS profiles: " + e.message()});
  }
  const bool have_profiles = errors.empty();

  std::map<std::string, std::pair<std::string, int>> names;  // instance name -> host, line
  for (const auto& h : m.hosts) {
    auto& list = d.components[h.name];
    for (const auto& cs : h.components) {
      if (auto it = names.find(cs.name); it != names.end()) {
        errors.push_back({cs.file, cs.line, "component name '" + cs.name + "' is already used (line " +
                                                std::to_string(it->second.second) + ")"});
        continue;
      }
      names[cs.name] = {h.name, cs.line};
      const ComponentType* type = registry.find(cs.type);
      if (!type) {
        std::string known;
        for (const auto& [n, t] : registry.types()) known += (known.empty() ? "" : ", ") + n;
        errors.push_back({cs.file, cs.line, "unknown component type '" + cs.type + "' (known: " + known + ")"});
        continue;
      }
      std::vector<Diagnostic> perr;
      std::any options = type->parse(cs.params, perr);
      if (!perr.empty()) {
        for (auto& e : perr) {
          e.message = cs.name + ": " + e.message;
          errors.push_back(std::move(e));
        }
        continue;
      }
      ResolvedComponent rc{&cs, type, options, {}};
      const auto decls = type->ports(options);
      std::set<std::string> port_names;
      for (const auto& pd : decls) port_names.insert(pd.port);
      auto known_ports = [&] {
        std::string s;
        for (const auto& p : port_names) s += (s.empty() ? "" : ", ") + p;
        return s;
      };
      for (const auto& [port, topic] : cs.remap) {
        if (!port_names.count(port)) {
          errors.push_back({cs.file, cs.line, cs.name + ": remap of unknown port '" + port + "' (ports: " + known_ports() + ")"});
        } else if (topic.empty()) {
          errors.push_back({cs.file, cs.line, cs.name + ": remap of '" + port + "' to an empty topic name"});
        }
      }
      for (const auto& [port, profile] : cs.qos) {
        if (!port_names.count(port)) {
          errors.push_back({cs.file, cs.line, cs.name + ": QoS override of unknown port '" + port + "' (ports: " + known_ports() + ")"});
        } else if (have_profiles && !d.profiles.contains(profile)) {
          errors.push_back({cs.file, cs.line, cs.name + ": QoS override '" + port + ": " + profile +
                                                  "': unknown profile (in " + m.qos_profiles + ")"});
        }
      }
      for (const auto& pd : decls) {
        ResolvedPort rp;
        rp.host = h.name;
        rp.component = cs.name;
        rp.port = pd.port;
        rp.topic = cs.remap.count(pd.port) ? cs.remap.at(pd.port) : pd.topic;
        rp.profile = cs.qos.count(pd.port) ? cs.qos.at(pd.port) : pd.profile;
        rp.direction = pd.direction;
        rp.descriptor = pd.descriptor;
        rp.file = cs.file;
        rp.line = cs.line;
        if (have_profiles) {
          if (!d.profiles.contains(rp.profile)) {
            errors.push_back({cs.file, cs.line, cs.name + "." + pd.port + ": unknown QoS profile '" + rp.profile +
                                                    "' (in " + m.qos_profiles + ")"});
            continue;
          }
          rp.qos = d.profiles.get(rp.profile);
        }
        rc.ports.push_back(std::move(rp));
      }
      list.push_back(std::move(rc));
    }
  }
  // Topic types and QoS compatibility across the whole deployment.
  const auto ports = d.all_ports();
  std::map<std::string, const ResolvedPort*> type_of_topic;
  for (const auto* p : ports) {
    auto [it, fresh] = type_of_topic.emplace(p->topic, p);
    if (!fresh && it->second->descriptor != p->descriptor) {
      errors.push_back({p->file, p->line, p->component + "." + p->port + ": topic '" + p->topic + "' has type " +
                                              p->descriptor->m_typename + " here but " +
                                              it->second->descriptor->m_typename + " in " + it->second->component +
                                              "." + it->second->port + " (line " + std::to_string(it->second->line) + ")"});
    }
  }
  if (have_profiles) {
    for (const auto* r : ports) {
      if (r->direction != PortDirection::kRead) continue;
      bool has_writer = false;
      for (const auto* w : ports) {
        if (w->direction != PortDirection::kWrite || w->topic != r->topic) continue;
        has_writer = true;
        for (const auto& inc : dds::check_compatibility(w->qos, r->qos)) {
          errors.push_back({r->file, r->line,
                            "QoS incompatible on '" + r->topic + "': writer " + w->host + "/" + w->component + "." +
                                w->port + " (profile " + w->profile + ", line " + std::to_string(w->line) +
                                ") and reader " + r->host + "/" + r->component + "." + r->port + " (profile " +
                                r->profile + "): " + inc.policy + ": " + inc.detail});
        }
      }
      if (!has_writer) {
        d.warnings.push_back({r->file, r->line, r->component + "." + r->port + ": no writer of '" + r->topic +
                                                    "' in this deployment"});
      }
    }
  }
  if (!errors.empty()) throw ConfigurationError(errors);
  return d;
}

}  // namespace encircle::runtime
