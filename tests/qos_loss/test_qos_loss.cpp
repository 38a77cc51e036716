// Loss emulation and loss measurement on loopback (the base of benchmarks/dds/bench_dds_loss),
// and the validity of the WiFi Cyclone config (qos/cyclonedds-wifi.xml) for Cyclone 0.10.2 —
// loaded with its interface and peers replaced by loopback ones, so nothing leaves 127.0.0.1.
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/error.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/test/dds_test.hpp"
#include "encircle/test/wait.hpp"

extern char** environ;

using namespace encircle;
using namespace std::chrono_literals;

namespace {

const std::string kSourceDir = ENCIRCLE_SOURCE_DIR;

std::string read_file(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

/// The peer process with a pipe on its stdin (for the "go"); killed if the test ends early.
class Peer {
 public:
  explicit Peer(std::vector<std::string> args) {
    args.insert(args.begin(), QOS_LOSS_PEER);
    int fds[2];
    if (::pipe(fds) != 0) throw std::runtime_error("pipe");
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, fds[0], 0);
    posix_spawn_file_actions_addclose(&fa, fds[1]);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int rc = posix_spawn(&pid_, QOS_LOSS_PEER, &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    ::close(fds[0]);
    in_ = fds[1];
    if (rc != 0) throw std::runtime_error("cannot start " + std::string(QOS_LOSS_PEER));
  }
  ~Peer() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    ::close(in_);
  }
  void go() { ASSERT_EQ(::write(in_, "go\n", 3), 3); }
  /// Exit code once exited, -1 while running (waits at most `timeout`).
  int poll_exit(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    do {
      int st = 0;
      if (::waitpid(pid_, &st, WNOHANG) == pid_) {
        pid_ = 0;
        code_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      }
      if (pid_ == 0) return code_;
      std::this_thread::sleep_for(1ms);
    } while (std::chrono::steady_clock::now() < end);
    return -1;
  }

 private:
  pid_t pid_ = 0;
  int in_ = -1;
  int code_ = -1;
};

void take_seqs(dds::Reader<msg::Header>& r, std::vector<std::uint32_t>& out) {
  for (;;) {
    auto s = r.take();
    if (s.raw_count() == 0) return;
    for (const auto& x : s) out.push_back(x.data.seq);
  }
}

/// Samples missing from 0..count-1 as the gaps between consecutive received seqs show them
/// (the receiver's view: it never learns the count from anything but the seq).
int lost_by_gaps(const std::vector<std::uint32_t>& seqs, std::uint32_t count) {
  if (seqs.empty()) return static_cast<int>(count);
  long lost = static_cast<long>(seqs.front());
  for (std::size_t i = 1; i < seqs.size(); ++i)
    lost += static_cast<long>(seqs[i]) - static_cast<long>(seqs[i - 1]) - 1;
  lost += static_cast<long>(count - 1) - static_cast<long>(seqs.back());
  return static_cast<int>(lost);
}

}  // namespace

