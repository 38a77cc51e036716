#pragma once
/// @file
/// Reading a hand-written YAML file (a faults file, a manifest's `network:` section, an
/// experiment spec) so that every problem is collected with its file and line instead of the
/// first one thrown: unknown keys with the allowed ones, numbers out of their range, durations
/// without units. The loaders of testbed/faults.cpp and experiment/spec.cpp build on it; the
/// collected errors become one runtime::ConfigurationError.
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/runtime/diagnostic.hpp"

namespace YAML {
class Node;
}

namespace encircle::testbed {

class YamlDiagnostics {
 public:
  explicit YamlDiagnostics(std::string file_path) : file(std::move(file_path)) {}

  /// Parses `text` (the contents of `file`); a syntax error throws runtime::ConfigurationError
  /// naming file and line.
  YAML::Node parse(const std::string& text) const;

  /// The 1-based line of a node (0 when yaml-cpp has no mark for it).
  static int line(const YAML::Node& n);

  void err(const YAML::Node& n, const std::string& msg);

  /// Every key of `map` not in `allowed` is an error naming the allowed ones; false if any.
  bool check_keys(const YAML::Node& map, const std::set<std::string>& allowed,
                  const std::string& where);

  /// A finite number in the range [lo or (lo, hi] or hi) (open ends by lo_open / hi_open);
  /// `range` is how the error states it ("in [0, 100)").
  std::optional<double> number(const YAML::Node& n, const std::string& what, double lo, double hi,
                               bool lo_open, bool hi_open, const std::string& range);

  /// A duration with its unit ("300ms", "5s"), finite and >= 0 (> 0 when `positive`);
  /// `example` is what the error suggests.
  std::optional<Duration> duration(const YAML::Node& n, const std::string& what, bool positive,
                                   const std::string& example = "300ms, 5s");

  std::string file;
  std::vector<runtime::Diagnostic> errors;
};

}  // namespace encircle::testbed
