#include "encircle/security/pki.hpp"

#include <openssl/bio.h>
#include <openssl/bn.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/rand.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>

#include <ctime>
#include <memory>
#include <vector>

namespace encircle::security {
namespace {

template <class T, void (*F)(T*)>
struct Deleter {
  void operator()(T* p) const { F(p); }
};
using Bio = std::unique_ptr<BIO, Deleter<BIO, BIO_free_all>>;
using Key = std::unique_ptr<EVP_PKEY, Deleter<EVP_PKEY, EVP_PKEY_free>>;
using Cert = std::unique_ptr<X509, Deleter<X509, X509_free>>;
using Name = std::unique_ptr<X509_NAME, Deleter<X509_NAME, X509_NAME_free>>;
using Pkcs7 = std::unique_ptr<PKCS7, Deleter<PKCS7, PKCS7_free>>;
using Store = std::unique_ptr<X509_STORE, Deleter<X509_STORE, X509_STORE_free>>;
using StoreCtx = std::unique_ptr<X509_STORE_CTX, Deleter<X509_STORE_CTX, X509_STORE_CTX_free>>;
using Asn1Time = std::unique_ptr<ASN1_TIME, Deleter<ASN1_TIME, ASN1_TIME_free>>;

/// OpenSSL's queued errors as one line (and the queue cleared).
std::string openssl_errors() {
  std::string out;
  while (const unsigned long e = ERR_get_error()) {
    char buf[256];
    ERR_error_string_n(e, buf, sizeof buf);
    out += (out.empty() ? "" : "; ") + std::string(buf);
  }
  return out.empty() ? "no OpenSSL detail" : out;
}

[[noreturn]] void fail(const std::string& what) {
  throw SecurityError(what + " (" + openssl_errors() + ")");
}

Bio mem_bio(const std::string& s) {
  Bio b(BIO_new_mem_buf(s.data(), static_cast<int>(s.size())));
  if (!b) fail("BIO_new_mem_buf");
  return b;
}

std::string bio_text(BIO* b) {
  char* data = nullptr;
  const long n = BIO_get_mem_data(b, &data);
  return std::string(data, static_cast<std::size_t>(n));
}

Key new_p256_key() {
  Key k(EVP_EC_gen("P-256"));
  if (!k) fail("generating an ECDSA P-256 key");
  return k;
}

std::string key_pem(EVP_PKEY* k) {
  Bio b(BIO_new(BIO_s_mem()));
  if (!PEM_write_bio_PrivateKey(b.get(), k, nullptr, nullptr, 0, nullptr, nullptr))
    fail("writing a key");
  return bio_text(b.get());
}

std::string cert_pem(X509* c) {
  Bio b(BIO_new(BIO_s_mem()));
  if (!PEM_write_bio_X509(b.get(), c)) fail("writing a certificate");
  return bio_text(b.get());
}

Cert read_cert(const std::string& pem, const std::string& origin) {
  auto b = mem_bio(pem);
  Cert c(PEM_read_bio_X509(b.get(), nullptr, nullptr, nullptr));
  if (!c) throw SecurityError(origin + ": not a PEM X.509 certificate (" + openssl_errors() + ")");
  return c;
}

Key read_key(const std::string& pem, const std::string& origin) {
  auto b = mem_bio(pem);
  Key k(PEM_read_bio_PrivateKey(b.get(), nullptr, nullptr, nullptr));
  if (!k) throw SecurityError(origin + ": not a PEM private key (" + openssl_errors() + ")");
  return k;
}

/// "CN=r1,O=encircle" -> X509_NAME, entries in the order written.
Name parse_subject(const std::string& subject) {
  Name n(X509_NAME_new());
  std::size_t start = 0;
  while (start < subject.size()) {
    std::size_t comma = subject.find(',', start);
    if (comma == std::string::npos) comma = subject.size();
    const std::string part = subject.substr(start, comma - start);
    const auto eq = part.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == part.size())
      throw SecurityError("subject '" + subject + "': '" + part + "' is not KEY=value");
    const std::string key = part.substr(0, eq), value = part.substr(eq + 1);
    if (!X509_NAME_add_entry_by_txt(n.get(), key.c_str(), MBSTRING_UTF8,
                                    reinterpret_cast<const unsigned char*>(value.c_str()), -1, -1,
                                    0))
      throw SecurityError("subject '" + subject + "': unknown attribute '" + key + "' (" +
                          openssl_errors() + ")");
    start = comma + 1;
  }
  if (X509_NAME_entry_count(n.get()) == 0) throw SecurityError("empty certificate subject");
  return n;
}

std::string name_text(const X509_NAME* n) {
  std::string out;
  for (int i = 0; i < X509_NAME_entry_count(n); ++i) {
    const X509_NAME_ENTRY* e = X509_NAME_get_entry(n, i);
    const int nid = OBJ_obj2nid(X509_NAME_ENTRY_get_object(e));
    unsigned char* utf8 = nullptr;
    const int len = ASN1_STRING_to_UTF8(&utf8, X509_NAME_ENTRY_get_data(e));
    if (len < 0) fail("reading a certificate name");
    out += (out.empty() ? "" : ",") + std::string(OBJ_nid2sn(nid)) + "=" +
           std::string(reinterpret_cast<char*>(utf8), static_cast<std::size_t>(len));
    OPENSSL_free(utf8);
  }
  return out;
}

SystemTime from_asn1(const ASN1_TIME* t) {
  struct tm tm {};
  if (!ASN1_TIME_to_tm(t, &tm)) fail("reading a certificate time");
  return std::chrono::system_clock::from_time_t(timegm(&tm));
}

void add_ext(X509* cert, X509* issuer, int nid, const char* value) {
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, issuer, cert, nullptr, nullptr, 0);
  X509_EXTENSION* ex = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value);
  if (!ex || !X509_add_ext(cert, ex, -1)) fail(std::string("adding the extension ") + value);
  X509_EXTENSION_free(ex);
}