// XmitLossiness = 200 per mille on the writer's process drops each of its datagrams with
// probability 0.2. Each best-effort header goes out in its own datagram, so the loss count is
// Binomial(500, 0.2): mean 100 (20 %), sd sqrt(500 * 0.2 * 0.8) = 8.9. The accepted range 5..40 %
// (25..200 samples) is more than 8 sd from the mean on either side: the test is deterministic in
// practice although the drops are random, and it fails if the emulation does nothing (0 %), if
// it drops everything, or if the seq bookkeeping is wrong. The reliable stream, through the same
// lossy sender, must deliver all 500 in order (retransmits).
TEST(LossEmulation, BestEffortLosesPlausibleFractionByGapsReliableDeliversAllInOrder) {
  constexpr std::uint32_t kCount = 500;
  constexpr double kMinLoss = 0.05, kMaxLoss = 0.40;
  const int domain = test::unique_domain();
  dds::Participant p(test::loopback(domain));
  const std::string be_topic = test::unique_topic("best_effort"),
                    rel_topic = test::unique_topic("reliable");
  dds::QosProfile
      be_qos;  // best effort, keep_all: the reader cache never overwrites, so a gap is network loss
  be_qos.history = dds::HistoryKind::kKeepAll;
  dds::QosProfile rel_qos = be_qos;
  rel_qos.reliability = dds::Reliability::kReliable;
  dds::Reader<msg::Header> be(p, be_topic, be_qos);
  dds::Reader<msg::Header> rel(p, rel_topic, rel_qos);

  Peer peer({std::to_string(domain), kSourceDir + "/qos/cyclonedds-loopback.xml", "200", be_topic,
             rel_topic, std::to_string(kCount)});
  // The peer's discovery messages are lossy too: start only once this side knows both writers
  // (a best-effort sample from a writer not yet discovered would be dropped and counted as loss).
  ASSERT_TRUE(be.wait_for_writers(1, 20s));
  ASSERT_TRUE(rel.wait_for_writers(1, 20s));
  peer.go();

  std::vector<std::uint32_t> be_seqs, rel_seqs;
  int code = -1;
  const auto give_up = std::chrono::steady_clock::now() + 60s;
  while (code < 0 && std::chrono::steady_clock::now() < give_up) {
    rel.wait_for_data(20ms);
    take_seqs(be, be_seqs);
    take_seqs(rel, rel_seqs);
    code = peer.poll_exit(0ms);
  }
  ASSERT_EQ(code, 0) << "peer exit code (-1: still running after 60 s)";
  // The peer exits once every reliable sample is acknowledged; delivery to the reader may lag
  // the acknowledgement, so wait (bounded) until all of them are here. Sample i of the best-effort
  // stream went out before reliable sample i, so what survived of it has arrived by then.
  ASSERT_TRUE(test::wait_until(
      [&] {
        take_seqs(be, be_seqs);
        take_seqs(rel, rel_seqs);
        return rel_seqs.size() >= kCount;
      },
      "every reliable sample", test::kWaitTimeout,
      [&] { return std::to_string(rel_seqs.size()) + " of " + std::to_string(kCount); }));
  take_seqs(be, be_seqs);

  // Best effort: strictly increasing (no duplicates, in order), and the gaps account for every
  // sample not received.
  for (std::size_t i = 1; i < be_seqs.size(); ++i)
    ASSERT_LT(be_seqs[i - 1], be_seqs[i]) << "at " << i;
  ASSERT_FALSE(be_seqs.empty());
  ASSERT_LT(be_seqs.back(), kCount);
  const int lost = lost_by_gaps(be_seqs, kCount);
  EXPECT_EQ(lost, static_cast<int>(kCount) - static_cast<int>(be_seqs.size()));
  const double loss = static_cast<double>(lost) / kCount;
  EXPECT_GE(loss, kMinLoss) << lost << " of " << kCount << " lost";
  EXPECT_LE(loss, kMaxLoss) << lost << " of " << kCount << " lost";

  // Reliable: exactly 0..499 in order.
  std::vector<std::uint32_t> expected(kCount);
  for (std::uint32_t i = 0; i < kCount; ++i) expected[i] = i;
  EXPECT_EQ(rel_seqs, expected);

  // Why the seq is needed: Cyclone 0.10.2's SAMPLE_LOST status stays 0 under network loss (it
  // counts samples the reader cache rejects, not datagrams that never arrived).
  EXPECT_EQ(be.sample_lost().total_count, 0)
      << "Cyclone now reports network loss as SAMPLE_LOST: the seq check could use it";
}

// ---- the WiFi config --------------------------------------------------------------------------

namespace {

/// The WiFi config with its interface name set to "lo" and every peer set to 127.0.0.1; fails
/// the test (and returns "") unless exactly one interface and at least one peer were replaced
/// and no other address remains.
std::string wifi_config_on_loopback() {
  const std::string original = read_file(kSourceDir + "/qos/cyclonedds-wifi.xml");
  const std::regex iface(R"re(<NetworkInterface\s+name="[^"]*")re");
  const std::regex peer(R"re(<Peer\s+address="[^"]*")re");
  const auto n_iface = std::distance(std::sregex_iterator(original.begin(), original.end(), iface),
                                     std::sregex_iterator());
  const auto n_peer = std::distance(std::sregex_iterator(original.begin(), original.end(), peer),
                                    std::sregex_iterator());
  EXPECT_EQ(n_iface, 1) << "the WiFi config should name exactly one interface";
  EXPECT_GE(n_peer, 1) << "the WiFi config should list its peers";
  std::string xml = std::regex_replace(original, iface, R"(<NetworkInterface name="lo")");
  xml = std::regex_replace(xml, peer, R"(<Peer address="127.0.0.1")");
  // Nothing else may point off the host: any other address / interface attribute is an error.
  const std::regex any_address(R"re((address|name)="([^"]*)")re");
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), any_address);
       it != std::sregex_iterator(); ++it) {
    const std::string v = (*it)[2];
    EXPECT_TRUE(v == "lo" || v == "127.0.0.1") << "left in the loopback copy: " << (*it)[0];
  }
  if (n_iface != 1 || n_peer < 1) return "";
  return xml;
}

std::string trace_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("encircle_" + name + "_" + std::to_string(::getpid()) + ".log"))
      .string();
}

/// Cyclone's "config" trace line value for an element path ("General/MaxMessageSize/#text").
std::string traced(const std::string& trace, const std::string& path) {
  const std::string key = "config: Domain/" + path + ": ";
  const auto pos = trace.find(key);
  if (pos == std::string::npos) return "";
  const auto start = pos + key.size();
  const auto end = trace.find_first_of("{\n", start);
  std::string v = trace.substr(start, end - start);
  while (!v.empty() && v.back() == ' ') v.pop_back();
  return v;
}

