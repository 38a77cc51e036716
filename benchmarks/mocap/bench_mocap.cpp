// NatNet packet -> published pose latency of the mocap component on loopback: a FakeNatNetServer
// thread sends FRAMEOFDATA (NatNet 4.1, one rigid body) at a fixed rate; the mocap component (in a
// runtime::Container, as deployed) parses it, converts and publishes PoseStamped; a DDS reader in
// this process takes the poses. Latency = wall time the reader got pose k - wall time the server
// handed frame k to sendto(). Frame k is recognised by the body's x = k mm.
// Baseline to compare against: the 8.3 ms frame period of Motive at 120 Hz.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include "bench_common.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/natnet_fake/fake_server.hpp"
#include "encircle/runtime/container.hpp"
#include "encircle/runtime/registry.hpp"
#include "encircle/test/domain.hpp"

void encircle_register_component_mocap(encircle::runtime::Registry&);

using namespace encircle;
using namespace std::chrono_literals;

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::atoi(argv[1]) : 2000;
  const double rate_hz = argc > 2 ? std::atof(argv[2]) : 120.0;
  // A domain no test or other run holds (the tests' lock files), as bench_pan_servo does.
  const test::DomainLease lease = test::acquire_domain();
  const int domain = lease.id();
  runtime::Registry reg;
  encircle_register_component_mocap(reg);

  natnet_fake::FakeServerOptions so;
  so.version = {4, 1, 0, 0};
  natnet_fake::FakeNatNetServer server(so, {{"bench", 1, -1, {}}});
  const std::string manifest =
      "system: bench\ndomain: " + std::to_string(domain) + "\ndds_config: " + ENCIRCLE_SOURCE_DIR +
      "/qos/cyclonedds-loopback.xml\nhosts:\n  h:\n    components:\n      - type: mocap\n        "
      "params: "
      "{command_port: " +
      std::to_string(server.port()) + ", bodies: [bench], connect_retry_s: 0.05}\n";
  auto dep = runtime::validate(runtime::load_manifest_string(manifest, "bench.yaml"), reg);
  runtime::RunOptions ro;
  ro.install_signal_handlers = false;
  ro.duration = std::chrono::seconds(600);
  ro.run_dir = "/tmp";
  runtime::Container container(dep, "h", ro);
  std::thread host([&] { container.run(); });

  dds::ParticipantOptions po;
  po.domain_id = domain;
  po.cyclone_config = std::string(ENCIRCLE_SOURCE_DIR) + "/qos/cyclonedds-loopback.xml";
  dds::Participant p(po);
  dds::QosProfile q;
  q.history = dds::HistoryKind::kKeepAll;
  dds::Reader<ros_msg::PoseStamped> reader(p, "rt/bench/pose", q);

  std::vector<std::int64_t> sent(static_cast<std::size_t>(frames), 0),
      got(static_cast<std::size_t>(frames), 0);
  std::atomic<bool> done{false};
  std::thread sender([&] {
    // connect first (the client's CONNECT and MODELDEF request), then stream
    const auto until = std::chrono::steady_clock::now() + 5s;
    while (server.stats().modeldef_requests == 0 && std::chrono::steady_clock::now() < until)
      server.serve(1ms);
    for (int w = 0; w < 50; ++w) server.serve(1ms);
    const auto t0 = std::chrono::steady_clock::now();
    const auto period = seconds_to_duration(1.0 / rate_hz);
    for (int k = 0; k < frames; ++k) {
      std::this_thread::sleep_until(t0 + k * period);
      server.serve(0ms);
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.translation() = Eigen::Vector3d(0.001 * k, 0, 0);
      sent[static_cast<std::size_t>(k)] = runtime::wall_now().ns;
      server.send_frame({{1, T}}, std::chrono::steady_clock::now() - t0);
    }
    done = true;
  });
  int received = 0;
  const auto deadline =
      std::chrono::steady_clock::now() + seconds_to_duration(frames / rate_hz + 10.0);
  while (received < frames && std::chrono::steady_clock::now() < deadline) {
    reader.wait_for_data(20ms);
    for (const auto& s : reader.take()) {
      const Time now = runtime::wall_now();
      const long k = std::lround(s.data.pose.position.x * 1000.0);
      if (k >= 0 && k < frames && got[static_cast<std::size_t>(k)] == 0) {
        got[static_cast<std::size_t>(k)] = now.ns;
        ++received;
      }
    }
    if (done && received >= frames) break;
  }
  sender.join();
  container.stop("benchmark done");
  host.join();

  std::vector<double> lat_us;
  for (int k = 0; k < frames; ++k) {
    if (got[static_cast<std::size_t>(k)] != 0) {
      lat_us.push_back(static_cast<double>(got[static_cast<std::size_t>(k)] -
                                           sent[static_cast<std::size_t>(k)]) *
                       1e-3);
    }
  }
  std::printf(
      "bench_mocap: NatNet 4.1 packet -> PoseStamped on loopback, %d frames at %.0f Hz, 1 body\n",
      frames, rate_hz);
  std::printf("machine: %s (shared; other builds may run)\n", bench::machine_description().c_str());
  if (lat_us.empty()) {
    std::printf("no pose received\n");
    return 1;
  }
  std::printf("delivered %zu / %d\n", lat_us.size(), frames);
  std::printf(
      "latency us: p50 %.0f  p90 %.0f  p99 %.0f  max %.0f  (baseline: Motive frame period at 120 "
      "Hz = "
      "8333 us)\n",
      bench::percentile(lat_us, 0.5), bench::percentile(lat_us, 0.9),
      bench::percentile(lat_us, 0.99), bench::percentile(lat_us, 1.0));
  return 0;
}
