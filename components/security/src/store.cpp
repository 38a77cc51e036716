#include "encircle/security/store.hpp"

#include <dds/dds.h>
#include <dlfcn.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "encircle/security/policy.hpp"
#include "xml_escape.hpp"

namespace fs = std::filesystem;

namespace encircle::security {
namespace {

using detail::xml_escape;

constexpr int kCaDays = 3650;

std::string ca_key(const std::string& dir, const char* which) {
  return dir + "/ca/" + which + "_ca.key";
}
std::string ca_cert(const std::string& dir, const char* which) {
  return dir + "/" + which + "_ca.pem";
}
std::string host_dir(const std::string& dir, const std::string& id) {
  return dir + "/hosts/" + id;
}

/// Writes a file atomically-enough (temp + rename) with `mode`; SecurityError naming it.
void write_file(const std::string& path, const std::string& text, mode_t mode, InitReport* r) {
  const std::string tmp = path + ".tmp";
  {
    // Created with the final mode: a key is never readable by others, not even for an instant.
    const mode_t old = umask(0077);
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    umask(old);
    if (!out) throw SecurityError("cannot write '" + tmp + "': " + std::strerror(errno));
    out << text;
    out.close();
    if (!out) throw SecurityError("cannot write '" + tmp + "'");
  }
  if (chmod(tmp.c_str(), mode) != 0)
    throw SecurityError("chmod '" + tmp + "': " + std::strerror(errno));
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw SecurityError("cannot rename '" + tmp + "' to '" + path + "': " + ec.message());
  if (r) r->files.push_back(path);
}

void make_dir(const std::string& path, mode_t mode) {
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec) throw SecurityError("cannot create the directory '" + path + "': " + ec.message());
  if (chmod(path.c_str(), mode) != 0)
    throw SecurityError("chmod '" + path + "': " + std::strerror(errno));
}

std::string strip_cr(std::string s) {
  s.erase(std::remove(s.begin(), s.end(), '\r'), s.end());
  return s;
}

bool exists(const std::string& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

}  // namespace

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SecurityError("cannot read '" + path + "': " + std::strerror(errno));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

InitReport init(const runtime::Deployment& d, const InitOptions& o) {
  const auto all = grants(d);  // also refuses a host named like the operator identity
  for (const auto& h : o.hosts) {
    if (!all.count(h)) {
      std::string known;
      for (const auto& [id, g] : all) known += (known.empty() ? "" : ", ") + id;
      throw SecurityError("security init: '" + h + "' is not a host of " + d.manifest.file +
                          " (hosts: " + known + ")");
    }
  }
  InitOptions with_domain = o;
  if (with_domain.domain < 0) with_domain.domain = d.manifest.domain;
  return init(d.manifest.system, all, topic_rules(d), with_domain);
}

InitReport init(const std::string& system, const std::map<std::string, Grant>& all,
                const std::vector<TopicRule>& rules, const InitOptions& o) {
  if (o.dir.empty()) throw SecurityError("security init: no directory given");
  if (o.domain < 0) throw SecurityError("security init: no domain given");
  const int domain = o.domain;
  for (const auto& h : o.hosts) {
    if (!all.count(h)) throw SecurityError("security init: no identity '" + h + "'");
  }
  if (o.days < 1 || o.days > kCaDays)
    throw SecurityError("security init: --days " + std::to_string(o.days) + " is outside [1, " +
                        std::to_string(kCaDays) + "] (the CAs' validity)");
  make_dir(o.dir, 0755);
  if (access(o.dir.c_str(), W_OK) != 0)
    throw SecurityError("security init: the directory '" + o.dir +
                        "' is not writable: " + std::strerror(errno));
  InitReport r;
  KeyAndCert ca[2];
  const char* names[2] = {"identity", "permissions"};
  const bool have = exists(ca_key(o.dir, names[0])) && exists(ca_key(o.dir, names[1])) &&
                    exists(ca_cert(o.dir, names[0])) && exists(ca_cert(o.dir, names[1]));
  if (have) {
    for (int i = 0; i < 2; ++i) {
      ca[i] = {read_file(ca_key(o.dir, names[i])), read_file(ca_cert(o.dir, names[i]))};
      verify_key_matches(ca[i].key_pem, ca[i].cert_pem,
                         o.dir + ": the " + std::string(names[i]) + " CA");
      verify_certificate(ca[i].cert_pem, ca[i].cert_pem, o.now, ca_cert(o.dir, names[i]));
    }
  } else {
    if (!o.hosts.empty())
      throw SecurityError("security init --host: '" + o.dir +
                          "' holds no CAs (ca/identity_ca.key ...): run `encircle security init` "
                          "without --host first");
    make_dir(o.dir + "/ca", 0700);
    const auto v = Validity::days_from_now(kCaDays, o.now);
    for (int i = 0; i < 2; ++i) {
      ca[i] = make_ca("CN=encircle " + std::string(names[i]) + " CA,O=encircle,OU=" + system, v);
      write_file(ca_key(o.dir, names[i]), ca[i].key_pem, 0600, &r);
      write_file(ca_cert(o.dir, names[i]), ca[i].cert_pem, 0644, &r);
    }
    r.created_cas = true;
  }
  const std::string gov = governance_xml(rules, system, domain);
  write_file(o.dir + "/governance.xml", gov, 0644, &r);
  write_file(o.dir + "/governance.p7s", smime_sign(gov, ca[1]), 0644, &r);
  const auto ca_info = certificate_info(ca[0].cert_pem, "identity CA");
  const auto v = Validity::days_from_now(o.days, o.now);
  if (v.not_after > ca_info.not_after)
    throw SecurityError("security init: host certificates valid until " + iso8601_utc(v.not_after) +
                        " would outlive the identity CA (" + iso8601_utc(ca_info.not_after) +
                        "): fewer --days");
  for (const auto& [id, g] : all) {
    if (!o.hosts.empty() && std::find(o.hosts.begin(), o.hosts.end(), id) == o.hosts.end())
      continue;
    const std::string hd = host_dir(o.dir, id);
    make_dir(hd, 0700);
    const std::string subject = subject_of(id, system);
    const auto kc = issue_certificate(ca[0], subject, v);
    write_file(hd + "/key.pem", kc.key_pem, 0600, &r);
    write_file(hd + "/cert.pem", kc.cert_pem, 0644, &r);
    const std::string perm = permissions_xml(g, subject, domain, v);
    write_file(hd + "/permissions.xml", perm, 0644, &r);
    write_file(hd + "/permissions.p7s", smime_sign(perm, ca[1]), 0644, &r);
    r.identities.push_back(id);
  }
  return r;
}

std::string plugin_dir() {
  std::vector<std::string> tried;
  auto has_all = [&](const std::string& dir) {
    tried.push_back(dir);
    for (const char* p : {"auth", "ac", "crypto"}) {
      if (!exists(dir + "/libdds_security_" + std::string(p) + ".so")) return false;
    }
    return true;
  };
  if (const char* env = std::getenv("ENCIRCLE_DDS_SECURITY_PLUGINS"); env && *env) {
    if (has_all(env)) return env;
    throw SecurityError(std::string("$ENCIRCLE_DDS_SECURITY_PLUGINS='") + env +
                        "' does not hold libdds_security_{auth,ac,crypto}.so");
  }
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&dds_create_participant), &info) && info.dli_fname) {
    std::error_code ec;
    const fs::path lib = fs::canonical(info.dli_fname, ec);
    if (!ec) {
      const fs::path dir = lib.parent_path();
      for (const fs::path& c : {dir / "libddsc0debian", dir}) {
        if (has_all(c.string())) return c.string();
      }
    }
  }
  std::string where;
  for (const auto& t : tried) where += (where.empty() ? "" : ", ") + t;
  throw SecurityError(
      "Cyclone DDS's security plugins (libdds_security_{auth,ac,crypto}.so) not found (looked "
      "in: " +
      (where.empty() ? std::string("nowhere: libddsc's location unknown") : where) +
      "); on Debian they come with libddsc0debian, or set $ENCIRCLE_DDS_SECURITY_PLUGINS");
}

