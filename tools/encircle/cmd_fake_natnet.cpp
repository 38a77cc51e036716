// encircle fake natnet: a NatNet server on 127.0.0.1 (prints its port) streaming rigid bodies like
// Motive, for tests and for bringing up `mocap` without a motion-capture system. Bodies follow the
// simulated world (world_sim's rt/sim/ground_truth: robots by name, "target" for the target) or a
// scripted circle.
#include <csignal>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

#include "cli.hpp"
#include "encircle/dds/convert.hpp"
#include "encircle/dds/eigen.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/reader.hpp"
#include "encircle/natnet_fake/fake_server.hpp"

namespace {

namespace nn = encircle::mocap::natnet;
using encircle::natnet_fake::BodyState;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) {
  g_stop = 1;
}

struct Args {
  encircle::cli::DomainArgs dom;
  std::string version = "4.1";
  int port = 0;
  std::vector<std::string> bodies{"r1"};
  double rate_hz = 120.0;
  std::string source = "circle";
  std::string truth_topic = "rt/sim/ground_truth";
  double radius_m = 1.0;
  double speed_mps = 0.3;
  std::string up = "y";
  double latency_ms = 3.0;
  double duration_s = 0.0;
};

std::optional<nn::Version> parse_version(const std::string& s) {
  int major = 0, minor = 0;
  char dot = 0;
  std::istringstream in(s);
  if (!(in >> major >> dot >> minor) || dot != '.' || !in.eof()) return std::nullopt;
  nn::Version v{static_cast<std::uint8_t>(major), static_cast<std::uint8_t>(minor), 0, 0};
  if (!v.supported()) return std::nullopt;
  return v;
}

Eigen::Isometry3d planar(double x, double y, double yaw) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, 0.0);
  return T;
}

int run(const Args& a) {
  const auto version = parse_version(a.version);
  if (!version) {
    std::cerr << "fake natnet: --natnet " << a.version << ": give 3.0, 3.1, 4.0 or 4.1\n";
    return 2;
  }
  encircle::natnet_fake::FakeServerOptions so;
  so.port = static_cast<std::uint16_t>(a.port);
  so.version = *version;
  so.up_axis = a.up == "z" ? encircle::mocap::UpAxis::kZ : encircle::mocap::UpAxis::kY;
  so.exposure_to_transmit = encircle::seconds_to_duration(a.latency_ms * 1e-3);
  std::vector<nn::RigidBodyDescription> bodies;
  for (std::size_t i = 0; i < a.bodies.size(); ++i) {
    bodies.push_back({a.bodies[i], static_cast<std::int32_t>(i + 1), -1, {}});
  }
  encircle::natnet_fake::FakeNatNetServer server(so, bodies);

  std::unique_ptr<encircle::dds::Participant> participant;
  std::unique_ptr<encircle::dds::Reader<encircle::msg::GroundTruth>> truth;
  if (a.source == "truth") {
    participant =
        std::make_unique<encircle::dds::Participant>(encircle::cli::tool_participant(a.dom));
    encircle::dds::QosProfile q;  // best effort keep last 1: matches world_sim's writer
    truth = std::make_unique<encircle::dds::Reader<encircle::msg::GroundTruth>>(*participant,
                                                                                a.truth_topic, q);
  }
  std::cout << "fake natnet: NatNet " << version->str() << " on 127.0.0.1:" << server.port()
            << " (";
  for (const auto& b : bodies) std::cout << (b.id > 1 ? ", " : "") << b.name << "=" << b.id;
  std::cout << "), " << a.rate_hz << " Hz, source " << a.source << std::endl;

  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const auto t0 = std::chrono::steady_clock::now();
  const auto period = encircle::seconds_to_duration(1.0 / a.rate_hz);
  std::map<std::string, Eigen::Isometry3d> latest;  // truth by body name
  std::int64_t k = 0;
  while (!g_stop) {
    const auto elapsed = std::chrono::steady_clock::now() - t0;
    if (a.duration_s > 0 && encircle::to_seconds(elapsed) >= a.duration_s) break;
    server.serve(std::chrono::milliseconds(1));
    if (truth) {
      for (const auto& s : truth->take()) {
        for (const auto& r : encircle::dds::as_span(s.data.robots)) {
          latest[std::string(encircle::dds::view(r.name))] = encircle::dds::to_eigen(r.pose);
        }
        latest["target"] = encircle::dds::to_eigen(s.data.target_pose);
      }
    }
    if (elapsed < k * period) continue;
    const double t = encircle::to_seconds(elapsed);
    std::vector<BodyState> states;
    for (std::size_t i = 0; i < bodies.size(); ++i) {
      BodyState st;
      st.id = bodies[i].id;
      if (truth) {
        if (auto it = latest.find(bodies[i].name); it != latest.end()) st.T_world_body = it->second;
      } else {
        // body i on a circle, phases spread evenly, heading along the circle (CCW)
        const double phase =
            a.speed_mps / a.radius_m * t + 2.0 * M_PI * static_cast<double>(i) / bodies.size();
        st.T_world_body =
            planar(a.radius_m * std::cos(phase), a.radius_m * std::sin(phase), phase + M_PI / 2);
      }
      states.push_back(st);
    }
    server.send_frame(states, elapsed);
    ++k;
  }
  const auto& st = server.stats();
  std::cout << "fake natnet: " << st.frames_sent << " frames, " << st.connects << " connects, "
            << st.violations << " protocol violations";
  for (const auto& [reason, n] : st.violation_reasons)
    std::cout << " [" << reason << ": " << n << "]";
  std::cout << std::endl;
  return 0;
}

void setup(CLI::App& root, int& exit_code) {
  auto* cmd = encircle::cli::fake_command(root)->add_subcommand(
      "natnet",
      "NatNet (OptiTrack Motive) server on 127.0.0.1 streaming rigid bodies; prints its port");
  auto a = std::make_shared<Args>();
  a->dom.add(cmd);
  cmd->add_option("--natnet", a->version, "NatNet version to speak: 3.0, 3.1, 4.0 or 4.1")
      ->capture_default_str();
  cmd->add_option("--port", a->port, "command port (0: a free one)")->check(CLI::Range(0, 65535));
  cmd->add_option("--body", a->bodies, "rigid-body name (repeat; ids 1, 2, ... in order)")
      ->capture_default_str();
  cmd->add_option("--rate", a->rate_hz, "frames per second")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  cmd->add_option("--source", a->source,
                  "truth: bodies follow world_sim's ground truth; circle: scripted")
      ->check(CLI::IsMember({"truth", "circle"}))
      ->capture_default_str();
  cmd->add_option("--truth-topic", a->truth_topic, "ground truth topic (--source truth)")
      ->capture_default_str();
  cmd->add_option("--radius", a->radius_m, "circle radius (m)")->check(CLI::PositiveNumber);
  cmd->add_option("--speed", a->speed_mps, "speed along the circle (m/s)");
  cmd->add_option("--up", a->up, "up axis of the stream (Motive default y)")
      ->check(CLI::IsMember({"y", "z"}));
  cmd->add_option("--latency-ms", a->latency_ms, "exposure-to-transmit latency in the stamps (ms)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--duration", a->duration_s,
                  "stop after this many seconds (0: until SIGINT/SIGTERM)");
  cmd->callback([a, &exit_code] { exit_code = run(*a); });
}
ENCIRCLE_CLI_COMMAND(setup)
}  // namespace
