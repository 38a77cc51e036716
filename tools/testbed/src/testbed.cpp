#include "encircle/testbed/testbed.hpp"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

namespace encircle::testbed {
namespace fs = std::filesystem;

namespace {

std::atomic<int> g_instances{0};

/// 198.18.0.<10 + i>: .1-.9 left free (a gateway would sit there on a real LAN; there is none).
constexpr int kFirstHostOctet = 10;
constexpr int kMaxHosts = 240;

bool valid_host_name(const std::string& h) {
  if (h.empty() || h.size() > 64) return false;
  for (char c : h) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  }
  return true;
}

std::uint64_t cap_eff() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("CapEff:", 0) == 0) return std::stoull(line.substr(7), nullptr, 16);
  }
  return 0;
}

/// The rules of one host's link: chains <port>_out (frames the host sends onto the LAN) and
/// <port>_in (frames the LAN delivers to it) of the LAN's bridge table. Counters and random
/// loss / the cap act on IPv4 frames (all of DDS's traffic); a cut drops every frame, ARP too.
std::string nft_rules(const std::string& port, const LinkFaults& f, const LinkState& s) {
  std::ostringstream o;
  for (const bool egress : {true, false}) {
    const std::string chain = port + (egress ? "_out" : "_in");
    const std::string p = port + (egress ? "_tx" : "_rx");
    const std::string rule = "add rule bridge encircle " + chain + " ";
    o << "flush chain bridge encircle " << chain << "\n";
    o << rule << "ether type ip counter name \"" << p << "\"\n";
    if (s.cut) {
      o << rule << "ether type ip counter name \"" << p << "_cut\" drop\n";
      o << rule << "drop\n";
    }
    const bool lossy_here =
        f.direction == Direction::kBoth ||
        (egress ? f.direction == Direction::kEgress : f.direction == Direction::kIngress);
    if (lossy_here && s.loss_permille > 0) {
      o << rule << "ether type ip numgen random mod 1000 < " << s.loss_permille
        << " counter name \"" << p << "_loss\" drop\n";
    }
    if (f.bandwidth_mbit > 0) {
      const auto rate = static_cast<long long>(f.bandwidth_mbit * 1e6 / 8.0 + 0.5);
      const auto burst = static_cast<long long>(f.bandwidth_burst_kbytes * 1000.0 + 0.5);
      o << rule << "ether type ip limit rate over " << rate << " bytes/second";
      if (burst > 0) o << " burst " << burst << " bytes";
      o << " counter name \"" << p << "_rate\" drop\n";
    }
  }
  return o.str();
}

}  // namespace

bool have_netns_privileges() {
  const std::uint64_t eff = cap_eff();
  constexpr std::uint64_t kNetAdmin = 1ull << 12, kSysAdmin = 1ull << 21;
  return (eff & kNetAdmin) && (eff & kSysAdmin);
}