/// A certificate for `key`'s public half with `subject`, signed by `signer_key` as `issuer`
/// (nullptr issuer: self-signed).
Cert make_cert(EVP_PKEY* key, const std::string& subject, const Validity& v, X509* issuer,
               EVP_PKEY* signer_key, bool ca) {
  if (v.not_after <= v.not_before)
    throw SecurityError("certificate '" + subject + "': validity ends before it starts");
  Cert c(X509_new());
  X509_set_version(c.get(), 2);
  unsigned char serial[16];
  if (RAND_bytes(serial, sizeof serial) != 1) fail("random serial");
  serial[0] &= 0x7f;  // positive
  std::unique_ptr<BIGNUM, Deleter<BIGNUM, BN_free>> bn(BN_bin2bn(serial, sizeof serial, nullptr));
  BN_to_ASN1_INTEGER(bn.get(), X509_get_serialNumber(c.get()));
  X509_time_adj_ex(X509_getm_notBefore(c.get()), 0, 0, nullptr);
  const auto nb = std::chrono::system_clock::to_time_t(v.not_before);
  const auto na = std::chrono::system_clock::to_time_t(v.not_after);
  if (!ASN1_TIME_set(X509_getm_notBefore(c.get()), nb) ||
      !ASN1_TIME_set(X509_getm_notAfter(c.get()), na))
    fail("setting the validity of '" + subject + "'");
  auto name = parse_subject(subject);
  X509_set_subject_name(c.get(), name.get());
  X509_set_issuer_name(c.get(), issuer ? X509_get_subject_name(issuer) : name.get());
  X509_set_pubkey(c.get(), key);
  X509* iss = issuer ? issuer : c.get();
  if (ca) {
    add_ext(c.get(), iss, NID_basic_constraints, "critical,CA:TRUE");
    // digitalSignature too: the permissions CA signs the governance and permissions documents
    // itself (S/MIME verification checks the signer's purpose).
    add_ext(c.get(), iss, NID_key_usage, "critical,digitalSignature,keyCertSign,cRLSign");
  } else {
    add_ext(c.get(), iss, NID_basic_constraints, "critical,CA:FALSE");
    add_ext(c.get(), iss, NID_key_usage, "critical,digitalSignature,keyAgreement");
  }
  add_ext(c.get(), iss, NID_subject_key_identifier, "hash");
  if (!X509_sign(c.get(), signer_key, EVP_sha256()))
    fail("signing the certificate of '" + subject + "'");
  return c;
}

}  // namespace

Validity Validity::days_from_now(int days, SystemTime now) {
  if (days < 1)
    throw SecurityError("a validity of " + std::to_string(days) + " days: give at least 1");
  return {now - std::chrono::hours(1), now + std::chrono::hours(24) * days};
}

