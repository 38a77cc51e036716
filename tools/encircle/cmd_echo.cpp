// encircle echo TOPIC: prints samples of any project type readably. The type and a compatible
// QoS are discovered from the topic's writers.
#include <iostream>

#include "cli.hpp"
#include "encircle/dds/discovery.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/serialized.hpp"
#ifdef ENCIRCLE_HAVE_INTROSPECTION
#include "encircle/introspection/cdr.hpp"
#include "encircle/introspection/type_registry.hpp"
#endif

namespace {

void setup(CLI::App& root, int& exit_code) {
  auto* cmd = root.add_subcommand("echo", "print samples of a topic (any project type)");
  auto dom = std::make_shared<encircle::cli::DomainArgs>();
  dom->add(cmd);
  auto topic = std::make_shared<std::string>();
  auto type = std::make_shared<std::string>();
  auto count = std::make_shared<int>(-1);
  auto wait_s = std::make_shared<double>(10.0);
  cmd->add_option("topic", *topic, "DDS topic name, e.g. rt/target/estimate")->required();
  cmd->add_option("--type", *type, "DDS type name (default: discovered from the writers)");
  cmd->add_option("--count,-n", *count, "exit after this many samples");
  cmd->add_option("--wait", *wait_s, "seconds to wait for a writer when discovering the type");
  cmd->callback([=, &exit_code] {
    encircle::dds::Participant p(encircle::cli::tool_participant(*dom));
    encircle::dds::QosProfile q;  // best effort volatile: matches any writer
    std::string type_name = *type;
    if (type_name.empty()) {
      auto found = encircle::dds::discover(p, true, *topic, encircle::seconds_to_duration(*wait_s));
      if (found.empty()) {
        std::cerr << "echo: no writer of '" << *topic << "' found within " << *wait_s << " s (give --type)\n";
        exit_code = 2;
        return;
      }
      type_name = found.front().type_name;
      // Ask for what the writer offers, so that latched topics deliver their history.
      q.reliability = found.front().qos.reliability;
      q.durability = found.front().qos.durability;
    }
    if (!encircle::dds::descriptor_by_type_name(type_name)) {
      std::cerr << "echo: '" << *topic << "' has type " << type_name << ", which is not an encircle type\n";
      exit_code = 2;
      return;
    }
    q.history = encircle::dds::HistoryKind::kKeepLast;
    q.depth = 16;
    encircle::dds::SerializedReader rd(p, *topic, type_name, q);
#ifdef ENCIRCLE_HAVE_INTROSPECTION
    const auto types =
        encircle::introspection::TypeRegistry::from_paths(encircle::introspection::TypeRegistry::default_paths());
    const encircle::introspection::CdrDecoder decoder(types, type_name);
#endif
    int n = 0;
    while (*count < 0 || n < *count) {
      rd.core().wait_for_data(std::chrono::milliseconds(200));
      for (const auto& s : rd.take()) {
#ifdef ENCIRCLE_HAVE_INTROSPECTION
        std::cout << "--- " << *topic << " [" << type_name << "]\n" << decoder.to_yaml(s.bytes) << "\n";
#else
        std::cout << "--- " << *topic << " [" << type_name << "] " << s.bytes.size() << " bytes\n";
#endif
        if (*count >= 0 && ++n >= *count) break;
      }
    }
  });
}
ENCIRCLE_CLI_COMMAND(setup)
}  // namespace
