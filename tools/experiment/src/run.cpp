#include "encircle/experiment/run.hpp"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "encircle/runtime/manifest.hpp"

namespace encircle::experiment {
namespace fs = std::filesystem;
namespace {

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw std::runtime_error("cannot write '" + path.string() + "'");
}

std::string emit(const YAML::Node& n) {
  YAML::Emitter e;
  e << n;
  if (!e.good()) throw std::runtime_error("YAML emitter: " + e.GetLastError());
  return std::string(e.c_str()) + "\n";
}

}  // namespace

std::string derived_profiles(const ProfileVariant& v, const std::string& manifest_profiles) {
  if (v.overrides.empty()) {
    if (v.qos_profiles.empty()) return {};
  }
  const std::string base = v.qos_profiles.empty() ? manifest_profiles : v.qos_profiles;
  YAML::Node root;
  try {
    root = YAML::LoadFile(base);
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot read the QoS profiles '" + base + "': " + e.what());
  }
  for (const auto& [profile, keys] : v.overrides) {
    for (const auto& [k, value] : keys) root["profiles"][profile][k] = value;
  }
  return "# encircle experiment: " + base + " with variant '" + v.name + "'\n" + emit(root);
}

std::string derived_manifest(const ExperimentSpec& spec, const Point& p,
                             const std::string& profiles_file) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(spec.manifest);
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot read the manifest '" + spec.manifest + "': " + e.what());
  }
  const fs::path dir = fs::absolute(fs::path(spec.manifest)).parent_path();
  for (const char* key : {"dds_config", "qos_profiles"}) {
    if (root[key] && root[key].IsScalar() && !fs::path(root[key].Scalar()).is_absolute())
      root[key] = (dir / root[key].Scalar()).lexically_normal().string();
  }
  if (!profiles_file.empty()) root["qos_profiles"] = profiles_file;
  if (spec.clock == ClockChoice::kWall) {
    YAML::Node clock;
    clock["mode"] = "wall";
    if (root["clock"] && root["clock"]["wall_offset"])
      clock["wall_offset"] = root["clock"]["wall_offset"];
    root["clock"] = clock;
  } else if (spec.clock == ClockChoice::kLockstep) {
    root["clock"]["mode"] = "lockstep";
  }
  std::string extra = root["dds_extra"] ? root["dds_extra"].as<std::string>() : std::string();
  if (p.profile) extra += p.profile->dds_extra;
  if (spec.network == Network::kLoopback) extra += loopback_loss_xml(p);
  if (!extra.empty()) root["dds_extra"] = extra;
  return "# encircle experiment " + spec.name + ", run " + p.slug() + ": derived from " +
         spec.manifest + "\n" + emit(root);
}

RunPlan plan_run(const ExperimentSpec& spec, const Point& p, const std::string& out_dir,
                 const std::string& exe, int domain, const std::string& log_level) {
  RunPlan plan;
  const fs::path dir = fs::absolute(fs::path(out_dir) / "runs" / p.slug());
  fs::create_directories(dir);
  plan.dir = dir.string();
  std::string profiles_file;
  if (p.profile) {
    const auto m = runtime::load_manifest(spec.manifest);
    const std::string text = derived_profiles(*p.profile, m.qos_profiles);
    if (!text.empty()) {
      profiles_file = (dir / "profiles.yaml").string();
      write_text(profiles_file, text);
    }
  }
  plan.manifest = (dir / "manifest.yaml").string();
  write_text(plan.manifest, derived_manifest(spec, p, profiles_file));
  plan.argv = {
      exe,     "--log-level", log_level, "launch",     plan.manifest,
      "--all", "--run-dir",   plan.dir,  "--duration", std::to_string(to_seconds(spec.duration))};
  if (spec.network == Network::kNetns) {
    plan.argv.push_back("--netns");
    const std::string faults = faults_yaml(spec, p);
    if (!faults.empty()) {
      plan.faults = (dir / "faults.yaml").string();
      write_text(plan.faults, faults);
      plan.argv.push_back("--faults");
      plan.argv.push_back(plan.faults);
    }
  }
  if (domain >= 0) {
    plan.argv.push_back("--domain");
    plan.argv.push_back(std::to_string(domain));
  }
  if (p.seed) {
    plan.argv.push_back("--set");
    plan.argv.push_back(spec.seed_param + "=" + std::to_string(*p.seed));
  }
  for (const auto& s : spec.sets) {
    plan.argv.push_back("--set");
    plan.argv.push_back(s);
  }
  return plan;
}

}  // namespace encircle::experiment
