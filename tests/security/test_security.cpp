// DDS Security generated from the manifest (issue 14, docs/security.md): what `encircle security
// init` writes, what `validate --security` reports, and secured runs on loopback — a secured
// two-robot orbit meets its criteria; a participant without credentials discovers and receives
// nothing and its cmd_vel never moves a robot; a host publishing outside its grant, an expired
// certificate, a certificate of another CA and a tampered permissions document are refused, each
// with the reason in the log.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/metrics/criteria.hpp"
#include "encircle/metrics/files.hpp"
#include "encircle/metrics/summary.hpp"
#include "encircle/runtime/manifest.hpp"
#include "encircle/runtime/registry.hpp"
#include "encircle/security/cyclone_log.hpp"
#include "encircle/security/policy.hpp"
#include "encircle/security/store.hpp"
#include "encircle/test/dds_test.hpp"
#include "encircle/test/status.hpp"
#include "encircle/test/wait.hpp"

extern char** environ;

namespace fs = std::filesystem;
using namespace encircle;
using namespace std::chrono_literals;

namespace {

const std::string kDeploy = std::string(ENCIRCLE_SOURCE_DIR) + "/deployment/";

fs::path scratch(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const fs::path p =
      fs::path(::testing::TempDir()) /
      ("security_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" + name);
  fs::remove_all(p);
  return p;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Starts ENCIRCLE_EXE with `args`, stdout and stderr to `out`.
pid_t start(std::vector<std::string> args, const fs::path& out) {
  args.insert(args.begin(), ENCIRCLE_EXE);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, ENCIRCLE_EXE, &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  EXPECT_EQ(rc, 0) << "cannot start " << ENCIRCLE_EXE;
  return pid;
}

int wait_exit(pid_t pid) {
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

struct Result {
  int code;
  std::string out;
};

/// Runs ENCIRCLE_EXE with `args` to its end; its exit code and output.
Result run(const std::vector<std::string>& args) {
  static int n = 0;
  const fs::path out = scratch("out" + std::to_string(n++) + ".txt");
  const int code = wait_exit(start(args, out));
  return {code, slurp(out)};
}

/// A running `encircle launch`, stopped with SIGTERM when it goes out of scope.
struct Launch {
  pid_t pid = -1;
  fs::path run_dir;
  Launch(std::vector<std::string> args, fs::path dir) : run_dir(std::move(dir)) {
    args.insert(args.begin(), {"--log-level", "info", "launch"});
    args.insert(args.end(), {"--run-dir", run_dir.string()});
    pid = start(args, run_dir.string() + ".out");
  }
  /// The host's log file (complete once the host ended).
  std::string log(const std::string& host) const {
    return slurp(run_dir / "logs" / (host + ".log"));
  }
  /// What it printed so far (the same lines, unbuffered).
  std::string output() const { return slurp(run_dir.string() + ".out"); }
  int stop() {
    if (pid < 0) return -1;
    kill(pid, SIGTERM);
    const int c = wait_exit(pid);
    pid = -1;
    return c;
  }
  ~Launch() { stop(); }
};

runtime::Deployment deployment(const std::string& path) {
  return runtime::validate(runtime::load_manifest(path), runtime::component_registry());
}

/// A world with one robot on the wall clock: host sim runs world_sim (r1 at rest, the target
/// standing still), host r1 would run r1's go-to controller (its credentials are what a robot
/// holds; the tests publish with them instead of running it).
fs::path world_manifest() {
  const fs::path p = scratch("world.yaml");
  std::ofstream(p) << "system: secured-world\n"
                      "domain: 11\n"
                      "hosts:\n"
                      "  sim:\n"
                      "    components:\n"
                      "      - type: world_sim\n"
                      "        name: world\n"
                      "        params: {robots: [r1], target_path: stationary, "
                      "stop_when_path_completed: false}\n"
                      "  r1:\n"
                      "    components:\n"
                      "      - type: goto_controller\n"
                      "        name: r1_goto\n"
                      "        params: {robot: r1}\n";
  return p;
}

/// `encircle security init DIR -m M --domain D` (asserting success).
void init(const fs::path& dir, const fs::path& manifest, int domain,
          std::vector<std::string> extra = {}) {
  std::vector<std::string> a = {"security",        "init",     dir.string(),          "-m",
                                manifest.string(), "--domain", std::to_string(domain)};
  a.insert(a.end(), extra.begin(), extra.end());
  const auto r = run(a);
  ASSERT_EQ(r.code, 0) << r.out;
}

/// Cyclone's log lines of this process, kept for assertions.
class CycloneLog {
 public:
  CycloneLog() {
    security::forward_cyclone_log([this](const std::string& l) {
      std::lock_guard lk(mu_);
      text_ += l + "\n";
    });
  }
  ~CycloneLog() { security::forward_cyclone_log({}); }
  std::string text() const {
    std::lock_guard lk(mu_);
    return text_;
  }

 private:
  mutable std::mutex mu_;
  std::string text_;
};

/// Participant options on `domain` secured as `identity` from `dir`.
dds::ParticipantOptions secured(int domain, const fs::path& dir, const std::string& identity) {
  auto o = test::loopback(domain);
  o.extra_config = security::participant_config(dir.string(), identity);
  return o;
}

bool wait_for_output(const Launch& l, const std::string& text, Duration timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    if (l.output().find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(100ms);
  }
  return false;
}

std::string openssl_verify(const fs::path& p7s, const fs::path& ca) {
  const std::string cmd =
      "openssl smime -verify -text -in '" + p7s.string() + "' -CAfile '" + ca.string() + "' 2>&1";
  std::string out;
  if (FILE* f = popen(cmd.c_str(), "r")) {
    char buf[4096];
    while (std::size_t n = fread(buf, 1, sizeof buf, f)) out.append(buf, n);
    pclose(f);
  }
  return out;
}

}  // namespace

// ------------------------------------------------------------------------------------- init

TEST(SecurityInit, WritesSignedCredentialsWhoseGrantsAreTheHostsPorts) {
  const auto dir = scratch("dir");
  init(dir, kDeploy + "sim-two-robots.yaml", 11);
  // CA keys and host keys are 0600, the CA key folder 0700.
  for (const char* k : {"ca/identity_ca.key", "ca/permissions_ca.key", "hosts/r1/key.pem",
                        "hosts/sim/key.pem", "hosts/operator/key.pem"}) {
    struct stat st {};
    ASSERT_EQ(stat((dir / k).c_str(), &st), 0) << k;
    EXPECT_EQ(st.st_mode & 0777, 0600u) << k;
  }
  struct stat st {};
  ASSERT_EQ(stat((dir / "ca").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0700u);
  // The signed documents verify with the openssl CLI (an independent S/MIME verifier) and are
  // the documents written beside them.
  const auto perm = openssl_verify(dir / "hosts/r1/permissions.p7s", dir / "permissions_ca.pem");
  EXPECT_NE(perm.find("Verification successful"), std::string::npos) << perm;
  EXPECT_NE(perm.find("<subject_name>CN=r1,O=encircle,OU=sim-two-robots</subject_name>"),
            std::string::npos)
      << perm;
  const auto gov = openssl_verify(dir / "governance.p7s", dir / "permissions_ca.pem");
  EXPECT_NE(gov.find("Verification successful"), std::string::npos) << gov;
  // Certificates: the subject from the manifest's host name, issued by the identity CA.
  const auto info = security::certificate_info(slurp(dir / "hosts/r2/cert.pem"), "r2");
  EXPECT_EQ(info.subject, "CN=r2,O=encircle,OU=sim-two-robots");
  EXPECT_EQ(info.issuer, "CN=encircle identity CA,O=encircle,OU=sim-two-robots");
  EXPECT_NO_THROW(security::verify_certificate(slurp(dir / "hosts/r2/cert.pem"),
                                               slurp(dir / "identity_ca.pem"),
                                               std::chrono::system_clock::now(), "r2"));
  const auto days =
      std::chrono::duration_cast<std::chrono::hours>(info.not_after - info.not_before).count() /
      24.0;
  EXPECT_NEAR(days, 365.0, 0.1);
  // r1's grants are exactly its orbit controller's ports plus status and lockstep answers.
  const auto g = security::grants(deployment(kDeploy + "sim-two-robots.yaml"));
  EXPECT_EQ(g.at("r1").publish,
            (std::set<std::string>{"rt/encircle/clock_ack", "rt/encircle/status", "rt/r1/cmd_vel",
                                   "rt/r1/orbit/state"}));
  // (Lockstep lookahead, on by default, reads every host's acks: see below.)
  EXPECT_EQ(g.at("r1").subscribe,
            (std::set<std::string>{"rt/encircle/clock_ack", "rt/encircle/lockstep", "rt/r1/pose",
                                   "rt/r2/orbit/state", "rt/r2/pose", "rt/target/estimate"}));
  // The clock master publishes the ticks and rt/clock and reads the answers.
  EXPECT_TRUE(g.at("sim").publish.count("rt/encircle/lockstep"));
  EXPECT_TRUE(g.at("sim").publish.count("rt/clock"));
  EXPECT_TRUE(g.at("sim").subscribe.count("rt/encircle/clock_ack"));
  EXPECT_FALSE(g.at("r1").publish.count("rt/encircle/lockstep"));
  {
    // Neither peer mode nor lookahead: only the master reads the acks.
    auto m = runtime::load_manifest(kDeploy + "sim-two-robots.yaml");
    m.clock.lookahead = false;
    const auto go = security::grants(runtime::validate(m, runtime::component_registry()));
    EXPECT_TRUE(go.at("sim").subscribe.count("rt/encircle/clock_ack"));
    for (const std::string h : {"base", "r1", "r2"})
      EXPECT_FALSE(go.at(h).subscribe.count("rt/encircle/clock_ack")) << h;
  }
  {
    // In peer mode (clock.peer_acks) every host reads every host's acks, so each is granted them;
    // still only the master publishes the ticks.
    auto m = runtime::load_manifest(kDeploy + "sim-two-robots.yaml");
    m.clock.peer_acks = true;
    const auto gp = security::grants(runtime::validate(m, runtime::component_registry()));
    for (const std::string h : {"sim", "base", "r1", "r2"}) {
      EXPECT_TRUE(gp.at(h).subscribe.count("rt/encircle/clock_ack")) << h;
      EXPECT_TRUE(gp.at(h).publish.count("rt/encircle/clock_ack")) << h;
    }
    EXPECT_FALSE(gp.at("r1").publish.count("rt/encircle/lockstep"));
  }
  // The operator reads everything and publishes nothing.
  EXPECT_TRUE(g.at("operator").publish.empty());
  EXPECT_TRUE(g.at("operator").subscribe.count("rt/r2/cmd_vel"));
  const std::string p = slurp(dir / "hosts/r1/permissions.xml");
  EXPECT_NE(
      p.find("<publish>\n          <topics>\n            <topic>rt/encircle/clock_ack</topic>\n"
             "            <topic>rt/encircle/status</topic>\n            "
             "<topic>rt/r1/cmd_vel</topic>\n            <topic>rt/r1/orbit/state</topic>\n"
             "          </topics>\n        </publish>"),
      std::string::npos)
      << p;
  EXPECT_NE(p.find("<default>DENY</default>"), std::string::npos);
  // Governance: commands and poses encrypted, status signed, nobody unauthenticated.
  const std::string gx = slurp(dir / "governance.xml");
  EXPECT_NE(
      gx.find("<allow_unauthenticated_participants>false</allow_unauthenticated_participants>"),
      std::string::npos);
  for (const auto& r : security::topic_rules(deployment(kDeploy + "sim-two-robots.yaml"))) {
    if (r.topic == "rt/r1/cmd_vel" || r.topic == "rt/r1/pose" || r.topic == "rt/target/estimate" ||
        r.topic == "*") {
      EXPECT_EQ(r.protection, security::Protection::kEncrypt) << r.topic;
    }
    if (r.topic == "rt/encircle/status") {
      EXPECT_EQ(r.protection, security::Protection::kSign);
    }
  }
  // And the whole directory checks out against the manifest.
  const auto v = run(
      {"validate", kDeploy + "sim-two-robots.yaml", "--security", dir.string(), "--domain", "11"});
  EXPECT_EQ(v.code, 0) << v.out;
  EXPECT_NE(v.out.find("secured by"), std::string::npos) << v.out;
}

TEST(SecurityInit, RerunWithHostRotatesOnlyThatHost) {
  const auto dir = scratch("dir");
  const std::string m = kDeploy + "sim-two-robots.yaml";
  init(dir, m, 11);
  const auto ca = slurp(dir / "identity_ca.pem"), r1 = slurp(dir / "hosts/r1/cert.pem"),
             r2 = slurp(dir / "hosts/r2/cert.pem"), k1 = slurp(dir / "hosts/r1/key.pem");
  init(dir, m, 11, {"--host", "r1", "--days", "30"});
  EXPECT_EQ(slurp(dir / "identity_ca.pem"), ca);
  EXPECT_NE(slurp(dir / "hosts/r1/cert.pem"), r1);
  EXPECT_NE(slurp(dir / "hosts/r1/key.pem"), k1);
  EXPECT_EQ(slurp(dir / "hosts/r2/cert.pem"), r2);
  const auto info = security::certificate_info(slurp(dir / "hosts/r1/cert.pem"), "r1");
  EXPECT_NEAR(
      std::chrono::duration_cast<std::chrono::hours>(info.not_after - info.not_before).count() /
          24.0,
      30.0, 0.1);
  const auto v = run({"security", "check", dir.string(), "-m", m, "--domain", "11"});
  EXPECT_EQ(v.code, 0) << v.out;
}

TEST(SecurityInit, RefusesUnknownHostUnwritableDirAndRotationWithoutCas) {
  const std::string m = kDeploy + "sim-two-robots.yaml";
  auto r = run({"security", "init", scratch("a").string(), "-m", m, "--host", "r9"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("'r9' is not a host of"), std::string::npos) << r.out;
  r = run({"security", "init", scratch("b").string(), "-m", m, "--host", "r1"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("holds no CAs"), std::string::npos) << r.out;
  // A directory that cannot be made (its parent is a file; a read-only parent would not stop root).
  const auto file = scratch("a_file");
  std::ofstream(file) << "x";
  r = run({"security", "init", (file / "x").string(), "-m", m});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("cannot create the directory '" + (file / "x").string() + "'"),
            std::string::npos)
      << r.out;
  r = run({"security", "init", scratch("c").string(), "-m", m, "--days", "0"});
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.out.find("--days"), std::string::npos) << r.out;
}

TEST(SecurityValidate, ReportsHostsWithoutCredentialsExpiredCertsAndStaleGrants) {
  const auto dir = scratch("dir");
  const std::string m = kDeploy + "sim-two-robots.yaml";
  init(dir, m, 11);
  fs::remove(dir / "hosts/r2/cert.pem");
  // r1's certificate replaced by one of the same CA that expired yesterday.
  const security::KeyAndCert ca{slurp(dir / "ca/identity_ca.key"), slurp(dir / "identity_ca.pem")};
  const auto now = std::chrono::system_clock::now();
  const auto old = security::issue_certificate(
      ca, "CN=r1,O=encircle,OU=sim-two-robots",
      {now - std::chrono::hours(24 * 30), now - std::chrono::hours(24)});
  std::ofstream(dir / "hosts/r1/cert.pem") << old.cert_pem;
  std::ofstream(dir / "hosts/r1/key.pem") << old.key_pem;
  chmod((dir / "hosts/r1/key.pem").c_str(), 0600);
  const auto r = run({"validate", m, "--security", dir.string(), "--domain", "11"});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find("r2: no credentials"), std::string::npos) << r.out;
  EXPECT_NE(
      r.out.find(
          "r1: " + (dir / "hosts/r1/cert.pem").string() +
          ": certificate 'CN=r1,O=encircle,OU=sim-two-robots' (issuer 'CN=encircle identity CA,"
          "O=encircle,OU=sim-two-robots') refused: certificate has expired"),
      std::string::npos)
      << r.out;
  // The same directory on another domain: every grant and the governance are stale.
  const auto other = run({"validate", m, "--security", dir.string(), "--domain", "12"});
  EXPECT_NE(other.out.find("governance.p7s: does not match the manifest"), std::string::npos)
      << other.out;
  EXPECT_NE(other.out.find("sim: " + (dir / "hosts/sim/permissions.p7s").string() +
                           ": its grants do not match"),
            std::string::npos)
      << other.out;
}

// ------------------------------------------------------------------------------ secured runs

TEST(SecuredRun, TwoRobotOrbitMeetsItsCriteria) {
  const int domain = test::unique_domain();
  const auto dir = scratch("dir");
  const std::string m = kDeploy + "sim-two-robots.yaml";
  init(dir, m, domain);
  const auto run_dir = scratch("run");
  const auto r = run({"--log-level", "info", "launch", m, "--all", "--security", dir.string(),
                      "--domain", std::to_string(domain), "--run-dir", run_dir.string()});
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* h : {"sim", "base", "r1", "r2"}) {
    EXPECT_NE(slurp(run_dir / "logs" / (std::string(h) + ".log"))
                  .find("secured as '" + std::string(h) + "'"),
              std::string::npos)
        << h;
  }
  const auto s = metrics::read_summary_json((run_dir / "summary.json").string());
  EXPECT_TRUE(s.target_path_completed);
  for (const auto& c : metrics::evaluate_success(s, metrics::SuccessCriteria{}))
    EXPECT_TRUE(c.pass) << c.name << ": " << c.measured_text << " (" << c.rule << ")";
}

// This process has no credentials: it sees no participant of the secured world, receives none of
// its samples, and no reader of the world matches its cmd_vel.
TEST(SecuredRun, ParticipantWithoutCredentialsDiscoversAndReceivesNothing) {
  const int domain = test::unique_domain();
  const auto dir = scratch("dir");
  const auto m = world_manifest();
  init(dir, m, domain);
  Launch world(
      {m.string(), "--host", "sim", "--security", dir.string(), "--domain", std::to_string(domain)},
      scratch("run"));
  ASSERT_TRUE(wait_for_output(world, "[sim/world] active (", 60s)) << world.output();
  dds::Participant p(test::loopback(domain));
  dds::Reader<ros_msg::PoseWithCovarianceStamped> pose(p, "rt/r1/pose", test::observer_of("state"));
  dds::Writer<ros_msg::Twist> cmd(p, "rt/r1/cmd_vel", test::profile("command"));
  const dds_entity_t publications =
      dds_create_reader(p.handle(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr);
  const dds_entity_t subscriptions =
      dds_create_reader(p.handle(), DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr);
  ASSERT_GT(publications, 0);
  ASSERT_GT(subscriptions, 0);
  ros_msg::Twist t{};
  t.linear.x = 0.3;
  int poses = 0;
  for (int i = 0; i < 50; ++i) {  // 5 s: discovery on loopback takes well under a second
    cmd.write(t);
    std::this_thread::sleep_for(100ms);
    test::drain(pose, [&](const auto&) { ++poses; });
  }
  EXPECT_EQ(poses, 0);
  EXPECT_EQ(cmd.matched().current_count, 0);
  EXPECT_EQ(pose.matched().current_count, 0);
  // It learns of no writer or reader but its own: the world's topics (discovery is encrypted)
  // stay unknown. (That a participant exists at all is in SPDP, which DDS Security leaves plain.)
  dds_guid_t self{};
  ASSERT_EQ(dds_get_guid(p.handle(), &self), DDS_RETCODE_OK);
  for (const dds_entity_t builtin : {publications, subscriptions}) {
    void* samples[64] = {};
    dds_sample_info_t infos[64];
    const int n = dds_read(builtin, samples, infos, 64, 64);
    ASSERT_GE(n, 1);  // its own writer or reader
    int others = 0;
    std::string names;
    for (int i = 0; i < n; ++i) {
      const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
      if (!infos[i].valid_data || std::memcmp(&e->participant_key, &self, sizeof self) == 0)
        continue;
      ++others;
      names += std::string(e->topic_name) + " ";
    }
    dds_return_loan(builtin, samples, n);
    EXPECT_EQ(others, 0) << names;
  }
  // The world was there all along, and counted no command.
  EXPECT_EQ(world.stop(), 0);
  EXPECT_NE(world.log("sim").find("secured as 'sim'"), std::string::npos);
}

// This process is the operator (read-only credentials): a tool without credentials publishing
// cmd_vel moves nothing; the same command with r1's credentials drives the robot.
TEST(SecuredRun, CmdVelWithoutCredentialsNeverMovesTheRobot) {
  const int domain = test::unique_domain();
  const auto dir = scratch("dir");
  const auto m = world_manifest();
  init(dir, m, domain);
  dds::Participant p(secured(domain, dir, "operator"));
  test::StatusMonitor status(p, "world");
  dds::Reader<ros_msg::PoseWithCovarianceStamped> pose(p, "rt/r1/pose", test::observer_of("state"));
  Launch world(
      {m.string(), "--host", "sim", "--security", dir.string(), "--domain", std::to_string(domain)},
      scratch("run"));
  ASSERT_TRUE(status.wait_for_state(encircle_msg_STATE_ACTIVE, 60s));
  double x0 = NAN, x = NAN;
  auto latest_x = [&] {
    test::drain(pose, [&](const auto& s) { x = s.data.pose.pose.position.x; });
    return x;
  };
  ASSERT_TRUE(test::wait_until([&] { return !std::isnan(latest_x()); },
                               "a pose of r1 (the operator may read it)"));
  x0 = x;
  const std::vector<std::string> pub = {"pub",
                                        "rt/r1/cmd_vel",
                                        "{linear: {x: 0.3}}",
                                        "--type",
                                        "Twist",
                                        "--rate",
                                        "20",
                                        "--count",
                                        "40",
                                        "--wait",
                                        "1",
                                        "-d",
                                        std::to_string(domain)};
  const auto intruder = run(pub);
  std::this_thread::sleep_for(1s);
  EXPECT_EQ(status.poll().counter("commands"), 0)
      << status.last().describe() << "\nintruder: " << intruder.out;
  // The reference pose carries CoSLAM-like white noise, 1 cm per axis, so two single samples
  // differ by 1.4 cm RMS: the old 2 cm bound failed about one run in six. 0.1 m is 7 sigma of
  // that, and 40 commands at 0.3 m/s (2 s) would have moved the robot 0.6 m.
  EXPECT_NEAR(latest_x(), x0, 0.1);
  auto with_r1 = pub;
  with_r1.insert(with_r1.end(), {"--security", dir.string(), "--identity", "r1"});
  const auto robot = run(with_r1);
  EXPECT_EQ(robot.code, 0) << robot.out;
  EXPECT_TRUE(status.wait_for_counter("commands", 10, 10s));
  EXPECT_TRUE(test::wait_until([&] { return std::abs(latest_x() - x0) > 0.1; },
                               "r1 driven by r1's own command"))
      << "x0 " << x0 << " x " << x;
}

// r1 may publish its cmd_vel, not its pose (world_sim's); the operator may publish nothing.
TEST(SecuredRun, PublishingOutsideTheGrantIsRefused) {
  const int domain = test::unique_domain();
  const auto dir = scratch("dir");
  const auto m = world_manifest();
  init(dir, m, domain);
  auto r = run({"pub", "rt/r1/pose", "{}", "--type", "PoseWithCovarianceStamped", "--count", "1",
                "--wait", "0.5", "-d", std::to_string(domain), "--security", dir.string(),
                "--identity", "r1"});
  EXPECT_NE(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("dds_create_writer(rt/r1/pose): Not Allowed By Security"), std::string::npos)
      << r.out;
  r = run({"pub", "rt/r1/cmd_vel", "{}", "--type", "Twist", "--count", "1", "--wait", "0.5", "-d",
           std::to_string(domain), "--security", dir.string(), "--identity", "operator"});
  EXPECT_NE(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("dds_create_writer(rt/r1/cmd_vel): Not Allowed By Security"),
            std::string::npos)
      << r.out;
  // Within its grant it may.
  r = run({"pub", "rt/r1/cmd_vel", "{}", "--type", "Twist", "--count", "1", "--wait", "0.5", "-d",
           std::to_string(domain), "--security", dir.string(), "--identity", "r1"});
  EXPECT_EQ(r.code, 0) << r.out;
}

// ------------------------------------------------------------------------------- refusals
// Cyclone's own checks (a participant created here directly, not through launch's pre-check),
// with the reason in Cyclone's log; and launch refusing the same with its own reason.

TEST(SecurityRefusal, ExpiredCertificate) {
  const int domain = test::unique_domain();
  const auto dir = scratch("dir");
  const auto m = world_manifest();
  init(dir, m, domain);
  const security::KeyAndCert ca{slurp(dir / "ca/identity_ca.key"), slurp(dir / "identity_ca.pem")};
  const auto now = std::chrono::system_clock::now();
  const auto old =
      security::issue_certificate(ca, security::subject_of("r1", "secured-world"),
                                  {now - std::chrono::hours(48), now - std::chrono::hours(1)});
  std::ofstream(dir / "hosts/r1/cert.pem") << old.cert_pem;
  std::ofstream(dir / "hosts/r1/key.pem") << old.key_pem;
  const auto trace = scratch("r1.dds-discovery.log");
  auto o = test::loopback(domain);
  o.extra_config = security::participant_config(dir.string(), "r1", trace.string());
  std::string what;
  try {
    dds::Participant p(o);
  } catch (const std::exception& e) {
    what = e.what();
  }
  EXPECT_NE(what.find("dds_create_participant"), std::string::npos) << what;
  // Cyclone traces the reason (its discovery category, the file participant_config() names).
  EXPECT_NE(slurp(trace).find(
                "Error occurred while validating local permission: Certificate not valid: error: "
                "certificate has expired; subject: /CN=r1/O=encircle/OU=secured-world"),
            std::string::npos)
      << trace;
  // launch checks first and names the reason in the host's log.
  const auto run_dir = scratch("run");
  const auto r = run({"launch", m.string(), "--host", "r1", "--security", dir.string(), "--domain",
                      std::to_string(domain), "--run-dir", run_dir.string()});
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(slurp(run_dir / "logs/r1.log").find("refused: certificate has expired"),
            std::string::npos)
      << slurp(run_dir / "logs/r1.log");
}

TEST(SecurityRefusal, TamperedPermissions) {
  const int domain = test::unique_domain();
  const auto dir = scratch("dir");
  const auto m = world_manifest();
  init(dir, m, domain);
  // r1 grants itself world_sim's pose: one line of the signed text changed.
  const auto p7s = dir / "hosts/r1/permissions.p7s";
  std::string text = slurp(p7s);
  auto pos = text.find("<topic>rt/r1/cmd_vel</topic>");
  ASSERT_NE(pos, std::string::npos) << text;
  text.replace(pos, std::string("<topic>rt/r1/cmd_vel</topic>").size(),
               "<topic>rt/r1/pose</topic>");
  std::ofstream(p7s, std::ios::binary | std::ios::trunc) << text;
  CycloneLog log;
  EXPECT_ANY_THROW(dds::Participant p(secured(domain, dir, "r1")));
  EXPECT_NE(log.text().find("Error occurred while validating local permissions"), std::string::npos)
      << log.text();
  EXPECT_NE(log.text().find("signature failure"), std::string::npos) << log.text();
  // launch's own check says the same before starting.
  const auto run_dir = scratch("run");
  const auto r = run({"launch", m.string(), "--host", "r1", "--security", dir.string(), "--domain",
                      std::to_string(domain), "--run-dir", run_dir.string()});
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(slurp(run_dir / "logs/r1.log").find("permissions.p7s: signature does not verify"),
            std::string::npos)
      << slurp(run_dir / "logs/r1.log");
}

// Credentials of another deployment (its own CAs): the participant starts, but no handshake with
// the secured world completes — it discovers nothing, receives nothing — and whichever side
// checked the other's certificate traced why.
TEST(SecurityRefusal, CertificateOfAnotherCa) {
  const int domain = test::unique_domain();
  const auto dir = scratch("dir"), other = scratch("other");
  const auto m = world_manifest();
  init(dir, m, domain);
  init(other, m, domain);
  Launch world(
      {m.string(), "--host", "sim", "--security", dir.string(), "--domain", std::to_string(domain)},
      scratch("run"));
  ASSERT_TRUE(wait_for_output(world, "[sim/world] active (", 60s)) << world.output();
  const auto trace = scratch("intruder.dds-discovery.log");
  auto o = test::loopback(domain);
  o.extra_config = security::participant_config(other.string(), "operator", trace.string());
  {
    dds::Participant p(o);
    dds::Reader<ros_msg::PoseWithCovarianceStamped> pose(p, "rt/r1/pose",
                                                         test::observer_of("state"));
    int poses = 0;
    for (int i = 0; i < 40; ++i) {
      std::this_thread::sleep_for(100ms);
      test::drain(pose, [&](const auto&) { ++poses; });
    }
    EXPECT_EQ(poses, 0);
    EXPECT_EQ(pose.matched().current_count, 0);
  }
  EXPECT_EQ(world.stop(), 0);
  const std::string both = slurp(trace) + slurp(world.run_dir / "logs/sim.dds-discovery.log");
  EXPECT_NE(both.find("handshake"), std::string::npos);
  EXPECT_NE(both.find("Certificate not valid: error: certificate signature failure"),
            std::string::npos)
      << "no refusal traced in " << trace << " or the world's sim.dds-discovery.log";
}