std::vector<std::string> list_namespaces() {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/run/netns", ec))
    out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::string> sweep_stale() {
  static const std::regex re("^enc-([0-9]+)(-.*)?$");
  std::vector<std::string> removed;
  for (const auto& ns : list_namespaces()) {
    std::smatch m;
    if (!std::regex_match(ns, m, re)) continue;
    const long pid = std::stol(m[1].str());
    if (pid == getpid()) continue;
    if (pid > 0 && pid < (1L << 22) && (kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM))
      continue;
    if (run_command({"ip", "netns", "del", ns}).exit_code == 0) removed.push_back(ns);
  }
  return removed;
}

Testbed::Testbed(const std::vector<std::string>& hosts) {
  if (!have_netns_privileges()) throw TestbedError(std::string("netns testbed: ") + kNeedsRoot);
  if (hosts.empty()) throw TestbedError("netns testbed: no hosts");
  if (static_cast<int>(hosts.size()) > kMaxHosts)
    throw TestbedError("netns testbed: at most " + std::to_string(kMaxHosts) + " hosts");
  for (const auto& h : hosts) {
    if (!valid_host_name(h))
      throw TestbedError("netns testbed: host name '" + h +
                         "' must be 1-64 letters, digits, '_' or '-'");
  }
  lan_ = "enc-" + std::to_string(getpid()) + "-" + std::to_string(g_instances++);
  try {
    create(hosts);
  } catch (...) {
    teardown();
    throw;
  }
}

Testbed::~Testbed() {
  teardown();
}

void Testbed::create(const std::vector<std::string>& hosts) {
  auto ip = [](const std::string& ns, std::vector<std::string> args) {
    args.insert(args.begin(), {"ip", "-n", ns});
    run_checked(args);
  };
  run_checked({"ip", "netns", "add", lan_});
  made_.push_back(lan_);
  // IGMP snooping off: the bridge floods multicast (SPDP) to every port, as a WiFi AP does; with
  // snooping and no querier on the LAN, membership would time out and groups go silent.
  ip(lan_, {"link", "add", "br0", "type", "bridge", "mcast_snooping", "0"});
  ip(lan_, {"link", "set", "br0", "addrgenmode", "none"});
  for (std::size_t i = 0; i < hosts.size(); ++i) {
    HostLink l;
    l.host = hosts[i];
    l.ns = lan_ + "-" + hosts[i];
    l.ifname = kInterface;
    l.address = "198.18.0." + std::to_string(kFirstHostOctet + static_cast<int>(i));
    run_checked({"ip", "netns", "add", l.ns});
    made_.push_back(l.ns);
    const std::string port = "p" + std::to_string(i);
    // Both ends are created inside namespaces: nothing ever appears in the machine's own.
    ip(lan_, {"link", "add", port, "type", "veth", "peer", "name", l.ifname, "netns", l.ns});
    ip(lan_, {"link", "set", port, "addrgenmode", "none"});
    ip(lan_, {"link", "set", port, "master", "br0"});
    ip(lan_, {"link", "set", port, "up"});
    ip(l.ns, {"link", "set", "lo", "up"});
    // No IPv6 address (no link-local chatter); the only route is the LAN's own /24.
    ip(l.ns, {"link", "set", l.ifname, "addrgenmode", "none"});
    ip(l.ns, {"addr", "add", l.address + "/24", "dev", l.ifname});
    ip(l.ns, {"link", "set", l.ifname, "up"});
    hosts_.push_back(l);
  }
  ip(lan_, {"link", "set", "br0", "up"});
  // The faults table of the LAN (docs/network.md, "Faults"): the bridge's forward hook sees
  // every frame between two hosts, once per destination port; frame from p<i> go through
  // p<i>_out, frames to p<j> through p<j>_in. Dropping there is silent for the sender, like a
  // lost radio frame (a drop in the sender's own output hook would fail its sendto with EPERM).
  std::ostringstream t;
  t << "table bridge encircle {\n";
  for (std::size_t i = 0; i < hosts_.size(); ++i) {
    const std::string port = "p" + std::to_string(i);
    for (const char* c :
         {"_tx", "_rx", "_tx_loss", "_rx_loss", "_tx_cut", "_rx_cut", "_tx_rate", "_rx_rate"})
      t << " counter " << port << c << " {}\n";
    t << " chain " << port << "_out {}\n chain " << port << "_in {}\n";
  }
  t << " chain forward {\n  type filter hook forward priority 0; policy accept;\n";
  for (std::size_t i = 0; i < hosts_.size(); ++i) {
    const std::string port = "p" + std::to_string(i);
    t << "  iifname \"" << port << "\" jump " << port << "_out\n";
    t << "  oifname \"" << port << "\" jump " << port << "_in\n";
  }
  t << " }\n}\n";
  run_checked({"ip", "netns", "exec", lan_, "nft", t.str()});
  for (const auto& l : hosts_) apply(l.host, LinkFaults{}, LinkState{});
}

const HostLink& Testbed::host(const std::string& name) const {
  for (const auto& h : hosts_) {
    if (h.host == name) return h;
  }
  throw TestbedError("netns testbed: no host '" + name + "'");
}

std::vector<std::string> Testbed::namespaces() const {
  return made_;
}

std::vector<std::string> Testbed::exec_prefix(const std::string& host) const {
  return {"ip", "netns", "exec", this->host(host).ns};
}

void Testbed::apply(const std::string& host, const LinkFaults& faults, const LinkState& state) {
  run_checked({"ip", "netns", "exec", lan_, "nft", nft_rules(port_of(host), faults, state)});
}

std::string Testbed::port_of(const std::string& host) const {
  for (std::size_t i = 0; i < hosts_.size(); ++i) {
    if (hosts_[i].host == host) return "p" + std::to_string(i);
  }
  throw TestbedError("netns testbed: no host '" + host + "'");
}

LinkCounters Testbed::counters(const std::string& host) const {
  const std::string port = port_of(host);
  const auto text = run_checked({"ip", "netns", "exec", lan_, "nft", "-j", "list", "counters",
                                 "table", "bridge", "encircle"});
  LinkCounters c;
  const auto j = nlohmann::json::parse(text);
  for (const auto& item : j.at("nftables")) {
    if (!item.contains("counter")) continue;
    const auto& k = item["counter"];
    std::string name = k.at("name");
    if (name.rfind(port + "_", 0) != 0) continue;
    name = name.substr(port.size() + 1);
    const std::uint64_t packets = k.at("packets");
    const std::uint64_t bytes = k.at("bytes");
    if (name == "tx")
      c.tx = packets, c.tx_bytes = bytes;
    else if (name == "rx")
      c.rx = packets, c.rx_bytes = bytes;
    else if (name == "tx_loss")
      c.tx_loss = packets;
    else if (name == "rx_loss")
      c.rx_loss = packets;
    else if (name == "tx_cut")
      c.tx_cut = packets;
    else if (name == "rx_cut")
      c.rx_cut = packets;
    else if (name == "tx_rate")
      c.tx_rate = packets;
    else if (name == "rx_rate")
      c.rx_rate = packets;
  }
  return c;
}

void Testbed::teardown() {
  // Hosts first, the LAN last; deleting a namespace destroys the veth ends and the bridge in it.
  for (auto it = made_.rbegin(); it != made_.rend(); ++it) run_command({"ip", "netns", "del", *it});
  made_.clear();
  hosts_.clear();
}

std::string netns_cyclone_config(const std::string& template_xml, const HostLink& link,
                                 const std::vector<HostLink>& all) {
  static const std::regex iface(R"(<NetworkInterface\s+name="[^"]*")");
  static const std::regex peers(R"(<Peers>[\s\S]*?</Peers>)");
  if (!std::regex_search(template_xml, iface))
    throw TestbedError("Cyclone config template: no <NetworkInterface name=\"...\"> to point at " +
                       link.ifname);
  if (!std::regex_search(template_xml, peers))
    throw TestbedError(
        "Cyclone config template: no <Peers>...</Peers> to list the testbed's hosts in");
  std::string out =
      std::regex_replace(template_xml, iface, "<NetworkInterface name=\"" + link.ifname + "\"",
                         std::regex_constants::format_first_only);
  std::string p = "<Peers>\n";
  for (const auto& h : all)
    p += "        <Peer address=\"" + h.address + "\" />  <!-- " + h.host + " -->\n";
  p += "      </Peers>";
  return std::regex_replace(out, peers, p, std::regex_constants::format_first_only);
}

}  // namespace encircle::testbed
