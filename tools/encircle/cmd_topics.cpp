// encircle topics [MANIFEST]: topics, types and QoS profiles (of a deployment, or the profiles).
#include <iostream>
#include <map>

#include "cli.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/qos_profiles.hpp"

namespace {
void setup(CLI::App& root, int& exit_code) {
  auto* cmd = root.add_subcommand("topics", "topics of a deployment with types, profiles, writers and readers");
  auto path = std::make_shared<std::string>();
  cmd->add_option("manifest", *path, "deployment manifest (without: the QoS profiles and types)");
  cmd->callback([path, &exit_code] {
    if (path->empty()) {
      const auto profiles = encircle::dds::QosProfileSet::load_file(encircle::runtime::default_qos_profiles_path());
      std::cout << "QoS profiles (" << profiles.origin() << "):\n";
      for (const auto& n : profiles.names()) {
        const auto& p = profiles.get(n);
        std::cout << "  " << n << ": " << encircle::dds::describe(p) << "\n    " << p.doc << "\n";
      }
      std::cout << "types:\n";
      for (const auto& t : encircle::dds::all_type_names()) std::cout << "  " << t << "\n";
      return;
    }
    auto d = encircle::cli::load_deployment(*path);
    if (!d) {
      exit_code = 2;
      return;
    }
    std::map<std::string, std::vector<const encircle::runtime::ResolvedPort*>> by_topic;
    for (const auto* p : d->all_ports()) by_topic[p->topic].push_back(p);
    for (const auto& [topic, ports] : by_topic) {
      std::cout << topic << "  [" << ports.front()->descriptor->m_typename << "]\n";
      for (const auto* p : ports) {
        std::cout << "    " << (p->direction == encircle::runtime::PortDirection::kWrite ? "writer " : "reader ")
                  << p->host << "/" << p->component << "." << p->port << "  profile " << p->profile << " ("
                  << encircle::dds::describe(p->qos) << ")\n";
      }
    }
  });
}
ENCIRCLE_CLI_COMMAND(setup)
}  // namespace
