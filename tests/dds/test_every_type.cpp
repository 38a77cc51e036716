// Every IDL type round-trips through another process: a random sample of each type (filled by
// the introspection tests' C-sample filler from the IDL, serialized by Cyclone) is written,
// echoed by a peer process and must come back byte for byte.
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>

#include <random>

#include "c_sample.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/serialized.hpp"
#include "encircle/introspection/type_registry.hpp"
#include "encircle/test/dds_test.hpp"

extern char** environ;

using namespace encircle;
using namespace std::chrono_literals;

namespace {
/// The sample's CDR without the trailing padding that the encapsulation options announce (Cyclone
/// pads serialized data to 4 bytes on the wire and says so in the options' low two bits).
std::vector<std::uint8_t> unpadded(std::vector<std::uint8_t> b) {
  if (b.size() < 4) return b;
  const std::size_t pad = b[3] & 0x3u;
  b.resize(b.size() - std::min(pad, b.size() - 4));
  b[2] = b[3] = 0;
  return b;
}
}  // namespace

TEST(CrossProcess, EveryIdlTypeRoundTripsThroughAnotherProcess) {
  const int domain = test::unique_domain();
  const std::string config = std::string(ENCIRCLE_SOURCE_DIR) + "/qos/cyclonedds-loopback.xml";
  const std::string prefix = test::unique_topic("every");
  const auto registry = introspection::TypeRegistry::from_paths({std::string(ENCIRCLE_SOURCE_DIR) + "/idl"});
  const auto types = dds::all_type_names();
  ASSERT_GE(types.size(), 30u);

  std::vector<std::string> args = {DDS_TEST_PEER, "echo-all", std::to_string(domain), config, prefix};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, DDS_TEST_PEER, nullptr, nullptr, argv.data(), environ), 0);

  dds::Participant p(test::loopback(domain));
  dds::QosProfile q;
  q.reliability = dds::Reliability::kReliable;
  q.max_blocking_time = 5s;
  q.history = dds::HistoryKind::kKeepAll;
  std::mt19937 rng(2024);
  std::vector<std::vector<std::uint8_t>> sent;
  std::vector<std::unique_ptr<dds::SerializedWriter>> writers;
  std::vector<std::unique_ptr<dds::SerializedReader>> readers;
  for (std::size_t i = 0; i < types.size(); ++i) {
    const std::string base = prefix + "/" + std::to_string(i);
    readers.push_back(std::make_unique<dds::SerializedReader>(p, base + "/out", types[i], q));
    writers.push_back(std::make_unique<dds::SerializedWriter>(p, base + "/in", types[i], q));
    introspection::testing::CSample sample(registry.at(types[i]), rng);
    sent.push_back(introspection::testing::cyclone_serialize(*dds::descriptor_by_type_name(types[i]), sample.data()));
  }
  for (std::size_t i = 0; i < types.size(); ++i) {
    ASSERT_TRUE(writers[i]->core().wait_for_readers(1, 30s)) << types[i];
    ASSERT_TRUE(readers[i]->core().wait_for_writers(1, 30s)) << types[i];
    writers[i]->write(sent[i]);
  }
  std::vector<std::vector<std::uint8_t>> got(types.size());
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  std::size_t n = 0;
  while (n < types.size() && std::chrono::steady_clock::now() < deadline) {
    for (std::size_t i = 0; i < types.size(); ++i) {
      if (!got[i].empty()) continue;
      for (auto& s : readers[i]->take()) {
        got[i] = std::move(s.bytes);
        ++n;
      }
    }
    std::this_thread::sleep_for(2ms);
  }
  int st = 0;
  waitpid(pid, &st, 0);
  EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0);
  for (std::size_t i = 0; i < types.size(); ++i) {
    ASSERT_FALSE(got[i].empty()) << types[i] << " did not come back";
    EXPECT_EQ(unpadded(got[i]), unpadded(sent[i])) << types[i];
  }
}
