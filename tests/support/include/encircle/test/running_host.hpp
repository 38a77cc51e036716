#pragma once
/// @file
/// Runs one host of an inline manifest (wall clock) in a background thread for component tests,
/// and stops and joins it whatever the test's outcome.
#include <string>
#include <thread>

#include "encircle/runtime/container.hpp"
#include "encircle/test/dds_test.hpp"

namespace encircle::test {

class RunningHost {
 public:
  /// `components_yaml` is the list under `components:` (indented by 6 spaces), e.g.
  /// "      - type: sync\n        params: {...}\n".
  RunningHost(const runtime::Registry& registry, int domain, const std::string& components_yaml,
              Duration max_duration = std::chrono::seconds(30))
      : deployment_(runtime::validate(
            runtime::load_manifest_string("system: test\ndomain: " + std::to_string(domain) + "\ndds_config: " +
                                              std::string(ENCIRCLE_SOURCE_DIR) +
                                              "/qos/cyclonedds-loopback.xml\nhosts:\n  host:\n    components:\n" +
                                              components_yaml,
                                          "inline.yaml"),
            registry)),
        container_(deployment_, "host", options(max_duration)),
        thread_([this] { result_ = container_.run(); }) {}
  ~RunningHost() { stop(); }
  RunningHost(const RunningHost&) = delete;
  RunningHost& operator=(const RunningHost&) = delete;

  /// Stops the container and waits for it; returns how the run ended.
  const runtime::RunResult& stop() {
    container_.stop("test done");
    if (thread_.joinable()) thread_.join();
    return result_;
  }

 private:
  static runtime::RunOptions options(Duration max_duration) {
    runtime::RunOptions o;
    o.duration = max_duration;
    o.install_signal_handlers = false;
    o.run_dir = ::testing::TempDir();
    return o;
  }
  runtime::Deployment deployment_;
  runtime::Container container_;
  runtime::RunResult result_;
  std::thread thread_;
};

}  // namespace encircle::test
