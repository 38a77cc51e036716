// The multi-host testbed (tools/testbed, docs/network.md) on real packets: namespaces on an
// isolated LAN, nftables loss / link cut / bandwidth cap counted by nftables and by the
// receiver, the stale sweep, and the two-robot orbit across namespaces through
// `encircle launch --all --netns`. Needs root (CAP_NET_ADMIN): skipped with a message otherwise.
// Everything a test makes is removed also when it fails (Testbed is RAII; every test ends by
// checking that `ip netns list` holds none of its namespaces).
#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <linux/capability.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "encircle/metrics/criteria.hpp"
#include "encircle/metrics/files.hpp"
#include "encircle/metrics/summary.hpp"
#include "encircle/test/domain.hpp"
#include "encircle/testbed/fault_runner.hpp"
#include "encircle/testbed/testbed.hpp"

extern char** environ;

namespace fs = std::filesystem;
using namespace encircle;
using namespace encircle::testbed;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

#define SKIP_UNLESS_ROOT()                                                                         \
  do {                                                                                             \
    if (!have_netns_privileges())                                                                  \
      GTEST_SKIP() << "needs root (CAP_NET_ADMIN and CAP_SYS_ADMIN) to create network namespaces"; \
  } while (0)

const std::string kDeploy = std::string(ENCIRCLE_SOURCE_DIR) + "/deployment/";