std::string participant_config(const std::string& dir_in, const std::string& identity,
                               const std::string& refusal_trace) {
  std::error_code ec;
  const std::string dir = fs::absolute(dir_in, ec).lexically_normal().string();
  const std::string hd = host_dir(dir, identity);
  const std::vector<std::string> files = {ca_cert(dir, "identity"), ca_cert(dir, "permissions"),
                                          dir + "/governance.p7s",  hd + "/cert.pem",
                                          hd + "/key.pem",          hd + "/permissions.p7s"};
  for (const auto& f : files) {
    if (!exists(f))
      throw SecurityError("'" + identity + "' has no credentials in '" + dir_in + "': " + f +
                          " is missing (run `encircle security init " + dir_in +
                          " -m MANIFEST --host " + identity + "`)");
  }
  const std::string plugins = plugin_dir();
  auto lib = [&](const char* name, const char* init, const char* fin) {
    return "<Library path=\"" + xml_escape(plugins + "/libdds_security_" + name + ".so") +
           "\" initFunction=\"" + init + "\" finalizeFunction=\"" + fin + "\"/>";
  };
  auto file = [](const std::string& p) { return "file:" + xml_escape(p); };
  return "<Security>"
         "<Authentication>" +
         lib("auth", "init_authentication", "finalize_authentication") + "<IdentityCA>" +
         file(files[0]) + "</IdentityCA><IdentityCertificate>" + file(files[3]) +
         "</IdentityCertificate><PrivateKey>" + file(files[4]) +
         "</PrivateKey></Authentication>"
         "<AccessControl>" +
         lib("ac", "init_access_control", "finalize_access_control") + "<PermissionsCA>" +
         file(files[1]) + "</PermissionsCA><Governance>" + file(files[2]) +
         "</Governance><Permissions>" + file(files[5]) +
         "</Permissions></AccessControl>"
         "<Cryptographic>" +
         lib("crypto", "init_crypto", "finalize_crypto") + "</Cryptographic></Security>" +
         // Why a remote participant is refused (a failed handshake) Cyclone only traces, in its
         // discovery category.
         (refusal_trace.empty() ? std::string()
                                : "<Tracing><Category>discovery</Category><OutputFile>" +
                                      xml_escape(refusal_trace) + "</OutputFile></Tracing>");
}

