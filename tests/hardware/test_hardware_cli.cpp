// The mocap adapter brought up as docs/hardware.md says: `encircle fake natnet` prints its port, a
// manifest's mocap host is launched with --set overriding the port, poses arrive on the topic;
// `encircle pub` publishes a Twist typed from the topic's reader and refuses bad YAML values naming
// the field.
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <regex>
#include <thread>

#include "encircle/dds/convert.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/test/dds_test.hpp"
#include "encircle/test/domain.hpp"

extern char** environ;

using namespace encircle;
using namespace std::chrono_literals;

namespace {

/// A child process whose stdout goes to a file; killed (SIGTERM, then SIGKILL) when destroyed.
class Child {
 public:
  Child(std::vector<std::string> args, const std::string& out_path) : out_(out_path) {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    EXPECT_EQ(posix_spawn(&pid_, argv[0], &fa, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&fa);
  }
  ~Child() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    for (int i = 0; i < 50 && ::waitpid(pid_, nullptr, WNOHANG) == 0; ++i)
      std::this_thread::sleep_for(100ms);
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
  }
  /// Waits (bounded) for the process to end; its exit code, or -1.
  int wait(Duration timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    int status = 0;
    while (std::chrono::steady_clock::now() < end) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(20ms);
    }
    return -1;
  }
  std::string output() const {
    std::ifstream f(out_);
    return {std::istreambuf_iterator<char>(f), {}};
  }

 private:
  pid_t pid_ = -1;
  std::string out_;
};

std::string temp(const std::string& name) {
  return ::testing::TempDir() + "/hw_" + std::to_string(::getpid()) + "_" + name;
}

}  // namespace

TEST(HardwareCli, FakeNatNetAndMocapLaunchedWithSetOverride) {
  const int domain = test::unique_domain();
  Child fake(
      {ENCIRCLE_EXE, "fake", "natnet", "--natnet", "3.1", "--body", "r7", "--duration", "30"},
      temp("fake.out"));
  std::smatch m;
  std::string out;
  for (int i = 0; i < 100 && !std::regex_search(out, m, std::regex(R"(127\.0\.0\.1:(\d+))")); ++i) {
    std::this_thread::sleep_for(50ms);
    out = fake.output();
  }
  ASSERT_TRUE(std::regex_search(out, m, std::regex(R"(127\.0\.0\.1:(\d+))"))) << out;
  const std::string port = m[1];
  const std::string topic = test::unique_topic("r7/pose");
  const std::string manifest = temp("mocap.yaml");
  std::ofstream(manifest) << "system: hw\ndomain: " << domain
                          << "\nhosts:\n  base:\n    components:\n"
                          << "      - type: mocap\n        name: mocap\n        params: "
                             "{command_port: 1, bodies: [r7], topics: ["
                          << topic << "]}\n";
  dds::Participant p(test::loopback(domain));
  dds::Reader<ros_msg::PoseStamped> poses(p, topic, test::keep_all(dds::Reliability::kBestEffort));
  Child host({ENCIRCLE_EXE, "launch", manifest, "--host", "base", "--duration", "20", "--set",
              "base.mocap.command_port=" + port},
             temp("launch.out"));
  ASSERT_TRUE(poses.wait_for_data(15s)) << host.output();
  int n = 0;
  for (const auto& s : poses.take()) {
    // the fake's circle: radius 1 m, on the floor
    EXPECT_NEAR(std::hypot(s.data.pose.position.x, s.data.pose.position.y), 1.0, 1e-4);
    EXPECT_NEAR(s.data.pose.position.z, 0.0, 1e-6);
    ++n;
  }
  EXPECT_GT(n, 0);

  // A --set naming a component the host does not have is refused before anything runs.
  Child bad({ENCIRCLE_EXE, "validate", manifest, "--set", "base.mocapp.command_port=1"},
            temp("bad.out"));
  EXPECT_EQ(bad.wait(20s), 2);
  EXPECT_NE(bad.output().find("host 'base' has no component 'mocapp' (components: mocap)"),
            std::string::npos)
      << bad.output();
}

TEST(HardwareCli, PubTypesFromTheReaderAndNamesBadFields) {
  const int domain = test::unique_domain();
  const std::string topic = test::unique_topic("cmd_vel");
  dds::Participant p(test::loopback(domain));
  // Reliable (pub's writer is): a best-effort reader loses a sample written before it has matched
  // the writer back, which a loaded machine makes likely within pub's 200 ms grace.
  dds::Reader<ros_msg::Twist> r(p, topic, test::keep_all(dds::Reliability::kReliable));
  const std::string d = std::to_string(domain);
  Child pub({ENCIRCLE_EXE, "pub", topic, "{linear: {x: 0.1}, angular: {z: -0.3}}", "--domain", d,
             "--rate", "20", "--count", "3", "--wait", "10"},
            temp("pub.out"));
  EXPECT_EQ(pub.wait(20s), 0) << pub.output();
  std::vector<ros_msg::Twist> got;
  const auto end = std::chrono::steady_clock::now() + 5s;
  while (got.size() < 3 && std::chrono::steady_clock::now() < end) {
    r.wait_for_data(100ms);
    for (const auto& s : r.take()) got.push_back(s.data);
  }
  ASSERT_EQ(got.size(), 3u) << pub.output();
  EXPECT_EQ(got[0].linear.x, 0.1);
  EXPECT_EQ(got[0].angular.z, -0.3);
  EXPECT_EQ(got[0].linear.y, 0.0);

  Child wrong({ENCIRCLE_EXE, "pub", topic, "{linear: {x: fast}}", "--domain", d, "--wait", "5"},
              temp("wrong.out"));
  EXPECT_EQ(wrong.wait(20s), 2);
  EXPECT_NE(wrong.output().find("field linear.x: expected a number, got string \"fast\""),
            std::string::npos)
      << wrong.output();
  Child unknown({ENCIRCLE_EXE, "pub", topic, "{linaer: {x: 1}}", "--domain", d, "--type", "Twist",
                 "--wait", "1"},
                temp("unknown.out"));
  EXPECT_EQ(unknown.wait(20s), 2);
  EXPECT_NE(unknown.output().find("field linaer: no such field"), std::string::npos)
      << unknown.output();
}
