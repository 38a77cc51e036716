#pragma once
/// @file
/// A deployment's security directory, as `encircle security init DIR -m MANIFEST` writes it:
///
///     DIR/identity_ca.pem, DIR/permissions_ca.pem     the two CA certificates (every host needs
///     them) DIR/governance.xml, DIR/governance.p7s          the governance document, and signed
///     DIR/ca/identity_ca.key, DIR/ca/permissions_ca.key   the CA keys (0600, dir 0700; never on a
///     robot) DIR/hosts/<h>/key.pem (0600), cert.pem          the identity of host h (and of
///     "operator") DIR/hosts/<h>/permissions.xml, permissions.p7s  its grants, and signed
///
/// and what uses it: the Cyclone configuration of a secured participant, the checks of
/// `encircle validate --security`, and where Cyclone's security plugins are.
#include <map>
#include <string>
#include <vector>

#include "encircle/runtime/manifest.hpp"
#include "encircle/security/pki.hpp"
#include "encircle/security/policy.hpp"

namespace encircle::security {

struct InitOptions {
  std::string dir;
  std::vector<std::string>
      hosts;        ///< only these identities (rotation); empty: every host and the operator
  int days = 365;   ///< validity of new host certificates (CAs: 10 years)
  int domain = -1;  ///< the DDS domain granted (default: the manifest's)
  SystemTime now = std::chrono::system_clock::now();
};

struct InitReport {
  bool created_cas = false;
  std::vector<std::string> identities;  ///< the identities (re)issued
  std::vector<std::string> files;       ///< every file written
};

/// Creates (or, with hosts, rotates) a deployment's credentials. The CAs are created when DIR has
/// none (rotation needs them); the governance is (re)written and signed every time. Throws
/// SecurityError for an unknown host, an unwritable DIR, a rotation without CAs, etc.
InitReport init(const runtime::Deployment& d, const InitOptions& o);

/// The same from explicit grants and governance rules (o.domain must be given): for programs that
/// secure participants outside a manifest, e.g. the DDS benchmark.
InitReport init(const std::string& system, const std::map<std::string, Grant>& grants,
                const std::vector<TopicRule>& rules, const InitOptions& o);

/// The Cyclone XML fragment (<Security>...) that starts a participant as `identity` from DIR;
/// throws SecurityError naming the missing file when the identity has no credentials. With
/// `refusal_trace`, Cyclone's discovery trace goes to that file: the only place Cyclone says why
/// it refused a remote participant (e.g. "Begin handshake reply failed: Certificate not valid:
/// error: certificate signature failure; subject: /CN=r1/..." for another CA's certificate).
std::string participant_config(const std::string& dir, const std::string& identity,
                               const std::string& refusal_trace = {});

/// The folder of Cyclone's DDS Security plugins (libdds_security_{auth,ac,crypto}.so): where the
/// loaded libddsc is, or its Debian subfolder libddsc0debian/, or $ENCIRCLE_DDS_SECURITY_PLUGINS;
/// throws SecurityError listing where it looked.
std::string plugin_dir();

/// One finding of check().
struct Finding {
  bool error;            ///< false: a warning (e.g. a certificate expiring within 14 days)
  std::string identity;  ///< host, "operator", or "" for the shared files
  std::string text;
};

/// Checks DIR against the deployment at `now`: every host has a key (mode 0600) and a certificate
/// that the identity CA signed and that is valid now, permissions signed by the permissions CA
/// whose grants and domain are what the manifest implies today, and a signed governance matching
/// it.
std::vector<Finding> check(const runtime::Deployment& d, const std::string& dir, int domain,
                           SystemTime now = std::chrono::system_clock::now());

/// Reads a file whole; SecurityError naming it when it cannot.
std::string read_file(const std::string& path);

}  // namespace encircle::security
