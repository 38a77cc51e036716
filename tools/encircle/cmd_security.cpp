// encircle security init DIR -m MANIFEST [--host H]... [--days N] [--domain D]: a deployment's DDS
// Security credentials generated from its manifest (docs/security.md); `security check` is
// `validate --security` without the manifest report.
#include <iostream>

#include "cli.hpp"
#include "encircle/security/policy.hpp"
#include "encircle/security/store.hpp"

namespace {

struct InitArgs {
  std::string dir, manifest;
  std::vector<std::string> hosts;
  int days = 365;
  int domain = -1;
  encircle::cli::OverrideArgs overrides;
};

int run_init(const InitArgs& a) {
  auto d = encircle::cli::load_deployment(a.manifest, true, a.overrides);
  if (!d) return 2;
  encircle::security::InitOptions o;
  o.dir = a.dir;
  o.hosts = a.hosts;
  o.days = a.days;
  o.domain = a.domain;
  try {
    const auto r = encircle::security::init(*d, o);
    std::cout << a.dir << ": "
              << (r.created_cas ? "new identity and permissions CAs; " : "existing CAs; ")
              << "governance for domain " << (a.domain >= 0 ? a.domain : d->manifest.domain) << " ("
              << encircle::security::topic_rules(*d).size() - 1 << " topics); credentials for";
    for (const auto& id : r.identities) std::cout << " " << id;
    std::cout << ", valid " << a.days << " days (" << r.files.size() << " files)\n";
    return 0;
  } catch (const encircle::security::SecurityError& e) {
    std::cerr << "security init: " << e.what() << "\n";
    return 2;
  }
}

}  // namespace

namespace encircle::cli {

int report_security(const runtime::Deployment& d, const std::string& dir, int domain) {
  int errors = 0;
  for (const auto& f : security::check(d, dir, domain)) {
    std::cerr << dir << ": " << (f.identity.empty() ? "" : f.identity + ": ") << f.text
              << (f.error ? "" : " (warning)") << "\n";
    errors += f.error ? 1 : 0;
  }
  return errors;
}

}  // namespace encircle::cli

namespace {

void setup(CLI::App& root, int& exit_code) {
  auto* sec = root.add_subcommand("security",
                                  "DDS Security for a deployment: credentials from its manifest");
  sec->require_subcommand(1);
  auto a = std::make_shared<InitArgs>();
  auto* init = sec->add_subcommand(
      "init",
      "create DIR's CAs, each host's key, certificate and permissions (its ports' topics) and the "
      "governance, all signed; with --host only rotate that host");
  init->add_option("dir", a->dir, "the directory (created)")->required();
  init->add_option("--manifest,-m", a->manifest, "deployment manifest (YAML)")
      ->required()
      ->check(CLI::ExistingFile);
  init->add_option("--host", a->hosts,
                   "only (re)issue this host's credentials (repeatable; 'operator' too)");
  init->add_option("--days", a->days, "validity of the host certificates and permissions in days")
      ->check(CLI::Range(1, 3650));
  init->add_option("--domain", a->domain, "grant this DDS domain instead of the manifest's")
      ->check(CLI::Range(0, 230));
  a->overrides.add(init);
  init->callback([a, &exit_code] { exit_code = run_init(*a); });

  auto c = std::make_shared<InitArgs>();
  auto* check =
      sec->add_subcommand("check",
                          "check DIR against the manifest: missing or expired credentials, "
                          "bad signatures, grants that no longer match the ports");
  check->add_option("dir", c->dir, "the directory")->required()->check(CLI::ExistingDirectory);
  check->add_option("--manifest,-m", c->manifest, "deployment manifest (YAML)")
      ->required()
      ->check(CLI::ExistingFile);
  check->add_option("--domain", c->domain, "the DDS domain it is used on (default: the manifest's)")
      ->check(CLI::Range(0, 230));
  c->overrides.add(check);
  check->callback([c, &exit_code] {
    auto d = encircle::cli::load_deployment(c->manifest, true, c->overrides);
    if (!d) {
      exit_code = 2;
      return;
    }
    const int n =
        encircle::cli::report_security(*d, c->dir, c->domain >= 0 ? c->domain : d->manifest.domain);
    if (n > 0) {
      std::cerr << c->dir << ": " << n << " error(s)\n";
      exit_code = 2;
      return;
    }
    std::cout << c->dir << ": OK — every host of " << c->manifest << " has valid credentials\n";
  });
}
ENCIRCLE_CLI_COMMAND(setup)

}  // namespace
