#pragma once
/// @file
/// What is on the bus: writers and readers found through DDS built-in discovery topics, with
/// their topic, type name and QoS (used by echo, record and the status tools).
#include <string>
#include <vector>

#include "encircle/core/time.hpp"
#include "encircle/dds/participant.hpp"
#include "encircle/dds/qos.hpp"

namespace encircle::dds {

struct DiscoveredEndpoint {
  std::string topic;
  std::string type_name;
  QosProfile qos;
  bool is_writer = true;
};

/// Collects remote and local writers (or readers) for `wait`, optionally only on one topic;
/// returns as soon as one is found when `topic` is given.
std::vector<DiscoveredEndpoint> discover(Participant& p, bool writers, const std::string& topic, Duration wait);

/// A QoS object's policies as a profile (what a discovered endpoint offers).
QosProfile profile_from_qos(const dds_qos_t* q);

}  // namespace encircle::dds
