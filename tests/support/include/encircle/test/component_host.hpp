#pragma once
/// @file
/// The component-test harness: one host of an inline manifest (the components under test, on a
/// domain of their own, with the loopback config) run by the real runtime::Container — in the
/// calling thread to its end (run), or in a background thread while the test publishes inputs
/// and reads outputs (start / stop). The test observes through its own participant: readers and
/// writers on the component's topics, and a StatusMonitor on rt/encircle/status.
#include <initializer_list>
#include <optional>
#include <string>
#include <thread>

#include "encircle/runtime/container.hpp"
#include "encircle/runtime/registry.hpp"
#include "encircle/test/dds_test.hpp"

namespace encircle::test {

/// A registry holding the components whose ENCIRCLE_REGISTER_COMPONENT functions are given, e.g.
/// `registry_with({encircle_register_component_sync})`.
runtime::Registry registry_with(std::initializer_list<void (*)(runtime::Registry&)> registrations);

/// How the host runs.
struct HostOptions {
  /// A manifest `clock:` entry; empty: the wall clock. The host is named "host", so a lockstep
  /// host is its own master: "clock: {mode: lockstep, step: 10ms, master: host, join_timeout:
  /// 20s}".
  std::string clock;
  /// The run ends after this much system time at the latest (30 s: a stopped test never hangs).
  Duration duration = std::chrono::seconds(30);
  /// Outputs and logs (metrics writes summary.json there); empty: test_run_dir().
  std::string run_dir;
};

/// A wall-clock host that runs at most `duration`.
HostOptions wall_clock(Duration duration);
/// A lockstep host, its own clock master, stepping `step` (a manifest duration, "10ms") for at
/// most `duration` of simulation time: as fast as the machine goes, deterministic.
HostOptions lockstep(Duration duration, const std::string& step = "10ms");

/// A fresh directory for the running test's outputs, "<gtest temp
/// dir>/encircle_<suite>_<test>_<pid>" (emptied if it exists).
std::string test_run_dir();

/// The text of a one-host manifest ("system: test", host "host") on `domain`. `components` is the
/// YAML list of components written from column 0 ("- type: sync\n  params: {...}\n"); it is
/// indented under hosts.host.components here.
std::string inline_manifest(int domain, const std::string& components,
                            const std::string& clock = "");

/// The run options of a test host: no signal handlers, run directory `run_dir` (empty: gtest's temp
/// dir).
runtime::RunOptions test_run_options(Duration duration, const std::string& run_dir = "");

/// One host of an inline manifest, validated at construction (a bad parameter throws
/// runtime::ConfigurationError naming inline.yaml:line). `registry` must outlive the host.
class ComponentHost {
 public:
  ComponentHost(const runtime::Registry& registry, int domain, const std::string& components,
                HostOptions options = {});
  /// Stops a started host and joins it; removes the run directory test_run_dir() made for it
  /// (kept when ENCIRCLE_KEEP_TEST_OUTPUT is set).
  ~ComponentHost();
  ComponentHost(const ComponentHost&) = delete;
  ComponentHost& operator=(const ComponentHost&) = delete;

  /// Runs the host in this thread until its duration, a component's stop request or an error.
  runtime::RunResult run();
  /// Starts the host in a background thread and returns at once.
  void start();
  /// Asks a started host to stop and waits for it; returns how the run ended. Further calls
  /// return the same result.
  const runtime::RunResult& stop();

  const runtime::Deployment& deployment() const { return deployment_; }
  /// Where the host writes its outputs.
  const std::string& run_dir() const { return options_.run_dir; }

 private:
  runtime::Deployment deployment_;
  HostOptions options_;
  std::optional<runtime::Container> container_;
  runtime::RunResult result_;
  std::thread thread_;
  bool owns_run_dir_ = false;
};

}  // namespace encircle::test
