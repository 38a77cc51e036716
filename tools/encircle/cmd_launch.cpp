// encircle launch MANIFEST --host NAME | --all: runs one host's components in this process, or
// every host of the manifest, each in its own process (for simulation and tests); with --netns each
// host's process runs in a network namespace of its own on a LAN with per-link faults
// (docs/network.md).
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "cli.hpp"
#include "encircle/runtime/container.hpp"
#include "encircle/runtime/log.hpp"
#include "encircle/security/store.hpp"
#include "encircle/testbed/fault_runner.hpp"
#include "encircle/testbed/testbed.hpp"

extern char** environ;

namespace {

struct LaunchArgs {
  std::string manifest;
  std::string host;
  bool all = false;
  double duration_s = -1;
  std::string run_dir = ".";
  std::string log_level = "info";
  int domain = -1;         // override of the manifest's domain (e.g. parallel test runs)
  std::string dds_config;  // --host: override of the manifest's Cyclone config (netns children)
  bool netns = false;
  std::string faults;
  std::string netns_template;
  std::string security;  // a secured deployment's directory (docs/security.md)
  encircle::cli::OverrideArgs overrides;
};

int run_host(const LaunchArgs& a) {
  auto d = encircle::cli::load_deployment(a.manifest, a.all ? false : true, a.overrides);
  if (!d) return 2;
  if (a.domain >= 0) d->manifest.domain = a.domain;
  if (!a.dds_config.empty()) d->manifest.dds_config = a.dds_config;
  if (!d->manifest.host(a.host)) {
    std::cerr << a.manifest << ": no host '" << a.host << "'\n";
    return 2;
  }
  std::filesystem::create_directories(a.run_dir + "/logs");
  encircle::runtime::configure_logging(encircle::runtime::parse_log_level(a.log_level),
                                       a.run_dir + "/logs/" + a.host + ".log");
  if (!a.security.empty()) {
    // This host's credentials checked first (a refusal says why, before any DDS traffic), then the
    // participant is created secured and Cyclone's own refusals land in this host's log too.
    encircle::runtime::Logger log("security");
    int errors = 0;
    for (const auto& f : encircle::security::check(*d, a.security, d->manifest.domain)) {
      if (!f.identity.empty() && f.identity != a.host) continue;
      if (f.error) {
        log.error("{}: {}", a.security, f.text);
        std::cerr << a.security << ": " << f.text << "\n";
        ++errors;
      } else {
        log.warn("{}: {}", a.security, f.text);
      }
    }
    if (errors > 0) return 2;
    encircle::cli::log_cyclone_to_logger();
    try {
      d->manifest.extra_dds_config += encircle::security::participant_config(
          a.security, a.host, a.run_dir + "/logs/" + a.host + ".dds-discovery.log");
    } catch (const std::exception& e) {
      log.error("{}", e.what());
      std::cerr << e.what() << "\n";
      return 2;
    }
    log.info(
        "{}: secured as '{}' (DDS Security: authentication, access control, encryption); peers "
        "refused "
        "and why: {}.dds-discovery.log",
        a.security, a.host, a.host);
  }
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

namespace tb = encircle::testbed;

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The testbed of a --netns run: namespaces, Cyclone configs per host, the fault plan.
struct Netns {
  std::optional<tb::Testbed> bed;
  std::optional<tb::FaultRunner> faults;
  tb::FaultPlan plan;
  std::map<std::string, std::string> configs;  // host -> Cyclone config file
};

/// Sets up the testbed for a --netns run; prints why and returns false when it cannot.
bool setup_netns(const LaunchArgs& a, const encircle::runtime::Deployment& d, Netns& n) {
  encircle::runtime::Logger log("launch");
  if (!tb::have_netns_privileges()) {
    std::cerr << "launch --netns: " << tb::kNeedsRoot << "\n";
    return false;
  }
  std::vector<std::string> hosts;
  for (const auto& h : d.manifest.hosts) hosts.push_back(h.name);
  // --faults FILE, else the manifest's own network: section (docs/network.md).
  try {
    n.plan = !a.faults.empty() ? tb::load_faults(a.faults, hosts)
                               : tb::load_manifest_faults(a.manifest, hosts);
  } catch (const encircle::runtime::ConfigurationError& e) {
    for (const auto& x : e.diagnostics()) std::cerr << x.str() << "\n";
    return false;
  }
  if (!a.faults.empty() && !tb::load_manifest_faults(a.manifest, hosts).empty())
    log.warn("--faults {} replaces the manifest's network: section", a.faults);
  const std::string tmpl_path =
      a.netns_template.empty()
          ? (std::filesystem::path(encircle::dds::default_cyclone_config()).parent_path() /
             "cyclonedds-wifi.xml")
                .string()
          : a.netns_template;
  try {
    const std::string tmpl = read_text(tmpl_path);
    for (const auto& ns : tb::sweep_stale())
      log.warn("removed the stale network namespace {} (its launcher is gone)", ns);
    n.bed.emplace(hosts);
    std::filesystem::create_directories(a.run_dir + "/netns");
    for (const auto& l : n.bed->hosts()) {
      const std::string file =
          std::filesystem::absolute(a.run_dir + "/netns/" + l.host + ".xml").string();
      std::ofstream(file) << tb::netns_cyclone_config(tmpl, l, n.bed->hosts());
      n.configs[l.host] = file;
      log.info("netns: host {} in {} at {} ({})", l.host, l.ns, l.address, l.ifname);
    }
  } catch (const std::exception& e) {
    std::cerr << "launch --netns: " << e.what() << "\n";
    n.bed.reset();
    return false;
  }
  return true;
}

/// launch.json's "network" section: the testbed's hosts and what nftables counted on each link.
nlohmann::ordered_json network_json(const LaunchArgs& a, Netns& n) {
  nlohmann::ordered_json j;
  j["faults"] = a.faults;
  // Where the faults came from: "file" (--faults), "manifest" (its network: section) or "none".
  j["faults_source"] = !a.faults.empty() ? "file" : (n.plan.empty() ? "none" : "manifest");
  j["fault_changes"] = n.faults ? n.faults->changes() : 0;
  j["events"] = nlohmann::ordered_json::array();
  if (n.faults) {
    for (const auto& e : n.faults->events()) {
      nlohmann::ordered_json ev;
      ev["host"] = e.host;
      ev["state"] = tb::describe(e.state);
      ev["cut"] = e.state.cut;
      ev["loss_permille"] = e.state.loss_permille;
      ev["t_s"] = e.t_s;
      ev["unix_time_s"] = e.unix_time_s;
      j["events"].push_back(ev);
    }
  }
  j["hosts"] = nlohmann::ordered_json::object();
  for (const auto& l : n.bed->hosts()) {
    nlohmann::ordered_json h;
    h["namespace"] = l.ns;
    h["address"] = l.address;
    try {
      const auto c = n.bed->counters(l.host);
      h["tx_packets"] = c.tx;
      h["rx_packets"] = c.rx;
      h["tx_bytes"] = c.tx_bytes;
      h["rx_bytes"] = c.rx_bytes;
      h["dropped_loss"] = c.tx_loss + c.rx_loss;
      h["dropped_cut"] = c.tx_cut + c.rx_cut;
      h["dropped_rate"] = c.tx_rate + c.rx_rate;
    } catch (const std::exception& e) {
      h["counters_error"] = e.what();
    }
    j["hosts"][l.host] = h;
  }
  return j;
}

int run_all(const LaunchArgs& a) {
  auto d = encircle::cli::load_deployment(a.manifest, true, a.overrides);
  if (!d) return 2;
  if (a.domain >= 0) d->manifest.domain = a.domain;
  if (!a.security.empty() &&
      encircle::cli::report_security(*d, a.security, d->manifest.domain) > 0) {
    std::cerr << "launch: " << a.security << " does not secure every host of " << a.manifest
              << " (encircle security init)\n";
    return 2;
  }
  std::filesystem::create_directories(a.run_dir);
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  std::map<pid_t, std::string> children;
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  // Installed before the testbed exists: a SIGINT/SIGTERM while it is being made ends the run
  // through the normal path below, which removes it.
  Netns net;
  if (a.netns && !setup_netns(a, *d, net)) return 2;
  if (!a.netns) {
    std::vector<std::string> hosts;
    for (const auto& h : d->manifest.hosts) hosts.push_back(h.name);
    if (!tb::load_manifest_faults(a.manifest, hosts).empty())
      encircle::runtime::Logger("launch").warn(
          "the manifest's network: section applies only with --netns (docs/network.md)");
  }
  const auto t0 = std::chrono::steady_clock::now();
  for (const auto& h : d->manifest.hosts) {
    std::vector<std::string> args = {self,     "--log-level", a.log_level, "launch", a.manifest,
                                     "--host", h.name,        "--run-dir", a.run_dir};
    if (net.bed) {
      // ip netns exec execs the host process in place: its pid is the child's, signals reach it.
      auto prefix = net.bed->exec_prefix(h.name);
      args.insert(args.begin(), prefix.begin(), prefix.end());
      args.push_back("--dds-config");
      args.push_back(net.configs.at(h.name));
    }
    if (a.duration_s >= 0) {
      args.push_back("--duration");
      args.push_back(std::to_string(a.duration_s));
    }
    if (a.domain >= 0) {
      args.push_back("--domain");
      args.push_back(std::to_string(a.domain));
    }
    if (!a.security.empty()) {
      args.push_back("--security");
      args.push_back(a.security);
    }
    for (const auto& o : a.overrides.argv()) args.push_back(o);
    std::vector<char*> argv;
    for (auto& s : args) argv.push_back(s.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    if (posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) {
      std::cerr << "launch: cannot start host " << h.name << "\n";
      for (auto& [p, n] : children) kill(p, SIGTERM);
      for (auto& [p, n] : children) waitpid(p, nullptr, 0);
      return 2;
    }
    children[pid] = h.name;
  }
  if (net.bed) {
    try {
      net.faults.emplace(*net.bed, net.plan, [](const std::string& line) {
        encircle::runtime::Logger("launch").info("netns fault: {}", line);
      });
    } catch (const std::exception& e) {
      std::cerr << "launch --netns: faults: " << e.what() << "\n";
      g_forward = SIGTERM;
    }
  }
  const bool lockstep = d->manifest.clock.mode == encircle::runtime::ClockMode::kLockstep;
  const std::string master = d->manifest.clock.master;
  std::map<std::string, int> codes;
  std::map<std::string, rusage> usage;  // each host process's CPU, from wait4 (launch.json "cpu")
  std::optional<std::chrono::steady_clock::time_point> grace_until;
  bool terminated = false, killed = false;
  while (!children.empty()) {
    int status = 0;
    rusage ru{};
    const pid_t pid = wait4(-1, &status, WNOHANG, &ru);
    if (pid > 0) {
      const std::string host = children[pid];
      children.erase(pid);
      usage[host] = ru;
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
  if (net.faults) {
    net.faults->stop();
    for (const auto& e : net.faults->errors())
      std::cerr << "launch --netns: a fault change failed: " << e << "\n";
  }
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
  // CPU time of each host's process (its threads; children it waited for), and its peak resident
  // set: what a robot's or the base station's computer spends on its components (issue 16).
  j["cpu"] = nlohmann::ordered_json::object();
  for (const auto& [h, ru] : usage) {
    const auto seconds = [](const timeval& t) {
      return double(t.tv_sec) + double(t.tv_usec) * 1e-6;
    };
    nlohmann::ordered_json c;
    c["user_s"] = seconds(ru.ru_utime);
    c["system_s"] = seconds(ru.ru_stime);
    c["max_rss_kb"] = ru.ru_maxrss;
    j["cpu"][h] = c;
  }
  if (net.bed) j["network"] = network_json(a, net);
  std::ofstream(a.run_dir + "/launch.json") << j.dump(2) << "\n";
  net.faults.reset();
  if (net.bed) net.bed->teardown();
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
  auto* netns = cmd->add_flag("--netns", a->netns,
                              "with --all: every host in a network namespace of its own on a LAN "
                              "(needs root; docs/network.md)");
  netns->needs(all);
  cmd->add_option("--faults", a->faults, "with --netns: per-link faults (YAML, docs/network.md)")
      ->check(CLI::ExistingFile)
      ->needs(netns);
  cmd->add_option("--netns-config", a->netns_template,
                  "with --netns: the Cyclone config each host's is derived from (default: "
                  "qos/cyclonedds-wifi.xml)")
      ->check(CLI::ExistingFile)
      ->needs(netns);
  cmd->add_option("--dds-config", a->dds_config,
                  "with --host: this Cyclone config instead of the manifest's")
      ->check(CLI::ExistingFile)
      ->excludes(all);
  cmd->add_option(
         "--security", a->security,
         "start every participant secured with this directory's credentials (encircle security "
         "init; docs/security.md)")
      ->check(CLI::ExistingDirectory);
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
