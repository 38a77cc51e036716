#pragma once
/// @file
/// The multi-host testbed on one machine (docs/network.md): every host of a deployment in a Linux
/// network namespace of its own, linked by a veth pair to a bridge that lives in a further
/// namespace, so that DDS sees separate machines on a LAN (own interfaces, discovery, multicast).
///
///   enc-<pid>-<n>            the LAN: bridge br0, one port p<i> per host (no address)
///   enc-<pid>-<n>-<host>     a host: lo, eth0 = 198.18.0.<10 + i>/24, no default route
///
/// Nothing is created in the machine's own namespace and nothing is routed to its interfaces:
/// the namespaces hold only the /24 of the LAN (198.18.0.0/15 is the benchmarking range, RFC
/// 2544). Faults are nftables rules in the LAN's namespace (table bridge encircle), per host on
/// its bridge port: what the host sends and what it is sent, dropped silently as a radio loses a
/// frame. The destructor deletes every namespace it made (the veths and the bridge go with
/// them); sweep_stale() removes what a killed run (SIGKILL) left behind.
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "encircle/testbed/faults.hpp"

namespace encircle::testbed {

/// A command that could not be run or failed; what() has the command and its output.
class TestbedError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CommandResult {
  int exit_code = -1;  ///< 128 + signal when killed
  std::string output;  ///< stdout and stderr together
};
/// Runs argv[0] (looked up in PATH, stdin /dev/null) and waits for it.
CommandResult run_command(const std::vector<std::string>& argv);
/// The same, throwing TestbedError (command and output) when it does not exit 0.
std::string run_checked(const std::vector<std::string>& argv);

/// True when this process may create network namespaces (CAP_NET_ADMIN and CAP_SYS_ADMIN in
/// its effective set, as root has).
bool have_netns_privileges();
/// The error for a caller without them.
inline constexpr const char* kNeedsRoot =
    "needs root (CAP_NET_ADMIN and CAP_SYS_ADMIN) to create network namespaces: run as root or "
    "with sudo";

/// Every network namespace of the machine (`ip netns list`, names only).
std::vector<std::string> list_namespaces();

/// Deletes the namespaces named enc-<pid>[-...] whose process <pid> no longer exists (left by a
/// run that was killed); returns their names.
std::vector<std::string> sweep_stale();

/// Per link, what nftables counted: IPv4 packets the host offered (tx) and that were sent to it
/// (rx), before any fault, and the drops by cause (a multicast packet counts once per receiver).
struct LinkCounters {
  std::uint64_t tx = 0, rx = 0;              ///< offered to / arriving on eth0
  std::uint64_t tx_loss = 0, rx_loss = 0;    ///< random loss and bursts
  std::uint64_t tx_cut = 0, rx_cut = 0;      ///< link cuts
  std::uint64_t tx_rate = 0, rx_rate = 0;    ///< bandwidth cap
  std::uint64_t tx_bytes = 0, rx_bytes = 0;  ///< offered / arriving bytes
  std::uint64_t dropped() const { return tx_loss + rx_loss + tx_cut + rx_cut + tx_rate + rx_rate; }
};

struct HostLink {
  std::string host;
  std::string ns;       ///< namespace name
  std::string ifname;   ///< "eth0"
  std::string address;  ///< 198.18.0.x, without the prefix length
};

class Testbed {
 public:
  static constexpr const char* kInterface = "eth0";

  /// Creates the LAN and one namespace per host (host names: letters, digits, '_', '-').
  /// Throws TestbedError (having removed whatever it had made) on failure, and when this
  /// process lacks the privileges (kNeedsRoot).
  explicit Testbed(const std::vector<std::string>& hosts);
  ~Testbed();
  Testbed(const Testbed&) = delete;
  Testbed& operator=(const Testbed&) = delete;

  const std::vector<HostLink>& hosts() const { return hosts_; }
  const HostLink& host(const std::string& name) const;
  /// The LAN's namespace (holds the bridge).
  const std::string& lan_namespace() const { return lan_; }
  /// Every namespace this testbed made.
  std::vector<std::string> namespaces() const;

  /// The command prefix that runs a program in `host`'s namespace: ip netns exec <ns>.
  std::vector<std::string> exec_prefix(const std::string& host) const;

  /// Sets the nftables rules of `host`'s link for `faults` in state `state` (atomically, one
  /// nft transaction; the counters keep counting across changes). Egress: frames the host
  /// sends (a multicast frame is judged once per receiver); ingress: frames sent to it.
  void apply(const std::string& host, const LinkFaults& faults, const LinkState& state);
  LinkCounters counters(const std::string& host) const;

  /// Removes everything now (the destructor does it too); safe to call twice.
  void teardown();

 private:
  void create(const std::vector<std::string>& hosts);
  std::string port_of(const std::string& host) const;  ///< the host's bridge port, p<i>
  std::string lan_;
  std::vector<HostLink> hosts_;
  std::vector<std::string> made_;  ///< namespaces created, in order
};

/// A Cyclone DDS config for `link` derived from `template_xml` (qos/cyclonedds-wifi.xml): the
/// NetworkInterface name replaced by the host's interface, the Peers by every host's address.
/// Throws TestbedError when the template lacks either element.
std::string netns_cyclone_config(const std::string& template_xml, const HostLink& link,
                                 const std::vector<HostLink>& all);

}  // namespace encircle::testbed
