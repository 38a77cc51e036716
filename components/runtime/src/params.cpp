#include <charconv>
#include <cstdlib>
#include <set>

#include "encircle/runtime/params.hpp"
#include "encircle/runtime/registry.hpp"

namespace encircle::runtime {

ParamNode::ParamNode() = default;
ParamNode::~ParamNode() = default;
ParamNode::ParamNode(const ParamNode&) = default;
ParamNode::ParamNode(ParamNode&&) noexcept = default;
ParamNode& ParamNode::operator=(const ParamNode&) = default;
ParamNode& ParamNode::operator=(ParamNode&&) noexcept = default;

namespace detail {

bool parse_scalar(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  out = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

bool parse_scalar(const std::string& s, std::int64_t& out) {
  const char* b = s.data();
  const char* e = s.data() + s.size();
  if (b != e && *b == '+') ++b;
  auto [p, ec] = std::from_chars(b, e, out);
  return ec == std::errc() && p == e && b != e;
}

bool parse_scalar(const std::string& s, bool& out) {
  if (s == "true" || s == "True" || s == "yes" || s == "on") {
    out = true;
    return true;
  }
  if (s == "false" || s == "False" || s == "no" || s == "off") {
    out = false;
    return true;
  }
  return false;
}

}  // namespace detail

void Registry::parse_fields(const std::string& type_name, const std::deque<FieldInfo>& fields, void* options,
                            const ParamNode& params, std::vector<Diagnostic>& errors) {
  if (params.kind == ParamNode::Kind::kNull) {
    // no params block: fine unless something is required
  } else if (params.kind != ParamNode::Kind::kMap) {
    errors.push_back(params.error(type_name + ": 'params' must be a map"));
    return;
  }
  std::set<std::string> seen;
  for (std::size_t i = 0; i < params.entries.size(); ++i) {
    const auto& [key, value] = params.entries[i];
    const FieldInfo* f = nullptr;
    for (const auto& fi : fields) {
      if (fi.spec.name == key) f = &fi;
    }
    const int line = i < params.key_lines.size() ? params.key_lines[i] : params.line;
    if (!f) {
      std::string known;
      for (const auto& fi : fields) known += (known.empty() ? "" : ", ") + fi.spec.name;
      // value.file: the overlay or --set that added the entry, else the manifest itself
      errors.push_back({value.file.empty() ? params.file : value.file, line,
                        "unknown parameter '" + key + "' for component type '" + type_name +
                            "' (known: " + (known.empty() ? "none" : known) + ")"});
      continue;
    }
    if (!seen.insert(key).second) {
      errors.push_back({value.file.empty() ? params.file : value.file, line, "parameter '" + key + "' given twice"});
      continue;
    }
    f->parse(options, value, errors);
  }
  for (const auto& fi : fields) {
    if (fi.spec.required && !seen.count(fi.spec.name)) {
      errors.push_back(params.error(type_name + ": required parameter '" + fi.spec.name + "' is missing (" +
                                    fi.spec.doc + ")"));
    }
  }
}

std::vector<ParamSpec> ComponentType::describe() const {
  std::vector<ParamSpec> out;
  for (const auto& f : fields) out.push_back(f.spec);
  return out;
}

}  // namespace encircle::runtime
