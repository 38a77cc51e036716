#include "encircle/runtime/log.hpp"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <mutex>
#include <stdexcept>

namespace encircle::runtime {
namespace {

std::mutex g_mu;
std::shared_ptr<spdlog::logger>& root() {
  static std::shared_ptr<spdlog::logger> l = [] {
    auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
    auto lg = std::make_shared<spdlog::logger>("encircle", sink);
    lg->set_pattern("%H:%M:%S.%e %^%-5l%$ %v");
    lg->set_level(spdlog::level::info);
    return lg;
  }();
  return l;
}

spdlog::level::level_enum to_spd(LogLevel l) {
  switch (l) {
    case LogLevel::kDebug: return spdlog::level::debug;
    case LogLevel::kInfo: return spdlog::level::info;
    case LogLevel::kWarn: return spdlog::level::warn;
    case LogLevel::kError: return spdlog::level::err;
  }
  return spdlog::level::info;
}

}  // namespace

Logger::Logger(std::string name) : name_(std::move(name)) {}

void Logger::write(LogLevel level, const std::string& msg) const {
  std::shared_ptr<spdlog::logger> l;
  {
    std::lock_guard lk(g_mu);
    l = root();
  }
  l->log(to_spd(level), "[{}] {}", name_, msg);
}

void configure_logging(LogLevel level, const std::string& file_path) {
  std::lock_guard lk(g_mu);
  std::vector<spdlog::sink_ptr> sinks{std::make_shared<spdlog::sinks::stderr_color_sink_mt>()};
  if (!file_path.empty()) sinks.push_back(std::make_shared<spdlog::sinks::basic_file_sink_mt>(file_path, true));
  auto lg = std::make_shared<spdlog::logger>("encircle", sinks.begin(), sinks.end());
  lg->set_pattern("%H:%M:%S.%e %^%-5l%$ %v");
  lg->set_level(to_spd(level));
  lg->flush_on(spdlog::level::warn);
  root() = lg;
}

LogLevel parse_log_level(const std::string& s) {
  if (s == "debug") return LogLevel::kDebug;
  if (s == "info") return LogLevel::kInfo;
  if (s == "warn" || s == "warning") return LogLevel::kWarn;
  if (s == "error") return LogLevel::kError;
  throw std::invalid_argument("log level '" + s + "': must be one of debug, info, warn, error");
}

}  // namespace encircle::runtime
