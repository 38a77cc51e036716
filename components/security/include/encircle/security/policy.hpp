#pragma once
/// @file
/// The access policy of a deployment, derived from its manifest: what each host may publish and
/// subscribe to (exactly the topics its components' declared ports write and read, plus the
/// framework's own topics), how each topic is protected on the wire (by its QoS profile), and the
/// OMG DDS Security 1.1 governance and permissions documents that say so.
#include <map>
#include <set>
#include <string>
#include <vector>

#include "encircle/runtime/manifest.hpp"
#include "encircle/security/pki.hpp"

namespace encircle::security {

/// The read-only identity `security init` adds beside the hosts, for the operator's tools
/// (`encircle status`, `echo`, `record`): it may subscribe to every topic, publish none.
inline constexpr const char* kOperatorIdentity = "operator";

/// DDS Security protection kinds (governance: metadata/data_protection_kind).
enum class Protection { kNone, kSign, kEncrypt };
const char* protection_name(Protection p);

/// The protection of a topic whose endpoints use QoS profile `profile`: commands, poses/estimates
/// (state) and camera streams encrypted; calibration (latched), status events and simulation
/// truth signed; a profile this table does not know is encrypted.
Protection protection_of_profile(const std::string& profile);

/// One identity's grant.
struct Grant {
  std::string identity;             ///< host name, or kOperatorIdentity
  std::set<std::string> publish;    ///< topic names
  std::set<std::string> subscribe;  ///< topic names
};

/// The grants of every host of the deployment (and the operator): each host's components' ports;
/// every host publishes component status; on a lockstep clock every host reads the ticks and
/// answers them, the clock master publishes ticks and rt/clock and reads the answers.
std::map<std::string, Grant> grants(const runtime::Deployment& d);

/// One governance topic rule (exact topic name, or "*" for the catch-all last rule).
struct TopicRule {
  std::string topic;
  Protection protection;
};
/// The deployment's topics with their protection, then the catch-all (encrypted).
std::vector<TopicRule> topic_rules(const runtime::Deployment& d);

/// The governance document: authentication required (no unauthenticated participant), join
/// access control, discovery and liveliness encrypted, read and write access control on every
/// topic, each topic's metadata and data protected per topic_rules().
std::string governance_xml(const runtime::Deployment& d, int domain);
/// The same for explicit topic rules (the last should be the catch-all "*") of a system.
std::string governance_xml(const std::vector<TopicRule>& rules, const std::string& system,
                           int domain);

/// The permissions document of one identity: its subject, validity, the grant (allow rule on
/// `domain`), default DENY.
std::string permissions_xml(const Grant& g, const std::string& subject, int domain,
                            const Validity& v);

/// The certificate subject of an identity in a system: "CN=<identity>,O=encircle,OU=<system>".
std::string subject_of(const std::string& identity, const std::string& system);

}  // namespace encircle::security
