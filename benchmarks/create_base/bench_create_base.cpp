// Command-to-serial latency of create_base: a cmd_vel sample written by another participant on
// loopback DDS → the adapter's callback → Drive Direct bytes read by the fake robot on the pty.
// Prints p50/p99/max over N commands with alternating speeds (so every command changes the
// wheels and is sent), then the watchdog: K times, commands at 20 Hz for 0.3 s then silence,
// the time from the last command to the zero Drive Direct (bound: command_timeout_s 0.5 s + one
// 15 ms serial period). Usage: bench_create_base [N=400] [model=create2] [K=20]
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <thread>
#include <vector>

#include "encircle/bench/command_latency.hpp"
#include "encircle/create_base/fake_create.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/participant.hpp"
#include "encircle/dds/writer.hpp"
#include "encircle/runtime/container.hpp"
#include "encircle/runtime/manifest.hpp"
#include "encircle/runtime/registry.hpp"
#include "encircle/test/domain.hpp"

void encircle_register_component_create_base(encircle::runtime::Registry&);

using namespace encircle;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv) {
  const int n = argc > 1 ? std::atoi(argv[1]) : 400;
  const std::string model = argc > 2 ? argv[2] : "create2";
  const int k_watchdog = argc > 3 ? std::atoi(argv[3]) : 20;
  const std::string link = "/tmp/encircle_bench_create_" + std::to_string(::getpid());
  create_base::FakeCreate fake({create_base::oi::model_from_string(model), link, 2000, 2600});
  bench::ArrivalLog arrivals, zeros;
  fake.set_drive_listener([&](const create_base::WheelSpeeds& w, Clock::time_point t) {
    (w.is_zero() ? zeros : arrivals).add(t);
  });
  runtime::Registry reg;
  encircle_register_component_create_base(reg);
  // A domain no test or other run holds (the tests' lock files): the tests use rt/rb/cmd_vel too.
  const test::DomainLease lease = test::acquire_domain();
  const int domain = lease.id();
  const std::string cfg = std::string(ENCIRCLE_SOURCE_DIR) + "/qos/cyclonedds-loopback.xml";
  auto dep = runtime::validate(
      runtime::load_manifest_string("system: bench\ndomain: " + std::to_string(domain) +
                                        "\ndds_config: " + cfg +
                                        "\nhosts:\n  robot:\n    components:\n"
                                        "      - type: create_base\n        params: {robot: rb, "
                                        "device: " +
                                        link + ", model: " + model + "}\n",
                                    "bench.yaml"),
      reg);
  runtime::RunOptions ro;
  ro.install_signal_handlers = false;
  ro.duration = std::chrono::seconds(120);
  runtime::Container container(dep, "robot", ro);
  std::thread host([&] { container.run(); });
  dds::ParticipantOptions po;
  po.domain_id = static_cast<dds_domainid_t>(domain);
  po.cyclone_config = cfg;
  dds::Participant p(po);
  dds::QosProfile q;  // qos/profiles.yaml `command`
  q.reliability = dds::Reliability::kBestEffort;
  q.depth = 1;
  q.deadline = 500ms;
  q.lifespan = 300ms;
  dds::Writer<ros_msg::Twist> cmd(p, "rt/rb/cmd_vel", q);
  cmd.wait_for_readers(1, 10s);
  std::this_thread::sleep_for(1s);  // the adapter opens the pty, the robot reaches Safe and streams
  const std::vector<double> lat_ms = bench::command_latencies_ms(
      n,
      [&](int i) {
        ros_msg::Twist t{};
        t.linear.x = (i % 2 == 0) ? 0.1 : 0.2;
        cmd.write(t);
      },
      arrivals);
  // The watchdog: silence after a burst of commands, zero Drive Direct expected 0.5 s later.
  std::this_thread::sleep_for(600ms);
  std::vector<double> stop_s;
  for (int k = 0; k < k_watchdog; ++k) {
    Clock::time_point last{};
    for (int i = 0; i < 6; ++i) {
      ros_msg::Twist t{};
      t.linear.x = 0.1 + 0.01 * (i % 2);
      cmd.write(t);
      last = Clock::now();
      std::this_thread::sleep_for(50ms);
    }
    const std::size_t zeros_before = zeros.size();
    Clock::time_point zero{};
    while (Clock::now() - last < 2s && !zeros.first_after(zeros_before, last, zero))
      std::this_thread::sleep_for(1ms);
    if (zero != Clock::time_point{})
      stop_s.push_back(std::chrono::duration<double>(zero - last).count());
    std::this_thread::sleep_for(100ms);
  }
  container.stop("bench done");
  host.join();
  std::sort(stop_s.begin(), stop_s.end());
  std::printf(
      "create_base command-to-serial latency (%s, cmd_vel on loopback DDS -> Drive Direct read by "
      "the fake on the pty)\n",
      model.c_str());
  std::printf("machine: %s\n", bench::machine_line().c_str());
  bench::print_latencies(n, lat_ms);
  std::printf(
      "baseline: none before (first measurement); the fake's thread wakes on the first byte "
      "(poll on the pty), so this is DDS + executor + write + pty\n");
  std::printf(
      "watchdog: %d bursts, zero Drive Direct after the last command min %.3f s, p50 %.3f s, max "
      "%.3f s (rule: 0.5 s on the receive clock + one 15 ms serial period = 0.515 s)\n",
      k_watchdog, stop_s.empty() ? 0.0 : stop_s.front(),
      stop_s.empty() ? 0.0 : stop_s[stop_s.size() / 2], stop_s.empty() ? 0.0 : stop_s.back());
  return lat_ms.size() == static_cast<std::size_t>(n) &&
                 stop_s.size() == static_cast<std::size_t>(k_watchdog)
             ? 0
             : 1;
}
