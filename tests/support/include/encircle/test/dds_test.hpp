#pragma once
/// @file
/// DDS test isolation: every test gets domain ids of its own (domain.hpp: an exclusive lock per id,
/// so parallel ctest jobs never meet) and topic names with a unique prefix. All participants use
/// the shipped loopback config; test endpoints take their QoS from the shipped profiles, as the
/// components' ports do.
#include <gtest/gtest.h>
#include <unistd.h>

#include <string>

#include "encircle/dds/participant.hpp"
#include "encircle/dds/qos.hpp"
#include "encircle/dds/qos_profiles.hpp"
#include "encircle/test/domain.hpp"

namespace encircle::test {

/// A topic name unique to this test: "rt/test/<suite>/<name>/<pid>/<suffix>".
inline std::string unique_topic(const std::string& suffix) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return std::string("rt/test/") + (info ? info->test_suite_name() : "x") + "/" +
         (info ? info->name() : "x") + "/" + std::to_string(::getpid()) + "/" + suffix;
}

/// Participant options on `domain` with qos/cyclonedds-loopback.xml.
inline dds::ParticipantOptions loopback(int domain) {
  dds::ParticipantOptions o;
  o.domain_id = static_cast<dds_domainid_t>(domain);
  o.cyclone_config = std::string(ENCIRCLE_SOURCE_DIR) + "/qos/cyclonedds-loopback.xml";
  return o;
}

/// A profile of qos/profiles.yaml ("sensor_stream", "state", "command", "latched", "event",
/// "truth"): a test endpoint on a component's port uses the port's profile.
inline dds::QosProfile profile(const std::string& name) {
  static const dds::QosProfileSet set =
      dds::QosProfileSet::load_file(std::string(ENCIRCLE_SOURCE_DIR) + "/qos/profiles.yaml");
  return set.get(name);
}

/// Keep-all of the given reliability: a test reader that must not overwrite what it has not taken.
inline dds::QosProfile keep_all(dds::Reliability reliability = dds::Reliability::kReliable) {
  dds::QosProfile q;
  q.reliability = reliability;
  q.history = dds::HistoryKind::kKeepAll;
  return q;
}

/// Reliable keep-all with writers blocking up to 5 s on a full history (40 KB samples fill it
/// quickly): for writers and readers that must lose nothing.
inline dds::QosProfile reliable_keep_all() {
  dds::QosProfile q = keep_all(dds::Reliability::kReliable);
  q.max_blocking_time = std::chrono::seconds(5);
  return q;
}

/// A test reader of a port whose writer uses profile `name`: the profile's reliability and
/// durability (so it matches), keep-all and no deadline (it sees everything, late or not).
inline dds::QosProfile observer_of(const std::string& name) {
  const dds::QosProfile p = profile(name);
  dds::QosProfile q = keep_all(p.reliability);
  q.durability = p.durability;
  return q;
}

}  // namespace encircle::test
