#include "encircle/runtime/overrides.hpp"

#include <yaml-cpp/yaml.h>

#include "yaml_param.hpp"

namespace encircle::runtime {

ParamOverride parse_set_override(const std::string& text) {
  const std::string origin = "--set " + text;
  const auto eq = text.find('=');
  const std::string path = text.substr(0, eq);
  const auto d1 = path.find('.');
  const auto d2 = d1 == std::string::npos ? std::string::npos : path.find('.', d1 + 1);
  if (eq == std::string::npos || d1 == std::string::npos || d2 == std::string::npos ||
      path.find('.', d2 + 1) != std::string::npos || d1 == 0 || d2 == d1 + 1 ||
      d2 + 1 == path.size()) {
    throw ConfigurationError(
        {{origin, 0,
          "expected host.component.param=value (e.g. r1.create_base.device=/dev/ttyUSB0)"}});
  }
  ParamOverride o;
  o.host = path.substr(0, d1);
  o.component = path.substr(d1 + 1, d2 - d1 - 1);
  o.param = path.substr(d2 + 1);
  o.origin = origin;
  try {
    o.value = detail::to_param_node(YAML::Load(text.substr(eq + 1)), origin);
  } catch (const YAML::Exception& e) {
    throw ConfigurationError({{origin, 0, "the value is not YAML: " + e.msg}});
  }
  o.value.line = 1;
  return o;
}

std::vector<ParamOverride> load_overlay(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigurationError({{path, 0, "cannot read the overlay file"}});
  } catch (const YAML::Exception& e) {
    throw ConfigurationError({{path, e.mark.line + 1, e.msg}});
  }
  std::vector<Diagnostic> errors;
  std::vector<ParamOverride> out;
  auto line = [](const YAML::Node& n) { return n.Mark().line + 1; };
  if (!root.IsMap()) {
    throw ConfigurationError(
        {{path, root ? line(root) : 0, "an overlay is a map with one key, hosts"}});
  }
  for (const auto& kv : root) {
    const auto key = detail::map_key(kv.first, path);
    if (key != "hosts") {
      errors.push_back(
          {path, line(kv.first), "unknown key '" + key + "' in an overlay (allowed: hosts)"});
      continue;
    }
    if (!kv.second.IsMap()) {
      errors.push_back({path, line(kv.second), "hosts: expected host -> component -> parameters"});
      continue;
    }
    for (const auto& h : kv.second) {
      if (!h.second.IsMap()) {
        errors.push_back(
            {path, line(h.second),
             "host " + detail::map_key(h.first, path) + ": expected component -> parameters"});
        continue;
      }
      for (const auto& c : h.second) {
        if (!c.second.IsMap()) {
          errors.push_back(
              {path, line(c.second),
               "component " + detail::map_key(c.first, path) + ": expected a map of parameters"});
          continue;
        }
        for (const auto& p : c.second) {
          ParamOverride o;
          o.host = detail::map_key(h.first, path);
          o.component = detail::map_key(c.first, path);
          o.param = detail::map_key(p.first, path);
          o.value = detail::to_param_node(p.second, path);
          o.origin = path + ":" + std::to_string(line(p.first));
          out.push_back(std::move(o));
        }
      }
    }
  }
  if (!errors.empty()) throw ConfigurationError(errors);
  return out;
}

void apply_overrides(Manifest& m, const std::vector<ParamOverride>& overrides) {
  std::vector<Diagnostic> errors;
  for (const auto& o : overrides) {
    HostSpec* host = nullptr;
    for (auto& h : m.hosts) host = h.name == o.host ? &h : host;
    if (host == nullptr) {
      std::string names;
      for (const auto& h : m.hosts) names += (names.empty() ? "" : ", ") + h.name;
      errors.push_back({o.value.file, o.value.line,
                        m.file + " has no host '" + o.host + "' (hosts: " + names + ")"});
      continue;
    }
    ComponentSpec* comp = nullptr;
    for (auto& c : host->components) comp = c.name == o.component ? &c : comp;
    if (comp == nullptr) {
      std::string names;
      for (const auto& c : host->components) names += (names.empty() ? "" : ", ") + c.name;
      errors.push_back({o.value.file, o.value.line,
                        "host '" + o.host + "' has no component '" + o.component +
                            "' (components: " + names + ")"});
      continue;
    }
    auto& params = comp->params;
    if (params.kind != ParamNode::Kind::kMap) {
      params.kind = ParamNode::Kind::kMap;
      params.entries.clear();
      params.key_lines.clear();
    }
    bool replaced = false;
    for (std::size_t i = 0; i < params.entries.size(); ++i) {
      if (params.entries[i].first == o.param) {
        params.entries[i].second = o.value;
        params.key_lines[i] = o.value.line;
        replaced = true;
      }
    }
    if (!replaced) {
      params.entries.emplace_back(o.param, o.value);
      params.key_lines.push_back(o.value.line);
    }
  }
  if (!errors.empty()) throw ConfigurationError(errors);
}

}  // namespace encircle::runtime
