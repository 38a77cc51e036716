#pragma once
/// @file
/// An experiment spec (docs/network.md, "QoS experiments"): one manifest, swept over loss levels,
/// loss bursts, bandwidth caps, QoS profile variants and seeds; every combination is a point and
/// every point a full run. Loading validates the whole file and reports every problem with
/// file:line (the manifest's diagnostics style); unknown keys are refused with the allowed ones.
#include <optional>
#include <string>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/testbed/faults.hpp"

namespace encircle::experiment {

/// Where the hosts run and how loss is made.
enum class Network {
  kNetns,     ///< a namespace per host, nftables faults per link (root; docs/network.md)
  kLoopback,  ///< one machine's loopback, Cyclone's XmitLossiness in every process (loss only)
};

/// The clock of the runs: the manifest's, or forced (lockstep runs are loss-proof by design, so a
/// QoS sweep runs on the wall clock).
enum class ClockChoice { kManifest, kWall, kLockstep };

/// A loss burst pattern (a WiFi fade), as a faults file's `burst`; "none" has no burst.
struct BurstPattern {
  std::string name;
  std::optional<testbed::Burst> burst;
};

/// A QoS variant: the manifest's profiles file, or another, with per-profile keys replaced, and
/// Cyclone XML appended to the manifest's dds_extra.
struct ProfileVariant {
  std::string name;
  std::string qos_profiles;  ///< resolved path; empty: the manifest's
  /// profile -> key -> value, replaced in (or added to) the profiles file, in file order.
  std::vector<std::pair<std::string, std::vector<std::pair<std::string, std::string>>>> overrides;
  std::string dds_extra;
  int line = 0;
};

struct ExperimentSpec {
  std::string file;      ///< where it was loaded from
  std::string name;      ///< `experiment:`
  std::string manifest;  ///< resolved path (relative paths are relative to the spec)
  Network network = Network::kNetns;
  ClockChoice clock = ClockChoice::kManifest;
  Duration duration{0};  ///< per run, system time
  std::vector<double> loss_percent{0.0};
  /// Hosts whose links get the loss, bursts and caps ("*": every host).
  std::vector<std::string> links{"*"};
  std::vector<BurstPattern> bursts{BurstPattern{"none", std::nullopt}};
  std::vector<double> bandwidth_mbit{0.0};  ///< 0: no cap
  std::vector<ProfileVariant> profiles;     ///< at least one ("manifest" when none given)
  std::vector<std::int64_t> seeds;          ///< empty: the manifest's own (one run)
  std::string seed_param;                   ///< host.component.param the seed is set on
  std::vector<std::string> sets;            ///< host.component.param=value for every run
  bool require_path_completed = true;       ///< the criterion "target path completed"
  int repeats = 1;                          ///< runs per point

  /// Number of runs: the product of every sweep axis.
  std::size_t runs() const;
};

/// One run of the sweep.
struct Point {
  std::size_t index = 0;  ///< 0-based, the order of the sweep
  double loss_percent = 0;
  const BurstPattern* burst = nullptr;
  double bandwidth_mbit = 0;
  const ProfileVariant* profile = nullptr;
  std::optional<std::int64_t> seed;
  int repeat = 0;
  /// "0003-loss10-none-bw0-shipped-s1": the run's folder name.
  std::string slug() const;
};

/// Every point, in sweep order: profile, bandwidth, burst, seed, repeat, loss (loss varies
/// fastest, so that a partial sweep has whole loss curves early).
std::vector<Point> expand(const ExperimentSpec& spec);

/// The faults file of a netns point (links: per host of `spec.links`), as YAML text; empty when
/// the point has no fault.
std::string faults_yaml(const ExperimentSpec& spec, const Point& p);
/// The XmitLossiness fragment of a loopback point (per mille), empty at 0 % loss.
std::string loopback_loss_xml(const Point& p);

/// Loads and validates a spec; throws runtime::ConfigurationError listing every problem. The
/// manifest is read (not validated) for its host and component names: `links` and `seed_param`
/// must name them. Relative paths are relative to the spec's folder (`origin`'s).
ExperimentSpec load_spec(const std::string& path);
ExperimentSpec load_spec_string(const std::string& text, const std::string& origin);

}  // namespace encircle::experiment
