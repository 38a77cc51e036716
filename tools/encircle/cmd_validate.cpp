// encircle validate MANIFEST: the whole manifest checked, every problem with file:line.
#include <iostream>

#include "cli.hpp"

namespace {
void setup(CLI::App& root, int& exit_code) {
  auto* cmd = root.add_subcommand("validate", "check a deployment manifest without running it");
  auto path = std::make_shared<std::string>();
  cmd->add_option("manifest", *path, "manifest YAML")->required();
  auto overrides = std::make_shared<encircle::cli::OverrideArgs>();
  overrides->add(cmd);
  auto security = std::make_shared<std::string>();
  cmd->add_option("--security", *security,
                  "also check this secured deployment's credentials (encircle security init): every host's, "
                  "unexpired, signed by its CAs, grants matching the ports")
      ->check(CLI::ExistingDirectory);
  auto domain = std::make_shared<int>(-1);
  cmd->add_option("--domain", *domain, "with --security: the DDS domain it is used on (default: the manifest's)")
      ->check(CLI::Range(0, 230));
  cmd->callback([path, overrides, security, domain, &exit_code] {
    auto d = encircle::cli::load_deployment(*path, true, *overrides);
    if (!d) {
      exit_code = 2;
      return;
    }
    if (!security->empty()) {
      const int errors = encircle::cli::report_security(*d, *security, *domain >= 0 ? *domain : d->manifest.domain);
      if (errors > 0) {
        std::cerr << *path << ": " << errors << " security error(s) in " << *security << "\n";
        exit_code = 2;
        return;
      }
    }
    std::size_t n = 0;
    for (const auto& [h, c] : d->components) n += c.size();
    std::cout << *path << ": OK — system '" << d->manifest.system << "', domain " << d->manifest.domain << ", "
              << d->manifest.hosts.size() << " hosts, " << n << " components, " << d->all_ports().size()
              << " ports"
              << (security->empty() ? "" : ", secured by " + *security) << "\n";
  });
}
ENCIRCLE_CLI_COMMAND(setup)
}  // namespace
