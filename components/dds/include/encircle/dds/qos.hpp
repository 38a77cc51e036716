#pragma once
/// @file
/// QoS as plain values (QosProfile), converted to Cyclone's dds_qos_t by one RAII owner (Qos),
/// and the DDS request-vs-offered compatibility check that names the policy.
#include <dds/dds.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "encircle/core/time.hpp"

namespace encircle::dds {

enum class Reliability { kBestEffort, kReliable };
enum class Durability { kVolatile, kTransientLocal };
enum class HistoryKind { kKeepLast, kKeepAll };
enum class LivelinessKind { kAutomatic, kManualByParticipant, kManualByTopic };
enum class OwnershipKind { kShared, kExclusive };

/// Every policy encircle sets, as values. Optional durations: nullopt = infinite.
struct QosProfile {
  std::string name;  ///< profile name in qos/profiles.yaml
  std::string doc;   ///< one-line purpose, shown by `encircle topics`
  Reliability reliability = Reliability::kBestEffort;
  Duration max_blocking_time = std::chrono::milliseconds(100);  ///< reliable writers only
  Durability durability = Durability::kVolatile;
  HistoryKind history = HistoryKind::kKeepLast;
  std::int32_t depth = 1;                     ///< keep_last depth
  std::optional<std::int32_t> max_samples;    ///< resource limit (bounds keep_all)
  std::optional<Duration> deadline;           ///< max period between samples
  std::optional<Duration> lifespan;           ///< a sample older than this is never delivered
  std::optional<Duration> latency_budget;
  LivelinessKind liveliness = LivelinessKind::kAutomatic;
  std::optional<Duration> liveliness_lease;
  OwnershipKind ownership = OwnershipKind::kShared;
  std::int32_t ownership_strength = 0;

  bool operator==(const QosProfile&) const = default;
};

/// RAII owner of a dds_qos_t.
class Qos {
 public:
  Qos();
  explicit Qos(const QosProfile& p);
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  Qos(Qos&& o) noexcept;
  Qos& operator=(Qos&& o) noexcept;
  ~Qos();
  dds_qos_t* get() const { return q_; }

 private:
  dds_qos_t* q_ = nullptr;
};

/// One reason why a writer and a reader do not match.
struct Incompatibility {
  std::string policy;  ///< DDS policy name: "RELIABILITY", "DURABILITY", "DEADLINE", ...
  std::string detail;  ///< what the writer offers and the reader requests
};

/// DDS request-vs-offered rules (DDS 1.4 §2.2.3): reliability, durability, deadline, latency
/// budget, liveliness (kind and lease), ownership. Empty when the pair matches.
std::vector<Incompatibility> check_compatibility(const QosProfile& offered_by_writer,
                                                 const QosProfile& requested_by_reader);

/// Cyclone's policy id as the DDS policy name ("RELIABILITY"); "UNKNOWN(<id>)" otherwise.
std::string policy_name(dds_qos_policy_id_t id);

/// Human-readable one-line summary of a profile ("reliable, transient_local, keep_last 1, ...").
std::string describe(const QosProfile& p);

/// The profile as Cyclone reports it for an entity (reads back dds_get_qos): used to verify
/// what is on the wire, e.g. in tests.
QosProfile read_back(dds_entity_t entity);

}  // namespace encircle::dds
