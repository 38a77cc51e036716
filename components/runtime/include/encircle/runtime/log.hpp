#pragma once
/// @file
/// Per-component logger (fmt formatting; spdlog behind the .cpp so that components do not pay for
/// its headers). Lines are prefixed with "host/component".
#include <fmt/core.h>

#include <memory>
#include <string>

namespace encircle::runtime {

enum class LogLevel { kDebug, kInfo, kWarn, kError };

class Logger {
 public:
  explicit Logger(std::string name);
  template <class... A>
  void debug(fmt::format_string<A...> f, A&&... a) const { write(LogLevel::kDebug, fmt::format(f, std::forward<A>(a)...)); }
  template <class... A>
  void info(fmt::format_string<A...> f, A&&... a) const { write(LogLevel::kInfo, fmt::format(f, std::forward<A>(a)...)); }
  template <class... A>
  void warn(fmt::format_string<A...> f, A&&... a) const { write(LogLevel::kWarn, fmt::format(f, std::forward<A>(a)...)); }
  template <class... A>
  void error(fmt::format_string<A...> f, A&&... a) const { write(LogLevel::kError, fmt::format(f, std::forward<A>(a)...)); }
  void write(LogLevel level, const std::string& msg) const;
  const std::string& name() const { return name_; }

 private:
  std::string name_;
};

/// Process-wide log setup: level, and an optional file (the run directory's log) besides stderr.
void configure_logging(LogLevel level, const std::string& file_path = "");
LogLevel parse_log_level(const std::string& s);

}  // namespace encircle::runtime
