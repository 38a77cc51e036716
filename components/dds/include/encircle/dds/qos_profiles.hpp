#pragma once
/// @file
/// Named QoS profiles loaded from YAML (qos/profiles.yaml). Unknown keys, wrong types and bad
/// values are rejected with file and line.
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "encircle/dds/qos.hpp"

namespace encircle::dds {

/// A YAML error: what() is "file:line: message".
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, int line, const std::string& message);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  int line_;
  std::string message_;
};

/// The profiles of one file, by name, plus where each was defined.
class QosProfileSet {
 public:
  /// Loads and validates a profiles file; throws ConfigError naming file and line.
  static QosProfileSet load_file(const std::string& path);
  /// Same, from text (`origin` names it in errors).
  static QosProfileSet load_string(const std::string& yaml_text, const std::string& origin);

  bool contains(const std::string& name) const { return profiles_.count(name) != 0; }
  /// Throws std::out_of_range naming the profile and the file when absent.
  const QosProfile& get(const std::string& name) const;
  std::vector<std::string> names() const;
  const std::string& origin() const { return origin_; }
  int line_of(const std::string& name) const;

 private:
  std::string origin_;
  std::map<std::string, QosProfile> profiles_;
  std::map<std::string, int> lines_;
};

/// Parses "100ms", "0.5s", "20us", "15ns", "2min" or "infinite" (nullopt); throws
/// std::invalid_argument with the reason otherwise. Plain numbers are rejected (no unit).
std::optional<Duration> parse_duration(const std::string& text);

}  // namespace encircle::dds