/// "1400 B", "8 MiB", "64 KiB" -> bytes; -1 if not a size.
double bytes_of(const std::string& v) {
  std::stringstream ss(v);
  double x = 0;
  std::string unit;
  if (!(ss >> x >> unit)) return -1;
  if (unit == "B") return x;
  if (unit == "KiB" || unit == "kB") return x * 1024;
  if (unit == "MiB" || unit == "MB") return x * 1024 * 1024;
  return -1;
}

/// "30 s", "100 ms" -> seconds; -1 if not a duration.
double seconds_of(const std::string& v) {
  std::stringstream ss(v);
  double x = 0;
  std::string unit;
  if (!(ss >> x >> unit)) return -1;
  if (unit == "s") return x;
  if (unit == "ms") return x * 1e-3;
  if (unit == "us") return x * 1e-6;
  return -1;
}

}  // namespace

// The config must parse in Cyclone 0.10.2 (an unknown element or a bad value makes
// dds_create_domain fail) and its values must be the ones Cyclone applies, read back from
// Cyclone's own config trace: multicast for SPDP only, datagrams and fragments under the WiFi
// MTU (1500 - 28 = 1472 B of UDP payload), a lease covering several SPDP periods, large receive
// buffers. The trace also shows the only selected interface is lo.
TEST(WifiConfig, IsValidForCyclone0102AndAppliesItsValues) {
  const std::string xml = wifi_config_on_loopback();
  ASSERT_FALSE(xml.empty());
  const std::string trace_file = trace_path("wifi_config");
  std::filesystem::remove(trace_file);
  dds::ParticipantOptions o;
  o.domain_id = static_cast<dds_domainid_t>(test::unique_domain());
  o.cyclone_config = xml;
  o.extra_config =
      "<Tracing><Verbosity>config</Verbosity><OutputFile>" + trace_file + "</OutputFile></Tracing>";
  {
    dds::Participant p(o);
    EXPECT_GT(p.handle(), 0);
  }
  const std::string trace = read_file(trace_file);
  std::filesystem::remove(trace_file);
  ASSERT_FALSE(trace.empty()) << "no Cyclone trace written to " << trace_file;
  EXPECT_NE(trace.find("selected interfaces: lo "), std::string::npos) << "only lo may be selected";

  EXPECT_EQ(traced(trace, "General/AllowMulticast/#text"), "spdp");
  const double max_message = bytes_of(traced(trace, "General/MaxMessageSize/#text"));
  const double max_rexmit = bytes_of(traced(trace, "General/MaxRexmitMessageSize/#text"));
  const double fragment = bytes_of(traced(trace, "General/FragmentSize/#text"));
  constexpr double kUdpPayloadUnderMtu = 1500 - 20 - 8;
  constexpr double kRtpsOverhead = 100;  // RTPS header + INFO_DST + INFO_TS + DATA_FRAG submessage
  EXPECT_GT(max_message, 0);
  EXPECT_LE(max_message, kUdpPayloadUnderMtu);
  EXPECT_GT(max_rexmit, 0);
  EXPECT_LE(max_rexmit, kUdpPayloadUnderMtu);
  EXPECT_GT(fragment, 0);
  EXPECT_LE(fragment + kRtpsOverhead, max_message) << "one fragment must fit one datagram";

  const double lease_s = seconds_of(traced(trace, "Discovery/LeaseDuration/#text"));
  const double spdp_s = seconds_of(traced(trace, "Discovery/SPDPInterval/#text"));
  ASSERT_GT(spdp_s, 0);
  EXPECT_GE(lease_s / spdp_s, 5.0) << "a lease must survive several lost SPDP messages";
  EXPECT_EQ(traced(trace, "Discovery/ParticipantIndex/#text"), "auto")
      << "unicast peers need participant indices";
  EXPECT_GE(bytes_of(traced(trace, "Internal/SocketReceiveBufferSize[@max]")), 4.0 * 1024 * 1024);
}

// The check above can fail: the same loopback copy with one misspelled element is rejected by
// Cyclone, and no participant is created.
TEST(WifiConfig, MisspelledElementIsRejected) {
  std::string xml = wifi_config_on_loopback();
  ASSERT_FALSE(xml.empty());
  const auto pos = xml.find("<FragmentSize>");
  ASSERT_NE(pos, std::string::npos);
  xml.replace(pos, 14, "<FragmentSise>");
  const auto end = xml.find("</FragmentSize>");
  ASSERT_NE(end, std::string::npos);
  xml.replace(end, 15, "</FragmentSise>");
  dds::ParticipantOptions o;
  o.domain_id = static_cast<dds_domainid_t>(test::unique_domain());
  o.cyclone_config = xml;
  EXPECT_THROW(dds::Participant p(o), dds::DdsError);
}
