#pragma once
// The encircle CLI: each cmd_*.cpp registers its subcommand with ENCIRCLE_CLI_COMMAND.
#include <CLI/CLI.hpp>

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "encircle/dds/participant.hpp"
#include "encircle/runtime/manifest.hpp"

namespace encircle::cli {

using CommandSetup = std::function<void(CLI::App& root, int& exit_code)>;
bool add_command(CommandSetup setup);

/// The --log-level given to the executable (children of `launch --all` get the same).
std::string& log_level();

/// Per-site parameter overrides (runtime/overrides.hpp): --set host.component.param=value and
/// --overlay FILE, applied in the order overlays then sets.
struct OverrideArgs {
  std::vector<std::string> sets;
  std::vector<std::string> overlays;
  void add(CLI::App* app);
  /// The same options as command-line arguments (for child processes).
  std::vector<std::string> argv() const;
};

/// Loads and validates a manifest with the linked-in components, after applying the overrides;
/// prints every diagnostic to stderr and returns nullopt when it is invalid.
std::optional<runtime::Deployment> load_deployment(const std::string& path, bool print_warnings = true,
                                                   const OverrideArgs& overrides = {});

struct DomainArgs;
/// Participant options for tools: from a manifest when given, else the domain on the default
/// loopback config; secured as --identity from --security DIR when given.
dds::ParticipantOptions tool_participant(const DomainArgs& args);

/// Prints security::check()'s findings for DIR to stderr; returns the number of errors.
int report_security(const runtime::Deployment& d, const std::string& dir, int domain);

/// Routes Cyclone's own log lines (a security plugin's refusal) into the "dds" logger.
void log_cyclone_to_logger();

/// The `encircle fake` command that each device fake adds its subcommand to (created on first use,
/// so fakes defined in different cmd_*.cpp files share it).
CLI::App* fake_command(CLI::App& root);

/// Adds --manifest/--domain (and --security/--identity) options to a tool subcommand.
struct DomainArgs {
  std::string manifest;
  int domain = 0;
  std::string security;               ///< a secured deployment's directory (docs/security.md)
  std::string identity = "operator";  ///< whose credentials the tool uses there
  void add(CLI::App* app);
};

}  // namespace encircle::cli

#define ENCIRCLE_CLI_CONCAT2(a, b) a##b
#define ENCIRCLE_CLI_CONCAT(a, b) ENCIRCLE_CLI_CONCAT2(a, b)
#define ENCIRCLE_CLI_COMMAND(fn) \
  static const bool ENCIRCLE_CLI_CONCAT(encircle_cli_registered_, __LINE__) = ::encircle::cli::add_command(fn);
