// encircle launch MANIFEST --host NAME | --all: runs one host's components in this process, or
// every host of the manifest, each in its own process (for simulation and tests).
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli.hpp"
#include "encircle/runtime/container.hpp"
#include "encircle/runtime/log.hpp"

extern char** environ;

namespace {

struct LaunchArgs {
  std::string manifest;
  std::string host;
  bool all = false;
  double duration_s = -1;
  std::string run_dir = ".";
  std::string log_level = "info";
  int domain = -1;  // override of the manifest's domain (e.g. parallel test runs)
  encircle::cli::OverrideArgs overrides;
};

int run_host(const LaunchArgs& a) {
  auto d = encircle::cli::load_deployment(a.manifest, a.all ? false : true, a.overrides);
  if (!d) return 2;
  if (a.domain >= 0) d->manifest.domain = a.domain;
  if (!d->manifest.host(a.host)) {
    std::cerr << a.manifest << ": no host '" << a.host << "'\n";
    return 2;
  }
  std::filesystem::create_directories(a.run_dir + "/logs");
  encircle::runtime::configure_logging(encircle::runtime::parse_log_level(a.log_level),
                                       a.run_dir + "/logs/" + a.host + ".log");
  encircle::runtime::RunOptions ro;
  ro.run_dir = a.run_dir;
  if (a.duration_s >= 0) ro.duration = encircle::seconds_to_duration(a.duration_s);
  encircle::runtime::Container c(*d, a.host, ro);
  const auto r = c.run();
  encircle::runtime::Logger("launch").info(
      "{}: ended after {:.2f} s system time, {:.2f} s wall ({}), exit {}", a.host, r.sim_seconds,
      r.wall_seconds, r.reason, r.exit_code);
  return r.exit_code;
}

volatile sig_atomic_t g_forward = 0;
void on_signal(int sig) {
  g_forward = sig;
}

int run_all(const LaunchArgs& a) {
  auto d = encircle::cli::load_deployment(a.manifest, true, a.overrides);
  if (!d) return 2;
  std::filesystem::create_directories(a.run_dir);
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  std::map<pid_t, std::string> children;
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  const auto t0 = std::chrono::steady_clock::now();
  for (const auto& h : d->manifest.hosts) {
    std::vector<std::string> args = {self,     "--log-level", a.log_level, "launch", a.manifest,
                                     "--host", h.name,        "--run-dir", a.run_dir};
    if (a.duration_s >= 0) {
      args.push_back("--duration");
      args.push_back(std::to_string(a.duration_s));
    }
    if (a.domain >= 0) {
      args.push_back("--domain");
      args.push_back(std::to_string(a.domain));
    }
    for (const auto& o : a.overrides.argv()) args.push_back(o);
    std::vector<char*> argv;
    for (auto& s : args) argv.push_back(s.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    if (posix_spawn(&pid, self.c_str(), nullptr, nullptr, argv.data(), environ) != 0) {
      std::cerr << "launch: cannot start host " << h.name << "\n";
      for (auto& [p, n] : children) kill(p, SIGTERM);
      return 2;
    }
    children[pid] = h.name;
  }
  const bool lockstep = d->manifest.clock.mode == encircle::runtime::ClockMode::kLockstep;
  const std::string master = d->manifest.clock.master;
  std::map<std::string, int> codes;
  std::optional<std::chrono::steady_clock::time_point> grace_until;
  bool terminated = false, killed = false;
  while (!children.empty()) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0) {
      const std::string host = children[pid];
      children.erase(pid);
      const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      codes[host] = code;
      if ((code != 0 || (lockstep && host == master) || !lockstep) && !grace_until) {
        // The run is over (or failed): give the others time to notice and stop cleanly.
        grace_until = std::chrono::steady_clock::now() + std::chrono::seconds(code == 0 ? 30 : 5);
      }
      continue;
    }
    if (g_forward) {
      for (auto& [p, n] : children) kill(p, g_forward);
      g_forward = 0;
      grace_until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    }
    const auto now = std::chrono::steady_clock::now();
    if (grace_until && now > *grace_until && !terminated) {
      for (auto& [p, n] : children) {
        std::cerr << "launch: host " << n << " did not end by itself: SIGTERM\n";
        kill(p, SIGTERM);
      }
      terminated = true;
      grace_until = now + std::chrono::seconds(5);
    } else if (grace_until && now > *grace_until && terminated && !killed) {
      for (auto& [p, n] : children) {
        std::cerr << "launch: host " << n << " ignored SIGTERM: SIGKILL\n";
        kill(p, SIGKILL);
      }
      killed = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  int worst = 0;
  // launch.json: keys in this order (ordered_json), hosts by name, two-space indent.
  nlohmann::ordered_json j;
  j["manifest"] = a.manifest;
  j["wall_seconds"] = wall;
  j["hosts"] = nlohmann::ordered_json::object();
  for (const auto& [h, c] : codes) {
    j["hosts"][h] = c;
    worst = std::max(worst, c);
    if (c != 0) std::cerr << "launch: host " << h << " exited with " << c << "\n";
  }
  std::ofstream(a.run_dir + "/launch.json") << j.dump(2) << "\n";
  return worst;
}

void setup(CLI::App& root, int& exit_code) {
  auto a = std::make_shared<LaunchArgs>();
  auto* cmd = root.add_subcommand("launch",
                                  "run a deployment: one host here (--host) or every host (--all)");
  cmd->add_option("manifest", a->manifest, "deployment manifest (YAML)")
      ->required()
      ->check(CLI::ExistingFile);
  auto* host = cmd->add_option("--host", a->host, "run this host's components in this process");
  auto* all = cmd->add_flag("--all", a->all,
                            "run every host of the manifest on this machine, one process each");
  host->excludes(all);
  cmd->add_option("--duration", a->duration_s, "end the run after this many seconds of system time")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--run-dir", a->run_dir, "where components write outputs and logs");
  cmd->add_option("--domain", a->domain, "use this DDS domain instead of the manifest's")
      ->check(CLI::Range(0, 230));
  a->overrides.add(cmd);
  cmd->callback([a, &exit_code] {
    if (a->host.empty() && !a->all)
      throw CLI::ValidationError("launch", "give --host NAME or --all");
    a->log_level = encircle::cli::log_level();
    exit_code = a->all ? run_all(*a) : run_host(*a);
  });
}
ENCIRCLE_CLI_COMMAND(setup)

}  // namespace
