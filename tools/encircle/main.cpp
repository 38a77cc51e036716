// encircle — one executable for launching deployments and for the tools around them.
#include <iostream>
#include <vector>

#include "cli.hpp"
#include "encircle/runtime/log.hpp"
#include "encircle/runtime/overrides.hpp"
#include "encircle/security/cyclone_log.hpp"
#include "encircle/security/store.hpp"
#include "encircle/testbed/faults.hpp"

namespace encircle::cli {
namespace {
std::vector<CommandSetup>& commands() {
  static std::vector<CommandSetup> c;
  return c;
}
}  // namespace

std::string& log_level() {
  static std::string level = "info";
  return level;
}

bool add_command(CommandSetup setup) {
  commands().push_back(std::move(setup));
  return true;
}

void OverrideArgs::add(CLI::App* app) {
  app->add_option("--set", sets, "override a parameter for this site: host.component.param=value (repeatable)");
  app->add_option("--overlay", overlays, "YAML file of per-site parameters: hosts: {host: {component: {param: value}}}")
      ->check(CLI::ExistingFile);
}

std::vector<std::string> OverrideArgs::argv() const {
  std::vector<std::string> out;
  for (const auto& o : overlays) out.insert(out.end(), {"--overlay", o});
  for (const auto& s : sets) out.insert(out.end(), {"--set", s});
  return out;
}

std::optional<runtime::Deployment> load_deployment(const std::string& path, bool print_warnings,
                                                   const OverrideArgs& overrides) {
  try {
    auto m = runtime::load_manifest(path);
    std::vector<runtime::ParamOverride> all;
    for (const auto& f : overrides.overlays) {
      auto o = runtime::load_overlay(f);
      all.insert(all.end(), o.begin(), o.end());
    }
    for (const auto& s : overrides.sets) all.push_back(runtime::parse_set_override(s));
    runtime::apply_overrides(m, all);
    auto d = runtime::validate(std::move(m), runtime::component_registry());
    // The manifest's own network: section (per-link faults for launch --netns), with its
    // file:line; used only across network namespaces, checked everywhere.
    std::vector<std::string> hosts;
    for (const auto& h : d.manifest.hosts) hosts.push_back(h.name);
    testbed::load_manifest_faults(path, hosts);
    if (print_warnings) {
      for (const auto& w : d.warnings) std::cerr << w.str() << " (warning)\n";
    }
    return d;
  } catch (const runtime::ConfigurationError& e) {
    for (const auto& x : e.diagnostics()) std::cerr << x.str() << "\n";
    std::cerr << path << ": " << e.diagnostics().size() << " error(s)\n";
  } catch (const std::exception& e) {
    std::cerr << path << ": " << e.what() << "\n";
  }
  return std::nullopt;
}

dds::ParticipantOptions tool_participant(const DomainArgs& a) {
  dds::ParticipantOptions o;
  o.domain_id = static_cast<dds_domainid_t>(a.domain);
  if (!a.manifest.empty()) {
    auto m = runtime::load_manifest(a.manifest);
    o.domain_id = static_cast<dds_domainid_t>(m.domain);
    o.cyclone_config = m.dds_config;
    o.extra_config = m.extra_dds_config;
  }
  if (!a.security.empty()) {
    log_cyclone_to_logger();
    o.extra_config += security::participant_config(a.security, a.identity);
  }
  return o;
}

void log_cyclone_to_logger() {
  security::forward_cyclone_log([](const std::string& line) { runtime::Logger("dds").warn("{}", line); });
}

CLI::App* fake_command(CLI::App& root) {
  for (auto* s : root.get_subcommands([](CLI::App*) { return true; })) {
    if (s->get_name() == "fake") return s;
  }
  auto* fake = root.add_subcommand("fake", "device fakes for tests and bring-up without hardware");
  fake->require_subcommand(1);
  return fake;
}

void DomainArgs::add(CLI::App* app) {
  app->add_option("--manifest,-m", manifest, "take the domain and Cyclone config from this manifest");
  app->add_option("--domain,-d", domain, "DDS domain id (default config: loopback)")->check(CLI::Range(0, 230));
  app->add_option("--security", security,
                  "a secured deployment's directory (encircle security init): join it with --identity's credentials")
      ->check(CLI::ExistingDirectory);
  app->add_option("--identity", identity,
                  "with --security: whose credentials (a host of the manifest, or 'operator': read-only)");
}

}  // namespace encircle::cli

int main(int argc, char** argv) {
  CLI::App app{"encircle — multi-robot CoSLAM target orbiting on Cyclone DDS"};
  app.require_subcommand(1);
  std::string& log_level = encircle::cli::log_level();
  app.add_option("--log-level", log_level, "debug, info, warn, error")->check(CLI::IsMember({"debug", "info", "warn", "error"}));
  int exit_code = 0;
  for (auto& setup : encircle::cli::commands()) setup(app, exit_code);
  app.parse_complete_callback([&] { encircle::runtime::configure_logging(encircle::runtime::parse_log_level(log_level)); });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "encircle: " << e.what() << "\n";
    return 2;
  }
  return exit_code;
}
