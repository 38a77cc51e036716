// Command-to-serial latency of pan_servo: a PanCommand written by another participant on loopback
// DDS → the adapter's callback → Set Target bytes read by the fake Maestro on the pty. Prints
// p50/p99/max over N commands with alternating angles. Usage: bench_pan_servo [N=400]
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

#include "encircle/bench/command_latency.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/participant.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/pan_servo/fake_maestro.hpp"
#include "encircle/runtime/container.hpp"
#include "encircle/runtime/manifest.hpp"
#include "encircle/runtime/registry.hpp"
#include "encircle/test/domain.hpp"

void encircle_register_component_pan_servo(encircle::runtime::Registry&);

using namespace encircle;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 400;
  const std::string link = "/tmp/encircle_bench_maestro_" + std::to_string(::getpid());
  pan_servo::FakeMaestroOptions fo;
  fo.link_path = link;
  pan_servo::FakeMaestro fake(fo);
  bench::ArrivalLog arrivals;
  fake.set_target_listener([&](int, int, Clock::time_point t) { arrivals.add(t); });
  runtime::Registry reg;
  encircle_register_component_pan_servo(reg);
  const test::DomainLease lease = test::acquire_domain();
  const std::string cfg = std::string(ENCIRCLE_SOURCE_DIR) + "/qos/cyclonedds-loopback.xml";
  auto dep = runtime::validate(
      runtime::load_manifest_string("system: bench\ndomain: " + std::to_string(lease.id()) +
                                        "\ndds_config: " + cfg +
                                        "\nhosts:\n  robot:\n    components:\n"
                                        "      - type: pan_servo\n        params: {robot: rb, "
                                        "device: " +
                                        link + "}\n",
                                    "bench.yaml"),
      reg);
  runtime::RunOptions ro;
  ro.install_signal_handlers = false;
  ro.duration = std::chrono::seconds(120);
  runtime::Container container(dep, "robot", ro);
  std::thread host([&] { container.run(); });
  dds::ParticipantOptions po;
  po.domain_id = static_cast<dds_domainid_t>(lease.id());
  po.cyclone_config = cfg;
  dds::Participant p(po);
  dds::QosProfile q;  // qos/profiles.yaml `command`
  q.reliability = dds::Reliability::kBestEffort;
  q.depth = 1;
  q.deadline = 500ms;
  q.lifespan = 300ms;
  dds::Writer<msg::PanCommand> cmd(p, "rt/rb/pan/command", q);
  cmd.wait_for_readers(1, 10s);
  std::this_thread::sleep_for(1s);  // the adapter opens the pty and sets the channel's limits
  const std::vector<double> lat_ms = bench::command_latencies_ms(
      n,
      [&](int i) {
        msg::PanCommand c{};
        c.angle_rad = (i % 2 == 0) ? 0.1 : 0.2;
        cmd.write(c);
      },
      arrivals);
  container.stop("bench done");
  host.join();
  std::printf(
      "pan_servo command-to-serial latency (PanCommand on loopback DDS -> Set Target read by the "
      "fake Maestro on the pty)\n");
  std::printf("machine: %s\n", bench::machine_line().c_str());
  bench::print_latencies(n, lat_ms);
  std::printf(
      "baseline: bench_create_base (the same path, cmd_vel -> Drive Direct); the fake's thread "
      "wakes on the first byte (poll on the pty), so this is DDS + executor + write + pty\n");
  return lat_ms.size() == static_cast<std::size_t>(n) ? 0 : 1;
}
