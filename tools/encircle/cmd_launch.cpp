// encircle launch MANIFEST --host NAME | --all: runs one host's components in this process, or
// every host of the manifest, each in its own process (for simulation and tests); with --netns each
// host's process runs in a network namespace of its own on a LAN with per-link faults
// (docs/network.md).
#include <signal.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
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
    // Without namespaces only the plan's process faults (`hosts:`) can be played.
    std::vector<std::string> hosts;
    for (const auto& h : d->manifest.hosts) hosts.push_back(h.name);
    try {
      net.plan = !a.faults.empty() ? tb::load_faults(a.faults, hosts)
                                   : tb::load_manifest_faults(a.manifest, hosts);
    } catch (const encircle::runtime::ConfigurationError& e) {
      for (const auto& x : e.diagnostics()) std::cerr << x.str() << "\n";
      return 2;
    }
    if (!net.plan.links.empty())
      encircle::runtime::Logger("launch").warn(
          "{}: link faults (links:) apply only with --netns (docs/network.md)",
          a.faults.empty() ? "the manifest's network: section" : a.faults);
  }
  const bool lockstep = d->manifest.clock.mode == encircle::runtime::ClockMode::kLockstep;
  if (lockstep && !net.plan.processes.empty()) {
    std::cerr << net.plan.file << ":" << net.plan.processes.begin()->second.line
              << ": hosts: killing a host's process needs a wall-clock manifest (clock.mode: "
                 "wall); in lockstep a host leaves through clock.may_leave / clock.leave_at\n";
    if (net.bed) net.bed->teardown();
    return 2;
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto host_args = [&](const std::string& host, double duration_s) {
    std::vector<std::string> args = {self,     "--log-level", a.log_level, "launch", a.manifest,
                                     "--host", host,          "--run-dir", a.run_dir};
    if (net.bed) {
      // ip netns exec execs the host process in place: its pid is the child's, signals reach it.
      auto prefix = net.bed->exec_prefix(host);
      args.insert(args.begin(), prefix.begin(), prefix.end());
      args.push_back("--dds-config");
      args.push_back(net.configs.at(host));
    }
    if (duration_s >= 0) {
      args.push_back("--duration");
      args.push_back(std::to_string(duration_s));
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
    return args;
  };
  auto spawn = [&](std::vector<std::string> args) -> pid_t {
    std::vector<char*> argv;
    for (auto& s : args) argv.push_back(s.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    if (posix_spawnp(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) return -1;
    return pid;
  };
  for (const auto& h : d->manifest.hosts) {
    const pid_t pid = spawn(host_args(h.name, a.duration_s));
    if (pid < 0) {
      std::cerr << "launch: cannot start host " << h.name << "\n";
      for (auto& [p, n] : children) kill(p, SIGTERM);
      for (auto& [p, n] : children) waitpid(p, nullptr, 0);
      if (net.bed) net.bed->teardown();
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
  const std::string master = d->manifest.clock.master;
  std::map<std::string, int> codes;
  std::map<std::string, rusage> usage;  // each host process's CPU, from wait4 (launch.json "cpu")
  std::optional<std::chrono::steady_clock::time_point> grace_until;
  bool terminated = false, killed = false;
  // The plan's process faults (`hosts:`): SIGKILL at kill_at, a new process restart_after later.
  // A host killed by the plan does not end the run; the run ending cancels what is still pending.
  struct Pending {
    std::string host;
    std::chrono::steady_clock::time_point kill_at;
    std::optional<std::chrono::steady_clock::time_point> restart_at;
    pid_t killed_pid = -1;
  };
  std::vector<Pending> pending;
  for (const auto& [host, f] : net.plan.processes) {
    pending.push_back({host, t0 + f.kill_at, std::nullopt, -1});
    encircle::runtime::Logger("launch").info(
        "fault plan: host {} killed at {:.2f} s{}", host, encircle::to_seconds(f.kill_at),
        f.restart_after
            ? fmt::format(", restarted {:.2f} s later", encircle::to_seconds(*f.restart_after))
            : std::string(", not restarted"));
  }
  nlohmann::ordered_json process_events = nlohmann::ordered_json::array();
  std::map<std::string, bool> dead_by_plan;  // the host's last process was killed by the plan
  auto process_event = [&](const std::string& host, const char* what, pid_t pid) {
    const auto now = std::chrono::steady_clock::now();
    nlohmann::ordered_json ev;
    ev["host"] = host;
    ev["event"] = what;
    ev["pid"] = pid;
    ev["t_s"] = std::chrono::duration<double>(now - t0).count();
    ev["unix_time_s"] =
        std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    process_events.push_back(ev);
    dead_by_plan[host] = std::string(what) == "killed";
    encircle::runtime::Logger("launch").info("fault plan: host {} {} (pid {}) at {:.2f} s", host,
                                             what, pid, ev["t_s"].get<double>());
  };
  std::set<pid_t> killed_by_plan;
  std::set<pid_t> restarted_pids;  // processes the plan started again
  bool ended_restarted = false;
  while (!children.empty() || std::any_of(pending.begin(), pending.end(), [&](const Pending& p) {
    return p.restart_at.has_value();
  })) {
    int status = 0;
    rusage ru{};
    const pid_t pid = wait4(-1, &status, WNOHANG, &ru);
    if (pid > 0) {
      const std::string host = children[pid];
      children.erase(pid);
      usage[host] = ru;
      const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      codes[host] = code;
      if (killed_by_plan.count(pid) > 0) continue;  // the plan's own kill: the run goes on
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
    if (grace_until) {
      pending.clear();  // the run is ending: no more kills or restarts
    }
    for (auto it = pending.begin(); it != pending.end();) {
      if (it->killed_pid < 0 && now >= it->kill_at) {
        for (auto& [p, n] : children) {
          if (n != it->host) continue;
          kill(p, SIGKILL);
          killed_by_plan.insert(p);
          it->killed_pid = p;
          process_event(it->host, "killed", p);
          break;
        }
        const auto& f = net.plan.processes.at(it->host);
        if (it->killed_pid < 0) {
          encircle::runtime::Logger("launch").warn("fault plan: host {} already ended: not killed",
                                                   it->host);
          it = pending.erase(it);
          continue;
        }
        if (f.restart_after) it->restart_at = now + *f.restart_after;
      }
      if (it->killed_pid >= 0 && !it->restart_at) {
        it = pending.erase(it);
        continue;
      }
      // Restarted once the killed process is reaped (its DDS participant gone with it).
      if (it->restart_at && now >= *it->restart_at && killed_by_plan.count(it->killed_pid) > 0 &&
          std::none_of(children.begin(), children.end(),
                       [&](const auto& c) { return c.first == it->killed_pid; })) {
        // The whole --duration again: the host's own clock starts with its new process, and a
        // host that ends before the others would look like a second dropout to them. It ends
        // with the run instead: SIGTERM once every host started with the run has ended (below).
        const double left_s = a.duration_s;
        const pid_t p = spawn(host_args(it->host, left_s));
        if (p < 0) {
          std::cerr << "launch: cannot restart host " << it->host << "\n";
          grace_until = now + std::chrono::seconds(5);
        } else {
          children[p] = it->host;
          restarted_pids.insert(p);
          process_event(it->host, "restarted", p);
        }
        it = pending.erase(it);
        continue;
      }
      ++it;
    }
    // Only restarted hosts left (the run's own hosts have ended): they end with the run.
    if (!ended_restarted && !children.empty() && pending.empty() &&
        std::all_of(children.begin(), children.end(),
                    [&](const auto& c) { return restarted_pids.count(c.first) > 0; })) {
      for (auto& [p, n] : children) {
        encircle::runtime::Logger("launch").info(
            "host {} (restarted by the fault plan) ends with the run: SIGTERM", n);
        kill(p, SIGTERM);
      }
      ended_restarted = true;
      grace_until = now + std::chrono::seconds(10);
    }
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
    // A host the plan killed (and did not restart): its SIGKILL is the plan's, not a failure.
    if (dead_by_plan[h] && c == 128 + SIGKILL) continue;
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
  if (!net.plan.processes.empty()) j["process_faults"] = process_events;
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
  cmd->add_option("--faults", a->faults,
                  "with --all: a fault plan (YAML, docs/network.md): hosts killed and restarted "
                  "(hosts:); with --netns also per-link faults (links:)")
      ->check(CLI::ExistingFile)
      ->needs(all);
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
