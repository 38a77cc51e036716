#pragma once
/// @file
/// Deployment manifests: system name, DDS domain, Cyclone config, QoS profile file, clock, and
/// hosts -> components (type, instance name, parameters, topic remaps, QoS overrides). A manifest
/// is validated whole before anything is created; every problem is reported with file:line.
#include <any>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/dds/qos.hpp"
#include "encircle/dds/qos_profiles.hpp"
#include "encircle/runtime/clock.hpp"
#include "encircle/runtime/diagnostic.hpp"
#include "encircle/runtime/params.hpp"
#include "encircle/runtime/ports.hpp"
#include "encircle/runtime/registry.hpp"

namespace encircle::runtime {

struct ComponentSpec {
  std::string type;
  std::string name;
  ParamNode params;                          ///< kMap (possibly empty)
  std::map<std::string, std::string> remap;  ///< port -> topic
  std::map<std::string, std::string> qos;    ///< port -> profile name
  std::string file;
  int line = 0;
};

struct HostSpec {
  std::string name;
  std::vector<ComponentSpec> components;
  int line = 0;
};

struct ClockSpec {
  ClockMode mode = ClockMode::kWall;
  Duration step = std::chrono::milliseconds(10);  ///< lockstep tick
  double rate = 0.0;               ///< lockstep pace: 0 = as fast as possible, 1 = real time
  std::string master;              ///< host that drives the clock (lockstep)
  Duration tick_timeout = std::chrono::seconds(60);   ///< wall time a tick may take before the run fails
  Duration join_timeout = std::chrono::seconds(60);   ///< wall time for every host to join
  Duration wall_offset{0};         ///< wall mode: offset added to this host's clock (NTP correction)
  /// Lockstep: hosts the clock master drops when they leave, the run going on without them (any
  /// other host leaving ends the run). Never the master's host. Manifest key clock.may_leave.
  std::set<std::string> may_leave;
  /// Lockstep: simulation time at which a host leaves by itself after its tick — a deterministic
  /// dropout (issue 13). Each host here is in may_leave. Manifest key clock.leave_at.
  std::map<std::string, Duration> leave_at;
  /// Lockstep peer mode (docs/architecture.md, "Time"): every host also reads every host's acks
  /// and starts a tick as soon as the last ack of the previous one is in, instead of waiting for
  /// the master's tick — the same ticks. Unset (the default): on when the deployment has one host
  /// (its own ack starts its next tick: no hand-over to the master's thread), off otherwise (on
  /// the 2-vCPU machine of docs/results.md the acks to every host cost more than the hop they
  /// save). Manifest key clock.peer_acks.
  std::optional<bool> peer_acks;
  /// Lockstep lookahead (docs/architecture.md, "Time"): every host reads every host's acks and
  /// runs tick j as soon as every host it reads from has finished tick j-1 or cannot write before
  /// tick j (and no host can end the run before it), from the hosts' next due timers and what
  /// their callbacks declare (Delivery::kNoWrite, never_requests_stop) — the same ticks, fewer
  /// round trips. Only unpaced (rate 0) and when every host's acks reach every host. Unset (the
  /// default): on unless clock.peer_acks is false. Manifest key clock.lookahead.
  std::optional<bool> lookahead;
};

struct Manifest {
  std::string file;                ///< path as given
  std::string system;
  int domain = 0;
  std::string dds_config;          ///< resolved path of the Cyclone config
  std::string qos_profiles;        ///< resolved path of the QoS profile file
  std::string extra_dds_config;    ///< XML appended to the Cyclone config (e.g. loss emulation)
  ClockSpec clock;
  std::vector<HostSpec> hosts;
  const HostSpec* host(const std::string& name) const;
};

/// Parses the manifest structure; throws ConfigurationError with every structural problem.
Manifest load_manifest(const std::string& path);
Manifest load_manifest_string(const std::string& yaml_text, const std::string& origin);

/// A port after remaps and QoS overrides.
struct ResolvedPort {
  std::string host, component, port, topic, profile;
  PortDirection direction;
  const dds_topic_descriptor_t* descriptor;
  dds::QosProfile qos;
  std::string file;
  int line;
};

struct ResolvedComponent {
  const ComponentSpec* spec;
  const ComponentType* type;
  std::any options;
  std::vector<ResolvedPort> ports;
};

/// A manifest that passed validation: options parsed, ports resolved, QoS checked.
struct Deployment {
  Manifest manifest;
  dds::QosProfileSet profiles;
  std::map<std::string, std::vector<ResolvedComponent>> components;  ///< host -> components
  std::vector<Diagnostic> warnings;  ///< e.g. a reader with no writer in the deployment
  /// Number of endpoints of the opposite direction on the same topic across the deployment.
  int expected_matches(const ResolvedPort& p) const;
  std::vector<const ResolvedPort*> all_ports() const;
};

/// Validates everything (component types, parameters, remaps, QoS profiles and the
/// compatibility of every writer/reader pair, topic type consistency, clock master); throws
/// ConfigurationError listing all problems, each with file:line.
Deployment validate(Manifest manifest, const Registry& registry);

/// qos/profiles.yaml beside the default Cyclone config (share/encircle/qos or the source tree).
std::string default_qos_profiles_path();

/// Lockstep runs force RELIABLE + KEEP_ALL on every endpoint and drop deadline/lifespan (which
/// Cyclone evaluates on the wall clock); the executor enforces history depth and visibility in
/// simulation time. Both sides of every pair are transformed alike, so compatibility is kept.
dds::QosProfile lockstep_qos(const dds::QosProfile& p);

}  // namespace encircle::runtime
