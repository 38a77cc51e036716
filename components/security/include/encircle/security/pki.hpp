#pragma once
/// @file
/// The public-key pieces of a secured deployment, on OpenSSL's libcrypto: ECDSA P-256 keys, X.509
/// certificates (a self-signed CA, or a host's signed by a CA), S/MIME signing of the governance
/// and permissions documents by the permissions CA (what Cyclone's access-control plugin verifies),
/// and the checks `encircle validate --security` runs. Every failure is a SecurityError naming
/// what.
#include <chrono>
#include <stdexcept>
#include <string>

namespace encircle::security {

/// A problem with keys, certificates or signed documents; the message names the file or subject.
class SecurityError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

using SystemTime = std::chrono::system_clock::time_point;

/// A certificate's validity period (UTC).
struct Validity {
  SystemTime not_before;
  SystemTime not_after;
  /// From now - 1 h (clocks of the hosts a little apart) to now + days.
  static Validity days_from_now(int days, SystemTime now = std::chrono::system_clock::now());
};

/// A key pair and its certificate, both PEM.
struct KeyAndCert {
  std::string key_pem;   ///< PKCS#8 private key (unencrypted: the file is mode 0600)
  std::string cert_pem;  ///< X.509 certificate
};

/// A new ECDSA P-256 key and a self-signed CA certificate (basicConstraints CA:TRUE) with subject
/// `subject` ("CN=...,O=...").
KeyAndCert make_ca(const std::string& subject, const Validity& v);

/// A new ECDSA P-256 key and a certificate for `subject` signed by `ca` (an end entity: CA:FALSE,
/// digitalSignature), as Cyclone's PKI-DH authentication plugin expects of an identity.
KeyAndCert issue_certificate(const KeyAndCert& ca, const std::string& subject, const Validity& v);

/// What a certificate says about itself.
struct CertificateInfo {
  std::string
      subject;  ///< "CN=...,O=..." in the order written (the permissions' subject_name form)
  std::string issuer;
  SystemTime not_before;
  SystemTime not_after;
};
CertificateInfo certificate_info(const std::string& cert_pem, const std::string& origin);

/// Throws SecurityError unless `cert_pem` was signed by `ca_cert_pem` and is valid at `at`; the
/// message gives the reason (expired, not yet valid, another issuer, bad signature).
void verify_certificate(const std::string& cert_pem, const std::string& ca_cert_pem, SystemTime at,
                        const std::string& origin);

/// Throws SecurityError unless `key_pem` is the private key of `cert_pem`.
void verify_key_matches(const std::string& key_pem, const std::string& cert_pem,
                        const std::string& origin);

/// `document` signed by `signer` as S/MIME (multipart/signed, detached, text), the form
/// `openssl smime -sign -text` writes and Cyclone's access control reads.
std::string smime_sign(const std::string& document, const KeyAndCert& signer);

/// The document inside an S/MIME file after checking its signature against `ca_cert_pem`; throws
/// SecurityError naming `origin` when the signature does not verify (a tampered document, another
/// CA).
std::string smime_verify(const std::string& smime, const std::string& ca_cert_pem,
                         const std::string& origin);

/// A time as the DDS Security permissions' validity wants it: "YYYY-MM-DDTHH:MM:SS" (UTC).
std::string iso8601_utc(SystemTime t);

}  // namespace encircle::security
