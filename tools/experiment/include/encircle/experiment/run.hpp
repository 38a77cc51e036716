#pragma once
/// @file
/// One point of an experiment as a run: its folder OUT/runs/<slug>/ with the derived manifest
/// (the point's clock, QoS profiles file and dds_extra), the derived profiles file and the faults
/// file, and the `encircle launch --all` command line that runs it.
#include <string>
#include <vector>

#include "encircle/experiment/spec.hpp"

namespace encircle::experiment {

/// The variant's profiles file as YAML text: its (or the manifest's) file with the variant's
/// `set` keys replaced. Empty when the variant changes nothing (the manifest's file is used).
/// Throws std::runtime_error naming the file when it cannot be read.
std::string derived_profiles(const ProfileVariant& variant, const std::string& manifest_profiles);

/// The manifest of a point as YAML text: the spec's manifest with dds_config and qos_profiles made
/// absolute (the copy lives elsewhere), `profiles_file` (absolute; empty: keep) as qos_profiles,
/// the spec's clock forced (`clock: {mode: wall}` drops the lockstep keys), and the variant's
/// dds_extra and a loopback point's XmitLossiness appended to dds_extra.
std::string derived_manifest(const ExperimentSpec& spec, const Point& point,
                             const std::string& profiles_file);

struct RunPlan {
  std::string dir;                ///< OUT/runs/<slug>
  std::string manifest;           ///< dir/manifest.yaml
  std::string faults;             ///< dir/faults.yaml, empty when the point has no fault
  std::vector<std::string> argv;  ///< exe --log-level L launch M --all --run-dir D ...
};

/// Writes the point's files under out_dir/runs/<slug>/ and returns its command. `domain` < 0:
/// the manifest's (loopback runs side by side need distinct ones; netns runs are isolated).
RunPlan plan_run(const ExperimentSpec& spec, const Point& point, const std::string& out_dir,
                 const std::string& exe, int domain, const std::string& log_level);

}  // namespace encircle::experiment
