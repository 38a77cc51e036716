#pragma once
/// @file
/// Endpoint status snapshots (matched, incompatible QoS with the policy's name, deadline,
/// liveliness, sample lost) read from Cyclone on demand.
#include <dds/dds.h>

#include <cstdint>
#include <string>

namespace encircle::dds {

struct MatchedStatus {
  std::int32_t total_count = 0;    ///< ever matched
  std::int32_t current_count = 0;  ///< matched now
};
struct IncompatibleQosStatus {
  std::int32_t total_count = 0;
  std::string last_policy;  ///< DDS name of the last offending policy, empty if none
};
struct DeadlineMissedStatus {
  std::int32_t total_count = 0;
};
/// Samples the reader lost (Cyclone 0.10 counts samples its reader cache rejected, not datagrams
/// that never arrived: see tests/qos_loss).
struct SampleLostStatus {
  std::int32_t total_count = 0;
};
struct LivelinessChangedStatus {
  std::int32_t alive_count = 0;
  std::int32_t not_alive_count = 0;
};

MatchedStatus publication_matched(dds_entity_t writer);
MatchedStatus subscription_matched(dds_entity_t reader);
IncompatibleQosStatus offered_incompatible_qos(dds_entity_t writer);
IncompatibleQosStatus requested_incompatible_qos(dds_entity_t reader);
DeadlineMissedStatus offered_deadline_missed(dds_entity_t writer);
DeadlineMissedStatus requested_deadline_missed(dds_entity_t reader);
LivelinessChangedStatus liveliness_changed(dds_entity_t reader);
SampleLostStatus sample_lost(dds_entity_t reader);

}  // namespace encircle::dds