KeyAndCert make_ca(const std::string& subject, const Validity& v) {
  auto k = new_p256_key();
  auto c = make_cert(k.get(), subject, v, nullptr, k.get(), true);
  return {key_pem(k.get()), cert_pem(c.get())};
}

KeyAndCert issue_certificate(const KeyAndCert& ca, const std::string& subject, const Validity& v) {
  auto ca_cert = read_cert(ca.cert_pem, "CA certificate");
  auto ca_key = read_key(ca.key_pem, "CA key");
  auto k = new_p256_key();
  auto c = make_cert(k.get(), subject, v, ca_cert.get(), ca_key.get(), false);
  return {key_pem(k.get()), cert_pem(c.get())};
}

CertificateInfo certificate_info(const std::string& pem, const std::string& origin) {
  auto c = read_cert(pem, origin);
  return {name_text(X509_get_subject_name(c.get())), name_text(X509_get_issuer_name(c.get())),
          from_asn1(X509_get0_notBefore(c.get())), from_asn1(X509_get0_notAfter(c.get()))};
}

void verify_certificate(const std::string& pem, const std::string& ca_pem, SystemTime at,
                        const std::string& origin) {
  auto c = read_cert(pem, origin);
  auto ca = read_cert(ca_pem, origin + ": its CA");
  Store store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca.get());
  StoreCtx ctx(X509_STORE_CTX_new());
  X509_STORE_CTX_init(ctx.get(), store.get(), c.get(), nullptr);
  X509_STORE_CTX_set_time(ctx.get(), 0, std::chrono::system_clock::to_time_t(at));
  if (X509_verify_cert(ctx.get()) != 1) {
    const int err = X509_STORE_CTX_get_error(ctx.get());
    ERR_clear_error();
    std::string reason = X509_verify_cert_error_string(err);
    const auto info = certificate_info(pem, origin);
    if (err == X509_V_ERR_CERT_HAS_EXPIRED) reason += " on " + iso8601_utc(info.not_after);
    if (err == X509_V_ERR_CERT_NOT_YET_VALID) reason += " until " + iso8601_utc(info.not_before);
    throw SecurityError(origin + ": certificate '" + info.subject + "' (issuer '" + info.issuer +
                        "') refused: " + reason);
  }
}

void verify_key_matches(const std::string& key, const std::string& cert,
                        const std::string& origin) {
  auto k = read_key(key, origin + " key");
  auto c = read_cert(cert, origin + " certificate");
  if (X509_check_private_key(c.get(), k.get()) != 1) {
    ERR_clear_error();
    throw SecurityError(origin + ": the private key is not the certificate's");
  }
}

std::string smime_sign(const std::string& document, const KeyAndCert& signer) {
  auto cert = read_cert(signer.cert_pem, "signer certificate");
  auto key = read_key(signer.key_pem, "signer key");
  const int flags = PKCS7_DETACHED | PKCS7_TEXT | PKCS7_STREAM;
  auto in = mem_bio(document);
  Pkcs7 p7(PKCS7_sign(cert.get(), key.get(), nullptr, in.get(), flags));
  if (!p7) fail("S/MIME signing");
  Bio out(BIO_new(BIO_s_mem()));
  auto in2 = mem_bio(document);
  if (!SMIME_write_PKCS7(out.get(), p7.get(), in2.get(), flags))
    fail("writing the S/MIME document");
  return bio_text(out.get());
}

std::string smime_verify(const std::string& smime, const std::string& ca_pem,
                         const std::string& origin) {
  auto in = mem_bio(smime);
  BIO* content_raw = nullptr;
  Pkcs7 p7(SMIME_read_PKCS7(in.get(), &content_raw));
  Bio content(content_raw);
  if (!p7)
    throw SecurityError(origin + ": not an S/MIME signed document (" + openssl_errors() + ")");
  auto ca = read_cert(ca_pem, origin + ": the permissions CA");
  Store store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca.get());
  Bio out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content.get(), out.get(), PKCS7_TEXT) != 1)
    throw SecurityError(
        origin +
        ": signature does not verify against the permissions CA — tampered with, or "
        "signed by another CA (" +
        openssl_errors() + ")");
  return bio_text(out.get());
}

std::string iso8601_utc(SystemTime t) {
  const std::time_t tt = std::chrono::system_clock::to_time_t(t);
  std::tm tm{};
  gmtime_r(&tt, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

}  // namespace encircle::security
