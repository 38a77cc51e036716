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
                            const ParamNode& params, std::vector<Diagnostic>& errors, std::set<std::string>* failed) {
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
    const std::size_t before = errors.size();
    f->parse(options, value, errors);
    if (failed && errors.size() != before) failed->insert(key);
  }
  for (const auto& fi : fields) {
    if (fi.spec.required && !seen.count(fi.spec.name)) {
      if (failed) failed->insert(fi.spec.name);
      errors.push_back(params.error(type_name + ": required parameter '" + fi.spec.name + "' is missing (" +
                                    fi.spec.doc + ")"));
    }
  }
}

namespace {

bool ends_with_option(const std::string& option, const std::string& name) {
  if (name.empty() || option.size() < name.size()) return false;
  if (option.compare(option.size() - name.size(), name.size(), name) != 0) return false;
  return option.size() == name.size() || option[option.size() - name.size() - 1] == '.';
}

}  // namespace

const FieldInfo* Registry::field_of_option(const std::deque<FieldInfo>& fields, const std::string& option) {
  const FieldInfo* best = nullptr;
  std::size_t best_len = 0;
  for (const auto& f : fields) {
    auto consider = [&](const std::string& name) {
      if (ends_with_option(option, name) && name.size() > best_len) {
        best = &f;
        best_len = name.size();
      }
    };
    consider(f.spec.name);
    for (const auto& a : f.validated_as) consider(a);
  }
  return best;
}

void Registry::report_option_issues(const std::string& type_name, const std::deque<FieldInfo>& fields,
                                    const ParamNode& params, const std::vector<OptionIssue>& issues,
                                    const std::set<std::string>& failed, bool parsed,
                                    std::vector<Diagnostic>& errors) {
  for (const auto& issue : issues) {
    const FieldInfo* f = field_of_option(fields, issue.option());
    if (!f) {
      if (parsed) errors.push_back(params.error(type_name + ": " + issue.message));
      continue;
    }
    const std::string& key = f->spec.name;
    if (failed.count(key)) continue;  // already reported by parsing; the default stood in
    bool given = false;
    if (params.kind == ParamNode::Kind::kMap) {
      for (std::size_t i = 0; i < params.entries.size() && !given; ++i) {
        const auto& [k, value] = params.entries[i];
        if (k != key) continue;
        given = true;
        const int line = i < params.key_lines.size() ? params.key_lines[i] : value.line;
        errors.push_back({value.file.empty() ? params.file : value.file, line, type_name + ": " + issue.message});
      }
    }
    if (!given) {
      errors.push_back(params.error(type_name + ": " + issue.message + " (the default of '" + key +
                                    "', not given here)"));
    }
  }
}

void Registry::attach_rules(std::deque<FieldInfo>& fields, const std::vector<OptionRule>& rules) {
  for (const auto& r : rules) {
    const std::string option = r.option();
    FieldInfo* f = const_cast<FieldInfo*>(field_of_option(fields, option));
    if (!f) continue;
    std::string& doc = f->spec.rule;
    // A rule on a differently named option (fov_margin_rad for fov_margin_deg) says whose it is.
    std::string rule = r.rule;
    if (!ends_with_option(option, f->spec.name)) rule = option.substr(option.rfind('.') + 1) + " " + rule;
    // one entry per distinct rule ("> 0; <= max_speed_mps"), after any declared choices
    bool present = false;
    std::size_t start = 0;
    while (start <= doc.size() && !present) {
      const std::size_t end = doc.find("; ", start);
      present = doc.substr(start, end == std::string::npos ? std::string::npos : end - start) == rule;
      if (end == std::string::npos) break;
      start = end + 2;
    }
    if (!present) doc += (doc.empty() ? "" : "; ") + rule;
  }
}

std::vector<ParamSpec> ComponentType::describe() const {
  std::vector<ParamSpec> out;
  for (const auto& f : fields) out.push_back(f.spec);
  return out;
}

}  // namespace encircle::runtime