/// This process's scratch folder: run directories and written files of other processes (another
/// checkout's ctest running the same test names in the shared temp folder) cannot collide.
fs::path scratch() {
  static const fs::path dir = [] {
    const fs::path d =
        fs::path(::testing::TempDir()) / ("encircle-netns-" + std::to_string(getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

std::vector<std::string> namespaces_with_prefix(const std::string& prefix) {
  std::vector<std::string> out;
  for (const auto& ns : list_namespaces()) {
    if (ns == prefix || ns.rfind(prefix + "-", 0) == 0) out.push_back(ns);
  }
  return out;
}

/// A UDP socket of `ns`'s network stack (created on a thread that entered the namespace; the
/// socket stays in it), bound to `port` on every address of the namespace.
int udp_socket_in(const std::string& ns, int port) {
  int sock = -1;
  std::string error;
  std::thread t([&] {
    const int fd = open(("/run/netns/" + ns).c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0 || setns(fd, CLONE_NEWNET) != 0) {
      error = "cannot enter " + ns + ": " + std::strerror(errno);
      if (fd >= 0) close(fd);
      return;
    }
    close(fd);
    sock = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    const int big = 8 << 20;
    setsockopt(sock, SOL_SOCKET, SO_RCVBUFFORCE, &big, sizeof big);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    if (bind(sock, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0)
      error = std::string("bind: ") + std::strerror(errno);
  });
  t.join();
  if (!error.empty()) throw std::runtime_error(error);
  return sock;
}

struct Fd {
  int fd = -1;
  explicit Fd(int f) : fd(f) {}
  Fd(Fd&& o) noexcept : fd(o.fd) { o.fd = -1; }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() {
    if (fd >= 0) close(fd);
  }
};

sockaddr_in addr(const std::string& ip, int port) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  inet_pton(AF_INET, ip.c_str(), &a.sin_addr);
  return a;
}

bool send_to(int sock, const std::string& ip, int port, const void* data, std::size_t n) {
  const auto a = addr(ip, port);
  if (sendto(sock, data, n, 0, reinterpret_cast<const sockaddr*>(&a), sizeof a) ==
      static_cast<ssize_t>(n))
    return true;
  ADD_FAILURE() << "sendto " << ip << ":" << port << ": " << std::strerror(errno);
  return false;
}

/// Receives datagrams until none has arrived for `quiet` (bounded by `limit` overall).
std::vector<std::string> drain(int sock, std::chrono::milliseconds quiet = 300ms,
                               std::chrono::seconds limit = 20s) {
  std::vector<std::string> out;
  const auto end = Clock::now() + limit;
  timeval tv{0, static_cast<suseconds_t>(quiet.count() * 1000)};
  setsockopt(sock, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  char buf[2048];
  while (Clock::now() < end) {
    const ssize_t k = recv(sock, buf, sizeof buf, 0);
    if (k < 0) break;
    out.emplace_back(buf, static_cast<std::size_t>(k));
  }
  return out;
}

class NetnsTest : public ::testing::Test {
 protected:
  void TearDown() override {
    // Whatever the test did, nothing of this process may remain.
    const std::string mine = "enc-" + std::to_string(getpid());
    EXPECT_TRUE(namespaces_with_prefix(mine).empty()) << "namespaces left behind";
  }
};

}  // namespace

// Each host is a namespace with eth0 on the 198.18.0.0/24 LAN and nothing else: no default
// route, no address or interface added to the machine's own namespace, hosts reach each other.
TEST_F(NetnsTest, HostsAreNamespacesOnAnIsolatedLan) {
  SKIP_UNLESS_ROOT();
  const std::string root_links_before = run_checked({"ip", "-o", "link", "show"});
  std::vector<std::string> made;
  {
    Testbed bed({"a", "b", "c"});
    made = bed.namespaces();
    ASSERT_EQ(made.size(), 4u);
    for (const auto& ns : made) EXPECT_EQ(namespaces_with_prefix(ns).empty(), false) << ns;
    EXPECT_EQ(bed.host("a").address, "198.18.0.10");
    EXPECT_EQ(bed.host("c").address, "198.18.0.12");
    for (const auto& h : bed.hosts()) {
      EXPECT_EQ(run_checked({"ip", "-n", h.ns, "route", "show", "default"}), "")
          << h.host << " has a default route";
      const auto routes = run_checked({"ip", "-n", h.ns, "-4", "route", "show"});
      EXPECT_NE(routes.find("198.18.0.0/24 dev eth0"), std::string::npos) << routes;
      EXPECT_EQ(std::count(routes.begin(), routes.end(), '\n'), 1)
          << "only the LAN's route: " << routes;
      EXPECT_NE(run_checked({"ip", "-n", h.ns, "-o", "-4", "addr", "show", "dev", "eth0"})
                    .find(h.address + "/24"),
                std::string::npos);
      EXPECT_EQ(run_checked({"ip", "netns", "exec", h.ns, "sysctl", "-n", "net.ipv4.ip_forward"}),
                "0\n");
    }
    // The bridge's namespace has no address at all: it forwards frames, routes nothing.
    EXPECT_EQ(
        run_checked({"ip", "-n", bed.lan_namespace(), "-o", "-4", "addr", "show", "dev", "br0"}),
        "");
    // Nothing in the machine's own namespace: same links, no 198.18 address.
    EXPECT_EQ(run_checked({"ip", "-o", "link", "show"}), root_links_before);
    EXPECT_EQ(run_checked({"ip", "-o", "addr", "show"}).find("198.18."), std::string::npos);
    // Off the LAN there is no route: connect() (which sends nothing) fails with ENETUNREACH.
    Fd a{udp_socket_in(bed.host("a").ns, 0)};
    const auto off = addr("203.0.113.1", 9);
    EXPECT_NE(connect(a.fd, reinterpret_cast<const sockaddr*>(&off), sizeof off), 0);
    EXPECT_EQ(errno, ENETUNREACH);
    // On it, datagrams go from every host to every other.
    std::vector<Fd> socks;
    for (const auto& h : bed.hosts()) socks.push_back(Fd{udp_socket_in(h.ns, 20000)});
    for (std::size_t i = 0; i < 3; ++i) {
      for (std::size_t j = 0; j < 3; ++j) {
        if (i == j) continue;
        const std::string msg = bed.hosts()[i].host + ">" + bed.hosts()[j].host;
        ASSERT_TRUE(send_to(socks[i].fd, bed.hosts()[j].address, 20000, msg.data(), msg.size()));
      }
    }
    for (std::size_t j = 0; j < 3; ++j) {
      auto got = drain(socks[j].fd);
      std::sort(got.begin(), got.end());
      ASSERT_EQ(got.size(), 2u) << bed.hosts()[j].host;
    }
  }
  for (const auto& ns : made)
    EXPECT_TRUE(namespaces_with_prefix(ns).empty()) << ns << " left behind";
}

// nftables' random loss really drops packets: the receiver misses exactly what the drop counter
// counted, and the fraction is binomially plausible.
TEST_F(NetnsTest, RandomLossIsDroppedByNftables) {
  SKIP_UNLESS_ROOT();
  Testbed bed({"a", "b"});
  Fd tx{udp_socket_in(bed.host("a").ns, 0)};
  Fd rx{udp_socket_in(bed.host("b").ns, 20001)};
  // One datagram on the clean link first (ARP resolved), then 30 % loss on a's egress.
  ASSERT_TRUE(send_to(tx.fd, bed.host("b").address, 20001, "w", 1));
  ASSERT_EQ(drain(rx.fd).size(), 1u);
  const auto a0 = bed.counters("a");
  const auto b0 = bed.counters("b");
  EXPECT_EQ(a0.tx, 1u);
  EXPECT_EQ(b0.rx, 1u);
  LinkFaults f;
  f.loss = 0.3;
  f.direction = Direction::kEgress;
  bed.apply("a", f, state_at(f, 0s));
  constexpr std::uint64_t kSent = 2000;
  for (std::uint64_t i = 0; i < kSent; ++i) {
    const std::string msg = std::to_string(i);
    ASSERT_TRUE(send_to(tx.fd, bed.host("b").address, 20001, msg.data(), msg.size()));
  }
  const auto got = drain(rx.fd);
  const auto ca = bed.counters("a");
  const auto cb = bed.counters("b");
  EXPECT_EQ(ca.tx - a0.tx, kSent);
  EXPECT_EQ(ca.tx_loss + got.size(), kSent);  // what the receiver missed is what nft dropped
  EXPECT_EQ(cb.rx - b0.rx, got.size());
  EXPECT_EQ(cb.rx_loss, 0u);  // egress only
  // 30 % of 2000: mean 600, sd 20.5; ±5 sd.
  EXPECT_GT(ca.tx_loss, 497u);
  EXPECT_LT(ca.tx_loss, 703u);
}

// A cut drops everything in both directions for its duration, and the link comes back.
TEST_F(NetnsTest, LinkCutAndRestore) {
  SKIP_UNLESS_ROOT();
  Testbed bed({"a", "b"});
  FaultPlan plan;
  LinkFaults f;
  f.cuts = {{500ms, 1s}};
  plan.links["b"] = f;
  Fd tx{udp_socket_in(bed.host("a").ns, 0)};
  Fd rx{udp_socket_in(bed.host("b").ns, 20002)};
  ASSERT_TRUE(send_to(tx.fd, bed.host("b").address, 20002, "w", 1));
  ASSERT_EQ(drain(rx.fd).size(), 1u);
  std::vector<std::string> log;
  FaultRunner runner(bed, plan, [&](const std::string& l) { log.push_back(l); });
  const auto t0 = runner.started();
  std::vector<double> sent_at;
  // One datagram every 10 ms for 2.5 s, each carrying its index.
  while (Clock::now() - t0 < 2500ms) {
    const std::string msg = std::to_string(sent_at.size());
    sent_at.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    ASSERT_TRUE(send_to(tx.fd, bed.host("b").address, 20002, msg.data(), msg.size()));
    std::this_thread::sleep_for(10ms);
  }
  const auto got = drain(rx.fd);
  runner.stop();
  EXPECT_TRUE(runner.errors().empty());
  EXPECT_EQ(runner.changes(), 2);  // cut, restored
  std::vector<bool> received(sent_at.size(), false);
  for (const auto& g : got) received.at(std::stoul(g)) = true;
  int before = 0, during = 0, after = 0, lost_before = 0, got_during = 0, lost_after = 0;
  for (std::size_t i = 0; i < sent_at.size(); ++i) {
    const double t = sent_at[i];
    // Margins for the time nft takes to switch on a loaded machine (up to 0.4 s).
    if (t < 0.45) ++before, lost_before += !received[i];
    if (t > 0.9 && t < 1.48) ++during, got_during += received[i];
    if (t > 1.9) ++after, lost_after += !received[i];
  }
  EXPECT_GT(before, 0);
  EXPECT_GT(during, 0);
  EXPECT_GT(after, 0);
  EXPECT_EQ(lost_before, 0);
  EXPECT_EQ(got_during, 0);
  EXPECT_EQ(lost_after, 0);
  const auto c = bed.counters("b");
  EXPECT_EQ(c.rx_cut + got.size(), sent_at.size());
  EXPECT_EQ(c.rx, sent_at.size() + 1);
  ASSERT_EQ(log.size(), 3u);
  EXPECT_NE(log[1].find("b: cut"), std::string::npos) << log[1];
}

// The bandwidth cap lets through what its rate and burst allow and drops the rest. nftables'
// byte limit starts with (and holds at most) one second of its rate plus the burst.
TEST_F(NetnsTest, BandwidthCapLimitsThroughput) {
  SKIP_UNLESS_ROOT();
  Testbed bed({"a", "b"});
  LinkFaults f;
  f.bandwidth_mbit = 1.0;  // 125 000 B/s
  f.bandwidth_burst_kbytes = 10;
  bed.apply("a", f, state_at(f, 0s));
  Fd tx{udp_socket_in(bed.host("a").ns, 0)};
  Fd rx{udp_socket_in(bed.host("b").ns, 20003)};
  const std::string payload(1000, 'x');
  ASSERT_TRUE(send_to(tx.fd, bed.host("b").address, 20003, "w", 1));
  ASSERT_EQ(drain(rx.fd).size(), 1u);
  const auto c0 = bed.counters("a");
  const auto t0 = Clock::now();
  // ~1 MB/s offered (8 times the cap): ten 1000-byte datagrams per 10 ms, for 2 s.
  while (Clock::now() - t0 < 2s) {
    for (int i = 0; i < 10; ++i)
      ASSERT_TRUE(send_to(tx.fd, bed.host("b").address, 20003, payload.data(), payload.size()));
    std::this_thread::sleep_for(10ms);
  }
  const double T = std::chrono::duration<double>(Clock::now() - t0).count();
  const auto got = drain(rx.fd);
  const auto c = bed.counters("a");
  const double ip_bytes = static_cast<double>(got.size()) * (1000 + 28);
  const double allowed = 125000.0 * (T + 1.0) + 10000.0;
  EXPECT_GT(c.tx_rate, 0u);
  EXPECT_EQ(c.tx_rate + got.size(), c.tx - c0.tx);
  EXPECT_LT(ip_bytes, 1.1 * allowed) << "received " << ip_bytes << " B in " << T << " s";
  EXPECT_GT(ip_bytes, 0.7 * allowed) << "received " << ip_bytes << " B in " << T << " s";
}

// What a killed run left (enc-<pid>-... of a pid that no longer exists) is swept; namespaces of
// live processes are not.
TEST_F(NetnsTest, StaleNamespacesAreSwept) {
  SKIP_UNLESS_ROOT();
  const pid_t dead = fork();
  if (dead == 0) _exit(0);
  waitpid(dead, nullptr, 0);
  const std::string stale = "enc-" + std::to_string(dead) + "-0-r1";
  run_checked({"ip", "netns", "add", stale});
  Testbed live({"a"});  // this process's: must survive the sweep
  const auto removed = sweep_stale();
  const bool swept = std::find(removed.begin(), removed.end(), stale) != removed.end();
  if (!swept) run_command({"ip", "netns", "del", stale});
  EXPECT_TRUE(swept);
  EXPECT_TRUE(namespaces_with_prefix(stale).empty());
  EXPECT_FALSE(namespaces_with_prefix(live.lan_namespace()).empty());
}

namespace {

struct Launch {
  int exit_code = -1;
  std::string dir;
  std::string stderr_text;
  pid_t pid = 0;
};

/// Runs `encircle launch MANIFEST --all --netns ...` (bounded: SIGKILL after `limit`).
Launch launch_netns(const std::string& manifest, const std::string& tag,
                    const std::vector<std::string>& extra, std::chrono::seconds limit = 600s,
                    bool drop_net_admin = false, bool netns = true) {
  Launch r;
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  r.dir = (scratch() / (std::string(info->name()) + "_" + tag)).string();
  fs::remove_all(r.dir);
  fs::create_directories(r.dir);
  std::vector<std::string> args = {
      ENCIRCLE_EXE, "--log-level", "warn", "launch",   manifest,
      "--all",      "--run-dir",   r.dir,  "--domain", std::to_string(test::unique_domain())};
  if (netns) args.push_back("--netns");
  args.insert(args.end(), extra.begin(), extra.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string err_file = r.dir + "/launcher.stderr";
  r.pid = fork();
  if (r.pid == 0) {
    const int fd = open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 2);
    if (drop_net_admin) {
      // Root without CAP_NET_ADMIN (dropped from the bounding set, so exec does not regain it).
      prctl(PR_CAPBSET_DROP, CAP_NET_ADMIN, 0, 0, 0);
    }
    execve(ENCIRCLE_EXE, argv.data(), environ);
    _exit(127);
  }
  int st = 0;
  const auto end = Clock::now() + limit;
  while (waitpid(r.pid, &st, WNOHANG) == 0) {
    if (Clock::now() > end) {
      ADD_FAILURE() << "launch did not end within " << limit.count() << " s: SIGKILL";
      kill(r.pid, SIGKILL);
      waitpid(r.pid, &st, 0);
      sweep_stale();
      break;
    }
    std::this_thread::sleep_for(50ms);
  }
  r.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  std::ifstream in(err_file);
  std::stringstream ss;
  ss << in.rdbuf();
  r.stderr_text = ss.str();
  return r;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// summary.json without the one machine-dependent figure.
std::string stable_summary(const std::string& dir) {
  auto j = nlohmann::json::parse(read_text(dir + "/summary.json"));
  j.erase("realtime_factor");
  return j.dump(1);
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

std::string write_file(const std::string& name, const std::string& text) {
  const auto p = (scratch() / name).string();
  std::ofstream(p) << text;
  return p;
}

}  // namespace

// The paper's two-robot run (seed 000 §IV), each host in its own namespace, DDS on the WiFi
// config adapted to eth0 (SPDP multicast on the LAN, unicast peers): the criteria pass, every
// host ends cleanly, and nothing is left behind.
TEST_F(NetnsTest, TwoRobotOrbitAcrossNamespacesMeetsTheCriteria) {
  SKIP_UNLESS_ROOT();
  const auto r = launch_netns(kDeploy + "sim-two-robots.yaml", "clean", {});
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const auto s = metrics::read_summary_json(r.dir + "/summary.json");
  for (const auto& c : metrics::evaluate_success(s, metrics::SuccessCriteria{}))
    EXPECT_TRUE(c.pass) << c.name << ": " << c.measured_text << " (" << c.rule << ")";
  const auto j = read_json(r.dir + "/launch.json");
  for (const char* h : {"sim", "base", "r1", "r2"}) {
    EXPECT_EQ(j["hosts"][h], 0) << h;
    const auto& n = j["network"]["hosts"][h];
    EXPECT_GT(n["tx_packets"].get<std::uint64_t>(), 100u) << h;
    EXPECT_GT(n["rx_packets"].get<std::uint64_t>(), 100u) << h;
    EXPECT_EQ(n["dropped_loss"].get<std::uint64_t>(), 0u) << h;
  }
  // The host config each process ran with: the WiFi file pointed at eth0 and the LAN's peers.
  std::ifstream in(r.dir + "/netns/r1.xml");
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_NE(ss.str().find("<NetworkInterface name=\"eth0\""), std::string::npos);
  EXPECT_NE(ss.str().find("<Peer address=\"198.18.0.11\" />"), std::string::npos);
  EXPECT_NE(ss.str().find("<AllowMulticast>spdp</AllowMulticast>"), std::string::npos);
  EXPECT_TRUE(namespaces_with_prefix("enc-" + std::to_string(r.pid)).empty());
  // The same deterministic run as on loopback (tests/integration's baseline): the testbed
  // changes where the packets go, not what the components compute.
  const auto lo = launch_netns(kDeploy + "sim-two-robots.yaml", "loopback", {}, 600s, false, false);
  ASSERT_EQ(lo.exit_code, 0) << lo.stderr_text;
  EXPECT_EQ(stable_summary(r.dir), stable_summary(lo.dir));
}

// With random loss on every link nftables drops real packets, and the lockstep run (reliable,
// keep-all, count-gated ticks) loses nothing the protocol promised: its metrics are byte for byte
// those of the same run on loopback. Short: at 10 % loss every tick waits for repairs
// (docs/network.md, "Lockstep over lossy links").
TEST_F(NetnsTest, LossyLinksDropPacketsAndTheRunEndsCleanly) {
  SKIP_UNLESS_ROOT();
  const auto faults = write_file("loss10.yaml", "links:\n  \"*\": {loss_percent: 10}\n");
  const auto r = launch_netns(kDeploy + "sim-two-robots.yaml", "loss",
                              {"--faults", faults, "--duration", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const auto j = read_json(r.dir + "/launch.json");
  for (const char* h : {"sim", "base", "r1", "r2"}) {
    EXPECT_EQ(j["hosts"][h], 0) << h;
    const auto& n = j["network"]["hosts"][h];
    const double tx = n["tx_packets"].get<double>(), rx = n["rx_packets"].get<double>();
    const double dropped = n["dropped_loss"].get<double>();
    // 10 % of what was offered in each direction (±50 % relative, the samples are small).
    EXPECT_GT(dropped, 0.05 * (tx + rx)) << h;
    EXPECT_LT(dropped, 0.15 * (tx + rx)) << h;
  }
  const auto s = metrics::read_summary_json(r.dir + "/summary.json");
  EXPECT_GT(s.duration_s, 1.5);
  EXPECT_LT(s.duration_s, 2.5);
  EXPECT_TRUE(namespaces_with_prefix("enc-" + std::to_string(r.pid)).empty());
  const auto lo = launch_netns(kDeploy + "sim-two-robots.yaml", "loopback", {"--duration", "2"},
                               300s, false, false);
  ASSERT_EQ(lo.exit_code, 0) << lo.stderr_text;
  EXPECT_EQ(stable_summary(r.dir), stable_summary(lo.dir));
  EXPECT_EQ(read_text(r.dir + "/metrics.csv"), read_text(lo.dir + "/metrics.csv"));
  EXPECT_FALSE(read_text(lo.dir + "/metrics.csv").empty());
}

// A faults file with a problem is refused before anything is made, with file:line.
TEST_F(NetnsTest, BadFaultsFileIsRefusedWithFileAndLine) {
  SKIP_UNLESS_ROOT();
  const auto faults = write_file("bad_faults.yaml", "links:\n  r3: {loss_percent: 10}\n");
  const auto r = launch_netns(kDeploy + "sim-two-robots.yaml", "bad", {"--faults", faults}, 60s);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.stderr_text.find("bad_faults.yaml:2: links: 'r3' is not a host of the manifest"),
            std::string::npos)
      << r.stderr_text;
  EXPECT_TRUE(namespaces_with_prefix("enc-" + std::to_string(r.pid)).empty());
}

// Without CAP_NET_ADMIN the launcher says it needs root and makes nothing.
TEST_F(NetnsTest, WithoutNetAdminTheLauncherSaysItNeedsRoot) {
  SKIP_UNLESS_ROOT();
  const auto r = launch_netns(kDeploy + "sim-two-robots.yaml", "noroot", {}, 60s, true);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.stderr_text.find("launch --netns: needs root (CAP_NET_ADMIN"), std::string::npos)
      << r.stderr_text;
  EXPECT_TRUE(namespaces_with_prefix("enc-" + std::to_string(r.pid)).empty());
}

// SIGTERM to the launcher mid-run: every host stops cleanly and every namespace is removed.
TEST_F(NetnsTest, SigtermRemovesEveryNamespace) {
  SKIP_UNLESS_ROOT();
  std::ifstream in(kDeploy + "sim-two-robots.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const auto pos = text.find("rate: 0 ");
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, 8, "rate: 1 ");  // real time: the run is still going when the signal comes
  const auto manifest = write_file("sim-two-robots-rt.yaml", text);
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string dir = (scratch() / (std::string(info->name()) + "_run")).string();
  fs::remove_all(dir);
  std::vector<std::string> args = {ENCIRCLE_EXE,
                                   "--log-level",
                                   "warn",
                                   "launch",
                                   manifest,
                                   "--all",
                                   "--netns",
                                   "--run-dir",
                                   dir,
                                   "--domain",
                                   std::to_string(test::unique_domain())};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, ENCIRCLE_EXE, nullptr, nullptr, argv.data(), environ), 0);
  const std::string prefix = "enc-" + std::to_string(pid);
  // Wait (bounded) until the hosts are up: every namespace made and the clock has ticked a while
  // (metrics' log exists).
  const auto end = Clock::now() + 60s;
  while (Clock::now() < end &&
         (namespaces_with_prefix(prefix).size() < 5 || !fs::exists(dir + "/logs/base.log")))
    std::this_thread::sleep_for(50ms);
  std::this_thread::sleep_for(2s);
  const auto during = namespaces_with_prefix(prefix).size();
  kill(pid, SIGTERM);
  int st = 0;
  const auto kill_end = Clock::now() + 60s;
  while (waitpid(pid, &st, WNOHANG) == 0) {
    if (Clock::now() > kill_end) {
      ADD_FAILURE() << "launcher did not end within 60 s of SIGTERM";
      kill(pid, SIGKILL);
      waitpid(pid, &st, 0);
      sweep_stale();
      break;
    }
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_EQ(during, 5u);
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 0);
  EXPECT_TRUE(namespaces_with_prefix(prefix).empty());
  const auto j = read_json(dir + "/launch.json");
  for (const char* h : {"sim", "base", "r1", "r2"}) EXPECT_EQ(j["hosts"][h], 0) << h;
}

namespace {

/// sim-two-robots.yaml on the wall clock (the declared QoS on the wire, components run when their
/// inputs arrive), as a file of its own.
std::string wall_clock_two_robots() {
  std::string text = read_text(kDeploy + "sim-two-robots.yaml");
  const auto a = text.find("clock:\n"), b = text.find("hosts:\n");
  EXPECT_TRUE(a != std::string::npos && b != std::string::npos && a < b);
  text.replace(a, b - a, "clock:\n  mode: wall\n");
  return write_file("sim-two-robots-wall.yaml", text);
}

/// The wall-clock two-robot manifest with metrics moved from the base host to sim, so that it
/// outlives a killed base station; written as `name`.
std::string wall_clock_two_robots_metrics_on_sim(const std::string& name) {
  std::string text = read_text(wall_clock_two_robots());
  const auto m0 = text.find("      - type: metrics\n");
  const auto m1 = text.find("  r1:\n");
  EXPECT_TRUE(m0 != std::string::npos && m1 != std::string::npos && m0 < m1);
  const std::string metrics_block = text.substr(m0, m1 - m0);
  text.erase(m0, m1 - m0);
  const auto base = text.find("  base:\n");
  EXPECT_NE(base, std::string::npos);
  text.insert(base, metrics_block);
  return write_file(name, text);
}

struct Track {
  std::vector<double> t, x, y;
};

/// A robot's ground-truth track from metrics.csv (wall-clock runs: t is Unix time).
Track track_of(const std::string& csv, const std::string& robot) {
  std::istringstream in(read_text(csv));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> cols;
  {
    std::istringstream h(line);
    std::string c;
    while (std::getline(h, c, ',')) cols.push_back(c);
  }
  auto col = [&](const std::string& name) {
    const auto it = std::find(cols.begin(), cols.end(), name);
    EXPECT_NE(it, cols.end()) << name;
    return static_cast<std::size_t>(it - cols.begin());
  };
  const std::size_t it = col("time_s"), ix = col("x_m_" + robot), iy = col("y_m_" + robot);
  Track tr;
  while (std::getline(in, line)) {
    std::vector<std::string> v;
    std::istringstream r(line);
    std::string c;
    while (std::getline(r, c, ',')) v.push_back(c);
    if (v.size() <= std::max({it, ix, iy})) continue;
    tr.t.push_back(std::stod(v[it]));
    tr.x.push_back(std::stod(v[ix]));
    tr.y.push_back(std::stod(v[iy]));
  }
  return tr;
}

/// The robot's largest mean speed over any 0.5 s of [from, to] (m/s; -1 without samples).
double max_speed(const Track& tr, double from, double to) {
  double best = -1;
  std::size_t j = 0;
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    if (tr.t[i] < from || tr.t[i] > to) continue;
    while (j < i && tr.t[i] - tr.t[j] > 0.5) ++j;
    if (j < i && tr.t[j] >= from && tr.t[i] - tr.t[j] >= 0.25) {
      best = std::max(best, std::hypot(tr.x[i] - tr.x[j], tr.y[i] - tr.y[j]) / (tr.t[i] - tr.t[j]));
    }
  }
  return best;
}

}  // namespace

// Seed 000's loop on the wall clock, r1's link cut for 5 s and restored (nftables, both ways):
// r1 gets neither poses nor target and its commands do not reach the robot, so the robot stops —
// world_sim executes no command older than its 0.5 s timeout — and stays stopped while the link
// is down; once it is back the loop picks up again and r1 drives on. No collision throughout.
TEST_F(NetnsTest, RobotLinkCutStopsTheRobotAndTheLoopRecovers) {
  SKIP_UNLESS_ROOT();
  const auto faults =
      write_file("cut_r1.yaml", "links:\n  r1:\n    cuts:\n      - {at: 15s, for: 5s}\n");
  const auto r =
      launch_netns(wall_clock_two_robots(), "cut", {"--faults", faults, "--duration", "35"}, 300s);
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const auto j = read_json(r.dir + "/launch.json");
  double cut = 0, restored = 0;
  for (const auto& e : j["network"]["events"]) {
    if (e["host"] != "r1" || e["t_s"].get<double>() == 0) continue;
    (e["cut"].get<bool>() ? cut : restored) = e["unix_time_s"].get<double>();
  }
  ASSERT_GT(cut, 0);
  ASSERT_GT(restored, cut);
  EXPECT_NEAR(restored - cut, 5.0, 0.5);
  EXPECT_GT(j["network"]["hosts"]["r1"]["dropped_cut"].get<std::uint64_t>(), 100u);
  const auto r1 = track_of(r.dir + "/metrics.csv", "r1");
  ASSERT_GT(r1.t.size(), 100u);
  // Driving before the cut; stopped from 2 s after it (0.5 s command timeout, braking, and
  // slack for a loaded machine) until it is restored; driving again within 3 s of the restore.
  EXPECT_GT(max_speed(r1, cut - 4.0, cut), 0.05);
  const double during = max_speed(r1, cut + 2.0, restored);
  EXPECT_GE(during, 0.0) << "no samples during the cut";
  EXPECT_LT(during, 0.01) << "r1 moved while its link was cut";
  EXPECT_GT(max_speed(r1, restored, restored + 3.0), 0.05)
      << "r1 did not drive on after the restore";
  const auto s = metrics::read_summary_json(r.dir + "/summary.json");
  EXPECT_GT(s.min_robot_robot_distance_m, 0.5);
  EXPECT_GT(s.min_robot_target_distance_m, 0.5);
}

namespace {

/// The pid of the child of `launcher` that runs `--host host` (0 when there is none).
pid_t host_pid(pid_t launcher, const std::string& host) {
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::istringstream stat(read_text(e.path().string() + "/stat"));
    std::string pid, comm, state;
    long ppid = 0;
    stat >> pid >> comm >> state >> ppid;
    if (ppid != launcher) continue;
    const std::string cmd = read_text(e.path().string() + "/cmdline");
    if (cmd.find(std::string("--host\0", 7) + host + std::string("\0", 1)) != std::string::npos)
      return static_cast<pid_t>(std::stol(name));
  }
  return 0;
}

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

/// The first sample time after `from` at which the robot's speed over the preceding 0.2 s is
/// below `v` (-1: never).
double first_below(const Track& tr, double from, double v) {
  std::size_t j = 0;
  for (std::size_t i = 0; i < tr.t.size(); ++i) {
    while (j < i && tr.t[i] - tr.t[j] > 0.2) ++j;
    if (tr.t[i] <= from || j == i || tr.t[i] - tr.t[j] < 0.1) continue;
    if (std::hypot(tr.x[i] - tr.x[j], tr.y[i] - tr.y[j]) / (tr.t[i] - tr.t[j]) < v) return tr.t[i];
  }
  return -1;
}

/// The first time after `from` from which the robot stays below 0.01 m/s until `to` (-1: never).
double stopped_from(const Track& tr, double from, double to) {
  for (double t = from; t < to - 0.5; t += 0.05) {
    if (max_speed(tr, t, to) >= 0 && max_speed(tr, t, to) < 0.01) return t;
  }
  return -1;
}

}  // namespace

// The base station (target estimator) killed mid-run with SIGKILL: no target estimate reaches
// the robots any more, each controller's target deadline expires and it commands a stop; every
// robot brakes, comes to rest (world_sim's acceleration limit: ~0.6 s from 0.3 m/s) and stays at
// rest. metrics runs on the sim host here so that it outlives the base. The controllers'
// target_deadline_s is 0.25 s (the shipped 1.0 s starts braking only after ~1.05 s;
// docs/results.md).
TEST_F(NetnsTest, BaseStationKilledEveryRobotStops) {
  SKIP_UNLESS_ROOT();
  const auto manifest =
      wall_clock_two_robots_metrics_on_sim("sim-two-robots-wall-metrics-on-sim.yaml");
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string dir = (scratch() / (std::string(info->name()) + "_run")).string();
  fs::remove_all(dir);
  std::vector<std::string> args = {ENCIRCLE_EXE,
                                   "--log-level",
                                   "warn",
                                   "launch",
                                   manifest,
                                   "--all",
                                   "--netns",
                                   "--run-dir",
                                   dir,
                                   "--domain",
                                   std::to_string(test::unique_domain()),
                                   "--duration",
                                   "60",
                                   "--set",
                                   "r1.r1_controller.target_deadline_s=0.25",
                                   "--set",
                                   "r2.r2_controller.target_deadline_s=0.25"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, ENCIRCLE_EXE, nullptr, nullptr, argv.data(), environ), 0);
  // Let the orbit get going (15 s of real time after the hosts are up), then kill the base.
  pid_t victim = 0;
  const auto up_by = Clock::now() + 60s;
  while (Clock::now() < up_by && (victim = host_pid(pid, "base")) == 0)
    std::this_thread::sleep_for(50ms);
  std::this_thread::sleep_for(15s);
  double killed = 0;
  if (victim != 0) {
    killed = unix_now();
    kill(victim, SIGKILL);
  }
  int st = 0;
  const auto end = Clock::now() + 120s;
  while (waitpid(pid, &st, WNOHANG) == 0) {
    if (Clock::now() > end) {
      ADD_FAILURE() << "launcher did not end within 120 s of the kill";
      kill(pid, SIGKILL);
      waitpid(pid, &st, 0);
      sweep_stale();
      break;
    }
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_NE(victim, 0) << "no base host process found";
  EXPECT_TRUE(namespaces_with_prefix("enc-" + std::to_string(pid)).empty());
  const auto j = read_json(dir + "/launch.json");
  EXPECT_EQ(j["hosts"]["base"], 128 + SIGKILL);
  for (const char* h : {"sim", "r1", "r2"}) EXPECT_EQ(j["hosts"][h], 0) << h;
  for (const char* robot : {"r1", "r2"}) {
    const auto tr = track_of(dir + "/metrics.csv", robot);
    ASSERT_GT(tr.t.size(), 100u) << robot;
    const double last = tr.t.back();
    ASSERT_GT(last, killed + 3.0) << robot << ": metrics ended too soon after the kill";
    const double before = max_speed(tr, killed - 2.0, killed);
    EXPECT_GT(before, 0.05) << robot << " was not driving before the kill";
    // The stop is commanded once the 0.25 s target deadline has passed: braking starts then.
    const double braking = first_below(tr, killed, 0.9 * before);
    ASSERT_GE(braking, 0) << robot << " never slowed down after the base was killed";
    EXPECT_LT(braking - killed, 0.75)
        << robot << " started braking " << braking - killed << " s after the kill";
    const double stop = stopped_from(tr, killed, last);
    ASSERT_GE(stop, 0) << robot << " never came to rest after the base was killed";
    // 0.25 s deadline, a 20 Hz control step, braking from ~0.3 m/s, slack for the machine's load.
    EXPECT_LT(stop - killed, 1.5) << robot << " at rest " << stop - killed << " s after the kill";
    std::cout << robot << ": braking " << braking - killed << " s, at rest " << stop - killed
              << " s after the base was killed\n";
  }
}

// The base station killed and restarted by the fault plan (issue 13: "restarted: they resume"):
// `hosts: {base: {kill_at: 15s, restart_after: 5s}}`, the launcher SIGKILLs the base host's
// process and starts it again 5 s later without ending the run. Every robot stops (the target
// deadline, 0.25 s), stays at rest while the base is down, and drives again once the new target
// estimator has acquired the target — which it must see again: the target drives on while the
// robots wait (0.3 m in 5 s; after 10 s it had left the stopped cameras' view in one of three
// runs, and nothing moved again: the robots do not search for it). metrics on the sim host.
TEST_F(NetnsTest, BaseStationKilledAndRestartedTheRobotsStopThenResume) {
  SKIP_UNLESS_ROOT();
  const auto manifest =
      wall_clock_two_robots_metrics_on_sim("sim-two-robots-wall-metrics-on-sim-restart.yaml");
  const auto faults =
      write_file("kill-base.yaml", "hosts:\n  base: {kill_at: 15s, restart_after: 5s}\n");
  const auto r = launch_netns(
      manifest, "run",
      {"--faults", faults, "--duration", "40", "--set", "r1.r1_controller.target_deadline_s=0.25",
       "--set", "r2.r2_controller.target_deadline_s=0.25"},
      240s);
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  EXPECT_TRUE(namespaces_with_prefix("enc-" + std::to_string(r.pid)).empty());
  const auto j = read_json(r.dir + "/launch.json");
  for (const char* h : {"sim", "base", "r1", "r2"})
    EXPECT_EQ(j["hosts"][h], 0) << h;  // base: the new one
  double killed = 0, restarted = 0;
  for (const auto& e : j["process_faults"]) {
    ASSERT_EQ(e["host"], "base");
    (e["event"] == "killed" ? killed : restarted) = e["unix_time_s"].get<double>();
  }
  ASSERT_GT(killed, 0) << j.dump(2);
  ASSERT_GT(restarted, killed) << j.dump(2);
  EXPECT_NEAR(restarted - killed, 5.0, 0.5);
  for (const char* robot : {"r1", "r2"}) {
    const auto tr = track_of(r.dir + "/metrics.csv", robot);
    ASSERT_GT(tr.t.size(), 100u) << robot;
    ASSERT_GT(tr.t.back(), restarted + 8.0)
        << robot << ": metrics ended too soon after the restart";
    const double before = max_speed(tr, killed - 2.0, killed);
    EXPECT_GT(before, 0.05) << robot << " was not driving before the kill";
    const double braking = first_below(tr, killed, 0.9 * before);
    ASSERT_GE(braking, 0) << robot << " never slowed down after the base was killed";
    EXPECT_LT(braking - killed, 0.75)
        << robot << " started braking " << braking - killed << " s after the kill";
    const double stop = stopped_from(tr, killed, restarted);
    ASSERT_GE(stop, 0) << robot << " did not come to rest (and stay) while the base was down";
    EXPECT_LT(stop - killed, 1.5) << robot << " at rest " << stop - killed << " s after the kill";
    // Driving again after the restart: a new process, DDS discovery, the first estimate.
    const double after = max_speed(tr, restarted, restarted + 8.0);
    EXPECT_GT(after, 0.1) << robot << " did not drive again within 8 s of the restart";
    double moving = -1;  // the start of the first 0.5 s window after the restart with > 0.05 m/s
    for (std::size_t i = 0; i < tr.t.size(); ++i) {
      if (tr.t[i] > restarted && max_speed(tr, tr.t[i], tr.t[i] + 0.5) > 0.05) {
        moving = tr.t[i];
        break;
      }
    }
    std::cout << robot << ": braking " << braking - killed << " s, at rest " << stop - killed
              << " s after the kill; moving again " << moving - restarted
              << " s after the restart\n";
  }
}

// `encircle experiment` across namespaces (issue 13): a two-point sweep, 0 and 20 % random loss
// on both robots' links, of the two-robot orbit on the wall clock, short runs. Each point is a
// --netns launch of its own (its namespaces removed when it ends), nftables counted the drops of
// the lossy run and none of the clean one, and results.csv has both rows with the criteria,
// the delivery per topic and the packet counts.
TEST_F(NetnsTest, ExperimentSweepAcrossNamespaces) {
  SKIP_UNLESS_ROOT();
  const auto spec = write_file("sweep.yaml", "experiment: netns-two\nmanifest: " + kDeploy +
                                                 "sim-two-robots.yaml\nnetwork: netns\n"
                                                 "clock: wall\nduration: 10s\n"
                                                 "loss_percent: [0, 20]\nlinks: [r1, r2]\n"
                                                 "require_path_completed: false\n");
  const std::string out = (scratch() / "ExperimentSweepAcrossNamespaces_out").string();
  fs::remove_all(out);
  const std::string log = (scratch() / "ExperimentSweepAcrossNamespaces.log").string();
  const std::string cmd = std::string(ENCIRCLE_EXE) + " --log-level warn experiment '" + spec +
                          "' --out '" + out + "' > '" + log + "' 2>&1";
  const int st = std::system(cmd.c_str());
  std::ifstream lf(log);
  const std::string log_text((std::istreambuf_iterator<char>(lf)),
                             std::istreambuf_iterator<char>());
  ASSERT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << log_text;
  std::ifstream csv(out + "/results.csv");
  std::string header, clean, lossy, extra;
  ASSERT_TRUE(std::getline(csv, header));
  ASSERT_TRUE(std::getline(csv, clean));
  ASSERT_TRUE(std::getline(csv, lossy));
  EXPECT_FALSE(std::getline(csv, extra));
  auto cells = [](const std::string& line) {
    std::vector<std::string> v;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) v.push_back(c);
    if (!line.empty() && line.back() == ',') v.emplace_back();
    return v;
  };
  const auto h = cells(header), c0 = cells(clean), c1 = cells(lossy);
  ASSERT_EQ(c0.size(), h.size()) << clean;
  ASSERT_EQ(c1.size(), h.size()) << lossy;
  auto col = [&](const std::vector<std::string>& row, const std::string& name) {
    const auto it = std::find(h.begin(), h.end(), name);
    EXPECT_NE(it, h.end()) << name;
    return it == h.end() ? std::string() : row[static_cast<std::size_t>(it - h.begin())];
  };
  EXPECT_EQ(col(c0, "loss"), "0");
  EXPECT_EQ(col(c1, "loss"), "20");
  for (const auto* row : {&c0, &c1}) {
    EXPECT_EQ(col(*row, "network"), "netns");
    EXPECT_EQ(col(*row, "exit_code"), "0") << col(*row, "error");
    EXPECT_EQ(col(*row, "error"), "");
    EXPECT_EQ(col(*row, "min_robot_robot_distance_no_collision_pass"), "true");
    EXPECT_GT(std::stod(col(*row, "packets_offered")), 1000);
    // The run's namespaces are gone.
    const auto j = read_json(col(*row, "run_dir") + "/launch.json");
    for (const auto& [host, v] : j["network"]["hosts"].items()) {
      const std::string ns = v["namespace"];
      EXPECT_TRUE(namespaces_with_prefix(ns).empty()) << ns;
    }
  }
  EXPECT_EQ(col(c0, "packets_dropped"), "0");
  EXPECT_GT(std::stod(col(c1, "packets_dropped")), 100);
  // r1's controller reads the target estimate from base across r1's lossy link: 20 % lost.
  const double d0 = std::stod(col(c0, "delivery:rt/target/estimate"));
  const double d1 = std::stod(col(c1, "delivery:rt/target/estimate"));
  // Mean over its readers: metrics on base (no lossy link), r1 and r2 (one lossy link each).
  EXPECT_GT(d0, 0.9);
  EXPECT_LT(d1, d0 - 0.05);
  std::ifstream html(out + "/index.html");
  EXPECT_TRUE(html.good());
}

// The manifest's own network: section is the launch's faults when no --faults is given: here
// 30 % loss on r1's link only (launch.json says where the faults came from).
TEST_F(NetnsTest, ManifestNetworkSectionIsTheDefaultFaults) {
  SKIP_UNLESS_ROOT();
  const auto manifest = write_file(
      "sim-two-robots-wall-network.yaml",
      read_text(wall_clock_two_robots()) + "network:\n  links:\n    r1: {loss_percent: 30}\n");
  const auto r = launch_netns(manifest, "run", {"--duration", "5"}, 120s);
  ASSERT_EQ(r.exit_code, 0) << r.stderr_text;
  const auto j = read_json(r.dir + "/launch.json");
  EXPECT_EQ(j["network"]["faults_source"], "manifest");
  EXPECT_GT(j["network"]["hosts"]["r1"]["dropped_loss"].get<std::uint64_t>(), 50u);
  for (const char* h : {"sim", "base", "r2"})
    EXPECT_EQ(j["network"]["hosts"][h]["dropped_loss"].get<std::uint64_t>(), 0u) << h;
  // A --faults file replaces it (and the launcher says so).
  const auto clean = write_file("clean.yaml", "links: {}\n");
  const auto r2 = launch_netns(manifest, "file", {"--duration", "3", "--faults", clean}, 120s);
  ASSERT_EQ(r2.exit_code, 0) << r2.stderr_text;
  const auto j2 = read_json(r2.dir + "/launch.json");
  EXPECT_EQ(j2["network"]["faults_source"], "file");
  EXPECT_NE(r2.stderr_text.find("replaces the manifest's network: section"), std::string::npos)
      << r2.stderr_text;
  EXPECT_EQ(j2["network"]["hosts"]["r1"]["dropped_loss"].get<std::uint64_t>(), 0u);
}
