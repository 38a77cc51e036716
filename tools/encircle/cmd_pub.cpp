// encircle pub TOPIC 'YAML': publishes one sample (or --rate HZ until stopped / --count N) of any
// project type, like `ros2 topic pub` — the way a person commands a robot by hand:
//   encircle pub rt/r1/cmd_vel '{linear: {x: 0.1}, angular: {z: 0.3}}' --rate 10
// The type comes from --type or from the topic's readers; members left out are zero; an unknown
// member or a value of the wrong type is an error naming the field. The YAML maps to the JSON
// encoding of docs/json-encoding.md (every YAML scalar read as the field's type).
#include <yaml-cpp/yaml.h>

#include <csignal>
#include <iostream>
#include <thread>

#include "cli.hpp"
#include "encircle/dds/discovery.hpp"
#include "encircle/dds/msg.hpp"
#include "encircle/dds/owned_sample.hpp"
#include "encircle/dds/serialized.hpp"
#include "encircle/dds/type_names.hpp"
#include "encircle/introspection/json.hpp"
#include "encircle/introspection/type_registry.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) {
  g_stop = 1;
}

/// YAML -> JSON tree: maps to objects, sequences to arrays, scalars to strings (typed later
/// against the field), null to null. Quoted scalars stay strings as well.
nlohmann::json to_json(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Map: {
      nlohmann::json o = nlohmann::json::object();
      for (const auto& kv : n) o[kv.first.as<std::string>()] = to_json(kv.second);
      return o;
    }
    case YAML::NodeType::Sequence: {
      nlohmann::json a = nlohmann::json::array();
      for (const auto& e : n) a.push_back(to_json(e));
      return a;
    }
    case YAML::NodeType::Scalar:
      return n.Scalar();
    default:
      return nullptr;
  }
}

struct Args {
  encircle::cli::DomainArgs dom;
  std::string topic;
  std::string yaml = "{}";
  std::string type;
  double rate_hz = 0.0;
  int count = -1;
  double wait_s = 2.0;
  std::string reliability;  // "", reliable, best_effort
  bool transient_local = false;
};

