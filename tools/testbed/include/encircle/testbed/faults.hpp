#pragma once
/// @file
/// Per-link faults of the netns testbed (docs/network.md, "Faults"): what a faults file says, and
/// the state of a link at a given time of the run. Loading validates the whole file and reports
/// every problem with file:line (the manifest's diagnostics style); unknown keys are refused.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "encircle/core/time.hpp"

namespace encircle::testbed {

/// Which packets of a host's link a fault acts on, seen from the host.
enum class Direction { kBoth, kEgress, kIngress };

/// Loss that switches on for `on`, off for `off`, on again ... from `start` (a WiFi fade).
struct Burst {
  double loss = 1.0;  ///< fraction dropped while on, (0, 1]
  Duration on{0};
  Duration off{0};
  Duration start{0};
};

/// The link down (every packet in both directions dropped) in [at, at + duration).
struct Cut {
  Duration at{0};
  Duration duration{0};
};

/// The faults of one host's link to the LAN.
struct LinkFaults {
  double loss = 0;  ///< random loss, fraction in [0, 1)
  Direction direction = Direction::kBoth;
  std::optional<Burst> burst;  ///< while on, its loss replaces `loss`
  double bandwidth_mbit = 0;   ///< cap per direction, Mbit/s; 0: none
  /// Bytes let through at once on top of what nftables' limit already allows: its bucket holds
  /// one second of the rate (nft_limit's tokens_max = rate + burst per unit of one second).
  double bandwidth_burst_kbytes = 0;
  std::vector<Cut> cuts;
  int line = 0;  ///< where the link was defined in the file
};

/// What a link does at one instant of the run: the inputs of its nftables rules.
struct LinkState {
  bool cut = false;
  int loss_permille = 0;  ///< 0..1000 (numgen random mod 1000 < N)
  bool operator==(const LinkState&) const = default;
};

/// A host's process killed (SIGKILL, as a crash or a power cut would) `kill_at` after the run's
/// start and, with restart_after, started again that long after the kill (issue 13: dropout and
/// rejoin). `encircle launch --all` plays it; a host the plan kills does not end the run.
struct ProcessFault {
  Duration kill_at{0};
  std::optional<Duration> restart_after;  ///< nullopt: it stays dead
  int line = 0;                           ///< where it was defined in the file
};

struct FaultPlan {
  std::string file;                               ///< where it was loaded from
  std::map<std::string, LinkFaults> links;        ///< by host; hosts not listed are clean
  std::map<std::string, ProcessFault> processes;  ///< by host (`hosts:`); not "*"
  /// The link faults of `host` (the host's own entry, else the "*" entry, else none).
  const LinkFaults* link(const std::string& host) const;
  bool empty() const { return links.empty() && processes.empty(); }
};

/// The state of a link `t` after the run's start.
LinkState state_at(const LinkFaults& f, Duration t);
/// The next instant after `t` at which state_at may change; nullopt when it never does again.
std::optional<Duration> next_change(const LinkFaults& f, Duration t);

/// Loads and validates a faults file against the manifest's host names; throws
/// runtime::ConfigurationError listing every problem.
FaultPlan load_faults(const std::string& path, const std::vector<std::string>& hosts);
FaultPlan load_faults_string(const std::string& text, const std::string& origin,
                             const std::vector<std::string>& hosts);
/// The faults of a manifest's own `network:` section (the same `links` and `hosts` as a faults
/// file), validated with the manifest's file:line; an empty plan when it has none. Throws
/// runtime::ConfigurationError listing every problem.
FaultPlan load_manifest_faults(const std::string& manifest_path,
                               const std::vector<std::string>& hosts);

}  // namespace encircle::testbed
