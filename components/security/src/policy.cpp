#include "encircle/security/policy.hpp"

#include <algorithm>
#include <sstream>

#include "encircle/runtime/lockstep.hpp"
#include "xml_escape.hpp"

namespace encircle::security {
namespace {

using detail::xml_escape;

constexpr const char* kStatusTopic = "rt/encircle/status";  // runtime/container.cpp

void check_name(const std::string& what, const std::string& s) {
  // Governance topic expressions are fnmatch patterns: a topic name with pattern characters would
  // match other topics too.
  if (s.find_first_of("*?[]\\") != std::string::npos)
    throw SecurityError(what + " '" + s +
                        "' contains a pattern character (*?[]\\): it cannot be granted exactly");
}

}  // namespace

const char* protection_name(Protection p) {
  switch (p) {
    case Protection::kNone:
      return "NONE";
    case Protection::kSign:
      return "SIGN";
    case Protection::kEncrypt:
      return "ENCRYPT";
  }
  return "ENCRYPT";
}

Protection protection_of_profile(const std::string& profile) {
  if (profile == "latched" || profile == "event" || profile == "truth") return Protection::kSign;
  // command, state, sensor_stream and anything else.
  return Protection::kEncrypt;
}

std::map<std::string, Grant> grants(const runtime::Deployment& d) {
  std::map<std::string, Grant> out;
  Grant op{kOperatorIdentity, {}, {}};
  const bool lockstep = d.manifest.clock.mode == runtime::ClockMode::kLockstep;
  // Peer mode (clock.peer_acks; docs/architecture.md "Time"): every host reads every host's acks
  // and starts the next tick itself. Its default is the lockstep client's: on for one host.
  // Lookahead (clock.lookahead, on unless clock.peer_acks is false) reads every host's acks too;
  // without the grant a secured run falls back to the master's ticks.
  const bool peer_acks = d.manifest.clock.peer_acks.value_or(d.manifest.hosts.size() == 1);
  const bool lookahead = d.manifest.clock.lookahead.value_or(d.manifest.clock.peer_acks != false);
  for (const auto& h : d.manifest.hosts) {
    if (h.name == kOperatorIdentity)
      throw SecurityError(d.manifest.file + ":" + std::to_string(h.line) + ": host name '" +
                          h.name + "' is reserved for the operator's read-only identity");
    Grant g{h.name, {}, {}};
    g.publish.insert(kStatusTopic);
    if (lockstep) {
      g.subscribe.insert(runtime::lockstep::kTickTopic);
      g.publish.insert(runtime::lockstep::kAckTopic);
      if (peer_acks || lookahead) g.subscribe.insert(runtime::lockstep::kAckTopic);
      if (h.name == d.manifest.clock.master) {
        g.publish.insert(runtime::lockstep::kTickTopic);
        g.publish.insert(runtime::lockstep::kClockTopic);
        g.subscribe.insert(runtime::lockstep::kAckTopic);
      }
    }
    auto it = d.components.find(h.name);
    if (it != d.components.end()) {
      for (const auto& c : it->second) {
        for (const auto& p : c.ports) {
          check_name("topic", p.topic);
          (p.direction == runtime::PortDirection::kWrite ? g.publish : g.subscribe).insert(p.topic);
        }
      }
    }
    op.subscribe.insert(g.publish.begin(), g.publish.end());
    out[h.name] = std::move(g);
  }
  out[kOperatorIdentity] = std::move(op);
  return out;
}

std::vector<TopicRule> topic_rules(const runtime::Deployment& d) {
  std::map<std::string, Protection> by_topic;
  auto raise = [&](const std::string& topic, Protection p) {
    auto [it, added] = by_topic.emplace(topic, p);
    if (!added) it->second = std::max(it->second, p);
  };
  for (const auto* p : d.all_ports()) raise(p->topic, protection_of_profile(p->profile));
  raise(kStatusTopic, Protection::kSign);
  if (d.manifest.clock.mode == runtime::ClockMode::kLockstep) {
    raise(runtime::lockstep::kTickTopic, Protection::kSign);
    raise(runtime::lockstep::kAckTopic, Protection::kSign);
    raise(runtime::lockstep::kClockTopic, Protection::kSign);
  }
  std::vector<TopicRule> out;
  for (const auto& [t, p] : by_topic) out.push_back({t, p});
  out.push_back({"*", Protection::kEncrypt});
  return out;
}

std::string governance_xml(const runtime::Deployment& d, int domain) {
  return governance_xml(topic_rules(d), d.manifest.system, domain);
}

std::string governance_xml(const std::vector<TopicRule>& rules, const std::string& system,
                           int domain) {
  std::ostringstream x;
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
       "<!-- encircle: governance of system '"
    << xml_escape(system)
    << "', generated from its manifest by `encircle security init` (docs/security.md). -->\n"
       "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
       "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/"
       "omg_shared_ca_governance.xsd\">\n"
       "  <domain_access_rules>\n"
       "    <domain_rule>\n"
       "      <domains><id>"
    << domain
    << "</id></domains>\n"
       "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
       "      <enable_join_access_control>true</enable_join_access_control>\n"
       "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
       "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
       "      <rtps_protection_kind>NONE</rtps_protection_kind>\n"
       "      <topic_access_rules>\n";
  for (const auto& r : rules) {
    const char* k = protection_name(r.protection);
    x << "        <topic_rule>\n"
         "          <topic_expression>"
      << xml_escape(r.topic)
      << "</topic_expression>\n"
         "          <enable_discovery_protection>true</enable_discovery_protection>\n"
         "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
         "          <enable_read_access_control>true</enable_read_access_control>\n"
         "          <enable_write_access_control>true</enable_write_access_control>\n"
         "          <metadata_protection_kind>"
      << k
      << "</metadata_protection_kind>\n"
         "          <data_protection_kind>"
      << k
      << "</data_protection_kind>\n"
         "        </topic_rule>\n";
  }
  x << "      </topic_access_rules>\n"
       "    </domain_rule>\n"
       "  </domain_access_rules>\n"
       "</dds>\n";
  return x.str();
}

std::string permissions_xml(const Grant& g, const std::string& subject, int domain,
                            const Validity& v) {
  std::ostringstream x;
  auto topics = [&](const char* what, const std::set<std::string>& ts) {
    if (ts.empty()) return;
    x << "        <" << what << ">\n          <topics>\n";
    for (const auto& t : ts) x << "            <topic>" << xml_escape(t) << "</topic>\n";
    x << "          </topics>\n        </" << what << ">\n";
  };
  x << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
       "<!-- encircle: permissions of '"
    << xml_escape(g.identity)
    << "', generated from the manifest by `encircle security init` (docs/security.md). -->\n"
       "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
       "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/"
       "omg_shared_ca_permissions.xsd\">\n"
       "  <permissions>\n"
       "    <grant name=\""
    << xml_escape(g.identity)
    << "\">\n"
       "      <subject_name>"
    << xml_escape(subject)
    << "</subject_name>\n"
       "      <validity>\n"
       "        <not_before>"
    << iso8601_utc(v.not_before)
    << "</not_before>\n"
       "        <not_after>"
    << iso8601_utc(v.not_after)
    << "</not_after>\n"
       "      </validity>\n"
       "      <allow_rule>\n"
       "        <domains><id>"
    << domain << "</id></domains>\n";
  topics("publish", g.publish);
  topics("subscribe", g.subscribe);
  x << "      </allow_rule>\n"
       "      <default>DENY</default>\n"
       "    </grant>\n"
       "  </permissions>\n"
       "</dds>\n";
  return x.str();
}

std::string subject_of(const std::string& identity, const std::string& system) {
  for (const auto& [what, s] :
       {std::pair<const char*, const std::string&>{"identity", identity}, {"system", system}}) {
    if (s.empty() || s.find_first_of(",=+<>#;\"\\/") != std::string::npos)
      throw SecurityError(
          std::string(what) + " name '" + s +
          "' cannot be part of a certificate subject (empty, or one of , = + < > # ; \" \\ /)");
  }
  return "CN=" + identity + ",O=encircle,OU=" + system;
}

}  // namespace encircle::security