std::vector<Finding> check(const runtime::Deployment& d, const std::string& dir, int domain,
                           SystemTime now) {
  std::vector<Finding> out;
  auto err = [&](const std::string& id, const std::string& t) { out.push_back({true, id, t}); };
  auto warn = [&](const std::string& id, const std::string& t) { out.push_back({false, id, t}); };
  std::string id_ca, perm_ca;
  try {
    id_ca = read_file(ca_cert(dir, "identity"));
    perm_ca = read_file(ca_cert(dir, "permissions"));
    verify_certificate(id_ca, id_ca, now, ca_cert(dir, "identity"));
    verify_certificate(perm_ca, perm_ca, now, ca_cert(dir, "permissions"));
  } catch (const SecurityError& e) {
    err("", e.what());
    return out;
  }
  try {
    const auto gov = strip_cr(
        smime_verify(read_file(dir + "/governance.p7s"), perm_ca, dir + "/governance.p7s"));
    if (gov != governance_xml(d, domain))
      err("", dir + "/governance.p7s: does not match the manifest (its topics or domain " +
                  std::to_string(domain) + " changed): run `encircle security init` again");
  } catch (const SecurityError& e) {
    err("", e.what());
  }
  std::map<std::string, Grant> gs;
  try {
    gs = grants(d);
  } catch (const SecurityError& e) {
    err("", e.what());
    return out;
  }
  for (const auto& [id, g] : gs) {
    const std::string hd = host_dir(dir, id);
    const std::string rotate = " (rotate: `encircle security init " + dir + " -m " +
                               d.manifest.file + " --host " + id + "`)";
    try {
      if (!exists(hd + "/cert.pem") || !exists(hd + "/key.pem") ||
          !exists(hd + "/permissions.p7s")) {
        if (id == kOperatorIdentity)
          warn(id, "no credentials in " + hd + rotate);
        else
          err(id, "no credentials in " + hd + rotate);
        continue;
      }
      struct stat st {};
      if (stat((hd + "/key.pem").c_str(), &st) == 0 && (st.st_mode & 077) != 0)
        err(id, hd + "/key.pem is readable by others (mode " +
                    std::to_string((st.st_mode >> 6) & 7) + std::to_string((st.st_mode >> 3) & 7) +
                    std::to_string(st.st_mode & 7) + "): chmod 600");
      const std::string cert = read_file(hd + "/cert.pem");
      verify_certificate(cert, id_ca, now, hd + "/cert.pem");
      verify_key_matches(read_file(hd + "/key.pem"), cert, hd);
      const auto info = certificate_info(cert, hd + "/cert.pem");
      const std::string subject = subject_of(id, d.manifest.system);
      if (info.subject != subject)
        err(id,
            hd + "/cert.pem: subject '" + info.subject + "', expected '" + subject + "'" + rotate);
      if (info.not_after - now < std::chrono::hours(24 * 14))
        warn(id, hd + "/cert.pem expires on " + iso8601_utc(info.not_after) + rotate);
      const auto perm = strip_cr(
          smime_verify(read_file(hd + "/permissions.p7s"), perm_ca, hd + "/permissions.p7s"));
      if (perm != permissions_xml(g, subject, domain, {info.not_before, info.not_after}))
        err(id, hd +
                    "/permissions.p7s: its grants do not match what the manifest's ports need on "
                    "domain " +
                    std::to_string(domain) + rotate);
    } catch (const SecurityError& e) {
      err(id, std::string(e.what()) + rotate);
    }
  }
  return out;
}

}  // namespace encircle::security
