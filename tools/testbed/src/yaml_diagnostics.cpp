#include "encircle/testbed/yaml_diagnostics.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <stdexcept>

#include "encircle/dds/qos_profiles.hpp"

namespace encircle::testbed {

int YamlDiagnostics::line(const YAML::Node& n) {
  return n.Mark().line >= 0 ? n.Mark().line + 1 : 0;
}

YAML::Node YamlDiagnostics::parse(const std::string& text) const {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw runtime::ConfigurationError(
        {{file, e.mark.line >= 0 ? e.mark.line + 1 : 0, "YAML syntax: " + e.msg}});
  }
}

void YamlDiagnostics::err(const YAML::Node& n, const std::string& msg) {
  errors.push_back({file, line(n), msg});
}

bool YamlDiagnostics::check_keys(const YAML::Node& map, const std::set<std::string>& allowed,
                                 const std::string& where) {
  bool ok = true;
  for (const auto& kv : map) {
    const auto k = kv.first.as<std::string>();
    if (!allowed.count(k)) {
      std::string a;
      for (const auto& x : allowed) a += (a.empty() ? "" : ", ") + x;
      err(kv.first, "unknown key '" + k + "' in " + where + " (allowed: " + a + ")");
      ok = false;
    }
  }
  return ok;
}

std::optional<double> YamlDiagnostics::number(const YAML::Node& n, const std::string& what,
                                              double lo, double hi, bool lo_open, bool hi_open,
                                              const std::string& range) {
  double v = 0;
  try {
    if (!n.IsScalar()) throw std::runtime_error("not a scalar");
    v = n.as<double>();
  } catch (const std::exception&) {
    err(n, what + ": expected a number");
    return std::nullopt;
  }
  const bool below = lo_open ? !(v > lo) : !(v >= lo);
  const bool above = hi_open ? !(v < hi) : !(v <= hi);
  if (!std::isfinite(v) || below || above) {
    err(n, what + " = " + n.Scalar() + ": must be " + range);
    return std::nullopt;
  }
  return v;
}

std::optional<Duration> YamlDiagnostics::duration(const YAML::Node& n, const std::string& what,
                                                  bool positive, const std::string& example) {
  if (!n.IsScalar()) {
    err(n, what + ": expected a duration with a unit (e.g. " + example + ")");
    return std::nullopt;
  }
  try {
    const auto d = dds::parse_duration(n.Scalar());
    if (!d) {
      err(n, what + " must be finite");
      return std::nullopt;
    }
    if (d->count() < 0 || (positive && d->count() == 0)) {
      err(n, what + " = " + n.Scalar() + ": must be " + (positive ? "> 0" : ">= 0"));
      return std::nullopt;
    }
    return *d;
  } catch (const std::exception& e) {
    err(n, what + " = '" + n.Scalar() + "': " + e.what());
    return std::nullopt;
  }
}

}  // namespace encircle::testbed
