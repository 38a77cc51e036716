// encircle experiment SPEC.yaml --out DIR: a QoS sweep (docs/network.md, "QoS experiments").
// Every point of the spec (loss x burst x bandwidth x QoS variant x seed x repeat) is a full
// `encircle launch --all` run in DIR/runs/<slug>/, one after the other, with a progress bar;
// after each run DIR/results.csv and DIR/index.html are rewritten, so an interrupted sweep keeps
// what it measured.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <thread>

#include "cli.hpp"
#include "encircle/experiment/results.hpp"
#include "encircle/experiment/run.hpp"
#include "encircle/experiment/spec.hpp"
#include "encircle/runtime/diagnostic.hpp"
#include "encircle/testbed/testbed.hpp"

extern char** environ;

namespace {

namespace ex = encircle::experiment;
namespace fs = std::filesystem;
using SteadyClock = std::chrono::steady_clock;

struct ExperimentArgs {
  std::string spec;
  std::string out;
  int domain = -1;
  double run_timeout_s = -1;
  bool dry_run = false;
  bool check = false;
};

volatile sig_atomic_t g_signal = 0;
void on_signal(int sig) {
  g_signal = sig;
}

std::string hms(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const long t = std::lround(s);
  char b[32];
  if (t >= 3600)
    std::snprintf(b, sizeof b, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  else
    std::snprintf(b, sizeof b, "%ldm%02lds", t / 60, t % 60);
  return b;
}

/// The progress bar: on a terminal one line rewritten in place, else a line per change.
struct Progress {
  std::size_t total = 0;
  bool tty = isatty(STDERR_FILENO) != 0;
  SteadyClock::time_point t0 = SteadyClock::now();
  std::size_t passed = 0;

  void show(std::size_t done, const std::string& what, bool final_line) const {
    constexpr int kWidth = 24;
    const double frac = total ? static_cast<double>(done) / static_cast<double>(total) : 1.0;
    const int filled = static_cast<int>(std::floor(frac * kWidth));
    const double elapsed = std::chrono::duration<double>(SteadyClock::now() - t0).count();
    const double eta =
        done > 0 ? elapsed / static_cast<double>(done) * static_cast<double>(total - done) : NAN;
    char head[96];
    std::snprintf(head, sizeof head, "[%s%s] %zu/%zu %3.0f%%",
                  std::string(static_cast<std::size_t>(filled), '#').c_str(),
                  std::string(static_cast<std::size_t>(kWidth - filled), '-').c_str(), done, total,
                  100.0 * frac);
    std::string line = std::string(head) + "  " + hms(elapsed) + " elapsed, eta " + hms(eta) +
                       ", " + std::to_string(passed) + " passing  " + what;
    if (tty) {
      std::cerr << "\r\033[K" << line << (final_line ? "\n" : "") << std::flush;
    } else {
      std::cerr << line << "\n";
    }
  }
};

/// Runs one plan: the launcher's output to DIR/launcher.log; SIGINT/SIGTERM of this process are
/// forwarded to it (it cleans up its namespaces); past the timeout it gets SIGTERM, then SIGKILL.
int run_plan(const ex::RunPlan& plan, double timeout_s, const Progress& bar, std::size_t done,
             const std::string& what) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  const std::string log = plan.dir + "/launcher.log";
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  std::vector<std::string> args = plan.argv;
  std::vector<char*> argv;
  for (auto& s : args) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) {
    std::cerr << "experiment: cannot start " << argv[0] << ": " << std::strerror(rc) << "\n";
    return 127;
  }
  const auto start = SteadyClock::now();
  auto last_bar = start;
  bool termed = false, killed = false;
  SteadyClock::time_point term_at{};
  for (;;) {
    int status = 0;
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    const auto now = SteadyClock::now();
    const double t = std::chrono::duration<double>(now - start).count();
    if (g_signal && !termed) {
      kill(pid, g_signal);
      termed = true;
      term_at = now;
    }
    if (!termed && t > timeout_s) {
      std::cerr << "\nexperiment: " << plan.dir << ": no end after " << timeout_s
                << " s: SIGTERM\n";
      kill(pid, SIGTERM);
      termed = true;
      term_at = now;
    }
    if (termed && !killed && now - term_at > std::chrono::seconds(60)) {
      kill(pid, SIGKILL);
      killed = true;
    }
    if (bar.tty && now - last_bar > std::chrono::seconds(1)) {
      bar.show(done, what + " (" + hms(t) + ")", false);
      last_bar = now;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
}

/// Replaces `path` by `text` through a temporary file, so an interrupted or failed write (a full
/// disk) leaves the previous complete file, never a truncated one. Throws std::runtime_error naming
/// the file.
void replace_file(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw std::runtime_error("cannot open '" + tmp + "' for writing");
    f << text;
    f.close();
    if (!f) throw std::runtime_error("failed writing '" + tmp + "'");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec)
    throw std::runtime_error("cannot rename '" + tmp + "' to '" + path + "': " + ec.message());
}

void write_outputs(const ex::ExperimentSpec& spec, const std::vector<ex::RunRecord>& runs,
                   const std::string& out) {
  replace_file(out + "/results.csv", ex::results_csv(runs));
  replace_file(out + "/index.html", ex::index_html(spec, runs));
}

int run_experiment(const ExperimentArgs& a) {
  ex::ExperimentSpec spec;
  try {
    spec = ex::load_spec(a.spec);
  } catch (const encircle::runtime::ConfigurationError& e) {
    for (const auto& x : e.diagnostics()) std::cerr << x.str() << "\n";
    std::cerr << a.spec << ": " << e.diagnostics().size() << " error(s)\n";
    return 2;
  }
  if (spec.network == ex::Network::kNetns && !a.dry_run &&
      !encircle::testbed::have_netns_privileges()) {
    std::cerr << "experiment: " << a.spec << " runs on network: netns, which "
              << encircle::testbed::kNeedsRoot << " (or use network: loopback)\n";
    return 2;
  }
  const auto points = ex::expand(spec);
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  const double timeout_s =
      a.run_timeout_s > 0 ? a.run_timeout_s : 3.0 * encircle::to_seconds(spec.duration) + 120.0;
  // Every run planned and its manifest validated before the first starts: a spec that cannot
  // run fails now, not an hour in.
  std::vector<ex::RunPlan> plans;
  try {
    fs::create_directories(a.out);
    for (const auto& p : points) {
      plans.push_back(ex::plan_run(spec, p, a.out, self, a.domain, encircle::cli::log_level()));
      encircle::cli::OverrideArgs o;
      for (std::size_t i = 0; i + 1 < plans.back().argv.size(); ++i) {
        if (plans.back().argv[i] == "--set") o.sets.push_back(plans.back().argv[i + 1]);
      }
      if (!encircle::cli::load_deployment(plans.back().manifest, false, o)) {
        std::cerr << "experiment: run " << p.slug() << " of " << a.spec
                  << ": its manifest is invalid (above)\n";
        return 2;
      }
      if (!plans.back().faults.empty()) {
        std::vector<std::string> hosts;
        for (const auto& h : encircle::runtime::load_manifest(plans.back().manifest).hosts)
          hosts.push_back(h.name);
        encircle::testbed::load_faults(plans.back().faults, hosts);
      }
    }
  } catch (const encircle::runtime::ConfigurationError& e) {
    for (const auto& x : e.diagnostics()) std::cerr << x.str() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "experiment: " << e.what() << "\n";
    return 2;
  }
  std::cout << "experiment " << spec.name << ": " << points.size() << " run(s) of " << spec.manifest
            << ", " << encircle::to_seconds(spec.duration) << " s each, network "
            << (spec.network == ex::Network::kNetns ? "netns" : "loopback") << "; results in "
            << a.out << "/results.csv and index.html\n";
  if (a.dry_run) {
    for (const auto& pl : plans) {
      for (const auto& s : pl.argv) std::cout << s << " ";
      std::cout << "\n";
    }
    return 0;
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  Progress bar;
  bar.total = points.size();
  std::vector<ex::RunRecord> runs;
  int unjudged = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (g_signal) break;
    const std::string what = points[i].slug();
    bar.show(i, what, false);
    const auto t0 = SteadyClock::now();
    const int code = run_plan(plans[i], timeout_s, bar, i, what);
    const double wall = std::chrono::duration<double>(SteadyClock::now() - t0).count();
    if (g_signal) {
      std::cerr << "\nexperiment: interrupted during " << what << " (not recorded)\n";
      break;
    }
    auto rec = ex::collect_run(plans[i].dir, spec, points[i], code, wall);
    if (rec.criteria_pass) ++bar.passed;
    if (rec.criteria.empty()) ++unjudged;
    runs.push_back(std::move(rec));
    try {
      write_outputs(spec, runs, a.out);
    } catch (const std::exception& e) {
      // The sweep stops: runs whose results cannot be kept are not worth the time.
      std::cerr << "\nexperiment: " << e.what() << "; stopped after " << runs.size() << " run(s)\n";
      return 1;
    }
    bar.show(i + 1,
             what + ": " + (runs.back().criteria_pass ? "pass" : "FAIL") +
                 (runs.back().error.empty() ? "" : " (" + runs.back().error + ")"),
             i + 1 == points.size());
  }
  if (runs.empty()) {
    try {
      write_outputs(spec, runs, a.out);
    } catch (const std::exception& e) {
      std::cerr << "experiment: " << e.what() << "\n";
      return 1;
    }
  }
  std::cout << "experiment " << spec.name << ": " << runs.size() << " of " << points.size()
            << " run(s), " << bar.passed << " passing every criterion; " << a.out
            << "/results.csv, " << a.out << "/index.html\n";
  if (g_signal) return 128 + g_signal;
  if (unjudged > 0) {
    std::cerr << "experiment: " << unjudged
              << " run(s) could not be judged (see the error column)\n";
    return 1;
  }
  if (a.check && bar.passed != runs.size()) return 1;
  return 0;
}

void setup(CLI::App& root, int& exit_code) {
  auto a = std::make_shared<ExperimentArgs>();
  auto* cmd = root.add_subcommand(
      "experiment",
      "a QoS sweep: every point of SPEC (loss, bursts, bandwidth, QoS variants, seeds) a full "
      "run; DIR/results.csv and DIR/index.html (docs/network.md)");
  cmd->add_option("spec", a->spec, "experiment spec (YAML)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", a->out, "output folder (runs/, results.csv, index.html)")->required();
  cmd->add_option("--domain", a->domain, "DDS domain of every run instead of the manifest's")
      ->check(CLI::Range(0, 230));
  cmd->add_option("--run-timeout", a->run_timeout_s,
                  "seconds before a run is stopped (default 3 x duration + 120)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--dry-run", a->dry_run,
                "plan and validate every run, print the launch commands, run nothing");
  cmd->add_flag("--check", a->check, "exit 1 unless every run passes every criterion");
  cmd->callback([a, &exit_code] { exit_code = run_experiment(*a); });
}
ENCIRCLE_CLI_COMMAND(setup)

}  // namespace
