#pragma once
/// @file
/// A located problem in a configuration file ("deployment/x.yaml:12: unknown key 'gain'").
#include <stdexcept>
#include <string>
#include <vector>

namespace encircle::runtime {

struct Diagnostic {
  std::string file;
  int line = 0;
  std::string message;
  std::string str() const { return file + ":" + std::to_string(line) + ": " + message; }
};

/// Thrown when a configuration has problems; what() lists them all, one per line.
class ConfigurationError : public std::runtime_error {
 public:
  explicit ConfigurationError(std::vector<Diagnostic> d);
  const std::vector<Diagnostic>& diagnostics() const { return diagnostics_; }

 private:
  std::vector<Diagnostic> diagnostics_;
};

}  // namespace encircle::runtime
