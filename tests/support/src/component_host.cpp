// ComponentHost (see component_host.hpp).
#include "encircle/test/component_host.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <stdexcept>

namespace encircle::test {

runtime::Registry registry_with(std::initializer_list<void (*)(runtime::Registry&)> registrations) {
  runtime::Registry r;
  for (auto* add : registrations) add(r);
  return r;
}

std::string inline_manifest(int domain, const std::string& components, const std::string& clock) {
  std::ostringstream m;
  m << "system: test\ndomain: " << domain << "\ndds_config: " << ENCIRCLE_SOURCE_DIR
    << "/qos/cyclonedds-loopback.xml\n";
  if (!clock.empty()) m << clock << (clock.back() == '\n' ? "" : "\n");
  m << "hosts:\n  host:\n    components:\n";
  std::istringstream lines(components);
  for (std::string line; std::getline(lines, line);)
    m << (line.empty() ? "" : "      ") << line << "\n";
  return m.str();
}

HostOptions wall_clock(Duration duration) {
  HostOptions o;
  o.duration = duration;
  return o;
}

HostOptions lockstep(Duration duration, const std::string& step) {
  HostOptions o = wall_clock(duration);
  o.clock = "clock: {mode: lockstep, step: " + step + ", master: host, join_timeout: 20s}";
  return o;
}

std::string test_run_dir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const auto dir = std::filesystem::path(::testing::TempDir()) /
                   ("encircle_" + std::string(info ? info->test_suite_name() : "none") + "_" +
                    (info ? info->name() : "none") + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

runtime::RunOptions test_run_options(Duration duration, const std::string& run_dir) {
  runtime::RunOptions o;
  o.run_dir = run_dir.empty() ? ::testing::TempDir() : run_dir;
  o.duration = duration;
  o.install_signal_handlers = false;
  return o;
}

ComponentHost::ComponentHost(const runtime::Registry& registry, int domain,
                             const std::string& components, HostOptions options)
    : deployment_(
          runtime::validate(runtime::load_manifest_string(
                                inline_manifest(domain, components, options.clock), "inline.yaml"),
                            registry)),
      options_(std::move(options)) {
  if (options_.run_dir.empty()) {
    options_.run_dir = test_run_dir();
    owns_run_dir_ = true;
  }
}

ComponentHost::~ComponentHost() {
  stop();
  container_.reset();  // its logs close before the directory goes
  if (owns_run_dir_ && std::getenv("ENCIRCLE_KEEP_TEST_OUTPUT") == nullptr) {
    std::error_code ignored;
    std::filesystem::remove_all(options_.run_dir, ignored);
  }
}

runtime::RunResult ComponentHost::run() {
  if (container_) throw std::logic_error("ComponentHost: the host was already run");
  container_.emplace(deployment_, "host", test_run_options(options_.duration, options_.run_dir));
  result_ = container_->run();
  return result_;
}

void ComponentHost::start() {
  if (container_) throw std::logic_error("ComponentHost: the host was already run");
  container_.emplace(deployment_, "host", test_run_options(options_.duration, options_.run_dir));
  thread_ = std::thread([this] { result_ = container_->run(); });
}

const runtime::RunResult& ComponentHost::stop() {
  if (thread_.joinable()) {
    container_->stop("test done");
    thread_.join();
  }
  return result_;
}

}  // namespace encircle::test
