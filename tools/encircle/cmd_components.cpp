// encircle components [TYPE]: every component type with its parameters and ports.
#include <iostream>

#include "cli.hpp"
#include "encircle/dds/qos.hpp"

namespace {
void print_type(const encircle::runtime::ComponentType& t) {
  std::cout << t.name << "\n  " << t.doc << "\n  parameters:\n";
  for (const auto& p : t.describe()) {
    std::cout << "    " << p.name << " (" << p.type << (p.unit.empty() ? "" : ", " + p.unit) << ")"
              << (p.required ? " required" : " = " + p.default_text) << (p.rule.empty() ? "" : "  [" + p.rule + "]")
              << "\n      " << p.doc << "\n";
  }
  std::cout << "  ports (with default options):\n";
  for (const auto& p : t.ports(t.make_defaults())) {
    std::cout << "    " << (p.direction == encircle::runtime::PortDirection::kRead ? "reads  " : "writes ") << p.port
              << ": " << p.topic << " [" << p.type_name() << "] profile " << p.profile
              << (p.doc.empty() ? "" : " — " + p.doc) << "\n";
  }
}

void setup(CLI::App& root, int& exit_code) {
  auto* cmd = root.add_subcommand("components", "list component types, their parameters and ports");
  auto type = std::make_shared<std::string>();
  cmd->add_option("type", *type, "only this type");
  cmd->callback([type, &exit_code] {
    const auto& reg = encircle::runtime::component_registry();
    if (!type->empty()) {
      const auto* t = reg.find(*type);
      if (!t) {
        std::cerr << "unknown component type '" << *type << "'\n";
        exit_code = 2;
        return;
      }
      print_type(*t);
      return;
    }
    for (const auto& [n, t] : reg.types()) {
      print_type(t);
      std::cout << "\n";
    }
  });
}
ENCIRCLE_CLI_COMMAND(setup)
}  // namespace