int run(const Args& a) {
  // Resolve the type: --type (any spelling) or what the topic's readers expect.
  encircle::dds::Participant p(encircle::cli::tool_participant(a.dom));
  encircle::dds::QosProfile q;
  q.reliability =
      encircle::dds::Reliability::kReliable;  // matches best-effort and reliable readers
  q.history = encircle::dds::HistoryKind::kKeepLast;
  q.depth = 1;
  std::string type_name;
  std::vector<encircle::dds::DiscoveredEndpoint> readers;
  if (!a.type.empty()) {
    auto t = encircle::dds::resolve_type_name(a.type);
    if (!t) {
      std::cerr << "pub: --type " << a.type
                << " is not an encircle type (see `encircle topics --types`)\n";
      return 2;
    }
    type_name = *t;
  }
  readers = encircle::dds::discover(p, false, a.topic, encircle::seconds_to_duration(a.wait_s));
  if (type_name.empty()) {
    if (readers.empty()) {
      std::cerr << "pub: no reader of '" << a.topic << "' found within " << a.wait_s
                << " s to learn its type from (give --type)\n";
      return 2;
    }
    type_name = readers.front().type_name;
  }
  const auto* desc = encircle::dds::descriptor_by_type_name(type_name);
  if (desc == nullptr) {
    std::cerr << "pub: '" << a.topic << "' has type " << type_name
              << ", which is not an encircle type\n";
    return 2;
  }
  for (const auto& r : readers) {
    if (r.type_name != type_name) {
      std::cerr << "pub: a reader of '" << a.topic << "' expects " << r.type_name << ", not "
                << type_name << "\n";
      return 2;
    }
    // Offer what the readers request: durability, and the tightest deadline.
    if (r.qos.durability == encircle::dds::Durability::kTransientLocal) {
      q.durability = encircle::dds::Durability::kTransientLocal;
    }
    if (r.qos.deadline && (!q.deadline || *r.qos.deadline < *q.deadline))
      q.deadline = r.qos.deadline;
  }
  if (a.reliability == "best_effort") q.reliability = encircle::dds::Reliability::kBestEffort;
  if (a.transient_local) q.durability = encircle::dds::Durability::kTransientLocal;

  // YAML -> JSON -> CDR, errors naming the field.
  std::vector<std::uint8_t> bytes;
  try {
    const auto types = encircle::introspection::TypeRegistry::from_paths(
        encircle::introspection::TypeRegistry::default_paths());
    const YAML::Node node = YAML::Load(a.yaml);
    encircle::introspection::JsonToCdrOptions o;
    o.scalars_from_text = true;
    bytes = encircle::introspection::json_to_cdr(*types.at(type_name), to_json(node), o);
  } catch (const YAML::Exception& e) {
    std::cerr << "pub: the value is not YAML: line " << e.mark.line + 1 << " column "
              << e.mark.column + 1 << ": " << e.msg << "\n";
    return 2;
  } catch (const encircle::introspection::JsonError& e) {
    std::cerr << "pub: " << e.what() << "\n";
    return 2;
  }

  encircle::dds::SerializedWriter w(p, a.topic, type_name, q);
  if (!readers.empty() && w.core().wait_for_readers(1, encircle::seconds_to_duration(a.wait_s))) {
    // This writer has matched the reader; give the reader the moment it needs to match back (a
    // best-effort reader drops samples from a writer it has not discovered yet).
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const int count = a.count >= 0 ? a.count : (a.rate_hz > 0 ? -1 : 1);
  const auto period =
      a.rate_hz > 0 ? encircle::seconds_to_duration(1.0 / a.rate_hz) : encircle::Duration{0};
  auto next = std::chrono::steady_clock::now();
  int n = 0;
  while (!g_stop && (count < 0 || n < count)) {
    w.write(bytes);
    ++n;
    std::cout << "publishing #" << n << " on " << a.topic << " [" << type_name << "]\n"
              << std::flush;
    if (count >= 0 && n >= count) break;
    next += period;
    std::this_thread::sleep_until(next);
  }
  if (q.reliability == encircle::dds::Reliability::kReliable) {
    w.core().wait_for_acks(std::chrono::seconds(1));
  }
  return 0;
}

void setup(CLI::App& root, int& exit_code) {
  auto* cmd = root.add_subcommand(
      "pub", "publish a sample of any project type from YAML (like ros2 topic pub)");
  auto a = std::make_shared<Args>();
  a->dom.add(cmd);
  cmd->add_option("topic", a->topic, "DDS topic name, e.g. rt/r1/cmd_vel")->required();
  cmd->add_option("value", a->yaml,
                  "the sample as YAML, e.g. '{linear: {x: 0.1}}' (omitted members are zero)")
      ->capture_default_str();
  cmd->add_option(
      "--type,-t", a->type,
      "type (DDS or ROS name: geometry_msgs/msg/Twist, Twist); default: from the topic's readers");
  cmd->add_option("--rate,-r", a->rate_hz, "publish at this rate until Ctrl-C (or --count)")
      ->check(CLI::Range(0.001, 10000.0));
  cmd->add_option("--count,-n", a->count, "number of samples (default 1, or unlimited with --rate)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--wait", a->wait_s, "seconds to wait for a reader (type discovery, matching)")
      ->capture_default_str();
  cmd->add_option("--reliability", a->reliability, "writer reliability (default reliable)")
      ->check(CLI::IsMember({"reliable", "best_effort"}));
  cmd->add_flag("--transient-local", a->transient_local,
                "keep the sample for late-joining readers");
  cmd->callback([a, &exit_code] { exit_code = run(*a); });
}
ENCIRCLE_CLI_COMMAND(setup)
}  // namespace
